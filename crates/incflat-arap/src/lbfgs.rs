//! L-BFGS with a backtracking (Armijo) line search on the ARAP energy plus the
//! inversion penalty, preconditioned by the global step's matrix, optionally
//! guarded so that no step degenerates a positive triangle.

use faer::c64;

use crate::penalty::{max_step_margin, objective, objective_parts, Penalty};
use crate::ArapProblem;

/// Settings of one [`lbfgs`] run.
#[derive(Clone, Copy)]
pub struct LbfgsOptions<'a> {
    /// Weight of the inversion penalty.
    pub mu: f64,
    /// The least area a face's penalty is weighted with (0: plain areas).
    pub area_floor: f64,
    /// At most this many iterations.
    pub max_iterations: u32,
    /// Stop when the relative decrease of one step falls below this.
    pub tolerance: f64,
    /// Cut every step short of degenerating a triangle with `det J > 0`.
    pub step_guard: bool,
    /// With `step_guard`, keep every positive triangle's `det J` above
    /// `min(guard_margin, det_0 / 2)` ([`crate::penalty::max_step_margin`]; 0: down to 0).
    pub guard_margin: f64,
    /// The initial inverse Hessian applied to a gradient (the global matrix's solve).
    pub precondition: &'a dyn Fn(&[c64]) -> Vec<c64>,
    /// Stop early when this holds of the current unknowns (checked every 5 iterations).
    pub done: &'a dyn Fn(&[c64]) -> bool,
}

pub(crate) fn re_dot(a: &[c64], b: &[c64]) -> f64 {
    a.iter().zip(b).map(|(p, q)| p.re * q.re + p.im * q.im).sum()
}

/// Outcome of [`lbfgs`].
#[derive(Clone, Copy, Debug)]
pub struct Minimized {
    /// Iterations run.
    pub iterations: u32,
}

/// L-BFGS (memory 8) on `F(., mu)` (the ARAP energy plus `mu` times the
/// inversion penalty, [`crate::penalty`]) from `x`, with `precondition(g)` as
/// the initial inverse Hessian; stops after `max_iterations`, when a line
/// search fails, when the relative decrease falls below `tolerance`, or when
/// `done(x)` (checked every 5 iterations). With `arap_history`, pushes the ARAP
/// energy (the objective without penalty) after every step. With `step_guard`,
/// no step lets a triangle with `det J > 0` reach `det J = 0` (so no cone fan
/// can change its winding).
pub fn lbfgs(
    p: ArapProblem<'_>,
    x: &mut Vec<c64>,
    o: &LbfgsOptions<'_>,
    mut arap_history: Option<&mut Vec<f64>>,
) -> Minimized {
    let LbfgsOptions {
        mu,
        area_floor,
        max_iterations,
        tolerance,
        step_guard: guard,
        guard_margin,
        precondition,
        done,
    } = *o;
    const MEMORY: usize = 8;
    let pen = Penalty { mu, area_floor };
    let mut g = Vec::new();
    let mut value = objective(p, x, pen, Some(&mut g));
    let mut hist: std::collections::VecDeque<(Vec<c64>, Vec<c64>, f64)> = std::collections::VecDeque::new();
    let mut iterations = 0;
    while iterations < max_iterations {
        iterations += 1;
        // Two-loop recursion.
        let mut q = g.clone();
        let mut alphas = Vec::with_capacity(hist.len());
        for (s, y, rho) in hist.iter().rev() {
            let a = rho * re_dot(s, &q);
            for (qi, yi) in q.iter_mut().zip(y) {
                *qi -= yi * a;
            }
            alphas.push(a);
        }
        let mut r = precondition(&q);
        for ((s, y, rho), a) in hist.iter().zip(alphas.iter().rev()) {
            let b = rho * re_dot(y, &r);
            for (ri, si) in r.iter_mut().zip(s) {
                *ri += si * (a - b);
            }
        }
        let d: Vec<c64> = r.iter().map(|v| -v).collect();
        let slope = re_dot(&g, &d);
        if slope >= 0.0 {
            // Not a descent direction: retry once without memory; at a
            // stationary point (zero gradient) there is nothing to do.
            if hist.is_empty() {
                break;
            }
            hist.clear();
            continue;
        }
        // Backtracking (Armijo); with `guard`, from at most 0.9 times the step
        // at which a positive triangle would degenerate.
        let mut t = if guard {
            (0.9 * max_step_margin(p, x, &d, guard_margin)).min(1.0)
        } else {
            1.0
        };
        // The first trial usually passes: it is evaluated with its gradient
        // (and ARAP part), which are then not recomputed.
        let mut accepted = None;
        for attempt in 0..40 {
            let trial: Vec<c64> = x.iter().zip(&d).map(|(xi, di)| xi + di * t).collect();
            let mut g_trial = Vec::new();
            let (v, arap) = objective_parts(p, &trial, pen, (attempt == 0).then_some(&mut g_trial));
            if v.is_finite() && v <= value + 1e-4 * t * slope {
                accepted = Some((trial, v, arap, (attempt == 0).then_some(g_trial)));
                break;
            }
            t *= 0.5;
        }
        let Some((trial, v, arap, g_trial)) = accepted else {
            break;
        };
        let g_new = match g_trial {
            Some(g) => g,
            None => {
                let mut g = Vec::new();
                let _ = objective(p, &trial, pen, Some(&mut g));
                g
            }
        };
        let s: Vec<c64> = trial.iter().zip(x.iter()).map(|(a, b)| a - b).collect();
        let y: Vec<c64> = g_new.iter().zip(&g).map(|(a, b)| a - b).collect();
        let sy = re_dot(&s, &y);
        if sy > 1e-300 {
            hist.push_back((s, y, 1.0 / sy));
            if hist.len() > MEMORY {
                hist.pop_front();
            }
        }
        let decrease = (value - v) / value.abs().max(f64::MIN_POSITIVE);
        *x = trial;
        g = g_new;
        value = v;
        if let Some(h) = arap_history.as_deref_mut() {
            h.push(arap);
        }
        if decrease < tolerance || (iterations % 5 == 0 && done(x)) {
            break;
        }
    }
    Minimized { iterations }
}
