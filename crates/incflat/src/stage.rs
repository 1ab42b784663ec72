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
            incflat_stage::StageError::io(e).context(format!("creating `{}`", dir.display())),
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
        "diagnostics": p.diagnostics,
        "grid": p.grid.as_ref().map(|g| serde_json::json!({
            "scale": g.scale, "requested_quads": g.requested_quads, "achieved_quads": g.achieved_quads,
            "mean_distortion": g.mean_distortion, "flipped": g.flipped, "cones": g.cones,
        })),
        "quads": p.quads.as_ref().map(|q| serde_json::json!({
            "quads": q.quads.len(), "vertices": q.positions.len(), "irregular": q.irregular.len(),
            "edge_length": q.edge_length,
        })),
    });
    incflat_stage::write_json(&stats, &doc).map_err(io)?;
    Ok(written)
}

/// Parametrize a mesh (OBJ, OFF, PLY, glTF/GLB) and write its exports
/// into a directory: param.obj (per-corner `vt`), param.glb
/// (`TEXCOORD_0`), repair.json and stats.json; with --grid also grid.obj
/// and grid.glb, with --quads also quads.obj, quads.glb and
/// quads.map.json. Nothing is written when a stage fails.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The input mesh.
    mesh: PathBuf,
    /// The output directory (created if missing).
    #[arg(short, long)]
    out_dir: PathBuf,
    /// Cones of another method in place of flattening and rounding
    /// (our JSON, *_Th_hat, Directional .sings or .rawfield).
    #[arg(long)]
    cones: Option<PathBuf>,
    /// Merge vertices with exactly equal positions at import.
    #[arg(long)]
    weld: bool,
    /// Reject non-manifold and non-orientable input instead of repairing it.
    #[arg(long)]
    strict: bool,
    /// Reject zero-area faces instead of reporting them.
    #[arg(long)]
    reject_zero_area: bool,
    /// Also the integer-grid map (grid.obj, grid.glb).
    #[arg(long)]
    grid: bool,
    /// Also the quad mesh (quads.obj, quads.glb, quads.map.json); implies --grid.
    #[arg(long)]
    quads: bool,
    /// Grid density: about this many quads (default max(4000, 400 per cone)).
    #[arg(long, conflicts_with = "edge")]
    grid_quads: Option<f64>,
    /// Grid density: quad edges of about this length (mesh units).
    #[arg(long)]
    edge: Option<f64>,
    /// cone-flatten's TOML config (config/cone-flatten.toml; defaults when absent).
    #[arg(long)]
    flatten_config: Option<PathBuf>,
    /// cone-round's TOML config.
    #[arg(long)]
    round_config: Option<PathBuf>,
    /// arap-global's TOML config.
    #[arg(long)]
    arap_config: Option<PathBuf>,
    /// integer-grid's TOML config.
    #[arg(long)]
    grid_config: Option<PathBuf>,
    /// Print nothing but errors (by default each stage prints its summary line).
    #[arg(short, long)]
    quiet: bool,
}

/// `incflat run`: the options, the pipeline, the files, and the summary on
/// stderr (unless `--quiet`).
pub fn run(a: &RunArgs) -> Result<(), Error> {
    let cfg = |e| Error::from_stage("incflat", e);
    let mut o = crate::Options {
        flatten: incflat_stage::load_config(a.flatten_config.as_deref()).map_err(cfg)?,
        round: incflat_stage::load_config(a.round_config.as_deref()).map_err(cfg)?,
        arap: incflat_stage::load_config(a.arap_config.as_deref()).map_err(cfg)?,
        quads: a.quads,
        verbose: !a.quiet,
        ..Default::default()
    };
    o.clean.weld = a.weld;
    o.clean.strict = a.strict;
    o.clean.reject_zero_area = a.reject_zero_area;
    if let Some(path) = &a.cones {
        o.cones = Some(crate::ExternalCones::read(path)?);
    }
    if a.grid || a.quads || a.grid_quads.is_some() || a.edge.is_some() || a.grid_config.is_some() {
        o.grid = Some(crate::GridOptions {
            density: incflat_stage::Density::from_options(a.grid_quads, a.edge).map_err(cfg)?,
            config: incflat_stage::load_config(a.grid_config.as_deref()).map_err(cfg)?,
        });
    }
    let p = crate::parametrize_file(&a.mesh, &o)?;
    let files = write_outputs(&p, &a.out_dir)?;
    if !a.quiet {
        let s = &p.stats;
        let total: f64 = s.seconds.iter().map(|(_, t)| t).sum();
        incflat_stage::note(&format!(
            "incflat: {} vertices, {} faces: {} cones, {} seam edges; mean distortion {:.4}, max {:.3}, {} flipped; \
             {:.2} s",
            s.n_vertices, s.n_faces, s.n_cones, s.n_seam_edges, s.mean_distortion, s.max_distortion, s.flipped, total
        ));
        for f in files {
            incflat_stage::note(&format!("incflat: wrote {}", f.display()));
        }
    }
    Ok(())
}
