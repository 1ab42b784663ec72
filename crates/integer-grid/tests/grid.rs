//! The integer-grid map on fixtures with known grids, on randomly perturbed
//! meshes (a property test), and its summary as a snapshot.

#![allow(clippy::unwrap_used)] // a test: panics are failures

mod common;

use common::{corners, perturbed, Seamless};
use incflat_stage::Density;
use integer_grid::lattice::What;
use integer_grid::GridMap;

/// The unit cube asked for 6 k^2 quads gets exactly k x k quads per side: UV
/// area 6 k^2, scale k, corners on integer points, no distortion.
#[test]
fn cube_gets_k_by_k_quads_per_side() {
    let probe = Seamless::fixture("cube.obj", None);
    let cones = corners(&probe);
    assert_eq!(cones.len(), 8);
    assert!(cones.iter().all(|c| c.1 == 1));
    let s = Seamless::fixture("cube.obj", Some(cones));
    for k in [1u32, 2, 3, 5] {
        let n = f64::from(6 * k * k);
        let g = s.grid(Density::Quads(n));
        s.check_valid(&g, &format!("cube, k = {k}"));
        assert!(
            (g.achieved_quads - n).abs() < 1e-9,
            "k = {k}: {} quads",
            g.achieved_quads
        );
        assert!((g.scale - f64::from(k)).abs() < 1e-9, "k = {k}: scale {}", g.scale);
        // (Distortion is a square root: an energy at round-off gives about 1e-9.)
        assert!(
            g.metrics.mean_distortion < 1e-7,
            "k = {k}: {}",
            g.metrics.mean_distortion
        );
        assert_eq!(g.cones.len(), 8);
        assert_eq!(g.attempts.len(), 1);
    }
}

/// A torus given no cones: a flat torus whose chain translations generate
/// the integer lattice of its grid; its quad count is that lattice's area.
#[test]
fn torus_without_cones_is_a_lattice() {
    let s = Seamless::fixture("torus.obj", Some(Vec::new()));
    let g = s.grid(Density::Quads(400.0));
    s.check_valid(&g, "torus");
    assert!(g.cones.is_empty());
    assert!((g.achieved_quads / 400.0 - 1.0).abs() < 0.05, "{}", g.achieved_quads);
    let t: Vec<[i64; 2]> = g.transitions.iter().map(|t| t.2).collect();
    assert!(
        g.transitions.iter().all(|t| t.1 == 0),
        "a torus without cones has no rotating seam"
    );
    assert!(t.len() >= 2, "{t:?}");
    // The area of the lattice the translations generate: the gcd of all 2 x 2 minors.
    let gcd = |mut a: i64, mut b: i64| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a.abs()
    };
    let mut area = 0;
    for i in 0..t.len() {
        for j in i + 1..t.len() {
            area = gcd(area, t[i][0] * t[j][1] - t[i][1] * t[j][0]);
        }
    }
    assert!(
        (area as f64 - g.achieved_quads).abs() < 1e-6,
        "lattice area {area} vs UV area {}",
        g.achieved_quads
    );
}

/// Random seamless maps of small meshes (perturbed fixtures, their own cones)
/// come out integral and fold-free at the requested quad count.
#[test]
fn perturbed_meshes_give_valid_integer_grids() {
    for (file, quads) in [
        ("torus.obj", 300.0),
        ("double_torus.obj", 600.0),
        ("icosphere.obj", 200.0),
    ] {
        for seed in 0..3u64 {
            let (m, p) = perturbed(file, seed, 0.01);
            let s = Seamless::new(m, p, None);
            let g = s.grid(Density::Quads(quads));
            let what = format!("{file} seed {seed}");
            s.check_valid(&g, &what);
            assert!(
                (g.achieved_quads / quads - 1.0).abs() < 0.05,
                "{what}: {} quads",
                g.achieved_quads
            );
            assert!(
                g.metrics.mean_distortion.is_finite() && g.metrics.mean_distortion < 1.0,
                "{what}"
            );
            assert!(
                g.metrics.mean_distortion >= s.mean_distortion - 1e-3,
                "{what}: the integer map cannot beat the seamless one by much"
            );
        }
    }
}

/// A stable text summary of the grid map of the double torus fixture.
fn check(s: &Seamless, g: &GridMap) -> String {
    let mut out = format!(
        "integer-grid: double_torus.obj V={} F={}\nquads {:.6} of {:.1} requested, scale {:.6}, attempts {}\n",
        s.mesh.n_vertices(),
        s.mesh.n_faces(),
        g.achieved_quads,
        g.requested_quads,
        g.scale,
        g.attempts.len()
    );
    out += &format!(
        "distortion mean {:.6} (seamless {:.6}), flipped {}, integral: {}\n",
        g.metrics.mean_distortion,
        s.mean_distortion,
        g.metrics.flipped,
        g.max_translation_deviation < 1e-9 && g.max_cone_deviation < 1e-9
    );
    out += &format!(
        "variables {} of dim {}\ncones:\n",
        g.lattice.basis.len(),
        g.lattice.dim()
    );
    for &(v, k, uv) in &g.cones {
        out += &format!("  {v} k={k} at {uv:?}\n");
    }
    out += "transitions:\n";
    for &(c, k, t) in &g.transitions {
        out += &format!("  chain {c}: k={k} t={t:?}\n");
    }
    let cones_as_vars = g
        .lattice
        .basis
        .iter()
        .filter(|b| {
            b.condition
                .is_some_and(|c| matches!(g.lattice.conditions[c].what, What::Cone { .. }))
        })
        .count();
    out += &format!("cone positions that are variables themselves: {cones_as_vars}\n");
    out
}

#[test]
fn double_torus_snapshot() {
    let s = Seamless::fixture("double_torus.obj", None);
    let g = s.grid(Density::Quads(800.0));
    s.check_valid(&g, "double torus");
    insta::assert_snapshot!(check(&s, &g));
}
