//! `incflat-arap`: the ARAP machinery on the seamless space that arap-global
//! (the seamless map, paper section 6) and the integer-grid stage both run.
//!
//! - [`seamless`]: the space of seamless parametrizations for fixed seam
//!   rotations as an exact linear reduction `u = P x` (one reference value per
//!   vertex, one translation per seam chain);
//! - [`energy`]: per-triangle frames, the Jacobian `z -> alpha z + beta conj z`,
//!   the distortion `min_R ||J - R||_F`, the energy and its best rotations
//!   (the local step), and the start's targets;
//! - [`global`]: the global step `H x = P^H b(R)` with `H = P^H L P`, factorized
//!   once, and seamless LSCM;
//! - [`penalty`] and [`lbfgs`]: the inversion penalty, the step guard and
//!   L-BFGS with a line search, preconditioned by `H` (the flip repair and the
//!   fold-aware minimization);
//! - [`repair`]: the flip repair's penalty rounds (any preconditioner, so a
//!   caller can hold unknowns fixed);
//! - [`solve`]: the whole minimization (start, local-global or fold-aware,
//!   flip repair, [`unfold`]ing of folded cones) under an [`ArapConfig`];
//! - [`metrics`]: distortion, flips, folded cones, branch points, seam residual;
//! - [`layout`]: components side by side.
//!
//! Imports run one way (`unfold` and `solve` call each other: the pass reruns
//! the fold-aware minimization): `solve -> unfold -> repair -> {lbfgs -> penalty, metrics} -> energy -> seamless`,
//! and `solve -> global -> energy`.
//! Nothing here reads files or prints.

pub mod energy;
pub mod global;
pub mod layout;
pub mod lbfgs;
pub mod metrics;
pub mod penalty;
pub mod repair;
pub mod seamless;
pub mod solve;
pub mod unfold;

pub use energy::{distortion, frames, jacobian, Frame};
pub use layout::layout_components;
pub use lbfgs::{lbfgs, LbfgsOptions, Minimized};
pub use metrics::{cone_angle_errors, metrics};
pub use penalty::{max_step, max_step_margin, Penalty};
pub use repair::{flipped_faces, unflip, RepairOptions, RepairRound};
pub use seamless::{ipow, max_seam_residual, SeamlessError, SeamlessSpace, Seams, Unknown};
pub use solve::{iterations_within, solve, ArapConfig, ArapResult, Init, Method};
pub use unfold::Unfolding;

use incflat_mesh::{FaceData, FaceId, ManifoldMesh};

/// A map's ARAP energy as a function of the reduced unknowns `x` (`u = P x`):
/// the mesh, its seamless space and the per-face frames.
#[derive(Clone, Copy)]
pub struct ArapProblem<'a> {
    /// The mesh.
    pub mesh: &'a ManifoldMesh,
    /// The seamless space.
    pub space: &'a SeamlessSpace,
    /// One frame per face.
    pub frames: &'a FaceData<Frame>,
}

/// Why ARAP failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArapError {
    /// A triangle has (numerically) zero area.
    #[error("{face} has zero area; ARAP needs non-degenerate triangles")]
    Degenerate {
        /// The face.
        face: FaceId,
    },
    /// The positions do not fit the mesh (count, non-finite coordinate).
    #[error("{0}")]
    Geometry(#[from] discrete_geometry::GeometryError),
    /// The configuration is invalid.
    #[error("invalid ARAP configuration: {0}")]
    Config(String),
    /// The factorization failed.
    #[error("the ARAP system (all components) could not be factorized: {0}")]
    Factorization(String),
    /// A non-finite value appeared.
    #[error("the ARAP iteration produced a non-finite value at iteration {iteration} (component {component})")]
    NonFinite {
        /// Iteration (0: initialization).
        iteration: u32,
        /// Component of the first face with a non-finite UV.
        component: usize,
    },
}
