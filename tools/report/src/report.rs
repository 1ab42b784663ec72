//! Reading the artifacts of one report, rendering its pictures and writing
//! them with the HTML page.

use std::path::Path;

use incflat_artifact::{candidates::Candidates, cones::Cones, grid::Grid, mesh::Mesh, param::Param, quads::Quads};
use incflat_mesh::{HalfedgeId, ManifoldMesh};
use incflat_stage::{note, Run, StageError};

use crate::plots;
use crate::render::{self, Fill, Scene, VIEWS};

fn bad(msg: String) -> StageError {
    StageError::input(anyhow::anyhow!(msg))
}

pub(crate) fn png(path: &Path, pix: Option<tiny_skia::Pixmap>) -> Result<Vec<u8>, StageError> {
    let pix = pix.ok_or_else(|| StageError::internal(anyhow::anyhow!("render of `{}` failed", path.display())))?;
    let bytes =
        encode_png(&pix).map_err(|e| StageError::internal(e).context(format!("encoding `{}`", path.display())))?;
    incflat_stage::write_file(path, &bytes)?;
    Ok(bytes)
}

/// A pixmap as PNG bytes: what `Pixmap::encode_png` writes (straight RGBA,
/// 8 bits), with png's fast deflate instead of its default level (on
/// kitten's report, deflating at the default level was a fifth of the
/// stage's time; the files grow by about a tenth).
fn encode_png(pix: &tiny_skia::Pixmap) -> Result<Vec<u8>, png::EncodingError> {
    let mut rgba = Vec::with_capacity(pix.data().len());
    for p in pix.pixels() {
        let c = p.demultiply();
        rgba.extend_from_slice(&[c.red(), c.green(), c.blue(), c.alpha()]);
    }
    let mut data = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut data, pix.width(), pix.height());
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Fast);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(&rgba)?;
    }
    Ok(data)
}

/// Renders a plotters chart into a temporary file next to `path`, then moves it
/// into place (plotters writes the file itself).
fn chart(path: &Path, draw: impl FnOnce(&Path) -> Result<(), String>) -> Result<Vec<u8>, StageError> {
    let tmp = path.with_extension("tmp.png");
    draw(&tmp).map_err(|e| StageError::internal(anyhow::anyhow!("chart `{}`: {e}", path.display())))?;
    let bytes = std::fs::read(&tmp).map_err(|e| StageError::io(e).context(format!("reading `{}`", tmp.display())))?;
    let _ = std::fs::remove_file(&tmp);
    incflat_stage::write_file(path, &bytes)?;
    Ok(bytes)
}

/// The files of one report.
pub(crate) struct Files<'a> {
    pub(crate) mesh: &'a Path,
    pub(crate) cones: &'a Path,
    pub(crate) param: &'a Path,
    pub(crate) candidates: Option<&'a Path>,
    pub(crate) grid: Option<&'a Path>,
    /// The QUAD artifact, if made.
    pub(crate) quads: Option<&'a Path>,
    /// Peer quad meshes, `LABEL=path.obj`.
    pub(crate) peer_quads: &'a [String],
    pub(crate) out_dir: &'a Path,
}

/// Renders every picture of the report and writes `index.html` into `args.out_dir`.
pub(crate) fn report(args: &Files<'_>, size: u32) -> Result<(), StageError> {
    let mut run = Run::new("incflat-report", env!("CARGO_PKG_VERSION"));
    let (m, loaded) = mesh_io::read_mesh(&mut run, args.mesh)?;
    let k = run.input::<Cones>(args.cones, "cones")?;
    let p = run.input::<Param>(args.param, "param")?;
    let cand = match args.candidates {
        Some(c) => Some(run.input::<Candidates>(c, "candidates")?),
        None => None,
    };
    let grid = match args.grid {
        Some(g) => Some(run.input::<Grid>(g, "grid")?.payload),
        None => None,
    };
    let quads = match args.quads {
        Some(q) => Some(run.input::<Quads>(q, "quads")?.payload),
        None => None,
    };
    let mut peers = Vec::new();
    for spec in args.peer_quads {
        let Some((label, path)) = spec.split_once('=') else {
            return Err(bad(format!("--peer-quads `{spec}`: expected LABEL=path.obj")));
        };
        peers.push((label.to_string(), std::path::PathBuf::from(path)));
    }
    let (m, k, p) = (&m.payload, &k.payload, &p.payload);
    if let Some(q) = &quads {
        let nv = q.positions.len();
        if q.quads.iter().flatten().any(|&v| v as usize >= nv) || q.distortion.len() != q.quads.len() {
            return Err(bad("the QUAD artifact refers to vertices it does not have".into()));
        }
    }
    if let Some(g) = &grid {
        if g.corner_uv.len() != 3 * nf_of(m) || g.distortion.len() != nf_of(m) {
            return Err(bad(format!(
                "`{}` does not fit the mesh",
                args.grid.map_or(String::new(), |p| p.display().to_string())
            )));
        }
        if g.corner_uv.iter().any(|&w| w as usize >= g.uvs.len())
            || g.cones.iter().any(|c| c.vertex as usize >= m.positions.len())
        {
            return Err(bad(
                "the GRID artifact refers to UVs or vertices it does not have".into()
            ));
        }
    }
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
    std::fs::create_dir_all(args.out_dir)
        .map_err(|e| StageError::io(e).context(format!("creating `{}`", args.out_dir.display())))?;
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
    let (seams, boundary) = cut_edges(&loaded.mesh, &p.corner_uv);
    let panels = crate::history::history_panels(cand.as_ref().map(|c| &c.payload), k, p);
    // The pictures are independent: rendered on up to INCFLAT_THREADS threads
    // (incflat_stage::par), each by the same code whichever thread runs it,
    // and listed in this order.
    let mut jobs: Vec<Picture> = VIEWS.iter().map(Picture::Checker).collect();
    jobs.extend(VIEWS.iter().map(Picture::Distortion));
    jobs.extend([Picture::Uv, Picture::Histogram, Picture::History]);
    let draw = |job: &Picture| -> Result<(String, String, Vec<u8>), StageError> {
        match *job {
            Picture::Checker(view) => {
                let name = format!("checker_{}.png", view.name);
                let bytes = png(
                    &args.out_dir.join(&name),
                    render::render(&scene, view, &Fill::Checker, size, checks_per_unit),
                )?;
                let caption = format!("checkerboard, {} view (cones: red k > 0, blue k < 0)", view.name);
                Ok((name, caption, bytes))
            }
            Picture::Distortion(view) => {
                let name = format!("distortion_{}.png", view.name);
                let bytes = png(
                    &args.out_dir.join(&name),
                    render::render(&scene, view, &Fill::PerFace(&heat), size, checks_per_unit),
                )?;
                Ok((
                    name,
                    format!("distortion 0 (blue) to 0.5 (red), {} view", view.name),
                    bytes,
                ))
            }
            Picture::Uv => {
                let bytes = png(
                    &args.out_dir.join("uv.png"),
                    render::uv_layout(&corner_uv, &heat, &seams, &boundary, 2 * size),
                )?;
                let caption = "UV layout coloured by distortion; seams red, mesh boundary black";
                Ok(("uv.png".into(), caption.into(), bytes))
            }
            Picture::Histogram => {
                let bytes = chart(&args.out_dir.join("histogram.png"), |path| {
                    plots::histogram(path, &p.distortion)
                })?;
                Ok((
                    "histogram.png".into(),
                    "distortion histogram (paper figure 17)".into(),
                    bytes,
                ))
            }
            Picture::History => {
                let bytes = chart(&args.out_dir.join("history.png"), |path| {
                    plots::history(path, "step", &panels)
                })?;
                Ok((
                    "history.png".into(),
                    "flattening, rounding and ARAP history".into(),
                    bytes,
                ))
            }
        }
    };
    let mut images = incflat_stage::par::map(&jobs, draw)
        .into_iter()
        .collect::<Result<Vec<_>, _>>()?;
    let mut extra_rows = Vec::new();
    if let Some(g) = &grid {
        let grid_cones: Vec<(u32, i32)> = g.cones.iter().map(|c| (c.vertex, c.k)).collect();
        images.extend(crate::grid::images(
            args.out_dir,
            &loaded.mesh,
            m,
            g,
            &grid_cones,
            size,
        )?);
        extra_rows = crate::grid::rows(g);
    }
    if let Some(q) = &quads {
        images.extend(crate::quads::images(args.out_dir, q, &peers, size)?);
        extra_rows.extend(crate::quads::rows(q));
    }
    let html = crate::page::page(m, k, p, cand.as_ref().map(|c| &c.payload), &images, &extra_rows);
    let index = args.out_dir.join("index.html");
    incflat_stage::write_file(&index, html.as_bytes())?;
    note(&format!("incflat-report: wrote {}", index.display()));
    Ok(())
}

/// One picture of the report's main section.
enum Picture {
    Checker(&'static render::View),
    Distortion(&'static render::View),
    Uv,
    Histogram,
    History,
}

fn nf_of(m: &Mesh) -> usize {
    m.faces.len()
}

/// Cut edges as corner pairs: seam edges (both copies) and boundary edges.
/// An interior edge is a seam when its two faces' corners at an endpoint use
/// different UVs.
/// Edges as pairs of corner indices.
type CornerEdges = Vec<(usize, usize)>;

pub(crate) fn cut_edges(mesh: &ManifoldMesh, corner_uv: &[u32]) -> (CornerEdges, CornerEdges) {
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
