//! Degenerate geometry through the whole pipeline (issue 7): zero-area faces
//! and slivers parametrize through intrinsic mollification
//! (`discrete_geometry::Geometry::mollified`): no NaN, no flipped triangle,
//! seams exact, cone angles as prescribed.
//!
//! The fixture `dirty/zero_area_face.obj` (three collinear vertices) always
//! runs; the shared `capsule_degenerate` (200 zero-area faces) and
//! `chassis_upright` (CAD slivers) run when `../shared/meshes` exists.

#![allow(clippy::unwrap_used, clippy::print_stderr)] // a test: panics are failures, notes go to stderr

mod common;

use std::path::PathBuf;

use common::{pipeline, write_generated};

fn check(name: &str, p: &arap_global::Parametrization) {
    let m = &p.metrics;
    assert!(
        p.result.uv.iter().all(|z| z.re.is_finite() && z.im.is_finite()),
        "{name}: NaN UV"
    );
    assert!(
        m.mean_distortion.is_finite() && m.max_distortion.is_finite(),
        "{name}: {m:?}"
    );
    assert_eq!(m.flipped, 0, "{name}: flipped triangles");
    assert!(
        m.max_seam_residual < 1e-10,
        "{name}: seam residual {:e}",
        m.max_seam_residual
    );
    assert!(
        m.max_cone_angle_error < 1e-8,
        "{name}: cone angles {:e}",
        m.max_cone_angle_error
    );
    eprintln!(
        "{name}: {} cones, mean distortion {:.4}, max {:.3}, {} folded cones",
        m.n_cones, m.mean_distortion, m.max_distortion, m.folded_cones
    );
}

/// Needles: a vertex 1e-7 (relative) from another, on a sphere (issue 19).
/// The flattening's solves cannot meet the absolute residual bound that
/// well-shaped rows meet (it failed with "constraint residual 2.5e-9 above the
/// tolerance 6.3e-10"); measured against what floating point resolves in each
/// row, they are accurate, and the map is exact.
#[test]
fn needle_triangles_parametrize() {
    let mesh = incflat_testkit::with_needles(&incflat_testkit::icosphere(2), 5, 1e-7);
    let (p, _, _) = pipeline(&write_generated(&mesh, "needles"), &arap_global::ArapConfig::default());
    check("needles", &p);
    assert!(p.metrics.n_cones >= 8, "{:?}", p.metrics);
}

/// Needles 1e-9 of their neighbours: the rounding's solves lose accuracy
/// (cotangent weights near 1e9), and the last candidate's curvature came out
/// 0.124 from a multiple of pi/2, an internal error of cone-round ("last
/// candidate v34 has curvature 0.1242 off a multiple of pi/2"). Its index is
/// Gauss-Bonnet's, an integer: the map is made, exact at its cones and seams.
#[test]
fn needles_a_billionth_of_their_neighbours_parametrize() {
    let mesh = incflat_testkit::with_needles(&incflat_testkit::icosphere(2), 5, 1e-9);
    let (p, _, _) = pipeline(
        &write_generated(&mesh, "needles_1e-9"),
        &arap_global::ArapConfig::default(),
    );
    check("needles 1e-9", &p);
    assert_eq!(p.metrics.folded_cones, 0, "{:?}", p.metrics);
}

#[test]
fn zero_area_face_fixture_parametrizes() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fixtures/meshes/dirty/zero_area_face.obj");
    let (p, moll, zero_area) = pipeline(&path, &arap_global::ArapConfig::default());
    assert_eq!(zero_area, 1);
    // The collinear face (lengths 1, 1, 2) has margin 0: eps = delta.
    assert_eq!(moll.faces, 1);
    assert!(
        moll.delta > 0.0 && (moll.epsilon - moll.delta).abs() <= 1e-15 * moll.delta.max(1.0),
        "{moll:?}"
    );
    check("zero_area_face", &p);
    // A disk without cones: the two regular triangles keep their shape.
    assert_eq!(p.metrics.n_cones, 0);
    assert!(p.metrics.mean_distortion < 0.01, "{:?}", p.metrics);
}

#[test]
fn shared_degenerate_meshes_parametrize() {
    let Some(root) = incflat_e2e::shared_dir() else {
        eprintln!("note: ../shared/meshes not found; degenerate corpus test skipped");
        return;
    };
    let (p, moll, zero_area) = pipeline(
        &root.join("meshes/dirty/capsule_degenerate.obj"),
        &arap_global::ArapConfig::default(),
    );
    assert_eq!(zero_area, 200);
    assert_eq!(moll.faces, 200, "{moll:?}");
    check("capsule_degenerate", &p);
    // Untouched by mollification: no triangle with a margin below delta.
    let (p, moll, _) = pipeline(
        &root.join("meshes/cad/chassis_upright.obj"),
        &arap_global::ArapConfig::default(),
    );
    assert_eq!((moll.faces, moll.epsilon), (0, 0.0), "{moll:?}");
    check("chassis_upright", &p);
}
