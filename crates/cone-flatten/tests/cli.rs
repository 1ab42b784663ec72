//! The `cone-flatten` binary: artifact chain, determinism, mesh mismatch, config.

#![allow(clippy::unwrap_used)] // a test: panics are failures

use std::path::{Path, PathBuf};
use std::process::Command;

use incflat_artifact::{candidates::Candidates, read_artifact};
use incflat_mesh::VertexData;

/// Writes the MESH and GEOM artifacts of a fixture through the libraries.
fn inputs(fixture: &str, dir: &Path) -> (PathBuf, PathBuf) {
    let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join(fixture)).unwrap();
    let (c, mesh_payload) = mesh_io::import(&read, fixture, &mesh_io::CleanOptions::default()).unwrap();
    let digest = incflat_artifact::payload_digest(&mesh_payload).unwrap();
    let mut run = incflat_stage::Run::new("test", "0");
    run.set_mesh_digest(digest);
    let prov = run.provenance(&incflat_stage::NoConfig {}).unwrap();
    let m = dir.join(format!("{fixture}.mesh.art"));
    incflat_artifact::write_artifact(&m, &prov, &mesh_payload).unwrap();
    let positions = VertexData::from_vec(c.positions.clone());
    let (geom_payload, _) = discrete_geometry::artifact::compute(&c.mesh, &positions).unwrap();
    let g = dir.join(format!("{fixture}.geom.art"));
    incflat_artifact::write_artifact(&g, &prov, &geom_payload).unwrap();
    (m, g)
}

fn run(args: &[&std::ffi::OsStr]) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_cone-flatten"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn writes_deterministic_candidates_and_stats() {
    let dir = tempfile::tempdir().unwrap();
    let (m, g) = inputs("cube.obj", dir.path());
    let (a, b, st) = (
        dir.path().join("a.art"),
        dir.path().join("b.art"),
        dir.path().join("s.json"),
    );
    let base = [m.as_os_str(), g.as_os_str()];
    let (code, err) = run(&[
        "--mesh".as_ref(),
        base[0],
        "--geometry".as_ref(),
        base[1],
        "-o".as_ref(),
        a.as_os_str(),
        "--stats".as_ref(),
        st.as_os_str(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("8 candidates"), "{err}");
    let (code, _) = run(&[
        "--mesh".as_ref(),
        base[0],
        "--geometry".as_ref(),
        base[1],
        "-o".as_ref(),
        b.as_os_str(),
    ]);
    assert_eq!(code, 0);
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        "artifacts must be byte-identical"
    );
    let art = read_artifact::<Candidates>(&a).unwrap();
    assert_eq!(art.payload.candidates.len(), 8);
    assert!(
        art.provenance.config_json.contains("\"dipole_rule\":true"),
        "{}",
        art.provenance.config_json
    );
    let stats: serde_json::Value = serde_json::from_slice(&std::fs::read(&st).unwrap()).unwrap();
    assert_eq!(stats["solves"].as_u64().unwrap() as usize, art.payload.history.len());
}

#[test]
fn mismatched_geometry_and_bad_config_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let (m, _) = inputs("cube.obj", dir.path());
    let (_, g_other) = inputs("torus.obj", dir.path());
    let out = dir.path().join("x.art");
    let (code, err) = run(&[
        "--mesh".as_ref(),
        m.as_os_str(),
        "--geometry".as_ref(),
        g_other.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("mesh mismatch"), "{err}");
    assert!(!out.exists());
    let (_, g) = inputs("cube.obj", dir.path());
    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, "incremnt = 0.1\n").unwrap();
    let (code, err) = run(&[
        "--mesh".as_ref(),
        m.as_os_str(),
        "--geometry".as_ref(),
        g.as_os_str(),
        "--config".as_ref(),
        cfg.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("incremnt"), "{err}");
    assert!(!out.exists());
}

#[test]
fn literal_flag_is_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let (m, g) = inputs("double_torus.obj", dir.path());
    let out = dir.path().join("lit.art");
    let (code, err) = run(&[
        "--mesh".as_ref(),
        m.as_os_str(),
        "--geometry".as_ref(),
        g.as_os_str(),
        "--literal".as_ref(),
        "--solver".as_ref(),
        "naive".as_ref(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(code, 0, "{err}");
    let art = read_artifact::<Candidates>(&out).unwrap();
    assert!(art.provenance.config_json.contains("\"dipole_rule\":false"));
    assert!(art.provenance.config_json.contains("\"solver\":\"naive\""));
    assert_eq!(art.payload.candidates.len(), 24);
}
