//! The holonomy angle of face chains (paper eq. 2).

#![allow(clippy::unwrap_used)] // a test: panics are failures

use std::f64::consts::PI;

use discrete_geometry::{
    chain_holonomy, corner_angles_from_lengths, generator_loops, scale_lengths, tree_cotree, Geometry,
};
use incflat_mesh::{FaceId, ManifoldMesh, VertexData, VertexId};

fn load(file: &str) -> (ManifoldMesh, VertexData<[f64; 3]>) {
    let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join(file)).unwrap();
    let c = mesh_io::clean(&read.raw, &mesh_io::CleanOptions::default()).unwrap();
    (c.mesh, VertexData::from_vec(c.positions))
}

/// The counter-clockwise ring of faces around an interior vertex.
fn ring(m: &ManifoldMesh, v: VertexId) -> Vec<FaceId> {
    m.outgoing(v).filter_map(|h| m.face(h)).collect()
}

#[test]
fn vertex_rings_give_the_angle_defect() {
    for file in ["icosphere.obj", "torus.obj", "double_torus.obj", "cube.obj"] {
        let (m, p) = load(file);
        let g = Geometry::new(&m, &p).unwrap();
        for v in m.vertices() {
            let a = chain_holonomy(&m, g.corner_angles(), &ring(&m, v)).unwrap();
            assert!(
                (a - g.vertex_curvatures()[v]).abs() < 1e-12,
                "{file} {v}: {a} vs {}",
                g.vertex_curvatures()[v]
            );
            // The clockwise ring turns the other way: 2 pi - A' = -(2 pi - A), A' = 4 pi - A.
            let mut cw = ring(&m, v);
            cw.reverse();
            let b = chain_holonomy(&m, g.corner_angles(), &cw).unwrap();
            assert!((a + b - 4.0 * PI).abs() < 1e-12, "{file} {v}: {a} + {b}");
        }
    }
}

#[test]
fn holonomy_follows_the_scaled_metric() {
    // A conformal scale factor changes the angles, and the vertex-ring holonomy
    // follows the scaled metric's angle defect.
    let (m, p) = load("double_torus.obj");
    let g = Geometry::new(&m, &p).unwrap();
    let phi: VertexData<f64> = m.vertices().map(|v| 0.05 * ((v.0 as f64) * 0.37).sin()).collect();
    let lengths = scale_lengths(&m, g.edge_lengths(), &phi);
    let angles = corner_angles_from_lengths(&m, &lengths).unwrap();
    let curv = discrete_geometry::vertex_curvatures_from_angles(&m, &angles);
    for v in m.vertices().step_by(7) {
        let a = chain_holonomy(&m, &angles, &ring(&m, v)).unwrap();
        assert!((a - curv[v]).abs() < 1e-12);
    }
    // Generator loops give finite angles, and stay consistent when evaluated twice.
    let tc = tree_cotree(&m, g.edge_lengths());
    for gl in generator_loops(&m, &tc) {
        let a = chain_holonomy(&m, &angles, &gl.faces).unwrap();
        assert!(a.is_finite());
        assert_eq!(a, chain_holonomy(&m, &angles, &gl.faces).unwrap());
    }
}

#[test]
fn loops_around_cube_corners_give_pi_over_2() {
    // Each corner of the subdivided cube carries exactly pi/2 of curvature.
    let (m, p) = load("cube.obj");
    let g = Geometry::new(&m, &p).unwrap();
    for v in m.vertices().filter(|&v| g.vertex_curvatures()[v].abs() > 1.0) {
        let a = chain_holonomy(&m, g.corner_angles(), &ring(&m, v)).unwrap();
        assert!((a - PI / 2.0).abs() < 1e-12);
    }
}

/// A planar `n x n` grid of unit squares split by the diagonal `(i, j)-(i+1, j+1)`,
/// except the corner square at `(n - 1, 0)`, so that the outer boundary has one
/// ear (a boundary vertex with a single face) at `(0, n)`. Two holes: all faces
/// around `(2, 2)` but one, and all faces around `(5, 5)` but one, each leaving
/// an ear at the hole's centre vertex.
fn planar_grid_with_ears(n: u32) -> (ManifoldMesh, VertexData<[f64; 3]>) {
    let id = |i: u32, j: u32| j * (n + 1) + i;
    let mut faces: Vec<[u32; 3]> = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i, j) == (n - 1, 0) {
                faces.push([a, b, d]);
                faces.push([b, c, d]);
            } else {
                faces.push([a, b, c]);
                faces.push([a, c, d]);
            }
        }
    }
    for centre in [id(2, 2), id(5, 5)] {
        let around: Vec<usize> = (0..faces.len()).filter(|&f| faces[f].contains(&centre)).collect();
        let keep = around[0];
        let drop: Vec<usize> = around.into_iter().filter(|&f| f != keep).collect();
        faces = faces
            .into_iter()
            .enumerate()
            .filter(|(f, _)| !drop.contains(f))
            .map(|(_, t)| t)
            .collect();
    }
    let nv = ((n + 1) * (n + 1)) as usize;
    let pos = (0..nv)
        .map(|v| [f64::from(v as u32 % (n + 1)), f64::from(v as u32 / (n + 1)), 0.0])
        .collect();
    (ManifoldMesh::new(nv, &faces).unwrap(), VertexData::from_vec(pos))
}

#[test]
fn boundary_loops_with_an_odd_number_of_ears_have_the_planar_holonomy() {
    // A planar surface has no curvature: every loop's transport is the identity,
    // and the boundary chains (boundary on the right) turn by -2 pi around a hole
    // (A = 4 pi) and +2 pi along the outer border (A = 0). Each loop here folds
    // back at exactly one ear; counting the fold as no turn was off by pi.
    let (m, p) = planar_grid_with_ears(8);
    let g = Geometry::new(&m, &p).unwrap();
    let ears = m
        .vertices()
        .filter(|&v| m.is_boundary_vertex(v) && m.outgoing(v).filter_map(|h| m.face(h)).count() == 1)
        .count();
    assert_eq!((m.boundary_loops().len(), ears), (3, 3));
    let tc = tree_cotree(&m, g.edge_lengths());
    let loops = generator_loops(&m, &tc);
    assert_eq!(loops.len(), 2);
    for gl in &loops {
        let discrete_geometry::LoopKind::Boundary { boundary_loop } = gl.kind else {
            panic!("a planar grid has no handles")
        };
        let outer = m.boundary_loops()[boundary_loop]
            .iter()
            .any(|&h| m.tail(h) == VertexId(0) || m.tip(h) == VertexId(0));
        let folds = (0..gl.faces.len())
            .filter(|&k| gl.faces[(k + gl.faces.len() - 1) % gl.faces.len()] == gl.faces[(k + 1) % gl.faces.len()])
            .count();
        assert_eq!(folds, 1, "loop {boundary_loop}");
        let a = chain_holonomy(&m, g.corner_angles(), &gl.faces).unwrap();
        let want = if outer { 0.0 } else { 4.0 * PI };
        assert!(
            (a - want).abs() < 1e-12,
            "loop {boundary_loop} (outer: {outer}): {a} vs {want}"
        );
    }
}
