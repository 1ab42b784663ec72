//! The flattening loop on one component (paper section 5, algorithm
//! "Flattening"), with the safeguards of [`crate::FlattenConfig`].
//!
//! State: `Omega` (flattened: constrained to `kappa_i = 0`), `frozen`
//! (saturated candidates: constrained to `kappa_i = +-sat_value`), and the free
//! candidates (the other interior vertices). Every solve imposes
//! `(L phi)_i = target_i - K_i` on `Omega ∪ frozen`, with target 0 or the frozen
//! value. All loops scan vertices in increasing local id, so results are
//! deterministic.
//!
//! Solves: the incremental constrained solver while many vertices are free;
//! once at most [`FREE_MAX`] are, the loop switches to the free vertices'
//! right-hand sides ([`FreeRhs`]: one factorization of every interior row,
//! then a small dense problem per step), and a refined solve on that
//! factorization gives the final metric. On kitten (53K vertices) the last
//! 38 of 62 solves then take 0.1 s instead of about 2.5 s.

use std::time::Instant;

use crate::config::FlattenConfig;
use crate::{FlattenError, SolverChoice, StepRecord};
use incflat_solver::{ConstrainedSolver, FreeRhs, LocalProblem, RefactorReason, SolveStats};

/// The outcome on one component, in local numbering.
pub(crate) struct ComponentOutcome {
    pub(crate) phi: Vec<f64>,
    pub(crate) kappa: Vec<f64>,
    /// Local ids of the candidates (free and frozen).
    pub(crate) candidates: Vec<usize>,
    pub(crate) n_steps: u64,
    pub(crate) n_solves: u64,
    pub(crate) final_eps: f64,
    pub(crate) energy: f64,
    pub(crate) max_flat_residual: f64,
    /// The largest residual of `max_flat_residual`'s vertices relative to its
    /// row's scale ([`LocalProblem::curvature_scales`]), its vertex and its
    /// absolute residual.
    pub(crate) max_flat_residual_rel: (f64, usize, f64),
    pub(crate) stop_reason: &'static str,
}

/// Curvatures below this are numerically zero: such a vertex is never reported
/// as a candidate.
const FLAT: f64 = 1e-9;

/// Relative difference below which two curvature magnitudes count as tied.
const TIE: f64 = 1e-9;

/// Once at most this many interior vertices are free, the loop continues on
/// the free vertices' right-hand sides ([`FreeRhs`]): one factorization of
/// every interior row, then a small dense problem per step instead of a
/// constrained solve of the whole mesh.
const FREE_MAX: usize = 256;

/// `sum A phi^2`.
fn energy_of(p: &LocalProblem, phi: &[f64]) -> f64 {
    phi.iter().zip(&p.areas).map(|(f, a)| a * f * f).sum()
}

struct State<'p> {
    p: &'p LocalProblem,
    solver: ConstrainedSolver,
    omega: Vec<bool>,
    frozen: Vec<bool>,
    constrained: Vec<bool>,
    rhs: Vec<f64>,
    phi: Vec<f64>,
    kappa: Vec<f64>,
    /// `sum A phi^2` of the current metric.
    energy: f64,
    n_solves: u64,
    last: SolveStats,
    /// The free-right-hand-side problem, once the free vertices are few
    /// (then `phi` and the boundary's `kappa` are stale until [`State::finish`]).
    free_rhs: Option<FreeRhs>,
    /// Whether the loop may switch to it (the incremental solver path, and
    /// no failed attempt).
    allow_free: bool,
}

impl State<'_> {
    fn n_flat(&self) -> usize {
        self.omega.iter().filter(|&&o| o).count()
    }
    /// Interior and not flattened: a candidate (free or frozen).
    fn unflattened(&self, i: usize) -> bool {
        self.p.interior[i] && !self.omega[i]
    }
    /// A free candidate: unflattened and not frozen.
    fn free(&self, i: usize) -> bool {
        self.unflattened(i) && !self.frozen[i]
    }
    fn n_free(&self) -> usize {
        (0..self.p.n()).filter(|&i| self.free(i)).count()
    }
    fn energy(&self) -> f64 {
        self.energy
    }
    fn any_adjacent_unflattened(&self) -> bool {
        (0..self.p.n()).any(|i| self.unflattened(i) && self.p.neighbors(i).iter().any(|&j| self.unflattened(j)))
    }
    /// Re-solves with the current constraints and updates the curvatures.
    fn solve(&mut self, component: u32) -> Result<f64, FlattenError> {
        let t = Instant::now();
        let p = self.p;
        for i in 0..p.n() {
            self.constrained[i] = self.omega[i] || self.frozen[i];
        }
        let err = |source| FlattenError::Solve { component, source };
        let n_free = (0..p.n()).filter(|&i| p.interior[i] && !self.constrained[i]).count();
        let mut switched = false;
        if self.free_rhs.is_none() && self.allow_free && n_free <= FREE_MAX {
            let free: Vec<bool> = (0..p.n()).map(|i| p.interior[i] && !self.constrained[i]).collect();
            let closed = p.interior.iter().all(|&b| b);
            let pinned = if closed {
                (0..p.n()).rev().find(|&i| self.constrained[i])
            } else {
                None
            };
            match FreeRhs::new(&p.laplacian, &p.areas, &p.interior, &free, &self.rhs, pinned) {
                Ok(f) => {
                    self.free_rhs = Some(f);
                    switched = true;
                }
                // The constrained solver stays; it does not need this path.
                Err(_) => self.allow_free = false,
            }
        }
        if let Some(f) = &mut self.free_rhs {
            if !switched {
                f.sync(&self.constrained, &self.rhs).map_err(err)?;
            }
            f.curvatures_into(&p.curvature, &mut self.kappa);
            self.energy = f.energy();
            let secs = t.elapsed().as_secs_f64();
            self.last = SolveStats {
                refactored: switched.then_some(RefactorReason::FreeSet),
                t_factor: if switched { secs } else { 0.0 },
                t_update: if switched { 0.0 } else { secs },
                ..Default::default()
            };
        } else {
            let sol = self.solver.solve(&self.constrained, &self.rhs).map_err(err)?;
            self.phi = sol.phi;
            self.last = sol.stats;
            self.kappa = p.curvature_of(&self.phi);
            self.energy = energy_of(p, &self.phi);
        }
        self.n_solves += 1;
        Ok(t.elapsed().as_secs_f64())
    }

    /// The accurate metric of the final constraints: after the switch to the
    /// free-right-hand-side problem, one refined solve on its factorization.
    fn finish(&mut self, component: u32) -> Result<(), FlattenError> {
        if let Some(f) = &self.free_rhs {
            let sol = f.solve().map_err(|source| FlattenError::Solve { component, source })?;
            self.phi = sol.phi;
            self.kappa = self.p.curvature_of(&self.phi);
            self.energy = energy_of(self.p, &self.phi);
        }
        Ok(())
    }
    fn record(&self, component: u32, eps: f64, n_new: usize, n_forced: usize, seconds: f64) -> StepRecord {
        StepRecord {
            component,
            eps,
            n_new: n_new as u64,
            n_forced: n_forced as u64,
            n_flattened: self.n_flat() as u64,
            n_unflattened: (0..self.p.n()).filter(|&i| self.unflattened(i)).count() as u64,
            energy: self.energy(),
            seconds,
            refactored: self.last.refactored.map(|r| format!("{r:?}")),
            bordered: self.last.bordered,
            refinement_steps: self.last.refinement_steps,
            t_factor: self.last.t_factor,
            t_update: self.last.t_update,
            t_solve: self.last.t_solve,
        }
    }
}

/// Runs the loop on one component.
pub(crate) fn flatten_component(
    p: &LocalProblem,
    cfg: &FlattenConfig,
    component: u32,
    history: &mut Vec<StepRecord>,
    progress: &mut dyn FnMut(&StepRecord),
) -> Result<ComponentOutcome, FlattenError> {
    let n = p.n();
    let solver = p
        .solver(cfg.solver)
        .map_err(|source| FlattenError::Solve { component, source })?;
    let mut s = State {
        p,
        solver,
        omega: vec![false; n],
        frozen: vec![false; n],
        constrained: vec![false; n],
        rhs: p.curvature.iter().map(|k| -k).collect(),
        phi: vec![0.0; n],
        kappa: p.curvature.clone(),
        energy: 0.0,
        n_solves: 0,
        last: Default::default(),
        free_rhs: None,
        allow_free: cfg.solver == SolverChoice::Incremental,
    };
    // A closed component keeps at least one free vertex: the constraint rows
    // would otherwise be dependent (the curvatures sum to 2 pi chi).
    let closed = p.interior.iter().all(|&b| b);
    let n_interior = p.interior.iter().filter(|&&b| b).count();
    let mut eps = cfg.initial_threshold;
    let mut steps = 0u64;
    let mut stop = if n_interior == 0 { "no-interior" } else { "isolated" };
    // With no interior vertex there is nothing to flatten.
    loop {
        if n_interior == 0 {
            break;
        }
        if eps.is_nan() || eps > cfg.max_threshold {
            return Err(FlattenError::Runaway {
                component,
                eps,
                unflattened: (0..n).filter(|&i| s.unflattened(i)).count(),
            });
        }
        // Saturation: a free candidate whose |curvature| reached the trigger becomes
        // a frozen candidate (curvature fixed at +-sat_value) and its free neighbours
        // are flattened; next to an existing frozen vertex it is flattened instead.
        if let Some(trigger) = cfg.saturation {
            if saturate(&mut s, trigger, cfg.saturation_value, closed) {
                let seconds = s.solve(component)?;
                history.push(s.record(component, eps, 0, 0, seconds));
                if let Some(last) = history.last() {
                    progress(last);
                }
                continue;
            }
        }
        let weak_left = cfg
            .min_candidate
            .is_some_and(|w| (0..n).any(|i| s.free(i) && s.kappa[i].abs() < w));
        if !s.any_adjacent_unflattened() && !weak_left {
            break;
        }
        let mut new: Vec<usize> = (0..n).filter(|&i| s.free(i) && s.kappa[i].abs() < eps).collect();
        let mut forced: Vec<usize> = Vec::new();
        if cfg.dipole_rule {
            for i in 0..n {
                if !s.free(i) || s.kappa[i].abs() < eps {
                    continue;
                }
                // The weaker end of an opposite-sign pair of adjacent unflattened
                // vertices. Ties (equal magnitudes up to round-off, as on symmetric
                // meshes) flatten both ends, so the rule does not depend on labels.
                let ki = s.kappa[i];
                let weaker = p
                    .neighbors(i)
                    .iter()
                    .any(|&j| s.unflattened(j) && ki * s.kappa[j] < 0.0 && ki.abs() <= s.kappa[j].abs() * (1.0 + TIE));
                if weaker {
                    forced.push(i);
                }
            }
        }
        if new.is_empty() && forced.is_empty() && cfg.cluster_threshold.is_some_and(|c| eps >= c) {
            forced = resolve_clusters(&s);
        }
        if new.is_empty() && forced.is_empty() {
            // No solve is needed until the threshold passes the weakest free vertex.
            let amin = (0..n)
                .filter(|&i| s.free(i))
                .map(|i| s.kappa[i].abs())
                .fold(f64::INFINITY, f64::min);
            let amin = if amin.is_finite() { amin } else { eps };
            let mut k = (((amin - eps) / cfg.increment).floor() + 1.0).max(1.0);
            // Do not jump past the threshold at which the cluster rule starts.
            if let Some(c) = cfg.cluster_threshold {
                if eps < c && eps + k * cfg.increment > c {
                    k = ((c - eps) / cfg.increment).ceil().max(1.0);
                }
            }
            eps += k * cfg.increment;
            steps += k as u64;
            continue;
        }
        let mut truncated = false;
        // Step splitting by curvature mass: the weakest vertices first, moving at
        // most `split_mass` of the free candidates' total |curvature| per solve.
        if let Some(mass) = cfg.split_mass {
            new.sort_by(|&a, &b| s.kappa[a].abs().total_cmp(&s.kappa[b].abs()).then(a.cmp(&b)));
            let budget = mass * (0..n).filter(|&i| s.free(i)).map(|i| s.kappa[i].abs()).sum::<f64>();
            let mut acc = 0.0;
            let mut cnt = 0;
            for &i in &new {
                // Numerically flat vertices carry no curvature: they never count.
                if s.kappa[i].abs() > FLAT {
                    acc += s.kappa[i].abs();
                }
                if acc > budget {
                    break;
                }
                cnt += 1;
            }
            let cnt = cnt.max(1);
            if cnt < new.len() {
                new.truncate(cnt);
                truncated = true;
            }
        }
        let mut by_threshold = vec![false; n];
        for &i in &new {
            by_threshold[i] = true;
        }
        let mut add: Vec<usize> = new;
        add.extend(forced.iter().copied().filter(|&i| s.free(i)));
        add.sort_unstable();
        add.dedup();
        if closed && add.len() >= s.n_free() {
            // Keep the strongest free vertex free.
            if let Some(pos) = (0..add.len()).max_by(|&a, &b| {
                s.kappa[add[a]]
                    .abs()
                    .total_cmp(&s.kappa[add[b]].abs())
                    .then(add[b].cmp(&add[a]))
            }) {
                add.remove(pos);
            }
            if add.is_empty() {
                stop = "last-vertex";
                break;
            }
        }
        let n_new = add.iter().filter(|&&i| by_threshold[i]).count();
        for &i in &add {
            s.omega[i] = true;
        }
        let seconds = s.solve(component)?;
        history.push(s.record(component, eps, n_new, add.len() - n_new, seconds));
        if let Some(last) = history.last() {
            progress(last);
        }
        if !truncated {
            eps += cfg.increment;
            steps += 1;
        }
    }
    // Optional limit on the candidate count: flatten the weakest candidates,
    // frozen ones included (they are released from their +-pi/2 constraint). A
    // closed component keeps its last free vertex, whose curvature Gauss-Bonnet
    // fixes, so the limit can be missed only by that one vertex.
    if let Some(max) = cfg.max_candidates {
        loop {
            let n_cand = (0..n).filter(|&i| s.unflattened(i) && s.kappa[i].abs() >= FLAT).count();
            let n_free = s.n_free();
            // Candidates that may be flattened: all but the last free vertex of a closed component.
            let mut pool: Vec<usize> = (0..n)
                .filter(|&i| s.unflattened(i) && (s.frozen[i] || !closed || n_free > 1))
                .collect();
            if n_cand <= max || pool.is_empty() {
                if n_cand > max {
                    stop = "max-candidates-unmet";
                }
                break;
            }
            stop = "max-candidates";
            let excess = n_cand - max;
            pool.sort_by(|&a, &b| s.kappa[a].abs().total_cmp(&s.kappa[b].abs()).then(a.cmp(&b)));
            let mut batch = 0;
            let mut free_left = n_free;
            for &i in &pool {
                if batch == if excess <= 32 { 1 } else { excess / 2 } {
                    break;
                }
                if !s.frozen[i] {
                    if closed && free_left <= 1 {
                        continue;
                    }
                    free_left -= 1;
                }
                s.omega[i] = true;
                s.frozen[i] = false;
                s.rhs[i] = -p.curvature[i];
                batch += 1;
            }
            if batch == 0 {
                stop = "max-candidates-unmet";
                break;
            }
            let seconds = s.solve(component)?;
            history.push(s.record(component, eps, 0, batch, seconds));
            if let Some(last) = history.last() {
                progress(last);
            }
        }
    }
    s.finish(component)?;
    // Constraint residual: flattened vertices at 0, frozen ones at +-saturation_value.
    let flat_residual = |i: usize| {
        if s.frozen[i] {
            (s.kappa[i].abs() - cfg.saturation_value).abs()
        } else {
            s.kappa[i].abs()
        }
    };
    let constrained = || (0..n).filter(|&i| s.omega[i] || s.frozen[i]);
    let max_flat_residual = constrained().map(flat_residual).fold(0.0, f64::max);
    let scales = s.p.curvature_scales(&s.phi);
    let max_flat_residual_rel = constrained()
        .map(|i| (flat_residual(i) / scales[i], i, flat_residual(i)))
        .fold((0.0, 0, 0.0), |a, b| if b.0 > a.0 || b.0.is_nan() { b } else { a });
    let candidates: Vec<usize> = (0..n)
        .filter(|&i| s.unflattened(i) && s.kappa[i].abs() >= FLAT)
        .collect();
    Ok(ComponentOutcome {
        energy: s.energy(),
        phi: s.phi,
        kappa: s.kappa,
        candidates,
        n_steps: steps,
        n_solves: s.n_solves,
        final_eps: eps,
        max_flat_residual,
        max_flat_residual_rel,
        stop_reason: stop,
    })
}

/// The saturation rule; returns whether anything changed.
fn saturate(s: &mut State<'_>, trigger: f64, value: f64, closed: bool) -> bool {
    let p = s.p;
    let n = p.n();
    let mut hot: Vec<usize> = (0..n).filter(|&i| s.free(i) && s.kappa[i].abs() >= trigger).collect();
    if hot.is_empty() {
        return false;
    }
    hot.sort_by(|&a, &b| s.kappa[b].abs().total_cmp(&s.kappa[a].abs()).then(a.cmp(&b)));
    let mut free_count = s.n_free();
    let mut blocked = vec![false; n];
    let mut flatten = vec![false; n];
    let mut changed = false;
    for v in hot {
        if blocked[v] || flatten[v] {
            continue;
        }
        if p.neighbors(v).iter().any(|&j| s.frozen[j]) {
            // Next to a frozen candidate: it cannot become one itself.
            if closed && free_count <= 1 {
                continue;
            }
            flatten[v] = true;
            free_count -= 1;
            changed = true;
            continue;
        }
        let free_nb: Vec<usize> = p
            .neighbors(v)
            .iter()
            .copied()
            .filter(|&j| s.free(j) && !flatten[j] && !s.frozen[j])
            .collect();
        if closed && free_count < 2 + free_nb.len() {
            continue;
        }
        s.frozen[v] = true;
        s.rhs[v] = value.copysign(s.kappa[v]) - p.curvature[v];
        for &j in &free_nb {
            flatten[j] = true;
        }
        for &j in p.neighbors(v) {
            blocked[j] = true;
        }
        free_count -= 1 + free_nb.len();
        changed = true;
    }
    for (i, f) in flatten.iter().enumerate() {
        if *f {
            s.omega[i] = true;
        }
    }
    changed
}

/// Cluster resolution: in every connected set of two or more adjacent
/// unflattened interior vertices, keep a maximal independent set chosen greedily
/// by decreasing |curvature| (ties: smaller id) and flatten the rest.
fn resolve_clusters(s: &State<'_>) -> Vec<usize> {
    let p = s.p;
    let n = p.n();
    let in_cluster: Vec<bool> = (0..n)
        .map(|i| s.unflattened(i) && p.neighbors(i).iter().any(|&j| s.unflattened(j)))
        .collect();
    let mut order: Vec<usize> = (0..n).filter(|&i| in_cluster[i]).collect();
    order.sort_by(|&a, &b| s.kappa[b].abs().total_cmp(&s.kappa[a].abs()).then(a.cmp(&b)));
    let mut blocked = vec![false; n];
    let mut flatten = Vec::new();
    for i in order {
        if blocked[i] {
            flatten.push(i);
        } else {
            for &j in p.neighbors(i) {
                blocked[j] = true;
            }
        }
    }
    flatten.sort_unstable();
    flatten
}
