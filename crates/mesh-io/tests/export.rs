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
