//! Reading a mesh file of any supported format, chosen by its extension.

use std::path::Path;

use crate::raw::{InputFormat, RawMesh, ReadError};

/// The format for a path's extension (case-insensitive): `.obj`, `.off`,
/// `.ply`, `.gltf`, `.glb`.
pub fn format_of(path: &Path) -> Option<InputFormat> {
    let ext = path.extension()?.to_string_lossy().to_ascii_lowercase();
    match ext.as_str() {
        "obj" => Some(InputFormat::Obj),
        "off" => Some(InputFormat::Off),
        "ply" => Some(InputFormat::Ply),
        "gltf" | "glb" => Some(InputFormat::Gltf),
        _ => None,
    }
}

/// A file read from disk: its bytes' digest and its parsed polygon soup.
#[derive(Debug)]
pub struct ReadFile {
    /// Detected format.
    pub format: InputFormat,
    /// The parsed content.
    pub raw: RawMesh,
    /// SHA-256 of the file's bytes.
    pub digest: [u8; 32],
}

/// Reads and parses a mesh file.
pub fn read_path(path: &Path) -> Result<ReadFile, ReadError> {
    let format = format_of(path).ok_or_else(|| {
        ReadError::Unsupported(format!(
            "file extension of `{}`: use .obj, .off, .ply, .gltf or .glb",
            path.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        ))
    })?;
    let bytes = std::fs::read(path)?;
    let digest = incflat_artifact::sha256(&bytes);
    let raw = match format {
        InputFormat::Obj => crate::obj::read_obj(&bytes)?,
        InputFormat::Off => crate::off::read_off(&bytes)?,
        InputFormat::Ply => crate::ply::read_ply(&bytes)?,
        InputFormat::Gltf => {
            let dir = path.parent().unwrap_or_else(|| Path::new("."));
            crate::gltf_io::read_gltf_in_dir(&bytes, dir)?
        }
    };
    Ok(ReadFile { format, raw, digest })
}
