//! The `quad-extract` binary: MESH + GRID in, QUAD out.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

/// Quad mesh of an integer-grid map (QEx): its integer iso-lines traced
/// through the triangles with exact predicates; irregular vertices only at the
/// cones (valence 4 - k).
///
/// Writes the QUAD artifact: quad vertices on the input surface with the input
/// face and barycentric coordinates each came from, quads with integer corner
/// UVs, per-quad distortion; `mesh-io export-quads` turns it into an OBJ, a GLB and a
/// JSON map of the sources.
///
/// Exit codes: 0 success; 1 I/O or internal error (a GRID artifact that is
/// not integral or whose grid does not close into quads is our bug); 2
/// invalid input (mismatched artifacts, a mesh with boundary: boundary
/// alignment is not implemented yet).
#[derive(Parser)]
#[command(version, about, long_about)]
struct Args {
    /// The MESH artifact.
    #[arg(long)]
    mesh: PathBuf,
    /// The GRID artifact of the same mesh (integer-grid).
    #[arg(long)]
    grid: PathBuf,
    /// The QUAD artifact to write.
    #[arg(short, long)]
    output: PathBuf,
}

fn main() -> ExitCode {
    let args = Args::parse();
    incflat_stage::run("quad-extract", || {
        quad_extract::stage::run(&args.mesh, &args.grid, &args.output)
    })
}
