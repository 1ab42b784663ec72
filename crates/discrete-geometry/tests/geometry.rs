//! Geometry: angles, areas, cotangent weights, curvature, Gauss-Bonnet.
#![allow(clippy::unwrap_used)]

mod common;

use std::f64::consts::PI;

use common::*;
use discrete_geometry::*;
use incflat_mesh::{CornerId, EdgeData, FaceId, Idx, ManifoldMesh, VertexData};

#[test]
fn right_isosceles_cotan_weights() {
    let t = build("triangle", right_isosceles(), vec![(0, 1)]);
    let g = Geometry::new(&t.mesh, &t.pos).unwrap();
    let w = g.cotan_weights().unwrap();
    let angles = g.corner_angles();
    // Corner 0 at the right angle, corners 1 and 2 at 45 degrees.
    assert!((angles[CornerId(0)] - PI / 2.0).abs() < 1e-15);
    assert!((angles[CornerId(1)] - PI / 4.0).abs() < 1e-15);
    assert!((angles[CornerId(2)] - PI / 4.0).abs() < 1e-15);
    assert!((g.face_areas()[FaceId(0)] - 0.5).abs() < 1e-15);
    let from_angles = cotan_weights_from_angles(&t.mesh, angles).unwrap();
    for e in t.mesh.edges() {
        let [a, b] = t.mesh.edge_vertices(e);
        // The hypotenuse (v1 v2) is opposite the right angle: cot = 0. The legs are
        // opposite a 45-degree corner: cot = 1, one term on a boundary edge: w = 1/2.
        let expected = if a.0 + b.0 == 3 { 0.0 } else { 0.5 };
        assert!((w[e] - expected).abs() < 1e-15, "edge {e}: {} vs {expected}", w[e]);
        assert!(
            (from_angles[e] - expected).abs() < 1e-15,
            "edge {e}: {} vs {expected}",
            from_angles[e]
        );
    }
    // Curvature: boundary geodesic curvature pi - angle; sum 2 pi.
    let k = g.vertex_curvatures();
    assert!((k[incflat_mesh::VertexId(0)] - PI / 2.0).abs() < 1e-15);
    assert!((g.total_curvature()[0] - 2.0 * PI).abs() < 1e-14);
}

#[test]
fn regular_tetrahedron_angle_defect_is_pi() {
    let t = build("tetrahedron", tetrahedron(), vec![(0, 0)]);
    let g = Geometry::new(&t.mesh, &t.pos).unwrap();
    for a in g.corner_angles().iter() {
        assert!((a - PI / 3.0).abs() < 1e-14);
    }
    for &k in g.vertex_curvatures().iter() {
        assert!((k - PI).abs() < 1e-13, "defect {k}");
    }
    // cot 60 = 1/sqrt(3); each edge has two such terms: w = 1/sqrt(3).
    for &w in g.cotan_weights().unwrap().iter() {
        assert!((w - 1.0 / 3f64.sqrt()).abs() < 1e-14);
    }
}

fn gb_tolerance(mesh: &ManifoldMesh, k: &VertexData<f64>) -> Vec<f64> {
    // 1e-9 relative to the scale of the curvature sums (|2 pi chi|, or sum |K|).
    let mut abs_sum = vec![0.0; mesh.n_components()];
    for v in mesh.vertices() {
        abs_sum[mesh.vertex_component(v).index()] += k[v].abs();
    }
    mesh.component_topology()
        .iter()
        .zip(abs_sum)
        .map(|(t, s)| 1e-9 * (2.0 * PI * t.euler_characteristic.abs() as f64).max(s).max(1.0))
        .collect()
}

#[test]
fn gauss_bonnet_on_test_meshes() {
    let mut worst: f64 = 0.0;
    for t in test_meshes() {
        let g = Geometry::new(&t.mesh, &t.pos).unwrap();
        let res = g.gauss_bonnet_residual();
        let tol = gb_tolerance(&t.mesh, g.vertex_curvatures());
        let topo = t.mesh.component_topology();
        for (c, r) in res.iter().enumerate() {
            assert!(r.abs() <= tol[c], "{} component {c}: residual {r}", t.name);
            let total = g.total_curvature()[c];
            assert!((total - 2.0 * PI * topo[c].euler_characteristic as f64 - r).abs() < 1e-12);
            worst = worst.max(r.abs());
        }
        // Same from intrinsic lengths.
        let angles = corner_angles_from_lengths(&t.mesh, g.edge_lengths()).unwrap();
        let k2 = vertex_curvatures_from_angles(&t.mesh, &angles);
        for v in t.mesh.vertices() {
            assert_eq!(k2[v], g.vertex_curvatures()[v]);
        }
        // And for a conformally scaled metric (Gauss-Bonnet holds for any metric).
        let phi: VertexData<f64> = t.mesh.vertices().map(|v| 0.05 * hash01(v.index(), 7)).collect();
        let l2 = scale_lengths(&t.mesh, g.edge_lengths(), &phi);
        let k3 = vertex_curvatures_from_angles(&t.mesh, &corner_angles_from_lengths(&t.mesh, &l2).unwrap());
        let tol3 = gb_tolerance(&t.mesh, &k3);
        for (c, r) in gauss_bonnet_residuals(&t.mesh, &k3).iter().enumerate() {
            assert!(r.abs() <= tol3[c], "{} scaled, component {c}: residual {r}", t.name);
            worst = worst.max(r.abs());
        }
    }
    eprintln!("max |Gauss-Bonnet residual| over synthetic meshes: {worst:.3e}");
}

#[test]
fn vertex_areas_sum_to_total_area() {
    for t in test_meshes() {
        let g = Geometry::new(&t.mesh, &t.pos).unwrap();
        let total = g.total_area();
        let mixed: f64 = g.vertex_areas_mixed_voronoi().iter().sum();
        let bary: f64 = g.vertex_areas_barycentric().iter().sum();
        assert!(
            (mixed - total).abs() <= 1e-12 * total,
            "{}: mixed {mixed} vs {total}",
            t.name
        );
        assert!(
            (bary - total).abs() <= 1e-12 * total,
            "{}: barycentric {bary} vs {total}",
            t.name
        );
        assert!(g.vertex_areas_mixed_voronoi().iter().all(|&a| a > 0.0), "{}", t.name);
        let from_lengths = vertex_areas_mixed_voronoi_from_lengths(&t.mesh, g.edge_lengths()).unwrap();
        assert_eq!(&from_lengths, g.vertex_areas_mixed_voronoi());
        let fa = face_areas_from_lengths(&t.mesh, g.edge_lengths()).unwrap();
        assert_eq!(&fa, g.face_areas());
    }
}

#[test]
fn mixed_voronoi_obtuse_and_acute() {
    // Obtuse at v2 (angle > 90 degrees): A/2 there, A/4 at the others.
    let soup = (vec![[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [2.0, 0.5, 0.0]], vec![[0, 1, 2]]);
    let t = build("obtuse", soup, vec![(0, 1)]);
    let g = Geometry::new(&t.mesh, &t.pos).unwrap();
    let a = g.vertex_areas_mixed_voronoi();
    let area = 1.0;
    assert!((a[incflat_mesh::VertexId(2)] - area / 2.0).abs() < 1e-14);
    assert!((a[incflat_mesh::VertexId(0)] - area / 4.0).abs() < 1e-14);
    // Equilateral: a third each.
    let soup = (
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 3f64.sqrt() / 2.0, 0.0]],
        vec![[0, 1, 2]],
    );
    let t = build("equilateral", soup, vec![(0, 1)]);
    let g = Geometry::new(&t.mesh, &t.pos).unwrap();
    for &x in g.vertex_areas_mixed_voronoi().iter() {
        assert!((x - 3f64.sqrt() / 12.0).abs() < 1e-15);
    }
    // Right isosceles: the right-angle corner is not obtuse; Voronoi parts 1/4, 1/8, 1/8.
    let t = build("triangle", right_isosceles(), vec![(0, 1)]);
    let g = Geometry::new(&t.mesh, &t.pos).unwrap();
    let a = g.vertex_areas_mixed_voronoi();
    assert!((a[incflat_mesh::VertexId(0)] - 0.25).abs() < 1e-15);
    assert!((a[incflat_mesh::VertexId(1)] - 0.125).abs() < 1e-15);
}

#[test]
fn from_lengths_errors_and_degenerate_angles() {
    let t = build("triangle", right_isosceles(), vec![(0, 1)]);
    let m = &t.mesh;
    let bad: EdgeData<f64> = EdgeData::from_vec(vec![1.0, 1.0, 3.0]);
    match corner_angles_from_lengths(m, &bad) {
        Err(GeometryError::TriangleInequality { face, .. }) => assert_eq!(face, FaceId(0)),
        other => panic!("expected a triangle-inequality error, got {other:?}"),
    }
    assert!(matches!(
        cotan_weights_from_lengths(m, &bad),
        Err(GeometryError::TriangleInequality { .. })
    ));
    assert!(matches!(
        face_areas_from_lengths(m, &bad),
        Err(GeometryError::TriangleInequality { .. })
    ));
    let neg = EdgeData::from_vec(vec![1.0, -1.0, 1.0]);
    assert!(matches!(
        corner_angles_from_lengths(m, &neg),
        Err(GeometryError::InvalidLength { .. })
    ));
    let nan = EdgeData::from_vec(vec![1.0, f64::NAN, 1.0]);
    assert!(matches!(
        corner_angles_from_lengths(m, &nan),
        Err(GeometryError::InvalidLength { .. })
    ));
    let short = EdgeData::from_vec(vec![1.0, 1.0]);
    assert!(matches!(
        corner_angles_from_lengths(m, &short),
        Err(GeometryError::WrongLength { .. })
    ));

    // Degenerate but valid lengths: angles still sum to pi, cotangents are an error.
    for l in [[1.0, 1.0, 2.0], [0.0, 1.0, 1.0], [0.0, 0.0, 0.0], [2.0, 1.0, 1.0]] {
        let lengths = EdgeData::from_vec(face_order(m, l));
        let a = corner_angles_from_lengths(m, &lengths).unwrap();
        let s: f64 = a.iter().sum();
        assert!((s - PI).abs() < 1e-15, "{l:?}: {a:?}");
        assert!(a.iter().all(|x| x.is_finite() && *x >= 0.0));
        assert!(matches!(
            cotan_weights_from_lengths(m, &lengths),
            Err(GeometryError::DegenerateFace { .. })
        ));
        assert_eq!(face_areas_from_lengths(m, &lengths).unwrap()[FaceId(0)], 0.0);
    }
    // Degenerate positions: Geometry clamps, cotangent weights report the face.
    let soup = (vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [3.0, 0.0, 0.0]], vec![[0, 1, 2]]);
    let t = build("flat", soup, vec![(0, 1)]);
    let g = Geometry::new(&t.mesh, &t.pos).unwrap();
    assert_eq!(g.face_areas()[FaceId(0)], 0.0);
    let s: f64 = g.corner_angles().iter().sum();
    assert!((s - PI).abs() < 1e-15);
    assert_eq!(
        g.cotan_weights(),
        Err(GeometryError::DegenerateFace { face: FaceId(0) })
    );
    // Bad positions.
    let pos = VertexData::from_vec(vec![[0.0, 0.0, 0.0], [f64::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    assert!(matches!(
        Geometry::new(&t.mesh, &pos),
        Err(GeometryError::NonFinitePosition { .. })
    ));
    let pos = VertexData::from_vec(vec![[0.0, 0.0, 0.0]]);
    assert!(matches!(
        Geometry::new(&t.mesh, &pos),
        Err(GeometryError::PositionCount { .. })
    ));
}

/// Edge lengths (in edge id order) for a one-face mesh whose face lengths are `l`.
fn face_order(m: &ManifoldMesh, l: [f64; 3]) -> Vec<f64> {
    let mut out = vec![0.0; 3];
    for (i, h) in m.face_halfedges(FaceId(0)).iter().enumerate() {
        out[h.edge().idx()] = l[i];
    }
    out
}

#[test]
fn cotan_weights_agree_between_formulas() {
    for t in test_meshes() {
        let g = Geometry::new(&t.mesh, &t.pos).unwrap();
        let w = g.cotan_weights().unwrap();
        let wa = cotan_weights_from_angles(&t.mesh, g.corner_angles()).unwrap();
        let wl = cotan_weights_from_lengths(&t.mesh, g.edge_lengths()).unwrap();
        for e in t.mesh.edges() {
            assert!((w[e] - wa[e]).abs() <= 1e-12 * (1.0 + w[e].abs()), "{}", t.name);
            assert_eq!(w[e], wl[e]);
        }
    }
}

#[test]
fn scale_invariance_of_angles() {
    let t = build("torus", perturb(torus(12, 7, 2.0, 0.7), 0.02, 2), vec![(1, 0)]);
    let g = Geometry::new(&t.mesh, &t.pos).unwrap();
    let phi = VertexData::from_elem(0.7, t.mesh.n_vertices());
    let l2 = scale_lengths(&t.mesh, g.edge_lengths(), &phi);
    let a2 = corner_angles_from_lengths(&t.mesh, &l2).unwrap();
    for (c, a) in a2.iter_enumerated() {
        assert!((a - g.corner_angles()[c]).abs() < 1e-13);
    }
    for e in t.mesh.edges() {
        assert!((l2[e] - 0.7f64.exp() * g.edge_lengths()[e]).abs() < 1e-13);
    }
}

#[test]
fn mollification_leaves_good_meshes_alone_and_fixes_degenerate_faces() {
    use discrete_geometry::{mollify_lengths, Mollification, MOLLIFY_DELTA_REL};
    // Good triangles: eps = 0 and the lengths are bit-identical.
    for t in test_meshes() {
        let g = Geometry::new(&t.mesh, &t.pos).unwrap();
        let m = Geometry::mollified(&t.mesh, &t.pos).unwrap();
        assert_eq!(m.mollification().epsilon, 0.0, "{}", t.name);
        assert_eq!(m.mollification().faces, 0, "{}", t.name);
        assert_eq!(g.edge_lengths().as_slice(), m.edge_lengths().as_slice(), "{}", t.name);
    }
    // A cap (collinear), a needle with a zero-length edge and a good triangle,
    // side by side: eps is the largest shortfall, every margin is >= delta
    // afterwards, the cotangents are finite and Gauss-Bonnet still holds.
    let pos = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0], // cap 0-1-2
        [5.0, 0.0, 0.0],
        [5.0, 0.0, 0.0], // needle 3-4-5 (zero-length edge 3-4)
        [5.0, 3.0, 0.0],
        [8.0, 0.0, 0.0],
        [9.0, 0.0, 0.0],
        [8.0, 1.0, 0.0],
    ];
    let soup = (pos, vec![[0, 1, 2], [3, 4, 5], [6, 7, 8]]);
    let t = build("degenerate", soup, vec![(0, 1), (0, 1), (0, 1)]);
    assert!(Geometry::new(&t.mesh, &t.pos).unwrap().cotan_weights().is_err());
    let g = Geometry::mollified(&t.mesh, &t.pos).unwrap();
    let Mollification { delta, epsilon, faces } = g.mollification();
    let lengths = edge_lengths_from_positions(&t.mesh, &t.pos);
    let mean = lengths.iter().sum::<f64>() / lengths.len() as f64;
    assert!((delta - MOLLIFY_DELTA_REL * mean).abs() <= 1e-15 * delta);
    assert_eq!(faces, 2);
    assert!(
        (epsilon - delta).abs() <= 1e-12 * delta,
        "both margins were 0: {epsilon} vs {delta}"
    );
    let (again, _) = mollify_lengths(&t.mesh, &lengths, MOLLIFY_DELTA_REL);
    assert_eq!(again.as_slice(), g.edge_lengths().as_slice());
    for f in t.mesh.face_ids() {
        let hs = t.mesh.face_halfedges(f);
        let l = hs.map(|h| g.edge_lengths()[h.edge()]);
        for i in 0..3 {
            let margin = l[(i + 1) % 3] + l[(i + 2) % 3] - l[i];
            assert!(margin >= delta * (1.0 - 1e-9), "{f}: margin {margin} < {delta}");
        }
        assert!(g.face_areas()[f] > 0.0);
    }
    assert!(g.cotan_weights().unwrap().iter().all(|w| w.is_finite()));
    for (i, r) in g.gauss_bonnet_residual().iter().enumerate() {
        assert!(r.abs() < 1e-12, "component {i}: {r}");
    }
}
