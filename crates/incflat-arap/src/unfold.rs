//! Unfolding cones (ours, not in the paper): after the minimization, a pass
//! that moves the missing turn of a folded cone back from the branch point
//! that holds it.
//!
//! # What a folded cone is
//! A cone of index `k` should have the UV angle sum `2 pi - k pi/2`. A folded
//! one has that minus `2 pi` (a `-1` cone closed to `pi/2` instead of
//! `5 pi/2`) with every triangle positive, and the missing turn sits at a
//! vertex next to it (in the genus-80 stress plate 13 of 14 times one edge
//! away, once two): a *branch point*, a regular vertex whose fan wraps `4 pi`.
//! The start made them (coarse fans that must open far beyond their 3D angle,
//! cones two edges apart), and nothing after it can undo them: an angle sum is
//! locally constant while no triangle degenerates, the step guard keeps every
//! positive triangle positive, and the cone cannot move (the seam translations
//! fix it).
//!
//! # The move
//! Push the branch point `b` through the cone `c`: in a face that holds both,
//! put `b` at `c - f (b - c)` (its reference unknown moves; its other wedges
//! follow through the seam transitions, so the map stays seamless). That
//! inverts the triangles between them; the fold-aware minimization (flip
//! repair, then guarded L-BFGS) reopens them, and they may reopen on the other
//! side, the turn now at `c`. A branch point two edges from the cone is first
//! pushed through the vertex between them.
//!
//! A round pushes the partner of every folded cone and runs the minimization
//! once. It is kept if the map has no flipped triangle and fewer folded cones
//! (or as many, fewer of them without a branch point next to them);
//! otherwise the next round retries from the kept map with the next push
//! fraction `f` of `0.5, 1, 2, 0.25`, then the same on the other face of the
//! edge. At most [`crate::ArapConfig::unfold_rounds`] rounds; a map without
//! folded cones is returned untouched (so the pass changes nothing else).
//! Measured (BENCHMARKS.md (l)): the genus-80 plate 14 folded cones to 2, the
//! genus-50 plate 1 to 0.

use faer::c64;

use incflat_mesh::{HalfedgeId, ManifoldMesh, VertexId};

use crate::global::System;
use crate::metrics::{branch_points, cone_angle_errors, ANGLE_OFF};
use crate::repair::flipped_faces;
use crate::seamless::{SeamlessSpace, Unknown};
use crate::solve::{fold_aware, Ctx, State};
use crate::ArapError;

/// What the unfolding pass did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Unfolding {
    /// Rounds run.
    pub rounds: u32,
    /// Rounds kept.
    pub kept: u32,
    /// Folded cones before.
    pub folded_before: usize,
    /// Folded cones after.
    pub folded_after: usize,
}

/// The push fractions `f`, tried in turn after a rejected round.
const FRACTIONS: [f64; 4] = [0.5, 1.0, 2.0, 0.25];

/// The folded cones of a map, its branch points, and how many of the folded
/// cones have no branch point next to them.
struct Folds {
    folded: Vec<VertexId>,
    branch: Vec<bool>,
    far: usize,
}

impl Folds {
    fn of(mesh: &ManifoldMesh, space: &SeamlessSpace, cones: &[(VertexId, i32)], uv: &[c64]) -> Folds {
        let errors = cone_angle_errors(mesh, space, cones, uv);
        let folded: Vec<VertexId> = cones
            .iter()
            .zip(&errors)
            .filter(|(_, &e)| e > ANGLE_OFF)
            .map(|(c, _)| c.0)
            .collect();
        let branch = if folded.is_empty() {
            vec![false; mesh.n_vertices()]
        } else {
            branch_points(mesh, space, cones, uv)
        };
        let far = folded
            .iter()
            .filter(|&&c| !mesh.outgoing(c).any(|h| branch[mesh.tip(h).index()]))
            .count();
        Folds { folded, branch, far }
    }

    fn score(&self) -> (usize, usize) {
        (self.folded.len(), self.far)
    }
}

/// Moves the reference unknown of the tip `b` of `h` in `x` so that, in the
/// face on side `side` of the edge (0: `h`'s, 1: its twin's), `b` lands at
/// `a - frac (b - a)` with `a` the tail of `h`. False when that face or that
/// unknown does not exist (a boundary edge; `b` a cone).
fn push(
    space: &SeamlessSpace,
    mesh: &ManifoldMesh,
    uv: &[c64],
    x: &mut [c64],
    h: HalfedgeId,
    frac: f64,
    side: usize,
) -> bool {
    let cw = space.cut().corner_wedge().as_slice();
    let b = mesh.tip(h);
    let (wa, wb) = if side == 0 {
        if mesh.face(h).is_none() {
            return false;
        }
        (
            cw[mesh.tail_corner(h).index()] as usize,
            cw[mesh.tail_corner(mesh.next(h)).index()] as usize,
        )
    } else {
        let t = h.twin();
        if mesh.face(t).is_none() {
            return false;
        }
        (
            cw[mesh.tail_corner(mesh.next(t)).index()] as usize,
            cw[mesh.tail_corner(t).index()] as usize,
        )
    };
    let Some(&(j, coef)) = space
        .row(wb)
        .iter()
        .find(|(j, _)| space.unknowns()[*j as usize] == Unknown::Vertex(b))
    else {
        return false;
    };
    let target = uv[wa] - (uv[wb] - uv[wa]) * frac;
    x[j as usize] += (target - uv[wb]) / coef;
    true
}

/// The unfolding pass on the minimized map `st` (see the module doc): `None`
/// when it has no folded cone or `rounds` is 0. The energies of the kept
/// rounds are appended to `history`, their iterations to `iterations`.
pub(crate) fn unfold(
    ctx: &Ctx<'_>,
    system: &System,
    st: &mut State,
    history: &mut Vec<f64>,
    iterations: &mut u32,
    converged: &mut bool,
    rounds: u32,
) -> Result<Option<Unfolding>, ArapError> {
    let (mesh, space, cones) = (ctx.mesh, ctx.space, ctx.cones);
    let mut cur = Folds::of(mesh, space, cones, &st.uv);
    if cur.folded.is_empty() || rounds == 0 {
        return Ok(None);
    }
    let is_cone = |v: VertexId| cones.iter().any(|c| c.0 == v);
    let before = cur.folded.len();
    let (mut fails, mut kept, mut run) = (0usize, 0u32, 0u32);
    while run < rounds && !cur.folded.is_empty() {
        run += 1;
        let frac = FRACTIONS[fails % FRACTIONS.len()];
        let side = fails / FRACTIONS.len() % 2;
        let mut x = st.x.clone();
        let mut moved = 0usize;
        for &c in &cur.folded {
            let next_to = mesh
                .outgoing(c)
                .any(|h| cur.branch[mesh.tip(h).index()] && push(space, mesh, &st.uv, &mut x, h, frac, side));
            let mut two_away = || {
                mesh.outgoing(c).any(|h| {
                    let m = mesh.tip(h);
                    !is_cone(m)
                        && !mesh.is_boundary_vertex(m)
                        && mesh.outgoing(m).any(|g| {
                            let b = mesh.tip(g);
                            b != c && cur.branch[b.index()] && push(space, mesh, &st.uv, &mut x, g, frac, side)
                        })
                })
            };
            if next_to || two_away() {
                moved += 1;
            }
        }
        if moved == 0 {
            break;
        }
        let mut trial = State::new(space, x);
        let mut trial_history = history.clone();
        let (it, conv) = fold_aware(ctx, system, &mut trial, &mut trial_history)?;
        let next = Folds::of(mesh, space, cones, &trial.uv);
        if flipped_faces(mesh, space, ctx.frames, &trial.uv).is_empty() && next.score() < cur.score() {
            *st = trial;
            *history = trial_history;
            *iterations += it;
            *converged = conv;
            kept += 1;
            cur = next;
        } else {
            fails += 1;
        }
    }
    Ok(Some(Unfolding {
        rounds: run,
        kept,
        folded_before: before,
        folded_after: cur.folded.len(),
    }))
}
