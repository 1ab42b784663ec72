//! Why rounding failed.

use incflat_mesh::VertexId;
use incflat_solver::SolveError;

/// Why rounding failed.
#[derive(Debug, thiserror::Error)]
pub enum RoundError {
    /// Degenerate input geometry.
    #[error("{0}")]
    Geometry(#[from] discrete_geometry::GeometryError),
    /// A constrained solve failed.
    #[error("component {component}: {source}")]
    Solve { component: u32, source: SolveError },
    /// A candidate is not an interior vertex or repeats.
    #[error("vertex {vertex} cannot be a cone: {why}")]
    BadCandidate { vertex: VertexId, why: &'static str },
    /// The phi vector does not match the mesh.
    #[error("phi has {got} values, the mesh has {expected} vertices")]
    PhiLength { got: usize, expected: usize },
    /// A cone index of 4 or more (cone angle <= 0).
    #[error("vertex {vertex} rounds to k = {k}: the cone angle 2 pi - k pi/2 would not be positive")]
    ConeTooLarge { vertex: VertexId, k: i32 },
    /// The scaled metric violates the triangle inequality, so loop holonomies are undefined.
    #[error("loop holonomy: the conformal metric is not a valid metric: {0}")]
    Metric(discrete_geometry::GeometryError),
    /// A generator loop is not a closed chain.
    #[error("generator {index}: {source}")]
    Chain {
        index: usize,
        source: discrete_geometry::ChainError,
    },
    /// Gauss-Bonnet does not hold for the given cones on a closed component.
    #[error("component {component} is closed with chi = {chi}: the cone indices sum to {sum_k}, but must sum to 4 chi = {}", 4 * chi)]
    GaussBonnet { component: u32, chi: i64, sum_k: i64 },
    /// Internal invariant broken (a bug).
    #[error("internal error: {0}")]
    Internal(String),
}
