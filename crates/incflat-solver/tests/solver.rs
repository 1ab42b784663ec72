//! Tests of the constrained solver: incremental vs naive over growing
//! constraint sequences, a dense reference, refactorization fallbacks, the
//! flattening use and input validation. Run in release (`cargo test --release`).

use discrete_geometry::{cotan_laplacian, Geometry};
use faer::linalg::solvers::Solve;
use faer::sparse::SparseColMat;
use faer::Mat;
use incflat_mesh::{ManifoldMesh, VertexData, VertexId};
use incflat_solver::{ConstrainedSolver, RefactorReason, SolveError, SolverKind, SolverOptions};
use incflat_testkit::Mesh;

struct Setup {
    lap: SparseColMat<usize, f64>,
    areas: Vec<f64>,
    interior: Vec<bool>,
    curvature: Vec<f64>,
}

fn setup(m: &Mesh) -> Setup {
    let mesh = ManifoldMesh::new(m.n_vertices(), &m.faces).expect("manifold");
    let pos = VertexData::from_vec(m.positions.clone());
    let geom = Geometry::new(&mesh, &pos).expect("geometry");
    let w = geom.cotan_weights().expect("weights");
    let lap = cotan_laplacian(&mesh, w);
    let areas = geom.vertex_areas_barycentric().as_slice().to_vec();
    let interior = (0..m.n_vertices())
        .map(|i| !mesh.is_boundary_vertex(VertexId(i as u32)))
        .collect();
    let curvature = geom.vertex_curvatures().as_slice().to_vec();
    Setup {
        lap,
        areas,
        interior,
        curvature,
    }
}

/// Tiny deterministic LCG.
struct Lcg(u64);

impl Lcg {
    fn next_u64(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 11
    }
    fn uniform(&mut self) -> f64 {
        (self.next_u64() as f64) / ((1u64 << 53) as f64)
    }
    fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = (self.next_u64() % (i as u64 + 1)) as usize;
            v.swap(i, j);
        }
    }
}

/// A strongly graded disk: radii r -> r^3 (tiny triangles at the center).
fn graded_disk() -> Mesh {
    let mut m = incflat_testkit::disk(12, 24);
    for p in &mut m.positions {
        let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
        if r > 0.0 {
            let s = r * r;
            p[0] *= s;
            p[1] *= s;
        }
    }
    m
}

fn meshes() -> Vec<(&'static str, Mesh)> {
    vec![
        ("icosphere3", incflat_testkit::icosphere(3)),
        ("torus", incflat_testkit::torus(24, 12, 2.0, 0.6)),
        ("double_torus", incflat_testkit::double_torus(2)),
        ("disk", incflat_testkit::disk(10, 20)),
        ("graded_disk", graded_disk()),
    ]
}

/// Growing sequence of constraint sets: big steps first, then single vertices.
/// Leaves at least 3 constrainable vertices free.
fn growth(interior: &[bool], rng: &mut Lcg, singles: usize) -> Vec<Vec<bool>> {
    let mut order: Vec<usize> = (0..interior.len()).filter(|&i| interior[i]).collect();
    rng.shuffle(&mut order);
    let total = order.len().saturating_sub(3);
    let mut cuts = Vec::new();
    let mut k = 0usize;
    let mut frac = 0.4;
    while k + singles < total && frac > 0.01 {
        k = (k + ((total - singles) as f64 * frac) as usize).min(total - singles);
        cuts.push(k);
        frac *= 0.5;
    }
    while k < total && cuts.len() < 200 {
        k += 1;
        cuts.push(k);
        if cuts.len() > 8 + singles {
            break;
        }
    }
    cuts.dedup();
    cuts.iter()
        .map(|&k| {
            let mut c = vec![false; interior.len()];
            for &v in &order[..k] {
                c[v] = true;
            }
            c
        })
        .collect()
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

fn constraint_residual(s: &Setup, c: &[bool], d: &[f64], phi: &[f64]) -> f64 {
    let lap = s.lap.as_ref();
    let mut lphi = vec![0.0; phi.len()];
    for j in 0..phi.len() {
        for (i, &v) in lap.row_idx_of_col(j).zip(lap.val_of_col(j)) {
            lphi[i] += v * phi[j];
        }
    }
    (0..phi.len())
        .filter(|&i| c[i])
        .map(|i| (lphi[i] - d[i]).abs())
        .fold(0.0, f64::max)
}

fn opts(kind: SolverKind) -> SolverOptions {
    SolverOptions {
        kind,
        ..Default::default()
    }
}

fn check_sequence(name: &str, s: &Setup, seq: &[Vec<bool>], d: &[f64], inc_opts: SolverOptions) -> usize {
    let mut naive = ConstrainedSolver::new(&s.lap, &s.areas, &s.interior, opts(SolverKind::Naive)).expect("naive");
    let mut inc = ConstrainedSolver::new(&s.lap, &s.areas, &s.interior, inc_opts).expect("incremental");
    let scale = max_abs(d).max(1.0);
    let mut refactors = 0;
    for (step, c) in seq.iter().enumerate() {
        let a = naive.solve(c, d).expect("naive solve");
        let b = inc.solve(c, d).expect("incremental solve");
        if b.stats.refactored.is_some() {
            refactors += 1;
        }
        let phi_scale = max_abs(&a.phi).max(1.0);
        let diff = max_diff(&a.phi, &b.phi);
        assert!(
            diff <= 1e-10 * phi_scale,
            "{name} step {step}: |phi_naive - phi_inc| = {diff:e} (scale {phi_scale:e}), stats {:?}",
            b.stats
        );
        for sol in [&a, &b] {
            assert!(
                sol.residual <= 1e-12 * scale,
                "{name} step {step}: residual {:e}",
                sol.residual
            );
            let r = constraint_residual(s, c, d, &sol.phi);
            assert!(r <= 1e-12 * scale, "{name} step {step}: recomputed residual {r:e}");
            assert!(sol.phi.iter().all(|x| x.is_finite()));
        }
    }
    refactors
}

#[test]
fn incremental_matches_naive_on_growing_sequences() {
    for (name, m) in meshes() {
        let s = setup(&m);
        let mut rng = Lcg(0x1234_5678 ^ m.n_vertices() as u64);
        let seq = growth(&s.interior, &mut rng, 12);
        let d: Vec<f64> = (0..s.areas.len()).map(|_| rng.uniform() - 0.5).collect();
        let refactors = check_sequence(name, &s, &seq, &d, opts(SolverKind::Incremental));
        assert!(refactors < seq.len(), "{name}: the border was never used");
    }
}

#[test]
fn border_cap_and_cost_model_refactor_and_stay_correct() {
    let m = incflat_testkit::torus(30, 14, 2.0, 0.5);
    let s = setup(&m);
    let mut rng = Lcg(99);
    let seq = growth(&s.interior, &mut rng, 20);
    let d: Vec<f64> = (0..s.areas.len()).map(|_| 3.0 * (rng.uniform() - 0.5)).collect();
    // Cap of 4: many BorderCap refactorizations.
    let capped = SolverOptions {
        max_bordered: 4,
        ..opts(SolverKind::Incremental)
    };
    let r = check_sequence("torus/cap4", &s, &seq, &d, capped);
    assert!(r >= 4, "expected several refactorizations, got {r}");
    // Never refactor by cost: only the border.
    let lazy = SolverOptions {
        max_bordered: usize::MAX,
        refactor_ratio: f64::INFINITY,
        ..opts(SolverKind::Incremental)
    };
    let r = check_sequence("torus/lazy", &s, &seq, &d, lazy);
    assert_eq!(r, 1, "only the initial factorization");
    // Always refactor.
    let eager = SolverOptions {
        max_bordered: 0,
        ..opts(SolverKind::Incremental)
    };
    let r = check_sequence("torus/eager", &s, &seq, &d, eager);
    assert_eq!(r, seq.len());
}

#[test]
fn non_superset_and_changed_rhs() {
    let m = incflat_testkit::icosphere(3);
    let s = setup(&m);
    let n = s.areas.len();
    let mut rng = Lcg(7);
    let seq = growth(&s.interior, &mut rng, 5);
    let mut d: Vec<f64> = (0..n).map(|_| rng.uniform() - 0.5).collect();
    let mut naive = ConstrainedSolver::new(&s.lap, &s.areas, &s.interior, opts(SolverKind::Naive)).expect("naive");
    let mut inc = ConstrainedSolver::new(&s.lap, &s.areas, &s.interior, opts(SolverKind::Incremental)).expect("inc");
    let compare = |a: &incflat_solver::Solution, b: &incflat_solver::Solution| {
        let diff = max_diff(&a.phi, &b.phi);
        assert!(diff <= 1e-10 * max_abs(&a.phi).max(1.0), "diff {diff:e}");
    };
    for c in &seq[..seq.len() - 2] {
        let a = naive.solve(c, &d).expect("naive");
        let b = inc.solve(c, &d).expect("inc");
        compare(&a, &b);
    }
    // Drop a vertex: not a superset.
    let mut c = seq[seq.len() - 2].clone();
    let v = (0..n).find(|&i| c[i]).expect("constrained vertex");
    c[v] = false;
    let a = naive.solve(&c, &d).expect("naive");
    let b = inc.solve(&c, &d).expect("inc");
    assert_eq!(b.stats.refactored, Some(RefactorReason::NotSuperset));
    compare(&a, &b);
    // Grow by one vertex (border), then change d of that border vertex and of a base vertex.
    let w = (0..n).find(|&i| s.interior[i] && !c[i] && i != v).expect("free vertex");
    c[w] = true;
    let a = naive.solve(&c, &d).expect("naive");
    let b = inc.solve(&c, &d).expect("inc");
    assert_eq!(b.stats.refactored, None);
    assert_eq!(b.stats.bordered, 1);
    compare(&a, &b);
    d[w] += 0.25;
    let a = naive.solve(&c, &d).expect("naive");
    let b = inc.solve(&c, &d).expect("inc");
    assert_eq!(b.stats.refactored, None);
    assert!(!b.stats.rhs_resolve);
    compare(&a, &b);
    let u = (0..n).find(|&i| c[i] && i != w).expect("base vertex");
    d[u] -= 0.5;
    let a = naive.solve(&c, &d).expect("naive");
    let b = inc.solve(&c, &d).expect("inc");
    assert_eq!(b.stats.refactored, None);
    assert!(b.stats.rhs_resolve);
    compare(&a, &b);
    // Same call again: nothing to do, same answer bit for bit.
    let b2 = inc.solve(&c, &d).expect("inc");
    assert_eq!(b.phi, b2.phi);
    // Rounding-like: new constraints one at a time, each with its own d.
    for _ in 0..5 {
        let w = (0..n).find(|&i| s.interior[i] && !c[i]).expect("free vertex");
        c[w] = true;
        d[w] = 1.5 * (rng.uniform() - 0.5);
        let a = naive.solve(&c, &d).expect("naive");
        let b = inc.solve(&c, &d).expect("inc");
        assert_eq!(b.stats.refactored, None);
        compare(&a, &b);
    }
}

#[test]
fn matches_dense_reference_on_tiny_mesh() {
    for m in [incflat_testkit::icosphere(1), incflat_testkit::disk(3, 8)] {
        let s = setup(&m);
        let n = s.areas.len();
        let mut rng = Lcg(3);
        let cand: Vec<usize> = (0..n).filter(|&i| s.interior[i]).collect();
        let mut c = vec![false; n];
        for &i in cand.iter().take(cand.len() * 2 / 3) {
            c[i] = true;
        }
        let d: Vec<f64> = (0..n).map(|_| rng.uniform() - 0.5).collect();
        // Dense: phi = D^-1 L_C^T (L_C D^-1 L_C^T)^-1 d.
        let rows: Vec<usize> = (0..n).filter(|&i| c[i]).collect();
        let dense = s.lap.to_dense();
        let lc = Mat::<f64>::from_fn(rows.len(), n, |r, j| dense[(rows[r], j)]);
        let b = Mat::<f64>::from_fn(rows.len(), rows.len(), |r, q| {
            (0..n).map(|j| lc[(r, j)] * lc[(q, j)] / s.areas[j]).sum()
        });
        let rhs = Mat::<f64>::from_fn(rows.len(), 1, |r, _| d[rows[r]]);
        let y = b.partial_piv_lu().solve(&rhs);
        let phi_ref: Vec<f64> = (0..n)
            .map(|j| (0..rows.len()).map(|r| lc[(r, j)] * y[(r, 0)]).sum::<f64>() / s.areas[j])
            .collect();
        for kind in [SolverKind::Naive, SolverKind::Incremental] {
            let mut solver = ConstrainedSolver::new(&s.lap, &s.areas, &s.interior, opts(kind)).expect("solver");
            let sol = solver.solve(&c, &d).expect("solve");
            let diff = max_diff(&sol.phi, &phi_ref);
            assert!(diff <= 1e-9 * max_abs(&phi_ref).max(1.0), "{kind:?}: diff {diff:e}");
            // The multipliers: D phi + L_C^T lam = 0.
            for j in 0..n {
                let acc: f64 = (0..n).map(|i| dense[(i, j)] * sol.lambda[i]).sum();
                assert!((s.areas[j] * sol.phi[j] + acc).abs() <= 1e-10 * max_abs(&s.areas));
            }
        }
    }
}

#[test]
fn flattening_use_zeroes_curvature_on_constrained_vertices() {
    for (name, m) in meshes() {
        let s = setup(&m);
        let n = s.areas.len();
        // Constrain in order of increasing |K|, leaving the 4 largest free.
        let mut order: Vec<usize> = (0..n).filter(|&i| s.interior[i]).collect();
        order.sort_by(|&a, &b| s.curvature[a].abs().total_cmp(&s.curvature[b].abs()).then(a.cmp(&b)));
        let keep = order.len().saturating_sub(4);
        let d: Vec<f64> = s.curvature.iter().map(|k| -k).collect();
        let mut solver =
            ConstrainedSolver::new(&s.lap, &s.areas, &s.interior, opts(SolverKind::Incremental)).expect("solver");
        let mut c = vec![false; n];
        let mut k = 0usize;
        for step in [keep / 2, keep / 4, keep / 8, 10, 1, 1, 1, usize::MAX] {
            let next = k.saturating_add(step).min(keep);
            for &v in &order[k..next] {
                c[v] = true;
            }
            k = next;
            let sol = solver.solve(&c, &d).expect("solve");
            let r = constraint_residual(&s, &c, &d, &sol.phi);
            let scale = max_abs(&d).max(1.0);
            assert!(r <= 1e-12 * scale, "{name}: |L phi + K| = {r:e} on C");
        }
    }
}

#[test]
fn deterministic() {
    let m = incflat_testkit::double_torus(2);
    let s = setup(&m);
    let mut rng = Lcg(11);
    let seq = growth(&s.interior, &mut rng, 6);
    let d: Vec<f64> = (0..s.areas.len()).map(|_| rng.uniform() - 0.5).collect();
    let run = || {
        let mut solver =
            ConstrainedSolver::new(&s.lap, &s.areas, &s.interior, opts(SolverKind::Incremental)).expect("solver");
        seq.iter()
            .map(|c| solver.solve(c, &d).expect("solve").phi)
            .collect::<Vec<_>>()
    };
    let a = run();
    let b = run();
    for (x, y) in a.iter().zip(&b) {
        assert!(x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()));
    }
}

#[test]
fn empty_constraint_set_gives_zero() {
    let s = setup(&incflat_testkit::icosphere(2));
    let n = s.areas.len();
    for kind in [SolverKind::Naive, SolverKind::Incremental] {
        let mut solver = ConstrainedSolver::new(&s.lap, &s.areas, &s.interior, opts(kind)).expect("solver");
        let sol = solver.solve(&vec![false; n], &vec![1.0; n]).expect("solve");
        assert!(sol.phi.iter().all(|&x| x == 0.0));
        assert_eq!(sol.residual, 0.0);
    }
}

#[test]
fn input_errors() {
    let s = setup(&incflat_testkit::disk(4, 10));
    let n = s.areas.len();
    let mut solver =
        ConstrainedSolver::new(&s.lap, &s.areas, &s.interior, opts(SolverKind::Incremental)).expect("solver");
    let boundary = (0..n).find(|&i| !s.interior[i]).expect("boundary vertex");
    let mut c = vec![false; n];
    c[boundary] = true;
    assert!(matches!(
        solver.solve(&c, &vec![0.0; n]),
        Err(SolveError::NotConstrainable { .. })
    ));
    assert!(matches!(
        solver.solve(&c[..n - 1], &vec![0.0; n]),
        Err(SolveError::Dimension { .. })
    ));
    let mut c = vec![false; n];
    c[0] = true;
    let mut d = vec![0.0; n];
    d[0] = f64::NAN;
    assert!(matches!(solver.solve(&c, &d), Err(SolveError::NonFiniteInput(_))));
    let mut bad = s.areas.clone();
    bad[1] = 0.0;
    assert!(matches!(
        ConstrainedSolver::new(&s.lap, &bad, &s.interior, SolverOptions::default()),
        Err(SolveError::BadArea { .. })
    ));
    // A closed mesh with every vertex constrained.
    let t = setup(&incflat_testkit::icosphere(1));
    let nt = t.areas.len();
    let mut solver = ConstrainedSolver::new(&t.lap, &t.areas, &t.interior, SolverOptions::default()).expect("solver");
    assert!(matches!(
        solver.solve(&vec![true; nt], &vec![0.0; nt]),
        Err(SolveError::AllConstrained)
    ));
}

/// The energy form reproduces the accurate solver: `E(d)` of a dense
/// right-hand side, the exact change of a two-vertex move computed from
/// columns, the columns' linearity (`image(e_v) = column(v)`), the parallel
/// batch equal to single columns bit for bit, and `phi` from an image.
#[test]
fn energy_form_matches_constrained_solver() {
    use incflat_solver::EnergyForm;
    for (name, m) in meshes() {
        let s = setup(&m);
        let n = s.areas.len();
        let closed = s.interior.iter().all(|&b| b);
        // Every interior vertex constrained; a closed mesh leaves its last vertex free.
        let mut c = s.interior.clone();
        if closed {
            c[n - 1] = false;
        }
        let mut rng = Lcg(7);
        let d: Vec<f64> = (0..n).map(|_| rng.uniform() - 0.5).collect();
        let mut solver = ConstrainedSolver::new(&s.lap, &s.areas, &s.interior, opts(SolverKind::Incremental)).unwrap();
        let energy_of = |phi: &[f64]| phi.iter().zip(&s.areas).map(|(p, a)| a * p * p).sum::<f64>();
        let mut form = EnergyForm::new(&s.lap, &s.areas, &c).unwrap();
        // A closed mesh's right-hand side must sum to zero (Gauss-Bonnet): put the rest on the free row.
        let mut d = d;
        if closed {
            let sum: f64 = d[..n - 1].iter().sum();
            d[n - 1] = -sum;
        }
        let e_ref = energy_of(&solver.solve(&c, &d).unwrap().phi);
        let y = form.image(&d);
        let e = form.energy(&y);
        // Unrefined, the form loses accuracy with the conditioning: 1e-13 on
        // the regular meshes, 1.6e-8 on the r^3-graded disk.
        let tol = if name == "graded_disk" { 1e-6 } else { 1e-9 };
        assert!((e - e_ref).abs() <= tol * e_ref, "{name}: E {e} vs solver {e_ref}");
        let phi = form.phi(&y);
        let phi_ref = solver.solve(&c, &d).unwrap().phi;
        assert!(
            max_diff(&phi, &phi_ref) <= tol * max_abs(&phi_ref),
            "{name}: phi from the image"
        );
        // The refined solve on the form's own factorization is the accurate solver's.
        let refined = form.solve(&d).unwrap();
        assert!(
            refined.residual <= 1e-10 * max_abs(&d).max(1.0),
            "{name}: residual {:e}",
            refined.residual
        );
        assert!(
            max_diff(&refined.phi, &phi_ref) <= 1e-9 * max_abs(&phi_ref),
            "{name}: refined phi"
        );
        // A move of q from a to b (two constrained vertices, or onto the free one).
        let interior: Vec<usize> = (0..n).filter(|&i| c[i]).collect();
        let (a, b) = (interior[interior.len() / 3], interior[2 * interior.len() / 3]);
        for (a, b) in [(a, b), (a, if closed { n - 1 } else { b })] {
            let q = 0.7;
            let (ya, yb) = (form.column(a), form.column(b));
            let predicted = e
                + 2.0 * q * (form.dot(&yb, &y) - form.dot(&ya, &y))
                + q * q * (form.norm2(&ya) + form.norm2(&yb) - 2.0 * form.cross(&ya, &yb));
            let mut d2 = d.clone();
            d2[a] -= q;
            d2[b] += q;
            if closed {
                let sum: f64 = d2[..n - 1].iter().sum();
                d2[n - 1] = -sum;
            }
            let e2 = energy_of(&solver.solve(&c, &d2).unwrap().phi);
            assert!(
                (predicted - e2).abs() <= tol * e2.max(e),
                "{name}: move {a}->{b}: {predicted} vs {e2}"
            );
            let mut y2 = y.clone();
            form.add(&mut y2, q, &yb);
            form.add(&mut y2, -q, &ya);
            assert!(
                (form.energy(&y2) - e2).abs() <= tol * e2.max(e),
                "{name}: updated image"
            );
        }
        // Columns are images of unit right-hand sides, and a batch is the single ones bit for bit.
        let vs: Vec<usize> = interior.iter().copied().step_by(interior.len() / 9 + 1).collect();
        let batch = form.columns(&vs);
        for (&v, col) in vs.iter().zip(&batch) {
            let single = form.column(v);
            assert_eq!(
                form.norm2(col).to_bits(),
                form.norm2(&single).to_bits(),
                "{name}: batch column {v}"
            );
            let mut e_v = vec![0.0; n];
            e_v[v] = 1.0;
            let dense = form.image(&e_v);
            assert!(
                (form.energy(&dense) - form.norm2(col)).abs() <= 1e-12 * form.norm2(col),
                "{name}: column {v}"
            );
        }
    }
}

/// The free-right-hand-side problem is the constrained minimizer: with a
/// random free set (adjacent free vertices included), after fixing some of
/// them and changing fixed right-hand sides, its energy, its free
/// right-hand sides `(L phi)_j` and its refined solve match the accurate
/// solver's with the free vertices unconstrained.
#[test]
fn free_rhs_matches_the_constrained_solver() {
    use incflat_solver::FreeRhs;
    for (name, m) in meshes() {
        let s = setup(&m);
        let n = s.areas.len();
        let closed = s.interior.iter().all(|&b| b);
        let mut rng = Lcg(11);
        let free: Vec<bool> = (0..n).map(|i| s.interior[i] && rng.uniform() < 0.15).collect();
        let mut d: Vec<f64> = (0..n).map(|_| rng.uniform() - 0.5).collect();
        let pinned = if closed { (0..n).rev().find(|&i| !free[i]) } else { None };
        let mut fr = FreeRhs::new(&s.lap, &s.areas, &s.interior, &free, &d, pinned).unwrap();
        let mut solver = ConstrainedSolver::new(&s.lap, &s.areas, &s.interior, opts(SolverKind::Incremental)).unwrap();
        let mut c: Vec<bool> = (0..n).map(|i| s.interior[i] && !free[i]).collect();
        // Measured: 1e-15 / 1e-12 on the regular meshes, 1e-15 / 1e-9 on the graded disk.
        let (tol, tol_x) = if name == "graded_disk" {
            (1e-9, 1e-8)
        } else {
            (1e-12, 1e-10)
        };
        for round in 0..3 {
            if round > 0 {
                // Fix every third free vertex and change two fixed right-hand sides.
                let f: Vec<usize> = fr.free().to_vec();
                for &j in f.iter().step_by(3) {
                    c[j] = true;
                    d[j] = rng.uniform() - 0.5;
                }
                let fixed: Vec<usize> = (0..n).filter(|&i| c[i]).collect();
                for &i in &[fixed[0], fixed[fixed.len() / 2]] {
                    d[i] += 0.25;
                }
                fr.sync(&c, &d).unwrap();
            }
            let sol = solver.solve(&c, &d).unwrap();
            let e_ref: f64 = sol.phi.iter().zip(&s.areas).map(|(p, a)| a * p * p).sum();
            assert!(
                (fr.energy() - e_ref).abs() <= tol * e_ref,
                "{name} round {round}: energy {} vs {e_ref}",
                fr.energy()
            );
            let lphi = s.lap.as_ref() * faer::Col::from_fn(n, |i| sol.phi[i]);
            for (&j, &t) in fr.free().iter().zip(fr.free_rhs()) {
                assert!(
                    (t - lphi[j]).abs() <= tol_x,
                    "{name} round {round}: free rhs at {j}: {t} vs {}",
                    lphi[j]
                );
            }
            let phi = fr.solve().unwrap().phi;
            assert!(
                max_diff(&phi, &sol.phi) <= tol_x * max_abs(&sol.phi),
                "{name} round {round}: phi"
            );
            assert!(!fr.free().is_empty(), "{name}: free vertices remain");
        }
    }
}

/// The batched forward substitution (register tiles, column panels and
/// blocks, groups of 4 right-hand sides) gives every entry of every column
/// bit for bit as the scalar single substitution, on meshes large enough for
/// supernodes wider than a panel and taller than a tile, with batches of 32
/// and a shorter remainder batch (groups of 4, 3, 2 and 1); and the blocked
/// Gram matrix of those columns is their pairwise products bit for bit.
#[test]
fn batched_columns_equal_single_columns_entry_for_entry() {
    use incflat_solver::EnergyForm;
    for (name, m) in [
        ("icosphere5", incflat_testkit::icosphere(5)),
        ("disk", incflat_testkit::disk(40, 80)),
    ] {
        let s = setup(&m);
        let n = s.areas.len();
        let mut c = s.interior.clone();
        if c.iter().all(|&b| b) {
            c[n - 1] = false;
        }
        let mut form = EnergyForm::new(&s.lap, &s.areas, &c).unwrap();
        let interior: Vec<usize> = (0..n).filter(|&i| c[i]).collect();
        for count in [32 + 7, 32 + 6, 32 + 5, 32 + 4, 3] {
            let vs: Vec<usize> = interior
                .iter()
                .copied()
                .step_by(interior.len() / count)
                .take(count)
                .collect();
            let batch = form.columns(&vs);
            let mut longest = 0;
            for (&v, col) in vs.iter().zip(&batch) {
                let single = form.column(v);
                let a: Vec<(u32, u64)> = col.entries().map(|(q, x)| (q, x.to_bits())).collect();
                let b: Vec<(u32, u64)> = single.entries().map(|(q, x)| (q, x.to_bits())).collect();
                assert_eq!(a, b, "{name}: column {v} of a batch of {}", vs.len());
                longest = longest.max(col.nnz());
            }
            // Paths through wide supernodes: hundreds of entries per column.
            assert!(longest > 300, "{name}: longest column {longest}");
            // The blocked Gram matrix is the pairwise products bit for bit
            // (`<c_a, c_b>` for a >= b, mirrored).
            let h = form.gram(&batch);
            let m = batch.len();
            for a in 0..m {
                for b in 0..=a {
                    assert_eq!(
                        h[a * m + b].to_bits(),
                        form.cross(&batch[a], &batch[b]).to_bits(),
                        "{name}: gram ({a}, {b}) of {m}"
                    );
                    assert_eq!(h[a * m + b].to_bits(), h[b * m + a].to_bits());
                }
            }
        }
    }
}
