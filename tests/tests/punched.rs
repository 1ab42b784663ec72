//! The many-boundary-loops regression (issue 19): meshes with holes punched
//! around random faces, from the stress family of incflat-testkit. A boundary
//! loop's generator chain folds back at every *ear* (a boundary vertex with a
//! single face); the holonomy used to count a fold as no turn, off by pi on
//! loops with an odd number of ears, and cross-field then found the seam
//! rotations inconsistent with the transport angles ("generator loop 3: the
//! transport angles sum to -3.22, the holonomies require -0.079").

#![allow(clippy::unwrap_used)] // a test: panics are failures

use std::f64::consts::{FRAC_PI_2, TAU};

use cone_round::round_loops;
use cross_field::{cross_field, seam_rotations, transport_angles};
use discrete_geometry::{chain_holonomy, generator_loops, tree_cotree, Geometry};
use incflat_mesh::VertexData;
use mesh_io::{clean, CleanOptions, RawMesh};

fn import(m: &incflat_testkit::Mesh) -> mesh_io::Cleaned {
    let raw = RawMesh {
        positions: m.positions.clone(),
        vertex_lines: (1..=m.positions.len() as u32).collect(),
        polygons: m
            .faces
            .iter()
            .map(|f| f.iter().map(|&v| i64::from(v)).collect())
            .collect(),
        polygon_lines: (0..m.faces.len() as u32).collect(),
    };
    clean(&raw, &CleanOptions::default()).unwrap()
}

#[test]
fn punched_meshes_have_consistent_boundary_holonomies_and_a_cross_field() {
    let sphere = incflat_testkit::icosphere(4);
    let mut odd_loops = 0;
    for (holes, seed) in [(1, 1), (10, 2), (40, 3), (40, 4), (80, 5), (200, 6)] {
        let c = import(&incflat_testkit::punched(&sphere, holes, seed, 3));
        let (m, p) = (&c.mesh, VertexData::from_vec(c.positions.clone()));
        let geom = Geometry::mollified(m, &p).unwrap();
        let tc = tree_cotree(m, geom.edge_lengths());
        let gens = generator_loops(m, &tc);
        let kappa = transport_angles(m, geom.corner_angles());
        for (g, gl) in gens.iter().enumerate() {
            let n = gl.faces.len();
            let folds = (0..n)
                .filter(|&k| gl.faces[(k + n - 1) % n] == gl.faces[(k + 1) % n])
                .count();
            odd_loops += folds % 2;
            // The transport around the chain, edge by edge, is the holonomy modulo 2 pi.
            let mut transport = 0.0;
            for k in 0..n {
                let (f, next) = (gl.faces[k], gl.faces[(k + 1) % n]);
                let h = m
                    .face_halfedges(f)
                    .into_iter()
                    .find(|h| m.face(h.twin()) == Some(next))
                    .unwrap();
                transport += if h.0 % 2 == 0 {
                    kappa[h.edge()]
                } else {
                    -kappa[h.edge()]
                };
            }
            let a = chain_holonomy(m, geom.corner_angles(), &gl.faces).unwrap();
            let off = (a - transport).rem_euclid(TAU);
            assert!(
                off.min(TAU - off) < 1e-9,
                "{holes} holes, seed {seed}, loop {g} ({folds} folds): holonomy {a}, transport {transport}"
            );
        }
        // The stages' own path: rounded loop holonomies (flat metric, no
        // cones), seam rotations, and a cross-field that agrees with both.
        let phi = VertexData::from_elem(0.0, m.n_vertices());
        let (loops, _) = round_loops(m, &p, &phi, &gens).unwrap();
        let loop_k: Vec<i32> = loops.iter().map(|l| l.k).collect();
        for l in &loops {
            assert!(
                (l.angle - f64::from(l.k) * FRAC_PI_2).abs() < 0.8,
                "{holes} holes: {l:?}"
            );
        }
        let seams = seam_rotations(m, &tc, &gens, &[], &loop_k).unwrap();
        cross_field(m, &p, &tc, &gens, &seams, &[], &loop_k)
            .unwrap_or_else(|e| panic!("{holes} holes, seed {seed}: {e}"));
    }
    assert!(
        odd_loops >= 3,
        "the family must exercise loops with an odd number of ears ({odd_loops})"
    );
}
