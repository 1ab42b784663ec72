//! The `cross-field` binary's glue (the only module here that reads or writes
//! files, through `incflat-stage`): MESH + GEOM + CONE in, XFLD out; and the
//! exit-code class of every error of this crate.

use std::path::Path;

use discrete_geometry::seam_chains;
use incflat_artifact::{cones::Cones, geometry::Geometry};
use incflat_mesh::VertexId;
use incflat_stage::{blame_producer, note, Failing, Failure, NoConfig, Run, StageError};

use crate::{cross_field, seam_rotations, FieldError, SeamError};

impl Failing for SeamError {
    fn failure(&self) -> Failure {
        match self {
            // The CONE artifact's loop list does not fit the GEOM artifact.
            SeamError::LoopCount { .. } => Failure::InvalidInput,
            // Cones are interior and the holonomies consistent by construction
            // (cone-round checks both, also for imported cones): a failure here
            // is an inconsistency between our own stages.
            SeamError::BadCone { .. } | SeamError::Undetermined { .. } | SeamError::Inconsistent { .. } => {
                Failure::Internal
            }
        }
    }
}

impl Failing for FieldError {
    fn failure(&self) -> Failure {
        match self {
            FieldError::Solve(_) => Failure::Numerical,
            FieldError::Inconsistent(_) => Failure::Internal,
        }
    }
}

/// The files of one run.
pub struct Files<'a> {
    /// The MESH artifact.
    pub mesh: &'a Path,
    /// The GEOM artifact of the same mesh.
    pub geometry: &'a Path,
    /// The CONE artifact of the same mesh.
    pub cones: &'a Path,
    /// The XFLD artifact to write.
    pub output: &'a Path,
}

/// Seam rotations, seam chains and the cross-field of the cones in `files.cones`.
pub fn run(files: &Files<'_>) -> Result<(), StageError> {
    let mut run = Run::new("cross-field", env!("CARGO_PKG_VERSION"));
    let (_, loaded) = mesh_io::read_mesh(&mut run, files.mesh)?;
    let geom_art = run.input::<Geometry>(files.geometry, "geometry")?;
    let cone_art = run.input::<Cones>(files.cones, "cones")?;
    let payload = compute(
        &loaded,
        &geom_art.payload,
        &cone_art.payload,
        &cone_art.provenance.producer,
    )?;
    run.write(files.output, &NoConfig {}, &payload)
}

/// The XFLD payload of a loaded mesh, its GEOM payload and a CONE payload
/// (made by `cone_producer`: a failure on cones of ours is our bug); prints
/// the summary. What [`run`] writes, without files (the `incflat` facade
/// calls it in memory).
pub fn compute(
    loaded: &mesh_io::LoadedMesh,
    geometry: &incflat_artifact::geometry::v1::Geometry,
    cones: &incflat_artifact::cones::v1::Cones,
    cone_producer: &str,
) -> Result<incflat_artifact::field::v1::Field, StageError> {
    let stored = discrete_geometry::artifact::from_payload(&loaded.mesh, geometry)
        .map_err(|e| StageError::of(e, "loading the GEOM artifact"))?;
    let loop_k: Vec<i32> = cones.loops.iter().map(|l| l.k).collect();
    let cones = mesh_io::stage::cone_list(cones);
    let blame = |e: StageError| blame_producer(e, "CONE", cone_producer, &["cone-round"]);
    let seams = seam_rotations(&loaded.mesh, &stored.tree_cotree, &stored.generators, &cones, &loop_k)
        .map_err(|e| blame(e.into()))?;
    let cone_vertices: Vec<VertexId> = cones.iter().map(|c| c.0).collect();
    let chains = seam_chains(&loaded.mesh, &seams.seams, &cone_vertices);
    let field = cross_field(
        &loaded.mesh,
        &loaded.positions,
        &stored.tree_cotree,
        &stored.generators,
        &seams,
        &cones,
        &loop_k,
    )
    .map_err(|e| blame(e.into()))?;
    let payload = crate::artifact::to_payload(&loaded.mesh, &seams, &chains, &field);
    note(&format!(
        "cross-field: {} seam edges in {} chains, cross-field energy {:.6e} ({:.3e} per edge)",
        payload.seam_edges.len(),
        payload.chains.len(),
        payload.energy,
        payload.energy / loaded.mesh.n_edges().max(1) as f64
    ));
    Ok(payload)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An inconsistency between our own stages is never exit code 2.
    #[test]
    fn internal_failures_are_not_invalid_input() {
        assert_eq!(FieldError::Inconsistent("x".into()).failure(), Failure::Internal);
        assert_eq!(FieldError::Solve("x".into()).failure(), Failure::Numerical);
        let e = SeamError::Inconsistent {
            what: "generator loop 0".into(),
            got: 1,
            want: 3,
        };
        assert_eq!(e.failure(), Failure::Internal);
        let e = SeamError::Undetermined {
            count: 2,
            first: incflat_mesh::EdgeId(0),
        };
        assert_eq!(e.failure(), Failure::Internal);
        assert_eq!(SeamError::BadCone { vertex: VertexId(1) }.failure(), Failure::Internal);
    }
}
