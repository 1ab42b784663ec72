//! The smooth cross-field that starts ARAP (paper section 6.2, eq. 10-11).
//!
//! Each face `f` has a reference direction `b_f`, its first edge `v0 -> v1`
//! normalized, and the cross-field is one angle `theta_f` measured from `b_f`
//! counter-clockwise about the face normal (the four directions
//! `theta_f + m pi/2` form the cross).
//!
//! Across an interior edge `e` with `f0 = face(2e)` and `f1 = face(2e + 1)`,
//! parallel transport by unfolding keeps the angle to the shared edge: with
//! `alpha_f` the angle of the edge direction `tail(2e) -> tip(2e)` from `b_f`, a
//! direction at `theta` in `f0` arrives at `theta + kappa` in `f1`, with
//! `kappa = alpha_{f1} - alpha_{f0}`. On a seam the parametrization, and with it
//! the field, also turns by `omega_e = k_e pi/2`. Eq. 10 is then
//!
//! `E(theta) = sum_e (theta_{f0} - theta_{f1} + kappa_e + omega_e)^2`,
//!
//! a graph-Laplacian least-squares problem on the dual graph, unique up to one
//! constant per component: the first face of each component is pinned at 0.

use faer::sparse::{SparseColMat, Triplet};
use faer::{Col, Side};
use std::f64::consts::{FRAC_PI_2, TAU};

use discrete_geometry::{chain_holonomy, GeneratorLoop, Geometry, TreeCotree};
use incflat_mesh::{EdgeData, EdgeId, FaceData, FaceId, Idx, ManifoldMesh, VertexData, VertexId};

use crate::seams::SeamRotations;
use discrete_geometry::vec3::{cross, dot, sub};

/// A cross-field: one angle per face.
#[derive(Clone, Debug)]
pub struct CrossField {
    /// `theta_f` (radians) from the face's reference direction.
    pub theta: FaceData<f64>,
    /// `E(theta)` of eq. 10 at the minimum.
    pub energy: f64,
}

/// Why the cross-field solve failed.
#[derive(Debug, thiserror::Error)]
pub enum FieldError {
    /// The sparse factorization failed (should not happen: the system is SPD).
    #[error("cross-field solve failed: {0}")]
    Solve(String),
    /// The transport angles cannot be made consistent with the holonomies.
    #[error("cross-field: {0}")]
    Inconsistent(String),
}

/// Angle of `d` (in the plane of face `f`) from the face's reference direction,
/// counter-clockwise about its normal.
fn angle_in_face(mesh: &ManifoldMesh, p: &VertexData<[f64; 3]>, f: FaceId, d: [f64; 3]) -> f64 {
    let [a, b, c] = mesh.face_vertices(f);
    let e1 = sub(p[b], p[a]);
    let n = cross(e1, sub(p[c], p[a]));
    let perp = cross(n, e1); // in the plane, 90 degrees counter-clockwise from e1 (up to scale)
    let (x, y) = (dot(d, e1) / dot(e1, e1).sqrt(), dot(d, perp) / dot(perp, perp).sqrt());
    y.atan2(x)
}

/// The transport angle `kappa_e` of every interior edge (0 on boundary edges).
pub fn transport_angles(mesh: &ManifoldMesh, positions: &VertexData<[f64; 3]>) -> EdgeData<f64> {
    mesh.edges()
        .map(|e| {
            let h = mesh.edge_halfedge(e);
            let (f0, f1) = mesh.edge_faces(e);
            let Some(f1) = f1 else { return 0.0 };
            let d = sub(positions[mesh.tip(h)], positions[mesh.tail(h)]);
            let k = angle_in_face(mesh, positions, f1, d) - angle_in_face(mesh, positions, f0, d);
            // Wrap to (-pi, pi].
            (k + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
        })
        .collect()
}

/// Minimizes eq. 10 for the given seam rotations, cones and rounded loop
/// holonomies (those the seam rotations were solved for).
///
/// The transport angles are only defined modulo `2 pi` per edge, and a
/// real-valued field needs consistent representatives: with
/// `c_e = kappa_e - omega_e + 2 pi n_e`, the integers `n_e` (0 on the dual tree's
/// edges) are chosen so that around every interior vertex `sum c = K_v - k_v pi/2`
/// (the curvature the field has to absorb, small away from mis-rounded cones) and
/// along every generator chain `sum c = A_g - k_g pi/2` (`A_g` its holonomy in the
/// input metric, eq. 2), by the same peeling as the seam rotations. The
/// seamless rotation enters with a minus sign: the field turns against the
/// parametrization's seam rotation so that a cone of index `k` absorbs `k pi/2`
/// of the ring's curvature.
pub fn cross_field(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    tc: &TreeCotree,
    generators: &[GeneratorLoop],
    seams: &SeamRotations,
    cones: &[(VertexId, i32)],
    loop_k: &[i32],
) -> Result<CrossField, FieldError> {
    let nf = mesh.n_faces();
    let kappa = transport_angles(mesh, positions);
    let mut c: EdgeData<f64> = mesh
        .edges()
        .map(|e| {
            kappa[e]
                - if seams.seams[e] {
                    f64::from(seams.k[e]) * FRAC_PI_2
                } else {
                    0.0
                }
        })
        .collect();
    fix_representatives(mesh, positions, tc, generators, cones, loop_k, &mut c)?;
    let mut trip = Vec::with_capacity(4 * mesh.n_edges() + nf);
    let mut rhs = vec![0.0; nf];
    for e in mesh.edges() {
        let (f0, f1) = mesh.edge_faces(e);
        let Some(f1) = f1 else { continue };
        let (i, j) = (f0.idx(), f1.idx());
        trip.push(Triplet::new(i, i, 1.0));
        trip.push(Triplet::new(j, j, 1.0));
        trip.push(Triplet::new(i, j, -1.0));
        trip.push(Triplet::new(j, i, -1.0));
        // d/dtheta_i of (theta_i - theta_j + c)^2 / 2 = (theta_i - theta_j + c).
        rhs[i] -= c[e];
        rhs[j] += c[e];
    }
    // Pin the first face of each component (a penalty that is zero at the pinned minimizer).
    let mut seen = vec![false; mesh.n_components()];
    for f in mesh.face_ids() {
        let comp = mesh.face_component(f).idx();
        if !std::mem::replace(&mut seen[comp], true) {
            trip.push(Triplet::new(f.idx(), f.idx(), 1.0));
        }
    }
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(nf, nf, &trip)
        .map_err(|e| FieldError::Solve(format!("{e:?}")))?;
    let llt = a
        .sp_cholesky(Side::Lower)
        .map_err(|e| FieldError::Solve(format!("{e:?}")))?;
    let mut x = Col::<f64>::from_fn(nf, |i| rhs[i]);
    use faer::linalg::solvers::SolveCore;
    llt.solve_in_place_with_conj(faer::Conj::No, x.as_mat_mut());
    let theta: FaceData<f64> = (0..nf).map(|i| x[i]).collect();
    let energy = mesh
        .edges()
        .filter_map(|e| {
            let (f0, f1) = mesh.edge_faces(e);
            f1.map(|f1| (theta[f0] - theta[f1] + c[e]).powi(2))
        })
        .sum();
    Ok(CrossField { theta, energy })
}

/// One equation: what it is, `(edge, sign)` terms, the target sum.
type Equation = (String, Vec<(EdgeId, f64)>, f64);

fn shared_edge(mesh: &ManifoldMesh, f: FaceId, g: FaceId) -> Option<(EdgeId, bool)> {
    mesh.face_halfedges(f)
        .into_iter()
        .find(|h| mesh.face(h.twin()) == Some(g))
        .map(|h| (h.edge(), h.0 % 2 == 0))
}

/// Chooses `c_e + 2 pi n_e` so that every vertex ring and generator chain sums
/// to its target exactly (see [`cross_field`]).
fn fix_representatives(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    tc: &TreeCotree,
    generators: &[GeneratorLoop],
    cones: &[(VertexId, i32)],
    loop_k: &[i32],
    c: &mut EdgeData<f64>,
) -> Result<(), FieldError> {
    let geom = Geometry::new(mesh, positions).map_err(|e| FieldError::Inconsistent(e.to_string()))?;
    let mut cone_k = vec![0i32; mesh.n_vertices()];
    for &(v, k) in cones {
        cone_k[v.index()] = k;
    }
    let dual = tc.dual_edges(mesh);
    let unknown = |e: EdgeId| !dual[e] && !mesh.is_boundary_edge(e);
    // Equations: (terms, target).
    let mut eqs: Vec<Equation> = Vec::new();
    for (g, gl) in generators.iter().enumerate() {
        let n = gl.faces.len();
        let mut terms = Vec::new();
        for m in 0..n {
            if let Some((e, from_f0)) = shared_edge(mesh, gl.faces[m], gl.faces[(m + 1) % n]) {
                terms.push((e, if from_f0 { 1.0 } else { -1.0 }));
            }
        }
        let a = chain_holonomy(mesh, geom.corner_angles(), &gl.faces)
            .map_err(|e| FieldError::Inconsistent(e.to_string()))?;
        let k = loop_k.get(g).copied().unwrap_or(0);
        eqs.push((format!("generator loop {g}"), terms, a - f64::from(k) * FRAC_PI_2));
    }
    for v in mesh.vertices() {
        if mesh.is_boundary_vertex(v) {
            continue;
        }
        let terms: Vec<(EdgeId, f64)> = mesh
            .outgoing(v)
            .map(|h| (h.edge(), if h.0 % 2 == 1 { 1.0 } else { -1.0 }))
            .collect();
        let target = geom.vertex_curvatures()[v] - f64::from(cone_k[v.index()]) * FRAC_PI_2;
        eqs.push((format!("the ring around {v}"), terms, target));
    }
    let mut known: Vec<bool> = mesh.edges().map(|e| !unknown(e)).collect();
    let mut uses: Vec<Vec<usize>> = vec![Vec::new(); mesh.n_edges()];
    for (i, (_, terms, _)) in eqs.iter().enumerate() {
        for &(e, _) in terms {
            uses[e.index()].push(i);
        }
    }
    let mut queue: std::collections::VecDeque<usize> = (0..eqs.len()).collect();
    while let Some(i) = queue.pop_front() {
        let (_, terms, target) = &eqs[i];
        let mut single: Option<(EdgeId, f64)> = None;
        let mut several = false;
        for &(e, s) in terms {
            if known[e.index()] {
                continue;
            }
            match &mut single {
                None => single = Some((e, s)),
                Some((f, fs)) if *f == e => *fs += s,
                Some(_) => several = true,
            }
        }
        let Some((e, s)) = single else { continue };
        if several || s.abs() != 1.0 {
            continue;
        }
        let others: f64 = terms.iter().filter(|(f, _)| *f != e).map(|&(f, sf)| sf * c[f]).sum();
        // s * (c_e + 2 pi n) = target - others.
        let want = (target - others) / s;
        let n = ((want - c[e]) / TAU).round();
        c[e] += TAU * n;
        known[e.index()] = true;
        queue.extend(uses[e.index()].iter().copied());
    }
    for (what, terms, target) in &eqs {
        let got: f64 = terms.iter().map(|&(e, s)| s * c[e]).sum();
        if (got - target).abs() > 1e-6 * (1.0 + target.abs()) {
            return Err(FieldError::Inconsistent(format!(
                "{what}: the transport angles sum to {got}, the holonomies require {target}"
            )));
        }
    }
    Ok(())
}
