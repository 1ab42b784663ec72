//! The `arap-global` binary: MESH + CONE + XFLD in, PARM out.

use std::path::PathBuf;
use std::process::ExitCode;

use arap_global::stage::{run, Files};
use arap_global::ArapConfig;
use clap::Parser;

/// Global ARAP parametrization with exact seams (Myles & Zorin, section 6).
///
/// Cuts the mesh along the seams of the XFLD artifact, restricts the per-wedge
/// UVs to the seamless ones (the two sides of every seam differ exactly by the
/// seam's rotation k pi/2 plus one translation per seam chain), starts from one
/// global step with the cross-field rotations (or from seamless LSCM), and
/// minimizes the ARAP energy with one factorization: by default fold-aware
/// (the start's inverted triangles repaired, then L-BFGS on ARAP plus an
/// inversion penalty), or with the paper's local-global iterations; a flip
/// repair (the same penalty) runs where triangles are still inverted.
/// Components are laid out side by side. Writes the PARM artifact: UVs per wedge, the wedge of every
/// corner, per-face distortion min_R ||J - R||, the energy history and a
/// summary (mean and area-weighted distortion, fraction below 0.2, max, flips,
/// folded cones, branch points, min det J, cones, seam length, seam residual). `mesh-io export` turns it into OBJ/GLB.
///
/// Exit codes: 0 success; 1 I/O or internal error (seam rotations that do not
/// fit together: an inconsistency between our stages); 2 invalid input (bad or
/// mismatched artifacts, invalid config); 3 numerical failure.
#[derive(Parser)]
#[command(version, about, long_about)]
struct Args {
    /// The MESH artifact.
    #[arg(long)]
    mesh: PathBuf,
    /// The CONE artifact of the same mesh.
    #[arg(long)]
    cones: PathBuf,
    /// The XFLD artifact of the same mesh (cross-field).
    #[arg(long)]
    field: PathBuf,
    /// A TOML config (fields: init = "cross-field" | "lscm" | "conformal" |
    /// "conformal-scale", method = "fold-aware" | "local-global", tolerance,
    /// max_iterations, flip_repair_rounds, flip_penalty, conformal_iterations,
    /// cone_weight, cone_rings, step_guard, unfold_rounds; see config/arap-global.toml and
    /// config/arap-global-unguarded.toml).
    #[arg(long)]
    config: Option<PathBuf>,
    /// The PARM artifact to write.
    #[arg(short, long)]
    output: PathBuf,
}

fn main() -> ExitCode {
    let args = Args::parse();
    incflat_stage::run("arap-global", || {
        let cfg: ArapConfig = incflat_stage::load_config(args.config.as_deref())?;
        let files = Files {
            mesh: &args.mesh,
            cones: &args.cones,
            field: &args.field,
            output: &args.output,
        };
        run(&files, &cfg)
    })
}
