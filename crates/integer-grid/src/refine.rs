//! The ARAP energy itself, with every integer held fixed: from the rounded
//! map (the linearized energy's minimizer for the rounded translations), the
//! fold-aware minimization of incflat-arap over the vertex references only.
//!
//! The translations move nowhere because the preconditioner (the global
//! matrix's solve, restricted to the vertex block `H_vv`) gives every search
//! direction zero translation part: L-BFGS's two-loop recursion only combines
//! preconditioned vectors and past steps, all of which are zero there. The
//! global translations `d` do not enter the energy. So every seam transition
//! and every cone keeps its integer value exactly.
//!
//! Order: penalty rounds while triangles are inverted (the flip repair), then
//! L-BFGS on ARAP plus the inversion penalty with the step guard (no positive
//! triangle may degenerate), then the flip repair again if anything is still
//! inverted.
//!
//! # From the seamless map to the integers without folds
//! The rounded map (the linearized energy's minimizer for the rounded
//! translations) is the start when it has no inverted or degenerate triangle
//! and every fan its winding (fandisk at the default density). Otherwise
//! jumping to it can invert a few triangles, and the flip repair then unfolds
//! them the wrong way round: the fan of a regular vertex wraps twice (a
//! branch point, all triangles positive, angle sum `4 pi`). [`continuation`]
//! walks instead: from the
//! relaxed map (the seamless map at this scale, fold-free), move the
//! translations towards their integers along the linearized response
//! `(dx_v, dx_t) = (-H_vv^-1 H_vt dt, dt)`, as far as no positive triangle
//! degenerates (the step guard's exact bound, times 0.9), relax the vertex
//! references with the guarded L-BFGS, and repeat until the integers are
//! reached. No triangle ever passes through `det J = 0`, so every fan keeps
//! the winding of the seamless map: no fold, no branch point. When the walk
//! stalls, the integers admit no fold-free map near the seamless one and the
//! attempt fails (the caller retries at a finer density).

use faer::c64;

use incflat_arap::{lbfgs, max_step_margin, unflip, ArapError, ArapProblem, LbfgsOptions, RepairOptions};
use incflat_mesh::VertexId;

use crate::reduced::Reduced;
use crate::GridConfig;

/// What the minimization did.
#[derive(Clone, Debug, Default)]
pub struct Refined {
    /// ARAP energy at the start and after every round or L-BFGS step.
    pub history: Vec<f64>,
    /// L-BFGS iterations in all.
    pub iterations: u32,
    /// Flip-repair rounds run.
    pub repair_rounds: u32,
}

/// Minimizes the ARAP energy over the vertex references of `x` (the first
/// `red.n_v` entries), holding the translations fixed.
pub fn refine(
    p: ArapProblem<'_>,
    red: &Reduced,
    x: &mut Vec<c64>,
    cones: &[(VertexId, i32)],
    cfg: &GridConfig,
) -> Result<Refined, ArapError> {
    let n_v = red.n_v;
    let precondition = |g: &[c64]| -> Vec<c64> {
        let mut out = red.solve_vertices(&g[..n_v]);
        for v in &mut out {
            *v *= 0.5;
        }
        out.resize(g.len(), c64::new(0.0, 0.0));
        out
    };
    let energy =
        |x: &[c64]| incflat_arap::energy::energy_and_rotations(p.mesh, p.space, p.frames, &p.space.expand(x)).0;
    let mut out = Refined {
        history: vec![energy(x)],
        ..Default::default()
    };
    let repair = RepairOptions {
        rounds: cfg.flip_repair_rounds,
        flip_penalty: cfg.flip_penalty,
        max_iterations: cfg.max_iterations,
        area_floor: area_floor(p),
    };
    let (rounds, mu) = unflip(
        p,
        x,
        &precondition,
        &repair,
        cones,
        &mut out.history,
        &mut out.iterations,
    )?;
    out.repair_rounds += rounds.len() as u32;
    if n_v > 0 && cfg.max_iterations > 0 {
        let never = |_: &[c64]| false;
        let opts = LbfgsOptions {
            mu,
            area_floor: area_floor(p),
            max_iterations: cfg.max_iterations,
            tolerance: cfg.tolerance,
            step_guard: true,
            guard_margin: GUARD_MARGIN,
            precondition: &precondition,
            done: &never,
        };
        let m = lbfgs(p, x, &opts, Some(&mut out.history));
        out.iterations += m.iterations;
    }
    let (rounds, _) = unflip(
        p,
        x,
        &precondition,
        &repair,
        cones,
        &mut out.history,
        &mut out.iterations,
    )?;
    out.repair_rounds += rounds.len() as u32;
    Ok(out)
}

/// A quarter of the mean face area: slivers are penalized like ordinary
/// faces when their `det J` nears 0 (their own area would make the penalty
/// vanish, and the walk would stall at them).
fn area_floor(p: ArapProblem<'_>) -> f64 {
    0.25 * p.frames.iter().map(|f| f.area).sum::<f64>() / p.frames.len().max(1) as f64
}

/// The least `det J` (grid units) the guarded steps let a positive triangle
/// reach: well above round-off, well below what the penalty keeps (0.05).
const GUARD_MARGIN: f64 = 1e-4;

/// L-BFGS iterations per step of the walk (five times that after a short step).
const WALK_ITERATIONS: u32 = 5;

/// Guarded L-BFGS on the vertex references (translations fixed), at most
/// `max_iterations` iterations; pushes the energy after every step.
fn relax(
    p: ArapProblem<'_>,
    precondition: &dyn Fn(&[c64]) -> Vec<c64>,
    x: &mut Vec<c64>,
    (max_iterations, mu): (u32, f64),
    cfg: &GridConfig,
    out: &mut Refined,
) {
    let never = |_: &[c64]| false;
    let opts = LbfgsOptions {
        mu,
        area_floor: area_floor(p),
        max_iterations,
        tolerance: cfg.tolerance,
        step_guard: true,
        guard_margin: GUARD_MARGIN,
        precondition,
        done: &never,
    };
    out.iterations += lbfgs(p, x, &opts, Some(&mut out.history)).iterations;
}

/// Guarded L-BFGS on the vertex references near the nearly degenerate
/// triangles (`det J < 0.01`, and two rings around them), preconditioned by
/// the diagonal of `H_vv`: a stiff penalty on a few triangles is what the
/// global preconditioner handles worst.
fn relax_locally(p: ArapProblem<'_>, red: &Reduced, x: &mut Vec<c64>, mu: f64, cfg: &GridConfig, out: &mut Refined) {
    let (mesh, space) = (p.mesh, p.space);
    let uv = space.expand(x);
    let mut near = vec![false; mesh.n_vertices()];
    for f in mesh.face_ids() {
        let (a, b) = incflat_arap::jacobian(&p.frames[f], incflat_arap::energy::face_uv(mesh, space, &uv, f));
        if a.norm_sqr() - b.norm_sqr() < 1e-2 {
            for v in mesh.face_vertices(f) {
                near[v.index()] = true;
            }
        }
    }
    for _ in 0..2 {
        let seeds: Vec<usize> = (0..near.len()).filter(|&v| near[v]).collect();
        for v in seeds {
            for h in mesh.outgoing(incflat_mesh::VertexId(v as u32)) {
                near[mesh.tip(h).index()] = true;
            }
        }
    }
    let mask: Vec<bool> = space
        .unknowns()
        .iter()
        .take(red.n_v)
        .map(|u| matches!(u, incflat_arap::Unknown::Vertex(v) if near[v.index()]))
        .collect();
    if !mask.iter().any(|&m| m) {
        return;
    }
    let precondition = |g: &[c64]| -> Vec<c64> {
        let mut o = vec![c64::new(0.0, 0.0); g.len()];
        for (i, keep) in mask.iter().enumerate() {
            if *keep && red.diag[i] > 0.0 {
                o[i] = g[i] * (0.5 / red.diag[i]);
            }
        }
        o
    };
    relax(p, &precondition, x, (10 * WALK_ITERATIONS, mu), cfg, out);
}

/// Walks `x` (a fold-free map) to the translations `target` without letting
/// a triangle degenerate (see the module docs). Returns whether the target was
/// reached; `x` then has exactly `target` as its translations.
pub fn continuation(
    p: ArapProblem<'_>,
    red: &Reduced,
    x: &mut Vec<c64>,
    target: &[c64],
    cfg: &GridConfig,
    out: &mut Refined,
) -> bool {
    let n_v = red.n_v;
    let precondition = |g: &[c64]| -> Vec<c64> {
        let mut o = red.solve_vertices(&g[..n_v]);
        for v in &mut o {
            *v *= 0.5;
        }
        o.resize(g.len(), c64::new(0.0, 0.0));
        o
    };
    // Lift nearly degenerate triangles first, so the walk has room: a strong
    // penalty from the start, which acts only below det J = 0.05 and so lifts
    // slivers without pulling the rest of the map. A few iterations do
    // (kitten: 5 and 20 give the same map to 1e-4 in distortion, and the
    // walk's own relaxations continue the work).
    let mut mu = 100.0 * cfg.flip_penalty;
    relax(p, &precondition, x, (WALK_ITERATIONS, mu), cfg, out);
    let mut stalls = 0;
    for _ in 0..60 {
        let dt: Vec<c64> = target.iter().zip(&x[n_v..]).map(|(a, b)| a - b).collect();
        if dt.iter().all(|d| d.norm() == 0.0) {
            return true;
        }
        // The linearized response of the vertex references: H_vv dx_v = -H_vt dt.
        let mut d = red.vertex_refs(0.0, &dt);
        d.extend_from_slice(&dt);
        let alpha = (0.9 * max_step_margin(p, x, &d, GUARD_MARGIN)).min(1.0);
        if alpha >= 1.0 {
            for (xi, di) in x.iter_mut().zip(&d).take(n_v) {
                *xi += di;
            }
            x[n_v..].copy_from_slice(target);
        } else if alpha >= 1e-6 {
            for (xi, di) in x.iter_mut().zip(&d) {
                *xi += di * alpha;
            }
        }
        // (A step below 1e-6 of the way only pushes the blocking triangle to
        // round-off; the relaxation below must lift it first.)
        // A short step: a triangle is close to degenerating; push it open
        // harder (the penalty weight grows tenfold per short step).
        stalls = if alpha < 1e-2 { stalls + 1 } else { 0 };
        if stalls > 0 {
            mu = (mu * 10.0).min(1e8);
            // The global preconditioner moves everything at once; open the
            // nearly degenerate triangles with their own vertices first.
            relax_locally(p, red, x, mu, cfg, out);
        }
        if stalls > 6 {
            return false;
        }
        relax(
            p,
            &precondition,
            x,
            (
                if stalls > 0 {
                    5 * WALK_ITERATIONS
                } else {
                    WALK_ITERATIONS
                },
                mu,
            ),
            cfg,
            out,
        );
    }
    target.iter().zip(&x[n_v..]).all(|(a, b)| a == b)
}
