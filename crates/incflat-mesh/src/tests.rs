use crate::*;

fn tetra() -> Vec<[u32; 3]> {
    vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]
}

/// An n x m grid on a torus: (i, j) -> i * m + j.
fn torus(n: u32, m: u32) -> Vec<[u32; 3]> {
    let id = |i: u32, j: u32| (i % n) * m + (j % m);
    let mut f = Vec::new();
    for i in 0..n {
        for j in 0..m {
            f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    f
}

#[test]
fn tetrahedron_is_closed_genus_zero() {
    let m = ManifoldMesh::new(4, &tetra()).unwrap();
    assert_eq!((m.n_vertices(), m.n_edges(), m.n_faces()), (4, 6, 4));
    assert!(m.boundary_loops().is_empty());
    let t = m.component_topology();
    assert_eq!(t.len(), 1);
    assert_eq!((t[0].euler_characteristic, t[0].genus), (2, 0));
    for v in m.vertices() {
        assert_eq!(m.vertex_degree(v), 3);
        assert!(!m.is_boundary_vertex(v));
        for h in m.outgoing(v) {
            assert_eq!(m.tail(h), v);
        }
    }
    for h in m.halfedges() {
        assert_eq!(m.tip(h), m.tail(m.next(h)));
        assert_eq!(m.next(m.prev(h)), h);
        assert_eq!(m.tail(h.twin()), m.tip(h));
    }
}

#[test]
fn torus_grid_has_genus_one() {
    let m = ManifoldMesh::new(20, &torus(4, 5)).unwrap();
    let t = m.component_topology();
    assert_eq!(
        (t[0].euler_characteristic, t[0].genus, t[0].n_boundary_loops),
        (0, 1, 0)
    );
    assert_eq!(m.n_edges(), 60);
}

#[test]
fn fan_disk_boundary_walks_counter_clockwise() {
    // Centre 0, rim 1..=5 counter-clockwise.
    let faces: Vec<[u32; 3]> = (0..5).map(|i| [0, 1 + i, 1 + (i + 1) % 5]).collect();
    let m = ManifoldMesh::new(6, &faces).unwrap();
    let loops = m.boundary_loops();
    assert_eq!(loops.len(), 1);
    let verts: Vec<u32> = loops[0].iter().map(|&h| m.tail(h).0).collect();
    // A CCW walk of the rim in some rotation.
    let start = verts.iter().position(|&v| v == 1).unwrap();
    let mut rot = verts.clone();
    rot.rotate_left(start);
    assert_eq!(rot, vec![1, 2, 3, 4, 5]);
    for &h in &loops[0] {
        assert!(m.face(h).is_some());
        assert!(m.face(h.twin()).is_none());
    }
    assert!(!m.is_boundary_vertex(VertexId(0)));
    assert_eq!(m.vertex_degree(VertexId(0)), 5);
    // Rim vertex: 2 faces + the boundary halfedge; last outgoing has no face.
    let out: Vec<HalfedgeId> = m.outgoing(VertexId(1)).collect();
    assert_eq!(out.len(), 3);
    assert!(m.face(out[0]).is_some() && m.face(*out.last().unwrap()).is_none());
    let t = m.component_topology()[0];
    assert_eq!((t.euler_characteristic, t.genus, t.n_boundary_loops), (1, 0, 1));
}

#[test]
fn errors_name_the_element() {
    assert_eq!(ManifoldMesh::new(3, &[]).unwrap_err(), TopologyError::Empty);
    assert!(matches!(
        ManifoldMesh::new(3, &[[0, 1, 3]]).unwrap_err(),
        TopologyError::VertexOutOfRange {
            face: FaceId(0),
            vertex: 3,
            ..
        }
    ));
    assert!(matches!(
        ManifoldMesh::new(3, &[[0, 1, 1]]).unwrap_err(),
        TopologyError::RepeatedVertex {
            face: FaceId(0),
            vertex: VertexId(1)
        }
    ));
    let fan3 = [[0, 1, 2], [1, 0, 3], [0, 1, 4]];
    match ManifoldMesh::new(5, &fan3).unwrap_err() {
        TopologyError::NonManifoldEdge { a, b, faces } => {
            assert_eq!((a, b), (VertexId(0), VertexId(1)));
            assert_eq!(faces.len(), 3);
        }
        e => panic!("unexpected {e}"),
    }
    assert!(matches!(
        ManifoldMesh::new(4, &[[0, 1, 2], [0, 1, 3]]).unwrap_err(),
        TopologyError::InconsistentOrientation {
            f0: FaceId(0),
            f1: FaceId(1),
            ..
        }
    ));
    // Bowtie: two triangles touching at vertex 0.
    assert!(matches!(
        ManifoldMesh::new(5, &[[0, 1, 2], [0, 3, 4]]).unwrap_err(),
        TopologyError::NonManifoldVertex {
            vertex: VertexId(0),
            ..
        }
    ));
    // Two tetrahedra sharing vertex 0 (closed fans).
    let mut two: Vec<[u32; 3]> = tetra();
    two.extend(tetra().iter().map(|f| f.map(|v| if v == 0 { 0 } else { v + 3 })));
    assert!(matches!(
        ManifoldMesh::new(7, &two).unwrap_err(),
        TopologyError::NonManifoldVertex {
            vertex: VertexId(0),
            ..
        }
    ));
    assert!(matches!(
        ManifoldMesh::new(5, &tetra()).unwrap_err(),
        TopologyError::UnreferencedVertex { vertex: VertexId(4) }
    ));
}

#[test]
fn components_are_separate() {
    let mut f = tetra();
    f.extend(tetra().iter().map(|t| t.map(|v| v + 4)));
    let m = ManifoldMesh::new(8, &f).unwrap();
    assert_eq!(m.n_components(), 2);
    assert_eq!(m.face_component(FaceId(5)), ComponentId(1));
    assert_eq!(m.vertex_component(VertexId(2)), ComponentId(0));
    let t = m.component_topology();
    assert_eq!(t.iter().map(|c| c.euler_characteristic).sum::<i64>(), 4);
}

#[test]
fn edge_numbering_follows_face_order() {
    let m = ManifoldMesh::new(4, &tetra()).unwrap();
    // Face 0 = [0, 2, 1] introduces edges 0, 1, 2 in halfedge order.
    assert_eq!(m.edge_vertices(EdgeId(0)), [VertexId(0), VertexId(2)]);
    assert_eq!(m.edge_vertices(EdgeId(1)), [VertexId(2), VertexId(1)]);
    assert_eq!(
        m.face_halfedges(FaceId(0)),
        [HalfedgeId(0), HalfedgeId(2), HalfedgeId(4)]
    );
}
