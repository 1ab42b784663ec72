//! The `cone-flatten` binary: MESH + GEOM in, CAND out.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use cone_flatten::stage::{run, Files};
use cone_flatten::{FlattenConfig, SolverChoice};

/// Incremental flattening (Myles & Zorin, section 5): evolve a conformal metric
/// so that curvature concentrates at isolated cone candidates.
///
/// Reads the MESH artifact (`mesh-io import`) and the GEOM artifact
/// (`discrete-geometry`) of the same mesh; writes the CAND artifact: the
/// candidates (vertex, curvature in radians), the final log scale factor phi
/// per vertex and the per-solve history. Options come from `--config FILE`
/// (TOML, the fields of the flattening config) and are overridden by flags;
/// the effective config is recorded in the artifact's provenance.
///
/// Exit codes: 0 success; 1 I/O or internal error; 2 invalid input (bad or
/// mismatched artifacts, bad config or option); 3 numerical failure (a solve
/// failed or the loop ran away).
#[derive(Parser)]
#[command(version, about, long_about)]
struct Args {
    /// The MESH artifact.
    #[arg(long)]
    mesh: PathBuf,
    /// The GEOM artifact of the same mesh.
    #[arg(long)]
    geometry: PathBuf,
    /// The CAND artifact to write.
    #[arg(short, long)]
    output: PathBuf,
    /// A TOML config file (fields: initial_threshold, increment, max_candidates,
    /// dipole_rule, saturation, saturation_value, min_candidate, split_mass,
    /// cluster_threshold, max_threshold, solver).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Initial curvature threshold (radians).
    #[arg(long)]
    initial_threshold: Option<f64>,
    /// Threshold increment per step (radians; default pi/200).
    #[arg(long)]
    increment: Option<f64>,
    /// Keep at most this many candidates per component (flatten the weakest).
    #[arg(long)]
    max_candidates: Option<usize>,
    /// Constrained solver: `incremental` (default) or `naive` (reference).
    #[arg(long, value_parser = ["incremental", "naive"])]
    solver: Option<String>,
    /// Run the paper's loop as written, without safeguards.
    #[arg(long)]
    literal: bool,
    /// Also write per-solve wall-clock times and totals to this JSON file.
    #[arg(long)]
    stats: Option<PathBuf>,
}

fn main() -> ExitCode {
    let args = Args::parse();
    incflat_stage::run("cone-flatten", || {
        let mut cfg: FlattenConfig = incflat_stage::load_config(args.config.as_deref())?;
        if args.literal {
            cfg = FlattenConfig {
                solver: cfg.solver,
                ..FlattenConfig::literal()
            };
        }
        cfg.initial_threshold = args.initial_threshold.unwrap_or(cfg.initial_threshold);
        cfg.increment = args.increment.unwrap_or(cfg.increment);
        cfg.max_candidates = args.max_candidates.or(cfg.max_candidates);
        if let Some(s) = &args.solver {
            cfg.solver = if s == "naive" {
                SolverChoice::Naive
            } else {
                SolverChoice::Incremental
            };
        }
        let files = Files {
            mesh: &args.mesh,
            geometry: &args.geometry,
            output: &args.output,
            stats: args.stats.as_deref(),
        };
        run(&files, &cfg)
    })
}
