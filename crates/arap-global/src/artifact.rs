//! Writing the PARM artifact (the XFLD input is read by
//! `discrete_geometry::seams::from_field`).

use incflat_artifact::param::v1 as dto;

use crate::{uv_pairs, Init, Parametrization};

/// The PARM payload.
pub fn to_payload(p: &Parametrization, init: Init) -> dto::Param {
    dto::Param {
        uvs: uv_pairs(&p.result.uv),
        corner_uv: p.space.cut().corner_wedge().iter().copied().collect(),
        distortion: p.distortion.clone(),
        init: init.name().to_string(),
        iterations: p.result.iterations,
        converged: p.result.converged,
        energy_history: p.result.energy_history.clone(),
        n_free_translations: p.space.n_free_translations() as u64,
        repair_rounds: p.result.repair.len() as u32,
        flipped_before_repair: p
            .result
            .repair
            .first()
            .map_or(p.metrics.flipped, |r| r.flipped_before as u64),
        metrics: p.metrics.clone(),
    }
}
