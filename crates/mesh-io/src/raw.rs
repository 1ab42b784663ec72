//! [`RawMesh`]: what a reader returns before any validation or cleaning.
//!
//! Readers only parse. They keep the file's vertex order and polygon order
//! exactly, resolve format-specific index conventions to 0-based indices, and
//! record where each element came from, so that validation errors can name the
//! input line (text formats) or element index (binary formats).

/// The input file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputFormat {
    /// Wavefront OBJ (`.obj`).
    Obj,
    /// Object File Format (`.off`).
    Off,
    /// Stanford PLY, ASCII or binary (`.ply`).
    Ply,
    /// glTF 2.0 (`.gltf` with external or embedded buffers, or binary `.glb`).
    Gltf,
}

impl InputFormat {
    /// Lower-case short name (`obj`, `off`, `ply`, `gltf`).
    pub fn name(self) -> &'static str {
        match self {
            InputFormat::Obj => "obj",
            InputFormat::Off => "off",
            InputFormat::Ply => "ply",
            InputFormat::Gltf => "gltf",
        }
    }
}

/// A parsed but unvalidated polygon soup.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RawMesh {
    /// Vertex positions in file order (len = #V of the file). May contain
    /// non-finite values: validation reports them.
    pub positions: Vec<[f64; 3]>,
    /// For each vertex, its 1-based line in a text file, or 0 when the format
    /// has no lines (binary PLY, glTF).
    pub vertex_lines: Vec<u32>,
    /// Polygons in file order, as 0-based vertex indices. Indices are *not*
    /// range-checked by readers (that is validation's job), hence `i64`:
    /// a bad OBJ index such as `f 0 1 2` or `f 99 1 2` resolves to a value
    /// outside `0..#V` and is reported there.
    pub polygons: Vec<Vec<i64>>,
    /// For each polygon, its 1-based line in a text file, or 0 for binary formats.
    pub polygon_lines: Vec<u32>,
}

impl RawMesh {
    /// Where polygon `i` came from, for messages: `line 12` or `face 12`.
    pub fn polygon_location(&self, i: usize) -> String {
        match self.polygon_lines.get(i) {
            Some(&l) if l > 0 => format!("line {l}"),
            _ => format!("input face {i}"),
        }
    }
    /// Where vertex `i` came from, for messages: `line 12` or `vertex 12`.
    pub fn vertex_location(&self, i: usize) -> String {
        match self.vertex_lines.get(i) {
            Some(&l) if l > 0 => format!("line {l}"),
            _ => format!("input vertex {i}"),
        }
    }
}

/// A reader failure: the file could not be parsed at all.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be read.
    #[error("cannot read the file: {0}")]
    Io(#[from] std::io::Error),
    /// A syntax error at a known line (text formats).
    #[error("line {line}: {message}")]
    Syntax { line: u32, message: String },
    /// A structural error in a binary or container format.
    #[error("{0}")]
    Malformed(String),
    /// The format or a feature of it is not supported.
    #[error("unsupported: {0}")]
    Unsupported(String),
}
