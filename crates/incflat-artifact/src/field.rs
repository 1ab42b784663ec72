//! `XFLD`: the cut, its seam rotations and the cross-field, written by
//! `cross-field`.
//!
//! Schema history: v1 (current).

use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::{Kind, Payload, Summary};

/// The current XFLD payload.
pub type Field = v1::Field;

/// Schema version 1.
pub mod v1 {
    use super::*;

    /// A seam chain: consecutive seam edges between two chain ends (cones,
    /// branch points of the cut, boundary vertices). The rotation is the same
    /// along a chain when measured in its walking direction (per edge, `seam_k`
    /// follows the edge's own halfedge `2e`, so it reads `k` or `4 - k`), and the
    /// two sides of a chain differ by that rotation plus one translation.
    #[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
    pub struct Chain {
        /// Vertices along the chain (first and last are the ends).
        pub vertices: Vec<u32>,
        /// Seam edges along the chain, in order.
        pub edges: Vec<u32>,
    }

    /// The XFLD payload.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct Field {
        /// Seam edges, ascending.
        pub seam_edges: Vec<u32>,
        /// For each seam edge (same order), `k_e` in `0..4`: the parametrization on
        /// the side of halfedge `2e + 1` is the one on the side of `2e` rotated by
        /// `k_e pi/2`.
        pub seam_k: Vec<u8>,
        /// The seam chains.
        pub chains: Vec<Chain>,
        /// Cross-field angle per face (radians) from the face's first edge
        /// `v0 -> v1`, counter-clockwise about its normal (len = #F).
        pub theta: Vec<f64>,
        /// Energy of eq. 10 at the minimum (rad^2).
        pub energy: f64,
    }

    impl Payload for Field {
        const KIND: Kind = Kind::XFLD;
        const SCHEMA: u16 = 1;
    }
}

impl Summary for v1::Field {
    fn summary(&self) -> Vec<(String, serde_json::Value)> {
        let mut by_k = [0u64; 4];
        for &k in &self.seam_k {
            by_k[usize::from(k.min(3))] += 1;
        }
        vec![
            (
                "seams".into(),
                json!({"edges": self.seam_edges.len(), "chains": self.chains.len(), "by_k": by_k}),
            ),
            ("faces".into(), json!(self.theta.len())),
            ("energy".into(), json!(self.energy)),
        ]
    }
}
