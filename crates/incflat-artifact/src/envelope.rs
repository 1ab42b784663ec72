//! The artifact envelope: framing, provenance, checksum, atomic writes.

use std::fmt;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{de::DeserializeOwned, Deserialize, Serialize};

use crate::{codec, hex, sha256, Digest};

/// Magic bytes at the start of every artifact.
pub const MAGIC: [u8; 4] = *b"IFLA";
/// Version of the framing itself (not of any payload).
pub const ENVELOPE_VERSION: u16 = 1;
/// Codec id 1: bincode 2.0.1 via serde, fixed-width little-endian integers.
pub const CODEC_BINCODE2_FIXINT_LE: u8 = 1;

const FIXED_HEADER: usize = 16;
const CHECKSUM_LEN: usize = 32;

/// An artifact kind: a four-character code.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Kind(pub [u8; 4]);

impl Kind {
    /// The mesh artifact written by `mesh-io`.
    pub const MESH: Kind = Kind(*b"MESH");
    /// The geometry artifact written by `discrete-geometry`.
    pub const GEOM: Kind = Kind(*b"GEOM");
    /// The cone candidates written by `cone-flatten`.
    pub const CAND: Kind = Kind(*b"CAND");
    /// The rounded cones written by `cone-round`.
    pub const CONE: Kind = Kind(*b"CONE");
    /// The seam rotations and cross-field written by `cross-field`.
    pub const XFLD: Kind = Kind(*b"XFLD");
    /// The final parametrization written by `arap-global`.
    pub const PARM: Kind = Kind(*b"PARM");
    /// The integer-grid map written by `integer-grid`.
    pub const GRID: Kind = Kind(*b"GRID");
    /// The quad mesh written by `quad-extract`.
    pub const QUAD: Kind = Kind(*b"QUAD");
    /// The fourcc as text (non-ASCII bytes escaped).
    pub fn as_str(&self) -> String {
        self.0
            .iter()
            .map(|&b| {
                if b.is_ascii_graphic() {
                    (b as char).to_string()
                } else {
                    format!("\\x{b:02x}")
                }
            })
            .collect()
    }
}

impl fmt::Debug for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.as_str())
    }
}
impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.as_str())
    }
}

/// One payload type per `(kind, schema_version)`.
pub trait Payload: Serialize + DeserializeOwned {
    /// The artifact kind.
    const KIND: Kind;
    /// The schema version this type encodes.
    const SCHEMA: u16;
    /// Schema versions this type can decode (the current one, plus any older
    /// version it migrates forward).
    fn decode_schema(schema: u16, bytes: &[u8]) -> Result<Self, String> {
        if schema == Self::SCHEMA {
            codec::decode(bytes)
        } else {
            Err(format!("schema {schema} is not decodable"))
        }
    }
    /// Schema versions accepted by [`Payload::decode_schema`].
    fn supported_schemas() -> Vec<u16> {
        vec![Self::SCHEMA]
    }
}

/// A digest of one input of a stage.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ProvenanceInput {
    /// What the input is to the stage (`mesh`, `geometry`, `source`).
    pub role: String,
    /// The artifact kind as text, or `FILE` for a non-artifact input.
    pub kind: String,
    /// For a file input, its base name (never a path); empty otherwise.
    pub name: String,
    /// SHA-256 of the whole input file.
    pub digest: Digest,
}

/// Who made an artifact, from what, and how. No timestamps, no absolute paths.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Provenance {
    /// The producing stage (`mesh-io`, `discrete-geometry`, ...).
    pub producer: String,
    /// The producing crate's version.
    pub producer_version: String,
    /// The stage configuration as canonical JSON text.
    pub config_json: String,
    /// Digests of the stage's inputs, in the stage's fixed order.
    pub inputs: Vec<ProvenanceInput>,
    /// SHA-256 of the payload bytes of the MESH artifact this artifact refers to.
    pub mesh_digest: Digest,
    /// Non-fatal findings of the stage, one line each.
    pub diagnostics: Vec<String>,
}

/// A decoded artifact.
#[derive(Clone, Debug)]
pub struct Artifact<P> {
    /// Provenance block.
    pub provenance: Provenance,
    /// Payload.
    pub payload: P,
    /// SHA-256 of the encoded payload bytes.
    pub payload_digest: Digest,
    /// SHA-256 of the whole file.
    pub file_digest: Digest,
}

/// The kind-independent part of an artifact: header fields, provenance, and the
/// still-encoded payload.
#[derive(Clone, Debug)]
pub struct Envelope<'a> {
    /// Envelope (framing) version.
    pub envelope_version: u16,
    /// Artifact kind.
    pub kind: Kind,
    /// Payload schema version.
    pub schema_version: u16,
    /// Codec id.
    pub codec: u8,
    /// Provenance block.
    pub provenance: Provenance,
    /// Encoded payload.
    pub payload: &'a [u8],
    /// Stored checksum (verified).
    pub checksum: Digest,
}

/// Why an artifact cannot be read or written.
#[derive(Debug, thiserror::Error)]
pub enum ArtifactError {
    /// File system error.
    #[error("cannot {action} `{}`: {source}", path.display())]
    Io {
        action: &'static str,
        path: PathBuf,
        source: std::io::Error,
    },
    /// Fewer bytes than the framing needs.
    #[error("truncated artifact: {what} needs {needed} bytes at offset {offset}, but the file has {len}")]
    Truncated {
        what: &'static str,
        offset: usize,
        needed: usize,
        len: usize,
    },
    /// Not an incflat artifact.
    #[error("not an incflat artifact: magic bytes are {found:02x?}, expected {MAGIC:02x?} (`IFLA`)")]
    BadMagic { found: [u8; 4] },
    /// Framing version this build cannot read.
    #[error("unsupported envelope version {found} (this build reads version {ENVELOPE_VERSION})")]
    UnsupportedEnvelope { found: u16 },
    /// Wrong artifact kind for this use.
    #[error("wrong artifact kind: expected {expected}, found {found}")]
    WrongKind { expected: Kind, found: Kind },
    /// Payload schema version this build cannot read.
    #[error("unsupported {kind} schema version {found} (this build reads {supported:?})")]
    UnsupportedSchema {
        kind: Kind,
        found: u16,
        supported: Vec<u16>,
    },
    /// Codec this build cannot read.
    #[error("unknown codec id {found} (this build reads codec {CODEC_BINCODE2_FIXINT_LE})")]
    UnknownCodec { found: u8 },
    /// A reserved header byte is not zero.
    #[error("reserved header byte {index} is {value:#04x}, must be zero (artifact from a newer or corrupted writer)")]
    ReservedNonZero { index: usize, value: u8 },
    /// Stored and computed checksums differ.
    #[error("checksum mismatch: the artifact is corrupted (stored {stored}, computed {computed})")]
    ChecksumMismatch { stored: String, computed: String },
    /// Bytes after the checksum.
    #[error("{extra} unexpected bytes after the checksum")]
    TrailingBytes { extra: usize },
    /// The codec rejected the provenance or payload.
    #[error("cannot decode the {part}: {message}")]
    Decode { part: &'static str, message: String },
    /// The codec could not encode a value.
    #[error("cannot encode the {part}: {message}")]
    Encode { part: &'static str, message: String },
    /// The artifact refers to another mesh.
    #[error("mesh mismatch: this {kind} artifact was made for mesh {found}, but the mesh given has digest {expected}")]
    MeshMismatch {
        kind: Kind,
        expected: String,
        found: String,
    },
}

/// Encodes an artifact.
pub fn encode<P: Payload>(provenance: &Provenance, payload: &P) -> Result<Vec<u8>, ArtifactError> {
    let prov = codec::encode(provenance).map_err(|message| ArtifactError::Encode {
        part: "provenance",
        message,
    })?;
    let body = codec::encode(payload).map_err(|message| ArtifactError::Encode {
        part: "payload",
        message,
    })?;
    Ok(frame(P::KIND, P::SCHEMA, &prov, &body))
}

fn frame(kind: Kind, schema: u16, prov: &[u8], body: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(FIXED_HEADER + 16 + prov.len() + body.len() + CHECKSUM_LEN);
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&ENVELOPE_VERSION.to_le_bytes());
    out.extend_from_slice(&kind.0);
    out.extend_from_slice(&schema.to_le_bytes());
    out.push(CODEC_BINCODE2_FIXINT_LE);
    out.extend_from_slice(&[0, 0, 0]);
    out.extend_from_slice(&(prov.len() as u64).to_le_bytes());
    out.extend_from_slice(prov);
    out.extend_from_slice(&(body.len() as u64).to_le_bytes());
    out.extend_from_slice(body);
    let sum = sha256(&out);
    out.extend_from_slice(&sum);
    out
}

/// SHA-256 of the encoded payload of `payload` (what other artifacts record as
/// `mesh_digest` for a MESH payload).
pub fn payload_digest<P: Payload>(payload: &P) -> Result<Digest, ArtifactError> {
    let body = codec::encode(payload).map_err(|message| ArtifactError::Encode {
        part: "payload",
        message,
    })?;
    Ok(sha256(&body))
}

fn take<'a>(bytes: &'a [u8], offset: usize, n: usize, what: &'static str) -> Result<&'a [u8], ArtifactError> {
    offset
        .checked_add(n)
        .filter(|&end| end <= bytes.len())
        .map(|end| &bytes[offset..end])
        .ok_or(ArtifactError::Truncated {
            what,
            offset,
            needed: n,
            len: bytes.len(),
        })
}

fn read_len(bytes: &[u8], offset: usize, what: &'static str) -> Result<usize, ArtifactError> {
    let b = take(bytes, offset, 8, what)?;
    let mut a = [0u8; 8];
    a.copy_from_slice(b);
    let n = u64::from_le_bytes(a);
    usize::try_from(n).map_err(|_| ArtifactError::Truncated {
        what,
        offset,
        needed: usize::MAX,
        len: bytes.len(),
    })
}

/// Parses and verifies the envelope of any artifact kind: magic, versions,
/// codec, reserved bytes, lengths and checksum; decodes the provenance.
pub fn read_envelope(bytes: &[u8]) -> Result<Envelope<'_>, ArtifactError> {
    let head = take(bytes, 0, 4, "magic")?;
    if head != MAGIC {
        let mut found = [0u8; 4];
        found.copy_from_slice(head);
        return Err(ArtifactError::BadMagic { found });
    }
    let head = take(bytes, 0, FIXED_HEADER, "fixed header")?;
    let envelope_version = u16::from_le_bytes([head[4], head[5]]);
    if envelope_version != ENVELOPE_VERSION {
        return Err(ArtifactError::UnsupportedEnvelope {
            found: envelope_version,
        });
    }
    let kind = Kind([head[6], head[7], head[8], head[9]]);
    let schema_version = u16::from_le_bytes([head[10], head[11]]);
    let codec_id = head[12];
    for (i, &b) in head[13..16].iter().enumerate() {
        if b != 0 {
            return Err(ArtifactError::ReservedNonZero {
                index: 13 + i,
                value: b,
            });
        }
    }
    if codec_id != CODEC_BINCODE2_FIXINT_LE {
        return Err(ArtifactError::UnknownCodec { found: codec_id });
    }
    let prov_len = read_len(bytes, FIXED_HEADER, "provenance length")?;
    let prov_start = FIXED_HEADER + 8;
    let prov_bytes = take(bytes, prov_start, prov_len, "provenance")?;
    let body_len_at = prov_start + prov_len;
    let body_len = read_len(bytes, body_len_at, "payload length")?;
    let body_start = body_len_at + 8;
    let payload = take(bytes, body_start, body_len, "payload")?;
    let sum_at = body_start + body_len;
    let stored = take(bytes, sum_at, CHECKSUM_LEN, "checksum")?;
    let computed = sha256(&bytes[..sum_at]);
    if stored != computed {
        let mut s = [0u8; 32];
        s.copy_from_slice(stored);
        return Err(ArtifactError::ChecksumMismatch {
            stored: hex(&s),
            computed: hex(&computed),
        });
    }
    if bytes.len() > sum_at + CHECKSUM_LEN {
        return Err(ArtifactError::TrailingBytes {
            extra: bytes.len() - sum_at - CHECKSUM_LEN,
        });
    }
    let provenance: Provenance = codec::decode(prov_bytes).map_err(|message| ArtifactError::Decode {
        part: "provenance",
        message,
    })?;
    let mut checksum = [0u8; 32];
    checksum.copy_from_slice(stored);
    Ok(Envelope {
        envelope_version,
        kind,
        schema_version,
        codec: codec_id,
        provenance,
        payload,
        checksum,
    })
}

/// Decodes an artifact of payload type `P` from bytes.
pub fn decode<P: Payload>(bytes: &[u8]) -> Result<Artifact<P>, ArtifactError> {
    let env = read_envelope(bytes)?;
    if env.kind != P::KIND {
        return Err(ArtifactError::WrongKind {
            expected: P::KIND,
            found: env.kind,
        });
    }
    let supported = P::supported_schemas();
    if !supported.contains(&env.schema_version) {
        return Err(ArtifactError::UnsupportedSchema {
            kind: env.kind,
            found: env.schema_version,
            supported,
        });
    }
    let payload = P::decode_schema(env.schema_version, env.payload).map_err(|message| ArtifactError::Decode {
        part: "payload",
        message,
    })?;
    Ok(Artifact {
        provenance: env.provenance,
        payload,
        payload_digest: sha256(env.payload),
        file_digest: sha256(bytes),
    })
}

/// Reads and decodes an artifact file.
pub fn read_artifact<P: Payload>(path: &Path) -> Result<Artifact<P>, ArtifactError> {
    let bytes = std::fs::read(path).map_err(|source| ArtifactError::Io {
        action: "read",
        path: path.into(),
        source,
    })?;
    decode(&bytes)
}

impl<P> Artifact<P> {
    /// Checks that this artifact refers to the mesh whose payload digest is `mesh_digest`.
    pub fn check_mesh(&self, mesh_digest: &Digest) -> Result<(), ArtifactError>
    where
        P: Payload,
    {
        if &self.provenance.mesh_digest != mesh_digest {
            return Err(ArtifactError::MeshMismatch {
                kind: P::KIND,
                expected: hex(mesh_digest),
                found: hex(&self.provenance.mesh_digest),
            });
        }
        Ok(())
    }
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder,
/// flushed and synced, then renamed over `path`. A crash or error leaves
/// either the old file or none, never a partial one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ArtifactError> {
    let io = |action: &'static str, p: &Path| {
        let p = p.to_path_buf();
        move |source| ArtifactError::Io {
            action,
            path: p,
            source,
        }
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "artifact".into());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp).map_err(io("create", &tmp))?;
        f.write_all(bytes).map_err(io("write", &tmp))?;
        f.sync_all().map_err(io("sync", &tmp))?;
        drop(f);
        std::fs::rename(&tmp, path).map_err(io("rename into", path))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Encodes and atomically writes an artifact.
pub fn write_artifact<P: Payload>(path: &Path, provenance: &Provenance, payload: &P) -> Result<(), ArtifactError> {
    let bytes = encode(provenance, payload)?;
    write_atomic(path, &bytes)
}
