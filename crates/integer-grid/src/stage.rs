//! The `integer-grid` binary's glue (the only module here that reads or
//! writes files, through `incflat-stage`): MESH + CONE + XFLD + PARM in, GRID
//! out; and the exit-code class of [`GridError`].

use std::path::Path;

use faer::c64;
use incflat_arap::{ArapError, SeamlessError, Seams};
use incflat_artifact::{cones::Cones, field::Field, param::Param};
use incflat_stage::{blame_producer, note, Density, Failing, Failure, Run, StageError};

use crate::{integer_grid, GridConfig, GridError, Inputs};

impl Failing for GridError {
    fn failure(&self) -> Failure {
        match self {
            GridError::Seams(e) => match e {
                SeamlessError::BadInput(_) => Failure::InvalidInput,
                SeamlessError::ChainRotation { .. }
                | SeamlessError::Holonomy { .. }
                | SeamlessError::Translations { .. }
                | SeamlessError::Gauge { .. } => Failure::Internal,
            },
            GridError::Arap(e) => match e {
                ArapError::Config(_) => Failure::InvalidInput,
                ArapError::Geometry(g) => g.failure(),
                ArapError::Degenerate { .. } | ArapError::Factorization(_) | ArapError::NonFinite { .. } => {
                    Failure::Numerical
                }
            },
            GridError::Mismatch(_) | GridError::TooCoarse { .. } | GridError::Config(_) => Failure::InvalidInput,
            GridError::NoValidMap { .. } | GridError::Numerical(_) => Failure::Numerical,
            GridError::Internal(_) => Failure::Internal,
        }
    }
}

/// The files of one run.
pub struct Files<'a> {
    /// The MESH artifact.
    pub mesh: &'a Path,
    /// The CONE artifact (after `cone-round collapse`).
    pub cones: &'a Path,
    /// The XFLD artifact of those cones.
    pub field: &'a Path,
    /// The PARM artifact of that field (the seamless map).
    pub param: &'a Path,
    /// The GRID artifact to write.
    pub output: &'a Path,
}

/// The integer-grid map of the seamless map at `density`; writes GRID.
pub fn run(files: &Files<'_>, density: Density, cfg: &GridConfig) -> Result<(), StageError> {
    let mut run = Run::new("integer-grid", env!("CARGO_PKG_VERSION"));
    let (_, loaded) = mesh_io::read_mesh(&mut run, files.mesh)?;
    let cone_art = run.input::<Cones>(files.cones, "cones")?;
    let field_art = run.input::<Field>(files.field, "field")?;
    let param_art = run.input::<Param>(files.param, "param")?;
    let inputs = GridInputs {
        cones: &cone_art.payload,
        field: &field_art.payload,
        field_producer: &field_art.provenance.producer,
        param: &param_art.payload,
    };
    let payload = compute(&mut run, &loaded, &inputs, density, cfg)?;
    let config = serde_json::json!({ "density": density_json(density), "config": cfg });
    run.write(files.output, &config, &payload)
}

/// The payloads [`compute`] reads besides the mesh.
pub struct GridInputs<'a> {
    /// The CONE payload (after `cone-round collapse`).
    pub cones: &'a incflat_artifact::cones::v1::Cones,
    /// The XFLD payload of those cones.
    pub field: &'a incflat_artifact::field::v1::Field,
    /// The stage that made the XFLD payload (a failure on a field of ours is our bug).
    pub field_producer: &'a str,
    /// The PARM payload of that field (the seamless map).
    pub param: &'a incflat_artifact::param::v1::Param,
}

/// The GRID payload of a loaded mesh and its seamless map at `density`;
/// diagnostics go into `run`, the summary to stderr. What [`run`] writes,
/// without files (the `incflat` facade calls it in memory).
pub fn compute(
    run: &mut Run,
    loaded: &mesh_io::LoadedMesh,
    arts: &GridInputs<'_>,
    density: Density,
    cfg: &GridConfig,
) -> Result<incflat_artifact::grid::v1::Grid, StageError> {
    let field = discrete_geometry::seams::from_field(&loaded.mesh, arts.field)
        .map_err(|e| StageError::input(anyhow::anyhow!(e)).context("loading the XFLD artifact"))?;
    let cones = mesh_io::stage::cone_list(arts.cones);
    let param = arts.param;
    let uv: Vec<c64> = param.uvs.iter().map(|t| c64::new(t[0], t[1])).collect();
    let inputs = Inputs {
        mesh: &loaded.mesh,
        positions: &loaded.positions,
        seams: Seams {
            seams: &field.seams,
            k: &field.k,
            chains: &field.chains,
            cones: &cones,
        },
        uv: &uv,
    };
    let ours = ["cross-field", "arap-global", "cone-round"];
    let g = integer_grid(&inputs, density, cfg)
        .map_err(|e| blame_producer(e.into(), "XFLD", arts.field_producer, &ours))?;
    if param
        .corner_uv
        .iter()
        .map(|&w| w as usize)
        .ne(g.space.cut().corner_wedge().iter().map(|&w| w as usize))
    {
        return Err(StageError::input(anyhow::anyhow!(
            "the PARM artifact's corners use other wedges than the cut of the XFLD artifact's seams"
        )));
    }
    for w in &g.warnings {
        note(&format!("integer-grid: warning: {w}"));
        run.diagnose(format!("warning: {w}"));
    }
    let payload = crate::artifact::to_payload(&g, param.metrics.mean_distortion);
    let m = &g.metrics;
    note(&format!(
        "integer-grid: {:.0} quads ({:.0} requested, {} attempt{}), scale {:.4}; {} cones, {} chains integral \
         (deviation {:.1e} / {:.1e}); distortion mean {:.4} (seamless {:.4}), {} flipped, min det J {:.2e}; \
         {} iterations, {} repair rounds",
        g.achieved_quads,
        g.requested_quads,
        g.attempts.len(),
        if g.attempts.len() == 1 { "" } else { "s" },
        g.scale,
        g.cones.len(),
        g.transitions.len(),
        g.max_cone_deviation,
        g.max_translation_deviation,
        m.mean_distortion,
        param.metrics.mean_distortion,
        m.flipped,
        m.min_det,
        g.refined.iterations,
        g.refined.repair_rounds,
    ));
    Ok(payload)
}

fn density_json(d: Density) -> serde_json::Value {
    match d {
        Density::Quads(n) => serde_json::json!({ "quads": n }),
        Density::Edge(h) => serde_json::json!({ "edge": h }),
        Density::Default => serde_json::json!("default"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Failures of ours are never exit code 2; no valid map on valid input is numerical.
    #[test]
    fn internal_failures_are_not_invalid_input() {
        assert_eq!(GridError::Internal("x".into()).failure(), Failure::Internal);
        let e = GridError::NoValidMap {
            attempts: 3,
            quads: 10.0,
            last: "x".into(),
        };
        assert_eq!(e.failure(), Failure::Numerical);
        let e = GridError::Seams(SeamlessError::Gauge {
            component: incflat_mesh::ComponentId(0),
        });
        assert_eq!(e.failure(), Failure::Internal);
        let e = GridError::TooCoarse {
            option: "--quads",
            requested: 3.0,
            why: "x".into(),
            minimum: "--quads 8".into(),
        };
        assert_eq!(e.failure(), Failure::InvalidInput);
    }
}
