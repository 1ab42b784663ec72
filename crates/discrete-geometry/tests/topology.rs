//! Tree-cotree, generator loops and cut graph on the synthetic test meshes.
#![allow(clippy::unwrap_used)]

mod common;

use common::check::check_topology;
use common::*;
use discrete_geometry::*;
use incflat_mesh::{EdgeData, FaceId, VertexData};

#[test]
fn topology_of_synthetic_meshes() {
    for t in test_meshes() {
        let g = Geometry::new(&t.mesh, &t.pos).unwrap();
        check_topology(&t.name, &t.mesh, g.edge_lengths());
        // Unit lengths: many ties, still valid.
        let unit = EdgeData::from_elem(1.0, t.mesh.n_edges());
        check_topology(&format!("{} (unit lengths)", t.name), &t.mesh, &unit);
    }
}

#[test]
fn face_chain_checker_rejects_bad_chains() {
    let t = build("disk", disk(3), vec![(0, 1)]);
    let m = &t.mesh;
    assert!(matches!(check_face_chain(m, &[]), Err(ChainError::TooShort { len: 0 })));
    assert!(matches!(
        check_face_chain(m, &[FaceId(0)]),
        Err(ChainError::TooShort { len: 1 })
    ));
    assert!(matches!(
        check_face_chain(m, &[FaceId(0), FaceId(999)]),
        Err(ChainError::FaceOutOfRange { .. })
    ));
    assert!(matches!(
        check_face_chain(m, &[FaceId(0), FaceId(0)]),
        Err(ChainError::NotAdjacent { .. })
    ));
    // Two neighbours form a (degenerate) chain; a far face breaks it.
    let n = m.face_neighbors(FaceId(0)).into_iter().flatten().next().unwrap();
    check_face_chain(m, &[FaceId(0), n]).unwrap();
    let far = FaceId((m.n_faces() - 1) as u32);
    assert!(matches!(
        check_face_chain(m, &[FaceId(0), n, far]),
        Err(ChainError::NotAdjacent { position: 1, .. })
    ));
}

#[test]
fn from_parts_rejects_inconsistent_parts() {
    let t = build("torus", torus(8, 6, 2.0, 0.7), vec![(1, 0)]);
    let m = &t.mesh;
    let g = Geometry::new(m, &t.pos).unwrap();
    let tc = tree_cotree(m, g.edge_lengths());
    let (pp, dp, lo) = (
        tc.primal_parent().clone(),
        tc.dual_parent().clone(),
        tc.leftover().to_vec(),
    );
    // Missing leftover edge.
    let r = TreeCotree::from_parts(m, pp.clone(), dp.clone(), lo[1..].to_vec());
    assert!(matches!(r, Err(TreeCotreeError::BadLeftover { .. })));
    // A second root.
    let mut pp2 = pp.clone();
    let v = m.vertices().find(|&v| pp2[v].is_some()).unwrap();
    pp2[v] = None;
    assert!(TreeCotree::from_parts(m, pp2, dp.clone(), lo.clone()).is_err());
    // A parent halfedge that does not end at its vertex.
    let mut pp3 = pp.clone();
    pp3[v] = Some(pp[v].unwrap().twin());
    assert!(matches!(
        TreeCotree::from_parts(m, pp3, dp.clone(), lo.clone()),
        Err(TreeCotreeError::BadPrimalParent { .. })
    ));
    // Wrong lengths.
    let short = VertexData::from_vec(pp.as_slice()[1..].to_vec());
    assert!(matches!(
        TreeCotree::from_parts(m, short, dp, lo),
        Err(TreeCotreeError::WrongLength { .. })
    ));
}
