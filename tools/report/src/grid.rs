//! The integer-grid map's part of the report: the mesh with the grid lines
//! through its grid UVs (continuous across every seam when the map is valid),
//! its distortion, and the UV layout with the integer lattice and the cones.

use std::path::Path;

use incflat_artifact::{grid::Grid, mesh::Mesh};
use incflat_mesh::ManifoldMesh;
use incflat_stage::StageError;

use crate::render::{self, Fill, Scene, VIEWS};

/// One picture: file name, caption, PNG bytes.
pub(crate) type Image = (String, String, Vec<u8>);

/// Renders the grid pictures into `out_dir` (the caller checked the GRID
/// artifact against the mesh).
pub(crate) fn images(
    out_dir: &Path,
    mesh: &ManifoldMesh,
    m: &Mesh,
    g: &Grid,
    cones: &[(u32, i32)],
    size: u32,
) -> Result<Vec<Image>, StageError> {
    let png = crate::report::png;
    let corner_uv: Vec<[f64; 2]> = g.corner_uv.iter().map(|&w| g.uvs[w as usize]).collect();
    let scene = Scene {
        positions: &m.positions,
        faces: &m.faces,
        corner_uv: &corner_uv,
        cones,
        closed: m.components.iter().all(|c| c.n_boundary_loops == 0),
    };
    let heat: Vec<[u8; 3]> = g.distortion.iter().map(|&d| render::heat(d, 0.5)).collect();
    let mut out = Vec::new();
    for view in &VIEWS {
        let name = format!("grid_{}.png", view.name);
        let bytes = png(
            &out_dir.join(&name),
            render::render(&scene, view, &Fill::GridLines, size, 1.0),
        )?;
        out.push((
            name,
            format!(
                "integer-grid map, {} view: the lines u, v in Z ({:.0} quads; continuous across every seam)",
                view.name, g.achieved_quads
            ),
            bytes,
        ));
    }
    let view = &VIEWS[0];
    let name = "grid_distortion_front.png".to_string();
    let bytes = png(
        &out_dir.join(&name),
        render::render(&scene, view, &Fill::PerFace(&heat), size, 1.0),
    )?;
    out.push((
        name,
        "integer-grid map's distortion 0 (blue) to 0.5 (red), front view".into(),
        bytes,
    ));
    // The layout: cut edges from the grid map's own corners, cones at every corner.
    let (seams, boundary) = crate::report::cut_edges(mesh, &g.corner_uv);
    let kind: std::collections::BTreeMap<u32, i32> = cones.iter().copied().collect();
    let cone_uvs: Vec<([f64; 2], i32)> = (0..corner_uv.len())
        .filter_map(|c| kind.get(&m.faces[c / 3][c % 3]).map(|&k| (corner_uv[c], k)))
        .collect();
    let bytes = png(
        &out_dir.join("grid_uv.png"),
        render::uv_layout_with(&corner_uv, &heat, (&seams, &boundary), Some(&cone_uvs), 2 * size),
    )?;
    out.push((
        "grid_uv.png".into(),
        "integer-grid map's UV layout with the integer lattice; seams red, cones on lattice points".into(),
        bytes,
    ));
    Ok(out)
}

/// The metrics table's rows for the grid map.
pub(crate) fn rows(g: &Grid) -> Vec<(&'static str, String)> {
    let mt = &g.metrics;
    let mut rows = vec![
        (
            "integer-grid map",
            format!(
                "{:.0} quads ({:.0} requested, {} attempt{}), scale {:.4} grid units per mesh unit",
                g.achieved_quads,
                g.requested_quads,
                g.attempts.len(),
                if g.attempts.len() == 1 { "" } else { "s" },
                g.scale
            ),
        ),
        (
            "integer-grid: integrality",
            format!(
                "{} chains with integer translations (largest deviation {:.1e}), {} cones on integer points ({:.1e})",
                g.transitions.len(),
                g.max_translation_deviation,
                g.cones.len(),
                g.max_cone_deviation
            ),
        ),
        (
            "integer-grid: mean distortion",
            format!(
                "{:.4} (seamless map of the same cones {:.4}); {} flipped, min det J {:.2e}",
                mt.mean_distortion, g.seamless_mean_distortion, mt.flipped, mt.min_det
            ),
        ),
    ];
    for w in &g.warnings {
        rows.push(("integer-grid: warning", w.clone()));
    }
    rows
}
