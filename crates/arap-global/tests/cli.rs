//! The `arap-global` binary: the PARM artifact, determinism, mismatched and
//! invalid inputs rejected without output.

#![allow(clippy::unwrap_used)] // a test: panics are failures

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use incflat_artifact::{param::Param, read_artifact};
use incflat_mesh::VertexId;

/// MESH, CONE and XFLD artifacts of a fixture (cones: the exact corners).
fn inputs(fixture: &str, dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join(fixture)).unwrap();
    let (c, mesh_payload) = mesh_io::import(&read, fixture, &mesh_io::CleanOptions::default()).unwrap();
    let digest = incflat_artifact::payload_digest(&mesh_payload).unwrap();
    let mut run = incflat_stage::Run::new("test", "0");
    run.set_mesh_digest(digest);
    let prov = run.provenance(&incflat_stage::NoConfig {}).unwrap();
    let m = dir.join(format!("{fixture}.mesh.art"));
    incflat_artifact::write_artifact(&m, &prov, &mesh_payload).unwrap();
    let p = incflat_mesh::VertexData::from_vec(c.positions.clone());
    let cones: Vec<(VertexId, i32)> = common::exact_cones(&c.mesh, &p);
    let (_, gens) = discrete_geometry::artifact::compute(&c.mesh, &p).unwrap();
    let r = cone_round::metric_for_cones(&c.mesh, &p, &cones, &cone_round::RoundConfig::default()).unwrap();
    let (loops, _) = cone_round::round_loops(&c.mesh, &p, &r.phi, &gens).unwrap();
    let k = dir.join(format!("{fixture}.cones.art"));
    incflat_artifact::write_artifact(&k, &prov, &cone_round::artifact::to_payload("test", &r, &loops)).unwrap();
    let s = common::setup(&c.mesh, &p, cones);
    let field = cross_field::CrossField {
        theta: s.theta.clone(),
        energy: 0.0,
    };
    let f = dir.join(format!("{fixture}.field.art"));
    let payload = cross_field::artifact::to_payload(&c.mesh, &s.seams, &s.chains, &field);
    incflat_artifact::write_artifact(&f, &prov, &payload).unwrap();
    (m, k, f)
}

fn run(m: &Path, k: &Path, f: &Path, out: &Path, config: Option<&Path>) -> (i32, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_arap-global"));
    cmd.args(["--mesh".as_ref(), m.as_os_str(), "--cones".as_ref(), k.as_os_str()])
        .args(["--field".as_ref(), f.as_os_str(), "-o".as_ref(), out.as_os_str()]);
    if let Some(c) = config {
        cmd.args(["--config".as_ref(), c.as_os_str()]);
    }
    let o = cmd.output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn writes_a_deterministic_parametrization() {
    let dir = tempfile::tempdir().unwrap();
    let (m, k, f) = inputs("cube.obj", dir.path());
    let (a, b) = (dir.path().join("a.art"), dir.path().join("b.art"));
    let (code, err) = run(&m, &k, &f, &a, None);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("distortion mean"), "{err}");
    assert_eq!(run(&m, &k, &f, &b, None).0, 0);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let p = read_artifact::<Param>(&a).unwrap().payload;
    assert_eq!(p.corner_uv.len(), 3 * 192);
    assert_eq!(p.distortion.len(), 192);
    assert_eq!(p.init, "cross-field");
    assert!(p.metrics.max_distortion < 1e-9);
    assert_eq!(p.metrics.n_cones, 8);
    assert!(p.corner_uv.iter().all(|&w| (w as usize) < p.uvs.len()));
}

#[test]
fn lscm_config_and_invalid_configs() {
    let dir = tempfile::tempdir().unwrap();
    let (m, k, f) = inputs("cube.obj", dir.path());
    let cfg = dir.path().join("lscm.toml");
    std::fs::write(&cfg, "init = \"lscm\"\ntolerance = 1e-10\nmax_iterations = 50\n").unwrap();
    let out = dir.path().join("l.art");
    let (code, err) = run(&m, &k, &f, &out, Some(&cfg));
    assert_eq!(code, 0, "{err}");
    assert_eq!(read_artifact::<Param>(&out).unwrap().payload.init, "lscm");
    for bad in ["init = \"newton\"\n", "tolerance = -1.0\n", "max_iter = 3\n"] {
        std::fs::write(&cfg, bad).unwrap();
        let out = dir.path().join("bad.art");
        let (code, err) = run(&m, &k, &f, &out, Some(&cfg));
        assert_eq!(code, 2, "{bad}: {err}");
        assert!(!out.exists());
    }
}

#[test]
fn rejects_another_meshes_artifacts() {
    let dir = tempfile::tempdir().unwrap();
    let (m, k, f) = inputs("cube.obj", dir.path());
    let (_, k2, f2) = inputs("double_torus.obj", dir.path());
    for (kk, ff) in [(&k2, &f), (&k, &f2)] {
        let out = dir.path().join("x.art");
        let (code, err) = run(&m, kk, ff, &out, None);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("mesh mismatch"), "{err}");
        assert!(!out.exists());
    }
}

#[test]
fn rejects_inconsistent_seam_rotations_naming_the_element() {
    let dir = tempfile::tempdir().unwrap();
    let (m, k, f) = inputs("cube.obj", dir.path());
    let mut art = read_artifact::<incflat_artifact::field::Field>(&f).unwrap();
    art.payload.seam_k[0] = (art.payload.seam_k[0] + 1) % 4;
    let bad = dir.path().join("bad.field.art");
    incflat_artifact::write_artifact(&bad, &art.provenance, &art.payload).unwrap();
    let out = dir.path().join("x.art");
    // Written by our cross-field: an inconsistency between our stages, a bug
    // of ours (exit 1), never the user's invalid input.
    art.provenance.producer = "cross-field".into();
    incflat_artifact::write_artifact(&bad, &art.provenance, &art.payload).unwrap();
    let (code, err) = run(&m, &k, &bad, &out, None);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("seam chain") || err.contains("around v"), "{err}");
    assert!(err.contains("not a problem with your input"), "{err}");
    assert!(!out.exists());
    // Written by another program (a swapped-in stage): its invalid input (exit 2).
    art.provenance.producer = "my-field-tool".into();
    incflat_artifact::write_artifact(&bad, &art.provenance, &art.payload).unwrap();
    let (code, err) = run(&m, &k, &bad, &out, None);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("written by `my-field-tool`"), "{err}");
    assert!(err.contains("seam chain") || err.contains("around v"), "{err}");
    assert!(!out.exists());
}
