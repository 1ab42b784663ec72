//! Greedy rounding and loop holonomies on the committed fixtures.

#![allow(clippy::unwrap_used)] // a test: panics are failures

use std::f64::consts::FRAC_PI_2;

use cone_flatten::{flatten, FlattenConfig, SolverChoice};
use cone_round::{metric_for_cones, round_candidates, round_loops, RoundConfig, RoundError, RoundedCones};
use discrete_geometry::{generator_loops, tree_cotree, Geometry};
use incflat_mesh::{ManifoldMesh, VertexData, VertexId};

fn load(file: &str) -> (ManifoldMesh, VertexData<[f64; 3]>) {
    let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join(file)).unwrap();
    let c = mesh_io::clean(&read.raw, &mesh_io::CleanOptions::default()).unwrap();
    (c.mesh, VertexData::from_vec(c.positions))
}

/// The fixture with coordinates moved by a deterministic pseudo-random amount
/// (at most 0.5% of the bounding box), to break the exact symmetric ties of the
/// generated fixtures, which round-off resolves differently in different solvers.
fn load_jittered(file: &str) -> (ManifoldMesh, VertexData<[f64; 3]>) {
    let (m, mut p) = load(file);
    incflat_testkit::jitter(p.as_mut_slice(), 0.01);
    (m, p)
}

fn flatten_and_round(m: &ManifoldMesh, p: &VertexData<[f64; 3]>, solver: SolverChoice) -> RoundedCones {
    let f = flatten(
        m,
        p,
        &FlattenConfig {
            solver,
            ..Default::default()
        },
    )
    .unwrap();
    let ids: Vec<VertexId> = f.candidates.iter().map(|c| c.0).collect();
    round_candidates(
        m,
        p,
        &ids,
        &f.phi,
        &RoundConfig {
            solver,
            ..Default::default()
        },
    )
    .unwrap()
}

#[test]
fn subdivided_cube_gives_eight_cones_of_index_one() {
    let (m, p) = load("cube.obj");
    let r = flatten_and_round(&m, &p, SolverChoice::Incremental);
    assert_eq!(r.cones.len(), 8);
    assert!(r.cones.iter().all(|c| c.1 == 1), "{:?}", r.cones);
    assert_eq!(r.components[0].sum_k, 8);
}

#[test]
fn closed_fixtures_sum_to_four_chi_and_loops_round() {
    for file in [
        "icosphere.obj",
        "torus.obj",
        "double_torus.obj",
        "cube.obj",
        "two_spheres.obj",
    ] {
        let (m, p) = load(file);
        let r = flatten_and_round(&m, &p, SolverChoice::Incremental);
        let topo = m.component_topology();
        for (c, comp) in r.components.iter().enumerate() {
            assert_eq!(comp.sum_k, 4 * topo[c].euler_characteristic, "{file} component {c}");
        }
        if file == "torus.obj" {
            assert_eq!(r.components[0].sum_k, 0);
        }
        let g = Geometry::new(&m, &p).unwrap();
        let tc = tree_cotree(&m, g.edge_lengths());
        let gens = generator_loops(&m, &tc);
        let (loops, _) = round_loops(&m, &p, &r.phi, &gens).unwrap();
        assert_eq!(loops.len(), gens.len(), "{file}");
        for l in &loops {
            assert!(
                (l.angle - f64::from(l.k) * FRAC_PI_2).abs() <= FRAC_PI_2 / 2.0 + 1e-12,
                "{file}: {l:?}"
            );
        }
    }
}

#[test]
fn incremental_rounding_matches_from_scratch_solves() {
    for file in ["double_torus.obj", "torus.obj", "annulus.obj", "icosphere.obj"] {
        let (m, p) = load_jittered(file);
        let a = flatten_and_round(&m, &p, SolverChoice::Incremental);
        let b = flatten_and_round(&m, &p, SolverChoice::Naive);
        assert_eq!(a.cones, b.cones, "{file}");
        assert_eq!(a.order.len(), b.order.len(), "{file}");
        for (x, y) in a.order.iter().zip(&b.order) {
            assert_eq!((x.vertex, x.k), (y.vertex, y.k), "{file}");
            assert!((x.curvature - y.curvature).abs() < 1e-8, "{file}");
            assert!((x.energy - y.energy).abs() < 1e-8 * x.energy.abs().max(1.0), "{file}");
        }
        for v in m.vertices() {
            assert!((a.phi[v] - b.phi[v]).abs() < 1e-8, "{file}: phi at {v}");
        }
    }
}

#[test]
fn the_metric_of_given_cones_has_those_cones() {
    let (m, p) = load("cube.obj");
    let g = Geometry::new(&m, &p).unwrap();
    let corners: Vec<(VertexId, i32)> = m
        .vertices()
        .filter(|&v| g.vertex_curvatures()[v] > 1.0)
        .map(|v| (v, 1))
        .collect();
    assert_eq!(corners.len(), 8);
    let r = metric_for_cones(&m, &p, &corners, &RoundConfig::default()).unwrap();
    assert!(
        r.phi.iter().all(|x| x.abs() < 1e-9),
        "the cube's own metric already has these cones"
    );
    let mut twice = corners.clone();
    twice.push(corners[0]);
    let e = metric_for_cones(&m, &p, &twice, &RoundConfig::default()).unwrap_err();
    assert!(matches!(e, RoundError::BadCandidate { .. }), "{e}");
    let e = metric_for_cones(&m, &p, &corners[..7], &RoundConfig::default()).unwrap_err();
    assert!(matches!(e, RoundError::GaussBonnet { sum_k: 7, .. }), "{e}");
}

#[test]
fn a_tetrahedron_gets_four_cones_of_index_two() {
    // Its four vertices are pairwise adjacent, so flattening leaves one candidate
    // with all 4 pi of curvature (k = 8, no positive cone angle); the split
    // moves units to the non-cone neighbours, then evens the indices out.
    let (m, p) = load("tetrahedron.obj");
    let f = flatten(&m, &p, &FlattenConfig::default()).unwrap();
    assert_eq!(f.candidates.len(), 1);
    let ids: Vec<VertexId> = f.candidates.iter().map(|c| c.0).collect();
    let r = round_candidates(&m, &p, &ids, &f.phi, &RoundConfig::default()).unwrap();
    assert_eq!(r.cones.len(), 4);
    assert!(r.cones.iter().all(|c| c.1 == 2), "{:?}", r.cones);
    assert_eq!(r.components[0].sum_k, 8);
}

/// The boundary of a plate with `g` square holes (a polycube surface, one
/// cell thick): its corners carry exactly `+-pi/2`, and the flattening's
/// isolation rule moves half of them by one edge, where saturation freezes
/// them at `+-pi/2`. Rounding those candidates one at a time frees the others
/// from the values the flattening's metric holds them at; the greedy then
/// drifts (genus 20: 175 cones, energy 8.1e3 instead of 168 and 9.0, and a last
/// candidate beyond `max_index` split onto 7 more). Rounded together they
/// keep the flattening's metric: one cone per candidate, same energy.
#[test]
fn candidates_frozen_at_a_multiple_keep_the_flattening_metric() {
    for g in [12u32, 20] {
        let plate = incflat_testkit::plate_with_holes(g, 2);
        let m = ManifoldMesh::new(plate.positions.len(), &plate.faces).unwrap();
        let p = VertexData::from_vec(plate.positions.clone());
        let f = flatten(&m, &p, &FlattenConfig::default()).unwrap();
        let ids: Vec<VertexId> = f.candidates.iter().map(|c| c.0).collect();
        assert_eq!(
            ids.len() as u32,
            8 * g + 8,
            "genus {g}: one candidate per polycube corner"
        );
        assert!(
            f.candidates.iter().all(|c| (c.1.abs() - FRAC_PI_2).abs() < 1e-9),
            "genus {g}: every candidate frozen at +-pi/2"
        );
        let e_flat = f.components[0].energy;
        let no_relocation = RoundConfig {
            relocate: false,
            ..Default::default()
        };
        let r = round_candidates(&m, &p, &ids, &f.phi, &no_relocation).unwrap();
        assert_eq!(r.cones.len(), ids.len(), "genus {g}: {} cones", r.cones.len());
        assert_eq!(r.components[0].sum_k, 4 * (2 - 2 * i64::from(g)));
        let k_of: std::collections::BTreeMap<VertexId, i32> = r.cones.iter().copied().collect();
        for c in &f.candidates {
            assert_eq!(
                k_of.get(&c.0),
                Some(&((c.1 / FRAC_PI_2).round() as i32)),
                "genus {g}: candidate {}",
                c.0
            );
        }
        let e = r.components[0].energy;
        assert!(
            (e - e_flat).abs() <= 1e-9 * e_flat,
            "genus {g}: energy {e} vs the flattening's {e_flat}"
        );
        assert_eq!(
            r.components[0].rounding_notes.len(),
            1,
            "genus {g}: {:?}",
            r.components[0].rounding_notes
        );
    }
}
