//! `arap-global`: the final seamless parametrization (paper section 6).
//!
//! The machinery lives in `incflat_arap` (shared with the integer-grid
//! stage): the seamless space in which every seam constraint holds exactly,
//! the cross-field (or LSCM) start, the fold-aware minimization and the
//! metrics. This crate composes them ([`parametrize`]) and converts its
//! artifacts ([`artifact`]: XFLD in, PARM out).

pub mod artifact;
pub mod stage;

use incflat_arap::{layout_components, metrics, solve};
pub use incflat_arap::{ArapConfig, ArapError, ArapResult, Init, SeamlessError, SeamlessSpace, Seams};

use faer::c64;
use incflat_artifact::param::v1::Metrics;
use incflat_mesh::{FaceData, ManifoldMesh, VertexData, VertexId};

/// Why [`parametrize`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// The seam data is inconsistent (invalid input).
    #[error(transparent)]
    Seams(#[from] SeamlessError),
    /// The solve failed.
    #[error(transparent)]
    Arap(#[from] ArapError),
}

/// A finished parametrization.
#[derive(Clone, Debug)]
pub struct Parametrization {
    /// The seamless space (cut mesh, unknowns).
    pub space: SeamlessSpace,
    /// The iteration's outcome; `uv` laid out (components side by side).
    pub result: ArapResult,
    /// Distortion per face.
    pub distortion: Vec<f64>,
    /// Summary figures.
    pub metrics: Metrics,
}

/// Builds the seamless space, runs ARAP, lays the components out and measures.
pub fn parametrize(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    seams: Seams<'_>,
    theta: &FaceData<f64>,
    cfg: &ArapConfig,
) -> Result<Parametrization, ParamError> {
    parametrize_with_phi(mesh, positions, seams, theta, None, cfg)
}

/// [`parametrize`] with the cones' log conformal scale factor `phi` (per
/// vertex), which [`Init::Conformal`] and [`Init::ConformalScale`] need.
pub fn parametrize_with_phi(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    seams: Seams<'_>,
    theta: &FaceData<f64>,
    phi: Option<&VertexData<f64>>,
    cfg: &ArapConfig,
) -> Result<Parametrization, ParamError> {
    let space = SeamlessSpace::new(mesh, seams)?;
    let mut result = solve(mesh, positions, &space, theta, seams.cones, phi, cfg)?;
    layout_components(mesh, &space, &mut result.uv);
    let (distortion, metrics) = metrics(mesh, positions, &space, seams.k, seams.cones, &result.uv)?;
    Ok(Parametrization {
        space,
        result,
        distortion,
        metrics,
    })
}

/// UVs as `[u, v]` pairs.
pub fn uv_pairs(uv: &[c64]) -> Vec<[f64; 2]> {
    uv.iter().map(|z| [z.re, z.im]).collect()
}

/// The cone list as `(vertex, k)`.
pub type ConeList = Vec<(VertexId, i32)>;
