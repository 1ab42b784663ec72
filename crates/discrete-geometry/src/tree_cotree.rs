//! Deterministic tree-cotree decomposition (Eppstein 2003; greedy variant of
//! Erickson & Whittlesey 2005), per connected component.
//!
//! # Construction
//! 1. **Primal tree `T`**: the Dijkstra shortest-path tree over the edge
//!    lengths, rooted at the component's smallest vertex id, where boundary
//!    edges weigh 0. Heap entries are ordered by `(distance, vertex id)` and a
//!    tentative parent is only replaced by a strictly shorter path, so the result
//!    is deterministic.
//!
//!    *Boundary loops.* Every vertex of a boundary loop is at the same distance
//!    `d` (the loop is connected by weight-0 edges). When the first vertex `w` of
//!    a loop is finalized, the whole loop is finalized at once: walking the loop
//!    from `w` in its interior-halfedge direction (surface on the left, as
//!    [`ManifoldMesh::boundary_loops`]), each next vertex gets the boundary
//!    halfedge from its predecessor as parent. This is a valid Dijkstra step
//!    (these vertices are at the minimum distance `d` and would be popped next
//!    anyway, with a tie-broken choice of parent). Hence `T` contains every edge
//!    of every boundary loop except exactly one: the boundary edge that enters
//!    `w`, the loop vertex reached first.
//! 2. **Dual cotree `C`**: a spanning tree of the faces, across edges that are
//!    neither in `T` nor boundary edges. It is the *maximum* spanning tree
//!    (Kruskal with union-find) for the weight `dist(u) + dist(v) + len(uv)`, the
//!    length of the loop that edge `uv` closes in `T`; ties by smaller edge id.
//!    Such a tree exists because cutting a connected surface along a tree leaves
//!    it connected.
//! 3. **Leftover edges**: interior edges in neither `T` nor `C`.
//!
//! # Counting
//! On a component with `V, E, F`, `b` boundary loops and genus `g`
//! (`chi = V - E + F = 2 - 2g - b`): `T` has `V - 1` edges, of which
//! `E_b - b` are boundary edges, `C` has `F - 1` edges, and the `b` boundary
//! edges outside `T` are in neither. So the leftover count is
//! `E - (V - 1) - (F - 1) - b = 2 - chi - b = 2g`.
//!
//! # Storage
//! [`TreeCotree`] stores only parent halfedges, roots and the leftover edge
//! list; [`TreeCotree::from_parts`] rebuilds (and validates) it from the
//! stored parents and leftover edges.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use incflat_mesh::{
    ComponentId, EdgeData, EdgeId, FaceData, FaceId, HalfedgeId, Idx, ManifoldMesh, VertexData, VertexId,
};

/// A tree-cotree decomposition of every component of a mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct TreeCotree {
    primal_parent: VertexData<Option<HalfedgeId>>,
    dual_parent: FaceData<Option<HalfedgeId>>,
    leftover: Vec<EdgeId>,
    primal_roots: Vec<VertexId>,
    dual_roots: Vec<FaceId>,
}

/// Role of an edge in a [`TreeCotree`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EdgeClass {
    /// In the primal tree `T` (boundary edges included).
    Primal,
    /// Crossed by the dual cotree `C` (always interior).
    Dual,
    /// Interior, in neither tree: one of the `2g` generators.
    Leftover,
    /// A boundary edge outside `T` (one per boundary loop).
    BoundaryGap,
}

/// Why stored tree-cotree parts are inconsistent with a mesh.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TreeCotreeError {
    /// An array does not match the mesh.
    #[error("expected {expected} {what}, got {got}")]
    WrongLength {
        /// What was counted.
        what: &'static str,
        /// Elements in the mesh.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A primal parent halfedge does not end at its vertex (or is out of range).
    #[error("primal parent {halfedge} of vertex {vertex} does not end at it")]
    BadPrimalParent {
        /// The child vertex.
        vertex: VertexId,
        /// Its parent halfedge.
        halfedge: HalfedgeId,
    },
    /// A dual parent halfedge is not a halfedge of its face with a face on the other side.
    #[error("dual parent {halfedge} of face {face} is not an interior halfedge of it")]
    BadDualParent {
        /// The child face.
        face: FaceId,
        /// Its parent halfedge.
        halfedge: HalfedgeId,
    },
    /// The primal parents contain a cycle or a component has not exactly one root.
    #[error("primal parents do not form one tree per component (at vertex {vertex})")]
    PrimalNotATree {
        /// A vertex where it fails.
        vertex: VertexId,
    },
    /// The dual parents contain a cycle or a component has not exactly one root.
    #[error("dual parents do not form one tree per component (at face {face})")]
    DualNotATree {
        /// A face where it fails.
        face: FaceId,
    },
    /// An edge is in both trees.
    #[error("edge {edge} is in both the primal and the dual tree")]
    EdgeInBothTrees {
        /// The edge.
        edge: EdgeId,
    },
    /// The leftover list is not the sorted list of interior edges in neither tree.
    #[error("the leftover edges are not exactly the interior edges outside both trees (first mismatch at {edge})")]
    BadLeftover {
        /// The first edge where the given list and the expected one differ.
        edge: EdgeId,
    },
}

/// Min-heap entry for Dijkstra: ordered by distance, then vertex id.
#[derive(Clone, Copy, Debug)]
struct HeapItem {
    dist: f64,
    vertex: u32,
}

impl Ord for HeapItem {
    fn cmp(&self, other: &Self) -> Ordering {
        // Reversed: BinaryHeap is a max-heap.
        other.dist.total_cmp(&self.dist).then(other.vertex.cmp(&self.vertex))
    }
}
impl PartialOrd for HeapItem {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl PartialEq for HeapItem {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for HeapItem {}

/// Union-find over `0..n` with path halving and union by size.
struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl UnionFind {
    fn new(n: usize) -> Self {
        Self {
            parent: (0..n as u32).collect(),
            size: vec![1; n],
        }
    }
    fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let p = self.parent[x as usize];
            self.parent[x as usize] = self.parent[p as usize];
            x = self.parent[x as usize];
        }
        x
    }
    /// Merges the sets of `a` and `b`; false if they were already one set.
    fn union(&mut self, a: u32, b: u32) -> bool {
        let (mut a, mut b) = (self.find(a), self.find(b));
        if a == b {
            return false;
        }
        if self.size[a as usize] < self.size[b as usize] || (self.size[a as usize] == self.size[b as usize] && a > b) {
            std::mem::swap(&mut a, &mut b);
        }
        self.parent[b as usize] = a;
        self.size[a as usize] += self.size[b as usize];
        true
    }
}

/// Builds the tree-cotree decomposition of every component (see the module
/// docs). `lengths` should be finite and non-negative; otherwise the result is
/// still a valid decomposition, only not a shortest-path one.
///
/// Panics if `lengths` does not have one entry per edge.
pub fn tree_cotree(mesh: &ManifoldMesh, lengths: &EdgeData<f64>) -> TreeCotree {
    assert_eq!(lengths.len(), mesh.n_edges(), "one length per edge");
    let nv = mesh.n_vertices();
    let nc = mesh.n_components();

    // --- Primal shortest-path tree.
    let mut dist = VertexData::from_elem(f64::INFINITY, nv);
    let mut done = VertexData::from_elem(false, nv);
    let mut primal_parent: VertexData<Option<HalfedgeId>> = VertexData::from_elem(None, nv);
    let mut primal_roots = vec![VertexId(u32::MAX); nc];
    let mut heap = BinaryHeap::new();
    let mut finalized: Vec<VertexId> = Vec::new();
    for root in mesh.vertices() {
        if done[root] {
            continue;
        }
        primal_roots[mesh.vertex_component(root).index()] = root;
        dist[root] = 0.0;
        heap.push(HeapItem {
            dist: 0.0,
            vertex: root.0,
        });
        while let Some(HeapItem { vertex, .. }) = heap.pop() {
            let v = VertexId(vertex);
            if done[v] {
                continue;
            }
            let d = dist[v];
            finalized.clear();
            finalized.push(v);
            done[v] = true;
            if mesh.is_boundary_vertex(v) {
                // Finalize the whole boundary loop at distance d, walking from v.
                let mut w = v;
                loop {
                    let h = mesh.outgoing(w).next().expect("a vertex has outgoing halfedges");
                    debug_assert!(mesh.is_boundary_edge(h.edge()));
                    let x = mesh.tip(h);
                    if x == v {
                        break;
                    }
                    dist[x] = d;
                    primal_parent[x] = Some(h);
                    done[x] = true;
                    finalized.push(x);
                    w = x;
                }
            }
            for &u in &finalized {
                let du = dist[u];
                for h in mesh.outgoing(u) {
                    let x = mesh.tip(h);
                    if done[x] {
                        continue;
                    }
                    let e = h.edge();
                    let w = if mesh.is_boundary_edge(e) { 0.0 } else { lengths[e] };
                    let nd = du + w;
                    // `parent.is_none()` keeps the tree spanning even for NaN/inf lengths.
                    if nd < dist[x] || primal_parent[x].is_none() {
                        dist[x] = nd;
                        primal_parent[x] = Some(h);
                        heap.push(HeapItem { dist: nd, vertex: x.0 });
                    }
                }
            }
        }
    }
    let in_t = primal_edge_flags(mesh, &primal_parent);

    // --- Dual maximum spanning tree over the remaining interior edges.
    let mut candidates: Vec<(f64, EdgeId)> = mesh
        .edges()
        .filter(|&e| !in_t[e] && !mesh.is_boundary_edge(e))
        .map(|e| {
            let [a, b] = mesh.edge_vertices(e);
            (dist[a] + dist[b] + lengths[e], e)
        })
        .collect();
    candidates.sort_unstable_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
    let mut uf = UnionFind::new(mesh.n_faces());
    let mut in_c = EdgeData::from_elem(false, mesh.n_edges());
    for &(_, e) in &candidates {
        let (f, g) = mesh.edge_faces(e);
        let g = g.expect("candidate edges are interior");
        if uf.union(f.0, g.0) {
            in_c[e] = true;
        }
    }

    // Orient C by breadth-first search from each component's smallest face.
    let nf = mesh.n_faces();
    let mut dual_parent: FaceData<Option<HalfedgeId>> = FaceData::from_elem(None, nf);
    let mut seen = FaceData::from_elem(false, nf);
    let mut dual_roots = vec![FaceId(u32::MAX); nc];
    let mut queue: std::collections::VecDeque<FaceId> = std::collections::VecDeque::new();
    for root in mesh.face_ids() {
        if seen[root] {
            continue;
        }
        dual_roots[mesh.face_component(root).index()] = root;
        seen[root] = true;
        queue.push_back(root);
        while let Some(f) = queue.pop_front() {
            for h in mesh.face_halfedges(f) {
                if !in_c[h.edge()] {
                    continue;
                }
                let g = mesh.face(h.twin()).expect("dual tree edges are interior");
                if !seen[g] {
                    seen[g] = true;
                    dual_parent[g] = Some(h.twin());
                    queue.push_back(g);
                }
            }
        }
    }

    let leftover = mesh
        .edges()
        .filter(|&e| !in_t[e] && !in_c[e] && !mesh.is_boundary_edge(e))
        .collect::<Vec<EdgeId>>();
    TreeCotree {
        primal_parent,
        dual_parent,
        leftover,
        primal_roots,
        dual_roots,
    }
}

fn primal_edge_flags(mesh: &ManifoldMesh, primal_parent: &VertexData<Option<HalfedgeId>>) -> EdgeData<bool> {
    let mut in_t = EdgeData::from_elem(false, mesh.n_edges());
    for h in primal_parent.iter().flatten() {
        in_t[h.edge()] = true;
    }
    in_t
}

/// Checks that `parent` (child -> parent map, `None` at roots) is a forest
/// with exactly one root per component; returns the offending element.
fn check_forest<I: Idx>(
    n: usize,
    parent_of: impl Fn(I) -> Option<I>,
    component_of: impl Fn(I) -> ComponentId,
    nc: usize,
) -> Result<Vec<I>, I> {
    // state: 0 unvisited, 1 on the current path, 2 known to reach a root.
    let mut state = vec![0u8; n];
    let mut roots: Vec<Option<I>> = vec![None; nc];
    let mut path = Vec::new();
    for start in (0..n).map(I::new) {
        let mut x = start;
        path.clear();
        loop {
            match state[x.idx()] {
                2 => break,
                1 => return Err(x),
                _ => {}
            }
            state[x.idx()] = 1;
            path.push(x);
            match parent_of(x) {
                Some(p) => {
                    if component_of(p) != component_of(x) {
                        return Err(x);
                    }
                    x = p;
                }
                None => {
                    let c = component_of(x).idx();
                    if roots[c].is_some_and(|r| r != x) {
                        return Err(x);
                    }
                    roots[c] = Some(x);
                    break;
                }
            }
        }
        for &y in &path {
            state[y.idx()] = 2;
        }
    }
    // Every element reaches a root of its own component, so no component lacks one.
    Ok(roots.into_iter().flatten().collect())
}

impl TreeCotree {
    /// Rebuilds a decomposition from stored parts and checks it: parents must
    /// form one tree per component (primal over vertices, dual over faces), no
    /// edge may be in both trees, the dual tree only crosses interior edges and
    /// `leftover` must be exactly the interior edges in neither tree, sorted.
    pub fn from_parts(
        mesh: &ManifoldMesh,
        primal_parent: VertexData<Option<HalfedgeId>>,
        dual_parent: FaceData<Option<HalfedgeId>>,
        leftover: Vec<EdgeId>,
    ) -> Result<Self, TreeCotreeError> {
        if primal_parent.len() != mesh.n_vertices() {
            return Err(TreeCotreeError::WrongLength {
                what: "primal parents",
                expected: mesh.n_vertices(),
                got: primal_parent.len(),
            });
        }
        if dual_parent.len() != mesh.n_faces() {
            return Err(TreeCotreeError::WrongLength {
                what: "dual parents",
                expected: mesh.n_faces(),
                got: dual_parent.len(),
            });
        }
        for (v, p) in primal_parent.iter_enumerated() {
            if let Some(h) = *p {
                if h.index() >= mesh.n_halfedges() || mesh.tip(h) != v {
                    return Err(TreeCotreeError::BadPrimalParent { vertex: v, halfedge: h });
                }
            }
        }
        for (f, p) in dual_parent.iter_enumerated() {
            if let Some(h) = *p {
                if h.index() >= mesh.n_halfedges() || mesh.face(h) != Some(f) || mesh.face(h.twin()).is_none() {
                    return Err(TreeCotreeError::BadDualParent { face: f, halfedge: h });
                }
            }
        }
        let nc = mesh.n_components();
        let primal_roots = check_forest(
            mesh.n_vertices(),
            |v: VertexId| primal_parent[v].map(|h| mesh.tail(h)),
            |v| mesh.vertex_component(v),
            nc,
        )
        .map_err(|vertex| TreeCotreeError::PrimalNotATree { vertex })?;
        let dual_roots = check_forest(
            mesh.n_faces(),
            |f: FaceId| dual_parent[f].and_then(|h| mesh.face(h.twin())),
            |f| mesh.face_component(f),
            nc,
        )
        .map_err(|face| TreeCotreeError::DualNotATree { face })?;
        let in_t = primal_edge_flags(mesh, &primal_parent);
        let mut in_c = EdgeData::from_elem(false, mesh.n_edges());
        for h in dual_parent.iter().flatten() {
            if in_t[h.edge()] {
                return Err(TreeCotreeError::EdgeInBothTrees { edge: h.edge() });
            }
            in_c[h.edge()] = true;
        }
        let mut expected = mesh
            .edges()
            .filter(|&e| !in_t[e] && !in_c[e] && !mesh.is_boundary_edge(e));
        let mut given = leftover.iter().copied();
        loop {
            match (expected.next(), given.next()) {
                (None, None) => break,
                (Some(a), Some(b)) if a == b => {}
                (Some(a), Some(b)) => return Err(TreeCotreeError::BadLeftover { edge: a.min(b) }),
                (Some(a), None) | (None, Some(a)) => return Err(TreeCotreeError::BadLeftover { edge: a }),
            }
        }
        Ok(Self {
            primal_parent,
            dual_parent,
            leftover,
            primal_roots,
            dual_roots,
        })
    }

    /// For each vertex, the halfedge from its parent to it in `T` (its tip is the
    /// vertex, its tail the parent; it may be a boundary halfedge), `None` at the roots.
    pub fn primal_parent(&self) -> &VertexData<Option<HalfedgeId>> {
        &self.primal_parent
    }

    /// For each face, the halfedge *of that face* across which `C` goes to the
    /// parent face (the parent is the face of its twin), `None` at the roots.
    pub fn dual_parent(&self) -> &FaceData<Option<HalfedgeId>> {
        &self.dual_parent
    }

    /// The leftover edges (interior, in neither tree), sorted by id; `2g` per component.
    pub fn leftover(&self) -> &[EdgeId] {
        &self.leftover
    }

    /// Root vertex of `T` of each component (its smallest vertex id), indexed by `ComponentId`.
    pub fn primal_roots(&self) -> &[VertexId] {
        &self.primal_roots
    }

    /// Root face of `C` of each component (its smallest face id for trees built
    /// by [`tree_cotree`]), indexed by `ComponentId`.
    pub fn dual_roots(&self) -> &[FaceId] {
        &self.dual_roots
    }

    /// Flags of the edges of `T`.
    pub fn primal_edges(&self, mesh: &ManifoldMesh) -> EdgeData<bool> {
        primal_edge_flags(mesh, &self.primal_parent)
    }

    /// Flags of the edges crossed by `C`.
    pub fn dual_edges(&self, mesh: &ManifoldMesh) -> EdgeData<bool> {
        let mut in_c = EdgeData::from_elem(false, mesh.n_edges());
        for h in self.dual_parent.iter().flatten() {
            in_c[h.edge()] = true;
        }
        in_c
    }

    /// The role of every edge.
    pub fn classify_edges(&self, mesh: &ManifoldMesh) -> EdgeData<EdgeClass> {
        let mut class = EdgeData::from_elem(EdgeClass::BoundaryGap, mesh.n_edges());
        for e in self.leftover.iter() {
            class[*e] = EdgeClass::Leftover;
        }
        for h in self.dual_parent.iter().flatten() {
            class[h.edge()] = EdgeClass::Dual;
        }
        for h in self.primal_parent.iter().flatten() {
            class[h.edge()] = EdgeClass::Primal;
        }
        class
    }

    /// Depth of every face in `C` (0 at the roots).
    pub fn dual_depths(&self, mesh: &ManifoldMesh) -> FaceData<u32> {
        const UNKNOWN: u32 = u32::MAX;
        let mut depth = FaceData::from_elem(UNKNOWN, self.dual_parent.len());
        let mut path = Vec::new();
        for start in mesh.face_ids() {
            let mut f = start;
            path.clear();
            // Walk up until a face of known depth or a root.
            let base = loop {
                if depth[f] != UNKNOWN {
                    break depth[f];
                }
                match self.dual_parent[f] {
                    None => {
                        depth[f] = 0;
                        break 0;
                    }
                    Some(h) => {
                        path.push(f);
                        f = mesh.face(h.twin()).expect("dual parent halfedges are interior");
                    }
                }
            };
            for (k, &g) in path.iter().rev().enumerate() {
                depth[g] = base + 1 + k as u32;
            }
        }
        depth
    }
}
