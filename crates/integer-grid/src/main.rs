//! The `integer-grid` binary: MESH + CONE + XFLD + PARM in, GRID out.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use incflat_stage::Density;
use integer_grid::stage::{run, Files};
use integer_grid::GridConfig;

/// Integer-grid map (paper section 3 and Fig. 11): integer seam translations
/// and integer cone positions, without flipped triangles.
///
/// Scales the seamless map (PARM, made for the cones of `cone-round
/// collapse`) to grid units, rounds every seam chain's translation and every
/// cone's position to integers greedily on the ARAP energy reduced to the
/// translations, and minimizes the ARAP energy with the integers fixed
/// (fold-aware, with the flip repair). Writes the GRID artifact: UVs per wedge
/// in grid units, every chain's rotation and integer translation, every
/// cone's integer position, requested and achieved quad counts (the UV area),
/// the attempts and the distortion; `mesh-io export --grid` turns it into an
/// OBJ with `vt` and a GLB.
///
/// Exit codes: 0 success; 1 I/O or internal error; 2 invalid input (bad or
/// mismatched artifacts, an invalid option such as `--quads 0`, or a density
/// below the coarsest valid one: the message names the option and what
/// works); 3 numerical failure (no valid map at any scale tried).
#[derive(Parser)]
#[command(version, about, long_about)]
struct Args {
    /// The MESH artifact.
    #[arg(long)]
    mesh: PathBuf,
    /// The CONE artifact of the same mesh (after `cone-round collapse`).
    #[arg(long)]
    cones: PathBuf,
    /// The XFLD artifact of those cones.
    #[arg(long)]
    field: PathBuf,
    /// The PARM artifact of that field.
    #[arg(long)]
    param: PathBuf,
    /// About this many quads (the map's UV area; default: 400 per cone, at least 4000).
    #[arg(long, allow_hyphen_values = true)]
    quads: Option<f64>,
    /// Grid edges of about this length (mesh units) instead of a quad count.
    #[arg(long, allow_hyphen_values = true)]
    edge: Option<f64>,
    /// A TOML config (fields: max_iterations, tolerance, flip_repair_rounds,
    /// flip_penalty, max_attempts, quad_tolerance; see config/integer-grid.toml).
    #[arg(long)]
    config: Option<PathBuf>,
    /// The GRID artifact to write.
    #[arg(short, long)]
    output: PathBuf,
}

fn main() -> ExitCode {
    let args = Args::parse();
    incflat_stage::run("integer-grid", || {
        let density = Density::from_options(args.quads, args.edge)?;
        let cfg: GridConfig = incflat_stage::load_config(args.config.as_deref())?;
        let files = Files {
            mesh: &args.mesh,
            cones: &args.cones,
            field: &args.field,
            param: &args.param,
            output: &args.output,
        };
        run(&files, density, &cfg)
    })
}
