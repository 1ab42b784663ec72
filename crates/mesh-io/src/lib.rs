//! `mesh-io`: reading triangle meshes (OBJ, OFF, PLY, glTF/GLB), validating and
//! cleaning them into a [`incflat_mesh::ManifoldMesh`] with a report, the MESH
//! artifact conversions, and the writers of final outputs (OBJ with `vt`, GLB).
//!
//! This crate and the stage binaries are the only places that touch files.

pub mod clean;
pub mod convert;
pub mod gltf_io;
pub mod input;
mod manifold;
pub mod obj;
pub mod off;
pub mod ply;
pub mod raw;
pub mod stage;
pub mod write_glb;
pub mod write_obj;
mod zip;

pub use clean::{clean, CleanOptions, Cleaned, Finding, MeshError};
pub use convert::{arrays_bytes, from_artifact, import, import_arrays, to_artifact, LoadError, LoadedMesh};
pub use raw::{InputFormat, RawMesh, ReadError};
pub use stage::read_mesh;
