//! The `cone-flatten` binary: MESH + GEOM in, CAND out.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use cone_flatten::{flatten_with_progress, FlattenConfig, FlattenError, SolverChoice, StepRecord};
use incflat_artifact::{candidates::v1 as dto, geometry::Geometry, mesh::Mesh};
use incflat_stage::{note, StageError};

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
/// Exit codes: 0 success; 1 I/O error; 2 invalid input (bad or mismatched
/// artifacts, bad config); 3 numerical failure (a solve failed or the loop ran
/// away).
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
    incflat_stage::run(|| {
        let mut cfg: FlattenConfig = incflat_stage::load_config(args.config.as_deref())?;
        if args.literal {
            cfg = FlattenConfig {
                solver: cfg.solver,
                ..FlattenConfig::literal()
            };
        }
        if let Some(x) = args.initial_threshold {
            cfg.initial_threshold = x;
        }
        if let Some(x) = args.increment {
            cfg.increment = x;
        }
        if let Some(x) = args.max_candidates {
            cfg.max_candidates = Some(x);
        }
        if let Some(s) = &args.solver {
            cfg.solver = if s == "naive" {
                SolverChoice::Naive
            } else {
                SolverChoice::Incremental
            };
        }
        if !(cfg.increment > 0.0 && cfg.initial_threshold >= 0.0) {
            return Err(StageError::input(anyhow::anyhow!(
                "the increment must be positive and the initial threshold non-negative"
            )));
        }
        let (mesh_art, mesh_input) = incflat_stage::read_input::<Mesh>(&args.mesh, "mesh")?;
        let (_geom, geom_input) =
            incflat_stage::read_input_for_mesh::<Geometry>(&args.geometry, "geometry", &mesh_art.payload_digest)?;
        let loaded = mesh_io::from_artifact(&mesh_art.payload)
            .map_err(|e| StageError::input(e).context(format!("loading `{}`", args.mesh.display())))?;
        let t = Instant::now();
        let mut bar = Progress::new();
        let result = flatten_with_progress(&loaded.mesh, &loaded.positions, &cfg, &mut |s| bar.step(s));
        bar.finish();
        let out = result.map_err(|e| match e {
            FlattenError::Geometry(_) | FlattenError::Problem(_) | FlattenError::Config(_) => StageError::input(e),
            _ => StageError::numerical(e),
        })?;
        let seconds = t.elapsed().as_secs_f64();
        let payload = cone_flatten::artifact::to_payload(&out);
        let prov = incflat_stage::provenance(
            "cone-flatten",
            env!("CARGO_PKG_VERSION"),
            &cfg,
            vec![mesh_input, geom_input],
            mesh_art.payload_digest,
            vec![],
        );
        incflat_stage::write_output(&args.output, &prov, &payload)?;
        if let Some(path) = &args.stats {
            let stats = serde_json::json!({
                "seconds": seconds,
                "solves": out.history.len(),
                "step_seconds": out.history.iter().map(|s| s.seconds).collect::<Vec<_>>(),
                "steps": out.history.iter().map(|s| serde_json::json!({
                    "component": s.component, "eps": s.eps, "new": s.n_new, "forced": s.n_forced,
                    "flattened": s.n_flattened, "seconds": s.seconds, "refactored": s.refactored,
                    "bordered": s.bordered, "refinement_steps": s.refinement_steps,
                    "t_factor": s.t_factor, "t_update": s.t_update, "t_solve": s.t_solve,
                })).collect::<Vec<_>>(),
                "config": cfg,
            });
            let text = serde_json::to_string_pretty(&stats).map_err(StageError::other)?;
            incflat_artifact::write_atomic(path, text.as_bytes())?;
        }
        note(&summary(&payload, seconds));
        Ok(())
    })
}

fn summary(p: &dto::Candidates, seconds: f64) -> String {
    let mut s = format!(
        "cone-flatten: {} candidates, {} solves, {:.3} s",
        p.candidates.len(),
        p.history.len(),
        seconds
    );
    for (i, c) in p.components.iter().enumerate().take(20) {
        s += &format!(
            "\n  component {i}: {} candidates, max |curvature| {:.4}, final eps {:.4}, {} steps, {} solves, energy {:.6e}, flat residual {:.1e}, stop: {}",
            c.n_candidates, c.max_abs_curvature, c.final_eps, c.n_steps, c.n_solves, c.energy, c.max_flat_residual, c.stop_reason
        );
    }
    s
}

/// A spinner on stderr for runs longer than a second, only when stderr is a
/// terminal (silent in pipelines, make logs and CI).
struct Progress {
    start: Instant,
    bar: Option<indicatif::ProgressBar>,
    enabled: bool,
}

impl Progress {
    fn new() -> Self {
        use std::io::IsTerminal;
        Self {
            start: Instant::now(),
            bar: None,
            enabled: std::io::stderr().is_terminal(),
        }
    }
    fn step(&mut self, s: &StepRecord) {
        if !self.enabled {
            return;
        }
        if self.bar.is_none() && self.start.elapsed().as_secs_f64() > 1.0 {
            let bar = indicatif::ProgressBar::new_spinner();
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            self.bar = Some(bar);
        }
        if let Some(bar) = &self.bar {
            bar.set_message(format!(
                "flattening component {}: eps {:.4}, {} flattened, {} unflattened",
                s.component, s.eps, s.n_flattened, s.n_unflattened
            ));
            bar.tick();
        }
    }
    fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}
