//! `incflat-report`: pictures and one self-contained HTML page of a
//! parametrization (MESH + CONE + PARM, optionally CAND for the flattening
//! history).

mod plots;
mod render;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use base64::Engine as _;
use clap::Parser;
use incflat_artifact::{candidates::Candidates, cones::Cones, mesh::Mesh, param::Param};
use incflat_mesh::{HalfedgeId, ManifoldMesh};
use incflat_stage::{note, StageError};
use plotters::style::RGBColor;

use render::{Fill, Scene, VIEWS};

/// Pictures of a parametrization and an HTML page that shows them.
///
/// Writes into the output folder: `checker_<view>.png` (the mesh textured with
/// a checkerboard through its UVs, cones marked red for positive and blue for
/// negative curvature), `distortion_<view>.png` (faces coloured by
/// min_R ||J - R|| from 0, blue, to 0.5, red), `uv.png` (the UV layout coloured
/// by distortion, seams red, mesh boundary black), `histogram.png` (distortion
/// histogram, fraction below 0.2), `history.png` (flattening: |Omega|,
/// unflattened vertices and energy per step; rounding energy per step; ARAP
/// energy per iteration), and `index.html` with every picture embedded and the
/// metrics table. Files are written atomically.
///
/// Exit codes: 0 success; 1 I/O error; 2 invalid input (bad or mismatched
/// artifacts).
#[derive(Parser)]
#[command(version, about, long_about)]
struct Args {
    /// The MESH artifact.
    #[arg(long)]
    mesh: PathBuf,
    /// The CONE artifact of the same mesh.
    #[arg(long)]
    cones: PathBuf,
    /// The PARM artifact of the same mesh.
    #[arg(long)]
    param: PathBuf,
    /// The CAND artifact (flattening history); omitted for imported cones.
    #[arg(long)]
    candidates: Option<PathBuf>,
    /// Output folder.
    #[arg(short, long)]
    out_dir: PathBuf,
    /// Render size in pixels.
    #[arg(long, default_value_t = 640)]
    size: u32,
}

fn main() -> ExitCode {
    let args = Args::parse();
    incflat_stage::run(|| report(&args))
}

fn bad(msg: String) -> StageError {
    StageError::input(anyhow::anyhow!(msg))
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), StageError> {
    incflat_artifact::write_atomic(path, bytes).map_err(StageError::from)
}

fn png(path: &Path, pix: Option<tiny_skia::Pixmap>) -> Result<Vec<u8>, StageError> {
    let pix = pix.ok_or_else(|| StageError::other(anyhow::anyhow!("render of `{}` failed", path.display())))?;
    let bytes = pix
        .encode_png()
        .map_err(|e| StageError::other(e).context(format!("encoding `{}`", path.display())))?;
    write(path, &bytes)?;
    Ok(bytes)
}

/// Renders a plotters chart into a temporary file next to `path`, then moves it
/// into place (plotters writes the file itself).
fn chart(path: &Path, draw: impl FnOnce(&Path) -> Result<(), String>) -> Result<Vec<u8>, StageError> {
    let tmp = path.with_extension("tmp.png");
    draw(&tmp).map_err(|e| StageError::other(anyhow::anyhow!("chart `{}`: {e}", path.display())))?;
    let bytes =
        std::fs::read(&tmp).map_err(|e| StageError::other(e).context(format!("reading `{}`", tmp.display())))?;
    let _ = std::fs::remove_file(&tmp);
    write(path, &bytes)?;
    Ok(bytes)
}

fn report(args: &Args) -> Result<(), StageError> {
    let (m, _) = incflat_stage::read_input::<Mesh>(&args.mesh, "mesh")?;
    let digest = m.payload_digest;
    let (k, _) = incflat_stage::read_input_for_mesh::<Cones>(&args.cones, "cones", &digest)?;
    let (p, _) = incflat_stage::read_input_for_mesh::<Param>(&args.param, "param", &digest)?;
    let cand = match &args.candidates {
        Some(c) => Some(incflat_stage::read_input_for_mesh::<Candidates>(c, "candidates", &digest)?.0),
        None => None,
    };
    let (m, k, p) = (&m.payload, &k.payload, &p.payload);
    let loaded = mesh_io::from_artifact(m)
        .map_err(|e| StageError::input(e).context(format!("loading `{}`", args.mesh.display())))?;
    let nf = m.faces.len();
    if p.corner_uv.len() != 3 * nf || p.distortion.len() != nf {
        return Err(bad(format!(
            "`{}` has {} corner UVs and {} distortions for {nf} faces",
            args.param.display(),
            p.corner_uv.len(),
            p.distortion.len()
        )));
    }
    if let Some(c) = p.corner_uv.iter().position(|&w| w as usize >= p.uvs.len()) {
        return Err(bad(format!("`{}`: corner {c} has no UV", args.param.display())));
    }
    if let Some(c) = k.cones.iter().find(|c| c.vertex as usize >= m.positions.len()) {
        return Err(bad(format!(
            "`{}`: cone vertex {} out of range",
            args.cones.display(),
            c.vertex
        )));
    }
    std::fs::create_dir_all(&args.out_dir)
        .map_err(|e| StageError::other(e).context(format!("creating `{}`", args.out_dir.display())))?;
    let corner_uv: Vec<[f64; 2]> = p.corner_uv.iter().map(|&w| p.uvs[w as usize]).collect();
    let cones: Vec<(u32, i32)> = k.cones.iter().map(|c| (c.vertex, c.k)).collect();
    let scene = Scene {
        positions: &m.positions,
        faces: &m.faces,
        corner_uv: &corner_uv,
        cones: &cones,
        closed: m.components.iter().all(|c| c.n_boundary_loops == 0),
    };
    // About 40 checks along the UV bounding box's larger side.
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for t in &corner_uv {
        lo = [lo[0].min(t[0]), lo[1].min(t[1])];
        hi = [hi[0].max(t[0]), hi[1].max(t[1])];
    }
    let uv_extent = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-300);
    let checks_per_unit = 40.0 / uv_extent;
    let heat: Vec<[u8; 3]> = p.distortion.iter().map(|&d| render::heat(d, 0.5)).collect();
    let mut images: Vec<(String, String, Vec<u8>)> = Vec::new();
    for view in &VIEWS {
        let name = format!("checker_{}.png", view.name);
        let bytes = png(
            &args.out_dir.join(&name),
            render::render(&scene, view, &Fill::Checker, args.size, checks_per_unit),
        )?;
        images.push((
            name,
            format!("checkerboard, {} view (cones: red k > 0, blue k < 0)", view.name),
            bytes,
        ));
    }
    for view in &VIEWS {
        let name = format!("distortion_{}.png", view.name);
        let bytes = png(
            &args.out_dir.join(&name),
            render::render(&scene, view, &Fill::PerFace(&heat), args.size, checks_per_unit),
        )?;
        images.push((
            name,
            format!("distortion 0 (blue) to 0.5 (red), {} view", view.name),
            bytes,
        ));
    }
    let (seams, boundary) = cut_edges(&loaded.mesh, &p.corner_uv);
    let bytes = png(
        &args.out_dir.join("uv.png"),
        render::uv_layout(&corner_uv, &heat, &seams, &boundary, 2 * args.size),
    )?;
    images.push((
        "uv.png".into(),
        "UV layout coloured by distortion; seams red, mesh boundary black".into(),
        bytes,
    ));
    let bytes = chart(&args.out_dir.join("histogram.png"), |path| {
        plots::histogram(path, &p.distortion)
    })?;
    images.push((
        "histogram.png".into(),
        "distortion histogram (paper figure 17)".into(),
        bytes,
    ));
    let panels = history_panels(cand.as_ref().map(|c| &c.payload), k, p);
    let bytes = chart(&args.out_dir.join("history.png"), |path| {
        plots::history(path, "step", &panels)
    })?;
    images.push((
        "history.png".into(),
        "flattening, rounding and ARAP history".into(),
        bytes,
    ));
    let html = page(m, k, p, cand.as_ref().map(|c| &c.payload), &images);
    let index = args.out_dir.join("index.html");
    write(&index, html.as_bytes())?;
    note(&format!("incflat-report: wrote {}", index.display()));
    Ok(())
}

/// Cut edges as corner pairs: seam edges (both copies) and boundary edges.
/// An interior edge is a seam when its two faces' corners at an endpoint use
/// different UVs.
/// Edges as pairs of corner indices.
type CornerEdges = Vec<(usize, usize)>;

fn cut_edges(mesh: &ManifoldMesh, corner_uv: &[u32]) -> (CornerEdges, CornerEdges) {
    let (mut seams, mut boundary) = (Vec::new(), Vec::new());
    let corners =
        |h: HalfedgeId| -> (usize, usize) { (mesh.tail_corner(h).index(), mesh.tail_corner(mesh.next(h)).index()) };
    for e in mesh.edges() {
        let h = mesh.edge_halfedge(e);
        if mesh.face(h).is_none() || mesh.face(h.twin()).is_none() {
            let hh = if mesh.face(h).is_some() { h } else { h.twin() };
            boundary.push(corners(hh));
            continue;
        }
        let (a0, b0) = corners(h);
        let (b1, a1) = corners(h.twin());
        if corner_uv[a0] != corner_uv[a1] || corner_uv[b0] != corner_uv[b1] {
            seams.push((a0, b0));
            seams.push((b1, a1));
        }
    }
    (seams, boundary)
}

fn history_panels(cand: Option<&Candidates>, k: &Cones, p: &Param) -> Vec<plots::Panel> {
    let mut panels = Vec::new();
    if let Some(c) = cand {
        // Component 0 (the largest) when there are several.
        let steps: Vec<_> = c.history.iter().filter(|s| s.component == 0).collect();
        let xs = |f: &dyn Fn(&incflat_artifact::candidates::v1::Step) -> f64| -> Vec<(f64, f64)> {
            steps.iter().enumerate().map(|(i, s)| (i as f64, f(s))).collect()
        };
        panels.push(plots::Panel {
            title: "flattening: flattened (|Omega|) and unflattened vertices per solve".into(),
            y_label: "vertices".into(),
            series: vec![
                (
                    "|Omega| (flattened)".into(),
                    RGBColor(69, 117, 180),
                    xs(&|s| s.n_flattened as f64),
                ),
                (
                    "unflattened".into(),
                    RGBColor(215, 48, 39),
                    xs(&|s| s.n_unflattened as f64),
                ),
            ],
            log_y: false,
        });
        panels.push(plots::Panel {
            title: "flattening: energy sum A phi^2 per solve".into(),
            y_label: "log10 energy".into(),
            series: vec![("energy".into(), RGBColor(40, 40, 40), xs(&|s| s.energy))],
            log_y: true,
        });
    }
    if !k.rounding.is_empty() {
        let mut series = vec![(
            "energy".into(),
            RGBColor(120, 60, 160),
            k.rounding
                .iter()
                .enumerate()
                .map(|(i, s)| (i as f64, s.energy))
                .collect::<Vec<_>>(),
        )];
        // Cone relocation (after the greedy steps) lowers the energy further.
        let last = k.rounding[k.rounding.len() - 1].energy;
        let fin: f64 = k.components.iter().map(|c| c.energy).sum();
        if k.components.len() == 1 && fin < last * (1.0 - 1e-9) {
            let n = k.rounding.len() as f64;
            series.push((
                "after cone relocation".into(),
                RGBColor(200, 90, 20),
                vec![(n - 1.0, last), (n, fin)],
            ));
        }
        panels.push(plots::Panel {
            title: "rounding: energy sum A phi^2 after each rounded cone".into(),
            y_label: "log10 energy".into(),
            series,
            log_y: true,
        });
    }
    panels.push(plots::Panel {
        title: format!("ARAP ({} start): energy per iteration", p.init),
        y_label: "log10 energy".into(),
        series: vec![(
            "ARAP energy".into(),
            RGBColor(30, 130, 70),
            p.energy_history
                .iter()
                .enumerate()
                .map(|(i, &e)| (i as f64, e))
                .collect(),
        )],
        log_y: true,
    });
    panels
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

fn page(m: &Mesh, k: &Cones, p: &Param, cand: Option<&Candidates>, images: &[(String, String, Vec<u8>)]) -> String {
    let mt = &p.metrics;
    let name = esc(&m.source.file_name);
    let genus: Vec<String> = m.components.iter().map(|c| c.genus.to_string()).collect();
    let loops: u64 = m.components.iter().map(|c| c.n_boundary_loops).sum();
    let (pos, neg) = (
        k.cones.iter().filter(|c| c.k > 0).count(),
        k.cones.iter().filter(|c| c.k < 0).count(),
    );
    let mut rows: Vec<(&str, String)> = vec![
        (
            "mesh",
            format!("{name}: {} vertices, {} faces", m.positions.len(), m.faces.len()),
        ),
        (
            "topology",
            format!(
                "{} component(s), genus {}, {loops} boundary loop(s)",
                m.components.len(),
                genus.join(", ")
            ),
        ),
    ];
    if let Some(c) = cand {
        rows.push(("cone candidates (flattening)", c.candidates.len().to_string()));
    }
    rows.extend([
        (
            "cones",
            format!(
                "{} ({pos} with k > 0, {neg} with k < 0), origin {}",
                k.cones.len(),
                esc(&k.origin)
            ),
        ),
        (
            "seam edges / length",
            format!("{} / {:.6}", mt.n_seam_edges, mt.seam_length),
        ),
        (
            "ARAP",
            format!(
                "{} start, {} iterations, {}; energy {:.6e}",
                esc(&p.init),
                p.iterations,
                if p.converged { "converged" } else { "not converged" },
                mt.energy
            ),
        ),
        (
            "mean distortion (Table 1 D_final)",
            format!("{:.4}", mt.mean_distortion),
        ),
        (
            "area-weighted mean distortion",
            format!("{:.4}", mt.area_weighted_distortion),
        ),
        ("fraction below 0.2", format!("{:.1}%", 100.0 * mt.fraction_below_0_2)),
        ("max distortion", format!("{:.3}", mt.max_distortion)),
        (
            "flipped triangles",
            format!("{} ({} cone fans folded)", mt.flipped, mt.folded_cones),
        ),
        ("seam residual (relative)", format!("{:.1e}", mt.max_seam_residual)),
        (
            "cone angle error (mod 2 pi)",
            format!("{:.1e} rad", mt.max_cone_angle_error),
        ),
        ("UV area / 3D area", format!("{:.4}", mt.area_ratio)),
    ]);
    let mut html = String::new();
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>incflat: {name}</title>\n\
         <style>body{{font-family:sans-serif;margin:2em;max-width:1400px}}table{{border-collapse:collapse}}\
         td,th{{border:1px solid #ccc;padding:4px 10px;text-align:left}}figure{{display:inline-block;margin:8px;\
         vertical-align:top}}figcaption{{font-size:90%;color:#444;max-width:640px}}img{{max-width:100%}}</style>\n\
         </head><body>\n<h1>incflat: seamless parametrization of {name}</h1>\n<table>\n"
    );
    for (key, value) in rows {
        let _ = writeln!(html, "<tr><th>{key}</th><td>{value}</td></tr>");
    }
    html.push_str("</table>\n");
    let b64 = base64::engine::general_purpose::STANDARD;
    for (file, caption, bytes) in images {
        let _ = writeln!(
            html,
            "<figure><img src=\"data:image/png;base64,{}\" alt=\"{}\"><figcaption>{} ({})</figcaption></figure>",
            b64.encode(bytes),
            esc(file),
            esc(caption),
            esc(file)
        );
    }
    html.push_str("</body></html>\n");
    html
}
