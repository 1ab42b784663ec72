//! Seam rotations against an exact geometric unfolding: on the subdivided cube
//! and the double-torus slab the input metric is already flat away from its
//! corners (curvature exactly +-pi/2 there), so unfolding the cut mesh face by
//! face gives the true rotation across every seam edge.

#![allow(clippy::unwrap_used)] // a test: panics are failures

use std::f64::consts::FRAC_PI_2;

use cross_field::{seam_rotations, SeamError};
use discrete_geometry::{chain_holonomy, generator_loops, tree_cotree, Geometry};
use incflat_mesh::{FaceData, FaceId, ManifoldMesh, VertexData, VertexId};

fn load(file: &str) -> (ManifoldMesh, VertexData<[f64; 3]>) {
    let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join(file)).unwrap();
    let c = mesh_io::clean(&read.raw, &mesh_io::CleanOptions::default()).unwrap();
    (c.mesh, VertexData::from_vec(c.positions))
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Per-face 2D corner positions from unfolding across non-seam edges.
fn unfold(m: &ManifoldMesh, p: &VertexData<[f64; 3]>, seams: &incflat_mesh::EdgeData<bool>) -> FaceData<[[f64; 2]; 3]> {
    let mut lay: FaceData<Option<[[f64; 2]; 3]>> = FaceData::from_elem(None, m.n_faces());
    for seed in m.face_ids() {
        if lay[seed].is_some() {
            continue;
        }
        let [a, b, c] = m.face_vertices(seed);
        let (lab, lac, lbc) = (dist(p[a], p[b]), dist(p[a], p[c]), dist(p[b], p[c]));
        let x = (lab * lab + lac * lac - lbc * lbc) / (2.0 * lab);
        lay[seed] = Some([[0.0, 0.0], [lab, 0.0], [x, (lac * lac - x * x).max(0.0).sqrt()]]);
        let mut stack = vec![seed];
        while let Some(f) = stack.pop() {
            let lf = lay[f].unwrap();
            for (i, h) in m.face_halfedges(f).into_iter().enumerate() {
                let Some(g) = m.face(h.twin()) else { continue };
                if seams[h.edge()] || lay[g].is_some() {
                    continue;
                }
                // Shared edge a -> b in f; in g it runs b -> a, with g's third vertex on its left.
                let (pa, pb) = (lf[i], lf[(i + 1) % 3]);
                let t = h.twin();
                let j = m.local_index(t); // in g: vertex j = b, j + 1 = a
                let vs = m.face_vertices(g);
                let (b, a, c) = (vs[j], vs[(j + 1) % 3], vs[(j + 2) % 3]);
                let d = [pa[0] - pb[0], pa[1] - pb[1]];
                let l = (d[0] * d[0] + d[1] * d[1]).sqrt();
                let (lbc, lac) = (dist(p[b], p[c]), dist(p[a], p[c]));
                let x = (lbc * lbc - lac * lac + l * l) / (2.0 * l);
                let y = (lbc * lbc - x * x).max(0.0).sqrt();
                let (u, w) = ([d[0] / l, d[1] / l], [-d[1] / l, d[0] / l]);
                let pc = [pb[0] + x * u[0] + y * w[0], pb[1] + x * u[1] + y * w[1]];
                let mut out = [[0.0; 2]; 3];
                out[j] = pb;
                out[(j + 1) % 3] = pa;
                out[(j + 2) % 3] = pc;
                lay[g] = Some(out);
                stack.push(g);
            }
        }
    }
    lay.iter().map(|l| l.unwrap()).collect()
}

fn check_against_unfolding(file: &str) -> usize {
    let (m, p) = load(file);
    let g = Geometry::new(&m, &p).unwrap();
    let cones: Vec<(VertexId, i32)> = m
        .vertices()
        .filter(|&v| !m.is_boundary_vertex(v) && g.vertex_curvatures()[v].abs() > 1e-6)
        .map(|v| (v, (g.vertex_curvatures()[v] / FRAC_PI_2).round() as i32))
        .collect();
    let tc = tree_cotree(&m, g.edge_lengths());
    let gens = generator_loops(&m, &tc);
    let loop_k: Vec<i32> = gens
        .iter()
        .map(|gl| (chain_holonomy(&m, g.corner_angles(), &gl.faces).unwrap() / FRAC_PI_2).round() as i32)
        .collect();
    let s = seam_rotations(&m, &tc, &gens, &cones, &loop_k).unwrap();
    let lay = unfold(&m, &p, &s.seams);
    let mut n = 0;
    for e in m.edges().filter(|&e| s.seams[e]) {
        let h = m.edge_halfedge(e);
        let (f0, f1) = (m.face(h).unwrap(), m.face(h.twin()).unwrap());
        let vec_in = |f: FaceId| {
            let vs = m.face_vertices(f);
            let (a, b) = (m.tail(h), m.tip(h));
            let ia = vs.iter().position(|&v| v == a).unwrap();
            let ib = vs.iter().position(|&v| v == b).unwrap();
            [lay[f][ib][0] - lay[f][ia][0], lay[f][ib][1] - lay[f][ia][1]]
        };
        let (u, w) = (vec_in(f0), vec_in(f1));
        let angle = (u[0] * w[1] - u[1] * w[0]).atan2(u[0] * w[0] + u[1] * w[1]);
        let k = (angle / FRAC_PI_2).round() as i32;
        assert!(
            (angle - f64::from(k) * FRAC_PI_2).abs() < 1e-9,
            "{file} {e}: unfolded rotation {angle} is no multiple of pi/2"
        );
        assert_eq!(
            k.rem_euclid(4),
            i32::from(s.k[e]),
            "{file} {e}: unfolding gives {k}, the equations {}",
            s.k[e]
        );
        n += 1;
    }
    n
}

#[test]
fn cube_seam_rotations_match_the_unfolding() {
    assert!(check_against_unfolding("cube.obj") >= 7);
}

#[test]
fn double_torus_seam_rotations_match_the_unfolding() {
    assert!(check_against_unfolding("double_torus.obj") > 0);
}

#[test]
fn inconsistent_holonomies_are_reported() {
    let (m, p) = load("cube.obj");
    let g = Geometry::new(&m, &p).unwrap();
    let tc = tree_cotree(&m, g.edge_lengths());
    let corners: Vec<(VertexId, i32)> = m
        .vertices()
        .filter(|&v| g.vertex_curvatures()[v] > 1.0)
        .map(|v| (v, 1))
        .collect();
    // Seven corners of k = 1 and one of k = 2: the indices sum to 9, not 4 chi = 8.
    let mut bad = corners.clone();
    bad[0].1 = 2;
    let e = seam_rotations(&m, &tc, &[], &bad, &[]).unwrap_err();
    assert!(matches!(e, SeamError::Inconsistent { .. }), "{e}");
    assert!(matches!(
        seam_rotations(&m, &tc, &[], &corners, &[1]).unwrap_err(),
        SeamError::LoopCount { .. }
    ));
}

#[test]
fn annulus_with_boundary_matches_the_unfolding() {
    // Flat, two boundary loops: one seam path joins them, and its rotation comes
    // from the boundary loop's holonomy equation.
    assert!(check_against_unfolding("annulus.obj") > 0);
}

#[test]
fn rounded_cones_of_the_pipeline_give_consistent_rotations() {
    for file in [
        "torus.obj",
        "double_torus.obj",
        "icosphere.obj",
        "two_spheres.obj",
        "annulus.obj",
        "disk.obj",
    ] {
        let (m, mut p) = load(file);
        incflat_testkit::jitter(p.as_mut_slice(), 0.01);
        let f = cone_flatten::flatten(&m, &p, &cone_flatten::FlattenConfig::default()).unwrap();
        let ids: Vec<VertexId> = f.candidates.iter().map(|c| c.0).collect();
        let r = cone_round::round_candidates(&m, &p, &ids, &f.phi, &cone_round::RoundConfig::default()).unwrap();
        let g = Geometry::new(&m, &p).unwrap();
        let tc = tree_cotree(&m, g.edge_lengths());
        let gens = generator_loops(&m, &tc);
        let (loops, _) = cone_round::round_loops(&m, &p, &r.phi, &gens).unwrap();
        let loop_k: Vec<i32> = loops.iter().map(|l| l.k).collect();
        // seam_rotations verifies every vertex-ring and generator equation itself.
        let s = seam_rotations(&m, &tc, &gens, &r.cones, &loop_k).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(s.k.iter().all(|&k| k < 4));
        assert!(m.edges().all(|e| s.seams[e] || s.k[e] == 0), "{file}");
    }
}

#[test]
fn seam_chains_cover_every_seam_edge_once() {
    for file in ["cube.obj", "double_torus.obj", "annulus.obj", "torus.obj"] {
        let (m, p) = load(file);
        let g = Geometry::new(&m, &p).unwrap();
        let cones: Vec<VertexId> = m
            .vertices()
            .filter(|&v| !m.is_boundary_vertex(v) && g.vertex_curvatures()[v].abs() > 1e-6)
            .collect();
        let tc = tree_cotree(&m, g.edge_lengths());
        let seams = discrete_geometry::cut_graph(&m, &tc, &cones);
        let chains = discrete_geometry::seam_chains(&m, &seams, &cones);
        let mut count = vec![0; m.n_edges()];
        for c in &chains {
            assert_eq!(c.vertices.len(), c.edges.len() + 1, "{file}");
            for (i, &e) in c.edges.iter().enumerate() {
                count[e.index()] += 1;
                let [a, b] = m.edge_vertices(e);
                let (u, w) = (c.vertices[i], c.vertices[i + 1]);
                assert!((a, b) == (u, w) || (a, b) == (w, u), "{file}: chain is not a path");
            }
        }
        for e in m.edges() {
            assert_eq!(count[e.index()], usize::from(seams[e]), "{file} {e}");
        }
    }
}
