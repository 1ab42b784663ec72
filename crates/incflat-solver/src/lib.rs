//! `incflat-solver`: the constrained least-squares solves that cone-flatten
//! and cone-round share (Myles & Zorin 2012, section 5 and Appendix A), with a
//! growing set of constraints.
//!
//! The public API is small:
//! - [`LocalProblem`] / [`local_problems`]: one mesh component in local
//!   numbering (Laplacian, areas, curvature, interior flags, adjacency);
//! - [`ConstrainedSolver`]: `min phi^T D phi` subject to `(L phi)_i = d_i` on a
//!   set that grows from solve to solve (KKT `LDL^T` plus bordered updates),
//!   or with [`SolverKind::Naive`] a fresh factorization per solve (the test
//!   oracle);
//! - [`EnergyForm`]: once every constrainable vertex is constrained, the
//!   energy as a quadratic form of the right-hand side (sparse columns, no
//!   solve per evaluation);
//! - [`FreeRhs`]: the last steps of a growth sequence, with the few free
//!   vertices' right-hand sides as the unknowns of a small dense problem.
//!
//! # The problem
//!
//! Given the cotangent Laplacian `L` of one connected mesh component
//! (`n x n`, symmetric positive semidefinite, `L_ii = sum_j w_ij`,
//! `L_ij = -w_ij`, constants in its null space), the vertex areas `a`
//! (`D = diag(a)`, all positive), a constraint set `C` and values `d_i`,
//! [`ConstrainedSolver::solve`] returns
//!
//! ```text
//!     phi = argmin phi^T D phi   subject to   (L phi)_i = d_i  for i in C.
//! ```
//!
//! In flattening, `d_i = -K_i` (the linearized curvature `K + L phi` vanishes
//! on `C`); in rounding, `d_i = pi k_i / 2 - K_i`.
//!
//! Caller contract: only vertices flagged *constrainable* at construction
//! (interior vertices) may enter `C`, and `C` never contains every vertex of
//! the component (the constraint rows are then linearly independent).
//!
//! # Formulation: the KKT system, not Appendix A's normal equations
//!
//! The paper solves `(L_C D^-1 L_C^T) y = d`, `phi = D^-1 L_C^T y`, which
//! squares the condition number (a 3.5e-7 curvature residual was measured on
//! a graded mesh). We solve the saddle-point system instead
//!
//! ```text
//!     [ D      L_C^T ] [phi]   [0]
//!     [ L_C    0     ] [lam] = [d]         (so phi = -D^-1 L_C^T lam)
//! ```
//!
//! in *scaled* variables `u = D^{1/2} phi`, `lam_i = s_i mu_i` with
//! `s_i = 1 / ||L_{i,:} D^{-1/2}||`: the scaled matrix is
//! `[I Bhat_C^T; Bhat_C 0]` with unit-norm constraint rows
//! `bhat_i = s_i L_{i,:} D^{-1/2}` and right-hand side `s_i d_i`. The scaling
//! is an exact reformulation; it only makes every block O(1).
//!
//! # The fixed-pattern full-size KKT matrix (incremental path)
//!
//! Unknowns: `u` (`n`) followed by one `mu_k` per constrainable vertex. For a
//! vertex not in `C` the `mu` row is decoupled (diagonal `-1`, coupling
//! stored as explicit zeros); for a vertex in `C` the row holds `bhat_i` and
//! a zero diagonal. The pattern never changes, so the symbolic analysis runs
//! once. The ordering is a nested-dissection ordering of `L`'s graph
//! ([`discrete_geometry::nested_dissection`]; on kitten's KKT matrix 2.43e9
//! flops per factorization against 4.56e9 with faer's AMD) with every
//! vertex's `u_i` immediately followed by its `mu_i`
//! (`SymmetricOrdering::Custom`). With that ordering every leading principal
//! submatrix is itself a KKT matrix whose constraint rows are independent
//! (a proper principal submatrix of a connected Laplacian is positive
//! definite), so in exact arithmetic the `LDL^T` pivots are `>= 1` for `u`
//! and `< 0` for `mu` without any pivoting. faer's dynamic regularization
//! (signs `+1`/`-1`, tiny threshold) is only a safety net; the pivots are
//! checked after every factorization (see [`SolveStats::suspicious_pivots`]).
//!
//! # Incremental updates (bordering)
//!
//! The numeric factor `M_0 = P Lf Df Lf^T P^T` is kept for a base set `C_0`.
//! Constraints added since then, `N = C \ C_0`, are a border: with `M_0r` the
//! base matrix without the (decoupled) rows of `N`,
//!
//! ```text
//!     [ M_0r  B_N^T ] [x]   [r  ]      S = -B_N M_0r^-1 B_N^T  (negative definite)
//!     [ B_N   0     ] [y] = [d_N]      S y = d_N - B_N M_0r^-1 r,  x = M_0r^-1 (r - B_N^T y).
//! ```
//!
//! For each new constraint `z_i = Lf^-1 P^T bhat_i` is computed by a *sparse*
//! forward solve touching only the supernodes on the elimination-tree paths
//! from `bhat_i`'s nonzeros to the root; then `G = -S` has entries
//! `G_ij = sum_k z_i[k] z_j[k] / Df_kk` and its dense Cholesky factor is
//! extended by one row (`O(|N|^2)`). `w0 = M_0^-1 [0; s d]` is kept per base
//! factorization, so a solve costs one backward solve plus dense work.
//!
//! **Update policy** (deterministic, flop-based, see [`SolverOptions`]): the
//! matrix is refactorized (numeric only, same symbolic analysis) when
//! - `C` is not a superset of the previous call's `C` ([`RefactorReason::NotSuperset`]),
//! - `|N|` would exceed [`SolverOptions::max_bordered`] ([`RefactorReason::BorderCap`]),
//! - the border work spent since the last factorization (new rows plus the
//!   per-solve border terms, in weighted flop estimates) plus the estimate for
//!   this call exceeds [`SolverOptions::refactor_ratio`] times the cost of a
//!   refactorization ([`RefactorReason::CostModel`]): a ski-rental rule, so a
//!   step adding hundreds of vertices refactors at once and single-vertex
//!   steps share one factorization until their accumulated work pays for one,
//! - a new Schur pivot loses more than 8 digits to cancellation
//!   ([`RefactorReason::Cancellation`]).
//!
//! A changed `d_i` on an already constrained vertex needs no refactorization:
//! on a border vertex it enters the dense solve directly, on a base vertex
//! `w0` is recomputed (one solve).
//!
//! # Accuracy
//!
//! Every solve measures the constraint residual `max_{i in C} |(L phi)_i - d_i|`
//! with the exact `L` and the stationarity residual of the exact system, and
//! runs iterative refinement against the exact current system (using the
//! factorization as an approximate inverse) until the residuals fall below
//! [`SolverOptions::target`], for at most [`SolverOptions::max_refinement`]
//! steps, or until they stop improving. The result is accepted when every
//! constraint row is within `tolerance * spread` of what floating point can
//! resolve in it, `max(1, max |d|, sum_j |L_ij phi_j|)`, where `spread`
//! ([`diagonal_spread`]) measures how much near-degenerate triangles worsen
//! the conditioning: their huge cotangent weights put an absolute bound that
//! well-shaped meshes meet easily out of reach of any factorization (valid
//! input failed that way). Otherwise the solve fails with
//! [`SolveError::AccuracyNotReached`]; a NaN is never returned.
//!
//! The [`SolverKind::Naive`] path builds the reduced KKT system of exactly the
//! current `C` in the original variables for every solve and factorizes it
//! from scratch with faer's sparse LU (partial pivoting): the slow, obviously
//! right reference.
//!
//! Everything runs on one thread (`Par::Seq`) and results are deterministic.

mod energy;
mod factor;
mod free;
mod incremental;
mod kkt;
pub mod local;
mod naive;

use std::time::Instant;

use faer::sparse::SparseColMat;

pub use energy::{Column, EnergyForm};
pub use free::FreeRhs;
use incremental::Incremental;
use kkt::Problem;
pub use local::{local_problems, LocalProblem, ProblemError};
use naive::NaiveSystem;

/// Which constrained solver a stage runs (a config value: recorded in the
/// stages' provenance as `"incremental"` or `"naive"`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SolverChoice {
    /// Fixed-pattern KKT factorization with bordered (Schur complement) updates.
    #[default]
    Incremental,
    /// A fresh factorization of the reduced KKT system at every solve (the reference).
    Naive,
}

/// Which algorithm [`ConstrainedSolver`] uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SolverKind {
    /// Reference: reduced KKT of exactly the current `C`, fresh sparse LU every solve.
    Naive,
    /// Full-size fixed-pattern KKT `LDL^T` plus bordered updates (the default).
    #[default]
    Incremental,
}

/// Options of [`ConstrainedSolver`].
#[derive(Clone, Debug)]
pub struct SolverOptions {
    /// The algorithm.
    pub kind: SolverKind,
    /// Maximal number of constraints handled by the border `N = C \ C_0`
    /// before a refactorization (the per-solve cost grows like `|N| * |z|`
    /// and the dense Cholesky like `|N|^2`). `0` refactors whenever `C` grows.
    pub max_bordered: usize,
    /// Refactorize when the (weighted, estimated) border work accumulated
    /// since the last factorization, including this call's new rows, exceeds
    /// this multiple of the estimated cost of a refactorization plus one
    /// solve. Lower values refactor more eagerly; `f64::INFINITY` only
    /// refactors at the cap. The estimates are flop counts, so the decisions
    /// (and the results) are deterministic.
    pub refactor_ratio: f64,
    /// Required accuracy: `|(L phi)_i - d_i| <= tolerance * spread * max(1, max |d_C|, sum_j |L_ij phi_j|)`
    /// for every `i in C` (relative to what floating point resolves in the
    /// row, and to the conditioning through [`diagonal_spread`]), otherwise
    /// the solve fails.
    pub tolerance: f64,
    /// Iterative refinement continues until the relative constraint and
    /// stationarity residuals are below this value (or stagnate).
    pub target: f64,
    /// Refinement also continues until the relative stationarity residual
    /// (optimality of `phi`, not its constraints) is below this value. Looser
    /// than [`SolverOptions::target`]: it does not affect the constraints, and
    /// each refinement step costs a full solve.
    pub stationarity_target: f64,
    /// Maximal number of iterative refinement steps per solve.
    pub max_refinement: usize,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            kind: SolverKind::Incremental,
            max_bordered: 1000,
            refactor_ratio: 1.0,
            tolerance: 1e-10,
            target: 1e-11,
            stationarity_target: 1e-12,
            max_refinement: 6,
        }
    }
}

/// Why a solve refactorized the KKT matrix.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RefactorReason {
    /// First solve (no factorization yet).
    Initial,
    /// `C` is not a superset of the previous call's `C`.
    NotSuperset,
    /// The border would exceed [`SolverOptions::max_bordered`].
    BorderCap,
    /// The cost model found a refactorization cheaper than the border rows.
    CostModel,
    /// A new Schur pivot was lost to cancellation.
    Cancellation,
    /// [`SolverKind::Naive`] factorizes every solve.
    Naive,
    /// A caller set up a [`FreeRhs`] problem (one factorization of every
    /// constrainable row) and continues on it.
    FreeSet,
}

/// Statistics of one solve (for tests and benchmarks).
#[derive(Clone, Debug, Default)]
pub struct SolveStats {
    /// `Some(reason)` if this solve factorized a matrix.
    pub refactored: Option<RefactorReason>,
    /// Size of the border `|C \ C_0|` after this solve (0 for `Naive`).
    pub bordered: usize,
    /// Constraints added to the border by this solve.
    pub added: usize,
    /// Whether `w0` was recomputed because `d` changed on the base set.
    pub rhs_resolve: bool,
    /// Iterative refinement steps taken.
    pub refinement_steps: usize,
    /// Pivots of the last factorization with an unexpected sign or below the
    /// regularization threshold (expected 0).
    pub suspicious_pivots: usize,
    /// Relative stationarity residual `|u + Bhat_C^T mu|_inf / scale`.
    pub stationarity: f64,
    /// Seconds spent in symbolic + numeric factorization.
    pub t_factor: f64,
    /// Seconds spent in sparse forward solves and dense border updates.
    pub t_update: f64,
    /// Seconds spent in solves, residuals and refinement.
    pub t_solve: f64,
    /// Estimated flops of the border update.
    pub update_flops: f64,
}

/// Result of [`ConstrainedSolver::solve`].
#[derive(Clone, Debug)]
pub struct Solution {
    /// The minimizer `phi` (one value per vertex).
    pub phi: Vec<f64>,
    /// The Lagrange multipliers `lam` of the original system
    /// (`D phi + L_C^T lam = 0`), one per vertex, zero outside `C`.
    pub lambda: Vec<f64>,
    /// Constraint residual `max_{i in C} |(L phi)_i - d_i|` (absolute; 0 if `C` is empty).
    pub residual: f64,
    /// Details.
    pub stats: SolveStats,
}

/// Errors of [`ConstrainedSolver`].
#[derive(Debug, Clone, thiserror::Error)]
pub enum SolveError {
    /// An input has the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    Dimension {
        /// Which input.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// The matrix is empty.
    #[error("empty problem")]
    Empty,
    /// A vertex area is not finite and positive.
    #[error("vertex {vertex}: area {area} is not finite and positive")]
    BadArea {
        /// Vertex.
        vertex: usize,
        /// Its area.
        area: f64,
    },
    /// An input contains NaN or infinity.
    #[error("{0} contains non-finite values")]
    NonFiniteInput(&'static str),
    /// The Laplacian is not symmetric.
    #[error("laplacian is not symmetric at ({row}, {col})")]
    NotSymmetric {
        /// Row.
        row: usize,
        /// Column.
        col: usize,
    },
    /// A constrainable vertex has an all-zero Laplacian row.
    #[error("vertex {vertex} is constrainable but its Laplacian row is zero")]
    ZeroConstraintRow {
        /// Vertex.
        vertex: usize,
    },
    /// A vertex in `C` is not constrainable.
    #[error("vertex {vertex} is constrained but was not declared constrainable")]
    NotConstrainable {
        /// Vertex.
        vertex: usize,
    },
    /// Every vertex is constrained: the constraint rows are dependent.
    #[error("every vertex is constrained; at least one must stay free")]
    AllConstrained,
    /// A factorization failed (zero pivot, out of memory, ...).
    #[error("factorization failed: {0}")]
    Factorization(String),
    /// Allocation of scratch memory failed.
    #[error("out of memory")]
    OutOfMemory,
    /// Iterative refinement could not reach the required accuracy.
    #[error("constraint residual {residual:e} above the tolerance {tolerance:e} after {steps} refinement steps")]
    AccuracyNotReached {
        /// Final absolute constraint residual.
        residual: f64,
        /// Absolute tolerance.
        tolerance: f64,
        /// Refinement steps taken.
        steps: usize,
    },
}

impl SolveError {
    /// Whether the solve itself broke down on valid data (a factorization, the
    /// accuracy, memory), as opposed to a call that broke the caller contract
    /// (wrong lengths, a non-constrainable vertex, ...: a bug of the caller).
    pub fn is_breakdown(&self) -> bool {
        match self {
            SolveError::Factorization(_) | SolveError::AccuracyNotReached { .. } | SolveError::OutOfMemory => true,
            SolveError::Dimension { .. }
            | SolveError::Empty
            | SolveError::BadArea { .. }
            | SolveError::NonFiniteInput(_)
            | SolveError::NotSymmetric { .. }
            | SolveError::ZeroConstraintRow { .. }
            | SolveError::NotConstrainable { .. }
            | SolveError::AllConstrained => false,
        }
    }
}

/// Solver for `min phi^T D phi s.t. (L phi)_i = d_i, i in C` over a sequence
/// of constraint sets (see the [module docs](self)).
pub struct ConstrainedSolver {
    problem: Problem,
    areas: Vec<f64>,
    constrainable: Vec<bool>,
    options: SolverOptions,
    inc: Option<Incremental>,
}

impl ConstrainedSolver {
    /// Validates the inputs and, for [`SolverKind::Incremental`], builds the
    /// full-size KKT pattern, its ordering and symbolic analysis (once).
    ///
    /// `laplacian` must be symmetric (checked), `areas` finite and positive,
    /// `constrainable[i]` flags the vertices that may ever enter `C`.
    pub fn new(
        laplacian: &SparseColMat<usize, f64>,
        areas: &[f64],
        constrainable: &[bool],
        options: SolverOptions,
    ) -> Result<Self, SolveError> {
        let problem = Problem::new(laplacian.as_ref(), areas, constrainable)?;
        let inc = match options.kind {
            SolverKind::Incremental => Some(Incremental::new(&problem)?),
            SolverKind::Naive => None,
        };
        Ok(Self {
            problem,
            areas: areas.to_vec(),
            constrainable: constrainable.to_vec(),
            options,
            inc,
        })
    }

    /// Number of vertices.
    pub fn n(&self) -> usize {
        self.problem.n
    }

    /// The options.
    pub fn options(&self) -> &SolverOptions {
        &self.options
    }

    /// Size facts of the full-size KKT factor (`None` for `Naive`):
    /// (dimension, stored factor values, supernodes, estimated factorization flops).
    pub fn kkt_factor_info(&self) -> Option<(usize, usize, usize, f64)> {
        self.inc.as_ref().map(|i| {
            (
                i.factor().dim,
                i.factor().factor_len,
                i.factor().n_super(),
                i.factor().factor_flops,
            )
        })
    }

    /// Solves for the constraint set `constrained` (one flag per vertex) with
    /// right-hand side `rhs[i] = d_i` (read only where `constrained[i]`).
    pub fn solve(&mut self, constrained: &[bool], rhs: &[f64]) -> Result<Solution, SolveError> {
        let p = &self.problem;
        let n = p.n;
        if constrained.len() != n {
            return Err(SolveError::Dimension {
                what: "constrained",
                expected: n,
                got: constrained.len(),
            });
        }
        if rhs.len() != n {
            return Err(SolveError::Dimension {
                what: "rhs",
                expected: n,
                got: rhs.len(),
            });
        }
        let mut count = 0usize;
        let mut dmax: f64 = 0.0;
        for i in 0..n {
            if constrained[i] {
                if !self.constrainable[i] {
                    return Err(SolveError::NotConstrainable { vertex: i });
                }
                if !rhs[i].is_finite() {
                    return Err(SolveError::NonFiniteInput("rhs"));
                }
                dmax = dmax.max(rhs[i].abs());
                count += 1;
            }
        }
        if count == n {
            return Err(SolveError::AllConstrained);
        }
        let scale = dmax.max(1.0);
        let mut stats = SolveStats::default();
        let dim = n + p.lam_vertex.len();

        let (x, refine): (Vec<f64>, Refiner<'_>) = match self.inc.as_mut() {
            Some(inc) => {
                let rep = inc.update(p, constrained, rhs, &self.options)?;
                stats.refactored = rep.refactor;
                stats.added = rep.added;
                stats.rhs_resolve = rep.rhs_resolve;
                stats.t_factor = rep.t_factor;
                stats.t_update = rep.t_update;
                stats.t_solve = rep.t_solve;
                stats.update_flops = rep.update_flops;
                stats.bordered = inc.bordered();
                stats.suspicious_pivots = inc.factor().suspicious_pivots;
                let t = Instant::now();
                let x = inc.initial(p);
                stats.t_solve += t.elapsed().as_secs_f64();
                (x, Refiner::Inc(inc))
            }
            None => {
                let t = Instant::now();
                let sys = NaiveSystem::new(p, constrained, &self.areas)?;
                stats.t_factor = t.elapsed().as_secs_f64();
                stats.refactored = Some(RefactorReason::Naive);
                (vec![0.0; dim], Refiner::Naive(Box::new(sys)))
            }
        };
        let t = Instant::now();
        let out = refine_loop(p, constrained, rhs, x, refine, scale, &self.options, &mut stats)?;
        stats.t_solve += t.elapsed().as_secs_f64();
        let (phi, lambda, residual) = out;
        Ok(Solution {
            phi,
            lambda,
            residual,
            stats,
        })
    }
}

enum Refiner<'a> {
    Inc(&'a mut Incremental),
    Naive(Box<NaiveSystem>),
    /// A factorization of exactly the current constraint set ([`EnergyForm`]).
    Factor(&'a factor::KktFactor),
}

impl Refiner<'_> {
    fn apply(&mut self, p: &Problem, r: &[f64]) -> Result<Vec<f64>, SolveError> {
        match self {
            Refiner::Inc(inc) => Ok(inc.apply_inverse(p, r)),
            Refiner::Naive(sys) => sys.apply_inverse(p, r),
            Refiner::Factor(f) => {
                let mut x = r.to_vec();
                f.solve(&mut x);
                Ok(x)
            }
        }
    }
}

/// Residuals of the exact scaled KKT system at one `x = [u; mu]`.
struct Residuals {
    /// The residual vector.
    r: Vec<f64>,
    /// Absolute constraint residual `max_{i in C} |(L phi)_i - d_i|`.
    abs: f64,
    /// Constraint residual relative to what a row can resolve:
    /// `max_i |(L phi)_i - d_i| / max(scale, sum_j |L_ij phi_j|)`. Floating
    /// point evaluates row `i` to about `eps * sum_j |L_ij phi_j|`, so a row
    /// with huge cotangent weights (a near-degenerate triangle) cannot meet an
    /// absolute bound that well-shaped rows meet easily.
    rel: f64,
    /// `max(scale, sum_j |L_ij phi_j|)` of the row that sets `rel`.
    row_scale: f64,
    /// Relative stationarity residual.
    stat: f64,
}

/// Residuals of the exact scaled KKT system for the current `C` at `x = [u; mu]`.
fn residuals(p: &Problem, c: &[bool], d: &[f64], x: &[f64], scale: f64) -> Residuals {
    let n = p.n;
    let mut r = vec![0.0; x.len()];
    let phi: Vec<f64> = (0..n).map(|j| x[j] / p.sqrt_a[j]).collect();
    let mut umax: f64 = 0.0;
    let mut bmax: f64 = 0.0;
    for j in 0..n {
        let mut acc = 0.0;
        for (&i, &lij) in p.lap.rows(j).iter().zip(p.lap.vals(j)) {
            if c[i] {
                if let Some(k) = p.lam_of(i) {
                    acc += p.scale[i] * lij / p.sqrt_a[j] * x[n + k];
                }
            }
        }
        umax = umax.max(x[j].abs());
        bmax = bmax.max(acc.abs());
        r[j] = -(x[j] + acc);
    }
    let (mut cres, mut rel, mut row_scale) = (0.0f64, 0.0f64, scale);
    for (k, &i) in p.lam_vertex.iter().enumerate() {
        if c[i] {
            let e = p.lap.row_dot(i, &phi) - d[i];
            let mag: f64 = p
                .lap
                .rows(i)
                .iter()
                .zip(p.lap.vals(i))
                .map(|(&j, &v)| (v * phi[j]).abs())
                .sum();
            let s = scale.max(mag);
            cres = cres.max(e.abs());
            // NaN-safe: a NaN residual makes `rel` NaN.
            let q = e.abs() / s;
            if q > rel || q.is_nan() {
                rel = e.abs() / s;
                row_scale = s;
            }
            r[n + k] = -p.scale[i] * e;
        }
    }
    let rmax = r[..n].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let denom = umax.max(bmax).max(f64::MIN_POSITIVE);
    Residuals {
        r,
        abs: cres,
        rel,
        row_scale,
        stat: rmax / denom,
    }
}

/// How far a Laplacian's diagonal spreads: `max(1, max_i |L_ii| / median_i |L_ii|)`
/// over the non-zero diagonal entries. A needle (two vertices almost on top of
/// each other) puts a cotangent weight `~ 1 / epsilon` on one edge, and the
/// system's condition number, and with it the accuracy any factorization can
/// reach, grows by about this factor; well-shaped meshes give 1 to 3.
pub fn diagonal_spread(lap: faer::sparse::SparseColMatRef<'_, usize, f64>) -> f64 {
    let mut diag: Vec<f64> = (0..lap.ncols())
        .filter_map(|j| {
            lap.row_idx_of_col_raw(j)
                .iter()
                .zip(lap.val_of_col(j))
                .find(|(&i, _)| i == j)
                .map(|(_, v)| v.abs())
        })
        .filter(|v| *v > 0.0 && v.is_finite())
        .collect();
    if diag.is_empty() {
        return 1.0;
    }
    diag.sort_by(f64::total_cmp);
    let median = diag[diag.len() / 2];
    (diag[diag.len() - 1] / median).max(1.0)
}

type Output = (Vec<f64>, Vec<f64>, f64);

fn refine_loop(
    p: &Problem,
    c: &[bool],
    d: &[f64],
    mut x: Vec<f64>,
    mut refiner: Refiner<'_>,
    scale: f64,
    opts: &SolverOptions,
    stats: &mut SolveStats,
) -> Result<Output, SolveError> {
    let n = p.n;
    let mut res = residuals(p, c, d, &x, scale);
    let mut steps = 0usize;
    if let Refiner::Naive(_) = refiner {
        // Start from zero: the first "refinement" is the solve itself.
        let dx = refiner.apply(p, &res.r)?;
        x.iter_mut().zip(&dx).for_each(|(a, b)| *a += b);
        res = residuals(p, c, d, &x, scale);
    }
    // Refinement aims at the absolute target (stopping when it stagnates);
    // only the acceptance below measures rows by their own scale.
    loop {
        let ok = res.abs.is_finite() && res.stat.is_finite();
        if ok && res.abs <= opts.target * scale && res.stat <= opts.stationarity_target {
            break;
        }
        if steps >= opts.max_refinement {
            break;
        }
        let dx = refiner.apply(p, &res.r)?;
        let cand: Vec<f64> = x.iter().zip(&dx).map(|(a, b)| a + b).collect();
        let next = residuals(p, c, d, &cand, scale);
        steps += 1;
        let improved = next.abs.is_finite()
            && next.stat.is_finite()
            && (!ok || (next.abs / scale).max(next.stat) < 0.9 * (res.abs / scale).max(res.stat));
        if !improved {
            break;
        }
        x = cand;
        res = next;
    }
    stats.refinement_steps = steps;
    stats.stationarity = res.stat;
    let cres = res.abs;
    let tolerance = opts.tolerance * p.spread;
    if !(res.rel.is_finite() && res.rel <= tolerance && res.stat.is_finite() && res.stat <= opts.tolerance.sqrt()) {
        return Err(SolveError::AccuracyNotReached {
            residual: cres,
            tolerance: tolerance * res.row_scale,
            steps,
        });
    }
    let phi: Vec<f64> = (0..n).map(|j| x[j] / p.sqrt_a[j]).collect();
    let mut lambda = vec![0.0; n];
    for (k, &i) in p.lam_vertex.iter().enumerate() {
        if c[i] {
            lambda[i] = p.scale[i] * x[n + k];
        }
    }
    Ok((phi, lambda, cres))
}
