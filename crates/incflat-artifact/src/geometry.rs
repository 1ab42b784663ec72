//! `GEOM`: the decisions of `discrete-geometry` that later stages must see
//! identically: the tree-cotree decomposition and the generator loops built
//! from it, plus per-component topology and curvature totals for reference.
//!
//! Derived quantities (lengths, angles, Laplacian, curvature) are not stored:
//! every stage recomputes them from the mesh through `discrete-geometry`.
//!
//! Halfedge and edge ids refer to the connectivity that `incflat-mesh` builds
//! deterministically from the MESH artifact's face list (see docs/formats.md).
//!
//! Schema history: v1 (current).

use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::{Kind, Payload, Summary};

/// The current GEOM payload.
pub type Geometry = v1::Geometry;

/// Schema version 1.
pub mod v1 {
    use super::*;

    /// Per-component summary.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct Component {
        /// Vertices, edges, faces.
        pub n_vertices: u64,
        /// Edges.
        pub n_edges: u64,
        /// Faces.
        pub n_faces: u64,
        /// Boundary loops.
        pub n_boundary_loops: u64,
        /// Euler characteristic.
        pub euler_characteristic: i64,
        /// Genus.
        pub genus: u64,
        /// Root vertex of the primal tree.
        pub root_vertex: u32,
        /// Root face of the dual tree.
        pub root_face: u32,
        /// Sum of angle defects at interior vertices (radians).
        pub interior_curvature: f64,
        /// Sum of geodesic curvatures (pi minus angle sum) at boundary vertices (radians).
        pub boundary_curvature: f64,
        /// `interior + boundary - 2 pi chi` (radians).
        pub gauss_bonnet_residual: f64,
    }

    /// A generator loop: a closed chain of faces, consecutive faces sharing an edge
    /// (the last shares one with the first).
    #[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
    pub struct Generator {
        /// Component.
        pub component: u32,
        /// 0: homology handle loop closed by a leftover edge; 1: loop around a boundary.
        pub kind: u8,
        /// For kind 0 the leftover edge id; for kind 1 the boundary loop index (into `boundary_loops`).
        pub index: u32,
        /// The face chain.
        pub faces: Vec<u32>,
    }

    /// A boundary loop.
    #[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
    pub struct BoundaryLoop {
        /// Component.
        pub component: u32,
        /// Vertices in walking order, surface on the left.
        pub vertices: Vec<u32>,
    }

    /// The GEOM payload.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct Geometry {
        /// Per-component topology and curvature totals.
        pub components: Vec<Component>,
        /// Primal spanning tree: for each vertex, the halfedge from its parent to it,
        /// or `u32::MAX` at a root (len = #V).
        pub primal_parent: Vec<u32>,
        /// Dual spanning tree: for each face, the halfedge of this face whose twin lies
        /// in the parent face, or `u32::MAX` at a root (len = #F).
        pub dual_parent: Vec<u32>,
        /// Edges in neither tree nor on the boundary (2g per component), ascending.
        pub leftover_edges: Vec<u32>,
        /// All boundary loops, ordered as `incflat-mesh` lists them.
        pub boundary_loops: Vec<BoundaryLoop>,
        /// Generator loops: per component the handle loops (by edge id), then the
        /// loops around every boundary but the last of that component.
        pub generators: Vec<Generator>,
    }

    impl Payload for Geometry {
        const KIND: Kind = Kind::GEOM;
        const SCHEMA: u16 = 1;
    }
}

impl Summary for v1::Geometry {
    fn summary(&self) -> Vec<(String, serde_json::Value)> {
        let comps: Vec<_> = self
            .components
            .iter()
            .map(|c| {
                json!({"V": c.n_vertices, "E": c.n_edges, "F": c.n_faces, "chi": c.euler_characteristic,
                    "genus": c.genus, "boundary_loops": c.n_boundary_loops,
                    "interior_curvature": c.interior_curvature, "boundary_curvature": c.boundary_curvature,
                    "gauss_bonnet_residual": c.gauss_bonnet_residual})
            })
            .collect();
        let handles = self.generators.iter().filter(|g| g.kind == 0).count();
        let around = self.generators.len() - handles;
        vec![
            ("components".into(), json!(comps)),
            ("vertices".into(), json!(self.primal_parent.len())),
            ("faces".into(), json!(self.dual_parent.len())),
            (
                "generators".into(),
                json!({"handle": handles, "boundary": around,
                "total_faces": self.generators.iter().map(|g| g.faces.len()).sum::<usize>()}),
            ),
            ("boundary_loops".into(), json!(self.boundary_loops.len())),
        ]
    }
}
