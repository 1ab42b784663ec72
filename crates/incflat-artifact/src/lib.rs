//! The on-disk contract of incflat: one envelope for every stage artifact, the
//! codec behind it, atomic writes, digests, and one DTO module per artifact kind.
//!
//! Boundary: this crate depends on no other incflat crate. External tools can
//! depend on it alone to read or write artifacts. Algorithm types never derive
//! serde; stage crates convert between their domain types and these DTOs.
//!
//! Layout of an artifact file (all integers little-endian), documented field by
//! field in `docs/formats.md`:
//!
//! ```text
//! 0..4    magic            b"IFLA"
//! 4..6    envelope_version u16 = 1
//! 6..10   kind             fourcc: MESH, GEOM, ...
//! 10..12  schema_version   u16, per kind
//! 12      codec            u8: 1 = bincode 2.0.1 (serde), fixed-width integers, little-endian
//! 13..16  reserved         must be zero
//! 16..24  provenance_len   u64, then the codec-encoded Provenance
//! ..      payload_len      u64, then the codec-encoded payload
//! ..      checksum         32 bytes: SHA-256 of every byte before it
//! ```

pub mod candidates;
pub mod codec;
pub mod cones;
mod envelope;
pub mod field;
pub mod geometry;
pub mod grid;
pub mod mesh;
pub mod param;
pub mod quads;

pub use envelope::{
    decode, encode, payload_digest, read_artifact, read_envelope, write_artifact, write_atomic, Artifact,
    ArtifactError, Envelope, Kind, Payload, Provenance, ProvenanceInput, CODEC_BINCODE2_FIXINT_LE, ENVELOPE_VERSION,
    MAGIC,
};

/// A 32-byte SHA-256 digest.
pub type Digest = [u8; 32];

/// SHA-256 of `bytes`.
pub fn sha256(bytes: &[u8]) -> Digest {
    use sha2::Digest as _;
    sha2::Sha256::digest(bytes).into()
}

/// Lower-case hex of a digest.
pub fn hex(d: &Digest) -> String {
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// A short human summary of a payload, for `incflat-inspect`.
pub trait Summary {
    /// Named values, in display order.
    fn summary(&self) -> Vec<(String, serde_json::Value)>;
}
