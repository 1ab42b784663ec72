//! The `mesh-io` binary: exit codes, messages, atomic output, determinism.

#![allow(clippy::unwrap_used)] // tests may panic on broken fixtures

use std::path::{Path, PathBuf};
use std::process::Command;

use incflat_artifact::{mesh, read_artifact};

fn fixture(rel: &str) -> PathBuf {
    incflat_testkit::fixtures_dir().join(rel)
}

fn import(input: &Path, output: &Path, extra: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_mesh-io"))
        .arg("import")
        .args(extra)
        .arg(input)
        .arg("--output")
        .arg(output)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `mesh-io repair-map --mesh MESH FLAG JSON` (FLAG: `--output` or `-o`),
/// which must succeed; the JSON it wrote.
fn repair_map(mesh: &Path, json: &Path, flag: &str) -> serde_json::Value {
    let st = Command::new(env!("CARGO_BIN_EXE_mesh-io"))
        .args(["repair-map", "--mesh"])
        .arg(mesh)
        .arg(flag)
        .arg(json)
        .status()
        .unwrap();
    assert!(st.success());
    serde_json::from_slice(&std::fs::read(json).unwrap()).unwrap()
}

#[test]
fn import_writes_a_deterministic_mesh_artifact() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.art"), dir.path().join("b.art"));
    let (code, err) = import(&fixture("torus.obj"), &a, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("genus=1"), "{err}");
    assert_eq!(import(&fixture("torus.obj"), &b, &[]).0, 0);
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        "artifacts must be byte-identical"
    );
    let art = read_artifact::<mesh::Mesh>(&a).unwrap();
    assert_eq!(art.payload.positions.len(), 288);
    assert_eq!(art.payload.faces.len(), 576);
    assert_eq!(art.payload.components[0].genus, 1);
    assert_eq!(art.provenance.producer, "mesh-io");
    assert_eq!(art.provenance.mesh_digest, art.payload_digest);
    assert_eq!(art.provenance.config_json, r#"{"weld":false}"#);
    assert_eq!(
        art.provenance.inputs[0].name, "torus.obj",
        "only the base name, never a path"
    );
}

#[test]
fn invalid_input_exits_2_naming_the_element_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("dirty/moebius.obj", "not orientable", &["--strict"][..]),
        ("dirty/nonmanifold_fan.obj", "non-manifold", &["--strict"]),
        ("dirty/bowtie.obj", "vertex", &["--strict"]),
        ("dirty/nan_vertex.obj", "non-finite", &[]),
        ("dirty/zero_area_face.obj", "zero area", &["--reject-zero-area"]),
    ];
    for (rel, needle, extra) in cases {
        let out = dir.path().join("x.art");
        let (code, err) = import(&fixture(rel), &out, extra);
        assert_eq!(code, 2, "{rel}: {err}");
        assert!(err.starts_with("error: "), "{rel}: {err}");
        assert!(err.contains(needle), "{rel}: {err}");
        assert!(err.contains("line "), "{rel} must name the input line: {err}");
        assert!(!out.exists(), "{rel}: no output on error");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            0,
            "{rel}: no temporary left behind"
        );
    }
}

#[test]
fn zero_area_faces_are_reported_and_kept() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.art");
    let (code, err) = import(&fixture("dirty/zero_area_face.obj"), &out, &[]);
    assert_eq!(code, 0, "{err}");
    let art = read_artifact::<mesh::Mesh>(&out).unwrap();
    let f = art
        .payload
        .findings
        .iter()
        .find(|f| f.code == "zero-area-faces")
        .unwrap();
    assert_eq!((f.action.as_str(), f.count), ("reported", 1));
    assert!(f.examples[0].contains("line "), "{f:?}");
    assert_eq!(
        art.provenance.config_json, r#"{"weld":false}"#,
        "default config unchanged"
    );
}

#[test]
fn io_and_usage_errors_have_their_codes() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.art");
    let (code, err) = import(&dir.path().join("missing.obj"), &out, &[]);
    assert_eq!(code, 1, "{err}");
    let txt = dir.path().join("mesh.txt");
    std::fs::write(&txt, "v 0 0 0\n").unwrap();
    let (code, err) = import(&txt, &out, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(".obj, .off, .ply"), "{err}");
    let bad = dir.path().join("bad.obj");
    std::fs::write(&bad, "v 0 0 0\nv 1 0 0\nv 0 1 zero\nf 1 2 3\n").unwrap();
    let (code, err) = import(&bad, &out, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("line 3"), "{err}");
    assert!(!out.exists());
}

#[test]
fn weld_flag_merges_duplicates() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("w.art");
    let (code, err) = import(&fixture("dirty/duplicate_positions.obj"), &out, &["--weld"]);
    assert_eq!(code, 0, "{err}");
    let art = read_artifact::<mesh::Mesh>(&out).unwrap();
    assert_eq!(art.payload.positions.len(), 4);
    assert_eq!(art.payload.components.len(), 1);
    assert_eq!(art.provenance.config_json, r#"{"weld":true}"#);
}

#[test]
fn dirty_input_is_repaired_by_default_and_the_repair_map_names_the_copies() {
    let dir = tempfile::tempdir().unwrap();
    for (rel, line) in [
        ("dirty/moebius.obj", "non-orientable: 1 cut"),
        ("dirty/nonmanifold_fan.obj", "non-manifold-edges: 1 split"),
        ("dirty/bowtie.obj", "non-manifold-vertices: 1 split"),
    ] {
        let out = dir.path().join("x.art");
        let (code, err) = import(&fixture(rel), &out, &[]);
        assert_eq!(code, 0, "{rel}: {err}");
        assert!(err.contains(line), "{rel}: {err}");
        let m = read_artifact::<mesh::Mesh>(&out).unwrap().payload;
        let j = repair_map(&out, &dir.path().join("repair.json"), "--output");
        assert_eq!(j["identity"], false, "{rel}");
        // The OBJ lists the input's vertices, then one line per split copy, which
        // names the input vertex it was split from.
        let vs: Vec<u64> = j["vertices"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        let n = m.source.n_input_vertices as usize;
        let copies: Vec<usize> = (0..m.positions.len()).filter(|&v| m.is_split_copy(v)).collect();
        assert!(!copies.is_empty(), "{rel}");
        assert_eq!(vs.len(), n + copies.len(), "{rel}");
        assert!(vs[..n].iter().enumerate().all(|(i, &v)| v as usize == i), "{rel}");
        for (k, &c) in copies.iter().enumerate() {
            assert_eq!(vs[n + k], u64::from(m.input_vertex[c]), "{rel}");
        }
        assert_eq!(j["faces"].as_array().unwrap().len(), m.faces.len(), "{rel}");
    }
    // A clean mesh: the identity.
    let out = dir.path().join("t.art");
    assert_eq!(import(&fixture("torus.obj"), &out, &[]).0, 0);
    let j = repair_map(&out, &dir.path().join("t.json"), "-o");
    assert_eq!(j["identity"], true);
    assert_eq!(j["vertices"].as_array().unwrap().len(), 288);
}
