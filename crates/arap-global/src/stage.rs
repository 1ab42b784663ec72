//! The `arap-global` binary's glue (the only module here that reads or writes
//! files, through `incflat-stage`): MESH + CONE + XFLD in, PARM out; and the
//! exit-code class of [`ParamError`].

use std::path::Path;

use incflat_arap::{ArapConfig, ArapError, SeamlessError};
use incflat_artifact::{cones::Cones, field::Field};
use incflat_mesh::VertexData;
use incflat_stage::{blame_producer, note, Failing, Failure, Run, StageError};

use crate::{parametrize_with_phi, ParamError, Seams};

impl Failing for ParamError {
    fn failure(&self) -> Failure {
        match self {
            ParamError::Seams(e) => seamless_failure(e),
            ParamError::Arap(e) => arap_failure(e),
        }
    }
}

/// The class of a seamless-space error: a seam array that does not fit the
/// mesh is a malformed XFLD artifact; rotations or translations that do not
/// fit together come from cross-field, which verified them: our bug.
pub fn seamless_failure(e: &SeamlessError) -> Failure {
    match e {
        SeamlessError::BadInput(_) => Failure::InvalidInput,
        SeamlessError::ChainRotation { .. }
        | SeamlessError::Holonomy { .. }
        | SeamlessError::Translations { .. }
        | SeamlessError::Gauge { .. } => Failure::Internal,
    }
}

/// The class of an ARAP error.
pub fn arap_failure(e: &ArapError) -> Failure {
    match e {
        ArapError::Config(_) => Failure::InvalidInput,
        ArapError::Geometry(g) => g.failure(),
        // The mollified metric has no zero-area frame on valid input; the
        // factorization and the iteration failed on valid input.
        ArapError::Degenerate { .. } | ArapError::Factorization(_) | ArapError::NonFinite { .. } => Failure::Numerical,
    }
}

/// The files of one run.
pub struct Files<'a> {
    /// The MESH artifact.
    pub mesh: &'a Path,
    /// The CONE artifact of the same mesh.
    pub cones: &'a Path,
    /// The XFLD artifact of the same mesh.
    pub field: &'a Path,
    /// The PARM artifact to write.
    pub output: &'a Path,
}

/// Global ARAP with exact seams under `cfg`; writes the PARM artifact.
pub fn run(files: &Files<'_>, cfg: &ArapConfig) -> Result<(), StageError> {
    let mut run = Run::new("arap-global", env!("CARGO_PKG_VERSION"));
    let (_, loaded) = mesh_io::read_mesh(&mut run, files.mesh)?;
    let cone_art = run.input::<Cones>(files.cones, "cones")?;
    let field_art = run.input::<Field>(files.field, "field")?;
    let payload = compute(
        &mut run,
        &loaded,
        &cone_art.payload,
        &field_art.payload,
        &field_art.provenance.producer,
        cfg,
    )?;
    run.write(files.output, cfg, &payload)
}

/// The PARM payload of a loaded mesh, a CONE payload and the XFLD payload of
/// those cones (made by `field_producer`: a failure on a field of ours is our
/// bug) under `cfg`; diagnostics go into `run`, the summary to stderr. What
/// [`run`] writes, without files (the `incflat` facade calls it in memory).
pub fn compute(
    run: &mut Run,
    loaded: &mesh_io::LoadedMesh,
    cones: &incflat_artifact::cones::v1::Cones,
    field: &incflat_artifact::field::v1::Field,
    field_producer: &str,
    cfg: &ArapConfig,
) -> Result<incflat_artifact::param::v1::Param, StageError> {
    let field = discrete_geometry::seams::from_field(&loaded.mesh, field)
        .map_err(|e| StageError::input(anyhow::anyhow!(e)).context("loading the XFLD artifact"))?;
    let phi = VertexData::from_vec(cones.phi.clone());
    let cones = mesh_io::stage::cone_list(cones);
    let seams = Seams {
        seams: &field.seams,
        k: &field.k,
        chains: &field.chains,
        cones: &cones,
    };
    let p = parametrize_with_phi(&loaded.mesh, &loaded.positions, seams, &field.theta, Some(&phi), cfg)
        .map_err(|e| blame_producer(e.into(), "XFLD", field_producer, &["cross-field"]))?;
    if let Some(u) = p.result.unfolding {
        let line = format!(
            "unfolding: {} folded cones -> {} in {} rounds ({} kept)",
            u.folded_before, u.folded_after, u.rounds, u.kept
        );
        note(&format!("arap-global: {line}"));
        run.diagnose(line);
    }
    let payload = crate::artifact::to_payload(&p, cfg.init);
    let m = &p.metrics;
    note(&format!(
        "arap-global: {} iterations ({}, within 1% of the final energy after {}), energy {:.6e}; distortion mean {:.4}, area-weighted {:.4}, max {:.3}, \
         {:.1}% below 0.2, {} flipped, {} cones folded, {} branch points, min det J {:.2e}; {} cones, {} seam edges, seam residual {:.1e}",
        p.result.iterations,
        if p.result.converged { "converged" } else { "not converged" },
        incflat_arap::iterations_within(&p.result.energy_history, 0.01),
        m.energy,
        m.mean_distortion,
        m.area_weighted_distortion,
        m.max_distortion,
        100.0 * m.fraction_below_0_2,
        m.flipped,
        m.folded_cones,
        m.branch_points,
        m.min_det,
        m.n_cones,
        m.n_seam_edges,
        m.max_seam_residual
    ));
    Ok(payload)
}

#[cfg(test)]
mod tests {
    use super::*;
    use incflat_mesh::VertexId;

    /// Seam data that does not fit together is our bug, not exit code 2; a
    /// failed factorization is numerical.
    #[test]
    fn internal_failures_are_not_invalid_input() {
        let e = ParamError::Seams(SeamlessError::Translations { vertex: VertexId(4) });
        assert_eq!(e.failure(), Failure::Internal);
        let e = ParamError::Seams(SeamlessError::BadInput("x".into()));
        assert_eq!(e.failure(), Failure::InvalidInput);
        let e = ParamError::Arap(ArapError::Factorization("x".into()));
        assert_eq!(e.failure(), Failure::Numerical);
        let e = ParamError::Arap(ArapError::Config("x".into()));
        assert_eq!(e.failure(), Failure::InvalidInput);
    }
}
