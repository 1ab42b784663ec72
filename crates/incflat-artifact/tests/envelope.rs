//! Format tests: every DTO round-trips, and each kind of damage gets its own error.

#![allow(clippy::unwrap_used)] // tests may panic on broken fixtures

use incflat_artifact::*;

fn sample_mesh() -> mesh::Mesh {
    mesh::v2::Mesh {
        source: mesh::v1::Source {
            file_name: "tet.obj".into(),
            format: "obj".into(),
            digest: sha256(b"tet"),
            n_input_vertices: 5,
            n_input_polygons: 4,
        },
        positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        faces: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
        input_vertex: vec![0, 1, 2, 4],
        vertex_of_input: vec![0, 1, 2, u32::MAX, 3],
        input_face: vec![0, 1, 2, 3],
        face_component: vec![0; 4],
        components: vec![mesh::v1::Component {
            n_vertices: 4,
            n_edges: 6,
            n_faces: 4,
            n_boundary_loops: 0,
            euler_characteristic: 2,
            genus: 0,
        }],
        findings: vec![mesh::v1::Finding {
            code: "unreferenced-vertices".into(),
            action: "dropped".into(),
            count: 1,
            examples: vec!["input vertex 3 (line 4)".into()],
        }],
        other_input_positions: vec![[7.0, 8.0, 9.0]],
    }
}

fn sample_geometry() -> geometry::Geometry {
    geometry::v1::Geometry {
        components: vec![],
        primal_parent: vec![u32::MAX, 0, 2],
        dual_parent: vec![u32::MAX, 1],
        leftover_edges: vec![3],
        boundary_loops: vec![geometry::v1::BoundaryLoop {
            component: 0,
            vertices: vec![0, 1, 2],
        }],
        generators: vec![geometry::v1::Generator {
            component: 0,
            kind: 0,
            index: 3,
            faces: vec![0, 1],
        }],
    }
}

fn prov(mesh_digest: Digest) -> Provenance {
    Provenance {
        producer: "test".into(),
        producer_version: "0.0.0".into(),
        config_json: "{}".into(),
        inputs: vec![ProvenanceInput {
            role: "source".into(),
            kind: "FILE".into(),
            name: "tet.obj".into(),
            digest: [7; 32],
        }],
        mesh_digest,
        diagnostics: vec!["one note".into()],
    }
}

fn encoded() -> (Vec<u8>, mesh::Mesh) {
    let m = sample_mesh();
    let d = payload_digest(&m).unwrap();
    (encode(&prov(d), &m).unwrap(), m)
}

#[test]
fn dtos_round_trip_and_encoding_is_deterministic() {
    let (bytes, m) = encoded();
    let a = decode::<mesh::Mesh>(&bytes).unwrap();
    assert_eq!(a.payload, m);
    assert_eq!(a.provenance, prov(payload_digest(&m).unwrap()));
    assert_eq!(a.payload_digest, payload_digest(&m).unwrap());
    assert_eq!(encoded().0, bytes, "same input must give identical bytes");
    assert_eq!(&bytes[0..4], b"IFLA");
    assert_eq!(&bytes[6..10], b"MESH");

    let g = sample_geometry();
    let gb = encode(&prov([1; 32]), &g).unwrap();
    assert_eq!(decode::<geometry::Geometry>(&gb).unwrap().payload, g);
}

#[test]
fn damaged_artifacts_get_their_own_errors() {
    let (bytes, _) = encoded();

    let mut b = bytes.clone();
    b[0] = b'X';
    assert!(matches!(decode::<mesh::Mesh>(&b), Err(ArtifactError::BadMagic { .. })));

    assert!(matches!(
        decode::<geometry::Geometry>(&bytes),
        Err(ArtifactError::WrongKind { .. })
    ));

    // Changing header bytes also breaks the checksum, but header checks come first.
    let mut b = bytes.clone();
    b[10] = 9;
    match decode::<mesh::Mesh>(&b) {
        Err(ArtifactError::ChecksumMismatch { .. }) => {} // checksum is verified before the schema
        other => panic!("expected checksum error first, got {other:?}"),
    }
    let mut b = bytes.clone();
    b[14] = 1;
    assert!(matches!(
        decode::<mesh::Mesh>(&b),
        Err(ArtifactError::ReservedNonZero { index: 14, value: 1 })
    ));
    let mut b = bytes.clone();
    b[12] = 7;
    assert!(matches!(
        decode::<mesh::Mesh>(&b),
        Err(ArtifactError::UnknownCodec { found: 7 })
    ));
    let mut b = bytes.clone();
    b[4] = 2;
    assert!(matches!(
        decode::<mesh::Mesh>(&b),
        Err(ArtifactError::UnsupportedEnvelope { found: 2 })
    ));

    let mut b = bytes.clone();
    let mid = b.len() / 2;
    b[mid] ^= 0x40;
    assert!(matches!(
        decode::<mesh::Mesh>(&b),
        Err(ArtifactError::ChecksumMismatch { .. })
    ));

    for cut in [3, 15, 20, bytes.len() / 2, bytes.len() - 1] {
        let e = decode::<mesh::Mesh>(&bytes[..cut]).unwrap_err();
        assert!(
            matches!(e, ArtifactError::Truncated { .. } | ArtifactError::BadMagic { .. }),
            "cut {cut}: {e}"
        );
    }
    let mut b = bytes.clone();
    b.push(0);
    assert!(matches!(
        decode::<mesh::Mesh>(&b),
        Err(ArtifactError::TrailingBytes { extra: 1 })
    ));
}

#[test]
fn unsupported_schema_is_named() {
    // A well-formed envelope (valid checksum) carrying a future schema version.
    let (bytes, _) = encoded();
    let env = read_envelope(&bytes).unwrap();
    let prov_bytes = codec::encode(&env.provenance).unwrap();
    let mut out = Vec::new();
    out.extend_from_slice(&bytes[..10]);
    out.extend_from_slice(&99u16.to_le_bytes());
    out.extend_from_slice(&bytes[12..16]);
    out.extend_from_slice(&(prov_bytes.len() as u64).to_le_bytes());
    out.extend_from_slice(&prov_bytes);
    out.extend_from_slice(&(env.payload.len() as u64).to_le_bytes());
    out.extend_from_slice(env.payload);
    let sum = sha256(&out);
    out.extend_from_slice(&sum);
    match decode::<mesh::Mesh>(&out) {
        Err(ArtifactError::UnsupportedSchema {
            found: 99, supported, ..
        }) => assert_eq!(supported, vec![1, 2]),
        other => panic!("{other:?}"),
    }
}

#[test]
fn mesh_mismatch_is_detected() {
    let g = sample_geometry();
    let a = decode::<geometry::Geometry>(&encode(&prov([1; 32]), &g).unwrap()).unwrap();
    assert!(a.check_mesh(&[1; 32]).is_ok());
    let e = a.check_mesh(&[2; 32]).unwrap_err();
    assert!(matches!(e, ArtifactError::MeshMismatch { .. }));
    assert!(e.to_string().contains("mesh mismatch"));
}

#[test]
fn atomic_write_leaves_no_temporary_and_replaces() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("mesh.art");
    let (bytes, m) = encoded();
    write_atomic(&p, &bytes).unwrap();
    write_atomic(&p, &bytes).unwrap();
    assert_eq!(read_artifact::<mesh::Mesh>(&p).unwrap().payload, m);
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
    // Writing into a missing folder fails cleanly and creates nothing.
    let bad = dir.path().join("missing").join("x.art");
    assert!(matches!(write_atomic(&bad, &bytes), Err(ArtifactError::Io { .. })));
    assert!(!bad.exists());
}
