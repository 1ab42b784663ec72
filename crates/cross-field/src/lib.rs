//! `cross-field`: seam rotations from the rounded holonomies (paper section 3,
//! Proposition 2) and the smooth cross-field that starts ARAP (section 6.2,
//! eq. 10); the `cross-field` binary writes them as the XFLD artifact.

pub mod artifact;

pub mod field;
pub mod seams;
pub mod stage;

pub use field::{cross_field, transport_angles, CrossField, FieldError};
pub use seams::{seam_rotations, SeamError, SeamRotations};
