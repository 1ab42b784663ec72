//! Invariants of flattening on the committed fixtures.

#![allow(clippy::unwrap_used)] // a test: panics are failures

use std::f64::consts::PI;

use cone_flatten::{flatten, FlattenConfig, Flattening, SolverChoice, FLAT_TOLERANCE};
use incflat_mesh::{ManifoldMesh, VertexData};

fn load(file: &str) -> (ManifoldMesh, VertexData<[f64; 3]>) {
    let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join(file)).unwrap();
    let c = mesh_io::clean(&read.raw, &mesh_io::CleanOptions::default()).unwrap();
    (c.mesh, VertexData::from_vec(c.positions))
}

/// The fixture with every coordinate moved by a deterministic pseudo-random
/// amount of at most 0.5% of the bounding box: the generated fixtures are
/// exactly symmetric, and exact ties in |curvature| are broken by vertex id and
/// by round-off, which differs between solvers and labelings.
fn load_jittered(file: &str) -> (ManifoldMesh, VertexData<[f64; 3]>) {
    let (m, mut p) = load(file);
    incflat_testkit::jitter(p.as_mut_slice(), 0.01);
    (m, p)
}

fn run(file: &str, cfg: &FlattenConfig) -> (ManifoldMesh, VertexData<[f64; 3]>, Flattening) {
    let (m, p) = load(file);
    let f = flatten(&m, &p, cfg).unwrap();
    (m, p, f)
}

/// Gauss-Bonnet per component, flat residuals, isolation of candidates.
fn check_invariants(m: &ManifoldMesh, f: &Flattening) {
    let topo = m.component_topology();
    let mut sum = vec![0.0; topo.len()];
    for v in m.vertices() {
        let c = m.vertex_component(v).0 as usize;
        let is_cand = f.candidates.iter().any(|&(w, _)| w == v);
        if m.is_boundary_vertex(v) || is_cand {
            sum[c] += f.curvature[v];
        } else {
            assert!(
                f.curvature[v].abs() < FLAT_TOLERANCE,
                "flattened {v} keeps {:e}",
                f.curvature[v]
            );
        }
    }
    for (c, t) in topo.iter().enumerate() {
        let want = 2.0 * PI * t.euler_characteristic as f64;
        assert!(
            (sum[c] - want).abs() < 1e-8,
            "component {c}: {} vs 2 pi chi = {want}",
            sum[c]
        );
    }
    for &(v, _) in &f.candidates {
        for h in m.outgoing(v) {
            let w = m.tip(h);
            assert!(
                !f.candidates.iter().any(|&(u, _)| u == w),
                "candidates {v} and {w} are adjacent"
            );
        }
    }
}

#[test]
fn subdivided_cube_gives_its_eight_corners() {
    let (m, p, f) = run("cube.obj", &FlattenConfig::default());
    check_invariants(&m, &f);
    assert_eq!(f.candidates.len(), 8);
    for &(v, k) in &f.candidates {
        assert!((k - PI / 2.0).abs() < 1e-9, "{v}: {k}");
        // The corners of the unit cube.
        assert!(
            p[v].iter().all(|&x| x.abs() < 1e-12 || (x - 1.0).abs() < 1e-12),
            "{v} at {:?}",
            p[v]
        );
    }
}

#[test]
fn torus_candidates_sum_to_zero() {
    let (m, _, f) = run("torus.obj", &FlattenConfig::default());
    check_invariants(&m, &f);
    let s: f64 = f.candidates.iter().map(|c| c.1).sum();
    assert!(s.abs() < 1e-8, "sum {s}");
}

#[test]
fn invariants_hold_on_every_clean_fixture() {
    for fx in incflat_testkit::clean_fixtures() {
        let (m, p) = load(fx.file);
        let f = flatten(&m, &p, &FlattenConfig::default()).unwrap();
        check_invariants(&m, &f);
        for c in &f.components {
            assert!(
                c.max_flat_residual < FLAT_TOLERANCE,
                "{}: {}",
                fx.file,
                c.max_flat_residual
            );
        }
    }
}

#[test]
fn naive_and_incremental_solvers_agree() {
    for file in [
        "icosphere.obj",
        "double_torus.obj",
        "disk.obj",
        "annulus.obj",
        "two_spheres.obj",
        "torus.obj",
    ] {
        let (m, p) = load_jittered(file);
        let a = flatten(
            &m,
            &p,
            &FlattenConfig {
                solver: SolverChoice::Incremental,
                ..Default::default()
            },
        )
        .unwrap();
        let b = flatten(
            &m,
            &p,
            &FlattenConfig {
                solver: SolverChoice::Naive,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(
            a.candidates.iter().map(|c| c.0).collect::<Vec<_>>(),
            b.candidates.iter().map(|c| c.0).collect::<Vec<_>>(),
            "{file}"
        );
        for (x, y) in a.candidates.iter().zip(&b.candidates) {
            assert!((x.1 - y.1).abs() < 1e-8, "{file}: {} vs {}", x.1, y.1);
        }
        for v in m.vertices() {
            assert!((a.phi[v] - b.phi[v]).abs() < 1e-8, "{file}: phi at {v}");
        }
        assert_eq!(a.history.len(), b.history.len(), "{file}");
        // The incremental run ends on the free vertices' right-hand sides
        // (these fixtures have few free vertices early on), the naive one never.
        let switched = |h: &[cone_flatten::StepRecord]| h.iter().any(|r| r.refactored.as_deref() == Some("FreeSet"));
        assert!(switched(&a.history), "{file}: the incremental run switches to FreeRhs");
        assert!(!switched(&b.history), "{file}");
    }
}

#[test]
fn relabeling_vertices_permutes_the_candidates() {
    for file in ["double_torus.obj", "cube.obj", "icosphere.obj"] {
        let (mesh, positions) = load_jittered(file);
        let faces0: Vec<[u32; 3]> = mesh.faces().iter().map(|f| f.map(|v| v.0)).collect();
        let n = positions.len();
        // A fixed permutation: new id = (7 i + 3) mod n, with 7 coprime to n.
        let mult = (7..).find(|k| gcd(*k, n) == 1).unwrap();
        let new_of = |i: usize| (mult * i + 3) % n;
        let mut pos = vec![[0.0; 3]; n];
        for (i, p) in positions.iter().enumerate() {
            pos[new_of(i)] = *p;
        }
        let faces: Vec<[u32; 3]> = faces0.iter().map(|f| f.map(|v| new_of(v as usize) as u32)).collect();
        let m2 = ManifoldMesh::new(n, &faces).unwrap();
        let f1 = flatten(&mesh, &positions, &FlattenConfig::default()).unwrap();
        let f2 = flatten(&m2, &VertexData::from_vec(pos), &FlattenConfig::default()).unwrap();
        let mut mapped: Vec<(usize, f64)> = f1.candidates.iter().map(|&(v, k)| (new_of(v.index()), k)).collect();
        mapped.sort_by_key(|c| c.0);
        let got: Vec<(usize, f64)> = f2.candidates.iter().map(|&(v, k)| (v.index(), k)).collect();
        assert_eq!(mapped.len(), got.len(), "{file}");
        for (a, b) in mapped.iter().zip(&got) {
            assert_eq!(a.0, b.0, "{file}");
            assert!((a.1 - b.1).abs() < 1e-9, "{file}: {} vs {}", a.1, b.1);
        }
    }
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

#[test]
fn max_candidates_is_respected() {
    let (m, _, f) = run(
        "icosphere.obj",
        &FlattenConfig {
            max_candidates: Some(4),
            ..Default::default()
        },
    );
    check_invariants(&m, &f);
    assert!(f.candidates.len() <= 4, "{}", f.candidates.len());
    assert_eq!(f.components[0].stop_reason, "max-candidates");
}

#[test]
fn same_input_same_result() {
    let (_, _, a) = run("double_torus.obj", &FlattenConfig::default());
    let (_, _, b) = run("double_torus.obj", &FlattenConfig::default());
    assert_eq!(a.candidates, b.candidates);
    assert_eq!(a.phi, b.phi);
}

#[test]
fn max_candidates_also_releases_frozen_candidates() {
    // The cube's corners saturate at pi/2 and are frozen; the limit must still hold.
    let (m, _, f) = run(
        "cube.obj",
        &FlattenConfig {
            max_candidates: Some(2),
            ..Default::default()
        },
    );
    check_invariants(&m, &f);
    assert!(f.candidates.len() <= 2, "{:?}", f.candidates);
    assert_eq!(f.components[0].stop_reason, "max-candidates");
}

#[test]
fn invalid_increments_are_rejected() {
    let (m, p) = load("cube.obj");
    for increment in [0.0, -0.1, f64::NAN] {
        let e = flatten(
            &m,
            &p,
            &FlattenConfig {
                increment,
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(matches!(e, cone_flatten::FlattenError::Config(_)), "{e}");
    }
}
