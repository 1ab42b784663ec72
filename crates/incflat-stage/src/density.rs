//! The grid density a user asks for (`--quads N` or `--edge H`), shared by the
//! binaries that need it (cone-round's collapse, integer-grid), so both read
//! the same `GRID_ARGS` the same way.

use crate::StageError;

/// The default density's least quad count.
pub const DEFAULT_MIN_QUADS: f64 = 4000.0;

/// The default density's quads per cone. Rounding moves every cone by up to
/// half a grid unit, which distorts the map around it by about that much over
/// the distance to the next cone; with some 400 quads per cone the integer-grid
/// map stays within a few percent of the seamless map's mean distortion on the
/// paper's meshes (BENCHMARKS.md, integer-grid densities).
pub const DEFAULT_QUADS_PER_CONE: f64 = 400.0;

/// A requested grid density.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Density {
    /// About this many quads (on a closed surface: the grid map's UV area).
    Quads(f64),
    /// Grid edges of about this length, in mesh units.
    Edge(f64),
    /// The default: `max(DEFAULT_MIN_QUADS, DEFAULT_QUADS_PER_CONE * cones)`
    /// quads, for the cones the map has.
    Default,
}

impl Density {
    /// Validates the two options (at most one may be given; the default when
    /// neither is). The error names the offending option.
    pub fn from_options(quads: Option<f64>, edge: Option<f64>) -> Result<Self, StageError> {
        match (quads, edge) {
            (Some(_), Some(_)) => Err(StageError::input(anyhow::anyhow!("give --quads or --edge, not both"))),
            (Some(n), None) => {
                if n.is_finite() && n >= 1.0 {
                    Ok(Density::Quads(n))
                } else {
                    Err(StageError::input(anyhow::anyhow!(
                        "--quads {n}: the quad count must be a finite number of at least 1"
                    )))
                }
            }
            (None, Some(h)) => {
                if h.is_finite() && h > 0.0 {
                    Ok(Density::Edge(h))
                } else {
                    Err(StageError::input(anyhow::anyhow!(
                        "--edge {h}: the grid edge length must be a finite positive number (mesh units)"
                    )))
                }
            }
            (None, None) => Ok(Density::Default),
        }
    }

    /// The grid edge length in mesh units for a surface of total area `area`
    /// with `cones` cones (a quad has area about `h^2`).
    pub fn edge_length(self, area: f64, cones: usize) -> f64 {
        match self {
            Density::Edge(h) => h,
            _ => (area / self.quads(area, cones)).sqrt(),
        }
    }

    /// The quad count this density asks for on a surface of area `area` with
    /// `cones` cones.
    pub fn quads(self, area: f64, cones: usize) -> f64 {
        match self {
            Density::Quads(n) => n,
            Density::Edge(h) => area / (h * h),
            Density::Default => DEFAULT_MIN_QUADS.max(DEFAULT_QUADS_PER_CONE * cones as f64),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Failure;

    #[test]
    fn options_are_validated_by_name() {
        assert_eq!(Density::from_options(None, None).unwrap(), Density::Default);
        assert_eq!(Density::from_options(Some(100.0), None).unwrap(), Density::Quads(100.0));
        for (q, e, name) in [
            (Some(0.0), None, "--quads"),
            (Some(f64::NAN), None, "--quads"),
            (None, Some(-1.0), "--edge"),
            (None, Some(f64::INFINITY), "--edge"),
            (Some(10.0), Some(1.0), "--quads or --edge"),
        ] {
            let err = Density::from_options(q, e).unwrap_err();
            assert_eq!(err.failure, Failure::InvalidInput);
            assert!(err.message("x").contains(name), "{}", err.message("x"));
        }
        assert!((Density::Quads(100.0).edge_length(400.0, 3) - 2.0).abs() < 1e-15);
        assert!((Density::Edge(2.0).quads(400.0, 3) - 100.0).abs() < 1e-12);
        assert_eq!(Density::Default.quads(1.0, 3), DEFAULT_MIN_QUADS);
        assert_eq!(Density::Default.quads(1.0, 100), 100.0 * DEFAULT_QUADS_PER_CONE);
    }
}
