//! [`ManifoldMesh`]: a validated, consistently oriented, manifold triangle mesh
//! with implicit halfedge connectivity built deterministically from the face list.
//!
//! # Conventions
//! - Faces are counter-clockwise seen from outside: face `f = [v0, v1, v2]`.
//! - Corner `c = 3f + i` is local vertex `i` of face `f`.
//! - Halfedge `face_halfedges(f)[i]` goes from `v_i` to `v_{i+1}`; it is
//!   opposite corner `3f + (i + 2) % 3`.
//! - Every edge `e` owns halfedges `2e` and `2e + 1`; `twin(h) = h ^ 1`,
//!   `edge(h) = h >> 1`. Halfedge `2e` belongs to the face that mentions the
//!   edge first in face order; `2e + 1` is its twin, which has no face when
//!   `e` is a boundary edge.
//! - Edges are numbered in order of first appearance when scanning faces in
//!   order and, inside a face, halfedges `0, 1, 2`.
//! - A boundary halfedge (no face) runs against the surface's orientation;
//!   [`ManifoldMesh::boundary_loops`] lists each loop along the *interior*
//!   halfedges, so the surface lies to the left of the walk (a disk's boundary
//!   is walked counter-clockwise).
//!
//! Construction fails, naming the element, on out-of-range indices, faces
//! that repeat a vertex, edges with more than two faces, edges traversed twice
//! in the same direction (inconsistent orientation), non-manifold vertices
//! (more than one fan of faces) and vertices that no face uses.

use crate::ids::*;

/// Why a face list is not a manifold, consistently oriented triangle mesh.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TopologyError {
    /// The mesh has no faces.
    #[error("the mesh has no faces")]
    Empty,
    /// A face refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {vertex}, but the mesh has {n_vertices} vertices")]
    VertexOutOfRange {
        face: FaceId,
        vertex: u32,
        n_vertices: usize,
    },
    /// A face uses one vertex twice.
    #[error("face {face} repeats vertex {vertex}")]
    RepeatedVertex { face: FaceId, vertex: VertexId },
    /// An edge is shared by more than two faces.
    #[error("edge ({a}, {b}) is shared by {} faces ({}); a manifold edge has at most two", faces.len(), list(faces))]
    NonManifoldEdge {
        a: VertexId,
        b: VertexId,
        faces: Vec<FaceId>,
    },
    /// Two faces traverse an edge in the same direction.
    #[error("faces {f0} and {f1} both traverse edge {a} -> {b}: inconsistent orientation")]
    InconsistentOrientation {
        a: VertexId,
        b: VertexId,
        f0: FaceId,
        f1: FaceId,
    },
    /// The faces around a vertex form more than one fan.
    #[error("vertex {vertex} is non-manifold: its faces form {fans} separate fans")]
    NonManifoldVertex { vertex: VertexId, fans: usize },
    /// A vertex is used by no face.
    #[error("vertex {vertex} is not used by any face")]
    UnreferencedVertex { vertex: VertexId },
}

fn list(faces: &[FaceId]) -> String {
    faces.iter().map(|f| f.to_string()).collect::<Vec<_>>().join(", ")
}

/// A manifold, consistently oriented triangle mesh (possibly with boundary and
/// several components) with halfedge connectivity. Immutable once built.
#[derive(Clone, Debug)]
pub struct ManifoldMesh {
    faces: FaceData<[VertexId; 3]>,
    face_halfedges: FaceData<[HalfedgeId; 3]>,
    he_tail: HalfedgeData<VertexId>,
    he_face: HalfedgeData<Option<FaceId>>,
    /// Local index `i` of the halfedge inside its face (meaningless for boundary halfedges).
    he_local: HalfedgeData<u8>,
    /// For boundary halfedges: the next boundary halfedge along the same boundary loop.
    he_next_boundary: HalfedgeData<HalfedgeId>,
    /// First outgoing halfedge of each vertex in counter-clockwise order:
    /// for a boundary vertex the interior halfedge along the boundary edge whose
    /// twin has no face; for an interior vertex the outgoing halfedge of the
    /// lowest corner that uses it.
    vertex_first_out: VertexData<HalfedgeId>,
    vertex_is_boundary: VertexData<bool>,
    face_component: FaceData<ComponentId>,
    n_components: usize,
}

impl ManifoldMesh {
    /// Builds and validates the connectivity of `faces` over `n_vertices` vertices.
    pub fn new(n_vertices: usize, faces: &[[u32; 3]]) -> Result<Self, TopologyError> {
        if faces.is_empty() {
            return Err(TopologyError::Empty);
        }
        let mut fvs: FaceData<[VertexId; 3]> = FaceData::new();
        let mut used = vec![false; n_vertices];
        for (fi, f) in faces.iter().enumerate() {
            let face = FaceId::new(fi);
            for &v in f {
                if v as usize >= n_vertices {
                    return Err(TopologyError::VertexOutOfRange {
                        face,
                        vertex: v,
                        n_vertices,
                    });
                }
                used[v as usize] = true;
            }
            for i in 0..3 {
                if f[i] == f[(i + 1) % 3] {
                    return Err(TopologyError::RepeatedVertex {
                        face,
                        vertex: VertexId(f[i]),
                    });
                }
            }
            fvs.push([VertexId(f[0]), VertexId(f[1]), VertexId(f[2])]);
        }
        if let Some(v) = used.iter().position(|u| !u) {
            return Err(TopologyError::UnreferencedVertex {
                vertex: VertexId::new(v),
            });
        }

        // Group directed face halfedges by undirected edge; sorting keeps it deterministic.
        let nf = faces.len();
        let mut keys: Vec<(u32, u32, u32)> = Vec::with_capacity(3 * nf); // (min, max, 3f+i)
        for (fi, f) in faces.iter().enumerate() {
            for i in 0..3 {
                let (a, b) = (f[i], f[(i + 1) % 3]);
                keys.push((a.min(b), a.max(b), (3 * fi + i) as u32));
            }
        }
        keys.sort_unstable();
        // For each face-halfedge slot (3f+i): its partner slot, if any.
        let mut partner: Vec<u32> = vec![u32::MAX; 3 * nf];
        let mut g = 0;
        while g < keys.len() {
            let mut e = g + 1;
            while e < keys.len() && keys[e].0 == keys[g].0 && keys[e].1 == keys[g].1 {
                e += 1;
            }
            let group = &keys[g..e];
            if group.len() > 2 {
                let mut fs: Vec<FaceId> = group.iter().map(|k| FaceId(k.2 / 3)).collect();
                fs.dedup();
                return Err(TopologyError::NonManifoldEdge {
                    a: VertexId(group[0].0),
                    b: VertexId(group[0].1),
                    faces: fs,
                });
            }
            if group.len() == 2 {
                let (s0, s1) = (group[0].2 as usize, group[1].2 as usize);
                let tail = |s: usize| faces[s / 3][s % 3];
                if tail(s0) == tail(s1) {
                    let a = tail(s0);
                    let b = faces[s0 / 3][(s0 % 3 + 1) % 3];
                    return Err(TopologyError::InconsistentOrientation {
                        a: VertexId(a),
                        b: VertexId(b),
                        f0: FaceId::new(s0 / 3),
                        f1: FaceId::new(s1 / 3),
                    });
                }
                partner[s0] = s1 as u32;
                partner[s1] = s0 as u32;
            }
            g = e;
        }

        // Number edges by first appearance in face order.
        let mut slot_he: Vec<u32> = vec![u32::MAX; 3 * nf];
        let mut he_tail = HalfedgeData::new();
        let mut he_face = HalfedgeData::new();
        let mut he_local = HalfedgeData::new();
        for s in 0..3 * nf {
            if slot_he[s] != u32::MAX {
                continue;
            }
            let h = he_tail.len() as u32;
            slot_he[s] = h;
            he_tail.push(VertexId(faces[s / 3][s % 3]));
            he_face.push(Some(FaceId::new(s / 3)));
            he_local.push((s % 3) as u8);
            let p = partner[s];
            if p != u32::MAX {
                let p = p as usize;
                slot_he[p] = h + 1;
                he_tail.push(VertexId(faces[p / 3][p % 3]));
                he_face.push(Some(FaceId::new(p / 3)));
                he_local.push((p % 3) as u8);
            } else {
                // Boundary twin: runs from the tip back to the tail, no face.
                he_tail.push(VertexId(faces[s / 3][(s % 3 + 1) % 3]));
                he_face.push(None);
                he_local.push(0);
            }
        }
        let face_halfedges: FaceData<[HalfedgeId; 3]> = (0..nf)
            .map(|f| {
                [
                    HalfedgeId(slot_he[3 * f]),
                    HalfedgeId(slot_he[3 * f + 1]),
                    HalfedgeId(slot_he[3 * f + 2]),
                ]
            })
            .collect();

        let nh = he_tail.len();
        let mut mesh = ManifoldMesh {
            faces: fvs,
            face_halfedges,
            he_tail,
            he_face,
            he_local,
            he_next_boundary: HalfedgeData::from_elem(HalfedgeId(u32::MAX), nh),
            vertex_first_out: VertexData::from_elem(HalfedgeId(u32::MAX), n_vertices),
            vertex_is_boundary: VertexData::from_elem(false, n_vertices),
            face_component: FaceData::new(),
            n_components: 0,
        };

        // First outgoing halfedge per vertex; boundary vertices start at the
        // interior halfedge whose twin is a boundary halfedge.
        let mut n_boundary_out = vec![0usize; n_vertices];
        for h in (0..nh).map(HalfedgeId::new) {
            if mesh.he_face[h].is_none() {
                n_boundary_out[mesh.tail(h).idx()] += 1;
            }
        }
        for h in (0..nh).map(HalfedgeId::new) {
            if mesh.he_face[h].is_none() {
                // boundary halfedge a -> b; its twin b -> a is interior and leaves b.
                let t = h.twin();
                let b = mesh.tail(t);
                mesh.vertex_is_boundary[b] = true;
                mesh.vertex_first_out[b] = t;
            }
        }
        for (v, &n) in n_boundary_out.iter().enumerate() {
            if n > 1 {
                return Err(TopologyError::NonManifoldVertex {
                    vertex: VertexId::new(v),
                    fans: n,
                });
            }
        }
        for f in 0..nf {
            for i in 0..3 {
                let v = mesh.faces[FaceId::new(f)][i];
                if mesh.vertex_first_out[v].0 == u32::MAX {
                    mesh.vertex_first_out[v] = mesh.face_halfedges[FaceId::new(f)][i];
                }
            }
        }
        // Every vertex must have a single fan: circulate and count incident corners.
        let mut corner_count = vec![0usize; n_vertices];
        for f in mesh.faces.iter() {
            for v in f {
                corner_count[v.idx()] += 1;
            }
        }
        for v in (0..n_vertices).map(VertexId::new) {
            let mut n = 0usize;
            for h in mesh.outgoing(v) {
                if mesh.he_face[h].is_some() {
                    n += 1;
                }
                if n > corner_count[v.idx()] {
                    break;
                }
            }
            if n != corner_count[v.idx()] {
                let fans = if n == 0 {
                    2
                } else {
                    corner_count[v.idx()].div_ceil(n).max(2)
                };
                return Err(TopologyError::NonManifoldVertex { vertex: v, fans });
            }
        }
        // Boundary successor links.
        for h in (0..nh).map(HalfedgeId::new) {
            if mesh.he_face[h].is_none() {
                // h: a -> b (no face). Next boundary halfedge leaves b: the last
                // outgoing halfedge of b in CCW order, which is a boundary halfedge.
                let b = mesh.tip(h);
                let last = mesh.outgoing(b).last().expect("boundary vertex has outgoing halfedges");
                debug_assert!(mesh.he_face[last].is_none());
                mesh.he_next_boundary[h] = last;
            }
        }
        mesh.compute_components();
        Ok(mesh)
    }

    fn compute_components(&mut self) {
        let nf = self.faces.len();
        let mut comp = vec![u32::MAX; nf];
        let mut n = 0u32;
        let mut stack = Vec::new();
        for seed in 0..nf {
            if comp[seed] != u32::MAX {
                continue;
            }
            comp[seed] = n;
            stack.push(seed);
            while let Some(f) = stack.pop() {
                for &h in &self.face_halfedges[FaceId::new(f)] {
                    if let Some(g) = self.he_face[h.twin()] {
                        if comp[g.idx()] == u32::MAX {
                            comp[g.idx()] = n;
                            stack.push(g.idx());
                        }
                    }
                }
            }
            n += 1;
        }
        self.face_component = comp.into_iter().map(ComponentId).collect();
        self.n_components = n as usize;
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.vertex_first_out.len()
    }
    /// Number of faces.
    pub fn n_faces(&self) -> usize {
        self.faces.len()
    }
    /// Number of undirected edges.
    pub fn n_edges(&self) -> usize {
        self.he_tail.len() / 2
    }
    /// Number of halfedges (twice the edges, boundary halfedges included).
    pub fn n_halfedges(&self) -> usize {
        self.he_tail.len()
    }
    /// Number of corners (three per face).
    pub fn n_corners(&self) -> usize {
        3 * self.faces.len()
    }
    /// Number of connected components (faces joined through shared edges).
    pub fn n_components(&self) -> usize {
        self.n_components
    }
    /// All vertex ids.
    pub fn vertices(&self) -> impl ExactSizeIterator<Item = VertexId> + 'static {
        (0..self.n_vertices()).map(VertexId::new)
    }
    /// All face ids.
    pub fn face_ids(&self) -> impl ExactSizeIterator<Item = FaceId> + 'static {
        (0..self.n_faces()).map(FaceId::new)
    }
    /// All edge ids.
    pub fn edges(&self) -> impl ExactSizeIterator<Item = EdgeId> + 'static {
        (0..self.n_edges()).map(EdgeId::new)
    }
    /// All halfedge ids.
    pub fn halfedges(&self) -> impl ExactSizeIterator<Item = HalfedgeId> + 'static {
        (0..self.n_halfedges()).map(HalfedgeId::new)
    }
    /// The face list.
    pub fn faces(&self) -> &FaceData<[VertexId; 3]> {
        &self.faces
    }
    /// The three vertices of `f`, counter-clockwise.
    #[inline]
    pub fn face_vertices(&self, f: FaceId) -> [VertexId; 3] {
        self.faces[f]
    }
    /// The halfedges of `f`: `[v0->v1, v1->v2, v2->v0]`.
    #[inline]
    pub fn face_halfedges(&self, f: FaceId) -> [HalfedgeId; 3] {
        self.face_halfedges[f]
    }
    /// Component of each face.
    pub fn face_components(&self) -> &FaceData<ComponentId> {
        &self.face_component
    }
    /// Component of face `f`.
    #[inline]
    pub fn face_component(&self, f: FaceId) -> ComponentId {
        self.face_component[f]
    }
    /// Component of vertex `v` (every vertex is used by a face).
    pub fn vertex_component(&self, v: VertexId) -> ComponentId {
        let h = self.vertex_first_out[v];
        self.face_component[self.he_face[h].expect("first outgoing halfedge is interior")]
    }
    /// Tail (origin) of `h`.
    #[inline]
    pub fn tail(&self, h: HalfedgeId) -> VertexId {
        self.he_tail[h]
    }
    /// Tip (destination) of `h`.
    #[inline]
    pub fn tip(&self, h: HalfedgeId) -> VertexId {
        self.he_tail[h.twin()]
    }
    /// Face of `h`, `None` for a boundary halfedge.
    #[inline]
    pub fn face(&self, h: HalfedgeId) -> Option<FaceId> {
        self.he_face[h]
    }
    /// Local index `i` of interior halfedge `h` in its face (`v_i -> v_{i+1}`).
    #[inline]
    pub fn local_index(&self, h: HalfedgeId) -> usize {
        self.he_local[h] as usize
    }
    /// Next halfedge in the same face (interior `h`), or along the boundary loop
    /// (boundary `h`, in the boundary halfedges' own direction).
    #[inline]
    pub fn next(&self, h: HalfedgeId) -> HalfedgeId {
        match self.he_face[h] {
            Some(f) => self.face_halfedges[f][(self.he_local[h] as usize + 1) % 3],
            None => self.he_next_boundary[h],
        }
    }
    /// Previous halfedge in the same face. Only for interior halfedges.
    #[inline]
    pub fn prev(&self, h: HalfedgeId) -> HalfedgeId {
        let f = self.he_face[h].expect("prev() of a boundary halfedge");
        self.face_halfedges[f][(self.he_local[h] as usize + 2) % 3]
    }
    /// The corner opposite interior halfedge `h`.
    #[inline]
    pub fn opposite_corner(&self, h: HalfedgeId) -> CornerId {
        let f = self.he_face[h].expect("opposite_corner() of a boundary halfedge");
        CornerId::new(3 * f.idx() + (self.he_local[h] as usize + 2) % 3)
    }
    /// The corner at the tail of interior halfedge `h`.
    #[inline]
    pub fn tail_corner(&self, h: HalfedgeId) -> CornerId {
        let f = self.he_face[h].expect("tail_corner() of a boundary halfedge");
        CornerId::new(3 * f.idx() + self.he_local[h] as usize)
    }
    /// Vertex of corner `c`.
    #[inline]
    pub fn corner_vertex(&self, c: CornerId) -> VertexId {
        self.faces[FaceId::new(c.idx() / 3)][c.idx() % 3]
    }
    /// Face of corner `c`.
    #[inline]
    pub fn corner_face(&self, c: CornerId) -> FaceId {
        FaceId::new(c.idx() / 3)
    }
    /// The halfedge `2e` of edge `e` (always interior).
    #[inline]
    pub fn edge_halfedge(&self, e: EdgeId) -> HalfedgeId {
        HalfedgeId(2 * e.0)
    }
    /// The endpoints of `e`: tail and tip of its halfedge `2e`.
    #[inline]
    pub fn edge_vertices(&self, e: EdgeId) -> [VertexId; 2] {
        let h = self.edge_halfedge(e);
        [self.tail(h), self.tip(h)]
    }
    /// The faces of `e`: the face of `2e`, and that of `2e + 1` (`None` on the boundary).
    #[inline]
    pub fn edge_faces(&self, e: EdgeId) -> (FaceId, Option<FaceId>) {
        let h = self.edge_halfedge(e);
        (
            self.he_face[h].expect("halfedge 2e is interior"),
            self.he_face[h.twin()],
        )
    }
    /// True when `e` has a single face.
    #[inline]
    pub fn is_boundary_edge(&self, e: EdgeId) -> bool {
        self.he_face[HalfedgeId(2 * e.0 + 1)].is_none()
    }
    /// True when `v` lies on a boundary loop.
    #[inline]
    pub fn is_boundary_vertex(&self, v: VertexId) -> bool {
        self.vertex_is_boundary[v]
    }
    /// The outgoing halfedges of `v` in counter-clockwise order. For a boundary
    /// vertex the walk starts at the interior halfedge along one boundary edge and
    /// ends with the boundary halfedge (no face) along the other.
    pub fn outgoing(&self, v: VertexId) -> Outgoing<'_> {
        let start = self.vertex_first_out[v];
        Outgoing {
            mesh: self,
            start,
            current: Some(start),
        }
    }
    /// Number of outgoing halfedges of `v` (its faces, plus one on the boundary).
    pub fn vertex_degree(&self, v: VertexId) -> usize {
        self.outgoing(v).count()
    }
    /// The neighbouring faces of `f` across its halfedges `[0, 1, 2]`.
    pub fn face_neighbors(&self, f: FaceId) -> [Option<FaceId>; 3] {
        let hs = self.face_halfedges[f];
        [
            self.he_face[hs[0].twin()],
            self.he_face[hs[1].twin()],
            self.he_face[hs[2].twin()],
        ]
    }

    /// The boundary loops, each as its interior halfedges in walking order (surface
    /// on the left). Loops are ordered by their smallest halfedge id and each loop
    /// starts at its smallest interior halfedge id.
    pub fn boundary_loops(&self) -> Vec<Vec<HalfedgeId>> {
        let mut seen = vec![false; self.n_halfedges()];
        let mut loops = Vec::new();
        for h in self.halfedges() {
            if self.he_face[h].is_some() || seen[h.idx()] {
                continue;
            }
            // Collect the boundary halfedges of this loop (their own direction).
            let mut bl = Vec::new();
            let mut b = h;
            loop {
                seen[b.idx()] = true;
                bl.push(b);
                b = self.next(b);
                if b == h {
                    break;
                }
            }
            // Interior walk = twins in reverse order.
            let mut walk: Vec<HalfedgeId> = bl.iter().rev().map(|b| b.twin()).collect();
            let imin = walk
                .iter()
                .enumerate()
                .min_by_key(|(_, h)| **h)
                .map(|(i, _)| i)
                .unwrap_or(0);
            walk.rotate_left(imin);
            loops.push(walk);
        }
        loops.sort_by_key(|l| l.iter().min().copied());
        loops
    }

    /// Per-component topology: faces, vertices, edges, boundary loops, Euler
    /// characteristic and genus (`chi = 2 - 2g - b`).
    pub fn component_topology(&self) -> Vec<ComponentTopology> {
        let nc = self.n_components;
        let mut t = vec![ComponentTopology::default(); nc];
        for f in self.face_ids() {
            t[self.face_component[f].idx()].n_faces += 1;
        }
        for v in self.vertices() {
            t[self.vertex_component(v).idx()].n_vertices += 1;
        }
        for e in self.edges() {
            let (f, _) = self.edge_faces(e);
            t[self.face_component[f].idx()].n_edges += 1;
        }
        for l in self.boundary_loops() {
            let f = self.he_face[l[0]].expect("interior walk halfedge");
            t[self.face_component[f].idx()].n_boundary_loops += 1;
        }
        for c in &mut t {
            c.euler_characteristic = c.n_vertices as i64 - c.n_edges as i64 + c.n_faces as i64;
            c.genus = ((2 - c.n_boundary_loops as i64 - c.euler_characteristic) / 2) as u32;
        }
        t
    }
}

/// Counts for one connected component.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ComponentTopology {
    /// Vertices.
    pub n_vertices: usize,
    /// Edges.
    pub n_edges: usize,
    /// Faces.
    pub n_faces: usize,
    /// Boundary loops.
    pub n_boundary_loops: usize,
    /// `V - E + F`.
    pub euler_characteristic: i64,
    /// `(2 - b - chi) / 2`.
    pub genus: u32,
}

/// Iterator over the outgoing halfedges of a vertex, counter-clockwise.
pub struct Outgoing<'a> {
    mesh: &'a ManifoldMesh,
    start: HalfedgeId,
    current: Option<HalfedgeId>,
}

impl Iterator for Outgoing<'_> {
    type Item = HalfedgeId;
    fn next(&mut self) -> Option<HalfedgeId> {
        let h = self.current?;
        // CCW successor: twin(prev(h)) for interior h; a boundary outgoing halfedge ends the walk.
        self.current = match self.mesh.he_face[h] {
            None => None,
            Some(_) => {
                let n = self.mesh.prev(h).twin();
                if n == self.start {
                    None
                } else {
                    Some(n)
                }
            }
        };
        Some(h)
    }
}

impl HalfedgeId {
    /// The oppositely directed halfedge of the same edge.
    #[inline]
    pub fn twin(self) -> HalfedgeId {
        HalfedgeId(self.0 ^ 1)
    }
    /// The edge of this halfedge.
    #[inline]
    pub fn edge(self) -> EdgeId {
        EdgeId(self.0 >> 1)
    }
}
