//! `cone-round`: greedy rounding of cone candidates to multiples of pi/2
//! (paper section 5, eq. 8), then cone relocation ([`relocate`], not in the
//! paper: cones move while the rounding energy drops), rounding of the
//! generator loops' holonomy angles (eq. 2), and the import of cones made by
//! other methods, all producing the same CONE artifact so that later stages
//! cannot tell them apart.

pub mod artifact;
pub mod collapse;
pub mod error;
pub mod import;
pub mod metric;
pub mod relocate;
pub mod round;
pub mod stage;

pub use error::RoundError;
pub use round::{
    metric_for_cones, round_candidates, round_loops, ComponentCones, HolonomyMetric, LoopRounding, RoundConfig,
    RoundStep, RoundedCones,
};
