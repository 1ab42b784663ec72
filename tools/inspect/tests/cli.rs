//! `incflat-inspect` on real artifacts: text, JSON, and damaged files.

#![allow(clippy::unwrap_used)] // a test: panics are failures

use std::process::Command;

use incflat_artifact::{mesh, payload_digest, write_artifact, Provenance};

fn sample(dir: &std::path::Path) -> std::path::PathBuf {
    let m = mesh::v2::Mesh {
        source: mesh::v1::Source {
            file_name: "tri.obj".into(),
            format: "obj".into(),
            digest: [3; 32],
            n_input_vertices: 3,
            n_input_polygons: 1,
        },
        positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        faces: vec![[0, 1, 2]],
        input_vertex: vec![0, 1, 2],
        vertex_of_input: vec![0, 1, 2],
        input_face: vec![0],
        face_component: vec![0],
        components: vec![mesh::v1::Component {
            n_vertices: 3,
            n_edges: 3,
            n_faces: 1,
            n_boundary_loops: 1,
            euler_characteristic: 1,
            genus: 0,
        }],
        findings: vec![],
        other_input_positions: vec![],
    };
    let prov = Provenance {
        producer: "mesh-io".into(),
        producer_version: "0.1.0".into(),
        config_json: r#"{"weld":false}"#.into(),
        inputs: vec![],
        mesh_digest: payload_digest(&m).unwrap(),
        diagnostics: vec!["a note".into()],
    };
    let p = dir.join("mesh.art");
    write_artifact(&p, &prov, &m).unwrap();
    p
}

fn inspect(args: &[&std::ffi::OsStr]) -> (i32, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_incflat-inspect"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn prints_header_provenance_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let p = sample(dir.path());
    let (code, out, err) = inspect(&[p.as_os_str()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("MESH artifact, schema v2"), "{out}");
    assert!(out.contains("producer    mesh-io 0.1.0"), "{out}");
    assert!(out.contains("diagnostic  a note"), "{out}");
    assert!(out.contains("faces       1"), "{out}");

    let (code, out, _) = inspect(&[std::ffi::OsStr::new("--json"), p.as_os_str()]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["header"]["kind"], "MESH");
    assert_eq!(v["header"]["schema_version"], 2);
    assert_eq!(v["provenance"]["config"]["weld"], false);
    assert_eq!(v["summary"]["vertices"], 3);
    assert_eq!(v["summary"]["components"][0]["boundary_loops"], 1);
}

#[test]
fn damaged_files_exit_2_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let p = sample(dir.path());
    let mut bytes = std::fs::read(&p).unwrap();
    let n = bytes.len();
    bytes[n - 40] ^= 1;
    let bad = dir.path().join("bad.art");
    std::fs::write(&bad, &bytes).unwrap();
    let (code, _, err) = inspect(&[bad.as_os_str()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("checksum mismatch"), "{err}");
    let not = dir.path().join("not.art");
    std::fs::write(&not, b"hello world, not an artifact").unwrap();
    let (code, _, err) = inspect(&[not.as_os_str()]);
    assert_eq!(code, 2);
    assert!(err.contains("not an incflat artifact"), "{err}");
    let (code, _, _) = inspect(&[dir.path().join("missing.art").as_os_str()]);
    assert_eq!(code, 1);
}
