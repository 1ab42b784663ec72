//! `PARM`: the final seamless parametrization, written by `arap-global`.
//!
//! Schema history: v1 (current).

use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::{Kind, Payload, Summary};

/// The current PARM payload.
pub type Param = v1::Param;

/// Schema version 1.
pub mod v1 {
    use super::*;

    /// Quality of the parametrization. Distortion of a triangle is the ARAP
    /// deviation from isometry `min_{R in SO(2)} ||J - R||_F` (paper section 7).
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct Metrics {
        /// Mean distortion over triangles (the paper's Table 1 `D_final`).
        pub mean_distortion: f64,
        /// Area-weighted mean distortion.
        pub area_weighted_distortion: f64,
        /// Largest distortion.
        pub max_distortion: f64,
        /// Fraction of triangles with distortion below 0.2 (paper figure 17).
        pub fraction_below_0_2: f64,
        /// Triangles whose UV orientation is reversed or degenerate (`det J <= 0`).
        pub flipped: u64,
        /// The ARAP energy `sum_f A_f min_R ||J_f - R||^2` (eq. 9).
        pub energy: f64,
        /// Cones of the CONE artifact.
        pub n_cones: u64,
        /// Seam edges.
        pub n_seam_edges: u64,
        /// Total 3D length of the seam edges.
        pub seam_length: f64,
        /// Largest seam residual `|d1 - i^k d0|` over seam edges, where `d0`, `d1`
        /// are the UV edge vectors on the two sides, relative to the UV bounding
        /// box diagonal.
        pub max_seam_residual: f64,
        /// Largest distance of `UV angle sum - (2 pi - k pi/2)` to a multiple of
        /// `2 pi` over the cones (radians): the rotation the seams impose, always
        /// round-off.
        pub max_cone_angle_error: f64,
        /// Cones whose UV angle sum differs from `2 pi - k pi/2` by a non-zero
        /// multiple of `2 pi`: the fan around the cone realizes its angle with an
        /// inverted (folded) triangle.
        pub folded_cones: u64,
        /// Interior vertices that are not cones but whose UV angle sum is not
        /// `2 pi` (a multiple of it, since the seams impose the rotation): branch
        /// points where the map wraps around a vertex more than once.
        pub branch_points: u64,
        /// Total UV area over total 3D area.
        pub area_ratio: f64,
        /// Smallest `det J` (UV area over 3D area) of a triangle; negative when a
        /// triangle is flipped, near 0 when one is nearly collapsed.
        pub min_det: f64,
    }

    /// The PARM payload.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct Param {
        /// UV of every wedge (cut-mesh vertex).
        pub uvs: Vec<[f64; 2]>,
        /// The wedge of every corner (len = 3 #F; corner `3f + i` at face `f`'s
        /// vertex `i`).
        pub corner_uv: Vec<u32>,
        /// Distortion `min_R ||J - R||_F` per face (len = #F).
        pub distortion: Vec<f64>,
        /// Initialization: `cross-field` (paper 6.2) or `lscm`.
        pub init: String,
        /// Local-global iterations run.
        pub iterations: u32,
        /// Whether the relative energy change fell below the tolerance.
        pub converged: bool,
        /// ARAP energy after the initialization and after each iteration.
        pub energy_history: Vec<f64>,
        /// Free translations of the seamless space (one complex unknown each).
        pub n_free_translations: u64,
        /// Flip-repair rounds run (config `flip_repair_rounds`; 0 when off or
        /// nothing was flipped).
        pub repair_rounds: u32,
        /// Flipped triangles before the flip repair.
        pub flipped_before_repair: u64,
        /// Quality figures.
        pub metrics: Metrics,
    }

    impl Payload for Param {
        const KIND: Kind = Kind::PARM;
        const SCHEMA: u16 = 1;
    }
}

impl Summary for v1::Param {
    fn summary(&self) -> Vec<(String, serde_json::Value)> {
        let m = &self.metrics;
        vec![
            ("faces".into(), json!(self.distortion.len())),
            ("uvs".into(), json!(self.uvs.len())),
            (
                "arap".into(),
                json!({"init": self.init, "iterations": self.iterations, "converged": self.converged,
                       "energy": m.energy, "repair_rounds": self.repair_rounds,
                       "flipped_before_repair": self.flipped_before_repair}),
            ),
            (
                "distortion".into(),
                json!({"mean": m.mean_distortion, "area_weighted": m.area_weighted_distortion,
                       "max": m.max_distortion, "below_0_2": m.fraction_below_0_2, "flipped": m.flipped,
                       "min_det": m.min_det}),
            ),
            (
                "seams".into(),
                json!({"edges": m.n_seam_edges, "length": m.seam_length, "max_residual": m.max_seam_residual,
                       "cones": m.n_cones, "max_cone_angle_error": m.max_cone_angle_error,
                       "folded_cones": m.folded_cones, "branch_points": m.branch_points}),
            ),
        ]
    }
}
