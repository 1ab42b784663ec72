//! `cone-flatten`: incremental flattening (Myles & Zorin 2012, section 5 and
//! Appendix A). The metric is evolved conformally, `g = e^{2 phi} g_0`, so that
//! a growing set `Omega` of interior vertices becomes flat and the curvature
//! concentrates at the remaining, isolated *cone candidates*.
//!
//! # The math and its conventions
//! - `K_i` is the input curvature: the angle defect `2 pi - sum of angles` at an
//!   interior vertex, the geodesic curvature `pi - sum of angles` at a boundary
//!   vertex. `L` is the cotangent Laplacian in the positive semidefinite
//!   convention and `A_i` the barycentric vertex area (`D = diag(A)`).
//! - For a log scale factor `phi` (edge lengths `l_ij exp((phi_i + phi_j) / 2)`),
//!   the linearized curvature is `kappa = K + L phi` (checked by a finite
//!   difference test in `discrete-geometry`).
//! - Each step solves `minimize sum_i A_i phi_i^2` subject to
//!   `(L phi)_i = -K_i` for `i` in `Omega` (paper eq. 7), i.e. `kappa_i = 0` on
//!   `Omega`. The minimizer is `phi = D^-1 L_Omega^T mu` with
//!   `(L_Omega D^-1 L_Omega^T) mu = -K_Omega` (Appendix A); we solve the
//!   equivalent saddle-point system instead, which is well conditioned (see
//!   `incflat_solver`). Boundary vertices are never constrained: their curvature stays
//!   free and absorbs what the interior sheds.
//! - Loop: `eps = eps0`; repeat { add every unflattened interior vertex with
//!   `|kappa_i| < eps` to `Omega`; re-solve; `eps += increment` } until no two
//!   unflattened interior vertices are adjacent. Thresholds at which no vertex
//!   would join are skipped without a solve (same result as the literal loop).
//! - Gauss-Bonnet is conserved exactly: `sum_i (L phi)_i = 0`, so the candidate
//!   curvatures plus the boundary curvature sum to `2 pi chi` per component.
//!
//! # Safeguards (see [`FlattenConfig`])
//! The literal loop runs away on real meshes (elephant, camelhead): two adjacent
//! unflattened vertices build an opposite-sign curvature *dipole* that costs
//! almost nothing in `sum A phi^2`, both stay above `eps`, the stopping rule can
//! never fire, and the threshold climbs until all curvature sits on one vertex.
//! It also collapses when symmetric ties flatten many vertices at once. The
//! safeguards keep the method's idea (curvature concentrating as the flat region
//! grows, smallest curvature first) and stop the degeneration; all are on by
//! default and `FlattenConfig::literal()` (`--literal`) switches them off:
//! 1. **dipole rule**: when two adjacent unflattened interior vertices have
//!    curvatures of opposite sign, the weaker one is flattened, so the pair
//!    cancels instead of growing (ties: both);
//! 2. **saturation** (at `|kappa| >= pi/2`): a free candidate that reaches
//!    `pi/2` is *frozen*, i.e. constrained to `kappa_i = +-pi/2` from then on
//!    (a constraint `(L phi)_i = +-pi/2 - K_i` of the same form as the paper's
//!    eq. 8), and its free neighbours are flattened; next to a frozen vertex a
//!    saturating vertex is flattened instead. This bounds every candidate's
//!    curvature by `pi/2`, so rounding gives `k = +-1`, where the literal loop
//!    lets curvature pile up to `k = -16` (elephant);
//! 3. **mass splitting**: one solve flattens vertices carrying at most 10% of
//!    the free candidates' total |curvature| (smallest first, at least one), so a
//!    tie cannot dump most of the remaining curvature on a few vertices at once;
//! 4. **weak candidates**: the loop does not stop while a free candidate is
//!    weaker than `pi/4` (it would round to `k = 0`): the threshold keeps rising.
//!
//! A fifth rule, the cluster rule (`cluster_threshold`, from `eps = pi/2` on by
//! default), resolves clusters of adjacent candidates by a maximal
//! independent set.
//! Measured on the shared meshes (see BENCHMARKS.md): every candidate ends at
//! `|kappa| <= pi/2` with final thresholds 0.64 to 0.97; fandisk gets 31
//! candidates (paper: 28 cones), elephant 135 (paper: 118), where the literal
//! loop ends with 1 (elephant) after the threshold climbs past 500 rad.
//!
//! Each connected component is flattened on its own, in local numbering.

pub mod artifact;
mod config;
mod flatten;
pub mod stage;

pub use config::FlattenConfig;
pub use incflat_solver::SolverChoice;

use incflat_mesh::{ManifoldMesh, VertexData, VertexId};

/// Why flattening failed.
#[derive(Debug, thiserror::Error)]
pub enum FlattenError {
    /// The input geometry has a degenerate triangle (no cotangent weight).
    #[error("cannot build the Laplacian: {0}")]
    Geometry(#[from] discrete_geometry::GeometryError),
    /// A constrained solve failed.
    #[error("component {component}: {source}")]
    Solve {
        component: u32,
        source: incflat_solver::SolveError,
    },
    /// The threshold passed `max_threshold` before the candidates were isolated.
    #[error("component {component}: the curvature threshold reached {eps:.3} rad with {unflattened} unflattened vertices still adjacent (runaway; see the safeguards)")]
    Runaway {
        component: u32,
        eps: f64,
        unflattened: usize,
    },
    /// A flattened vertex kept curvature: the solve was not accurate.
    #[error("component {component}: flattened vertex {vertex} keeps curvature {residual:e} (numerical failure)")]
    Residual {
        component: u32,
        vertex: VertexId,
        residual: f64,
    },
    /// Building the local problem failed.
    #[error("{0}")]
    Problem(String),
    /// The configuration is invalid.
    #[error("invalid flattening config: {0}")]
    Config(String),
}

/// One solve of the loop.
#[derive(Clone, Debug, PartialEq)]
pub struct StepRecord {
    /// Component.
    pub component: u32,
    /// Threshold (radians).
    pub eps: f64,
    /// Vertices flattened by the threshold.
    pub n_new: u64,
    /// Vertices flattened by a safeguard rule or the candidate limit.
    pub n_forced: u64,
    /// `|Omega|` after the step.
    pub n_flattened: u64,
    /// Unflattened interior vertices after the step.
    pub n_unflattened: u64,
    /// `sum A phi^2` after the step.
    pub energy: f64,
    /// Wall-clock time of the solve (not stored in artifacts).
    pub seconds: f64,
    /// Why the solve refactorized, if it did (`Initial`, `CostModel`, ...;
    /// `FreeSet`: the step that switched to the free vertices' right-hand sides).
    pub refactored: Option<String>,
    /// Constraints handled by the bordered update after the solve.
    pub bordered: usize,
    /// Iterative refinement steps.
    pub refinement_steps: usize,
    /// Seconds in factorization, border updates and solves.
    pub t_factor: f64,
    /// Seconds in sparse forward solves and dense border updates.
    pub t_update: f64,
    /// Seconds in solves and refinement.
    pub t_solve: f64,
}

/// Per-component outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct ComponentSummary {
    /// Threshold steps (including skipped ones).
    pub n_steps: u64,
    /// Solves.
    pub n_solves: u64,
    /// Final threshold.
    pub final_eps: f64,
    /// Candidates.
    pub n_candidates: usize,
    /// Largest candidate |curvature|.
    pub max_abs_curvature: f64,
    /// `sum A phi^2`.
    pub energy: f64,
    /// Largest constraint residual: |K + L phi| on flattened vertices,
    /// ||K + L phi| - saturation_value| on frozen ones.
    pub max_flat_residual: f64,
    /// `isolated` (no two candidates adjacent), `last-vertex` (a closed
    /// component down to its last free vertex), `max-candidates` (the limit was
    /// applied), `max-candidates-unmet` (the limit could not be reached) or
    /// `no-interior`.
    pub stop_reason: &'static str,
}

/// One component's flattening, with its flattened vertices checked.
fn flatten_checked(
    p: &incflat_solver::LocalProblem,
    cfg: &FlattenConfig,
    component: u32,
    history: &mut Vec<StepRecord>,
    progress: &mut dyn FnMut(&StepRecord),
) -> Result<flatten::ComponentOutcome, FlattenError> {
    let out = flatten::flatten_component(p, cfg, component, history, progress)?;
    let (rel, worst, residual) = out.max_flat_residual_rel;
    if rel.is_nan() || rel > FLAT_TOLERANCE * p.diagonal_spread() {
        return Err(FlattenError::Residual {
            component,
            vertex: p.global[worst],
            residual,
        });
    }
    Ok(out)
}

/// The result of flattening.
#[derive(Clone, Debug)]
pub struct Flattening {
    /// Log conformal scale factor per vertex.
    pub phi: VertexData<f64>,
    /// Final curvature `K + L phi` per vertex (0 to round-off on flattened vertices).
    pub curvature: VertexData<f64>,
    /// Candidates `(vertex, curvature)`, by vertex id.
    pub candidates: Vec<(VertexId, f64)>,
    /// Per component.
    pub components: Vec<ComponentSummary>,
    /// One record per solve.
    pub history: Vec<StepRecord>,
}

/// Accuracy demanded of flattened vertices: `|K + L phi| <= FLAT_TOLERANCE`
/// times the row's scale `max(1, |K| + sum_j |L_ij phi_j|)` (what floating
/// point resolves in a row; large at a near-degenerate triangle) times the
/// Laplacian's [`incflat_solver::diagonal_spread`] (its conditioning).
pub const FLAT_TOLERANCE: f64 = 1e-9;

/// Flattens every component of `mesh` (positions `positions`).
pub fn flatten(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    cfg: &FlattenConfig,
) -> Result<Flattening, FlattenError> {
    flatten_with_progress(mesh, positions, cfg, &mut |_| {})
}

/// [`flatten`], calling `progress` after every solve (the library never prints;
/// binaries use this for a progress display).
pub fn flatten_with_progress(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    cfg: &FlattenConfig,
    progress: &mut dyn FnMut(&StepRecord),
) -> Result<Flattening, FlattenError> {
    if !(cfg.increment.is_finite()
        && cfg.increment > 0.0
        && cfg.initial_threshold.is_finite()
        && cfg.initial_threshold >= 0.0)
    {
        return Err(FlattenError::Config(format!(
            "the increment must be positive and the initial threshold non-negative (got {} and {})",
            cfg.increment, cfg.initial_threshold
        )));
    }
    let geom = discrete_geometry::Geometry::mollified(mesh, positions)?;
    let weights = geom.cotan_weights()?;
    let problems =
        incflat_solver::local_problems(mesh, weights, geom.vertex_areas_barycentric(), geom.vertex_curvatures())
            .map_err(|e| FlattenError::Problem(e.to_string()))?;
    let mut phi = VertexData::from_elem(0.0, mesh.n_vertices());
    let mut curvature = VertexData::from_elem(0.0, mesh.n_vertices());
    let mut candidates = Vec::new();
    let mut components = Vec::new();
    let mut history = Vec::new();
    for (c, p) in problems.iter().enumerate() {
        let out = flatten_checked(p, cfg, c as u32, &mut history, progress)?;
        for (i, &v) in p.global.iter().enumerate() {
            phi[v] = out.phi[i];
            curvature[v] = out.kappa[i];
        }
        let max_abs = out.candidates.iter().map(|&i| out.kappa[i].abs()).fold(0.0, f64::max);
        components.push(ComponentSummary {
            n_steps: out.n_steps,
            n_solves: out.n_solves,
            final_eps: out.final_eps,
            n_candidates: out.candidates.len(),
            max_abs_curvature: max_abs,
            energy: out.energy,
            max_flat_residual: out.max_flat_residual,
            stop_reason: out.stop_reason,
        });
        candidates.extend(out.candidates.iter().map(|&i| (p.global[i], out.kappa[i])));
    }
    candidates.sort_by_key(|c| c.0);
    Ok(Flattening {
        phi,
        curvature,
        candidates,
        components,
        history,
    })
}
