//! The `cross-field` binary: MESH + GEOM + CONE in, XFLD out.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use cross_field::stage::{run, Files};

/// Seam rotations and the smooth cross-field (Myles & Zorin, section 3 and 6.2).
///
/// Cuts the mesh through the cones of the CONE artifact along the GEOM
/// artifact's tree-cotree (one disk per component), finds the seam rotation
/// k_e pi/2 of every seam edge from the cone indices and rounded loop
/// holonomies (Proposition 2), and minimizes the cross-field energy of eq. 10.
/// Writes the XFLD artifact: seam edges with their rotations, the seam chains,
/// one cross-field angle per face and the energy.
///
/// Exit codes: 0 success; 1 I/O or internal error (including holonomies that
/// do not fit together: an inconsistency between our stages); 2 invalid input
/// (bad or mismatched artifacts); 3 numerical failure.
#[derive(Parser)]
#[command(version, about, long_about)]
struct Args {
    /// The MESH artifact.
    #[arg(long)]
    mesh: PathBuf,
    /// The GEOM artifact of the same mesh.
    #[arg(long)]
    geometry: PathBuf,
    /// The CONE artifact of the same mesh (cone-round).
    #[arg(long)]
    cones: PathBuf,
    /// The XFLD artifact to write.
    #[arg(short, long)]
    output: PathBuf,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let files = Files {
        mesh: &args.mesh,
        geometry: &args.geometry,
        cones: &args.cones,
        output: &args.output,
    };
    incflat_stage::run("cross-field", || run(&files))
}
