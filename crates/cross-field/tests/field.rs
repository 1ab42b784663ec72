//! The cross-field of eq. 10: on polyhedral fixtures whose metric is flat away
//! from the corners (cube, double-torus slab, annulus), a cross-field aligned
//! with the faces' edges is smooth across every edge once the seam rotations are
//! right, so the minimum of eq. 10 is zero; with wrong seam rotations it is not.

#![allow(clippy::unwrap_used)] // a test: panics are failures

use std::f64::consts::FRAC_PI_2;

use cross_field::{cross_field, seam_rotations};
use discrete_geometry::{chain_holonomy, generator_loops, tree_cotree, Geometry};
use incflat_mesh::{ManifoldMesh, VertexData, VertexId};

fn load(file: &str) -> (ManifoldMesh, VertexData<[f64; 3]>) {
    let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join(file)).unwrap();
    let c = mesh_io::clean(&read.raw, &mesh_io::CleanOptions::default()).unwrap();
    (c.mesh, VertexData::from_vec(c.positions))
}

struct Exact {
    tc: discrete_geometry::TreeCotree,
    gens: Vec<discrete_geometry::GeneratorLoop>,
    cones: Vec<(VertexId, i32)>,
    loop_k: Vec<i32>,
    seams: cross_field::SeamRotations,
}

fn exact_seams(m: &ManifoldMesh, p: &VertexData<[f64; 3]>) -> Exact {
    let g = Geometry::new(m, p).unwrap();
    let cones: Vec<(VertexId, i32)> = m
        .vertices()
        .filter(|&v| !m.is_boundary_vertex(v) && g.vertex_curvatures()[v].abs() > 1e-6)
        .map(|v| (v, (g.vertex_curvatures()[v] / FRAC_PI_2).round() as i32))
        .collect();
    let tc = tree_cotree(m, g.edge_lengths());
    let gens = generator_loops(m, &tc);
    let loop_k: Vec<i32> = gens
        .iter()
        .map(|gl| (chain_holonomy(m, g.corner_angles(), &gl.faces).unwrap() / FRAC_PI_2).round() as i32)
        .collect();
    let seams = seam_rotations(m, &tc, &gens, &cones, &loop_k).unwrap();
    Exact {
        tc,
        gens,
        cones,
        loop_k,
        seams,
    }
}

fn field(m: &ManifoldMesh, p: &VertexData<[f64; 3]>, x: &Exact) -> cross_field::CrossField {
    cross_field(m, p, &x.tc, &x.gens, &x.seams, &x.cones, &x.loop_k).unwrap()
}

#[test]
fn polyhedral_fixtures_have_a_zero_energy_cross_field() {
    for file in ["cube.obj", "double_torus.obj", "annulus.obj"] {
        let (m, p) = load(file);
        let x = exact_seams(&m, &p);
        let f = field(&m, &p, &x);
        assert!(f.energy < 1e-18, "{file}: energy {}", f.energy);
        assert!(f.theta.iter().all(|t| t.is_finite()));
    }
}

#[test]
fn wrong_seam_rotations_cost_energy() {
    let (m, p) = load("cube.obj");
    let mut x = exact_seams(&m, &p);
    // Changing the holonomy target of the cones is inconsistent with the seams.
    x.cones[0].1 = 2;
    assert!(cross_field(&m, &p, &x.tc, &x.gens, &x.seams, &x.cones, &x.loop_k).is_err());
    // Turning one seam by a quarter (and moving the mismatch to its two ends as
    // cone indices that fit) costs energy: the field must bend.
    let mut x = exact_seams(&m, &p);
    let e = m.edges().find(|&e| x.seams.seams[e]).unwrap();
    x.seams.k[e] = (x.seams.k[e] + 1) % 4;
    let f = cross_field(&m, &p, &x.tc, &x.gens, &x.seams, &x.cones, &x.loop_k);
    assert!(f.is_err() || f.unwrap().energy > 0.1);
}

#[test]
fn smooth_surfaces_get_a_finite_smooth_field() {
    let (m, mut p) = load("icosphere.obj");
    incflat_testkit::jitter(p.as_mut_slice(), 0.01);
    let f = cone_flatten::flatten(&m, &p, &cone_flatten::FlattenConfig::default()).unwrap();
    let ids: Vec<VertexId> = f.candidates.iter().map(|c| c.0).collect();
    let r = cone_round::round_candidates(&m, &p, &ids, &f.phi, &cone_round::RoundConfig::default()).unwrap();
    let g = Geometry::new(&m, &p).unwrap();
    let tc = tree_cotree(&m, g.edge_lengths());
    let s = seam_rotations(&m, &tc, &[], &r.cones, &[]).unwrap();
    let field = cross_field(&m, &p, &tc, &[], &s, &r.cones, &[]).unwrap();
    // The curvature between cones must be absorbed by the field's turning: the
    // energy is positive but small per edge (a smooth field, not a random one).
    let per_edge = field.energy / m.n_edges() as f64;
    assert!(
        field.energy > 0.0 && per_edge < 0.05,
        "energy {} ({per_edge} per edge)",
        field.energy
    );
}

/// The intrinsic transport angles (from corner angles) are the extrinsic ones:
/// the angle between the faces' first-edge frames across each edge, measured
/// in 3D about the face normals.
#[test]
fn intrinsic_transport_angles_match_the_extrinsic_ones() {
    use discrete_geometry::vec3::{cross, dot, sub};
    use std::f64::consts::{PI, TAU};
    for file in ["torus.obj", "icosphere.obj", "annulus.obj"] {
        let (m, p) = load(file);
        let g = Geometry::new(&m, &p).unwrap();
        let kappa = cross_field::transport_angles(&m, g.corner_angles());
        let angle_in_face = |f: incflat_mesh::FaceId, d: [f64; 3]| {
            let [a, b, c] = m.face_vertices(f);
            let e1 = sub(p[b], p[a]);
            let perp = cross(cross(e1, sub(p[c], p[a])), e1);
            (dot(d, perp) / dot(perp, perp).sqrt()).atan2(dot(d, e1) / dot(e1, e1).sqrt())
        };
        let mut checked = 0;
        for e in m.edges() {
            let (f0, Some(f1)) = m.edge_faces(e) else {
                assert_eq!(kappa[e], 0.0);
                continue;
            };
            let h = m.edge_halfedge(e);
            let d = sub(p[m.tip(h)], p[m.tail(h)]);
            let k = angle_in_face(f1, d) - angle_in_face(f0, d);
            let want = (k + PI).rem_euclid(TAU) - PI;
            let diff = (kappa[e] - want + PI).rem_euclid(TAU) - PI;
            assert!(diff.abs() < 1e-12, "{file}: edge {e}: {} vs {want}", kappa[e]);
            checked += 1;
        }
        assert!(checked > 100, "{file}");
    }
}
