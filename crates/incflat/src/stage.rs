//! The files of `incflat run MESH -o DIR`: the exports `make run` (and `make
//! grid`, `make quads`) write, from a [`Parametrization`] in memory, with the
//! same bytes (`param.obj`, `param.glb`, `repair.json`; `grid.obj`,
//! `grid.glb`; `quads.obj`, `quads.glb`, `quads.map.json`), plus
//! `stats.json` ([`Stats`](crate::Stats), cones and repairs).

use std::path::{Path, PathBuf};

use crate::{Error, Parametrization};

/// Writes the exports of `p` into `dir` (created if missing); returns the
/// files written, in order. Each file is written atomically; prints nothing.
pub fn write_outputs(p: &Parametrization, dir: &Path) -> Result<Vec<PathBuf>, Error> {
    incflat_stage::quietly(true, || write_all(p, dir))
}

fn write_all(p: &Parametrization, dir: &Path) -> Result<Vec<PathBuf>, Error> {
    let io = |e| Error::of("incflat", e);
    std::fs::create_dir_all(dir).map_err(|e| {
        Error::of(
            "incflat",
            incflat_stage::StageError::new(incflat_stage::Failure::Io, e)
                .context(format!("creating `{}`", dir.display())),
        )
    })?;
    let a = &p.artifacts;
    let m = &a.mesh;
    let mut written = Vec::new();
    let mut out = |name: &str| {
        let path = dir.join(name);
        written.push(path.clone());
        path
    };
    let header = mesh_io::stage::param_header(m, &a.param);
    mesh_io::stage::write_obj_file(&out("param.obj"), m, &p.uvs, &p.face_uvs, &header).map_err(io)?;
    mesh_io::stage::write_glb_file(&out("param.glb"), m, &p.uvs, &p.face_uvs).map_err(io)?;
    let repair = out("repair.json");
    incflat_stage::write_file(&repair, mesh_io::write_obj::repair_map_json(m).as_bytes()).map_err(io)?;
    if let (Some(g), Some(grid)) = (&p.grid, &a.grid) {
        let header = mesh_io::stage::grid_header(m, grid);
        mesh_io::stage::write_obj_file(&out("grid.obj"), m, &g.uvs, &g.face_uvs, &header).map_err(io)?;
        mesh_io::stage::write_glb_file(&out("grid.glb"), m, &g.uvs, &g.face_uvs).map_err(io)?;
    }
    if let Some(q) = &a.quads {
        let (obj, glb, map) = (out("quads.obj"), out("quads.glb"), out("quads.map.json"));
        mesh_io::stage::write_quads(q, Some(&obj), Some(&glb), Some(&map)).map_err(io)?;
    }
    let stats = out("stats.json");
    let doc = serde_json::json!({
        "format": "incflat stats v1",
        "mesh": m.source.file_name,
        "stats": p.stats,
        "cones": p.cones,
        "repairs": p.repairs,
        "grid": p.grid.as_ref().map(|g| serde_json::json!({
            "scale": g.scale, "requested_quads": g.requested_quads, "achieved_quads": g.achieved_quads,
            "mean_distortion": g.mean_distortion, "flipped": g.flipped, "cones": g.cones,
        })),
        "quads": p.quads.as_ref().map(|q| serde_json::json!({
            "quads": q.quads.len(), "vertices": q.positions.len(), "irregular": q.irregular.len(),
            "edge_length": q.edge_length,
        })),
    });
    let text = serde_json::to_string_pretty(&doc).map_err(|e| Error::internal("incflat", e.to_string()))?;
    incflat_stage::write_file(&stats, text.as_bytes()).map_err(io)?;
    Ok(written)
}
