//! ARAP on every clean fixture with the pipeline's own cones (flattening and
//! rounding): exact seams, cone angles as prescribed, monotone energy, no
//! non-finite values; the torus without cones gets translations only.

#![allow(clippy::unwrap_used, clippy::print_stderr)] // a test: panics are failures

mod common;

use arap_global::ArapConfig;
use common::{greedy_cones, load, pipeline_cones, run, setup};
use incflat_arap::cone_angle_errors;

#[test]
fn every_clean_fixture_is_seamless_with_monotone_energy() {
    for fx in incflat_testkit::clean_fixtures() {
        let (m, p) = load(fx.file);
        // On the tetrahedron every vertex becomes a cone of index 2 (rounding's
        // fallback for tiny meshes), so every vertex is fixed by the
        // translations, which exercises the translation gauge.
        let cones = pipeline_cones(&m, &p);
        let s = setup(&m, &p, cones.clone());
        let r = run(&m, &p, &s, &ArapConfig::default());
        // The local-global iteration's energy never increases. Its history
        // alone: the flip repair and the unfolding pass (which the default run
        // `r` keeps, and which it checks below) trade energy for fixing folds
        // by design, and plain local-global folds the genus-2 blob.
        let lg = run(
            &m,
            &p,
            &s,
            &ArapConfig {
                method: incflat_arap::Method::LocalGlobal,
                flip_repair_rounds: 0,
                unfold_rounds: 0,
                ..ArapConfig::default()
            },
        );
        let mt = &r.metrics;
        assert!(
            r.result.uv.iter().all(|z| z.re.is_finite() && z.im.is_finite()),
            "{}",
            fx.file
        );
        assert!(mt.max_seam_residual < 1e-10, "{}: {mt:?}", fx.file);
        let errs = cone_angle_errors(&m, &r.space, &cones, &r.result.uv);
        assert_eq!(errs.len(), cones.len());
        assert!(
            errs.iter().all(|&e| e < 1e-9),
            "{}: cone angle errors {errs:?}",
            fx.file
        );
        assert_eq!(
            (mt.folded_cones, mt.branch_points, mt.flipped),
            (0, 0, 0),
            "{}",
            fx.file
        );
        // Monotone up to round-off (1e-20 per unit area: distortion 1e-10).
        let area = discrete_geometry::Geometry::new(&m, &p).unwrap().total_area();
        let h = &lg.result.energy_history;
        for w in h.windows(2) {
            assert!(
                w[1] <= w[0] * (1.0 + 1e-12) + 1e-20 * area,
                "{}: energy rose: {h:?}",
                fx.file
            );
        }
        assert!(
            mt.mean_distortion.is_finite() && mt.mean_distortion < 0.5,
            "{}: {mt:?}",
            fx.file
        );
        assert_eq!(r.distortion.len(), m.n_faces());
        if fx.file == "tetrahedron.obj" {
            assert_eq!(cones.len(), 4);
            assert!(cones.iter().all(|c| c.1 == 2), "{cones:?}");
            assert!(matches!(r.space.pins()[0], incflat_arap::Unknown::Translation(_)));
            assert!(mt.max_distortion < 1e-9, "the tetrahedron unfolds exactly: {mt:?}");
        }
    }
}

#[test]
fn torus_without_cones_has_translations_only() {
    let (m, p) = load("torus.obj");
    let s = setup(&m, &p, Vec::new());
    assert!(
        s.seams.k.iter().all(|&k| k == 0),
        "a cone-free torus has no seam rotation"
    );
    assert!(m.edges().filter(|&e| s.seams.seams[e]).count() > 0);
    let r = run(&m, &p, &s, &ArapConfig::default());
    assert!(r.metrics.max_seam_residual < 1e-10, "{:?}", r.metrics);
    assert_eq!(r.metrics.flipped, 0);
    assert!(r.metrics.max_cone_angle_error == 0.0);
    // Two loops, each with one free translation (the period).
    assert_eq!(r.space.n_free_translations(), 2, "chains {}", s.chains.len());
}

#[test]
fn two_components_are_laid_out_without_overlap() {
    let (m, p) = load("two_spheres.obj");
    let cones = pipeline_cones(&m, &p);
    let s = setup(&m, &p, cones);
    let r = run(&m, &p, &s, &ArapConfig::default());
    let mut boxes = vec![[f64::INFINITY, f64::NEG_INFINITY]; m.n_components()];
    for (w, &v) in r.space.cut().wedge_vertex().iter().enumerate() {
        let c = m.vertex_component(v).0 as usize;
        boxes[c][0] = boxes[c][0].min(r.result.uv[w].re);
        boxes[c][1] = boxes[c][1].max(r.result.uv[w].re);
    }
    assert_eq!(boxes.len(), 2);
    assert!(boxes[0][1] < boxes[1][0], "u ranges overlap: {boxes:?}");
    assert!(r.metrics.max_seam_residual < 1e-10);
}

/// Folds on a shared mesh whose local-global ARAP minimum folds two cone fans
/// (torus_4k with the greedy rounding's cones, without relocation, which moves
/// these cones away: two cones of index -1 at nearly flat vertices, one fan
/// with an inverted triangle, one closed to pi/2 next to a branch point): local-global
/// without repair has flipped triangles and folded cones; local-global with the
/// flip repair has no flipped triangle; the default fold-aware minimization has
/// neither flips nor folded cones nor branch points, with about the same
/// distortion. Seams and cone angles (mod 2 pi) stay exact throughout.
/// Skipped when `../shared/meshes` is missing.
#[test]
fn cone_fans_of_torus_4k_do_not_fold() {
    let shared = std::env::var_os("INCFLAT_SHARED")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| incflat_testkit::fixtures_dir().join("../../../shared"));
    let path = shared.join("meshes/small/torus_4k.obj");
    let Ok(read) = mesh_io::input::read_path(&path) else {
        eprintln!("note: {} not found; skipped", path.display());
        return;
    };
    let c = mesh_io::clean(&read.raw, &mesh_io::CleanOptions::default()).unwrap();
    let (m, p) = (c.mesh, incflat_mesh::VertexData::from_vec(c.positions));
    let s = setup(&m, &p, greedy_cones(&m, &p));
    let lg = ArapConfig {
        method: incflat_arap::Method::LocalGlobal,
        ..ArapConfig::default()
    };
    let plain = run(
        &m,
        &p,
        &s,
        &ArapConfig {
            flip_repair_rounds: 0,
            ..lg
        },
    );
    assert!(
        plain.metrics.flipped > 0 && plain.metrics.folded_cones > 0,
        "{:?}",
        plain.metrics
    );
    assert!(plain.result.repair.is_empty());
    let repaired = run(&m, &p, &s, &lg);
    assert_eq!(repaired.metrics.flipped, 0, "{:?}", repaired.metrics);
    assert!(!repaired.result.repair.is_empty());
    let fold_aware = run(&m, &p, &s, &ArapConfig::default());
    for r in [&repaired, &fold_aware] {
        let mt = &r.metrics;
        assert!(mt.max_seam_residual < 1e-10 && mt.max_cone_angle_error < 1e-9, "{mt:?}");
    }
    let mt = &fold_aware.metrics;
    assert_eq!((mt.flipped, mt.folded_cones, mt.branch_points), (0, 0, 0), "{mt:?}");
    assert!(
        mt.mean_distortion < 1.05 * plain.metrics.mean_distortion,
        "{} vs {}",
        mt.mean_distortion,
        plain.metrics.mean_distortion
    );
}
