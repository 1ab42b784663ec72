//! The `incflat` binary: the whole pipeline in one process, for users without
//! make. `incflat run MESH -o DIR` writes what `make run MESH=...` exports
//! (`param.obj`, `param.glb`, `repair.json`, byte for byte) plus `stats.json`.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Seamless global parametrization by incremental flattening (Myles and
/// Zorin), in one process: import and repair, flattening, cone rounding,
/// cross-field, global ARAP; optionally the integer-grid map and the quad
/// mesh. The same stage libraries as the stage binaries `make` chains, so the
/// same numbers.
///
/// Exit codes: 0 success; 1 I/O or internal error; 2 invalid input (the
/// message names the offending vertex, face or line); 3 a numerical step
/// failed on valid input.
#[derive(Parser)]
#[command(version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Parametrize a mesh (OBJ, OFF, PLY, glTF/GLB) and write its exports
    /// into a directory: param.obj (per-corner `vt`), param.glb
    /// (`TEXCOORD_0`), repair.json and stats.json; with --grid also grid.obj
    /// and grid.glb, with --quads also quads.obj, quads.glb and
    /// quads.map.json. Nothing is written when a stage fails.
    Run(incflat::stage::RunArgs),
}

#[allow(clippy::print_stderr)]
fn main() -> ExitCode {
    let Command::Run(args) = Cli::parse().command;
    match incflat::stage::run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
