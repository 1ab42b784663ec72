//! Conversion to the CONE artifact DTO.

use incflat_artifact::cones::v1 as dto;

use crate::round::{LoopRounding, RoundedCones};

/// The CONE payload.
pub fn to_payload(origin: &str, r: &RoundedCones, loops: &[LoopRounding]) -> dto::Cones {
    dto::Cones {
        origin: origin.into(),
        cones: r.cones.iter().map(|&(v, k)| dto::Cone { vertex: v.0, k }).collect(),
        loops: loops
            .iter()
            .enumerate()
            .map(|(i, l)| dto::LoopHolonomy {
                generator: i as u32,
                angle: l.angle,
                k: l.k,
            })
            .collect(),
        phi: r.phi.iter().copied().collect(),
        rounding: r
            .order
            .iter()
            .map(|s| dto::RoundingStep {
                vertex: s.vertex.0,
                curvature: s.curvature,
                k: s.k,
                energy: s.energy,
            })
            .collect(),
        components: r
            .components
            .iter()
            .map(|c| dto::Component {
                n_cones: c.n_cones as u64,
                sum_k: c.sum_k,
                four_chi: c.four_chi,
                n_boundary_loops: c.n_boundary_loops as u64,
                energy: c.energy,
            })
            .collect(),
    }
}
