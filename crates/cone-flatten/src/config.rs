//! Configuration of the flattening loop (recorded in the artifact's provenance).

use incflat_solver::SolverChoice;
use serde::{Deserialize, Serialize};

/// Options of [`crate::flatten`]. Angles in radians.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FlattenConfig {
    /// Initial curvature threshold `eps0`.
    pub initial_threshold: f64,
    /// Threshold increment per step (the paper's choice: pi/200).
    pub increment: f64,
    /// At most this many candidates per component (the weakest are flattened
    /// until no more remain); `None`: no limit.
    pub max_candidates: Option<usize>,
    /// Safeguard: when two adjacent unflattened interior vertices have
    /// curvatures of opposite sign (a dipole), flatten the weaker one.
    pub dipole_rule: bool,
    /// Safeguard: once the threshold reaches this value, clusters of adjacent
    /// unflattened vertices are resolved by keeping a maximal independent set
    /// (largest |curvature| first). `None`: never.
    pub cluster_threshold: Option<f64>,
    /// Safeguard: a free candidate whose |curvature| reaches this value is
    /// frozen: its curvature is constrained to `+-saturation_value` from then on
    /// and its free neighbours are flattened. `None`: never.
    pub saturation: Option<f64>,
    /// The curvature a saturated candidate is frozen at (radians).
    pub saturation_value: f64,
    /// Safeguard: the loop does not stop while a free candidate has |curvature|
    /// below this value (it keeps raising the threshold). `None`: no such rule.
    pub min_candidate: Option<f64>,
    /// Safeguard: a solve may flatten vertices carrying at most this fraction of
    /// the free candidates' total |curvature| (smallest first, at least one).
    /// `None`: no limit.
    pub split_mass: Option<f64>,
    /// Hard stop: the loop fails if the threshold exceeds this (radians).
    pub max_threshold: f64,
    /// The solver.
    pub solver: SolverChoice,
}

impl Default for FlattenConfig {
    fn default() -> Self {
        Self {
            initial_threshold: 1e-4,
            increment: std::f64::consts::PI / 200.0,
            max_candidates: None,
            dipole_rule: true,
            cluster_threshold: Some(std::f64::consts::FRAC_PI_2),
            saturation: Some(std::f64::consts::FRAC_PI_2),
            saturation_value: std::f64::consts::FRAC_PI_2,
            min_candidate: Some(std::f64::consts::FRAC_PI_4),
            split_mass: Some(0.1),
            max_threshold: 4.0 * std::f64::consts::PI,
            solver: SolverChoice::Incremental,
        }
    }
}

impl FlattenConfig {
    /// The paper's loop as written: no safeguard.
    pub fn literal() -> Self {
        Self {
            dipole_rule: false,
            cluster_threshold: None,
            saturation: None,
            min_candidate: None,
            split_mass: None,
            max_threshold: 1e3,
            ..Self::default()
        }
    }
}
