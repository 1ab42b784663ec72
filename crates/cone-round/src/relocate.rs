//! Cone relocation: after the greedy rounding, move cones to neighbouring
//! vertices while that lowers the rounding energy `sum A phi^2`.
//!
//! Not in the paper. The greedy rounding fixes each candidate where the
//! *flattening* put it, for curvature that was not yet rounded; once every
//! index is an integer, a cone one edge away often gives a much smaller
//! energy (elephant: 7.5e-2 -> 1.2e-2, fandisk 0.91 -> 0.46; the ARAP
//! distortion follows, see BENCHMARKS.md). The indices and the cone count do
//! not change, only the positions; the energy is the paper's own proxy, so this
//! is a local search on the objective the rounding already minimizes greedily.
//!
//! # The math
//! After rounding every interior vertex is constrained (on a closed component
//! all but one, whose row Gauss-Bonnet makes redundant): `(L phi)_i = r_i`
//! with `r_i = k_i pi/2 - K_i`. The constraint set is fixed; only `r` depends
//! on where the cones are. With `C` the constraint rows and `S = C D^-1 C^T`,
//! the minimizer is `phi = D^-1 C^T mu`, `S mu = r`, and its energy is
//! `E(r) = phi^T D phi = r^T G r` with `G = S^-1`. Moving a cone of index
//! `k` (`q = k pi/2`) from `a` to `b` changes `r` by `q (e_b - e_a)`, so,
//! exactly (the energy is quadratic),
//!
//! ```text
//!     E' - E = 2 q (mu_b - mu_a) + q^2 (G_aa + G_bb - 2 G_ab),    mu = G r,
//! ```
//!
//! `mu` being the current multipliers (`D phi = C^T mu`). `G_ab` is read off
//! the Green's function column `g_a = G e_a` of the cone's vertex (two solves
//! on a closed component, kept while the cone stays there), and
//! `G_bb = sum A phi_b^2` with `phi_b` the minimizer for the right-hand side
//! `e_b` (one solve per vertex, cached: it does not depend on the cones). After
//! a move, `mu += q (g_b - g_a)`. The last term is `>= 0` (`G` is positive
//! definite), so `2 q (mu_b - mu_a)` bounds the change from below: a cone
//! whose every neighbour's bound misses the acceptance threshold is not
//! evaluated (no column `g_a` is needed for it). Where the energy is zero to
//! round-off (a cube's corners: `E ~ 1e-29`) the threshold `1e-9 E` is too,
//! but the quadratic term of every move is not (`G` is positive definite and
//! well above round-off), so no move is accepted there (tested).
//!
//! # The loop
//! Sweep over the cones in increasing vertex id. For each, evaluate every
//! admissible neighbour (interior, not a cone, not adjacent to a cone other
//! than the one moving, so cones stay isolated) exactly and move to the best
//! one if it lowers the energy by more than `1e-9 E`. Every sweep ends with a
//! fresh solve for `mu`, so round-off cannot accumulate (the mismatch is
//! recorded as [`Relocation::prediction_error`]). Stop after a sweep without
//! moves (then no single one-edge move lowers the energy: a local minimum) or
//! after `max_sweeps` sweeps. Every accepted move lowers the energy, so the
//! loop cannot cycle, and its order is fixed, so the result is deterministic.
//!
//! The solves of one cone visit form one multi-column solve: the unknown
//! `G_bb` of its neighbours and the column `g_b` of the previous cone's move,
//! which is only needed from this visit on (on kitten, 53K vertices, four
//! columns cost 1.8 single solves). The `G_bb` of the unknown targets are
//! solved for before the bound is checked, since `mu` is only current once the
//! pending column is in; checking the bound first (the pending column alone,
//! then only the targets that pass it) saved 13% of the solves on elephant but
//! took 1.5 times the batches and was slower (12.5 vs 12.0 s); checking it
//! first only on visits with no pending move saved 2% of the solves and no
//! time. Measured alternatives (elephant, kitten):
//! taking the first improving neighbour instead of the best one needed about
//! as many solves; jumps of two or three rings per move needed more (every
//! vertex of the larger neighbourhood needs its `G_bb`) and did not end lower.
//!
//! # Solves
//! On a closed component (every vertex constrained but one, whose row is
//! redundant) the minimizer is simply the area-mean-free solution of
//! `L phi = r`, and the multipliers solve `L mu = D phi` (up to a constant,
//! which cancels in `mu_b - mu_a`): [`ClosedSolver`] factors `L + e_0 e_0^T`
//! (symmetric positive definite, and its solution of a zero-sum right-hand
//! side has `x_0 = 0` and `L x = r`) once with a sparse Cholesky, about four
//! times cheaper per solve than the saddle-point system. Components with
//! boundary (free boundary vertices) use the constrained KKT solver of
//! `cone-flatten` ([`KktSolver`]). Either way the caller recomputes the final
//! metric with the accuracy-checked constrained solver, so these solves only
//! steer the search.

use std::collections::HashMap;
use std::f64::consts::FRAC_PI_2;

use cone_flatten::problem::LocalProblem;
use cone_flatten::solver::{ConstrainedSolver, SolveError};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};

use crate::round::RoundError;

/// What relocation did on one component.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Relocation {
    /// Sweeps run (the last one moves nothing unless the cap was hit).
    pub sweeps: usize,
    /// Accepted moves.
    pub moves: usize,
    /// Solved right-hand sides (Green's function columns, diagonal entries,
    /// resynchronizations), counting each column of a batch.
    pub solves: usize,
    /// Multi-column solves during the sweeps (one per cone visit that needs any).
    pub batches: usize,
    /// Single solves repeating a target's `phi_b` whose `G_bb` was known
    /// from an earlier visit.
    pub recomputed: usize,
    /// Largest mismatch, relative to the energy at the sweep's start, between
    /// the energy tracked by summing the predicted changes over a sweep and a
    /// fresh solve at its end (round-off: the changes are exact).
    pub prediction_error: f64,
    /// `sum A phi^2` before relocation.
    pub energy_before: f64,
    /// `sum A phi^2` after (of the search's own solves; the caller's final
    /// constrained solve agrees to round-off).
    pub energy_after: f64,
}

/// One solve of a batch.
pub enum Job {
    /// The minimizer `phi` for this right-hand side.
    Phi(Vec<f64>),
    /// The multipliers `mu` for the right-hand side `r`, whose minimizer is `phi`.
    Mu {
        /// The right-hand side.
        r: Vec<f64>,
        /// Its minimizer.
        phi: Vec<f64>,
    },
}

/// The solves relocation needs, for a fixed constraint set.
pub trait RelocationSolver {
    /// Runs the jobs (as one multi-column solve where possible) and returns,
    /// in order, `phi` for a [`Job::Phi`] and `mu` for a [`Job::Mu`].
    fn batch(&mut self, jobs: Vec<Job>) -> Result<Vec<Vec<f64>>, RoundError>;
}

/// Closed components: one sparse Cholesky factorization of `L + e_0 e_0^T`.
pub struct ClosedSolver<'a> {
    p: &'a LocalProblem,
    llt: faer::sparse::linalg::solvers::Llt<usize, f64>,
    component: u32,
}

impl<'a> ClosedSolver<'a> {
    /// Factors the component's pinned Laplacian.
    pub fn new(p: &'a LocalProblem, component: u32) -> Result<Self, RoundError> {
        let n = p.n();
        let l = p.laplacian.as_ref();
        let fail = |m: String| RoundError::Solve {
            component,
            source: SolveError::Factorization(m),
        };
        let mut trip = Vec::with_capacity(l.compute_nnz() + 1);
        for j in 0..n {
            for (&i, &v) in l.row_idx_of_col_raw(j).iter().zip(l.val_of_col(j)) {
                trip.push(Triplet::new(i, j, v));
            }
        }
        trip.push(Triplet::new(0, 0, 1.0));
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trip).map_err(|e| fail(format!("{e:?}")))?;
        let llt = a.sp_cholesky(Side::Lower).map_err(|e| fail(format!("{e:?}")))?;
        Ok(Self { p, llt, component })
    }
}

impl RelocationSolver for ClosedSolver<'_> {
    fn batch(&mut self, jobs: Vec<Job>) -> Result<Vec<Vec<f64>>, RoundError> {
        use faer::linalg::solvers::SolveCore;
        let n = self.p.n();
        let a = &self.p.areas;
        let mut x = Mat::<f64>::zeros(n, jobs.len());
        for (j, job) in jobs.iter().enumerate() {
            match job {
                // The row of vertex 0 is implied (sum (L phi)_i = 0): use -sum of the others.
                Job::Phi(r) => {
                    for i in 1..n {
                        x[(i, j)] = r[i];
                    }
                    x[(0, j)] = -r[1..].iter().sum::<f64>();
                }
                // D phi sums to zero (phi is area-mean-free), so this is
                // L mu = D phi with mu_0 = 0, the multiplier of the left-out row.
                Job::Mu { phi, .. } => {
                    for i in 0..n {
                        x[(i, j)] = phi[i] * a[i];
                    }
                }
            }
        }
        self.llt.solve_in_place_with_conj(faer::Conj::No, x.as_mut());
        let total: f64 = a.iter().sum();
        let mut out = Vec::with_capacity(jobs.len());
        for (j, job) in jobs.iter().enumerate() {
            let mut v: Vec<f64> = (0..n).map(|i| x[(i, j)]).collect();
            if !v.iter().all(|x| x.is_finite()) {
                return Err(RoundError::Solve {
                    component: self.component,
                    source: SolveError::NonFiniteInput("relocation solve"),
                });
            }
            if let Job::Phi(_) = job {
                let mean = v.iter().zip(a).map(|(x, a)| x * a).sum::<f64>() / total;
                for x in &mut v {
                    *x -= mean;
                }
            }
            out.push(v);
        }
        Ok(out)
    }
}

/// Any component: the constrained KKT solver on the fixed set `constrained`.
pub struct KktSolver<'a> {
    /// The solver.
    pub solver: &'a mut ConstrainedSolver,
    /// The constraint set (every interior vertex, one left out on a closed component).
    pub constrained: &'a [bool],
    /// For error messages.
    pub component: u32,
}

impl RelocationSolver for KktSolver<'_> {
    fn batch(&mut self, jobs: Vec<Job>) -> Result<Vec<Vec<f64>>, RoundError> {
        let mut out = Vec::with_capacity(jobs.len());
        for job in jobs {
            let r = match &job {
                Job::Phi(r) | Job::Mu { r, .. } => r,
            };
            let s = self
                .solver
                .solve(self.constrained, r)
                .map_err(|source| RoundError::Solve {
                    component: self.component,
                    source,
                })?;
            out.push(match job {
                Job::Phi(_) => s.phi,
                // The solver's multipliers satisfy D phi + L_C^T lambda = 0: mu = -lambda.
                Job::Mu { .. } => s.lambda.iter().map(|l| -l).collect(),
            });
        }
        Ok(out)
    }
}

/// Relative energy decrease a move must reach to be accepted.
const MIN_GAIN: f64 = 1e-9;

fn energy(p: &LocalProblem, phi: &[f64]) -> f64 {
    phi.iter().zip(&p.areas).map(|(f, a)| a * f * f).sum()
}

/// The unit right-hand side `e_b`.
fn unit_rhs(n: usize, b: usize) -> Vec<f64> {
    let mut d = vec![0.0; n];
    d[b] = 1.0;
    d
}

/// Limits of one relocation run. The budgets only trade memory for solves:
/// the result does not depend on them (a test checks it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// At most this many sweeps.
    pub max_sweeps: usize,
    /// At most this many `f64` are kept for the cones' Green's function
    /// columns; if all of them do not fit, none is kept and a column is
    /// recomputed whenever it is needed.
    pub column_budget: usize,
    /// At most this many `f64` are kept for recently computed `phi_b`: a cone
    /// that moves to a neighbour whose `G_bb` an earlier visit computed needs
    /// that `phi_b` again (else one more solve).
    pub recent_budget: usize,
}

impl Limits {
    /// `max_sweeps` sweeps, 256 MiB for columns, 64 MiB for recent `phi_b`.
    pub fn new(max_sweeps: usize) -> Self {
        Self {
            max_sweeps,
            column_budget: 1 << 25,
            recent_budget: 1 << 23,
        }
    }
}

/// The most recently computed `phi_b`, by vertex, oldest evicted first.
struct Recent {
    cap: usize,
    order: std::collections::VecDeque<usize>,
    phi: HashMap<usize, Vec<f64>>,
}

impl Recent {
    fn new(cap: usize) -> Self {
        Self {
            cap,
            order: std::collections::VecDeque::new(),
            phi: HashMap::new(),
        }
    }

    fn insert(&mut self, v: usize, phi: Vec<f64>) {
        if self.cap == 0 {
            return;
        }
        while self.phi.len() >= self.cap {
            let Some(old) = self.order.pop_front() else { break };
            self.phi.remove(&old);
        }
        if self.phi.insert(v, phi).is_none() {
            self.order.push_back(v);
        }
    }

    fn take(&mut self, v: usize) -> Option<Vec<f64>> {
        let phi = self.phi.remove(&v)?;
        self.order.retain(|&x| x != v);
        Some(phi)
    }
}

/// Columns per multi-column solve when many are needed at once.
const CHUNK: usize = 32;

/// A move whose target's Green's function column is still to be solved for
/// (it joins the next batch).
struct Pending {
    target: usize,
    q: f64,
    g_from: Vec<f64>,
    phi_target: Vec<f64>,
}

/// `phi` and `mu` of the right-hand side `r` (two solves).
fn state(
    solver: &mut dyn RelocationSolver,
    r: &[f64],
    out: &mut Relocation,
) -> Result<(Vec<f64>, Vec<f64>), RoundError> {
    let phi = take1(solver.batch(vec![Job::Phi(r.to_vec())])?)?;
    let mu = take1(solver.batch(vec![Job::Mu {
        r: r.to_vec(),
        phi: phi.clone(),
    }])?)?;
    out.solves += 2;
    Ok((phi, mu))
}

fn take1(v: Vec<Vec<f64>>) -> Result<Vec<f64>, RoundError> {
    v.into_iter()
        .next()
        .ok_or_else(|| RoundError::Internal("relocation: empty batch result".into()))
}

/// Relocates the cones `k_local` (local numbering, `0` = no cone) of one
/// component in place, with [`Limits::new`]`(max_sweeps)`. `rhs` is the
/// right-hand side `k pi/2 - K` of the current cones and is updated with them.
/// Returns what happened; the caller recomputes the metric for the final
/// `rhs`. On an error `rhs` and `k_local` may be partly updated: see
/// [`relocate_or_keep`].
pub fn relocate_component(
    p: &LocalProblem,
    solver: &mut dyn RelocationSolver,
    rhs: &mut [f64],
    k_local: &mut [i32],
    max_sweeps: usize,
) -> Result<Relocation, RoundError> {
    relocate_component_with(p, solver, rhs, k_local, Limits::new(max_sweeps))
}

/// [`relocate_component`] on copies: on success `rhs` and `k_local` take the
/// relocated cones; on an error they keep the greedy ones and the error is
/// returned beside `None`, for the caller to report (relocation only
/// improves a valid result, so its failure need not fail the stage).
pub fn relocate_or_keep(
    p: &LocalProblem,
    solver: &mut dyn RelocationSolver,
    rhs: &mut [f64],
    k_local: &mut [i32],
    limits: Limits,
) -> (Option<Relocation>, Option<RoundError>) {
    let (mut r, mut k) = (rhs.to_vec(), k_local.to_vec());
    match relocate_component_with(p, solver, &mut r, &mut k, limits) {
        Ok(rel) => {
            rhs.copy_from_slice(&r);
            k_local.copy_from_slice(&k);
            (Some(rel), None)
        }
        Err(e) => (None, Some(e)),
    }
}

/// [`relocate_component`] with explicit [`Limits`].
pub fn relocate_component_with(
    p: &LocalProblem,
    solver: &mut dyn RelocationSolver,
    rhs: &mut [f64],
    k_local: &mut [i32],
    limits: Limits,
) -> Result<Relocation, RoundError> {
    let n = p.n();
    let mut out = Relocation::default();
    let (phi0, mut mu) = state(solver, rhs, &mut out)?;
    let mut e = energy(p, &phi0);
    out.energy_before = e;
    let cones0: Vec<usize> = (0..n).filter(|&i| k_local[i] != 0).collect();
    let store = cones0.len().saturating_mul(n) <= limits.column_budget;
    // Green's function columns g_v = G e_v of the current cone positions and
    // the diagonal G_vv of every vertex seen.
    let mut columns: HashMap<usize, Vec<f64>> = HashMap::new();
    let mut diag: HashMap<usize, f64> = HashMap::new();
    let mut batches = 0usize;
    let mut recent = Recent::new(limits.recent_budget / n.max(1));
    let columns_of = |vs: &[usize],
                      solver: &mut dyn RelocationSolver,
                      diag: &mut HashMap<usize, f64>,
                      recent: &mut Recent,
                      out: &mut Relocation|
     -> Result<Vec<Vec<f64>>, RoundError> {
        let mut gs = Vec::with_capacity(vs.len());
        for chunk in vs.chunks(CHUNK) {
            let phis = solver.batch(chunk.iter().map(|&v| Job::Phi(unit_rhs(n, v))).collect())?;
            for (&v, phi) in chunk.iter().zip(&phis) {
                diag.insert(v, energy(p, phi));
                // A cone may come back here after it (or another) left.
                recent.insert(v, phi.clone());
            }
            let jobs = chunk
                .iter()
                .zip(phis)
                .map(|(&v, phi)| Job::Mu { r: unit_rhs(n, v), phi })
                .collect();
            gs.extend(solver.batch(jobs)?);
            out.solves += 2 * chunk.len();
        }
        Ok(gs)
    };
    if store {
        for (v, g) in cones0
            .iter()
            .zip(columns_of(&cones0, solver, &mut diag, &mut recent, &mut out)?)
        {
            columns.insert(*v, g);
        }
    }
    let mut pending: Option<Pending> = None;
    while out.sweeps < limits.max_sweeps {
        out.sweeps += 1;
        let mut moved = 0usize;
        let e_start = e;
        let cones: Vec<usize> = (0..n).filter(|&i| k_local[i] != 0).collect();
        for a in cones {
            let k = k_local[a];
            if k == 0 {
                continue;
            }
            let q = f64::from(k) * FRAC_PI_2;
            // Admissible targets: interior, not a cone, and not next to a cone
            // other than this one (so cones stay isolated).
            let targets: Vec<usize> = p
                .neighbors(a)
                .iter()
                .copied()
                .filter(|&b| {
                    p.interior[b] && k_local[b] == 0 && p.neighbors(b).iter().all(|&x| x == a || k_local[x] == 0)
                })
                .collect();
            // One batch: the pending move's column and the unknown diagonal
            // entries of the targets.
            let unknown: Vec<usize> = targets.iter().copied().filter(|b| !diag.contains_key(b)).collect();
            let mut jobs: Vec<Job> = Vec::with_capacity(unknown.len() + 1);
            if let Some(pm) = &pending {
                jobs.push(Job::Mu {
                    r: unit_rhs(n, pm.target),
                    phi: pm.phi_target.clone(),
                });
            }
            jobs.extend(unknown.iter().map(|&b| Job::Phi(unit_rhs(n, b))));
            if !jobs.is_empty() {
                out.solves += jobs.len();
                batches += 1;
                let mut res = solver.batch(jobs)?.into_iter();
                if let Some(pm) = pending.take() {
                    let g_b = res
                        .next()
                        .ok_or_else(|| RoundError::Internal("relocation: short batch".into()))?;
                    for i in 0..n {
                        mu[i] += pm.q * (g_b[i] - pm.g_from[i]);
                    }
                    if store {
                        columns.insert(pm.target, g_b);
                    }
                }
                for (&b, phi_b) in unknown.iter().zip(res) {
                    diag.insert(b, energy(p, &phi_b));
                    recent.insert(b, phi_b);
                }
            }
            let bound = -MIN_GAIN * e;
            if targets.iter().all(|&b| 2.0 * q * (mu[b] - mu[a]) >= bound) {
                continue; // the lower bound rules every move out
            }
            let g_a = match columns.get(&a) {
                Some(g) => g.clone(),
                None => take1(columns_of(&[a], solver, &mut diag, &mut recent, &mut out)?)?,
            };
            let g_aa = diag.get(&a).copied().unwrap_or(g_a[a]);
            // Delta E = 2 q (mu_b - mu_a) + q^2 (G_aa + G_bb - 2 G_ab), exact.
            let mut best: Option<(usize, f64)> = None;
            for &b in &targets {
                let Some(&g_bb) = diag.get(&b) else { continue };
                let de = 2.0 * q * (mu[b] - mu[a]) + q * q * (g_aa + g_bb - 2.0 * g_a[b]);
                if de < best.map_or(bound, |x| x.1) {
                    best = Some((b, de));
                }
            }
            let Some((b, de)) = best else { continue };
            let phi_b = match recent.take(b) {
                Some(phi_b) => phi_b,
                None => {
                    out.solves += 1;
                    out.recomputed += 1;
                    take1(solver.batch(vec![Job::Phi(unit_rhs(n, b))])?)?
                }
            };
            columns.remove(&a);
            pending = Some(Pending {
                target: b,
                q,
                g_from: g_a,
                phi_target: phi_b,
            });
            e += de;
            rhs[a] -= q;
            rhs[b] += q;
            k_local[b] = k;
            k_local[a] = 0;
            moved += 1;
        }
        if let Some(pm) = pending.take() {
            // The last move's column, for the stored columns of the next sweep
            // (without stored columns it would never be used).
            if store {
                out.solves += 1;
                let g_b = take1(solver.batch(vec![Job::Mu {
                    r: unit_rhs(n, pm.target),
                    phi: pm.phi_target,
                }])?)?;
                columns.insert(pm.target, g_b);
            }
        }
        out.moves += moved;
        if moved == 0 {
            break;
        }
        // Resynchronize once per sweep, so round-off cannot accumulate.
        let (phi, mu_fresh) = state(solver, rhs, &mut out)?;
        mu = mu_fresh;
        let fresh_e = energy(p, &phi);
        out.prediction_error = out
            .prediction_error
            .max((e - fresh_e).abs() / e_start.max(f64::MIN_POSITIVE));
        e = fresh_e;
    }
    out.batches = batches;
    out.energy_after = e;
    Ok(out)
}
