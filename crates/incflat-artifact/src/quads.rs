//! `QUAD`: the quad mesh extracted from an integer-grid map, written by
//! `quad-extract`.
//!
//! Schema history: v1 (current).

use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::{Kind, Payload, Summary};

/// The current QUAD payload.
pub type Quads = v1::Quads;

/// Schema version 1.
pub mod v1 {
    use super::*;

    /// Where a quad vertex lies on the input surface.
    #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
    pub struct Source {
        /// 0: at a mesh vertex, 1: inside a mesh edge, 2: inside a face.
        pub kind: u8,
        /// That vertex, edge or face (MESH artifact ids; edges as numbered by
        /// the mesh's halfedge structure, `e` for halfedges `2e, 2e + 1`).
        pub element: u32,
        /// A face (MESH artifact id) holding the point.
        pub face: u32,
        /// Barycentric coordinates in that face, in its vertex order.
        pub bary: [f64; 3],
    }

    /// An irregular quad vertex: a cone.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
    pub struct Irregular {
        /// The quad vertex.
        pub vertex: u32,
        /// Its valence (`4 - k` for a cone of index `k`).
        pub valence: u32,
        /// The cone's mesh vertex.
        pub cone: u32,
    }

    /// The QUAD payload.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct Quads {
        /// Base name of the input mesh file (from the MESH artifact).
        pub source_file: String,
        /// Quad vertex positions (on the input surface).
        pub positions: Vec<[f64; 3]>,
        /// Where each quad vertex lies on the input (len = #positions).
        pub sources: Vec<Source>,
        /// Quads, counter-clockwise as the input's faces.
        pub quads: Vec<[u32; 4]>,
        /// Each quad's corner UVs in grid units (integers, one chart per quad).
        pub quad_uv: Vec<[[i64; 2]; 4]>,
        /// Per quad distortion: `min_R ||J - R||_F` of its bilinear map at the
        /// centre, in units of the target edge length.
        pub distortion: Vec<f64>,
        /// Irregular vertices (exactly the cones).
        pub irregular: Vec<Irregular>,
        /// Target edge length in mesh units (one grid unit).
        pub edge_length: f64,
        /// Quad count the GRID artifact was asked for.
        pub requested_quads: f64,
        /// Fixed-point bits of the sanitized map.
        pub fixed_point_bits: u32,
    }

    impl Payload for Quads {
        const KIND: Kind = Kind::QUAD;
        const SCHEMA: u16 = 1;
    }
}

/// Mean and 95th percentile (nearest rank) of per-quad distortion.
pub fn mean_p95(d: &[f64]) -> (f64, f64) {
    if d.is_empty() {
        return (0.0, 0.0);
    }
    let mut s = d.to_vec();
    s.sort_by(f64::total_cmp);
    let mean = s.iter().sum::<f64>() / s.len() as f64;
    let rank = ((0.95 * s.len() as f64).ceil() as usize).clamp(1, s.len());
    (mean, s[rank - 1])
}

impl Summary for v1::Quads {
    fn summary(&self) -> Vec<(String, serde_json::Value)> {
        let (mean, p95) = mean_p95(&self.distortion);
        let mut val: Vec<u32> = self.irregular.iter().map(|i| i.valence).collect();
        val.sort_unstable();
        vec![
            ("vertices".into(), json!(self.positions.len())),
            ("quads".into(), json!(self.quads.len())),
            ("requested_quads".into(), json!(self.requested_quads)),
            (
                "irregular".into(),
                json!({"count": self.irregular.len(), "valences": val}),
            ),
            ("edge_length".into(), json!(self.edge_length)),
            ("distortion".into(), json!({"mean": mean, "p95": p95})),
        ]
    }
}
