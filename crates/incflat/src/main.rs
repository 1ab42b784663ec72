//! The `incflat` binary: the whole pipeline in one process, for users without
//! make. `incflat run MESH -o DIR` writes what `make run MESH=...` exports
//! (`param.obj`, `param.glb`, `repair.json`, byte for byte) plus `stats.json`.

use std::path::PathBuf;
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
    Run {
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
    },
}

fn main() -> ExitCode {
    match Cli::parse().command {
        Command::Run {
            mesh,
            out_dir,
            cones,
            weld,
            strict,
            reject_zero_area,
            grid,
            quads,
            grid_quads,
            edge,
            flatten_config,
            round_config,
            arap_config,
            grid_config,
            quiet,
        } => {
            let options = || -> Result<incflat::Options, incflat::Error> {
                let cfg = |e| incflat::Error::from_stage("incflat", e);
                let mut o = incflat::Options {
                    flatten: incflat_stage::load_config(flatten_config.as_deref()).map_err(cfg)?,
                    round: incflat_stage::load_config(round_config.as_deref()).map_err(cfg)?,
                    arap: incflat_stage::load_config(arap_config.as_deref()).map_err(cfg)?,
                    quads,
                    verbose: !quiet,
                    ..Default::default()
                };
                o.clean.weld = weld;
                o.clean.strict = strict;
                o.clean.reject_zero_area = reject_zero_area;
                if let Some(path) = &cones {
                    o.cones = Some(incflat::ExternalCones::read(path)?);
                }
                if grid || quads || grid_quads.is_some() || edge.is_some() || grid_config.is_some() {
                    o.grid = Some(incflat::GridOptions {
                        density: incflat_stage::Density::from_options(grid_quads, edge).map_err(cfg)?,
                        config: incflat_stage::load_config(grid_config.as_deref()).map_err(cfg)?,
                    });
                }
                Ok(o)
            };
            let result = options().and_then(|o| {
                let p = incflat::parametrize_file(&mesh, &o)?;
                let files = incflat::stage::write_outputs(&p, &out_dir)?;
                Ok((p, files))
            });
            match result {
                Ok((p, files)) => {
                    if !quiet {
                        report(&p, &files);
                    }
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    #[allow(clippy::print_stderr)]
                    {
                        eprintln!("error: {e}");
                    }
                    ExitCode::from(e.exit_code())
                }
            }
        }
    }
}

#[allow(clippy::print_stderr)]
fn report(p: &incflat::Parametrization, files: &[PathBuf]) {
    let s = &p.stats;
    let total: f64 = s.seconds.iter().map(|(_, t)| t).sum();
    eprintln!(
        "incflat: {} vertices, {} faces: {} cones, {} seam edges; mean distortion {:.4}, max {:.3}, {} flipped; {:.2} s",
        s.n_vertices, s.n_faces, s.n_cones, s.n_seam_edges, s.mean_distortion, s.max_distortion, s.flipped, total
    );
    for f in files {
        eprintln!("incflat: wrote {}", f.display());
    }
}
