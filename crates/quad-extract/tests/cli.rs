//! The `quad-extract` binary: the QUAD artifact of the golden cube, byte for
//! byte the same on a rerun; another mesh's GRID (exit 2) and a missing file
//! (exit 1) leave no output.

#![allow(clippy::unwrap_used)] // a test: panics are failures

use std::path::{Path, PathBuf};
use std::process::Command;

use incflat_artifact::{quads::Quads, read_artifact};

fn golden(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/artifacts")
        .join(name)
}

fn run(mesh: &Path, grid: &Path, out: &Path) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_quad-extract"))
        .args(["--mesh".as_ref(), mesh.as_os_str(), "--grid".as_ref(), grid.as_os_str()])
        .args(["-o".as_ref(), out.as_os_str()])
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn writes_the_cubes_quads_deterministically() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.art"), dir.path().join("b.art"));
    let (mesh, grid) = (golden("v2/cube.mesh.art"), golden("v1/cube.grid.art"));
    let (code, err) = run(&mesh, &grid, &a);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("quad-extract: 96 quads (96 requested), 98 vertices, 8 irregular"),
        "{err}"
    );
    assert_eq!(run(&mesh, &grid, &b).0, 0);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    // The same bytes as the golden QUAD artifact.
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(golden("v1/cube.quads.art")).unwrap()
    );
    let q = read_artifact::<Quads>(&a).unwrap().payload;
    assert_eq!((q.quads.len(), q.irregular.len()), (96, 8));
}

#[test]
fn another_meshs_grid_and_missing_files_are_refused_without_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("q.art");
    let (code, err) = run(
        &golden("v2/unreferenced_vertex.mesh.art"),
        &golden("v1/cube.grid.art"),
        &out,
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("mesh"), "{err}");
    assert!(!out.exists());
    let (code, err) = run(&golden("v2/cube.mesh.art"), &dir.path().join("none.art"), &out);
    assert_eq!(code, 1, "{err}");
    assert!(!out.exists());
}
