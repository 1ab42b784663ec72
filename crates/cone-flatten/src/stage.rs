//! The `cone-flatten` binary's glue (the only module here that reads or writes
//! files, through `incflat-stage`): MESH + GEOM in, CAND out, the stats file
//! and the summary; and the exit-code class of [`FlattenError`].

use std::path::Path;
use std::time::Instant;

use incflat_artifact::{candidates::v1 as dto, geometry::Geometry};
use incflat_solver::SolveError;
use incflat_stage::{note, Failing, Failure, Run, Spinner, StageError};

use crate::{flatten_with_progress, FlattenConfig, FlattenError};

impl Failing for FlattenError {
    fn failure(&self) -> Failure {
        match self {
            FlattenError::Geometry(e) => e.failure(),
            FlattenError::Solve { source, .. } => solve_failure(source),
            // The loop did not isolate the candidates, or a solve was not
            // accurate: the method failed on valid input.
            FlattenError::Runaway { .. } | FlattenError::Residual { .. } => Failure::Numerical,
            // We assemble every local problem ourselves.
            FlattenError::Problem(_) => Failure::Internal,
            FlattenError::Config(_) => Failure::InvalidInput,
        }
    }
}

/// The class of a constrained-solver error: numerical when the solve itself
/// broke down, internal when we called the solver wrongly.
pub fn solve_failure(e: &SolveError) -> Failure {
    if e.is_breakdown() {
        Failure::Numerical
    } else {
        Failure::Internal
    }
}

/// The files of one run.
pub struct Files<'a> {
    /// The MESH artifact.
    pub mesh: &'a Path,
    /// The GEOM artifact of the same mesh.
    pub geometry: &'a Path,
    /// The CAND artifact to write.
    pub output: &'a Path,
    /// Per-solve times and totals as JSON, if wanted.
    pub stats: Option<&'a Path>,
}

/// Flattens the mesh of `files.mesh` under `cfg` and writes the CAND artifact.
pub fn run(files: &Files<'_>, cfg: &FlattenConfig) -> Result<(), StageError> {
    let mut run = Run::new("cone-flatten", env!("CARGO_PKG_VERSION"));
    let (_, loaded) = mesh_io::read_mesh(&mut run, files.mesh)?;
    run.input::<Geometry>(files.geometry, "geometry")?;
    let (payload, stats) = compute(&loaded, cfg)?;
    run.write(files.output, cfg, &payload)?;
    if let Some(path) = files.stats {
        incflat_stage::write_json(path, &stats)?;
    }
    Ok(())
}

/// The CAND payload of a loaded mesh under `cfg`, and the stats (per-solve
/// times and totals, the `--stats` file); prints the summary. What [`run`]
/// writes, without files (the `incflat` facade calls it in memory).
pub fn compute(
    loaded: &mesh_io::LoadedMesh,
    cfg: &FlattenConfig,
) -> Result<(dto::Candidates, serde_json::Value), StageError> {
    let t = Instant::now();
    let mut spinner = Spinner::new();
    let out = flatten_with_progress(&loaded.mesh, &loaded.positions, cfg, &mut |s| {
        spinner.tick(|| {
            format!(
                "flattening component {}: eps {:.4}, {} flattened, {} unflattened",
                s.component, s.eps, s.n_flattened, s.n_unflattened
            )
        });
    });
    spinner.finish();
    let out = out?;
    let seconds = t.elapsed().as_secs_f64();
    let payload = crate::artifact::to_payload(&out);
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
    note(&summary(&payload, seconds));
    Ok((payload, stats))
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Failures of ours (a local problem we could not assemble, a solver
    /// called wrongly) are never exit code 2; solver breakdowns are 3.
    #[test]
    fn internal_failures_are_not_invalid_input() {
        assert_eq!(FlattenError::Problem("x".into()).failure(), Failure::Internal);
        let wrong = FlattenError::Solve {
            component: 0,
            source: SolveError::AllConstrained,
        };
        assert_eq!(wrong.failure(), Failure::Internal);
        let broke = FlattenError::Solve {
            component: 0,
            source: SolveError::AccuracyNotReached {
                residual: 1.0,
                tolerance: 0.1,
                steps: 2,
            },
        };
        assert_eq!(broke.failure(), Failure::Numerical);
        let run = FlattenError::Runaway {
            component: 0,
            eps: 9.0,
            unflattened: 3,
        };
        assert_eq!(run.failure(), Failure::Numerical);
        assert_eq!(FlattenError::Config("x".into()).failure(), Failure::InvalidInput);
    }
}
