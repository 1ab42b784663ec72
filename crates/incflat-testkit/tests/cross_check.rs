//! Cross-check against the project's connectivity builder (`incflat_mesh::ManifoldMesh`):
//! clean fixtures build with the registered topology, topologically broken ones fail.

use incflat_mesh::{ManifoldMesh, TopologyError};
use incflat_testkit::{all_fixtures, clean_fixtures, Mesh};

fn build(m: &Mesh) -> Result<ManifoldMesh, TopologyError> {
    ManifoldMesh::new(m.positions.len(), &m.faces)
}

#[test]
fn clean_fixtures_have_registered_topology() {
    let entries = all_fixtures();
    for info in clean_fixtures() {
        let e = entries.iter().find(|e| e.name == info.name).expect("entry");
        let mesh = build(&e.mesh.triangulate_fan()).unwrap_or_else(|err| panic!("{}: {err}", info.file));
        let topo = mesh.component_topology();
        assert_eq!(topo.len(), info.components, "{}", info.file);
        assert_eq!(topo.iter().map(|t| t.genus).sum::<u32>(), info.genus, "{}", info.file);
        assert_eq!(
            topo.iter().map(|t| t.n_boundary_loops).sum::<usize>(),
            info.boundary_loops,
            "{}",
            info.file
        );
        assert_eq!(
            topo.iter().map(|t| t.euler_characteristic).sum::<i64>(),
            info.chi,
            "{}",
            info.file
        );
        assert_eq!(mesh.n_vertices(), info.vertices);
        assert_eq!(mesh.n_faces(), info.triangles);
    }
}

#[test]
fn topologically_broken_fixtures_are_rejected() {
    use TopologyError as E;
    let build_named = |name: &str| {
        let e = all_fixtures().into_iter().find(|e| e.name == name).expect("entry");
        build(&e.mesh.triangulate_fan())
    };
    assert!(matches!(build_named("moebius"), Err(E::InconsistentOrientation { .. })));
    assert!(matches!(build_named("nonmanifold_fan"), Err(E::NonManifoldEdge { .. })));
    assert!(matches!(
        build_named("unreferenced_vertex"),
        Err(E::UnreferencedVertex { .. })
    ));
    assert!(matches!(
        build_named("flipped_faces"),
        Err(E::InconsistentOrientation { .. })
    ));
    assert!(matches!(
        build_named("duplicate_face"),
        Err(E::NonManifoldEdge { .. } | E::InconsistentOrientation { .. })
    ));
    assert!(matches!(
        build_named("repeated_vertex_face"),
        Err(E::RepeatedVertex { .. })
    ));
    assert!(matches!(build_named("bowtie"), Err(E::NonManifoldVertex { .. })));
    // Geometric defects only: topology is fine.
    for name in ["zero_area_face", "nan_vertex"] {
        assert!(build_named(name).is_ok(), "{name}");
    }
    // Unwelded square: two separate triangles as indexed.
    assert_eq!(
        build_named("duplicate_positions")
            .expect("valid as indexed")
            .n_components(),
        2
    );
}
