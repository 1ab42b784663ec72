//! Cotangent Laplacian: structure, sign convention, curvature linearization.
#![allow(clippy::unwrap_used)]

mod common;

use common::*;
use discrete_geometry::*;
use faer::sparse::SparseColMat;
use incflat_mesh::{ManifoldMesh, VertexData};

/// All stored entries `(row, col, value)`, column-major.
fn entries(l: &SparseColMat<usize, f64>) -> Vec<(usize, usize, f64)> {
    let r = l.as_ref();
    let sym = r.symbolic();
    let (cp, ri, val) = (sym.col_ptr(), sym.row_idx(), r.val());
    let mut out = Vec::new();
    for j in 0..l.ncols() {
        for k in cp[j]..cp[j + 1] {
            out.push((ri[k], j, val[k]));
        }
    }
    out
}

fn matvec(l: &SparseColMat<usize, f64>, x: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; l.nrows()];
    for (i, j, v) in entries(l) {
        y[i] += v * x[j];
    }
    y
}

/// Dirichlet energy `sum_f A_f |grad x|^2` of the piecewise-linear interpolant.
fn dirichlet(mesh: &ManifoldMesh, pos: &VertexData<[f64; 3]>, x: &[f64]) -> f64 {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let mut e = 0.0;
    for f in mesh.face_ids() {
        let [a, b, c] = mesh.face_vertices(f);
        let (e1, e2) = (sub(pos[b], pos[a]), sub(pos[c], pos[a]));
        let (g11, g12, g22) = (dot(e1, e1), dot(e1, e2), dot(e2, e2));
        let det = g11 * g22 - g12 * g12;
        let (d1, d2) = (x[b.index()] - x[a.index()], x[c.index()] - x[a.index()]);
        // |grad x|^2 = d^T G^{-1} d, area = sqrt(det)/2.
        let q = (g22 * d1 * d1 - 2.0 * g12 * d1 * d2 + g11 * d2 * d2) / det;
        e += q * det.sqrt() / 2.0;
    }
    e
}

#[test]
fn laplacian_structure_and_psd() {
    for t in test_meshes() {
        let g = Geometry::new(&t.mesh, &t.pos).unwrap();
        let w = g.cotan_weights().unwrap();
        let l = cotan_laplacian(&t.mesh, w);
        let n = t.mesh.n_vertices();
        assert_eq!((l.nrows(), l.ncols()), (n, n));
        assert_eq!(l.compute_nnz(), n + 2 * t.mesh.n_edges(), "{}", t.name);
        let ent = entries(&l);
        // Symmetric (exactly: the same sums in the same order).
        let mut a: Vec<(usize, usize, u64)> = ent.iter().map(|&(i, j, v)| (i, j, v.to_bits())).collect();
        let mut b: Vec<(usize, usize, u64)> = ent.iter().map(|&(i, j, v)| (j, i, v.to_bits())).collect();
        a.sort_unstable();
        b.sort_unstable();
        assert_eq!(a, b, "{}: L is not symmetric", t.name);
        // L 1 = 0.
        let scale = ent.iter().filter(|e| e.0 == e.1).map(|e| e.2.abs()).fold(0.0, f64::max);
        for (i, y) in matvec(&l, &vec![1.0; n]).iter().enumerate() {
            assert!(y.abs() <= 1e-12 * scale, "{}: (L 1)_{i} = {y}", t.name);
        }
        // Diagonal = sum of weights; off-diagonal = -w.
        for (i, j, v) in &ent {
            if i == j {
                let s: f64 = t
                    .mesh
                    .outgoing(incflat_mesh::VertexId(*i as u32))
                    .map(|h| w[h.edge()])
                    .sum();
                assert!((v - s).abs() <= 1e-12 * scale);
            }
        }
        // PSD and equal to the Dirichlet energy for pseudo-random vectors.
        for salt in 0..5u64 {
            let x: Vec<f64> = (0..n).map(|i| hash01(i, salt)).collect();
            let lx = matvec(&l, &x);
            let q: f64 = x.iter().zip(&lx).map(|(a, b)| a * b).sum();
            assert!(q >= -1e-12, "{}: x^T L x = {q}", t.name);
            let d = dirichlet(&t.mesh, &t.pos, &x);
            assert!((q - d).abs() <= 1e-10 * d.max(1.0), "{}: {q} vs Dirichlet {d}", t.name);
            let lx2 = apply_laplacian(&t.mesh, w, &VertexData::from_vec(x.clone()));
            for i in 0..n {
                assert!((lx[i] - lx2.as_slice()[i]).abs() <= 1e-12 * scale);
            }
        }
    }
}

#[test]
fn mass_matrix_is_diagonal() {
    let t = build("disk", disk(4), vec![(0, 1)]);
    let g = Geometry::new(&t.mesh, &t.pos).unwrap();
    let d = mass_matrix(g.vertex_areas_mixed_voronoi());
    let ent = entries(&d);
    assert_eq!(ent.len(), t.mesh.n_vertices());
    for (i, j, v) in ent {
        assert_eq!(i, j);
        assert_eq!(v, g.vertex_areas_mixed_voronoi().as_slice()[i]);
    }
}

/// curvature(l * exp((t u_i + t u_j)/2)) - K - t L u = O(t^2).
fn check_linearization(t: &TestMesh) {
    let g = Geometry::new(&t.mesh, &t.pos).unwrap();
    let k0 = g.vertex_curvatures();
    let l = cotan_laplacian(&t.mesh, g.cotan_weights().unwrap());
    let n = t.mesh.n_vertices();
    let u: Vec<f64> = (0..n).map(|i| hash01(i, 11)).collect();
    let lu = matvec(&l, &u);
    let err = |s: f64| -> f64 {
        let phi: VertexData<f64> = u.iter().map(|x| s * x).collect();
        let l2 = scale_lengths(&t.mesh, g.edge_lengths(), &phi);
        let k = vertex_curvatures_from_angles(&t.mesh, &corner_angles_from_lengths(&t.mesh, &l2).unwrap());
        (0..n)
            .map(|i| (k.as_slice()[i] - k0.as_slice()[i] - s * lu[i]).abs())
            .fold(0.0, f64::max)
    };
    // The first-order term itself is not small.
    let first = lu.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(first > 1e-3, "{}: L u is tiny", t.name);
    let mut s = 1e-2;
    let mut prev = err(s);
    assert!(prev < 1e-2 * first, "{}: error {prev} at t = {s}", t.name);
    for _ in 0..4 {
        s /= 2.0;
        let e = err(s);
        let ratio = prev / e;
        eprintln!(
            "{}: t = {s:.2e}, max |K(t u) - K - t L u| = {e:.3e}, ratio {ratio:.3}",
            t.name
        );
        assert!(
            (3.5..4.5).contains(&ratio),
            "{}: ratio {ratio} at t = {s} (errors {prev}, {e})",
            t.name
        );
        prev = e;
    }
}

#[test]
fn curvature_linearization_is_k_plus_l_phi() {
    check_linearization(&build("icosphere", perturb(icosphere(2), 0.03, 5), vec![(0, 0)]));
    check_linearization(&build("torus", perturb(torus(14, 8, 2.0, 0.7), 0.03, 6), vec![(1, 0)]));
    check_linearization(&build("disk", perturb(disk(6), 0.02, 7), vec![(0, 1)]));
}
