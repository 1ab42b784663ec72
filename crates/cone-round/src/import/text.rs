//! The line-based formats: Directional `.sings` and ConformalIdealDelaunay `*_Th_hat`.

use std::collections::BTreeMap;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

use incflat_mesh::{Idx, VertexId};

use super::{
    text_lines, trim_trailing_blank, ConeSource, Ctx, Entry, ImportError, ImportedCones, Location, ANGLE_TOLERANCE,
};

fn malformed(line: usize, text: &str, expected: &str) -> ImportError {
    ImportError::Malformed {
        at: Location::Line(line),
        text: text.trim_end().to_string(),
        expected: expected.to_string(),
    }
}

/// Two whitespace-separated integers, or `None`.
fn two_ints(line: &str) -> Option<(i64, i64)> {
    let mut it = line.split_whitespace();
    let a = it.next()?.parse().ok()?;
    let b = it.next()?.parse().ok()?;
    if it.next().is_some() {
        return None;
    }
    Some((a, b))
}

/// Parses a `.sings` file: `N count`, then `count` lines `vertex index`;
/// `k = 4 index / N` must be an integer.
pub(super) fn parse_sings(bytes: &[u8]) -> Result<Vec<Entry>, ImportError> {
    let lines = trim_trailing_blank(text_lines(bytes)?);
    let Some(&(l0, header)) = lines.first() else {
        return Err(malformed(1, "", "expected a header `N count`, the file is empty"));
    };
    let (n, count) = two_ints(header).ok_or_else(|| malformed(l0, header, "expected a header `N count`"))?;
    let n = u32::try_from(n).ok().filter(|&n| n >= 1).ok_or_else(|| {
        malformed(
            l0,
            header,
            "N (the field's number of directions) must be a positive integer",
        )
    })?;
    let count =
        usize::try_from(count).map_err(|_| malformed(l0, header, "the singularity count must not be negative"))?;
    // The header's count is untrusted: never allocate more than the file holds.
    let mut entries = Vec::with_capacity(count.min(lines.len()));
    for &(ln, line) in &lines[1..] {
        let (vertex, index) = two_ints(line)
            .ok_or_else(|| malformed(ln, line, "expected two integers `vertex index` separated by whitespace"))?;
        let at = Location::Line(ln);
        let four_i = index
            .checked_mul(4)
            .ok_or(ImportError::NonIntegerIndex { at, vertex, index, n })?;
        if four_i % i64::from(n) != 0 {
            return Err(ImportError::NonIntegerIndex { at, vertex, index, n });
        }
        entries.push(Entry {
            at,
            vertex,
            k: four_i / i64::from(n),
        });
    }
    if entries.len() != count {
        return Err(ImportError::WrongEntryCount {
            declared: count,
            found: entries.len(),
        });
    }
    Ok(entries)
}

/// Imports a `*_Th_hat` file: one target angle per input vertex.
pub(super) fn import_th_hat(bytes: &[u8], ctx: &Ctx<'_>) -> Result<ImportedCones, ImportError> {
    let lines = trim_trailing_blank(text_lines(bytes)?);
    if lines.len() != ctx.vertex_of_input.len() {
        return Err(ImportError::WrongLineCount {
            expected: ctx.vertex_of_input.len(),
            found: lines.len(),
        });
    }
    // Per mesh vertex: (line, input vertex, angle) of its first entry.
    let mut seen: Vec<Option<(usize, u32, f64)>> = vec![None; ctx.mesh.n_vertices()];
    let mut cones = Vec::new();
    let mut boundary_targets = Vec::new();
    let mut n_dropped_flat = 0usize;
    for (iv, &(ln, line)) in lines.iter().enumerate() {
        let at = Location::Line(ln);
        let mut toks = line.split_whitespace();
        let angle: f64 = match (toks.next().map(str::parse::<f64>), toks.next()) {
            (Some(Ok(a)), None) => a,
            _ => return Err(malformed(ln, line, "expected one number: the target angle in radians")),
        };
        let iv = iv as u32; // lines.len() == vertex_of_input.len() <= u32::MAX + 1
        if !angle.is_finite() || angle <= 0.0 {
            return Err(ImportError::BadValue {
                at,
                message: format!("vertex {iv}: target angle {angle} must be a positive finite number"),
            });
        }
        let mv = ctx.vertex_of_input[iv as usize];
        if mv == u32::MAX || mv as usize >= ctx.mesh.n_vertices() {
            if (angle - TAU).abs() <= ANGLE_TOLERANCE {
                n_dropped_flat += 1;
                continue;
            }
            return Err(ImportError::DroppedVertex { at, vertex: iv });
        }
        let v = VertexId(mv);
        if let Some((l0, iv0, a0)) = seen[v.idx()] {
            if (a0 - angle).abs() <= ANGLE_TOLERANCE {
                continue; // welded duplicate with the same target
            }
            return Err(ImportError::DuplicateVertex {
                at,
                vertex: iv,
                first: Location::Line(l0),
                first_vertex: iv0,
                welded: true,
            });
        }
        seen[v.idx()] = Some((ln, iv, angle));
        if ctx.mesh.is_boundary_vertex(v) {
            boundary_targets.push((v, angle));
            continue;
        }
        let k_approx = (TAU - angle) / FRAC_PI_2;
        let k = k_approx.round();
        if (TAU - angle - k * FRAC_PI_2).abs() > ANGLE_TOLERANCE {
            return Err(ImportError::NotQuarterMultiple {
                at,
                vertex: iv,
                angle,
                k_approx,
            });
        }
        // angle > 0 and k integral within tolerance imply k <= 3 up to rounding.
        if k >= 4.0 {
            return Err(ImportError::NonPositiveConeAngle {
                at,
                vertex: iv,
                k: k as i64,
            });
        }
        if k != 0.0 {
            cones.push((v, k as i32));
        }
    }
    let mut notes = vec![format!(
        "{} interior cones and {} boundary targets from a Th_hat file",
        cones.len(),
        boundary_targets.len()
    )];
    if !boundary_targets.is_empty() {
        // Boundary "geodesic curvature index" k_b = (pi - angle) / (pi/2): reported, not required integral.
        let mut hist: BTreeMap<i64, usize> = BTreeMap::new();
        let mut n_frac = 0usize;
        for &(_, a) in &boundary_targets {
            let kb = (PI - a) / FRAC_PI_2;
            if (PI - a - kb.round() * FRAC_PI_2).abs() <= ANGLE_TOLERANCE {
                *hist.entry(kb.round() as i64).or_default() += 1;
            } else {
                n_frac += 1;
            }
        }
        let h = hist
            .iter()
            .map(|(k, n)| format!("k_b = {k} x{n}"))
            .collect::<Vec<_>>()
            .join(", ");
        notes.push(format!(
            "boundary targets, k_b = (pi - angle)/(pi/2): {} integral ({h}), {n_frac} not integral",
            boundary_targets.len() - n_frac
        ));
    }
    if n_dropped_flat > 0 {
        notes.push(format!(
            "{n_dropped_flat} flat entries (2*pi) of vertices dropped while cleaning were ignored"
        ));
    }
    Ok(ImportedCones {
        cones,
        boundary_targets,
        source: ConeSource::ThHat,
        notes,
    })
}
