//! The `discrete-geometry` binary's glue (the only module here that reads or
//! writes files, through `incflat-stage`): MESH in, GEOM out, topology and
//! curvature totals on stderr; and the exit-code class of every error of this
//! crate.

use std::path::Path;

use incflat_stage::{note, Failing, Failure, NoConfig, Run, StageError};

use crate::artifact::GeomArtifactError;
use crate::{artifact, ChainError, GeometryError, LoopKind, OrderingError, TreeCotreeError};

impl Failing for GeometryError {
    fn failure(&self) -> Failure {
        match self {
            // A position array that does not fit the mesh comes from our code.
            GeometryError::PositionCount { .. } | GeometryError::WrongLength { .. } => Failure::Internal,
            GeometryError::NonFinitePosition { .. } => Failure::InvalidInput,
            // The mollified metric has no such triangle on valid input.
            GeometryError::InvalidLength { .. }
            | GeometryError::TriangleInequality { .. }
            | GeometryError::DegenerateFace { .. } => Failure::Numerical,
        }
    }
}

impl Failing for GeomArtifactError {
    /// A GEOM artifact whose trees or loops do not fit its mesh (it decodes,
    /// so it is not damaged): a malformed input.
    fn failure(&self) -> Failure {
        match self {
            GeomArtifactError::Trees(_)
            | GeomArtifactError::OutOfRange { .. }
            | GeomArtifactError::Chain { .. }
            | GeomArtifactError::Kind { .. } => Failure::InvalidInput,
        }
    }
}

impl Failing for TreeCotreeError {
    fn failure(&self) -> Failure {
        match self {
            TreeCotreeError::WrongLength { .. }
            | TreeCotreeError::BadPrimalParent { .. }
            | TreeCotreeError::BadDualParent { .. }
            | TreeCotreeError::PrimalNotATree { .. }
            | TreeCotreeError::DualNotATree { .. }
            | TreeCotreeError::EdgeInBothTrees { .. }
            | TreeCotreeError::BadLeftover { .. } => Failure::InvalidInput,
        }
    }
}

impl Failing for ChainError {
    fn failure(&self) -> Failure {
        match self {
            ChainError::TooShort { .. } | ChainError::FaceOutOfRange { .. } | ChainError::NotAdjacent { .. } => {
                Failure::InvalidInput
            }
        }
    }
}

impl Failing for OrderingError {
    /// We build every adjacency we order.
    fn failure(&self) -> Failure {
        match self {
            OrderingError::BadOffsets | OrderingError::NeighborOutOfRange { .. } | OrderingError::TooLarge { .. } => {
                Failure::Internal
            }
        }
    }
}

/// Reads the MESH artifact at `mesh`, computes the GEOM artifact and writes it to `output`.
pub fn run(mesh: &Path, output: &Path) -> Result<(), StageError> {
    let mut run = Run::new("discrete-geometry", env!("CARGO_PKG_VERSION"));
    let (_, loaded) = mesh_io::read_mesh(&mut run, mesh)?;
    let payload = compute(&mut run, &loaded)?;
    run.write(output, &NoConfig {}, &payload)
}

/// The GEOM payload of a loaded mesh, its checks, diagnostics (into `run`)
/// and summary: what [`run`] writes, without files (the `incflat` facade
/// calls it in memory).
pub fn compute(
    run: &mut Run,
    loaded: &mesh_io::LoadedMesh,
) -> Result<incflat_artifact::geometry::Geometry, StageError> {
    let (payload, gens) = artifact::compute(&loaded.mesh, &loaded.positions)?;

    // Every stage uses the mollified metric; say when it differs from the
    // Euclidean one (provenance diagnostics do not change the schema).
    let moll = crate::Geometry::mollified(&loaded.mesh, &loaded.positions)?.mollification();
    if moll.epsilon > 0.0 {
        run.diagnose(format!(
            "mollified: {} near-degenerate faces; every edge length + {:e} (delta {:e})",
            moll.faces, moll.epsilon, moll.delta
        ));
    }
    for (i, c) in payload.components.iter().enumerate() {
        let handles = gens
            .iter()
            .filter(|g| g.component.0 as usize == i && matches!(g.kind, LoopKind::Handle { .. }))
            .count();
        if handles as u64 != 2 * c.genus {
            return Err(StageError::internal(anyhow::anyhow!(
                "component {i} has genus {} but {handles} handle loops",
                c.genus
            )));
        }
        let scale = (2.0 * std::f64::consts::PI * c.euler_characteristic as f64)
            .abs()
            .max(1.0);
        if c.gauss_bonnet_residual.abs() > 1e-9 * scale {
            run.diagnose(format!(
                "component {i}: Gauss-Bonnet residual {:e} exceeds 1e-9 relative",
                c.gauss_bonnet_residual
            ));
        }
    }
    note(&summary(&payload, &loaded.mesh));
    if moll.epsilon > 0.0 {
        note(&format!(
            "  mollified metric: {} near-degenerate faces (triangle inequality margin below {:.3e}); \
                 every edge length + {:.3e}",
            moll.faces, moll.delta, moll.epsilon
        ));
    }
    Ok(payload)
}

fn summary(g: &incflat_artifact::geometry::Geometry, mesh: &incflat_mesh::ManifoldMesh) -> String {
    let mut s = format!(
        "discrete-geometry: V={} E={} F={} components={} generators={}",
        mesh.n_vertices(),
        mesh.n_edges(),
        mesh.n_faces(),
        g.components.len(),
        g.generators.len()
    );
    for (i, c) in g.components.iter().enumerate().take(20) {
        s += &format!(
            "\n  component {i}: V={} E={} F={} chi={} genus={} boundary_loops={} total_curvature={:.12} \
             (interior {:.6}, boundary {:.6}) gauss_bonnet_residual={:.3e}",
            c.n_vertices,
            c.n_edges,
            c.n_faces,
            c.euler_characteristic,
            c.genus,
            c.n_boundary_loops,
            c.interior_curvature + c.boundary_curvature,
            c.interior_curvature,
            c.boundary_curvature,
            c.gauss_bonnet_residual
        );
    }
    if g.components.len() > 20 {
        s += &format!("\n  ... {} more components", g.components.len() - 20);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Failures of ours (a position array that does not fit, an ordering of
    /// an adjacency we built) are never exit code 2; a metric the
    /// mollification should have repaired is numerical.
    #[test]
    fn internal_failures_are_not_invalid_input() {
        let e = GeometryError::PositionCount { expected: 3, got: 2 };
        assert_eq!(e.failure(), Failure::Internal);
        assert_eq!(OrderingError::BadOffsets.failure(), Failure::Internal);
        let e = GeometryError::DegenerateFace {
            face: incflat_mesh::FaceId(0),
        };
        assert_eq!(e.failure(), Failure::Numerical);
        let e = GeometryError::NonFinitePosition {
            vertex: incflat_mesh::VertexId(0),
            position: [f64::NAN, 0.0, 0.0],
        };
        assert_eq!(e.failure(), Failure::InvalidInput);
    }
}
