//! The `discrete-geometry` binary: artifact chain, mesh mismatch, bad inputs.

#![allow(clippy::unwrap_used)] // tests may panic on broken fixtures

use std::path::Path;
use std::process::Command;

use incflat_artifact::{geometry, mesh, read_artifact};

fn mesh_artifact(fixture: &str, out: &Path) {
    let status = Command::new(env!("CARGO_BIN_EXE_discrete-geometry"))
        .arg("--help")
        .output()
        .unwrap();
    assert!(status.status.success());
    // Build the MESH artifact through the library, as mesh-io's binary does.
    let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join(fixture)).unwrap();
    let (_, payload) = mesh_io::import(&read, fixture, &mesh_io::CleanOptions::default()).unwrap();
    let d = incflat_artifact::payload_digest(&payload).unwrap();
    let mut run = incflat_stage::Run::new("test", "0");
    run.set_mesh_digest(d);
    let prov = run.provenance(&incflat_stage::NoConfig {}).unwrap();
    incflat_artifact::write_artifact(out, &prov, &payload).unwrap();
}

fn run(mesh: &Path, out: &Path) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_discrete-geometry"))
        .arg("--mesh")
        .arg(mesh)
        .arg("--output")
        .arg(out)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn writes_geom_for_the_mesh_and_is_deterministic() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("mesh.art");
    mesh_artifact("double_torus.obj", &m);
    let (a, b) = (dir.path().join("a.art"), dir.path().join("b.art"));
    let (code, err) = run(&m, &a);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("genus=2"), "{err}");
    assert!(err.contains("gauss_bonnet_residual="), "{err}");
    assert_eq!(run(&m, &b).0, 0);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let g = read_artifact::<geometry::Geometry>(&a).unwrap();
    let mesh_art = read_artifact::<mesh::Mesh>(&m).unwrap();
    g.check_mesh(&mesh_art.payload_digest).unwrap();
    assert_eq!(g.payload.leftover_edges.len(), 4);
    assert_eq!(g.payload.generators.len(), 4);
    // The stored decisions load back and validate against the mesh.
    let loaded = mesh_io::from_artifact(&mesh_art.payload).unwrap();
    let stored = discrete_geometry::artifact::from_payload(&loaded.mesh, &g.payload).unwrap();
    assert_eq!(stored.tree_cotree.leftover().len(), 4);
}

#[test]
fn rejects_wrong_kind_and_damaged_input() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("mesh.art");
    mesh_artifact("torus.obj", &m);
    let g = dir.path().join("geometry.art");
    assert_eq!(run(&m, &g).0, 0);
    // A GEOM artifact where a MESH is expected.
    let out = dir.path().join("x.art");
    let (code, err) = run(&g, &out);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("wrong artifact kind: expected MESH, found GEOM"), "{err}");
    assert!(!out.exists());
    // A truncated MESH artifact.
    let bytes = std::fs::read(&m).unwrap();
    let t = dir.path().join("truncated.art");
    std::fs::write(&t, &bytes[..bytes.len() / 2]).unwrap();
    let (code, err) = run(&t, &out);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("truncated"), "{err}");
    assert!(!out.exists());
}
