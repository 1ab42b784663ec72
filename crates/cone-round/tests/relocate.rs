//! Cone relocation (crates/cone-round/src/relocate.rs): exact energy changes
//! (the same moves as a search that re-solves for every move), and known
//! optimal cone positions.

#![allow(clippy::unwrap_used)] // a test: panics are failures

use std::f64::consts::FRAC_PI_2;

use cone_flatten::{flatten, FlattenConfig, SolverChoice};
use cone_round::relocate::{relocate_component, relocate_component_with, relocate_or_keep, Limits, Relocation};
use cone_round::{metric_for_cones, round_candidates, RoundConfig};
use discrete_geometry::Geometry;
use incflat_mesh::{ManifoldMesh, VertexData, VertexId};
use incflat_solver::EnergyForm;
use incflat_solver::{local_problems, LocalProblem};

fn mesh_of(t: &incflat_testkit::Mesh) -> (ManifoldMesh, VertexData<[f64; 3]>) {
    (
        ManifoldMesh::new(t.n_vertices(), &t.faces).unwrap(),
        VertexData::from_vec(t.positions.clone()),
    )
}

fn load_jittered(file: &str) -> (ManifoldMesh, VertexData<[f64; 3]>) {
    let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join(file)).unwrap();
    let c = mesh_io::clean(&read.raw, &mesh_io::CleanOptions::default()).unwrap();
    let mut p = VertexData::from_vec(c.positions);
    incflat_testkit::jitter(p.as_mut_slice(), 0.01);
    (c.mesh, p)
}

fn problem(m: &ManifoldMesh, p: &VertexData<[f64; 3]>) -> LocalProblem {
    let g = Geometry::new(m, p).unwrap();
    let mut ps = local_problems(
        m,
        g.cotan_weights().unwrap(),
        g.vertex_areas_barycentric(),
        g.vertex_curvatures(),
    )
    .unwrap();
    assert_eq!(ps.len(), 1);
    ps.remove(0)
}

fn rhs_of(p: &LocalProblem, k: &[i32]) -> Vec<f64> {
    (0..p.n())
        .map(|i| f64::from(k[i]) * FRAC_PI_2 - p.curvature[i])
        .collect()
}

fn energy(p: &LocalProblem, phi: &[f64]) -> f64 {
    phi.iter().zip(&p.areas).map(|(f, a)| a * f * f).sum()
}

/// Moves the cones of `k` (index 1 each) off the cube-like corners `corners`
/// by one edge, relocates them with `solver`, and checks they come back.
fn corners_come_back(p: &LocalProblem, corners: &[usize], closed: bool) -> Relocation {
    let mut k = displaced(p, corners);
    let mut rhs = rhs_of(p, &k);
    let r = relocate_on(p, closed, &mut rhs, &mut k, Limits::new(100));
    check_corners(p, corners, &k, &rhs, &r);
    r
}

/// The constraint set relocation runs on: every interior vertex, on a closed
/// component all but the last (its row is implied).
fn constraint_set(p: &LocalProblem, closed: bool) -> Vec<bool> {
    let mut c = p.interior.clone();
    if closed {
        c[p.n() - 1] = false;
    }
    c
}

fn form_of(p: &LocalProblem, closed: bool) -> EnergyForm {
    EnergyForm::new(&p.laplacian, &p.areas, &constraint_set(p, closed)).unwrap()
}

/// Relocation on the energy form of [`constraint_set`].
fn relocate_on(p: &LocalProblem, closed: bool, rhs: &mut [f64], k: &mut [i32], limits: Limits) -> Relocation {
    relocate_component_with(p, &mut form_of(p, closed), rhs, k, limits).unwrap()
}

/// Index-1 cones one edge off each of `corners`.
fn displaced(p: &LocalProblem, corners: &[usize]) -> Vec<i32> {
    let mut k = vec![0i32; p.n()];
    for &c in corners {
        // The first neighbour (adjacency order) that is interior and not next
        // to another corner.
        let b = p
            .neighbors(c)
            .iter()
            .copied()
            .find(|&b| p.interior[b] && p.neighbors(b).iter().all(|x| *x == c || !corners.contains(x)))
            .unwrap();
        k[b] = 1;
    }
    k
}

fn check_corners(p: &LocalProblem, corners: &[usize], k: &[i32], rhs: &[f64], r: &Relocation) {
    let mut got: Vec<usize> = (0..p.n()).filter(|&i| k[i] != 0).collect();
    got.sort_unstable();
    let mut want = corners.to_vec();
    want.sort_unstable();
    assert_eq!(got, want, "the cones return to the corners");
    assert!(k.iter().all(|&x| x == 0 || x == 1));
    assert!(
        r.energy_before > 1e-4,
        "displaced cones cost energy: {}",
        r.energy_before
    );
    // At the corners the cone curvatures equal the input's: phi = 0.
    assert!(r.energy_after < 1e-20, "energy after {}", r.energy_after);
    assert!(r.moves >= corners.len());
    assert!(
        r.prediction_error < 1e-8,
        "predicted changes off by {:e}",
        r.prediction_error
    );
    let rr = rhs_of(p, k);
    assert!(
        rr.iter().zip(rhs).all(|(a, b)| (a - b).abs() < 1e-12),
        "rhs follows the cones"
    );
}

#[test]
fn displaced_cube_cones_return_to_the_corners() {
    let (m, pos) = mesh_of(&incflat_testkit::subdivided_cube(4));
    let p = problem(&m, &pos);
    let corners: Vec<usize> = (0..p.n()).filter(|&i| p.curvature[i] > 1.0).collect();
    assert_eq!(corners.len(), 8);
    corners_come_back(&p, &corners, true);
}

/// The subdivided cube without its bottom side (z = 0): a disk whose four
/// top corners carry pi/2 each; the boundary is free (KKT path).
fn open_box() -> LocalProblem {
    let cube = incflat_testkit::subdivided_cube(4);
    let faces: Vec<[u32; 3]> = cube
        .faces
        .iter()
        .copied()
        .filter(|f| !f.iter().all(|&v| cube.positions[v as usize][2] == 0.0))
        .collect();
    let mut new_id = vec![u32::MAX; cube.n_vertices()];
    let mut positions = Vec::new();
    for f in &faces {
        for &v in f {
            if new_id[v as usize] == u32::MAX {
                new_id[v as usize] = positions.len() as u32;
                positions.push(cube.positions[v as usize]);
            }
        }
    }
    let faces: Vec<[u32; 3]> = faces.iter().map(|f| f.map(|v| new_id[v as usize])).collect();
    let m = ManifoldMesh::new(positions.len(), &faces).unwrap();
    let pos = VertexData::from_vec(positions);
    problem(&m, &pos)
}

#[test]
fn displaced_cones_of_an_open_box_return_to_its_top_corners() {
    let p = open_box();
    assert!(!p.interior.iter().all(|&b| b));
    let corners: Vec<usize> = (0..p.n()).filter(|&i| p.interior[i] && p.curvature[i] > 1.0).collect();
    assert_eq!(corners.len(), 4);
    corners_come_back(&p, &corners, false);
}

/// The reference search: the same sweeps, admissible targets and acceptance
/// rule, but every move's energy from a full accuracy-checked solve.
fn reference_relocation(p: &LocalProblem, closed: bool, k0: &[i32], max_sweeps: usize) -> (Vec<i32>, f64, usize) {
    let constrained = constraint_set(p, closed);
    let mut solver = p.solver(SolverChoice::Incremental).unwrap();
    let mut e_of = |rhs: &[f64]| energy(p, &solver.solve(&constrained, rhs).unwrap().phi);
    let mut k = k0.to_vec();
    let mut rhs = rhs_of(p, &k);
    let mut e = e_of(&rhs);
    let mut moves = 0;
    for _ in 0..max_sweeps {
        let mut moved = 0;
        for a in (0..p.n()).filter(|&i| k[i] != 0).collect::<Vec<_>>() {
            let q = f64::from(k[a]) * FRAC_PI_2;
            let mut best: Option<(usize, f64)> = None;
            for &b in p.neighbors(a) {
                if !(p.interior[b] && k[b] == 0 && p.neighbors(b).iter().all(|&x| x == a || k[x] == 0)) {
                    continue;
                }
                let mut r = rhs.clone();
                r[a] -= q;
                r[b] += q;
                let de = e_of(&r) - e;
                if de < best.map_or(-1e-9 * e, |x| x.1) {
                    best = Some((b, de));
                }
            }
            if let Some((b, _)) = best {
                rhs[a] -= q;
                rhs[b] += q;
                k[b] = k[a];
                k[a] = 0;
                e = e_of(&rhs);
                moved += 1;
            }
        }
        moves += moved;
        if moved == 0 {
            break;
        }
    }
    (k, e, moves)
}

/// The search on the energy form makes the moves of the reference search
/// (which re-solves for every candidate move), its tracked energy is that of
/// the final cones' metric, and the cones stay isolated with the same indices.
#[test]
fn moves_match_a_search_that_resolves_every_move() {
    let mut moving = 0;
    for file in ["double_torus.obj", "icosphere.obj", "torus.obj", "annulus.obj"] {
        let (m, pos) = load_jittered(file);
        let p = problem(&m, &pos);
        let closed = p.interior.iter().all(|&b| b);
        let k0 = greedy_k(&m, &pos, &p);
        let (mut k, mut rhs) = (k0.clone(), rhs_of(&p, &k0));
        let r = relocate_on(&p, closed, &mut rhs, &mut k, Limits::new(100));
        let (k_ref, e_ref, moves_ref) = reference_relocation(&p, closed, &k0, 100);
        moving += usize::from(r.moves > 0);
        assert_eq!(k, k_ref, "{file}: same cones as the reference search");
        assert_eq!(r.moves, moves_ref, "{file}");
        assert!(
            (r.energy_after - e_ref).abs() <= 1e-9 * r.energy_before,
            "{file}: {} vs reference {e_ref}",
            r.energy_after
        );
        assert!(r.energy_after <= r.energy_before, "{file}");
        assert!(
            r.prediction_error < 1e-8,
            "{file}: predicted changes off by {:e}",
            r.prediction_error
        );
        let mut kk: Vec<i32> = k.iter().copied().filter(|&k| k != 0).collect();
        let mut k0s: Vec<i32> = k0.iter().copied().filter(|&k| k != 0).collect();
        kk.sort_unstable();
        k0s.sort_unstable();
        assert_eq!(kk, k0s, "{file}");
        for i in (0..p.n()).filter(|&i| k[i] != 0) {
            assert!(
                p.neighbors(i).iter().all(|&j| k[j] == 0),
                "{file}: cones at {i} and a neighbour"
            );
        }
    }
    assert!(moving >= 2, "the greedy cones moved on {moving} fixtures only");
}

/// Through `round_candidates`: relocation never raises the energy, keeps the
/// index multiset, and its metric is the one `metric_for_cones` gives for the
/// final cones.
#[test]
fn rounding_with_relocation_lowers_the_energy_of_the_greedy_cones() {
    let mut lowered = 0;
    for file in [
        "double_torus.obj",
        "icosphere.obj",
        "annulus.obj",
        "two_spheres.obj",
        "torus.obj",
    ] {
        let (m, pos) = load_jittered(file);
        let f = flatten(&m, &pos, &FlattenConfig::default()).unwrap();
        let ids: Vec<VertexId> = f.candidates.iter().map(|c| c.0).collect();
        let greedy = round_candidates(
            &m,
            &pos,
            &ids,
            &f.phi,
            &RoundConfig {
                relocate: false,
                ..Default::default()
            },
        )
        .unwrap();
        let moved = round_candidates(&m, &pos, &ids, &f.phi, &RoundConfig::default()).unwrap();
        let mut ka: Vec<i32> = greedy.cones.iter().map(|c| c.1).collect();
        let mut kb: Vec<i32> = moved.cones.iter().map(|c| c.1).collect();
        ka.sort_unstable();
        kb.sort_unstable();
        assert_eq!(ka, kb, "{file}");
        assert_eq!(greedy.order, moved.order, "{file}: the greedy steps are the same");
        for (g, r) in greedy.components.iter().zip(&moved.components) {
            assert!(g.relocation.is_none());
            assert!(
                r.energy <= g.energy * (1.0 + 1e-12),
                "{file}: {} > {}",
                r.energy,
                g.energy
            );
            if r.energy < 0.99 * g.energy {
                lowered += 1;
            }
            assert!(r.relocation_notes.is_empty(), "{file}: {:?}", r.relocation_notes);
            assert_eq!(
                r.relocation.is_some(),
                r.n_cones > 0,
                "{file}: relocation runs where there are cones"
            );
            if let Some(rel) = r.relocation {
                assert!(
                    (rel.energy_before - g.energy).abs() <= 1e-9 * g.energy.max(1e-12),
                    "{file}"
                );
                assert!(
                    (rel.energy_after - r.energy).abs() <= 1e-9 * r.energy.max(1e-12),
                    "{file}"
                );
            }
        }
        let again = metric_for_cones(&m, &pos, &moved.cones, &RoundConfig::default()).unwrap();
        for v in m.vertices() {
            assert!((again.phi[v] - moved.phi[v]).abs() < 1e-8, "{file}: phi at {v}");
        }
    }
    assert!(
        lowered >= 2,
        "relocation lowered the energy by 1% on {lowered} fixtures only"
    );
}

/// The greedy cones of a fixture, as local `k` of its one component.
fn greedy_k(m: &ManifoldMesh, pos: &VertexData<[f64; 3]>, p: &LocalProblem) -> Vec<i32> {
    let f = flatten(m, pos, &FlattenConfig::default()).unwrap();
    let ids: Vec<VertexId> = f.candidates.iter().map(|c| c.0).collect();
    let cfg = RoundConfig {
        relocate: false,
        ..Default::default()
    };
    let greedy = round_candidates(m, pos, &ids, &f.phi, &cfg).unwrap();
    let mut k0 = vec![0i32; p.n()];
    for &(v, k) in &greedy.cones {
        k0[p.global.iter().position(|&g| g == v).unwrap()] = k;
    }
    k0
}

/// The column budget only trades memory for work: without any stored column
/// the moves and energies are those of the default limits, and columns are
/// recomputed.
#[test]
fn budgets_do_not_change_the_result() {
    let mut cases = Vec::new();
    for file in ["torus.obj", "icosphere.obj"] {
        let (m, pos) = load_jittered(file);
        let p = problem(&m, &pos);
        let k0 = greedy_k(&m, &pos, &p);
        cases.push((file, p, k0));
    }
    let p = open_box();
    let corners: Vec<usize> = (0..p.n()).filter(|&i| p.interior[i] && p.curvature[i] > 1.0).collect();
    let k0 = displaced(&p, &corners);
    cases.push(("open box", p, k0));
    for (file, p, k0) in &cases {
        let closed = p.interior.iter().all(|&b| b);
        let run = |limits: Limits| {
            let (mut k, mut rhs) = (k0.clone(), rhs_of(p, k0));
            let r = relocate_on(p, closed, &mut rhs, &mut k, limits);
            (k, r)
        };
        let (ka, a) = run(Limits::new(100));
        let (kb, b) = run(Limits {
            column_budget: 0,
            ..Limits::new(100)
        });
        assert!(
            a.moves > 0,
            "{file}: the start cones (greedy, or displaced on the open box) move"
        );
        assert_eq!(ka, kb, "{file}: same cones");
        assert_eq!((a.moves, a.sweeps), (b.moves, b.sweeps), "{file}");
        assert!(
            (a.energy_after - b.energy_after).abs() <= 1e-12 * a.energy_before,
            "{file}: {} vs {}",
            a.energy_after,
            b.energy_after
        );
        assert_eq!(a.recomputed, 0, "{file}: the default keeps every column on a fixture");
        assert!(b.recomputed > 0, "{file}: no column kept, so some are recomputed");
        assert_eq!(b.columns, a.columns + b.recomputed, "{file}");
    }
}

/// A failed search (here: a non-finite right-hand side, so a non-finite
/// energy) leaves the greedy cones and right-hand side as they were (bit for
/// bit) and returns the error; a search that does not fail is
/// `relocate_component`'s.
#[test]
fn a_failed_relocation_keeps_the_greedy_cones() {
    let (m, pos) = load_jittered("torus.obj");
    let p = problem(&m, &pos);
    let k0 = greedy_k(&m, &pos, &p);
    let rhs0 = rhs_of(&p, &k0);
    let mut form = form_of(&p, true);
    let mut bad = rhs0.clone();
    bad[3] = f64::NAN;
    let (mut k, mut rhs) = (k0.clone(), bad.clone());
    let (r, e) = relocate_or_keep(&p, &mut form, &mut rhs, &mut k, Limits::new(100));
    assert!(r.is_none());
    assert!(e.unwrap().to_string().contains("non-finite"));
    assert_eq!(k, k0);
    assert!(rhs.iter().zip(&bad).all(|(a, b)| a.to_bits() == b.to_bits()));
    let (mut k, mut rhs) = (k0.clone(), rhs0.clone());
    let (r, e) = relocate_or_keep(&p, &mut form, &mut rhs, &mut k, Limits::new(100));
    assert!(e.is_none());
    let (mut k2, mut rhs2) = (k0.clone(), rhs0.clone());
    let r2 = relocate_component(&p, &mut form, &mut rhs2, &mut k2, 100).unwrap();
    assert_eq!(r, Some(r2));
    assert_eq!(k, k2);
    assert!(r2.moves > 0);
}

/// Cones already where the energy is zero to round-off (the cube's corners:
/// the cone curvatures equal the input's) stay put, though the relative
/// acceptance threshold is at round-off too: every move's quadratic term
/// is positive and well above it.
#[test]
fn cones_at_zero_energy_stay_put() {
    for n in [2, 4, 6] {
        let (m, pos) = mesh_of(&incflat_testkit::subdivided_cube(n));
        let p = problem(&m, &pos);
        let mut k: Vec<i32> = (0..p.n()).map(|i| i32::from(p.curvature[i] > 1.0)).collect();
        assert_eq!(k.iter().sum::<i32>(), 8);
        let k0 = k.clone();
        let mut rhs = rhs_of(&p, &k);
        let r = relocate_component(&p, &mut form_of(&p, true), &mut rhs, &mut k, 100).unwrap();
        assert!(r.energy_before < 1e-20, "cube {n}: {}", r.energy_before);
        assert_eq!((r.moves, r.sweeps), (0, 1), "cube {n}");
        assert_eq!(k, k0);
    }
}
