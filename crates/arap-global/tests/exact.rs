//! ARAP on fixtures with a known answer: polyhedra that are flat away from
//! their corners (cube, double-torus slab, annulus) have an exact isometric
//! seamless unfolding with the corners as cones, which the cross-field start
//! must find in one global step.

#![allow(clippy::unwrap_used)] // a test: panics are failures

mod common;

use arap_global::{ArapConfig, Init};
use common::{exact_cones, load, run, setup};

fn check_exact(file: &str, n_cones: usize) {
    let (m, p) = load(file);
    let cones = exact_cones(&m, &p);
    assert_eq!(cones.len(), n_cones, "{file}");
    let s = setup(&m, &p, cones);
    let r = run(&m, &p, &s, &ArapConfig::default());
    let mt = &r.metrics;
    assert!(mt.max_distortion < 1e-9, "{file}: {mt:?}");
    assert!(
        r.result.energy_history[0] < 1e-18,
        "{file}: the cross-field start is not exact: {:?}",
        r.result.energy_history
    );
    assert!(mt.max_seam_residual < 1e-12, "{file}: {mt:?}");
    assert!(mt.max_cone_angle_error < 1e-9, "{file}: {mt:?}");
    assert_eq!(mt.flipped, 0, "{file}");
    assert!((mt.area_ratio - 1.0).abs() < 1e-9, "{file}: {mt:?}");
    assert_eq!(mt.n_cones as usize, n_cones);
}

#[test]
fn cube_unfolds_isometrically_with_its_eight_cones() {
    check_exact("cube.obj", 8);
}

#[test]
fn double_torus_slab_unfolds_isometrically() {
    let (m, p) = load("double_torus.obj");
    let n = exact_cones(&m, &p).len();
    check_exact("double_torus.obj", n);
}

#[test]
fn annulus_unfolds_isometrically() {
    let (m, p) = load("annulus.obj");
    let n = exact_cones(&m, &p).len();
    check_exact("annulus.obj", n);
}

#[test]
fn lscm_start_converges_to_the_same_exact_map() {
    let (m, p) = load("cube.obj");
    let s = setup(&m, &p, exact_cones(&m, &p));
    let cfg = ArapConfig {
        init: Init::Lscm,
        tolerance: 1e-12,
        max_iterations: 2000,
        ..ArapConfig::default()
    };
    let r = run(&m, &p, &s, &cfg);
    assert!(r.metrics.max_distortion < 1e-4, "{:?}", r.metrics);
    assert!(r.metrics.max_seam_residual < 1e-12);
    // LSCM is exact up to a similarity: its start is not isometric, but its
    // rotations are, so one global step lands on the exact map.
    let h = &r.result.energy_history;
    assert!(h[0] > 1e-3, "{h:?}");
    assert!(*h.last().unwrap() < 1e-18, "{h:?}");
}

/// The conformal start with weighted cone fans and the step guard: on the
/// exactly flat cube (phi = 0 up to round-off) the targets are consistent, so
/// the weighted global step is still the exact map.
#[test]
fn conformal_weighted_start_is_exact_on_the_cube() {
    let (m, p) = load("cube.obj");
    let s = setup(&m, &p, exact_cones(&m, &p));
    for init in [Init::Conformal, Init::ConformalScale, Init::CrossField] {
        let cfg = ArapConfig {
            init,
            cone_weight: 10.0,
            cone_rings: 2,
            step_guard: true,
            ..ArapConfig::default()
        };
        let r = run(&m, &p, &s, &cfg);
        let mt = &r.metrics;
        assert!(mt.max_distortion < 1e-9, "{init:?}: {mt:?}");
        assert!(
            r.result.energy_history[0] < 1e-18,
            "{init:?}: {:?}",
            r.result.energy_history
        );
        assert!(mt.max_cone_angle_error < 1e-9, "{init:?}: {mt:?}");
        assert_eq!((mt.flipped, mt.folded_cones, mt.branch_points), (0, 0, 0), "{init:?}");
    }
}
