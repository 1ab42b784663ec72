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
//! definite), so `2 q (mu_b - mu_a)` bounds the change from below and
//! neighbours whose bound cannot reach the acceptance threshold need no solve.
//!
//! # The loop
//! Sweep over the cones in increasing vertex id. For each, rank the admissible
//! neighbours (interior, not a cone, not adjacent to a cone other than the one
//! moving, so cones stay isolated) by the estimated change (`G_bb` taken as
//! `G_aa` until known) and move to the first whose exact change lowers the
//! energy by more than `1e-9 E`. Every sweep ends with a fresh solve for `mu`,
//! so round-off cannot accumulate. Stop after a sweep without moves (then no
//! single one-edge move lowers the energy: a local minimum) or after
//! `max_sweeps` sweeps. Every accepted move lowers the energy, so the loop
//! cannot cycle, and its order is fixed, so the result is deterministic.
//!
//! Measured (elephant, kitten): the first improving neighbour needs fewer
//! solves than the best one for the same final energy (within 3%); jumps of
//! two or three rings per move need more solves (every vertex of the larger
//! neighbourhood needs its `G_bb`) and did not end lower.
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
use faer::{Col, Side};

use crate::round::RoundError;

/// What relocation did on one component.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Relocation {
    /// Sweeps run (the last one moves nothing unless the cap was hit).
    pub sweeps: usize,
    /// Accepted moves.
    pub moves: usize,
    /// Linear solves (Green's function columns, diagonal entries, resynchronizations).
    pub solves: usize,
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

/// The solves relocation needs, for a fixed constraint set.
pub trait RelocationSolver {
    /// The minimizer `phi` for the right-hand side `r`, and its multipliers
    /// `mu` if they come at no extra cost.
    fn phi(&mut self, r: &[f64]) -> Result<(Vec<f64>, Option<Vec<f64>>), RoundError>;
    /// The multipliers `mu` for `r`, whose minimizer is `phi`.
    fn mu(&mut self, r: &[f64], phi: &[f64]) -> Result<Vec<f64>, RoundError>;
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

    fn solve(&self, rhs: &[f64]) -> Result<Vec<f64>, RoundError> {
        use faer::linalg::solvers::SolveCore;
        let mut x = Col::<f64>::from_fn(rhs.len(), |i| rhs[i]);
        self.llt.solve_in_place_with_conj(faer::Conj::No, x.as_mat_mut());
        let x: Vec<f64> = (0..rhs.len()).map(|i| x[i]).collect();
        if x.iter().all(|v| v.is_finite()) {
            Ok(x)
        } else {
            Err(RoundError::Solve {
                component: self.component,
                source: SolveError::NonFiniteInput("relocation solve"),
            })
        }
    }
}

impl RelocationSolver for ClosedSolver<'_> {
    fn phi(&mut self, r: &[f64]) -> Result<(Vec<f64>, Option<Vec<f64>>), RoundError> {
        // The row of vertex 0 is implied (sum (L phi)_i = 0): use -sum of the others.
        let mut rhs = r.to_vec();
        rhs[0] = -r[1..].iter().sum::<f64>();
        let mut x = self.solve(&rhs)?;
        let a = &self.p.areas;
        let mean = x.iter().zip(a).map(|(x, a)| x * a).sum::<f64>() / a.iter().sum::<f64>();
        for v in &mut x {
            *v -= mean;
        }
        Ok((x, None))
    }

    fn mu(&mut self, _r: &[f64], phi: &[f64]) -> Result<Vec<f64>, RoundError> {
        // D phi sums to zero (phi is area-mean-free), so this is L mu = D phi
        // with mu_0 = 0, the multiplier of the left-out row.
        let dphi: Vec<f64> = phi.iter().zip(&self.p.areas).map(|(f, a)| f * a).collect();
        self.solve(&dphi)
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
    fn phi(&mut self, r: &[f64]) -> Result<(Vec<f64>, Option<Vec<f64>>), RoundError> {
        let s = self.solver.solve(self.constrained, r).map_err(|source| RoundError::Solve {
            component: self.component,
            source,
        })?;
        // The solver's multipliers satisfy D phi + L_C^T lambda = 0: mu = -lambda.
        Ok((s.phi, Some(s.lambda.iter().map(|l| -l).collect())))
    }

    fn mu(&mut self, r: &[f64], _phi: &[f64]) -> Result<Vec<f64>, RoundError> {
        let (_, mu) = self.phi(r)?;
        mu.ok_or_else(|| RoundError::Internal("relocation: no multipliers".into()))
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

/// At most this many `f64` are kept for the cones' Green's function columns
/// (256 MiB); beyond that a column is recomputed whenever it is needed.
const COLUMN_BUDGET: usize = 1 << 25;

/// Relocates the cones `k_local` (local numbering, `0` = no cone) of one
/// component in place. `rhs` is the right-hand side `k pi/2 - K` of the
/// current cones and is updated with them. A cone may jump to any admissible
/// vertex within `rings` edges. Returns what happened; the caller recomputes
/// the metric for the final `rhs`.
pub fn relocate_component(
    p: &LocalProblem,
    solver: &mut dyn RelocationSolver,
    rhs: &mut [f64],
    k_local: &mut [i32],
    max_sweeps: usize,
    rings: usize,
) -> Result<Relocation, RoundError> {
    let n = p.n();
    let mut out = Relocation::default();
    let (phi, mu0) = solver.phi(rhs)?;
    let mut mu = match mu0 {
        Some(mu) => mu,
        None => {
            out.solves += 1;
            solver.mu(rhs, &phi)?
        }
    };
    out.solves += 1;
    let mut e = energy(p, &phi);
    out.energy_before = e;
    let n_cones = k_local.iter().filter(|&&k| k != 0).count();
    let store = n_cones.saturating_mul(n) <= COLUMN_BUDGET;
    // Green's function columns g_v = S^-1 e_v of the current cone positions
    // (by vertex) and the diagonal G_vv of every vertex seen.
    let mut columns: HashMap<usize, Vec<f64>> = HashMap::new();
    let mut diag: HashMap<usize, f64> = HashMap::new();
    // The column of `v` (and its diagonal entry), computed or from the store.
    let column = |v: usize, phi_v: Option<Vec<f64>>, out: &mut Relocation, columns: &mut HashMap<usize, Vec<f64>>, diag: &mut HashMap<usize, f64>, solver: &mut dyn RelocationSolver| -> Result<Vec<f64>, RoundError> {
        if let Some(g) = columns.get(&v) {
            return Ok(g.clone());
        }
        let r = unit_rhs(n, v);
        let (phi_v, mu_v) = match phi_v {
            Some(phi_v) => (phi_v, None),
            None => {
                out.solves += 1;
                solver.phi(&r)?
            }
        };
        diag.insert(v, energy(p, &phi_v));
        let g = match mu_v {
            Some(g) => g,
            None => {
                out.solves += 1;
                solver.mu(&r, &phi_v)?
            }
        };
        Ok(g)
    };
    let mut seen = vec![0usize; n];
    let mut stamp = 0usize;
    let mut ring: Vec<usize> = Vec::new();
    while out.sweeps < max_sweeps {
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
            let bound = -MIN_GAIN * e;
            // Admissible targets within `rings` edges (breadth first, by id).
            stamp += 1;
            ring.clear();
            ring.push(a);
            seen[a] = stamp;
            let mut start = 0;
            for _ in 0..rings {
                let end = ring.len();
                for idx in start..end {
                    let v = ring[idx];
                    for &w in p.neighbors(v) {
                        if seen[w] != stamp {
                            seen[w] = stamp;
                            ring.push(w);
                        }
                    }
                }
                start = end;
            }
            let admissible = |b: usize| {
                b != a
                    && p.interior[b]
                    && k_local[b] == 0
                    && p.neighbors(b).iter().all(|&x| x == a || k_local[x] == 0)
            };
            // Lower bound first: Delta E >= 2 q (mu_b - mu_a).
            let promising: Vec<usize> = ring
                .iter()
                .copied()
                .filter(|&b| admissible(b) && 2.0 * q * (mu[b] - mu[a]) < bound)
                .collect();
            if promising.is_empty() {
                continue;
            }
            let g_a = column(a, None, &mut out, &mut columns, &mut diag, solver)?;
            let g_aa = diag.get(&a).copied().unwrap_or(g_a[a]);
            if store {
                columns.insert(a, g_a.clone());
            }
            // Delta E = 2 q (mu_b - mu_a) + q^2 (G_aa + G_bb - 2 G_ab), with
            // G_bb estimated by G_aa until it is known.
            let change = |b: usize, g_bb: f64| 2.0 * q * (mu[b] - mu[a]) + q * q * (g_aa + g_bb - 2.0 * g_a[b]);
            let mut ranked: Vec<(f64, usize)> = promising
                .iter()
                .map(|&b| (change(b, diag.get(&b).copied().unwrap_or(g_aa)), b))
                .collect();
            ranked.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            let mut accepted: Option<(usize, f64, Option<Vec<f64>>)> = None;
            for &(est, b) in &ranked {
                if est >= bound && diag.contains_key(&b) {
                    continue;
                }
                let (g_bb, phi_b) = match diag.get(&b) {
                    Some(&d) => (d, None),
                    None => {
                        out.solves += 1;
                        let (phi_b, _) = solver.phi(&unit_rhs(n, b))?;
                        let d = energy(p, &phi_b);
                        diag.insert(b, d);
                        (d, Some(phi_b))
                    }
                };
                let de = change(b, g_bb);
                if de < bound {
                    accepted = Some((b, de, phi_b));
                    break;
                }
            }
            let Some((b, de, phi_b)) = accepted else { continue };
            let g_b = column(b, phi_b, &mut out, &mut columns, &mut diag, solver)?;
            for i in 0..n {
                mu[i] += q * (g_b[i] - g_a[i]);
            }
            columns.remove(&a);
            if store {
                columns.insert(b, g_b);
            }
            e += de;
            rhs[a] -= q;
            rhs[b] += q;
            k_local[b] = k;
            k_local[a] = 0;
            moved += 1;
        }
        out.moves += moved;
        if moved == 0 {
            break;
        }
        // Resynchronize once per sweep, so round-off cannot accumulate.
        let (phi, mu0) = solver.phi(rhs)?;
        out.solves += 1;
        mu = match mu0 {
            Some(mu) => mu,
            None => {
                out.solves += 1;
                solver.mu(rhs, &phi)?
            }
        };
        let fresh_e = energy(p, &phi);
        out.prediction_error = out.prediction_error.max((e - fresh_e).abs() / e_start.max(f64::MIN_POSITIVE));
        e = fresh_e;
    }
    out.energy_after = e;
    Ok(out)
}
