//! `cross-field`: seam rotations from the rounded holonomies (paper section 3,
//! Proposition 2). The cross-field solve (eq. 10-11) and the stage binary come
//! next (issue 5); this crate so far holds the seam rotations.

pub mod seams;

pub use seams::{seam_rotations, SeamError, SeamRotations};
