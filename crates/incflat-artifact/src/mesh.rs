//! `MESH`: the validated, cleaned input mesh written by `mesh-io`.
//!
//! Schema history: v1; v2 (current) adds `other_input_positions`, the
//! positions of the input vertices no mesh vertex comes from (dropped or
//! welded), so that exports can restore the input's vertex list exactly. A v1
//! artifact decodes as v2 with that list empty.

use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::{Digest, Kind, Payload, Summary};

/// The current MESH payload.
pub type Mesh = v2::Mesh;

/// Schema version 1.
pub mod v1 {
    use super::*;

    /// Where the mesh came from.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct Source {
        /// Base name of the input file (never a path).
        pub file_name: String,
        /// Input format: `obj`, `off`, `ply`, `gltf`.
        pub format: String,
        /// SHA-256 of the input file.
        pub digest: Digest,
        /// Vertex count of the input file.
        pub n_input_vertices: u64,
        /// Polygon count of the input file.
        pub n_input_polygons: u64,
    }

    /// Topology of one connected component (faces joined through edges).
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
    pub struct Component {
        /// Vertices.
        pub n_vertices: u64,
        /// Edges.
        pub n_edges: u64,
        /// Faces.
        pub n_faces: u64,
        /// Boundary loops.
        pub n_boundary_loops: u64,
        /// Euler characteristic V - E + F.
        pub euler_characteristic: i64,
        /// Genus, from chi = 2 - 2g - b.
        pub genus: u64,
    }

    /// One kind of finding of validation.
    #[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
    pub struct Finding {
        /// Stable code, e.g. `unreferenced-vertices`, `flipped-faces`.
        pub code: String,
        /// What was done: `dropped`, `fixed`, `welded`, `reported`, `triangulated`.
        pub action: String,
        /// How many elements.
        pub count: u64,
        /// The first few elements, as messages naming them (at most 10).
        pub examples: Vec<String>,
    }

    /// The MESH payload.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct Mesh {
        /// Input file.
        pub source: Source,
        /// Vertex positions (len = #V), in input order with dropped vertices
        /// removed, then the vertices split off by repair.
        pub positions: Vec<[f64; 3]>,
        /// Triangles as 0-based vertex indices, counter-clockwise, consistently
        /// oriented (len = #F), in input order.
        pub faces: Vec<[u32; 3]>,
        /// For each vertex, the input vertex it came from (the smallest one when
        /// welded): strictly increasing, except for the vertices that repair
        /// split off a non-manifold vertex, which come last (see
        /// [`Mesh::is_split_copy`]).
        pub input_vertex: Vec<u32>,
        /// For each input vertex, its vertex here, or `u32::MAX` if dropped
        /// (len = `source.n_input_vertices`).
        pub vertex_of_input: Vec<u32>,
        /// For each triangle, the input polygon it came from (non-decreasing).
        pub input_face: Vec<u32>,
        /// For each triangle, its connected component (len = #F). Components are
        /// numbered in order of their first face.
        pub face_component: Vec<u32>,
        /// Per-component topology.
        pub components: Vec<Component>,
        /// Validation findings, in a fixed order.
        pub findings: Vec<Finding>,
    }

    impl Payload for Mesh {
        const KIND: Kind = Kind::MESH;
        const SCHEMA: u16 = 1;
    }
}

/// Schema version 2: v1 plus the positions of the input vertices that were
/// dropped or merged.
pub mod v2 {
    pub use super::v1::{Component, Finding, Source};
    use super::*;

    /// The MESH payload.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct Mesh {
        /// Input file.
        pub source: Source,
        /// Vertex positions (len = #V), in input order with dropped vertices
        /// removed, then the vertices split off by repair.
        pub positions: Vec<[f64; 3]>,
        /// Triangles as 0-based vertex indices, counter-clockwise, consistently
        /// oriented (len = #F), in input order.
        pub faces: Vec<[u32; 3]>,
        /// For each vertex, the input vertex it came from (the smallest one when
        /// welded): strictly increasing, except for the vertices that repair
        /// split off a non-manifold vertex, which come last (see
        /// [`Mesh::is_split_copy`]).
        pub input_vertex: Vec<u32>,
        /// For each input vertex, its vertex here, or `u32::MAX` if dropped
        /// (len = `source.n_input_vertices`).
        pub vertex_of_input: Vec<u32>,
        /// For each triangle, the input polygon it came from (non-decreasing).
        pub input_face: Vec<u32>,
        /// For each triangle, its connected component (len = #F). Components are
        /// numbered in order of their first face.
        pub face_component: Vec<u32>,
        /// Per-component topology.
        pub components: Vec<Component>,
        /// Validation findings, in a fixed order.
        pub findings: Vec<Finding>,
        /// The positions of the input vertices that are no vertex's
        /// `input_vertex` (unreferenced vertices, duplicates merged by welding),
        /// in input order (len = `n_input_vertices - #V`; empty when migrated
        /// from v1 or when one of them is not finite).
        pub other_input_positions: Vec<[f64; 3]>,
    }

    impl From<v1::Mesh> for Mesh {
        fn from(m: v1::Mesh) -> Self {
            Mesh {
                source: m.source,
                positions: m.positions,
                faces: m.faces,
                input_vertex: m.input_vertex,
                vertex_of_input: m.vertex_of_input,
                input_face: m.input_face,
                face_component: m.face_component,
                components: m.components,
                findings: m.findings,
                other_input_positions: Vec::new(),
            }
        }
    }

    impl Mesh {
        /// Whether vertex `v` was split off a non-manifold input vertex by
        /// repair (the input vertex's own vertex is `vertex_of_input`).
        pub fn is_split_copy(&self, v: usize) -> bool {
            self.input_vertex
                .get(v)
                .and_then(|&iv| self.vertex_of_input.get(iv as usize))
                .is_some_and(|&own| own as usize != v)
        }

        /// The input file's vertex list, followed by the vertices repair split
        /// off (in vertex order): every input vertex's position in input
        /// order, then the copies' positions; and for each vertex here its
        /// index in that list (the identity on the input's vertices when
        /// nothing was split). `None` when it cannot be restored (a v1
        /// artifact, or lengths that disagree).
        pub fn input_vertices(&self) -> Option<(Vec<[f64; 3]>, Vec<u32>)> {
            let n = usize::try_from(self.source.n_input_vertices).ok()?;
            let copies = (0..self.positions.len()).filter(|&v| self.is_split_copy(v)).count();
            if self.vertex_of_input.len() != n
                || self.input_vertex.len() != self.positions.len()
                || self.positions.len() + self.other_input_positions.len() != n + copies
            {
                return None;
            }
            let mut out = Vec::with_capacity(n + copies);
            let mut others = self.other_input_positions.iter();
            for (i, &v) in self.vertex_of_input.iter().enumerate() {
                let own = self.input_vertex.get(v as usize).is_some_and(|&iv| iv as usize == i);
                out.push(if own {
                    self.positions[v as usize]
                } else {
                    *others.next()?
                });
            }
            let mut index = self.input_vertex.clone();
            for v in 0..self.positions.len() {
                if self.is_split_copy(v) {
                    index[v] = u32::try_from(out.len()).ok()?;
                    out.push(self.positions[v]);
                }
            }
            Some((out, index))
        }
    }

    impl Payload for Mesh {
        const KIND: Kind = Kind::MESH;
        const SCHEMA: u16 = 2;
        fn decode_schema(schema: u16, bytes: &[u8]) -> Result<Self, String> {
            match schema {
                2 => crate::codec::decode(bytes),
                1 => crate::codec::decode::<v1::Mesh>(bytes).map(Into::into),
                _ => Err(format!("schema {schema} is not decodable")),
            }
        }
        fn supported_schemas() -> Vec<u16> {
            vec![1, 2]
        }
    }
}

impl Summary for v2::Mesh {
    fn summary(&self) -> Vec<(String, serde_json::Value)> {
        let comps: Vec<_> = self
            .components
            .iter()
            .map(|c| {
                json!({"V": c.n_vertices, "E": c.n_edges, "F": c.n_faces, "chi": c.euler_characteristic,
                       "genus": c.genus, "boundary_loops": c.n_boundary_loops})
            })
            .collect();
        let findings: Vec<_> = self
            .findings
            .iter()
            .map(|f| json!({"code": f.code, "action": f.action, "count": f.count}))
            .collect();
        vec![
            (
                "source".into(),
                json!({"file": self.source.file_name, "format": self.source.format,
                "input_vertices": self.source.n_input_vertices, "input_polygons": self.source.n_input_polygons}),
            ),
            ("vertices".into(), json!(self.positions.len())),
            ("faces".into(), json!(self.faces.len())),
            ("components".into(), json!(comps)),
            ("findings".into(), json!(findings)),
        ]
    }
}
