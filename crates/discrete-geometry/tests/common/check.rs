//! The structural checks shared by the topology tests.
#![allow(dead_code, unreachable_pub, clippy::unwrap_used)]

use discrete_geometry::tree_cotree::EdgeClass;
use discrete_geometry::*;
use incflat_mesh::{EdgeData, FaceId, ManifoldMesh, VertexData, VertexId};

/// Checks every structural claim about a tree-cotree, cut graph and generators.
pub fn check_topology(name: &str, mesh: &ManifoldMesh, lengths: &EdgeData<f64>) {
    let topo = mesh.component_topology();
    let nc = mesh.n_components();
    let tc = tree_cotree(mesh, lengths);
    assert_eq!(tc, tree_cotree(mesh, lengths), "{name}: not deterministic");
    let rebuilt = TreeCotree::from_parts(
        mesh,
        tc.primal_parent().clone(),
        tc.dual_parent().clone(),
        tc.leftover().to_vec(),
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(rebuilt, tc);

    // Roots: smallest vertex / face of each component.
    let mut min_v = vec![u32::MAX; nc];
    for v in mesh.vertices() {
        let c = mesh.vertex_component(v).index();
        min_v[c] = min_v[c].min(v.0);
    }
    let mut min_f = vec![u32::MAX; nc];
    for f in mesh.face_ids() {
        let c = mesh.face_component(f).index();
        min_f[c] = min_f[c].min(f.0);
    }
    for c in 0..nc {
        assert_eq!(tc.primal_roots()[c].0, min_v[c]);
        assert_eq!(tc.dual_roots()[c].0, min_f[c]);
    }

    // Edge class counts per component.
    let class = tc.classify_edges(mesh);
    let mut counts = vec![[0usize; 4]; nc];
    for e in mesh.edges() {
        let c = mesh.face_component(mesh.edge_faces(e).0).index();
        let k = match class[e] {
            EdgeClass::Primal => 0,
            EdgeClass::Dual => 1,
            EdgeClass::Leftover => 2,
            EdgeClass::BoundaryGap => 3,
        };
        counts[c][k] += 1;
        if matches!(class[e], EdgeClass::Dual | EdgeClass::Leftover) {
            assert!(!mesh.is_boundary_edge(e));
        }
        if class[e] == EdgeClass::BoundaryGap {
            assert!(mesh.is_boundary_edge(e));
        }
    }
    for (c, t) in topo.iter().enumerate() {
        assert_eq!(counts[c][0], t.n_vertices - 1, "{name}: primal tree size");
        assert_eq!(counts[c][1], t.n_faces - 1, "{name}: dual tree size");
        assert_eq!(counts[c][2], 2 * t.genus as usize, "{name}: leftover count");
        assert_eq!(counts[c][3], t.n_boundary_loops, "{name}: boundary edges outside T");
    }
    // Every boundary loop misses exactly one edge of T.
    for l in mesh.boundary_loops() {
        let gaps = l.iter().filter(|h| class[h.edge()] == EdgeClass::BoundaryGap).count();
        assert_eq!(gaps, 1, "{name}: boundary loop with {gaps} gaps");
    }
    // Shortest-path property: distances along T are consistent with every edge.
    let mut dist = VertexData::from_elem(f64::NAN, mesh.n_vertices());
    for v in mesh.vertices() {
        path_dist(mesh, lengths, tc.primal_parent(), v, &mut dist);
    }
    for e in mesh.edges() {
        let [a, b] = mesh.edge_vertices(e);
        let w = if mesh.is_boundary_edge(e) { 0.0 } else { lengths[e] };
        assert!(
            (dist[a] - dist[b]).abs() <= w + 1e-12 * (1.0 + dist[a]),
            "{name}: not a shortest-path tree at {e}"
        );
    }

    // Generator loops.
    let gens = generator_loops(mesh, &tc);
    let mut n_handle = vec![0usize; nc];
    let mut n_boundary = vec![0usize; nc];
    let in_c = tc.dual_edges(mesh);
    let boundary_loops = mesh.boundary_loops();
    for w in gens.windows(2) {
        assert!(
            (w[0].component, w[0].kind) < (w[1].component, w[1].kind),
            "{name}: loops not ordered"
        );
    }
    for g in &gens {
        check_face_chain(mesh, &g.faces).unwrap_or_else(|e| panic!("{name} {:?}: {e}", g.kind));
        assert!(g.faces.iter().all(|&f| mesh.face_component(f) == g.component));
        match g.kind {
            LoopKind::Handle { edge } => {
                n_handle[g.component.index()] += 1;
                let (f0, f1) = mesh.edge_faces(edge);
                assert_eq!(g.faces[0], f0);
                assert_eq!(*g.faces.last().unwrap(), f1.unwrap());
                // Inside the chain only cotree edges are crossed.
                for w in g.faces.windows(2) {
                    let e = shared_edge(mesh, w[0], w[1]);
                    assert!(in_c[e], "{name}: handle loop leaves the cotree");
                }
            }
            LoopKind::Boundary { boundary_loop } => {
                n_boundary[g.component.index()] += 1;
                let l = &boundary_loops[boundary_loop];
                let mut on_loop = VertexData::from_elem(false, mesh.n_vertices());
                for &h in l {
                    on_loop[mesh.tail(h)] = true;
                }
                assert!(g
                    .faces
                    .iter()
                    .all(|&f| mesh.face_vertices(f).iter().any(|&v| on_loop[v])));
                // Every face touching the loop's vertices is in the chain.
                let mut in_chain = incflat_mesh::FaceData::from_elem(false, mesh.n_faces());
                for &f in &g.faces {
                    in_chain[f] = true;
                }
                for &h in l {
                    let v = mesh.tail(h);
                    for h in mesh.outgoing(v) {
                        if let Some(f) = mesh.face(h) {
                            assert!(in_chain[f], "{name}: face {f} at {v} missing from boundary chain");
                        }
                    }
                }
            }
        }
    }
    for (c, t) in topo.iter().enumerate() {
        assert_eq!(n_handle[c], 2 * t.genus as usize, "{name}: handle loops");
        assert_eq!(
            n_boundary[c],
            t.n_boundary_loops.saturating_sub(1),
            "{name}: boundary loops"
        );
    }

    // Cut graph: no cones, and a few cones (interior and boundary vertices).
    let nv = mesh.n_vertices();
    let cone_sets: Vec<Vec<VertexId>> = vec![
        vec![],
        vec![VertexId(0)],
        vec![
            VertexId((nv / 3) as u32),
            VertexId((2 * nv / 3) as u32),
            VertexId((nv - 1) as u32),
        ],
        (0..nv).step_by(7).map(|v| VertexId(v as u32)).collect(),
    ];
    for cones in &cone_sets {
        let seams = cut_graph(mesh, &tc, cones);
        let mut is_cone = VertexData::from_elem(false, nv);
        for &c in cones {
            is_cone[c] = true;
        }
        for e in mesh.edges() {
            assert!(
                !(seams[e] && mesh.is_boundary_edge(e)),
                "{name}: boundary edge marked as seam"
            );
            assert!(!(seams[e] && in_c[e]), "{name}: seam crosses the cotree");
        }
        let mut seam_degree = VertexData::from_elem(0usize, nv);
        for e in mesh.edges().filter(|&e| seams[e]) {
            for v in mesh.edge_vertices(e) {
                seam_degree[v] += 1;
            }
        }
        for &c in cones {
            assert!(
                seam_degree[c] > 0 || mesh.is_boundary_vertex(c),
                "{name}: cone {c} not on the cut"
            );
        }
        // Dangling seam ends are cones (or on the boundary), except a lone edge on a sphere.
        for v in mesh.vertices() {
            if seam_degree[v] == 1 && !mesh.is_boundary_vertex(v) && !is_cone[v] {
                let c = mesh.vertex_component(v).index();
                let t = topo[c];
                assert!(
                    t.genus == 0 && t.n_boundary_loops == 0,
                    "{name}: dangling non-cone seam end {v}"
                );
            }
        }
        let cut = cut_mesh(mesh, &seams);
        assert_eq!(cut.seams(), &seams);
        for v in mesh.vertices() {
            let n_w = cut.wedge_vertex().iter().filter(|&&w| w == v).count();
            let k = seam_degree[v];
            let expected = if mesh.is_boundary_vertex(v) { k + 1 } else { k.max(1) };
            assert_eq!(n_w, expected, "{name}: wedges at {v}");
        }
        assert!(cut.corner_wedge().iter().all(|&w| (w as usize) < cut.n_wedges()));
        for (c, &w) in cut.corner_wedge().iter_enumerated() {
            assert_eq!(cut.wedge_vertex()[w as usize], mesh.corner_vertex(c));
        }
        let ct = cut.component_topology(mesh);
        for t in &ct {
            assert_eq!(t.euler_characteristic, 1, "{name} cones {}: cut chi", cones.len());
            assert_eq!(
                t.n_boundary_loops,
                1,
                "{name} cones {}: cut boundary loops",
                cones.len()
            );
        }
        let total: usize = cut.boundary_loops(mesh).iter().map(Vec::len).sum();
        let n_bd = mesh.edges().filter(|&e| mesh.is_boundary_edge(e)).count();
        assert_eq!(total, n_bd + 2 * cut.n_seam_edges());
        assert_eq!(cut.euler_characteristic(mesh), nc as i64);
    }
}

fn path_dist(
    mesh: &ManifoldMesh,
    lengths: &EdgeData<f64>,
    parent: &VertexData<Option<incflat_mesh::HalfedgeId>>,
    v: VertexId,
    dist: &mut VertexData<f64>,
) -> f64 {
    // Walk up to a vertex of known distance (or the root), then fill in downwards.
    let mut path = vec![v];
    let mut x = v;
    while dist[x].is_nan() {
        match parent[x] {
            None => dist[x] = 0.0,
            Some(h) => {
                x = mesh.tail(h);
                path.push(x);
            }
        }
    }
    let mut base = dist[x];
    for &y in path.iter().rev().skip(1) {
        let h = parent[y].unwrap();
        base += if mesh.is_boundary_edge(h.edge()) {
            0.0
        } else {
            lengths[h.edge()]
        };
        dist[y] = base;
    }
    dist[v]
}

fn shared_edge(mesh: &ManifoldMesh, a: FaceId, b: FaceId) -> incflat_mesh::EdgeId {
    mesh.face_halfedges(a)
        .into_iter()
        .find(|h| mesh.face(h.twin()) == Some(b))
        .unwrap()
        .edge()
}
