//! `CAND`: the cone candidates of `cone-flatten` (paper section 5, Flattening).
//!
//! Schema history: v1 (current).

use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::{Kind, Payload, Summary};

/// The current CAND payload.
pub type Candidates = v1::Candidates;

/// Schema version 1.
pub mod v1 {
    use super::*;

    /// One cone candidate: an interior vertex left unflattened.
    #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
    pub struct Candidate {
        /// Vertex id (of the MESH artifact).
        pub vertex: u32,
        /// Its curvature `K + (L phi)` in the final metric (radians).
        pub curvature: f64,
    }

    /// Per-component outcome.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct Component {
        /// Threshold steps taken (including those that needed no solve).
        pub n_steps: u64,
        /// Constrained solves.
        pub n_solves: u64,
        /// Final curvature threshold (radians).
        pub final_eps: f64,
        /// Candidates.
        pub n_candidates: u64,
        /// Largest |curvature| of a candidate (radians).
        pub max_abs_curvature: f64,
        /// `sum_i A_i phi_i^2` at the end.
        pub energy: f64,
        /// Largest |K + L phi| over flattened vertices (should be ~1e-12).
        pub max_flat_residual: f64,
        /// Why the loop stopped: `isolated`, `max-candidates`, `no-interior`.
        pub stop_reason: String,
    }

    /// One solve of the flattening loop.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct Step {
        /// Component.
        pub component: u32,
        /// Threshold at this step (radians).
        pub eps: f64,
        /// Vertices newly flattened by the threshold.
        pub n_new: u64,
        /// Vertices newly flattened by a safeguard rule (dipoles, clusters, max candidates).
        pub n_forced: u64,
        /// Flattened vertices |Omega| after the step.
        pub n_flattened: u64,
        /// Unflattened interior vertices after the step.
        pub n_unflattened: u64,
        /// `sum_i A_i phi_i^2` after the step.
        pub energy: f64,
    }

    /// The CAND payload.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct Candidates {
        /// Candidates, by vertex id.
        pub candidates: Vec<Candidate>,
        /// Final log conformal scale factor per vertex (len = #V).
        pub phi: Vec<f64>,
        /// Per-component outcome.
        pub components: Vec<Component>,
        /// One record per solve, in order. Wall-clock step times are not stored
        /// (artifacts are deterministic); `cone-flatten --stats` writes them to a
        /// JSON sidecar.
        pub history: Vec<Step>,
    }

    impl Payload for Candidates {
        const KIND: Kind = Kind::CAND;
        const SCHEMA: u16 = 1;
    }
}

impl Summary for v1::Candidates {
    fn summary(&self) -> Vec<(String, serde_json::Value)> {
        let pos = self.candidates.iter().filter(|c| c.curvature > 0.0).count();
        let max = self.candidates.iter().map(|c| c.curvature.abs()).fold(0.0f64, f64::max);
        let sum: f64 = self.candidates.iter().map(|c| c.curvature).sum();
        let comps: Vec<_> = self
            .components
            .iter()
            .map(|c| {
                json!({"steps": c.n_steps, "solves": c.n_solves, "final_eps": c.final_eps,
                    "candidates": c.n_candidates, "max_abs_curvature": c.max_abs_curvature,
                    "energy": c.energy, "max_flat_residual": c.max_flat_residual, "stop": c.stop_reason})
            })
            .collect();
        vec![
            (
                "candidates".into(),
                json!({"count": self.candidates.len(), "positive": pos,
                "negative": self.candidates.len() - pos, "max_abs_curvature": max, "sum_curvature": sum}),
            ),
            ("components".into(), json!(comps)),
            ("solves".into(), json!(self.history.len())),
        ]
    }
}
