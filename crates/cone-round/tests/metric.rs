//! The rounding loop's two metrics (crates/cone-round/src/metric.rs): the
//! free-candidate problem on one energy form gives the curvatures and energies
//! of a constrained solve per step.

#![allow(clippy::unwrap_used)] // a test: panics are failures

use std::f64::consts::FRAC_PI_2;

use cone_round::metric::Metric;
use discrete_geometry::Geometry;
use incflat_solver::local_problems;
use incflat_solver::SolverChoice;

#[test]
fn free_candidate_problem_matches_a_solve_per_step() {
    for file in ["double_torus.obj", "torus.obj", "annulus.obj", "icosphere.obj"] {
        let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join(file)).unwrap();
        let c = mesh_io::clean(&read.raw, &mesh_io::CleanOptions::default()).unwrap();
        let mut pos = incflat_mesh::VertexData::from_vec(c.positions);
        incflat_testkit::jitter(pos.as_mut_slice(), 0.01);
        let m = c.mesh;
        let g = Geometry::mollified(&m, &pos).unwrap();
        let p = local_problems(
            &m,
            g.cotan_weights().unwrap(),
            g.vertex_areas_barycentric(),
            g.vertex_curvatures(),
        )
        .unwrap()
        .remove(0);
        let n = p.n();
        // Candidates: every 13th interior vertex; the start metric is flat.
        let is_cand: Vec<bool> = (0..n).map(|i| p.interior[i] && i % 13 == 0).collect();
        let cands: Vec<usize> = (0..n).filter(|&i| is_cand[i]).collect();
        assert!(cands.len() >= 3, "{file}: {} candidates", cands.len());
        let phi0 = vec![0.0; n];
        let mut form = Metric::new(&p, SolverChoice::Incremental, 0, &is_cand, phi0.clone()).unwrap();
        let mut solved = Metric::new(&p, SolverChoice::Naive, 0, &is_cand, phi0).unwrap();
        assert!(matches!(form, Metric::Form(_)), "{file}: the form path is used");
        assert!(matches!(solved, Metric::Solved(_)), "{file}");
        let mut constrained: Vec<bool> = (0..n).map(|i| p.interior[i] && !is_cand[i]).collect();
        let mut rhs: Vec<f64> = p.curvature.iter().map(|k| -k).collect();
        let closed = p.interior.iter().all(|&b| b);
        // Round every candidate but the last (closed: Gauss-Bonnet), alternating signs,
        // then change the right-hand side of a flat vertex (as the split of a large cone does).
        let steps = if closed { cands.len() - 1 } else { cands.len() };
        let flat = (0..n)
            .find(|&i| constrained[i] && p.neighbors(i).iter().all(|&j| !is_cand[j]))
            .unwrap();
        for s in 0..=steps {
            if s < steps {
                let i = cands[s];
                constrained[i] = true;
                rhs[i] = if s % 2 == 0 { FRAC_PI_2 } else { -FRAC_PI_2 } - p.curvature[i];
            } else {
                rhs[flat] = FRAC_PI_2 - p.curvature[flat];
            }
            form.resolve(&p, &constrained, &rhs).unwrap();
            solved.resolve(&p, &constrained, &rhs).unwrap();
            let (ef, es) = (form.energy(&p), solved.energy(&p));
            assert!(
                (ef - es).abs() <= 1e-9 * es.max(1e-12),
                "{file} step {s}: energy {ef} vs {es}"
            );
            for i in (0..n).filter(|&i| p.interior[i]) {
                let (a, b) = (form.kappa()[i], solved.kappa()[i]);
                assert!((a - b).abs() < 1e-9, "{file} step {s}: curvature at {i}: {a} vs {b}");
            }
        }
        let a = form.current_phi().unwrap();
        let b = solved.current_phi().unwrap();
        let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(
            a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= 1e-9 * scale),
            "{file}: final metric"
        );
    }
}
