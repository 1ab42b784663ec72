//! `GRID`: the integer-grid map, written by `integer-grid`.
//!
//! UVs are in grid units (one unit is one quad edge). Every seam chain's
//! transition is a rotation by `k pi/2` and an integer translation, every cone
//! sits on an integer point, and no triangle is flipped or degenerate.
//!
//! Schema history: v1 (current).

use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::param::v1::Metrics;
use crate::{Kind, Payload, Summary};

/// The current GRID payload.
pub type Grid = v1::Grid;

/// Schema version 1.
pub mod v1 {
    use super::*;

    /// The transition of one seam chain: `u_right = i^k u_left + t`, with
    /// left the faces on the left of the chain's walking direction (its vertex
    /// order in the XFLD artifact).
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
    pub struct Transition {
        /// Index into the XFLD artifact's chains.
        pub chain: u32,
        /// Rotation `k pi/2`, `k` in `0..4`.
        pub k: u8,
        /// The integer translation `t`.
        pub translation: [i64; 2],
    }

    /// A cone and its integer position.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
    pub struct GridCone {
        /// Vertex id (of the MESH artifact).
        pub vertex: u32,
        /// Cone index.
        pub k: i32,
        /// Its UV in the wedge of its first corner (every other wedge of the
        /// cone differs from it by a grid automorphism).
        pub uv: [i64; 2],
    }

    /// One step of the greedy rounding.
    #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
    pub struct RoundingStep {
        /// 0: a cone position (`index` is a vertex id); 1: a chain translation
        /// (`index` is the chain); 2: a combination of them (`index` is the
        /// variable's place in the stage's lattice basis).
        pub what: u8,
        /// Vertex or chain.
        pub index: u32,
        /// Its value in the relaxed solution just before it was fixed.
        pub relaxed: [f64; 2],
        /// The integer it was fixed to.
        pub rounded: [i64; 2],
    }

    /// One attempt at a scale (the stage retries at another scale when the
    /// quad count misses the request or the map is not valid).
    #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
    pub struct Attempt {
        /// Grid units per mesh unit.
        pub scale: f64,
        /// UV area of the attempt's map (the quad count on a closed surface).
        pub quads: f64,
        /// Flipped or degenerate triangles and folded fans after the attempt's
        /// minimization (0 when `stalled`).
        pub invalid: u64,
        /// The walk from the seamless map to the integers stopped: a triangle
        /// would have had to degenerate.
        pub stalled: bool,
    }

    /// The GRID payload.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct Grid {
        /// UV of every wedge, in grid units.
        pub uvs: Vec<[f64; 2]>,
        /// The wedge of every corner (len = 3 #F).
        pub corner_uv: Vec<u32>,
        /// Distortion `min_R ||J - R||_F` per face of the map scaled back to
        /// mesh units (len = #F).
        pub distortion: Vec<f64>,
        /// Grid units per mesh unit of the written map.
        pub scale: f64,
        /// The quad count asked for (from `--quads`, or from `--edge` and the
        /// mesh area).
        pub requested_quads: f64,
        /// The UV area of the map: its quad count on a closed surface.
        pub achieved_quads: f64,
        /// Every seam chain's transition.
        pub transitions: Vec<Transition>,
        /// Every cone and its integer position.
        pub cones: Vec<GridCone>,
        /// The greedy rounding, in order.
        pub rounding: Vec<RoundingStep>,
        /// The attempts, the written one last.
        pub attempts: Vec<Attempt>,
        /// ARAP energy (grid units) after the integer solve and after each
        /// iteration of the minimization with the integers fixed.
        pub energy_history: Vec<f64>,
        /// Iterations of that minimization.
        pub iterations: u32,
        /// Flip-repair rounds it needed.
        pub repair_rounds: u32,
        /// Largest distance of a chain translation's coordinate to its integer.
        pub max_translation_deviation: f64,
        /// Largest distance of a cone UV coordinate (any wedge) to its integer.
        pub max_cone_deviation: f64,
        /// Quality of the map scaled back to mesh units (as in PARM).
        pub metrics: Metrics,
        /// Distortion of the seamless map it was made from (PARM mean), for comparison.
        pub seamless_mean_distortion: f64,
        /// What the user should know (a density changed to make the map valid, ...).
        pub warnings: Vec<String>,
    }

    impl Payload for Grid {
        const KIND: Kind = Kind::GRID;
        const SCHEMA: u16 = 1;
    }
}

impl Summary for v1::Grid {
    fn summary(&self) -> Vec<(String, serde_json::Value)> {
        let m = &self.metrics;
        vec![
            ("faces".into(), json!(self.distortion.len())),
            ("uvs".into(), json!(self.uvs.len())),
            (
                "grid".into(),
                json!({"scale": self.scale, "requested_quads": self.requested_quads,
                       "achieved_quads": self.achieved_quads, "attempts": self.attempts.len(),
                       "transitions": self.transitions.len(), "cones": self.cones.len(),
                       "max_translation_deviation": self.max_translation_deviation,
                       "max_cone_deviation": self.max_cone_deviation, "warnings": self.warnings}),
            ),
            (
                "distortion".into(),
                json!({"mean": m.mean_distortion, "area_weighted": m.area_weighted_distortion,
                       "max": m.max_distortion, "below_0_2": m.fraction_below_0_2, "flipped": m.flipped,
                       "min_det": m.min_det, "seamless_mean": self.seamless_mean_distortion}),
            ),
            (
                "minimization".into(),
                json!({"iterations": self.iterations, "repair_rounds": self.repair_rounds,
                       "energy": self.energy_history.last().copied().unwrap_or(0.0)}),
            ),
        ]
    }
}
