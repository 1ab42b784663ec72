//! The `quad-extract` binary's glue (the only module here that reads or
//! writes files, through `incflat-stage`): MESH + GRID in, QUAD out; and the
//! exit-code class of [`ExtractError`].

use std::path::Path;

use incflat_artifact::grid::Grid;
use incflat_artifact::quads::{self as dto, mean_p95};
use incflat_mesh::VertexId;
use incflat_stage::{note, Failing, Failure, Run, StageError};

use crate::fixed::GridMap;
use crate::{extract, ExtractError, QuadMesh};

impl Failing for ExtractError {
    fn failure(&self) -> Failure {
        match self {
            ExtractError::Mismatch(_) | ExtractError::Boundary(_) => Failure::InvalidInput,
            // The GRID artifact is ours: a map that is not integral or does
            // not close into quads is our bug, not the user's input.
            ExtractError::NotIntegral(_) | ExtractError::Inconsistent(_) => Failure::Internal,
        }
    }
}

/// The QUAD payload of an extracted mesh.
pub fn to_payload(q: &QuadMesh, source_file: &str, edge_length: f64, requested_quads: f64) -> dto::Quads {
    dto::v1::Quads {
        source_file: source_file.to_string(),
        positions: q.positions.clone(),
        sources: q
            .sources
            .iter()
            .map(|s| dto::v1::Source {
                kind: s.kind,
                element: s.element,
                face: s.face.0,
                bary: s.bary,
            })
            .collect(),
        quads: q.quads.clone(),
        quad_uv: q.quad_uv.clone(),
        distortion: q.distortion.clone(),
        irregular: q
            .irregular
            .iter()
            .map(|i| dto::v1::Irregular {
                vertex: i.vertex,
                valence: i.valence,
                cone: i.cone.0,
            })
            .collect(),
        edge_length,
        requested_quads,
        fixed_point_bits: q.bits,
    }
}

/// Extracts the quad mesh of the GRID artifact at `grid`; writes QUAD.
pub fn run(mesh: &Path, grid: &Path, output: &Path) -> Result<(), StageError> {
    let mut run = Run::new("quad-extract", env!("CARGO_PKG_VERSION"));
    let (mesh_art, loaded) = mesh_io::read_mesh(&mut run, mesh)?;
    let grid_art = run.input::<Grid>(grid, "grid")?;
    let payload = compute(&mesh_art.payload.source.file_name, &loaded, &grid_art.payload)
        .map_err(|e| e.context(format!("extracting quads from `{}`", grid.display())))?;
    run.write(output, &serde_json::json!({}), &payload)
}

/// The QUAD payload of a loaded mesh (`source_file`: its input file's name)
/// and its GRID payload; prints the summary. What [`run`] writes, without
/// files (the `incflat` facade calls it in memory).
pub fn compute(
    source_file: &str,
    loaded: &mesh_io::LoadedMesh,
    g: &incflat_artifact::grid::v1::Grid,
) -> Result<dto::Quads, StageError> {
    if !(g.scale.is_finite() && g.scale > 0.0) {
        return Err(StageError::input(anyhow::anyhow!(
            "the GRID artifact's scale is {}, not a positive number",
            g.scale
        )));
    }
    let cones: Vec<(VertexId, i32)> = g.cones.iter().map(|c| (VertexId(c.vertex), c.k)).collect();
    let map = GridMap {
        uvs: &g.uvs,
        corner_uv: &g.corner_uv,
        cones: &cones,
    };
    let edge_length = 1.0 / g.scale;
    let q = extract(&loaded.mesh, &loaded.positions, &map, edge_length).map_err(StageError::from)?;
    let payload = to_payload(&q, source_file, edge_length, g.requested_quads);
    let (mean, p95) = mean_p95(&q.distortion);
    let mut val: Vec<u32> = q.irregular.iter().map(|i| i.valence).collect();
    val.sort_unstable();
    let count = |v: u32| val.iter().filter(|&&x| x == v).count();
    note(&format!(
        "quad-extract: {} quads ({:.0} requested), {} vertices, {} irregular (valence 3: {}, 5: {}, other: {}) = the cones, \
         {} relaxed; distortion mean {:.4}, p95 {:.4}",
        q.quads.len(),
        g.requested_quads,
        q.positions.len(),
        q.irregular.len(),
        count(3),
        count(5),
        val.len() - count(3) - count(5),
        q.relaxed,
        mean,
        p95
    ));
    Ok(payload)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grid that does not close is our bug (exit 1), never invalid input.
    #[test]
    fn internal_failures_are_not_invalid_input() {
        assert_eq!(ExtractError::Inconsistent("x".into()).failure(), Failure::Internal);
        assert_eq!(ExtractError::NotIntegral("x".into()).failure(), Failure::Internal);
        assert_eq!(ExtractError::Boundary("x".into()).failure(), Failure::InvalidInput);
    }
}
