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
use incflat_mesh::{
    CornerData, CornerId, EdgeData, EdgeId, FaceData, FaceId, HalfedgeId, Idx, ManifoldMesh, VertexData, VertexId,
};

use crate::seams::SeamRotations;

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

/// Direction of halfedge `h` in its face's frame (counter-clockwise from the
/// reference direction `v0 -> v1`), intrinsically from the corner angles
/// `a_i`: the halfedges of a triangle turn by the exterior angles, so
/// `h0` is at `0`, `h1 = v1 -> v2` at `pi - a1` and `h2 = v2 -> v0` at
/// `2 pi - a1 - a2 = pi + a0`. (With the extrinsic angles of a non-degenerate
/// triangle this is the angle of the 3D edge vector about the face normal.)
fn halfedge_direction(mesh: &ManifoldMesh, angles: &CornerData<f64>, f: FaceId, h: HalfedgeId) -> f64 {
    let hs = mesh.face_halfedges(f);
    let a = |i: usize| angles[CornerId(3 * f.0 + i as u32)];
    match hs.iter().position(|&x| x == h) {
        Some(1) => std::f64::consts::PI - a(1),
        Some(2) => std::f64::consts::PI + a(0),
        _ => 0.0,
    }
}

/// The transport angle `kappa_e` of every interior edge (0 on boundary edges),
/// from the intrinsic corner angles (the mollified metric of every stage).
pub fn transport_angles(mesh: &ManifoldMesh, angles: &CornerData<f64>) -> EdgeData<f64> {
    use std::f64::consts::{PI, TAU};
    mesh.edges()
        .map(|e| {
            let h = mesh.edge_halfedge(e);
            let (f0, f1) = mesh.edge_faces(e);
            let Some(f1) = f1 else { return 0.0 };
            // Angle of d = tail(h) -> tip(h) in face f: h's direction if h is in f,
            // its twin's plus pi otherwise.
            let alpha = |f: FaceId| {
                if mesh.face(h) == Some(f) {
                    halfedge_direction(mesh, angles, f, h)
                } else {
                    halfedge_direction(mesh, angles, f, h.twin()) + PI
                }
            };
            let k = alpha(f1) - alpha(f0);
            // Wrap to (-pi, pi].
            (k + PI).rem_euclid(TAU) - PI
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
    let geom = Geometry::mollified(mesh, positions).map_err(|e| FieldError::Inconsistent(e.to_string()))?;
    let kappa = transport_angles(mesh, geom.corner_angles());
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
    fix_representatives(mesh, &geom, tc, generators, cones, loop_k, &mut c)?;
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
type Equation = (EquationOf, Vec<(EdgeId, f64)>, f64);

/// What an equation of [`fix_representatives`] constrains (named only in errors).
enum EquationOf {
    GeneratorLoop(usize),
    Ring(VertexId),
}

impl std::fmt::Display for EquationOf {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::GeneratorLoop(g) => write!(f, "generator loop {g}"),
            Self::Ring(v) => write!(f, "the ring around {v}"),
        }
    }
}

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
    geom: &Geometry<'_>,
    tc: &TreeCotree,
    generators: &[GeneratorLoop],
    cones: &[(VertexId, i32)],
    loop_k: &[i32],
    c: &mut EdgeData<f64>,
) -> Result<(), FieldError> {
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
        eqs.push((EquationOf::GeneratorLoop(g), terms, a - f64::from(k) * FRAC_PI_2));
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
        eqs.push((EquationOf::Ring(v), terms, target));
    }
    let mut known: Vec<bool> = mesh.edges().map(|e| !unknown(e)).collect();
    // The equations using each edge, in compressed form (`uses[use_ptr[e]..use_ptr[e + 1]]`).
    let mut use_ptr = vec![0usize; mesh.n_edges() + 1];
    for (_, terms, _) in &eqs {
        for &(e, _) in terms {
            use_ptr[e.index() + 1] += 1;
        }
    }
    for k in 0..mesh.n_edges() {
        use_ptr[k + 1] += use_ptr[k];
    }
    let mut fill = use_ptr.clone();
    let mut uses = vec![0usize; use_ptr[mesh.n_edges()]];
    for (i, (_, terms, _)) in eqs.iter().enumerate() {
        for &(e, _) in terms {
            uses[fill[e.index()]] = i;
            fill[e.index()] += 1;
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
        queue.extend(uses[use_ptr[e.index()]..use_ptr[e.index() + 1]].iter().copied());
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
