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

/// The unfolding pass (`incflat_arap::unfold`): on the high-genus stress
/// plates (polycube surfaces one cell thick, cones two edges apart) the
/// minimization ends with folded cones, each next to a branch point; pushing
/// the branch point through the cone and minimizing again opens the fan. Off
/// (`unfold_rounds = 0`), genus 50 keeps 1 and genus 80 keeps 14; on, 0 and 2.
#[test]
fn unfolding_opens_folded_fans_on_the_high_genus_plates() {
    for (g, most) in [(50u32, 0u64), (80, 2)] {
        let path = common::write_generated(&incflat_testkit::plate_with_holes(g, 2), &format!("plate_genus{g}"));
        let off = ArapConfig {
            unfold_rounds: 0,
            ..ArapConfig::default()
        };
        let (before, _, _) = common::pipeline(&path, &off);
        let (after, _, _) = common::pipeline(&path, &ArapConfig::default());
        let (b, a) = (&before.metrics, &after.metrics);
        eprintln!(
            "genus {g}: folded cones {} -> {}, branch points {} -> {}, mean distortion {:.4} -> {:.4}",
            b.folded_cones, a.folded_cones, b.branch_points, a.branch_points, b.mean_distortion, a.mean_distortion
        );
        assert!(before.result.unfolding.is_none());
        assert!(b.folded_cones > most, "genus {g}: {b:?}");
        assert!(a.folded_cones <= most, "genus {g}: {a:?}");
        let u = after.result.unfolding.unwrap();
        assert_eq!(
            (u.folded_before as u64, u.folded_after as u64),
            (b.folded_cones, a.folded_cones)
        );
        assert_eq!(a.flipped, 0, "genus {g}");
        assert!(a.max_seam_residual < 1e-10, "genus {g}: {a:?}");
        assert!(a.max_cone_angle_error < 1e-8, "genus {g}: {a:?}");
        assert!(a.energy < b.energy, "genus {g}: energy {} -> {}", b.energy, a.energy);
    }
}
