//! The `discrete-geometry` binary: MESH in, GEOM out, topology and curvature
//! totals on stderr.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;

/// Compute per-component topology, curvature totals and a tree-cotree homology
/// basis of a mesh, and write the GEOM artifact.
///
/// Reads the MESH artifact written by `mesh-io import`. Writes (atomically) the
/// GEOM artifact: the primal spanning tree (shortest paths from each
/// component's smallest vertex, boundary edges weighted 0), the dual spanning
/// tree (maximum spanning tree of Erickson-Whittlesey loop lengths), the 2g
/// leftover edges per component, and the generator loops as closed face chains
/// (one per leftover edge, and one around every boundary loop but the last of
/// each component). Prints V, E, F, chi, genus, boundary loops, total curvature
/// and the Gauss-Bonnet residual per component.
///
/// Exit codes: 0 success; 1 I/O or internal error; 2 invalid input (not a MESH artifact,
/// corrupted, unsupported version); 3 numerical failure.
#[derive(Parser)]
#[command(version, about, long_about)]
struct Args {
    /// The MESH artifact (`mesh.art`).
    #[arg(long)]
    mesh: PathBuf,
    /// The GEOM artifact to write.
    #[arg(short, long)]
    output: PathBuf,
}

fn main() -> ExitCode {
    let args = Args::parse();
    incflat_stage::run("discrete-geometry", || {
        discrete_geometry::stage::run(&args.mesh, &args.output)
    })
}
