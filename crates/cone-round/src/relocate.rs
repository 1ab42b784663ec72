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
//! on where the cones are, and the energy is a quadratic form of `r`.
//! [`EnergyForm`] writes it as `E(r) = <y, y>` with `y` the image of `r`
//! under the forward substitution of the KKT factorization, and the image of
//! a unit right-hand side `e_v` is a sparse column `y_v`. Moving a cone of
//! index `k` (`q = k pi/2`) from `a` to `b` changes `r` by `q (e_b - e_a)`,
//! so `y` by `q (y_b - y_a)` and, exactly (the energy is quadratic),
//!
//! ```text
//!     E' - E = 2 q (<y_b, y> - <y_a, y>) + q^2 (|y_a|^2 + |y_b|^2 - 2 <y_a, y_b>).
//! ```
//!
//! Evaluating a move costs the columns of `a` and `b` (kept while memory
//! allows: they do not depend on the cones) and a few sparse dot products;
//! accepting it is a sparse update of `y`. No full solve is needed during the
//! search. Where the energy is zero to round-off (a cube's corners:
//! `E ~ 1e-29`) the acceptance threshold `1e-9 E` is too, but the quadratic
//! term of every move is not (the form is positive definite and well above
//! round-off), so no move is accepted there (tested).
//!
//! This replaced a search on Green's function columns (`L^{-1}` and the
//! multipliers, two full solves per evaluated target): on kitten (53K
//! vertices) 1467 full solves took 8.9 s; the same 314 moves now cost 990
//! sparse columns (2.7K nonzeros each, batched per visit) and take about 1.2 s.
//!
//! # The loop
//! Sweep over the cones in increasing vertex id. For each, evaluate every
//! admissible neighbour (interior, not a cone, not adjacent to a cone other
//! than the one moving, so cones stay isolated) exactly and move to the best
//! one if it lowers the energy by more than `1e-9 E`. Every sweep ends with a
//! fresh image `y` of the current `r`, so round-off cannot accumulate (the
//! mismatch is recorded as [`Relocation::prediction_error`]). Stop after a
//! sweep without moves (then no single one-edge move lowers the energy: a
//! local minimum) or after `max_sweeps` sweeps. Every accepted move lowers the
//! energy, so the loop cannot cycle, and its order is fixed, so the result is
//! deterministic.
//!
//! Measured alternatives (elephant, kitten, with the earlier solver): taking
//! the first improving neighbour instead of the best one needed about as many
//! evaluations; jumps of two or three rings per move needed more (every vertex
//! of the larger neighbourhood is evaluated) and did not end lower.
//!
//! The form is factorized without iterative refinement (its accuracy is
//! 1e-13 relative on regular meshes, 1e-8 on a strongly graded one); the
//! caller recomputes the final metric with the accuracy-checked constrained
//! solver, so these values only steer the search.

use std::collections::{HashMap, VecDeque};
use std::f64::consts::FRAC_PI_2;
use std::rc::Rc;

use incflat_solver::LocalProblem;
use incflat_solver::{Column, EnergyForm};

use crate::error::RoundError;

/// What relocation did on one component.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Relocation {
    /// Sweeps run (the last one moves nothing unless the cap was hit).
    pub sweeps: usize,
    /// Accepted moves.
    pub moves: usize,
    /// Sparse columns `y_v` computed.
    pub columns: usize,
    /// Batches they were computed in (one per cone visit that needed any).
    pub batches: usize,
    /// Columns computed again because the memory budget had evicted them.
    pub recomputed: usize,
    /// Largest mismatch, relative to the energy at the sweep's start, between
    /// the energy tracked by summing the predicted changes over a sweep and a
    /// fresh image at its end (round-off: the changes are exact).
    pub prediction_error: f64,
    /// `sum A phi^2` before relocation.
    pub energy_before: f64,
    /// `sum A phi^2` after (of the search's own form; the caller's final
    /// constrained solve agrees to its accuracy).
    pub energy_after: f64,
}

/// Relative energy decrease a move must reach to be accepted.
const MIN_GAIN: f64 = 1e-9;

/// Limits of one relocation run. The column budget only trades memory for
/// work: the result does not depend on it (a test checks it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// At most this many sweeps.
    pub max_sweeps: usize,
    /// At most this many stored nonzeros (12 bytes each) of columns `y_v` are
    /// kept, oldest evicted first; an evicted column is recomputed when
    /// needed again.
    pub column_budget: usize,
}

impl Limits {
    /// `max_sweeps` sweeps, 384 MiB of columns.
    pub fn new(max_sweeps: usize) -> Self {
        Self {
            max_sweeps,
            column_budget: 32 << 20,
        }
    }
}

/// The columns `y_v` computed so far, oldest evicted first beyond the budget,
/// and `|y_v|^2` of every vertex ever computed.
struct Columns {
    budget: usize,
    stored: usize,
    order: VecDeque<usize>,
    col: HashMap<usize, Rc<Column>>,
    norm2: HashMap<usize, f64>,
}

impl Columns {
    fn new(budget: usize) -> Self {
        Self {
            budget,
            stored: 0,
            order: VecDeque::new(),
            col: HashMap::new(),
            norm2: HashMap::new(),
        }
    }

    /// The columns of `vs`, computing the missing ones as one batch (evicting
    /// old ones beyond the budget only after `vs`'s are taken).
    fn get(&mut self, form: &mut EnergyForm, vs: &[usize], out: &mut Relocation) -> Vec<Rc<Column>> {
        let missing: Vec<usize> = vs.iter().copied().filter(|v| !self.col.contains_key(v)).collect();
        if !missing.is_empty() {
            out.batches += 1;
            out.columns += missing.len();
            for (&v, c) in missing.iter().zip(form.columns(&missing)) {
                if self.norm2.insert(v, form.norm2(&c)).is_some() {
                    out.recomputed += 1;
                }
                self.stored += c.nnz();
                self.col.insert(v, Rc::new(c));
                self.order.push_back(v);
            }
        }
        let cols: Vec<Rc<Column>> = vs.iter().map(|v| Rc::clone(&self.col[v])).collect();
        while self.stored > self.budget {
            let Some(old) = self.order.pop_front() else { break };
            if let Some(c) = self.col.remove(&old) {
                self.stored -= c.nnz();
            }
        }
        cols
    }
}

fn finite(e: f64, what: &str) -> Result<f64, RoundError> {
    if e.is_finite() {
        Ok(e)
    } else {
        Err(RoundError::Internal(format!("relocation: non-finite {what}")))
    }
}

/// Relocates the cones `k_local` (local numbering, `0` = no cone) of one
/// component in place, with [`Limits::new`]`(max_sweeps)`. `form` is the
/// energy form of every interior vertex's row (on a closed component all but
/// one); `rhs` is the right-hand side `k pi/2 - K` of the current cones on
/// every interior vertex and is updated with them. Returns what happened; the
/// caller recomputes the metric for the final `rhs`. On an error `rhs` and
/// `k_local` may be partly updated: see [`relocate_or_keep`].
pub fn relocate_component(
    p: &LocalProblem,
    form: &mut EnergyForm,
    rhs: &mut [f64],
    k_local: &mut [i32],
    max_sweeps: usize,
) -> Result<Relocation, RoundError> {
    relocate_component_with(p, form, rhs, k_local, Limits::new(max_sweeps))
}

/// [`relocate_component`] on copies: on success `rhs` and `k_local` take the
/// relocated cones; on an error they keep the greedy ones and the error is
/// returned beside `None`, for the caller to report (relocation only
/// improves a valid result, so its failure need not fail the stage).
pub fn relocate_or_keep(
    p: &LocalProblem,
    form: &mut EnergyForm,
    rhs: &mut [f64],
    k_local: &mut [i32],
    limits: Limits,
) -> (Option<Relocation>, Option<RoundError>) {
    let (mut r, mut k) = (rhs.to_vec(), k_local.to_vec());
    match relocate_component_with(p, form, &mut r, &mut k, limits) {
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
    form: &mut EnergyForm,
    rhs: &mut [f64],
    k_local: &mut [i32],
    limits: Limits,
) -> Result<Relocation, RoundError> {
    let n = p.n();
    if form.n() != n || rhs.len() != n || k_local.len() != n {
        return Err(RoundError::Internal(
            "relocation: lengths do not match the component".into(),
        ));
    }
    let mut out = Relocation::default();
    let mut y = form.image(rhs);
    let mut e = finite(form.energy(&y), "energy")?;
    out.energy_before = e;
    let mut cols = Columns::new(limits.column_budget);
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
            if targets.is_empty() {
                continue;
            }
            let mut vs = Vec::with_capacity(targets.len() + 1);
            vs.push(a);
            vs.extend(&targets);
            let c = cols.get(form, &vs, &mut out);
            let (ya, n2a) = (&c[0], cols.norm2[&a]);
            let da = form.dot(ya, &y);
            // Delta E = 2 q (<y_b, y> - <y_a, y>) + q^2 (|y_a|^2 + |y_b|^2 - 2 <y_a, y_b>), exact.
            let bound = -MIN_GAIN * e;
            let mut best: Option<(usize, f64)> = None;
            for (t, (&b, yb)) in targets.iter().zip(&c[1..]).enumerate() {
                let de = 2.0 * q * (form.dot(yb, &y) - da) + q * q * (n2a + cols.norm2[&b] - 2.0 * form.cross(ya, yb));
                if de < best.map_or(bound, |x| x.1) {
                    best = Some((t, de));
                }
            }
            let Some((t, de)) = best else { continue };
            let (b, yb) = (targets[t], &c[1 + t]);
            form.add(&mut y, q, yb);
            form.add(&mut y, -q, ya);
            e = finite(e + de, "energy change")?;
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
        y = form.image(rhs);
        let fresh_e = finite(form.energy(&y), "energy")?;
        out.prediction_error = out
            .prediction_error
            .max((e - fresh_e).abs() / e_start.max(f64::MIN_POSITIVE));
        e = fresh_e;
    }
    out.energy_after = e;
    Ok(out)
}
