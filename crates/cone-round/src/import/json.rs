//! Our `incflat-cones` JSON format (documented in `docs/cones-format.md`).

use std::fmt::Write as _;

use incflat_mesh::VertexId;
use serde::Deserialize;

use super::{Ctx, Entry, ImportError, Location};

/// Value of the required `format` field.
pub const JSON_FORMAT: &str = "incflat-cones";
/// The only supported `version`.
pub const JSON_VERSION: u32 = 1;
/// Value of the optional `convention` field.
pub const JSON_CONVENTION: &str = "cone angle = 2*pi - k*pi/2";
/// Value of the optional `index_base` field.
const INDEX_BASE_INPUT: &str = "input";

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ConesFile {
    format: String,
    version: u32,
    #[serde(default)]
    convention: Option<String>,
    #[serde(default)]
    index_base: Option<String>,
    #[serde(default)]
    mesh: Option<MeshCounts>,
    #[serde(default)]
    comment: Option<String>,
    cones: Vec<(i64, i64)>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MeshCounts {
    n_vertices: usize,
    n_faces: usize,
}

fn unsupported(message: String) -> ImportError {
    ImportError::Unsupported {
        at: Location::Line(1),
        message,
    }
}

/// Parses and validates the schema; returns the `[vertex, k]` entries.
pub(super) fn parse(bytes: &[u8], ctx: &Ctx<'_>) -> Result<Vec<Entry>, ImportError> {
    let file: ConesFile = serde_json::from_slice(bytes).map_err(|e| ImportError::Json {
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })?;
    let _ = file.comment;
    if file.format != JSON_FORMAT {
        return Err(unsupported(format!(
            "`format` is `{}`, expected `{JSON_FORMAT}`",
            file.format
        )));
    }
    if file.version != JSON_VERSION {
        return Err(unsupported(format!(
            "`version` {} is not supported (only {JSON_VERSION})",
            file.version
        )));
    }
    if let Some(c) = &file.convention {
        if c != JSON_CONVENTION {
            return Err(unsupported(format!(
                "`convention` is `{c}`, the only supported one is `{JSON_CONVENTION}`"
            )));
        }
    }
    if let Some(b) = &file.index_base {
        if b != INDEX_BASE_INPUT {
            return Err(unsupported(format!(
                "`index_base` is `{b}`, the only supported one is `{INDEX_BASE_INPUT}` (0-based input-file vertices)"
            )));
        }
    }
    if let Some(m) = &file.mesh {
        let (nv, nf) = (ctx.vertex_of_input.len(), ctx.mesh.n_faces());
        if m.n_vertices != nv || m.n_faces != nf {
            return Err(ImportError::MeshMismatch {
                file_vertices: m.n_vertices,
                file_faces: m.n_faces,
                vertices: nv,
                faces: nf,
            });
        }
    }
    Ok(file
        .cones
        .into_iter()
        .enumerate()
        .map(|(i, (vertex, k))| Entry {
            at: Location::Entry(i),
            vertex,
            k,
        })
        .collect())
}

/// Writes cones (mesh vertex ids) as an `incflat-cones` JSON file in input-file
/// numbering (`input_vertex[v]` is mesh vertex `v`'s input vertex), with the
/// mesh counts `n_input_vertices` and `n_faces` (the mesh's triangle count).
/// Cones are written sorted by input vertex, one per line.
pub fn cones_to_json(
    cones: &[(VertexId, i32)],
    input_vertex: &[u32],
    n_input_vertices: usize,
    n_faces: usize,
) -> String {
    let mut rows: Vec<(u32, i32)> = cones
        .iter()
        .map(|&(v, k)| (input_vertex.get(v.0 as usize).copied().unwrap_or(v.0), k))
        .collect();
    rows.sort_unstable();
    let mut s = String::new();
    let _ = writeln!(s, "{{");
    let _ = writeln!(s, "  \"format\": \"{JSON_FORMAT}\",");
    let _ = writeln!(s, "  \"version\": {JSON_VERSION},");
    let _ = writeln!(s, "  \"convention\": \"{JSON_CONVENTION}\",");
    let _ = writeln!(s, "  \"index_base\": \"{INDEX_BASE_INPUT}\",");
    let _ = writeln!(
        s,
        "  \"mesh\": {{\"n_vertices\": {n_input_vertices}, \"n_faces\": {n_faces}}},"
    );
    if rows.is_empty() {
        let _ = writeln!(s, "  \"cones\": []");
    } else {
        let _ = writeln!(s, "  \"cones\": [");
        for (i, (v, k)) in rows.iter().enumerate() {
            let sep = if i + 1 < rows.len() { "," } else { "" };
            let _ = writeln!(s, "    [{v}, {k}]{sep}");
        }
        let _ = writeln!(s, "  ]");
    }
    let _ = writeln!(s, "}}");
    s
}
