//! Folded cones (issue 5): on the shared `eight`, arap-global without the fan
//! weights and the step guard (`config/arap-global-unguarded.toml`) closes some
//! index -1 cone fans to pi/2 next to a branch point; the default (fan weights
//! in the start, step guard in the fold-aware minimization) puts every fan at
//! its angle. Skipped when `../shared/meshes` is missing.

#![allow(clippy::unwrap_used, clippy::print_stderr)] // a test: panics are failures, notes go to stderr

mod common;

use std::path::PathBuf;

use arap_global::ArapConfig;

#[test]
fn default_config_opens_every_fan_on_eight() {
    let Some(root) = incflat_e2e::shared_dir() else {
        eprintln!("note: ../shared/meshes not found; cone fan test skipped");
        return;
    };
    let mesh = root.join("meshes/genus/eight.obj");
    let config = |name: &str| -> ArapConfig {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config").join(name);
        incflat_stage::load_config(Some(&path)).unwrap()
    };
    let default = config("arap-global.toml");
    assert_eq!(
        default,
        ArapConfig::default(),
        "config/arap-global.toml is the library default"
    );
    assert!(default.step_guard && default.cone_weight > 1.0, "{default:?}");
    let unguarded = config("arap-global-unguarded.toml");
    assert!(!unguarded.step_guard && unguarded.cone_weight == 1.0, "{unguarded:?}");

    let (plain, _, _) = common::pipeline(&mesh, &unguarded);
    let (fixed, _, _) = common::pipeline(&mesh, &default);
    let (d, f) = (&plain.metrics, &fixed.metrics);
    eprintln!(
        "eight: unguarded {} folded cones, mean {:.4}; default {} folded, mean {:.4}",
        d.folded_cones, d.mean_distortion, f.folded_cones, f.mean_distortion
    );
    // Without the measures it does fold here (what makes this mesh a test of them).
    assert!(d.folded_cones > 0, "{d:?}");
    assert_eq!((f.folded_cones, f.branch_points, f.flipped), (0, 0, 0), "{f:?}");
    assert!(f.max_seam_residual < 1e-10 && f.max_cone_angle_error < 1e-8, "{f:?}");
    assert_eq!(f.n_cones, d.n_cones);
    // Opening the fans costs some distortion, not a lot.
    assert!(f.mean_distortion < 1.15 * d.mean_distortion, "{f:?} vs {d:?}");
}
