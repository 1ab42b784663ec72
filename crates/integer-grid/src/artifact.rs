//! Writing the GRID artifact.

use incflat_artifact::grid::v1 as dto;

use crate::lattice::What;
use crate::GridMap;

/// The GRID payload of a map; `seamless_mean_distortion` is the PARM map's.
pub fn to_payload(g: &GridMap, seamless_mean_distortion: f64) -> dto::Grid {
    dto::Grid {
        uvs: g.uv.iter().map(|z| [z.re, z.im]).collect(),
        corner_uv: g.space.cut().corner_wedge().iter().copied().collect(),
        distortion: g.distortion.clone(),
        scale: g.scale,
        requested_quads: g.requested_quads,
        achieved_quads: g.achieved_quads,
        transitions: g
            .transitions
            .iter()
            .map(|&(chain, k, t)| dto::Transition {
                chain,
                k,
                translation: t,
            })
            .collect(),
        cones: g
            .cones
            .iter()
            .map(|&(v, k, uv)| dto::GridCone { vertex: v.0, k, uv })
            .collect(),
        rounding: g
            .steps
            .iter()
            .map(|s| {
                let (what, index) = match g.lattice.basis[s.variable]
                    .condition
                    .map(|c| g.lattice.conditions[c].what)
                {
                    Some(What::Cone { vertex, .. }) => (0, vertex.0),
                    Some(What::Chain { chain, .. }) => (1, chain),
                    None => (2, s.variable as u32),
                };
                dto::RoundingStep {
                    what,
                    index,
                    relaxed: [s.relaxed.re, s.relaxed.im],
                    rounded: [s.rounded.0, s.rounded.1],
                }
            })
            .collect(),
        attempts: g
            .attempts
            .iter()
            .map(|a| dto::Attempt {
                scale: a.scale,
                quads: a.quads,
                invalid: a.invalid,
                stalled: a.stalled,
            })
            .collect(),
        energy_history: g.refined.history.clone(),
        iterations: g.refined.iterations,
        repair_rounds: g.refined.repair_rounds,
        max_translation_deviation: g.max_translation_deviation,
        max_cone_deviation: g.max_cone_deviation,
        metrics: g.metrics.clone(),
        seamless_mean_distortion,
        warnings: g.warnings.clone(),
    }
}
