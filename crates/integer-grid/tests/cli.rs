//! The `integer-grid` binary: the GRID artifact, determinism, and bad input
//! (another mesh's artifacts, invalid options, a density below the coarsest
//! valid one) rejected with exit code 2, a message naming the option, and no
//! output.

#![allow(clippy::unwrap_used)] // a test: panics are failures

mod common;

use std::path::Path;
use std::process::Command;

use incflat_artifact::{grid::Grid, read_artifact};

fn run(inputs: &[std::path::PathBuf; 4], out: &Path, extra: &[&str]) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_integer-grid"))
        .args([
            "--mesh".as_ref(),
            inputs[0].as_os_str(),
            "--cones".as_ref(),
            inputs[1].as_os_str(),
        ])
        .args([
            "--field".as_ref(),
            inputs[2].as_os_str(),
            "--param".as_ref(),
            inputs[3].as_os_str(),
        ])
        .args(["-o".as_ref(), out.as_os_str()])
        .args(extra)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn writes_a_deterministic_grid_map() {
    let dir = tempfile::tempdir().unwrap();
    let probe = common::Seamless::fixture("cube.obj", None);
    let inputs = common::write_inputs("cube.obj", Some(common::corners(&probe)), dir.path());
    let (a, b) = (dir.path().join("a.art"), dir.path().join("b.art"));
    let (code, err) = run(&inputs, &a, &["--quads", "24"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("integer-grid: 24 quads (24 requested"), "{err}");
    assert_eq!(run(&inputs, &b, &["--quads", "24"]).0, 0);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let g = read_artifact::<Grid>(&a).unwrap().payload;
    assert_eq!(g.cones.len(), 8);
    assert!((g.achieved_quads - 24.0).abs() < 1e-9 && (g.scale - 2.0).abs() < 1e-9);
    assert!(g.max_cone_deviation < 1e-12 && g.max_translation_deviation < 1e-12);
    assert_eq!(g.metrics.flipped, 0);
    // The cube's corners, 2 apart: every cone coordinate has the parity of
    // the first one's.
    let p = g.cones[0].uv;
    assert!(
        g.cones
            .iter()
            .all(|c| (c.uv[0] - p[0]) % 2 == 0 && (c.uv[1] - p[1]) % 2 == 0),
        "{:?}",
        g.cones
    );
}

#[test]
fn bad_options_and_inputs_are_invalid_input() {
    let dir = tempfile::tempdir().unwrap();
    let probe = common::Seamless::fixture("cube.obj", None);
    let cube = common::write_inputs("cube.obj", Some(common::corners(&probe)), dir.path());
    let out = dir.path().join("x.art");
    for (args, name) in [
        (vec!["--quads", "0"], "--quads"),
        (vec!["--quads", "-5"], "--quads"),
        (vec!["--quads", "nan"], "--quads"),
        (vec!["--edge", "-1"], "--edge"),
        (vec!["--edge", "inf"], "--edge"),
        (vec!["--edge", "0"], "--edge"),
        (vec!["--quads", "10", "--edge", "0.5"], "--quads or --edge"),
        // The cube has 8 cones and a closed quad mesh with Q quads Q + 2
        // vertices: at least 6 quads.
        (vec!["--quads", "5"], "--quads 6"),
        (vec!["--edge", "2"], "--edge"),
    ] {
        let (code, err) = run(&cube, &out, &args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(name), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?}");
    }
    // Artifacts of another mesh: the typed mesh-mismatch error.
    let other = common::write_inputs("double_torus.obj", None, dir.path());
    for swap in 1..4 {
        let mut mixed = cube.clone();
        mixed[swap] = other[swap].clone();
        let (code, err) = run(&mixed, &out, &["--quads", "24"]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("mesh mismatch"), "{err}");
        assert!(!out.exists());
    }
}
