//! `CONE`: rounded cones and loop holonomies, written by `cone-round` (from
//! flattening candidates, or imported from another method).
//!
//! Schema history: v1 (current).

use serde::{Deserialize, Serialize};
use serde_json::json;

use crate::{Kind, Payload, Summary};

/// The current CONE payload.
pub type Cones = v1::Cones;

/// Schema version 1.
pub mod v1 {
    use super::*;

    /// A cone: curvature `k pi / 2`, cone angle `2 pi - k pi / 2`.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
    pub struct Cone {
        /// Vertex id (of the MESH artifact).
        pub vertex: u32,
        /// Cone index, non-zero, below 4.
        pub k: i32,
    }

    /// A rounded generator-loop holonomy.
    #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
    pub struct LoopHolonomy {
        /// Index into the GEOM artifact's `generators`.
        pub generator: u32,
        /// Holonomy angle of the conformal metric before rounding (radians, eq. 2).
        pub angle: f64,
        /// Rounded holonomy `k pi / 2` (as a rotation only `k mod 4` matters).
        pub k: i32,
    }

    /// One rounding step.
    #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
    pub struct RoundingStep {
        /// Vertex rounded.
        pub vertex: u32,
        /// Its curvature just before rounding (radians).
        pub curvature: f64,
        /// The index it was rounded to (0: it became flat).
        pub k: i32,
        /// `sum_i A_i phi_i^2` after the step.
        pub energy: f64,
    }

    /// Per-component outcome.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct Component {
        /// Cones.
        pub n_cones: u64,
        /// Sum of the cone indices.
        pub sum_k: i64,
        /// `4 chi` on a closed component (the required sum); on a component with
        /// boundary the boundary takes `4 chi - sum_k`.
        pub four_chi: i64,
        /// Boundary loops.
        pub n_boundary_loops: u64,
        /// `sum_i A_i phi_i^2` of the final conformal metric.
        pub energy: f64,
    }

    /// The CONE payload.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct Cones {
        /// Where the cones come from: `rounding` or `import:<format>`.
        pub origin: String,
        /// Cones by vertex id.
        pub cones: Vec<Cone>,
        /// Rounded holonomies of the GEOM generators, in generator order.
        pub loops: Vec<LoopHolonomy>,
        /// Final log conformal scale factor per vertex (len = #V).
        pub phi: Vec<f64>,
        /// Rounding order (empty for imported cones).
        pub rounding: Vec<RoundingStep>,
        /// Per component.
        pub components: Vec<Component>,
    }

    impl Payload for Cones {
        const KIND: Kind = Kind::CONE;
        const SCHEMA: u16 = 1;
    }
}

impl Summary for v1::Cones {
    fn summary(&self) -> Vec<(String, serde_json::Value)> {
        let mut hist = std::collections::BTreeMap::new();
        for c in &self.cones {
            *hist.entry(c.k).or_insert(0u64) += 1;
        }
        let comps: Vec<_> = self
            .components
            .iter()
            .map(|c| {
                json!({"cones": c.n_cones, "sum_k": c.sum_k, "four_chi": c.four_chi,
                "boundary_loops": c.n_boundary_loops, "energy": c.energy})
            })
            .collect();
        vec![
            ("origin".into(), json!(self.origin)),
            ("cones".into(), json!({"count": self.cones.len(), "by_k": hist})),
            (
                "loops".into(),
                json!(self.loops.iter().map(|l| l.k).collect::<Vec<_>>()),
            ),
            ("components".into(), json!(comps)),
        ]
    }
}
