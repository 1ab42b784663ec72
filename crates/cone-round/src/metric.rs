//! The metric the rounding loop re-solves after every step: either a
//! constrained solve per step, or (the default) the free candidates'
//! right-hand sides over one energy form ([`FreeRhs`]).
//!
//! In the rounding the free vertices are exactly the candidates not rounded
//! yet, and every other interior vertex is fixed (`-K_i` when flat,
//! `k pi/2 - K_i` when rounded); a closed component pins its last interior
//! vertex that is not a candidate. Each rounding step fixes one candidate,
//! which costs `O(m^2 + m nnz)` instead of a constrained solve of the whole
//! mesh: on kitten (53K vertices, 40 candidates) the greedy rounding takes
//! milliseconds where the constrained solves took about 3 s. The free
//! curvatures are `K_j + t_j`, the fixed ones `K_i + d_i`. Relocation then
//! runs on the same energy form, and the final metric is one refined solve on
//! the same factorization.
//!
//! The constrained-solve path ([`Metric::Solved`]) remains for `solver =
//! "naive"` (the reference), for more than [`FORM_MAX`] candidates (the
//! dense `m x m` work), for a closed component whose every vertex is a
//! candidate (nothing to pin), for no candidates at all (nothing to round), and
//! if the free-candidate problem cannot be set up.

use incflat_solver::LocalProblem;
use incflat_solver::SolverChoice;
use incflat_solver::{ConstrainedSolver, EnergyForm, FreeRhs};

use crate::error::RoundError;

/// At most this many candidates use the free-candidate problem.
pub const FORM_MAX: usize = 512;

/// The rounding loop's metric.
pub enum Metric {
    /// One constrained solve per step.
    Solved(Box<Solved>),
    /// The free-candidate problem on one energy form.
    Form(Box<FormMetric>),
}

/// One constrained solve per step.
pub struct Solved {
    choice: SolverChoice,
    component: u32,
    solver: Option<ConstrainedSolver>,
    phi: Vec<f64>,
    kappa: Vec<f64>,
}

impl Solved {
    fn resolve(&mut self, p: &LocalProblem, constrained: &[bool], rhs: &[f64]) -> Result<(), RoundError> {
        (self.phi, self.kappa) = solve_step(p, self.choice, self.component, &mut self.solver, constrained, rhs)?;
        Ok(())
    }
}

/// The free-candidate problem and the curvatures it gives.
pub struct FormMetric {
    free: FreeRhs,
    component: u32,
    /// `K + L phi` on interior vertices (NaN on the boundary: never read).
    kappa: Vec<f64>,
}

fn solve_err(component: u32) -> impl Fn(incflat_solver::SolveError) -> RoundError {
    move |source| RoundError::Solve { component, source }
}

impl Metric {
    /// The metric for candidates `is_cand` (local flags) of component `p`,
    /// starting from the flattening's `phi0` (local).
    pub fn new(
        p: &LocalProblem,
        choice: SolverChoice,
        component: u32,
        is_cand: &[bool],
        phi0: Vec<f64>,
    ) -> Result<Self, RoundError> {
        let n = p.n();
        let closed = p.interior.iter().all(|&b| b);
        let m = (0..n).filter(|&i| is_cand[i]).count();
        let pinned = if closed {
            (0..n).rev().find(|&i| !is_cand[i])
        } else {
            None
        };
        if choice == SolverChoice::Incremental && m > 0 && m <= FORM_MAX && (!closed || pinned.is_some()) {
            let d: Vec<f64> = p.curvature.iter().map(|k| -k).collect();
            if let Ok(free) = FreeRhs::new(&p.laplacian, &p.areas, &p.interior, is_cand, &d, pinned) {
                let mut f = FormMetric {
                    free,
                    component,
                    kappa: vec![f64::NAN; n],
                };
                f.free.curvatures_into(&p.curvature, &mut f.kappa);
                return Ok(Metric::Form(Box::new(f)));
            }
        }
        let kappa = p.curvature_of(&phi0);
        Ok(Metric::Solved(Box::new(Solved {
            choice,
            component,
            solver: None,
            phi: phi0,
            kappa,
        })))
    }

    /// Re-solves for the constraint set `constrained` and right-hand side
    /// `rhs` (read where constrained). Constraints are only ever added.
    pub fn resolve(&mut self, p: &LocalProblem, constrained: &[bool], rhs: &[f64]) -> Result<(), RoundError> {
        match self {
            Metric::Solved(s) => s.resolve(p, constrained, rhs),
            Metric::Form(f) => {
                f.free.sync(constrained, rhs).map_err(solve_err(f.component))?;
                f.free.curvatures_into(&p.curvature, &mut f.kappa);
                Ok(())
            }
        }
    }

    /// The curvature `K + L phi` of every interior vertex (the form path
    /// leaves boundary vertices NaN: the loop never reads them).
    pub fn kappa(&self) -> &[f64] {
        match self {
            Metric::Solved(s) => &s.kappa,
            Metric::Form(f) => &f.kappa,
        }
    }

    /// `sum A phi^2` of the current metric.
    pub fn energy(&self, p: &LocalProblem) -> f64 {
        match self {
            Metric::Solved(s) => energy(p, &s.phi),
            Metric::Form(f) => f.free.energy(),
        }
    }

    /// The energy form of every interior vertex's row (all but one on a
    /// closed component), if this metric has one.
    pub fn form(&mut self) -> Option<&mut EnergyForm> {
        match self {
            Metric::Solved(_) => None,
            Metric::Form(f) => Some(f.free.form_mut()),
        }
    }

    /// The accuracy-checked metric for the final right-hand side `rhs` of
    /// every interior vertex (`constrained` as the loop left it).
    pub fn final_phi(&mut self, p: &LocalProblem, constrained: &[bool], rhs: &[f64]) -> Result<Vec<f64>, RoundError> {
        match self {
            Metric::Solved(s) => {
                s.resolve(p, constrained, rhs)?;
                Ok(s.phi.clone())
            }
            Metric::Form(f) => Ok(f.free.form_mut().solve(rhs).map_err(solve_err(f.component))?.phi),
        }
    }

    /// The current metric: the constrained path's last solve; the form path
    /// solves (refined) for its current right-hand sides.
    pub fn current_phi(&mut self) -> Result<Vec<f64>, RoundError> {
        match self {
            Metric::Solved(s) => Ok(s.phi.clone()),
            Metric::Form(f) => Ok(f.free.solve().map_err(solve_err(f.component))?.phi),
        }
    }
}

/// One solve of the rounding loop: builds the component's solver on first use
/// and returns the new `phi` and curvature `K + L phi`.
pub(crate) fn solve_step(
    p: &LocalProblem,
    choice: SolverChoice,
    component: u32,
    solver: &mut Option<ConstrainedSolver>,
    constrained: &[bool],
    rhs: &[f64],
) -> Result<(Vec<f64>, Vec<f64>), RoundError> {
    let s = match solver {
        Some(s) => s,
        None => solver.insert(
            p.solver(choice)
                .map_err(|source| RoundError::Solve { component, source })?,
        ),
    };
    let phi = s
        .solve(constrained, rhs)
        .map_err(|source| RoundError::Solve { component, source })?
        .phi;
    let kappa = p.curvature_of(&phi);
    Ok((phi, kappa))
}

/// `sum A phi^2`.
pub(crate) fn energy(p: &LocalProblem, phi: &[f64]) -> f64 {
    phi.iter().zip(&p.areas).map(|(f, a)| a * f * f).sum()
}
