//! The minimization: the start, then local-global iterations or the
//! fold-aware L-BFGS, then the flip repair.
//!
//! # Local step
//! `r_f = alpha_f / |alpha_f|` (the identity when `alpha_f = 0`). Each step of
//! the alternation minimizes `E` over one block, so `E(u, R(u))` never increases
//! (up to round-off). The iteration stops when the relative decrease falls
//! below the tolerance, or when `E <= 1e-20 * area` (an exact isometry up to
//! round-off, where relative changes are noise).
//!
//!
//! # Initializations
//! - *Cross-field* (paper 6.2, eq. 11): `r_f = exp(-i theta_f)`, which maps the
//!   cross direction at angle `theta_f` from the face's first edge to the `u`
//!   axis; one global step gives the start (eq. 12).
//! - *Conformal* (experimental): the same rotations times the triangle shapes
//!   of cone-round's flattened metric, targets `J_f = r_f A_f` with `A_f` the
//!   map from the face to its triangle with lengths `l_ij exp((phi_i + phi_j)/2)`
//!   (*conformal-scale*: `A_f = exp(phi_f)`, same angles). Its fans around the
//!   cones have (nearly) the cone angle instead of the 3D angle sum. Either
//!   start can weight the faces near the cones (`cone_weight`, `cone_rings`;
//!   by default 10 within two rings),
//!   so that the fans, not the far field through the seam translations, place
//!   the cones: without that, the global step wraps some fans of index -1 to
//!   `pi/2` (a folded cone).
//! - *LSCM* (Levy et al. 2002) for comparison: minimizes the conformal energy
//!   `sum_f 2 A_f |beta_f|^2` on the seamless space with, per component, the
//!   translation pin and one more vertex fixed at its 3D distance from the pin
//!   (removing the similarity freedom).

use faer::c64;

use incflat_mesh::{FaceData, ManifoldMesh, VertexData, VertexId};

use crate::energy::{
    closest_rotation, cone_weighted_frames, conformal_shapes, energy_and_rotations, face_uv, frames, jacobian, Frame,
};
use crate::global::{global_rhs, global_system, lscm, System};
use crate::lbfgs::{lbfgs, LbfgsOptions};
use crate::repair::{check_finite, unflip, RepairOptions, RepairRound};
use crate::seamless::SeamlessSpace;
use crate::unfold::{unfold, Unfolding};
use crate::{ArapError, ArapProblem};

/// How ARAP is started.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Init {
    /// One global step with the cross-field rotations (paper 6.2).
    CrossField,
    /// Seamless LSCM.
    Lscm,
    /// One global step with the cross-field rotations times the triangle
    /// shapes of the flattened conformal metric (see [`conformal_shapes`]):
    /// targets `J_f = r_f A_f` instead of `r_f`.
    Conformal,
    /// One global step with the cross-field rotations scaled by the conformal
    /// factor: targets `J_f = exp(phi_f) r_f` (same angles, scaled size).
    ConformalScale,
}

impl Init {
    /// The name recorded in the artifact.
    pub fn name(self) -> &'static str {
        match self {
            Init::CrossField => "cross-field",
            Init::Lscm => "lscm",
            Init::Conformal => "conformal",
            Init::ConformalScale => "conformal-scale",
        }
    }
}

/// How the ARAP energy is minimized from the start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Local-global iterations (Liu et al. 2008), the paper's choice.
    LocalGlobal,
    /// Repair the start's inverted triangles, then minimize the ARAP energy plus
    /// the inversion penalty of `untangle` by L-BFGS (preconditioned by the
    /// global matrix): far fewer cone fans fold than with local-global, whose
    /// minimum folds them. The penalty is finite, so a long step can still
    /// carry a triangle through `det J = 0` and change a fan's winding; with
    /// `step_guard` no step does, and the map keeps the start's class.
    FoldAware,
}

/// Options of the local-global iteration.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArapConfig {
    /// Initialization.
    pub init: Init,
    /// Minimization after the start.
    pub method: Method,
    /// Stop when `(E_prev - E) / E` falls below this.
    pub tolerance: f64,
    /// At most this many local-global iterations (also per repair round).
    pub max_iterations: u32,
    /// Rounds of flip repair after convergence (0: none); see `untangle`.
    pub flip_repair_rounds: u32,
    /// Weight `mu` of the inversion penalty in the first repair round (times 10
    /// per further round).
    pub flip_penalty: f64,
    /// Starts other than [`Init::Lscm`]: local-global iterations towards the
    /// start's targets (`r_f A_f`, rotations refitted) after its global step.
    pub conformal_iterations: u32,
    /// Starts other than [`Init::Lscm`]: weight of the faces within
    /// `cone_rings` rings of a cone in the start's global step (1: unweighted).
    pub cone_weight: f64,
    /// Rings around each cone weighted by `cone_weight`.
    pub cone_rings: u32,
    /// [`Method::FoldAware`]: limit every L-BFGS step so that no triangle with
    /// `det J > 0` degenerates (then the map keeps its winding class).
    pub step_guard: bool,
    /// At most this many rounds of the unfolding pass after the minimization
    /// (0: off; see [`crate::unfold`]). Not serialized at its default 8, so
    /// the artifacts of configurations without it do not change.
    #[serde(skip_serializing_if = "is_default_unfold_rounds")]
    pub unfold_rounds: u32,
}

const DEFAULT_UNFOLD_ROUNDS: u32 = 8;

fn is_default_unfold_rounds(n: &u32) -> bool {
    *n == DEFAULT_UNFOLD_ROUNDS
}

impl Default for ArapConfig {
    fn default() -> Self {
        ArapConfig {
            init: Init::CrossField,
            method: Method::FoldAware,
            tolerance: 1e-5,
            max_iterations: 300,
            flip_repair_rounds: 4,
            flip_penalty: 300.0,
            conformal_iterations: 0,
            cone_weight: 10.0,
            cone_rings: 2,
            step_guard: true,
            unfold_rounds: DEFAULT_UNFOLD_ROUNDS,
        }
    }
}

/// The result of [`solve`].
#[derive(Clone, Debug)]
pub struct ArapResult {
    /// UV per wedge.
    pub uv: Vec<c64>,
    /// Energy after the initialization and after each iteration.
    pub energy_history: Vec<f64>,
    /// Iterations run.
    pub iterations: u32,
    /// Whether the tolerance was reached.
    pub converged: bool,
    /// Flip repair rounds after the main iteration.
    pub repair: Vec<RepairRound>,
    /// What the unfolding pass did (`None`: no folded cone, or off).
    pub unfolding: Option<Unfolding>,
}

/// The current map: the reduced unknowns and the UVs `u = P x` they give.
pub(crate) struct State {
    pub(crate) x: Vec<c64>,
    pub(crate) uv: Vec<c64>,
}

impl State {
    pub(crate) fn new(space: &SeamlessSpace, x: Vec<c64>) -> Self {
        let uv = space.expand(&x);
        State { x, uv }
    }
}

/// Local-global iterations until the relative energy decrease falls below the
/// tolerance; pushes the energy after every iteration. Returns (iterations,
/// converged).
fn iterate(
    ctx: &Ctx<'_>,
    system: &System,
    st: &mut State,
    history: &mut Vec<f64>,
    max_iterations: u32,
    first_iteration: u32,
) -> Result<(u32, bool), ArapError> {
    let (mut energy, mut rot) = energy_and_rotations(ctx.mesh, ctx.space, ctx.frames, &st.uv);
    let mut iterations = 0;
    while iterations < max_iterations {
        iterations += 1;
        *st = State::new(
            ctx.space,
            system.solve(&global_rhs(ctx.mesh, ctx.space, ctx.frames, &rot, None)),
        );
        check_finite(ctx.mesh, ctx.space, &st.uv, first_iteration + iterations)?;
        let (e, r) = energy_and_rotations(ctx.mesh, ctx.space, ctx.frames, &st.uv);
        let change = (energy - e) / e.max(f64::MIN_POSITIVE);
        energy = e;
        rot = r;
        history.push(e);
        // Relative decrease below the tolerance, or an energy at round-off level
        // (mean squared distortion 1e-20: the map is exactly isometric).
        if change.abs() < ctx.cfg.tolerance || e <= 1e-20 * ctx.total_area {
            return Ok((iterations, true));
        }
    }
    Ok((iterations, false))
}

/// [`unflip`] on the current map with the global matrix as preconditioner and
/// the config's rounds.
fn unflip_rounds(
    ctx: &Ctx<'_>,
    system: &System,
    st: &mut State,
    history: &mut Vec<f64>,
    iterations: &mut u32,
) -> Result<(Vec<RepairRound>, f64), ArapError> {
    let cfg = ctx.cfg;
    let precondition = |g: &[c64]| -> Vec<c64> { system.solve(g).into_iter().map(|v| v * 0.5).collect() };
    let opts = RepairOptions {
        rounds: cfg.flip_repair_rounds,
        flip_penalty: cfg.flip_penalty,
        max_iterations: cfg.max_iterations,
        area_floor: 0.0,
    };
    let mut x = st.x.clone();
    let out = unflip(
        ctx.problem(),
        &mut x,
        &precondition,
        &opts,
        ctx.cones,
        history,
        iterations,
    )?;
    *st = State::new(ctx.space, x);
    Ok(out)
}

/// [`Method::FoldAware`]: penalty rounds on the start's inverted triangles (as
/// in the flip repair), then L-BFGS on the ARAP energy plus the inversion
/// penalty until its relative decrease per iteration falls below a tenth of the
/// tolerance (L-BFGS steps are smaller than local-global ones). Pushes the ARAP
/// energy after every L-BFGS step.
pub(crate) fn fold_aware(
    ctx: &Ctx<'_>,
    system: &System,
    st: &mut State,
    history: &mut Vec<f64>,
) -> Result<(u32, bool), ArapError> {
    let (mesh, space, frames, cfg) = (ctx.mesh, ctx.space, ctx.frames, ctx.cfg);
    let mut iterations = 0;
    let (_, mu) = unflip_rounds(ctx, system, st, history, &mut iterations)?;
    // An exact isometry (energy at round-off level) has nothing to minimize.
    if energy_and_rotations(mesh, space, frames, &st.uv).0 <= 1e-20 * ctx.total_area {
        return Ok((iterations, true));
    }
    let precondition = |g: &[c64]| -> Vec<c64> { system.solve(g).into_iter().map(|v| v * 0.5).collect() };
    let never = |_: &[c64]| false;
    let mut x = st.x.clone();
    let opts = LbfgsOptions {
        mu,
        area_floor: 0.0,
        max_iterations: cfg.max_iterations,
        tolerance: 0.1 * cfg.tolerance,
        step_guard: cfg.step_guard,
        guard_margin: 0.0,
        precondition: &precondition,
        done: &never,
    };
    let m = lbfgs(ctx.problem(), &mut x, &opts, Some(history));
    iterations += m.iterations;
    *st = State::new(space, x);
    check_finite(mesh, space, &st.uv, iterations)?;
    Ok((iterations, m.iterations < cfg.max_iterations))
}

pub(crate) struct Ctx<'a> {
    pub(crate) mesh: &'a ManifoldMesh,
    pub(crate) space: &'a SeamlessSpace,
    pub(crate) frames: &'a FaceData<Frame>,
    pub(crate) cones: &'a [(VertexId, i32)],
    pub(crate) cfg: &'a ArapConfig,
    pub(crate) total_area: f64,
}

impl Ctx<'_> {
    fn problem(&self) -> ArapProblem<'_> {
        ArapProblem {
            mesh: self.mesh,
            space: self.space,
            frames: self.frames,
        }
    }
}

/// Runs the initialization, the local-global iteration and the flip repair.
///
/// `theta` is the cross-field (one angle per face) used by [`Init::CrossField`];
/// `cones` (with their indices) keep their angles during the flip repair;
/// `phi` (the cones' log conformal scale factor per vertex) is needed by
/// [`Init::Conformal`] and [`Init::ConformalScale`].
pub fn solve(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    space: &SeamlessSpace,
    theta: &FaceData<f64>,
    cones: &[(VertexId, i32)],
    phi: Option<&VertexData<f64>>,
    cfg: &ArapConfig,
) -> Result<ArapResult, ArapError> {
    if cfg.tolerance.is_nan() || cfg.tolerance < 0.0 {
        return Err(ArapError::Config(format!("tolerance {} must be >= 0", cfg.tolerance)));
    }
    if !(cfg.cone_weight.is_finite() && cfg.cone_weight > 0.0) {
        return Err(ArapError::Config(format!(
            "cone_weight {} must be > 0",
            cfg.cone_weight
        )));
    }
    if !(cfg.flip_penalty.is_finite() && cfg.flip_penalty > 0.0) {
        return Err(ArapError::Config(format!(
            "flip_penalty {} must be > 0",
            cfg.flip_penalty
        )));
    }
    if theta.len() != mesh.n_faces() {
        return Err(ArapError::Config(format!(
            "{} cross-field angles for {} faces",
            theta.len(),
            mesh.n_faces()
        )));
    }
    let frames = frames(mesh, positions)?;
    let ctx = Ctx {
        mesh,
        space,
        frames: &frames,
        cones,
        cfg,
        total_area: frames.iter().map(|f| f.area).sum(),
    };
    let system = global_system(mesh, space, &frames, None)?;
    let mut st = match cfg.init {
        Init::Lscm => State::new(space, lscm(mesh, positions, space, &frames)?),
        Init::CrossField | Init::Conformal | Init::ConformalScale => {
            let shape = match cfg.init {
                Init::Conformal | Init::ConformalScale => {
                    let phi = phi.ok_or_else(|| {
                        ArapError::Config(format!("init = \"{}\" needs the cones' phi", cfg.init.name()))
                    })?;
                    if phi.len() != mesh.n_vertices() {
                        return Err(ArapError::Config(format!(
                            "{} phi values for {} vertices",
                            phi.len(),
                            mesh.n_vertices()
                        )));
                    }
                    Some(conformal_shapes(mesh, &frames, phi, cfg.init == Init::ConformalScale))
                }
                _ => None,
            };
            let shape = shape.as_deref();
            let mut rot: Vec<c64> = theta.iter().map(|&t| c64::new(t.cos(), -t.sin())).collect();
            // The cone fans weighted by `cone_weight` (a system of its own, for
            // the start only).
            let (weighted, wsys);
            let (sys, fr) = if cfg.cone_weight == 1.0 {
                (&system, &frames)
            } else {
                weighted = cone_weighted_frames(mesh, &frames, cones, cfg.cone_weight, cfg.cone_rings);
                wsys = global_system(mesh, space, &weighted, Some(&system))?;
                (&wsys, &weighted)
            };
            let mut st = State::new(space, sys.solve(&global_rhs(mesh, space, fr, &rot, shape)));
            // Local-global iterations towards the target shapes (rotations
            // r_f = polar(J_f A_f^T)).
            for it in 0..cfg.conformal_iterations {
                check_finite(mesh, space, &st.uv, it)?;
                for f in mesh.face_ids() {
                    let (a, b) = jacobian(&frames[f], face_uv(mesh, space, &st.uv, f));
                    let (p, q) = shape.map_or((c64::new(1.0, 0.0), c64::new(0.0, 0.0)), |s| s[f.index()]);
                    rot[f.index()] = closest_rotation(a * p.conj() + b * q.conj());
                }
                st = State::new(space, sys.solve(&global_rhs(mesh, space, fr, &rot, shape)));
            }
            st
        }
    };
    check_finite(mesh, space, &st.uv, 0)?;
    let mut history = vec![energy_and_rotations(mesh, space, &frames, &st.uv).0];
    let (mut iterations, converged) = match cfg.method {
        Method::LocalGlobal => iterate(&ctx, &system, &mut st, &mut history, cfg.max_iterations, 0)?,
        Method::FoldAware => fold_aware(&ctx, &system, &mut st, &mut history)?,
    };
    // Flip repair (see the `untangle` module): penalty rounds until no triangle
    // is inverted. (Local-global iterations afterwards, with the step cut short
    // of any inversion, pull the repaired triangles back towards zero area:
    // the ARAP minimum is folded. So the repaired map is the result.)
    let (repair, _) = unflip_rounds(&ctx, &system, &mut st, &mut history, &mut iterations)?;
    let mut converged = converged;
    let unfolding = unfold(
        &ctx,
        &system,
        &mut st,
        &mut history,
        &mut iterations,
        &mut converged,
        cfg.unfold_rounds,
    )?;
    let uv = st.uv;
    Ok(ArapResult {
        uv,
        energy_history: history,
        iterations,
        converged,
        repair,
        unfolding,
    })
}

/// The first entry of an energy history within `frac` (relative) of its last
/// entry: the iterations needed to get that close to the final energy.
pub fn iterations_within(history: &[f64], frac: f64) -> usize {
    let last = history.last().copied().unwrap_or(0.0);
    history
        .iter()
        .position(|&e| e <= last * (1.0 + frac))
        .unwrap_or(history.len().saturating_sub(1))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// A non-finite UV is reported with the component it appeared in.
    #[test]
    fn non_finite_values_name_their_component() {
        let m = ManifoldMesh::new(6, &[[0u32, 1, 2], [3, 4, 5]]).unwrap();
        let space = SeamlessSpace::without_seams(&m);
        let mut uv = vec![c64::new(0.5, 0.5); space.n_wedges()];
        assert_eq!(check_finite(&m, &space, &uv, 3), Ok(()));
        // Face 1, corner 2 (corner 3 * 1 + 2).
        let w = space.cut().corner_wedge().as_slice()[5] as usize;
        uv[w] = c64::new(f64::NAN, 0.0);
        let e = check_finite(&m, &space, &uv, 3).unwrap_err();
        assert_eq!(
            e,
            ArapError::NonFinite {
                iteration: 3,
                component: 1
            }
        );
        assert!(e.to_string().contains("component 1"), "{e}");
    }
}
