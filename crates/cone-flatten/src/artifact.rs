//! Conversion of a [`Flattening`] to the CAND artifact DTO.

use incflat_artifact::candidates::v1 as dto;

use crate::Flattening;

/// The CAND payload of a flattening.
pub fn to_payload(f: &Flattening) -> dto::Candidates {
    dto::Candidates {
        candidates: f
            .candidates
            .iter()
            .map(|&(v, k)| dto::Candidate {
                vertex: v.0,
                curvature: k,
            })
            .collect(),
        phi: f.phi.iter().copied().collect(),
        components: f
            .components
            .iter()
            .map(|c| dto::Component {
                n_steps: c.n_steps,
                n_solves: c.n_solves,
                final_eps: c.final_eps,
                n_candidates: c.n_candidates as u64,
                max_abs_curvature: c.max_abs_curvature,
                energy: c.energy,
                max_flat_residual: c.max_flat_residual,
                stop_reason: c.stop_reason.into(),
            })
            .collect(),
        history: f
            .history
            .iter()
            .map(|s| dto::Step {
                component: s.component,
                eps: s.eps,
                n_new: s.n_new,
                n_forced: s.n_forced,
                n_flattened: s.n_flattened,
                n_unflattened: s.n_unflattened,
                energy: s.energy,
            })
            .collect(),
    }
}
