//! The exported OBJ keeps the input file's vertex list: unused (dropped)
//! vertices come back at their input index, faces use the input's indices.

#![allow(clippy::unwrap_used)] // a test: panics are failures

use std::path::PathBuf;

use mesh_io::{input::read_path, write_obj::obj_of_mesh, CleanOptions};

fn fixture(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/meshes")
        .join(rel)
}

/// One distinct UV per corner.
fn corner_uvs(n_faces: usize) -> (Vec<[f64; 2]>, Vec<[u32; 3]>) {
    let uvs = (0..3 * n_faces).map(|i| [i as f64, 0.5]).collect();
    let face_uvs = (0..n_faces as u32).map(|f| [3 * f, 3 * f + 1, 3 * f + 2]).collect();
    (uvs, face_uvs)
}

fn write_and_read(obj: &str) -> mesh_io::RawMesh {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("out.obj");
    std::fs::write(&p, obj).unwrap();
    read_path(&p).unwrap().raw
}

#[test]
fn unused_vertices_are_restored_at_their_input_index() {
    let path = fixture("dirty/unreferenced_vertex.obj");
    let read = read_path(&path).unwrap();
    let (_, m) = mesh_io::import(&read, "unreferenced_vertex.obj", &CleanOptions::default()).unwrap();
    assert_eq!((m.positions.len(), read.raw.positions.len()), (4, 5));
    let (uvs, face_uvs) = corner_uvs(m.faces.len());
    let (text, restored) = obj_of_mesh(&m, &uvs, &face_uvs, "test");
    assert!(restored);
    let back = write_and_read(&text);
    assert_eq!(back.positions, read.raw.positions, "every input vertex, in input order");
    assert_eq!(back.polygons, read.raw.polygons, "the input's faces and indices");
    assert_eq!(text.lines().filter(|l| l.starts_with("vt ")).count(), 12);

    // A migrated v1 MESH does not know the dropped position: the mesh's own 4.
    let mut old = m.clone();
    old.other_input_positions.clear();
    let (text, restored) = obj_of_mesh(&old, &uvs, &face_uvs, "test");
    assert!(!restored);
    assert_eq!(write_and_read(&text).positions, m.positions);
}

#[test]
fn welded_duplicates_stay_as_unused_vertices() {
    // Two triangles of a square, each with its own copy of the diagonal.
    let path = fixture("dirty/duplicate_positions.obj");
    let read = read_path(&path).unwrap();
    let opts = CleanOptions {
        weld: true,
        ..Default::default()
    };
    let (_, m) = mesh_io::import(&read, "duplicate_positions.obj", &opts).unwrap();
    assert!(m.positions.len() < read.raw.positions.len());
    let (uvs, face_uvs) = corner_uvs(m.faces.len());
    let (text, restored) = obj_of_mesh(&m, &uvs, &face_uvs, "");
    assert!(restored);
    let back = write_and_read(&text);
    assert_eq!(
        back.positions, read.raw.positions,
        "the input's vertex list, duplicates included"
    );
    // Faces use the kept (smallest) input index of each welded group.
    for (f, poly) in m.faces.iter().zip(&back.polygons) {
        let want: Vec<u32> = f.iter().map(|&v| m.input_vertex[v as usize]).collect();
        assert_eq!(poly.iter().map(|&i| i as u32).collect::<Vec<_>>(), want);
    }
}

#[test]
fn a_non_finite_unused_vertex_falls_back_to_the_mesh_vertices() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("tri.obj");
    std::fs::write(&p, "v 0 0 0\nv 1 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 4\n").unwrap();
    let read = read_path(&p).unwrap();
    let (_, m) = mesh_io::import(&read, "tri.obj", &CleanOptions::default()).unwrap();
    assert!(m.other_input_positions.is_empty(), "no NaN in the artifact");
    assert!(m.input_vertices().is_none());
    let (uvs, face_uvs) = corner_uvs(1);
    let (text, restored) = obj_of_mesh(&m, &uvs, &face_uvs, "");
    assert!(!restored);
    assert!(!text.contains("nan") && !text.contains("NaN"), "{text}");
    assert_eq!(write_and_read(&text).positions.len(), 3);
}

/// `export-quads` of the golden cube's QUAD artifact: the OBJ has its 98
/// vertices, 96 quads with integer vt; the GLB two triangles per quad; the
/// map one source per vertex, each reproducing the vertex from its face.
#[test]
fn export_quads_writes_obj_glb_and_map() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/artifacts");
    let dir = tempfile::tempdir().unwrap();
    let (obj, glb, map) = (
        dir.path().join("q.obj"),
        dir.path().join("q.glb"),
        dir.path().join("q.json"),
    );
    mesh_io::stage::export_quads(&root.join("v1/cube.quads.art"), Some(&obj), Some(&glb), Some(&map)).unwrap();
    let text = std::fs::read_to_string(&obj).unwrap();
    let count = |p: &str| text.lines().filter(|l| l.starts_with(p)).count();
    assert_eq!((count("v "), count("f ")), (98, 96));
    assert!(text
        .lines()
        .filter(|l| l.starts_with("vt "))
        .all(|l| l.split_whitespace().skip(1).all(|t| t.parse::<i64>().is_ok())));
    assert!(text
        .lines()
        .filter(|l| l.starts_with("f "))
        .all(|l| l.split_whitespace().count() == 5));
    let b = std::fs::read(&glb).unwrap();
    let n = u32::from_le_bytes([b[12], b[13], b[14], b[15]]) as usize;
    let j: serde_json::Value = serde_json::from_slice(&b[20..20 + n]).unwrap();
    let counts: Vec<u64> = j["accessors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a["count"].as_u64().unwrap())
        .collect();
    assert_eq!(counts[2], 96 * 2 * 3, "{counts:?}");
    let m: serde_json::Value = serde_json::from_slice(&std::fs::read(&map).unwrap()).unwrap();
    let vs = m["vertices"].as_array().unwrap();
    assert_eq!(vs.len(), 98);
    let mesh = incflat_artifact::read_artifact::<incflat_artifact::mesh::Mesh>(&root.join("v2/cube.mesh.art"))
        .unwrap()
        .payload;
    let positions: Vec<[f64; 3]> = text
        .lines()
        .filter(|l| l.starts_with("v "))
        .map(|l| {
            let c: Vec<f64> = l.split_whitespace().skip(1).map(|t| t.parse().unwrap()).collect();
            [c[0], c[1], c[2]]
        })
        .collect();
    for (v, p) in vs.iter().zip(&positions) {
        let f = mesh.faces[v["face"].as_u64().unwrap() as usize];
        let bary: Vec<f64> = v["bary"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        for k in 0..3 {
            let x: f64 = (0..3).map(|i| bary[i] * mesh.positions[f[i] as usize][k]).sum();
            assert!((x - p[k]).abs() < 1e-12);
        }
    }
}
