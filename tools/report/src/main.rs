//! `incflat-report`: pictures and one self-contained HTML page of a
//! parametrization (MESH + CONE + PARM, optionally CAND for the flattening
//! history).

mod grid;
mod history;
mod page;
mod plots;
mod quads;
mod render;
mod report;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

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
/// metrics table; with --grid the grid map's pictures, with --quads the quad
/// mesh's (`quads_<view>.png`, `quads_distortion_front.png`) and, with
/// --peer-quads, other quad meshes of the same input beside it. Files are
/// written atomically.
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
    /// The GRID artifact (integer-grid map) of the same mesh, if made.
    #[arg(long)]
    grid: Option<PathBuf>,
    /// The QUAD artifact (quad-extract) of the same mesh, if made.
    #[arg(long)]
    quads: Option<PathBuf>,
    /// Another quad mesh of the same input to show beside ours, as
    /// `LABEL=path.obj` (a peer remesher's output); repeatable.
    #[arg(long = "peer-quads", value_name = "LABEL=OBJ")]
    peer_quads: Vec<String>,
    /// Output folder.
    #[arg(short, long)]
    out_dir: PathBuf,
    /// Render size in pixels.
    #[arg(long, default_value_t = 640)]
    size: u32,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let files = report::Files {
        mesh: &args.mesh,
        cones: &args.cones,
        param: &args.param,
        candidates: args.candidates.as_deref(),
        grid: args.grid.as_deref(),
        quads: args.quads.as_deref(),
        peer_quads: &args.peer_quads,
        out_dir: &args.out_dir,
    };
    incflat_stage::run("incflat-report", || report::report(&files, args.size))
}
