//! The cotangent Laplacian and the lumped mass matrix as faer sparse matrices.
//!
//! # Sign convention: positive semidefinite
//! For edge weights `w` (normally the cotangent weights of
//! [`crate::geometry`]), `L` is the `V x V` matrix
//! - `L_ij = -w_ij` for every edge `ij`,
//! - `L_ii = sum_j w_ij` (over the edges at `i`),
//!
//! so `x^T L x = sum_e w_e (x_i - x_j)^2`, which for cotangent weights equals the
//! Dirichlet energy `integral |grad x|^2` of the piecewise-linear interpolant,
//! hence `L` is symmetric positive semidefinite with `L 1 = 0`, even when some
//! weights are negative.
//!
//! # Curvature linearization
//! Scale the metric conformally by a log factor `phi` per vertex: new lengths
//! `l_ij exp((phi_i + phi_j) / 2)`. Raising `phi_i` lengthens the edges at `i`
//! and shrinks the angles at `i`, so `K_i` grows. Precisely, to first order the
//! new curvature (angle defect / geodesic curvature, as in
//! [`crate::geometry::vertex_curvatures_from_angles`]) is
//! `K(phi) = K + L phi + O(|phi|^2)`.
//! The flattening constraint of the paper (eq. 7, `sum_j L_ij phi_j = -K_i` at
//! flattened vertices) asks exactly for `K_i(phi) = 0` to first order with this
//! `L`, and eq. 8 for `K_i(phi) = k_i pi / 2`.
//!
//! # Assembly
//! Through faer triplets (duplicates summed by faer): for each edge `e = ij`
//! in id order the four entries `(i, j, -w)`, `(j, i, -w)`, `(i, i, w)`,
//! `(j, j, w)`. The input order, hence the result, is deterministic.

use faer::sparse::{SparseColMat, Triplet};
use incflat_mesh::{EdgeData, ManifoldMesh, VertexData};

/// The weighted graph Laplacian `L` (positive semidefinite convention:
/// `L_ij = -w_ij`, `L_ii = sum_j w_ij`), `V x V`, column-major.
///
/// Panics if `weights` does not have one entry per edge.
pub fn cotan_laplacian(mesh: &ManifoldMesh, weights: &EdgeData<f64>) -> SparseColMat<usize, f64> {
    assert_eq!(weights.len(), mesh.n_edges(), "one weight per edge");
    let n = mesh.n_vertices();
    let mut triplets = Vec::with_capacity(4 * mesh.n_edges());
    for (e, &w) in weights.iter_enumerated() {
        let [a, b] = mesh.edge_vertices(e);
        let (i, j) = (a.index(), b.index());
        triplets.push(Triplet::new(i, j, -w));
        triplets.push(Triplet::new(j, i, -w));
        triplets.push(Triplet::new(i, i, w));
        triplets.push(Triplet::new(j, j, w));
    }
    SparseColMat::try_new_from_triplets(n, n, &triplets).expect("Laplacian assembly: index overflow or out of memory")
}

/// The diagonal mass matrix `D = diag(areas)`, `V x V`.
pub fn mass_matrix(areas: &VertexData<f64>) -> SparseColMat<usize, f64> {
    let n = areas.len();
    let triplets: Vec<_> = areas.iter().enumerate().map(|(i, &a)| Triplet::new(i, i, a)).collect();
    SparseColMat::try_new_from_triplets(n, n, &triplets).expect("mass matrix assembly: index overflow or out of memory")
}

/// Matrix-free product `L x` with the same `L` as [`cotan_laplacian`]:
/// `(L x)_i = sum_j w_ij (x_i - x_j)`.
///
/// Panics if the arrays do not match the mesh.
pub fn apply_laplacian(mesh: &ManifoldMesh, weights: &EdgeData<f64>, x: &VertexData<f64>) -> VertexData<f64> {
    assert_eq!(weights.len(), mesh.n_edges(), "one weight per edge");
    assert_eq!(x.len(), mesh.n_vertices(), "one value per vertex");
    let mut y = VertexData::from_elem(0.0, mesh.n_vertices());
    for (e, &w) in weights.iter_enumerated() {
        let [a, b] = mesh.edge_vertices(e);
        let d = w * (x[a] - x[b]);
        y[a] += d;
        y[b] -= d;
    }
    y
}
