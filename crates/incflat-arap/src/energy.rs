//! The ARAP energy's per-triangle quantities (paper section 6.1; Liu et al. 2008).
//!
//! # Per-triangle quantities
//! Face `f = [v0, v1, v2]` is laid out isometrically in its own frame, the
//! first edge along the real axis: `x0 = 0`, `x1 = l0`, `x2` in the upper
//! half plane (counter-clockwise), from the intrinsic edge lengths of
//! `discrete_geometry::Geometry::mollified` (the Euclidean lengths, unless the
//! mesh has near-degenerate triangles; then every length is longer by the
//! mollification's `eps` and every frame has positive area). Every real-linear map of the plane is
//! `z -> alpha z + beta conj(z)`; the Jacobian `J_f` of the map from the frame to
//! the UVs `u0, u1, u2` solves `u_j - u_0 = alpha e_j + beta conj(e_j)` for the
//! two edges `e_j = x_j - x_0`. Then `||J||_F^2 = 2 (|alpha|^2 + |beta|^2)`,
//! `det J = |alpha|^2 - |beta|^2`, the closest rotation is `alpha / |alpha|`, and
//! the distortion is `min_R ||J - R||_F = sqrt(2 ((|alpha| - 1)^2 + |beta|^2))`.
//!
//!
//! Also the start's targets: the cone-weighted frames and the triangle shapes
//! of cone-round's conformal metric (see [`crate::Init`]).

use faer::c64;

use incflat_mesh::{FaceData, FaceId, ManifoldMesh, VertexData, VertexId};

use crate::seamless::SeamlessSpace;
use crate::ArapError;

/// One triangle in its own frame.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    /// Corner positions `x0 = 0, x1 (real), x2`. Read-only in practice: the
    /// coefficients below are derived from them by [`Frame::new`], so a frame
    /// with other corners is a new `Frame::new` (as `scaled_frames` does).
    pub x: [c64; 3],
    /// Area.
    pub area: f64,
    /// `1/2 cot` of the corner opposite edge `(i+1, i+2)`, for corner `i`.
    pub half_cot: [f64; 3],
    /// `[c1, c2, b1, b2]` with `alpha = c1 d1 + c2 d2` and
    /// `beta = b1 d1 + b2 d2` for the UV edges `d_j = u_j - u_0` (functions of
    /// `x` alone, computed once: the inner loops of the minimization use them
    /// per face per evaluation).
    coef: [c64; 4],
    /// `det = e1 conj(e2) - conj(e1) e2` of the frame edges `e_j = x_j - x_0`.
    det: c64,
}

impl Frame {
    /// A frame from its corners, area and half cotangents.
    pub fn new(x: [c64; 3], area: f64, half_cot: [f64; 3]) -> Self {
        let (e1, e2) = (x[1] - x[0], x[2] - x[0]);
        let det = e1 * e2.conj() - e1.conj() * e2;
        let coef = [e2.conj() / det, -e1.conj() / det, -e2 / det, e1 / det];
        Self {
            x,
            area,
            half_cot,
            coef,
            det,
        }
    }

    /// `[c1, c2, b1, b2]`: `alpha = c1 d1 + c2 d2`, `beta = b1 d1 + b2 d2`
    /// for the UV edges `d_j = u_j - u_0`.
    pub fn coefficients(&self) -> [c64; 4] {
        self.coef
    }
}

/// The frames of all faces, from the mollified intrinsic metric: with the
/// lengths `l_i = |v_i v_{i+1}|` and area `A` (Heron), `x1 = l0` and
/// `x2 = ((l0^2 + l2^2 - l1^2) / (2 l0), 2 A / l0)`.
pub fn frames(mesh: &ManifoldMesh, positions: &VertexData<[f64; 3]>) -> Result<FaceData<Frame>, ArapError> {
    let geom = discrete_geometry::Geometry::mollified(mesh, positions)?;
    let (lengths, areas) = (geom.edge_lengths(), geom.face_areas());
    mesh.face_ids()
        .map(|f| {
            let hs = mesh.face_halfedges(f);
            let [l0, l1, l2] = hs.map(|h| lengths[h.edge()]);
            let twice_area = 2.0 * areas[f];
            let ok = l0 > 0.0 && twice_area > 1e-300 && twice_area.is_finite();
            if !ok {
                return Err(ArapError::Degenerate { face: f });
            }
            let x = [
                c64::new(0.0, 0.0),
                c64::new(l0, 0.0),
                c64::new((l0 * l0 + l2 * l2 - l1 * l1) / (2.0 * l0), twice_area / l0),
            ];
            let mut half_cot = [0.0; 3];
            for i in 0..3 {
                let (p, q) = (x[(i + 1) % 3] - x[i], x[(i + 2) % 3] - x[i]);
                half_cot[i] = 0.5 * (p.re * q.re + p.im * q.im) / twice_area;
            }
            Ok(Frame::new(x, 0.5 * twice_area, half_cot))
        })
        .collect()
}

/// Per face, the map `A_f` (as `(p, q)`: `z -> p z + q conj(z)`) from the
/// face's frame to the triangle of the conformal metric with lengths
/// `l_ij exp((phi_i + phi_j) / 2)`, laid out the same way (first edge along the
/// real axis, third corner in the upper half plane). Where those lengths do
/// not make a triangle with some margin, or with `scale_only`, `A_f` is the
/// scaling by `exp` of the face's mean `phi`.
pub fn conformal_shapes(
    mesh: &ManifoldMesh,
    frames: &FaceData<Frame>,
    phi: &VertexData<f64>,
    scale_only: bool,
) -> Vec<(c64, c64)> {
    mesh.face_ids()
        .map(|f| {
            let fr = &frames[f];
            let v = mesh.face_vertices(f);
            let ph = [phi[v[0]], phi[v[1]], phi[v[2]]];
            let scaled = c64::new(((ph[0] + ph[1] + ph[2]) / 3.0).exp(), 0.0);
            let zero = c64::new(0.0, 0.0);
            if scaled.re.is_nan() || !scaled.re.is_finite() {
                return (c64::new(1.0, 0.0), zero);
            }
            if scale_only {
                return (scaled, zero);
            }
            // Lengths of the edges (0,1), (1,2), (2,0), 3D and scaled.
            let l3 = [
                (fr.x[1] - fr.x[0]).norm(),
                (fr.x[2] - fr.x[1]).norm(),
                (fr.x[0] - fr.x[2]).norm(),
            ];
            let l: [f64; 3] = std::array::from_fn(|e| l3[e] * (0.5 * (ph[e] + ph[(e + 1) % 3])).exp());
            // Triangle-inequality slack relative to the perimeter, scaled vs 3D.
            let slack = |l: &[f64; 3]| {
                let per = l[0] + l[1] + l[2];
                (0..3).map(|e| (per - 2.0 * l[e]) / per).fold(f64::INFINITY, f64::min)
            };
            let (sl, need) = (slack(&l), (0.5 * slack(&l3)).min(1e-3));
            if sl.is_nan() || sl < need {
                return (scaled, zero);
            }
            let xc = (l[0] * l[0] + l[2] * l[2] - l[1] * l[1]) / (2.0 * l[0]);
            let h2 = l[2] * l[2] - xc * xc;
            if h2.is_nan() || h2 <= 0.0 {
                return (scaled, zero);
            }
            let y = [zero, c64::new(l[0], 0.0), c64::new(xc, h2.sqrt())];
            let (p, q) = jacobian(fr, y);
            if p.norm_sqr() - q.norm_sqr() > 0.0 {
                (p, q)
            } else {
                (scaled, zero)
            }
        })
        .collect()
}

/// The frames with the faces within `rings` rings of a cone weighted by `w`
/// (area and cotangent weights scaled), for a global step that holds the cone
/// fans to their targets: the fan's shape, not the far field through the
/// seam translations, then places the cone (which those translations fix).
pub(crate) fn cone_weighted_frames(
    mesh: &ManifoldMesh,
    frames: &FaceData<Frame>,
    cones: &[(VertexId, i32)],
    w: f64,
    rings: u32,
) -> FaceData<Frame> {
    let mut near = vec![false; mesh.n_vertices()];
    for &(v, _) in cones {
        near[v.index()] = true;
    }
    let mut faces = vec![false; mesh.n_faces()];
    for _ in 0..rings {
        for f in mesh.face_ids() {
            if mesh.face_vertices(f).iter().any(|v| near[v.index()]) {
                faces[f.index()] = true;
            }
        }
        for f in mesh.face_ids() {
            if faces[f.index()] {
                for v in mesh.face_vertices(f) {
                    near[v.index()] = true;
                }
            }
        }
    }
    let mut out = frames.clone();
    for f in mesh.face_ids() {
        if faces[f.index()] {
            let fr = &mut out[f];
            fr.area *= w;
            for h in &mut fr.half_cot {
                *h *= w;
            }
        }
    }
    out
}

/// `(alpha, beta)` of the map from the frame to the UVs `u`.
pub fn jacobian(frame: &Frame, u: [c64; 3]) -> (c64, c64) {
    let (e1, e2) = (frame.x[1] - frame.x[0], frame.x[2] - frame.x[0]);
    let (d1, d2) = (u[1] - u[0], u[2] - u[0]);
    let det = frame.det;
    let alpha = (d1 * e2.conj() - d2 * e1.conj()) / det;
    let beta = (e1 * d2 - e2 * d1) / det;
    (alpha, beta)
}

/// `min_R ||J - R||_F` from `(alpha, beta)`.
pub fn distortion(alpha: c64, beta: c64) -> f64 {
    (2.0 * ((alpha.norm_sqr().sqrt() - 1.0).powi(2) + beta.norm_sqr())).sqrt()
}

/// Closest rotation (unit complex number).
pub fn closest_rotation(alpha: c64) -> c64 {
    // sqrt rather than hypot: O(1) values, and this runs per face per iteration.
    let n = alpha.norm_sqr().sqrt();
    if n > 0.0 && n.is_finite() {
        alpha / n
    } else {
        c64::new(1.0, 0.0)
    }
}

/// The UVs of face `f`'s corners.
pub fn face_uv(mesh: &ManifoldMesh, space: &SeamlessSpace, uv: &[c64], f: FaceId) -> [c64; 3] {
    let cw = space.cut().corner_wedge();
    let base = 3 * f.index();
    let _ = mesh;
    [
        uv[cw.as_slice()[base] as usize],
        uv[cw.as_slice()[base + 1] as usize],
        uv[cw.as_slice()[base + 2] as usize],
    ]
}

/// `sum_f A_f min_R ||J_f - R||^2` and the best rotations.
pub fn energy_and_rotations(
    mesh: &ManifoldMesh,
    space: &SeamlessSpace,
    frames: &FaceData<Frame>,
    uv: &[c64],
) -> (f64, Vec<c64>) {
    let mut e = 0.0;
    let rot = mesh
        .face_ids()
        .map(|f| {
            let (a, b) = jacobian(&frames[f], face_uv(mesh, space, uv, f));
            e += frames[f].area * distortion(a, b).powi(2);
            closest_rotation(a)
        })
        .collect();
    (e, rot)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// The cotangent edge form of the global step's energy equals the
    /// Jacobian form `A ||J - R||_F^2` for any UVs and rotation.
    #[test]
    fn edge_form_equals_jacobian_form() {
        let faces = [[0u32, 1, 2]];
        let m = ManifoldMesh::new(3, &faces).unwrap();
        let p: VertexData<[f64; 3]> = VertexData::from_vec(vec![[0.1, 0.0, 0.3], [1.3, 0.2, -0.1], [0.4, 0.9, 0.5]]);
        let fr = frames(&m, &p).unwrap()[FaceId(0)];
        let u = [c64::new(0.3, -0.2), c64::new(1.1, 0.4), c64::new(0.2, 1.3)];
        for r in [c64::new(1.0, 0.0), c64::new(0.6, 0.8), c64::new(0.0, -1.0)] {
            let (a, b) = jacobian(&fr, u);
            // ||J - R||^2 = 2 (|alpha - r|^2 + |beta|^2) for J z = alpha z + beta conj z.
            let jac = fr.area * 2.0 * ((a - r).norm_sqr() + b.norm_sqr());
            let mut edge = 0.0;
            for c in 0..3 {
                let (i, j) = ((c + 1) % 3, (c + 2) % 3);
                edge += fr.half_cot[c] * (u[i] - u[j] - r * (fr.x[i] - fr.x[j])).norm_sqr();
            }
            assert!((jac - edge).abs() < 1e-12 * jac.max(1.0), "{jac} vs {edge}");
        }
        // The Jacobian maps the frame's edges to the UV edges.
        let (a, b) = jacobian(&fr, u);
        for j in 1..3 {
            let e = fr.x[j] - fr.x[0];
            let img = a * e + b * e.conj();
            assert!((img - (u[j] - u[0])).norm() < 1e-12);
        }
        assert!((fr.x[1] - fr.x[0]).norm() > 0.0 && fr.x[2].im > 0.0);
    }

    /// The conformal shapes have the scaled lengths `l_ij exp((phi_i + phi_j)/2)`
    /// and the frame's layout; `scale_only` is the mean-phi similarity.
    #[test]
    fn conformal_shapes_have_the_scaled_lengths() {
        let faces = [[0u32, 1, 2]];
        let m = ManifoldMesh::new(3, &faces).unwrap();
        let p: VertexData<[f64; 3]> = VertexData::from_vec(vec![[0.1, 0.0, 0.3], [1.3, 0.2, -0.1], [0.4, 0.9, 0.5]]);
        let fr = frames(&m, &p).unwrap();
        let phi: VertexData<f64> = VertexData::from_vec(vec![0.2, -0.1, 0.05]);
        let (a, b) = conformal_shapes(&m, &fr, &phi, false)[0];
        let x = fr[FaceId(0)].x;
        let y: Vec<c64> = x.iter().map(|&z| a * z + b * z.conj()).collect();
        for e in 0..3 {
            let (i, j) = (e, (e + 1) % 3);
            let want = (x[j] - x[i]).norm() * (0.5 * (phi.as_slice()[i] + phi.as_slice()[j])).exp();
            assert!(((y[j] - y[i]).norm() - want).abs() < 1e-12, "edge {e}");
        }
        assert!(y[0].norm() < 1e-12 && y[1].im.abs() < 1e-12 && y[1].re > 0.0 && y[2].im > 0.0);
        let (a, b) = conformal_shapes(&m, &fr, &phi, true)[0];
        assert!((a.re - (0.15f64 / 3.0).exp()).abs() < 1e-12 && a.im == 0.0 && b.norm() == 0.0);
        let zero: VertexData<f64> = VertexData::from_vec(vec![0.0; 3]);
        let (a, b) = conformal_shapes(&m, &fr, &zero, false)[0];
        assert!((a - c64::new(1.0, 0.0)).norm() < 1e-12 && b.norm() < 1e-12);
    }
}
