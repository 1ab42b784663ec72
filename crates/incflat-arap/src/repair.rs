//! The flip repair: penalty rounds that unfold inverted triangles (see
//! [`crate::penalty`]), shared by the seamless solve and the integer-grid
//! stage (which holds its integer unknowns fixed through the preconditioner).

use faer::c64;

use incflat_mesh::{FaceData, FaceId, ManifoldMesh, VertexId};

use crate::energy::{energy_and_rotations, face_uv, jacobian, Frame};
use crate::lbfgs::{lbfgs, LbfgsOptions};
use crate::metrics::cone_angle_errors;
use crate::seamless::SeamlessSpace;
use crate::{ArapError, ArapProblem};

/// One round of flip repair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RepairRound {
    /// Flipped faces before the round.
    pub flipped_before: usize,
    /// Iterations of the round.
    pub iterations: u32,
    /// Flipped faces after it.
    pub flipped_after: usize,
    /// ARAP energy after it.
    pub energy_after: f64,
    /// Cones whose angle is off by a multiple of `2 pi` after it.
    pub folded_cones_after: usize,
}

/// Settings of [`unflip`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RepairOptions {
    /// At most this many penalty rounds.
    pub rounds: u32,
    /// The penalty weight `mu` of the first round (times 10 per further round).
    pub flip_penalty: f64,
    /// L-BFGS iterations per round at most.
    pub max_iterations: u32,
    /// The least area a face's penalty is weighted with (0: plain areas).
    pub area_floor: f64,
}

/// Faces with `det J <= 0` (or a NaN Jacobian).
pub fn flipped_faces(mesh: &ManifoldMesh, space: &SeamlessSpace, frames: &FaceData<Frame>, uv: &[c64]) -> Vec<FaceId> {
    mesh.face_ids()
        .filter(|&f| {
            let (a, b) = jacobian(&frames[f], face_uv(mesh, space, uv, f));
            let det = a.norm_sqr() - b.norm_sqr();
            det.is_nan() || det <= 0.0
        })
        .collect()
}

/// Fails with [`ArapError::NonFinite`] naming the component of the first face
/// with a non-finite UV.
pub fn check_finite(mesh: &ManifoldMesh, space: &SeamlessSpace, uv: &[c64], iteration: u32) -> Result<(), ArapError> {
    if uv.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
        return Ok(());
    }
    let cw = space.cut().corner_wedge().as_slice();
    let component = mesh
        .face_ids()
        .find(|f| {
            (0..3).any(|i| {
                let z = uv[cw[3 * f.index() + i] as usize];
                !(z.re.is_finite() && z.im.is_finite())
            })
        })
        .map_or(0, |f| mesh.face_component(f).index());
    Err(ArapError::NonFinite { iteration, component })
}

/// Penalty rounds: while triangles are inverted, at most `o.rounds` times,
/// L-BFGS on the ARAP energy plus `mu` times the inversion penalty until
/// nothing is inverted, `mu` starting at `o.flip_penalty` and growing tenfold
/// per round. `precondition` is the initial inverse Hessian (the global
/// matrix's solve, restricted to the unknowns that may move). Pushes the ARAP
/// energy after each round and adds the rounds' iterations to `iterations`;
/// returns the rounds and the `mu` a further round would use.
pub fn unflip(
    p: ArapProblem<'_>,
    x: &mut Vec<c64>,
    precondition: &dyn Fn(&[c64]) -> Vec<c64>,
    o: &RepairOptions,
    cones: &[(VertexId, i32)],
    history: &mut Vec<f64>,
    iterations: &mut u32,
) -> Result<(Vec<RepairRound>, f64), ArapError> {
    let ArapProblem { mesh, space, frames } = p;
    let unfolded = |x: &[c64]| flipped_faces(mesh, space, frames, &space.expand(x)).is_empty();
    let mut rounds = Vec::new();
    let mut flipped = flipped_faces(mesh, space, frames, &space.expand(x));
    let mut mu = o.flip_penalty;
    for _ in 0..o.rounds {
        if flipped.is_empty() {
            break;
        }
        let opts = LbfgsOptions {
            mu,
            area_floor: o.area_floor,
            max_iterations: o.max_iterations,
            tolerance: 1e-9,
            step_guard: false,
            guard_margin: 0.0,
            precondition,
            done: &unfolded,
        };
        let m = lbfgs(p, x, &opts, None);
        let uv = space.expand(x);
        *iterations += m.iterations;
        check_finite(mesh, space, &uv, *iterations)?;
        let now = flipped_faces(mesh, space, frames, &uv);
        let e = energy_and_rotations(mesh, space, frames, &uv).0;
        history.push(e);
        rounds.push(RepairRound {
            flipped_before: flipped.len(),
            iterations: m.iterations,
            flipped_after: now.len(),
            energy_after: e,
            folded_cones_after: cone_angle_errors(mesh, space, cones, &uv)
                .iter()
                .filter(|&&e| e > crate::metrics::ANGLE_OFF)
                .count(),
        });
        flipped = now;
        mu *= 10.0;
    }
    Ok((rounds, mu))
}
