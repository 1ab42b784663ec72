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
