//! Import of cones computed by other methods.
//!
//! Four file formats, all indexing the vertices of the *input file* (0-based),
//! translated to mesh vertices with the mesh's `vertex_of_input` table:
//!
//! - [`ConeSource::Json`]: our own `incflat-cones` JSON format (see
//!   `docs/cones-format.md`): a list of `[input vertex, k]` pairs;
//! - [`ConeSource::ThHat`] (`*_Th_hat`, ConformalIdealDelaunay): one target total
//!   angle per input vertex; boundary entries become [`ImportedCones::boundary_targets`];
//! - [`ConeSource::Sings`] (`*.sings`, Directional): `N count`, then `vertex index`
//!   lines; a singularity of index `i` of an N-direction field has `k = 4 i / N`;
//! - [`ConeSource::Rawfield`] (`*.rawfield`, Directional): `N faceCount`, then the N
//!   vectors of each face; the singularities are computed by principal matching
//!   (see [`rawfield`]).
//!
//! Convention: cone index `k` has curvature `K = k pi/2` and cone angle
//! `2 pi - k pi/2`. Every check fails with an [`ImportError`] naming the line (or
//! JSON entry) and the input vertex; on every closed component the imported
//! cones must satisfy Gauss-Bonnet, `sum k = 4 chi`.

mod json;
pub mod rawfield;
mod text;

use std::fmt;

use incflat_mesh::{Idx, ManifoldMesh, VertexData, VertexId};

pub use json::{cones_to_json, JSON_CONVENTION, JSON_FORMAT, JSON_VERSION};

/// Tolerance (radians) for an angle to count as a multiple of pi/2.
pub const ANGLE_TOLERANCE: f64 = 1e-6;

/// The format of a cone file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ConeSource {
    /// `*.json`: our `incflat-cones` format.
    Json,
    /// `*_Th_hat`: per-vertex target angles (ConformalIdealDelaunay).
    ThHat,
    /// `*.sings`: singularities of an N-direction field (Directional).
    Sings,
    /// `*.rawfield`: an N-direction field per face (Directional).
    Rawfield,
}

impl ConeSource {
    /// A short name for messages.
    pub fn name(self) -> &'static str {
        match self {
            ConeSource::Json => "incflat-cones JSON",
            ConeSource::ThHat => "Th_hat",
            ConeSource::Sings => "Directional .sings",
            ConeSource::Rawfield => "Directional .rawfield",
        }
    }
}

impl fmt::Display for ConeSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The format of a cone file from its name (directories are ignored): `*.json`,
/// `*_Th_hat` (also `Th_hat` alone and `*_Th_hat.txt`), `*.sings`, `*.rawfield`.
/// Extensions are case-insensitive.
pub fn detect_source(file_name: &str) -> Option<ConeSource> {
    let base = file_name.rsplit(['/', '\\']).next().unwrap_or(file_name);
    let lower = base.to_ascii_lowercase();
    if lower.ends_with(".json") {
        Some(ConeSource::Json)
    } else if lower.ends_with(".sings") {
        Some(ConeSource::Sings)
    } else if lower.ends_with(".rawfield") {
        Some(ConeSource::Rawfield)
    } else if lower == "th_hat" || lower.ends_with("_th_hat") || lower.ends_with("_th_hat.txt") {
        Some(ConeSource::ThHat)
    } else {
        None
    }
}

/// Cones read from a file, in mesh vertex ids.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedCones {
    /// `(mesh vertex, k)` with `k != 0`, sorted by vertex. Cone angle `2 pi - k pi/2`.
    pub cones: Vec<(VertexId, i32)>,
    /// `Th_hat` only: `(boundary mesh vertex, target boundary angle in radians)`,
    /// sorted by vertex (pi = straight). Empty for the other formats.
    pub boundary_targets: Vec<(VertexId, f64)>,
    /// The file's format.
    pub source: ConeSource,
    /// Human-readable remarks (counts, skipped entries, boundary target summary).
    pub notes: Vec<String>,
}

impl ImportedCones {
    /// Sum of the cone indices.
    pub fn sum_k(&self) -> i64 {
        self.cones.iter().map(|&(_, k)| i64::from(k)).sum()
    }
    /// How many cones have index `k`.
    pub fn count_k(&self, k: i32) -> usize {
        self.cones.iter().filter(|c| c.1 == k).count()
    }
}

/// Where in a cone file something is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// A 1-based line of a text file.
    Line(usize),
    /// A 0-based entry of the JSON `cones` array.
    Entry(usize),
    /// A mesh vertex (for values computed from a field).
    MeshVertex(VertexId),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(l) => write!(f, "line {l}"),
            Location::Entry(i) => write!(f, "cones[{i}]"),
            Location::MeshVertex(v) => write!(f, "mesh vertex {}", v.0),
        }
    }
}

/// Why a cone file cannot be imported. Vertices are input-file vertices (0-based)
/// unless the message says otherwise.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ImportError {
    /// The bytes are not UTF-8.
    #[error("line {line}: the file is not valid UTF-8 text")]
    NotUtf8 { line: usize },
    /// A line does not have the expected shape.
    #[error("{at}: malformed line `{text}`: {expected}")]
    Malformed {
        at: Location,
        text: String,
        expected: String,
    },
    /// The file ends before all announced lines.
    #[error("the file has {found} data lines, but its header (line 1) announces {declared}")]
    WrongEntryCount { declared: usize, found: usize },
    /// A `Th_hat` file must have one line per input vertex.
    #[error("the Th_hat file has {found} lines, but the input mesh has {expected} vertices (one line per vertex)")]
    WrongLineCount { expected: usize, found: usize },
    /// A `.rawfield` file must have one line per mesh face.
    #[error(
        "the field has {found} faces, but the mesh has {expected} (faces must be the input file's triangles, in order)"
    )]
    FaceCountMismatch { expected: usize, found: usize },
    /// The JSON `mesh` counts do not match the mesh.
    #[error("the cone file was made for a mesh with {file_vertices} input vertices and {file_faces} faces, but this mesh has {vertices} and {faces}")]
    MeshMismatch {
        file_vertices: usize,
        file_faces: usize,
        vertices: usize,
        faces: usize,
    },
    /// The JSON is invalid or does not follow the schema.
    #[error("JSON line {line} column {column}: {message}")]
    Json {
        line: usize,
        column: usize,
        message: String,
    },
    /// A header or schema field has an unsupported value.
    #[error("{at}: {message}")]
    Unsupported { at: Location, message: String },
    /// A vertex index outside the input file's vertices.
    #[error("{at}: vertex {vertex} is out of range: the input mesh has {n_vertices} vertices (0-based)")]
    VertexOutOfRange {
        at: Location,
        vertex: i64,
        n_vertices: usize,
    },
    /// A vertex that cleaning dropped (used by no face).
    #[error("{at}: input vertex {vertex} carries a cone but was dropped while cleaning the mesh (no face uses it)")]
    DroppedVertex { at: Location, vertex: u32 },
    /// A target angle that is not a multiple of pi/2 away from 2 pi.
    #[error("{at}: vertex {vertex}: angle {angle} rad is not within 1e-6 of 2*pi - k*pi/2 for an integer k (k = {k_approx:.6})")]
    NotQuarterMultiple {
        at: Location,
        vertex: u32,
        angle: f64,
        k_approx: f64,
    },
    /// A singularity index of an N-field whose curvature is not a multiple of pi/2.
    #[error("{at}: vertex {vertex}: index {index} of a {n}-direction field gives k = 4*{index}/{n}, not an integer")]
    NonIntegerIndex {
        at: Location,
        vertex: i64,
        index: i64,
        n: u32,
    },
    /// A cone angle that is not positive (k >= 4).
    #[error("{at}: vertex {vertex}: k = {k} gives cone angle 2*pi - {k}*pi/2 <= 0")]
    NonPositiveConeAngle { at: Location, vertex: u32, k: i64 },
    /// A cone on a boundary vertex (`.sings`, JSON).
    #[error("{at}: vertex {vertex} is a boundary vertex; cones must be interior")]
    ConeOnBoundary { at: Location, vertex: u32 },
    /// Two entries for the same vertex.
    #[error("{at}: vertex {vertex} already has an entry at {first}{}", if *welded { format!(" (input vertex {first_vertex}, welded into the same mesh vertex)") } else { String::new() })]
    DuplicateVertex {
        at: Location,
        vertex: u32,
        first: Location,
        first_vertex: u32,
        welded: bool,
    },
    /// A value that is not a finite number, or a degenerate field vector.
    #[error("{at}: {message}")]
    BadValue { at: Location, message: String },
    /// The computed field index at a vertex is not close to an integer (an inconsistent field).
    #[error("{at}: the field's index there is {value:.6}, not close to an integer")]
    FieldIndex { at: Location, value: f64 },
    /// Gauss-Bonnet fails on a closed component.
    #[error("Gauss-Bonnet fails on closed component {component} (chi = {chi}): the cone indices sum to {sum_k}, but must sum to 4*chi = {expected}")]
    GaussBonnet {
        component: usize,
        chi: i64,
        sum_k: i64,
        expected: i64,
    },
    /// Gauss-Bonnet fails on a component with boundary, counting the Th_hat boundary targets.
    #[error("Gauss-Bonnet fails on component {component} (chi = {chi}): interior cones sum to k = {sum_k} and the boundary targets' turning sum(pi - angle) = {boundary_turning:.9} rad, but (pi/2)*{sum_k} + {boundary_turning:.9} must equal 2*pi*chi = {expected:.9}")]
    GaussBonnetBoundary {
        component: usize,
        chi: i64,
        sum_k: i64,
        boundary_turning: f64,
        expected: f64,
    },
}

/// Imports the cones of a file of format `source` for `mesh`, whose vertex
/// positions are `positions` and whose input-file vertices map to mesh vertices
/// through `vertex_of_input` (`u32::MAX` for dropped vertices).
///
/// Faces of a `.rawfield` are taken to be the mesh's faces in order (cleaning
/// keeps face order, so this holds for triangle files from which nothing was
/// dropped; the counts are checked).
pub fn import_cones(
    bytes: &[u8],
    source: ConeSource,
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    vertex_of_input: &[u32],
) -> Result<ImportedCones, ImportError> {
    let ctx = Ctx {
        mesh,
        positions,
        vertex_of_input,
    };
    let mut imported = match source {
        ConeSource::Json => {
            let entries = json::parse(bytes, &ctx)?;
            resolve(entries, &ctx, source)?
        }
        ConeSource::Sings => {
            let entries = text::parse_sings(bytes)?;
            resolve(entries, &ctx, source)?
        }
        ConeSource::ThHat => text::import_th_hat(bytes, &ctx)?,
        ConeSource::Rawfield => rawfield::import_rawfield(bytes, &ctx)?,
    };
    check_gauss_bonnet(&imported, &ctx)?;
    imported.cones.sort_by_key(|c| c.0);
    imported.boundary_targets.sort_by_key(|c| c.0);
    Ok(imported)
}

/// The mesh a file is imported for.
struct Ctx<'a> {
    mesh: &'a ManifoldMesh,
    positions: &'a VertexData<[f64; 3]>,
    vertex_of_input: &'a [u32],
}

impl Ctx<'_> {
    /// The mesh vertex of an input vertex index, with range and dropped checks.
    fn mesh_vertex(&self, at: Location, vertex: i64) -> Result<(u32, VertexId), ImportError> {
        let n = self.vertex_of_input.len();
        let iv = match u32::try_from(vertex) {
            Ok(v) if (v as usize) < n => v,
            _ => {
                return Err(ImportError::VertexOutOfRange {
                    at,
                    vertex,
                    n_vertices: n,
                })
            }
        };
        let mv = self.vertex_of_input[iv as usize];
        if mv == u32::MAX || mv as usize >= self.mesh.n_vertices() {
            return Err(ImportError::DroppedVertex { at, vertex: iv });
        }
        Ok((iv, VertexId(mv)))
    }
}

/// One `vertex k` entry of a `.sings` or JSON file.
struct Entry {
    at: Location,
    vertex: i64,
    k: i64,
}

/// Range, dropped, boundary, duplicate and angle checks of a list of entries.
fn resolve(entries: Vec<Entry>, ctx: &Ctx<'_>, source: ConeSource) -> Result<ImportedCones, ImportError> {
    let mut first: Vec<Option<(Location, u32)>> = vec![None; ctx.mesh.n_vertices()];
    let mut cones = Vec::new();
    let mut n_flat = 0usize;
    for e in entries {
        let (iv, v) = ctx.mesh_vertex(e.at, e.vertex)?;
        if let Some((at0, iv0)) = first[v.idx()] {
            return Err(ImportError::DuplicateVertex {
                at: e.at,
                vertex: iv,
                first: at0,
                first_vertex: iv0,
                welded: iv0 != iv,
            });
        }
        first[v.idx()] = Some((e.at, iv));
        if e.k >= 4 {
            return Err(ImportError::NonPositiveConeAngle {
                at: e.at,
                vertex: iv,
                k: e.k,
            });
        }
        if ctx.mesh.is_boundary_vertex(v) {
            return Err(ImportError::ConeOnBoundary { at: e.at, vertex: iv });
        }
        if e.k == 0 {
            n_flat += 1;
            continue;
        }
        let k = i32::try_from(e.k).map_err(|_| ImportError::BadValue {
            at: e.at,
            message: format!("k = {} is out of range", e.k),
        })?;
        cones.push((v, k));
    }
    let mut notes = vec![format!("{} cones from a {} file", cones.len(), source.name())];
    if n_flat > 0 {
        notes.push(format!("{n_flat} entries with k = 0 (flat) were skipped"));
    }
    Ok(ImportedCones {
        cones,
        boundary_targets: Vec::new(),
        source,
        notes,
    })
}

/// Gauss-Bonnet per component: closed components need `sum k = 4 chi`; components
/// with boundary are checked only when boundary targets are given (Th_hat).
fn check_gauss_bonnet(imported: &ImportedCones, ctx: &Ctx<'_>) -> Result<(), ImportError> {
    let topo = ctx.mesh.component_topology();
    let mut sum_k = vec![0i64; topo.len()];
    for &(v, k) in &imported.cones {
        sum_k[ctx.mesh.vertex_component(v).idx()] += i64::from(k);
    }
    let mut turning = vec![0.0f64; topo.len()];
    let mut n_targets = vec![0usize; topo.len()];
    for &(v, angle) in &imported.boundary_targets {
        let c = ctx.mesh.vertex_component(v).idx();
        turning[c] += std::f64::consts::PI - angle;
        n_targets[c] += 1;
    }
    for (c, t) in topo.iter().enumerate() {
        let chi = t.euler_characteristic;
        if t.n_boundary_loops == 0 {
            if sum_k[c] != 4 * chi {
                return Err(ImportError::GaussBonnet {
                    component: c,
                    chi,
                    sum_k: sum_k[c],
                    expected: 4 * chi,
                });
            }
        } else if n_targets[c] > 0 {
            let lhs = std::f64::consts::FRAC_PI_2 * sum_k[c] as f64 + turning[c];
            let expected = 2.0 * std::f64::consts::PI * chi as f64;
            if (lhs - expected).abs() > ANGLE_TOLERANCE * (1 + n_targets[c]) as f64 {
                return Err(ImportError::GaussBonnetBoundary {
                    component: c,
                    chi,
                    sum_k: sum_k[c],
                    boundary_turning: turning[c],
                    expected,
                });
            }
        }
    }
    Ok(())
}

/// The lines of a text file, 1-based, as `&str`; invalid UTF-8 is an error naming the line.
fn text_lines(bytes: &[u8]) -> Result<Vec<(usize, &str)>, ImportError> {
    let s = std::str::from_utf8(bytes).map_err(|e| ImportError::NotUtf8 {
        line: 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count(),
    })?;
    Ok(s.lines().enumerate().map(|(i, l)| (i + 1, l)).collect())
}

/// Drops trailing blank lines.
fn trim_trailing_blank(mut lines: Vec<(usize, &str)>) -> Vec<(usize, &str)> {
    while lines.last().is_some_and(|(_, l)| l.trim().is_empty()) {
        lines.pop();
    }
    lines
}
