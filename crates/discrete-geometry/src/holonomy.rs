//! Discrete holonomy angle of a closed chain of faces (paper eq. 2).
//!
//! For a closed chain `f_0, ..., f_{N-1}` (consecutive faces share an edge, and
//! `f_{N-1}` shares one with `f_0`), the walk enters face `f_m` through the edge
//! shared with `f_{m-1}` and leaves it through the edge shared with `f_{m+1}`.
//! These two edges meet at one vertex of `f_m`, the *pivot*, with corner angle
//! `beta_m`. Facing the walking direction, the pivot lies on the left (`d_m = +1`)
//! or on the right (`d_m = -1`) of the walk. The holonomy angle is
//!
//! `A = 2 pi - sum_m d_m beta_m`.
//!
//! For the counter-clockwise ring of faces around an interior vertex every
//! pivot is that vertex, on the left, so `A = 2 pi - (angle sum)`: the angle
//! defect, as the paper's Proposition 1 states for a cone. As a rotation the
//! holonomy is defined modulo `2 pi`; for a loop around a single vertex the
//! representative above is the curvature itself.
//!
//! Orientation facts used: faces are counter-clockwise, so the face of a
//! halfedge lies on its left. Leaving face `f_m` through its halfedge `h = u -> w`,
//! the walk crosses `h` from left to right, so `w = tip(h)` is on the walk's left
//! and `u = tail(h)` on its right. With `g` the halfedge of `f_m` on the entry
//! edge, `next(h) == g` means the pivot `tip(h) = tail(g)` is on the left, and
//! `next(g) == h` that the pivot `tip(g) = tail(h)` is on the right.
//!
//! Why `d_m beta_m`: orient each crossed edge from the walk's right endpoint
//! to its left one. In a face with its pivot on the left this frame turns
//! counter-clockwise by `beta_m`, on the right clockwise by `beta_m`, while a
//! parallel-transported vector does not turn; the frame always points to the
//! walk's left, so over a closed chain it turns exactly as the walk does, and
//! the transport rotation is `-sum d_m beta_m` modulo `2 pi`.
//!
//! A chain that *folds back*, entering and leaving `f_m` through the same edge
//! (`f_{m-1} == f_{m+1}`), swaps the edge's right and left endpoints: the frame
//! turns by `pi`. The generator chains along a boundary fold exactly at an
//! *ear*, a boundary vertex with a single face, where the walk (boundary on
//! its right) turns left around the boundary's convex corner, so a fold
//! counts `+pi`. (Counting it as `0` puts the holonomy off by `pi` modulo
//! `2 pi` on every boundary loop with an odd number of ears.)

use incflat_mesh::{CornerData, FaceId, HalfedgeId, ManifoldMesh};

use crate::generators::{check_face_chain, ChainError};

/// The halfedge of `f` on the edge it shares with `g`.
fn shared_halfedge(mesh: &ManifoldMesh, f: FaceId, g: FaceId) -> Option<HalfedgeId> {
    mesh.face_halfedges(f)
        .into_iter()
        .find(|h| mesh.face(h.twin()) == Some(g))
}

/// The holonomy angle `A = 2 pi - sum d_m beta_m` of a closed face chain, with
/// corner angles `angles` (of any metric: positions, or scaled lengths through
/// [`crate::corner_angles_from_lengths`]).
pub fn chain_holonomy(mesh: &ManifoldMesh, angles: &CornerData<f64>, faces: &[FaceId]) -> Result<f64, ChainError> {
    check_face_chain(mesh, faces)?;
    let n = faces.len();
    let mut turning = 0.0;
    for m in 0..n {
        let (prev, cur, next) = (faces[(m + n - 1) % n], faces[m], faces[(m + 1) % n]);
        let (Some(g), Some(h)) = (shared_halfedge(mesh, cur, prev), shared_halfedge(mesh, cur, next)) else {
            // check_face_chain guarantees shared edges; keep the function total anyway.
            return Err(ChainError::TooShort { len: n });
        };
        if g == h {
            // Entering and leaving through the same edge (a chain that folds back
            // on itself, f_{m-1} == f_{m+1}): the walk turns around by pi, to its
            // left (see the module docs).
            turning += std::f64::consts::PI;
            continue;
        }
        if mesh.next(h) == g {
            turning += angles[mesh.tail_corner(g)];
        } else {
            turning -= angles[mesh.tail_corner(h)];
        }
    }
    Ok(2.0 * std::f64::consts::PI - turning)
}
