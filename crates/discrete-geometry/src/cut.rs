//! The cut graph (seams) that opens every component into a topological disk,
//! and the cut mesh it defines.
//!
//! # Cut graph
//! [`cut_graph`] starts from `G` = all edges *not* crossed by the dual cotree
//! `C` of a [`TreeCotree`], that is `T`, the leftover edges and every boundary
//! edge. Then it repeatedly removes a non-boundary edge of `G` at a vertex of
//! `G`-degree 1 that is not a cone, except that the last edge of `G` in a
//! component is never removed. The seams are the remaining non-boundary edges of
//! `G`; boundary edges are never seams.
//!
//! *Why the result opens each component into one disk.* Cutting a component
//! along all of `G` leaves exactly the faces glued along the edges of `C`, a
//! tree of triangles: a disk. Let `e = uv` be a dangling edge of `G` with `u`
//! of degree 1 (`u` is interior: boundary vertices have two boundary edges in
//! `G`). On the disk's boundary, the two copies of `e` are consecutive, meeting
//! at the single copy of `u`; gluing them back zips the boundary shut along `e`
//! and leaves a disk. So every pruning step keeps a disk, as long as the cut is
//! not empty: on a closed genus-0 component pruning everything would leave a
//! sphere, which is why the last edge is kept (a sphere cut along one edge is a
//! disk whose boundary is the two copies of that edge). A cone is never the
//! degree-1 vertex of a removed edge and `G` stays connected (leaf removal), so
//! every cone keeps a seam edge or lies on the boundary, unless it is the only
//! vertex of `G` left: that cannot happen, since the last edge is kept.
//!
//! # Cut mesh
//! [`cut_mesh`] splits every vertex into *wedges*: maximal fans of consecutive
//! corners around the vertex not separated by a cut edge (a seam or a boundary
//! edge). An interior vertex on `k` seam edges has `max(k, 1)` wedges, a
//! boundary vertex `k + 1`. The cut mesh has the wedges as vertices,
//! `E + (number of seam edges)` edges (each seam edge becomes two) and the same
//! faces. Its boundary halfedges are the interior halfedges of `M` on cut
//! edges (two per seam edge, one per boundary edge), with the cut mesh on their
//! left.

use incflat_mesh::{CornerData, EdgeData, FaceId, HalfedgeId, ManifoldMesh, VertexData, VertexId};

use crate::tree_cotree::TreeCotree;

/// Seam flags from a tree-cotree decomposition, keeping every cone on a seam
/// (or on the boundary); see the module docs. Boundary edges are never seams.
///
/// Panics if a cone id is out of range.
pub fn cut_graph(mesh: &ManifoldMesh, tc: &TreeCotree, cones: &[VertexId]) -> EdgeData<bool> {
    let mut in_g: EdgeData<bool> = tc.dual_edges(mesh).iter().map(|&d| !d).collect();
    let mut is_cone = VertexData::from_elem(false, mesh.n_vertices());
    for &c in cones {
        assert!(c.index() < mesh.n_vertices(), "cone {c} out of range");
        is_cone[c] = true;
    }
    let mut degree = VertexData::from_elem(0u32, mesh.n_vertices());
    let mut comp_edges = vec![0usize; mesh.n_components()];
    for e in mesh.edges().filter(|&e| in_g[e]) {
        let [a, b] = mesh.edge_vertices(e);
        degree[a] += 1;
        degree[b] += 1;
        comp_edges[mesh.face_component(mesh.edge_faces(e).0).index()] += 1;
    }
    // Stack of candidate leaves; pushed in decreasing id order so the smallest pops first.
    let mut stack: Vec<VertexId> = mesh.vertices().filter(|&v| degree[v] == 1 && !is_cone[v]).collect();
    stack.reverse();
    while let Some(v) = stack.pop() {
        if degree[v] != 1 || is_cone[v] {
            continue;
        }
        let c = mesh.vertex_component(v).index();
        if comp_edges[c] == 1 {
            continue;
        }
        let h = mesh
            .outgoing(v)
            .find(|h| in_g[h.edge()])
            .expect("a degree-1 vertex has one edge in G");
        let e = h.edge();
        debug_assert!(!mesh.is_boundary_edge(e), "boundary vertices have degree >= 2 in G");
        in_g[e] = false;
        comp_edges[c] -= 1;
        degree[v] -= 1;
        let u = mesh.tip(h);
        degree[u] -= 1;
        if degree[u] == 1 && !is_cone[u] {
            stack.push(u);
        }
    }
    for e in mesh.edges() {
        if mesh.is_boundary_edge(e) {
            in_g[e] = false;
        }
    }
    in_g
}

/// Topology of one component of a cut mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CutComponentTopology {
    /// Wedges (vertices of the cut mesh).
    pub n_wedges: usize,
    /// Edges of the cut mesh: `E + seam edges`.
    pub n_edges: usize,
    /// Faces.
    pub n_faces: usize,
    /// Boundary loops of the cut mesh.
    pub n_boundary_loops: usize,
    /// `n_wedges - n_edges + n_faces` (1 for a disk).
    pub euler_characteristic: i64,
}

/// A mesh cut open along seam edges: each corner's wedge (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct CutMesh {
    corner_wedge: CornerData<u32>,
    wedge_vertex: Vec<VertexId>,
    seams: EdgeData<bool>,
    n_seam_edges: usize,
}

/// Cuts `mesh` along `seams` (flags on boundary edges are ignored). Wedges are
/// numbered by vertex, then counter-clockwise around the vertex starting, for an
/// interior vertex, at its first outgoing halfedge on a seam (at its first
/// outgoing halfedge if none), for a boundary vertex at its first outgoing
/// halfedge (the one along the boundary).
///
/// Panics if `seams` does not have one entry per edge.
pub fn cut_mesh(mesh: &ManifoldMesh, seams: &EdgeData<bool>) -> CutMesh {
    assert_eq!(seams.len(), mesh.n_edges(), "one seam flag per edge");
    let seams: EdgeData<bool> = seams
        .iter_enumerated()
        .map(|(e, &s)| s && !mesh.is_boundary_edge(e))
        .collect();
    let n_seam_edges = seams.iter().filter(|&&s| s).count();
    let mut corner_wedge = CornerData::from_elem(u32::MAX, mesh.n_corners());
    let mut wedge_vertex = Vec::with_capacity(mesh.n_vertices() + 2 * n_seam_edges);
    for v in mesh.vertices() {
        let first = mesh.outgoing(v).next().expect("a vertex has outgoing halfedges");
        let start = if mesh.is_boundary_vertex(v) {
            first
        } else {
            mesh.outgoing(v).find(|h| seams[h.edge()]).unwrap_or(first)
        };
        let mut h = start;
        loop {
            if mesh.face(h).is_none() {
                break;
            }
            if h == start || seams[h.edge()] {
                wedge_vertex.push(v);
            }
            corner_wedge[mesh.tail_corner(h)] = (wedge_vertex.len() - 1) as u32;
            h = mesh.prev(h).twin();
            if h == start {
                break;
            }
        }
    }
    CutMesh {
        corner_wedge,
        wedge_vertex,
        seams,
        n_seam_edges,
    }
}

impl CutMesh {
    /// The wedge (cut-mesh vertex) of every corner.
    pub fn corner_wedge(&self) -> &CornerData<u32> {
        &self.corner_wedge
    }

    /// Number of wedges.
    pub fn n_wedges(&self) -> usize {
        self.wedge_vertex.len()
    }

    /// The mesh vertex of every wedge.
    pub fn wedge_vertex(&self) -> &[VertexId] {
        &self.wedge_vertex
    }

    /// The seam flags (never set on boundary edges).
    pub fn seams(&self) -> &EdgeData<bool> {
        &self.seams
    }

    /// Number of seam edges.
    pub fn n_seam_edges(&self) -> usize {
        self.n_seam_edges
    }

    /// Number of cut-mesh edges: `E + seam edges`.
    pub fn n_edges(&self, mesh: &ManifoldMesh) -> usize {
        mesh.n_edges() + self.n_seam_edges
    }

    /// Euler characteristic of the whole cut mesh: `wedges - (E + seams) + F`.
    pub fn euler_characteristic(&self, mesh: &ManifoldMesh) -> i64 {
        self.n_wedges() as i64 - self.n_edges(mesh) as i64 + mesh.n_faces() as i64
    }

    /// True when the edge of `h` is a boundary edge of `mesh` or a seam.
    fn is_cut(&self, mesh: &ManifoldMesh, h: HalfedgeId) -> bool {
        self.seams[h.edge()] || mesh.is_boundary_edge(h.edge())
    }

    /// The boundary loops of the cut mesh, each as the mesh's interior halfedges
    /// on cut edges in walking order (cut mesh on the left). A seam edge appears
    /// twice (once per halfedge). Loops are ordered by their first halfedge, the
    /// smallest one of the loop; each starts at its smallest halfedge.
    pub fn boundary_loops(&self, mesh: &ManifoldMesh) -> Vec<Vec<HalfedgeId>> {
        let mut seen = vec![false; mesh.n_halfedges()];
        let mut loops = Vec::new();
        for h in mesh.halfedges() {
            if seen[h.index()] || mesh.face(h).is_none() || !self.is_cut(mesh, h) {
                continue;
            }
            // Halfedges are scanned in id order, so h is the smallest of its loop.
            let mut walk = Vec::new();
            let mut b = h;
            loop {
                seen[b.index()] = true;
                walk.push(b);
                // Next cut halfedge: rotate clockwise around tip(b) inside its wedge.
                let mut g = mesh.next(b);
                while !self.is_cut(mesh, g) {
                    g = mesh.next(g.twin());
                }
                b = g;
                if b == h {
                    break;
                }
            }
            loops.push(walk);
        }
        loops
    }

    /// Per-component topology of the cut mesh, indexed by `ComponentId`.
    pub fn component_topology(&self, mesh: &ManifoldMesh) -> Vec<CutComponentTopology> {
        let mut t = vec![CutComponentTopology::default(); mesh.n_components()];
        for &v in &self.wedge_vertex {
            t[mesh.vertex_component(v).index()].n_wedges += 1;
        }
        for e in mesh.edges() {
            let c = mesh.face_component(mesh.edge_faces(e).0).index();
            t[c].n_edges += if self.seams[e] { 2 } else { 1 };
        }
        for f in mesh.face_ids() {
            t[mesh.face_component(f).index()].n_faces += 1;
        }
        for l in self.boundary_loops(mesh) {
            let f: FaceId = mesh.face(l[0]).expect("cut boundary halfedges are interior");
            t[mesh.face_component(f).index()].n_boundary_loops += 1;
        }
        for c in &mut t {
            c.euler_characteristic = c.n_wedges as i64 - c.n_edges as i64 + c.n_faces as i64;
        }
        t
    }
}
