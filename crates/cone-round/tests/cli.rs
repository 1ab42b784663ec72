//! The `cone-round` binary: rounding and import write the same CONE artifact;
//! bad cone files exit 2 naming the line; nothing is written on error.

#![allow(clippy::unwrap_used)] // a test: panics are failures

use std::path::{Path, PathBuf};
use std::process::Command;

use incflat_artifact::{cones::Cones, read_artifact};
use incflat_mesh::VertexData;

/// MESH, GEOM and CAND artifacts of a fixture, through the libraries.
fn inputs(fixture: &str, dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join(fixture)).unwrap();
    let (c, mesh_payload) = mesh_io::import(&read, fixture, &mesh_io::CleanOptions::default()).unwrap();
    let digest = incflat_artifact::payload_digest(&mesh_payload).unwrap();
    let mut run = incflat_stage::Run::new("test", "0");
    run.set_mesh_digest(digest);
    let prov = run.provenance(&incflat_stage::NoConfig {}).unwrap();
    let m = dir.join("mesh.art");
    incflat_artifact::write_artifact(&m, &prov, &mesh_payload).unwrap();
    let positions = VertexData::from_vec(c.positions.clone());
    let (geom_payload, _) = discrete_geometry::artifact::compute(&c.mesh, &positions).unwrap();
    let g = dir.join("geometry.art");
    incflat_artifact::write_artifact(&g, &prov, &geom_payload).unwrap();
    let f = cone_flatten::flatten(&c.mesh, &positions, &cone_flatten::FlattenConfig::default()).unwrap();
    let k = dir.join("candidates.art");
    incflat_artifact::write_artifact(&k, &prov, &cone_flatten::artifact::to_payload(&f)).unwrap();
    (m, g, k)
}

fn run(args: &[&std::ffi::OsStr]) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_cone-round"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// `cone-round import` of `cones` for the MESH `m` and GEOM `g`, into `out`.
fn import(m: &Path, g: &Path, cones: &Path, out: &Path) -> (i32, String) {
    run(&[
        "import".as_ref(),
        "--mesh".as_ref(),
        m.as_os_str(),
        "--geometry".as_ref(),
        g.as_os_str(),
        "--cones".as_ref(),
        cones.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ])
}

/// `cone-round round` of the CAND `k` for the MESH `m` and GEOM `g`, into `out`.
fn round(m: &Path, g: &Path, k: &Path, out: &Path) -> (i32, String) {
    run(&[
        "round".as_ref(),
        "--mesh".as_ref(),
        m.as_os_str(),
        "--geometry".as_ref(),
        g.as_os_str(),
        "--candidates".as_ref(),
        k.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ])
}

#[test]
fn round_and_import_give_the_same_cones_on_the_cube() {
    let dir = tempfile::tempdir().unwrap();
    let (m, g, k) = inputs("cube.obj", dir.path());
    let (a, b) = (dir.path().join("a.art"), dir.path().join("b.art"));
    let (code, err) = round(&m, &g, &k, &a);
    assert_eq!(code, 0, "{err}");
    let json = incflat_testkit::fixtures_dir().join("../cones/cube.cones.json");
    let (code, err) = import(&m, &g, &json, &b);
    assert_eq!(code, 0, "{err}");
    let (ra, rb) = (read_artifact::<Cones>(&a).unwrap(), read_artifact::<Cones>(&b).unwrap());
    assert_eq!(ra.payload.cones, rb.payload.cones);
    assert_eq!(ra.payload.cones.len(), 8);
    assert_eq!(ra.payload.origin, "rounding");
    assert!(rb.payload.origin.starts_with("import:"), "{}", rb.payload.origin);
    assert_eq!(rb.provenance.inputs.last().unwrap().name, "cube.cones.json");
}

#[test]
fn bad_cone_files_exit_2_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let (m, g, _) = inputs("cube.obj", dir.path());
    let out = dir.path().join("x.art");
    let cases: [(&str, &str, &str); 3] = [
        ("bad.sings", "4 2\n0 1\n4-1\n", "line 3"),
        ("range.sings", "4 1\n500 1\n", "500"),
        (
            "gb.json",
            r#"{"format": "incflat-cones", "version": 1, "cones": [[0, 1]]}"#,
            "Gauss-Bonnet",
        ),
    ];
    for (name, text, needle) in cases {
        let f = dir.path().join(name);
        std::fs::write(&f, text).unwrap();
        let (code, err) = import(&m, &g, &f, &out);
        assert_eq!(code, 2, "{name}: {err}");
        assert!(err.contains(needle), "{name}: {err}");
        assert!(!out.exists(), "{name}: nothing may be written");
    }
    let f = dir.path().join("cones.txt");
    std::fs::write(&f, "0 1\n").unwrap();
    let (code, err) = import(&m, &g, &f, &out);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("cannot tell the format"), "{err}");
}

/// `cone-round export` writes our JSON cone format; importing it gives the same
/// cones; a CONE artifact of another mesh exits 2 and writes nothing.
#[test]
fn export_round_trips_through_import() {
    let dir = tempfile::tempdir().unwrap();
    let (m, g, k) = inputs("torus.obj", dir.path());
    let a = dir.path().join("a.art");
    let (code, err) = round(&m, &g, &k, &a);
    assert_eq!(code, 0, "{err}");
    let json = dir.path().join("torus.cones.json");
    let export = |cones: &Path, mesh: &Path, out: &Path| {
        run(&[
            "export".as_ref(),
            "--mesh".as_ref(),
            mesh.as_os_str(),
            "--cones".as_ref(),
            cones.as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
        ])
    };
    let (code, err) = export(&a, &m, &json);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&json).unwrap();
    let rounded = read_artifact::<Cones>(&a).unwrap();
    let n = rounded.payload.cones.len();
    assert!(n >= 2, "the torus fixture has cones: {n}");
    let b = dir.path().join("b.art");
    let (code, err) = import(&m, &g, &json, &b);
    assert_eq!(code, 0, "{err}\n{text}");
    let imported = read_artifact::<Cones>(&b).unwrap();
    assert_eq!(imported.payload.cones, rounded.payload.cones);
    // Another mesh's artifact: a digest mismatch, exit 2, no file.
    let other = tempfile::tempdir().unwrap();
    let (m2, _, _) = inputs("cube.obj", other.path());
    let bad = dir.path().join("bad.json");
    let (code, err) = export(&a, &m2, &bad);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("cones"), "{err}");
    assert!(!bad.exists());
}
