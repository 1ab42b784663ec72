//! Conversions between [`Cleaned`] meshes and the MESH artifact DTO, and the
//! loader that later stages use to get a [`ManifoldMesh`] back from a MESH artifact.

use incflat_artifact::mesh::v2 as dto;
use incflat_mesh::{ManifoldMesh, TopologyError, VertexData};

use crate::clean::{clean, CleanOptions, Cleaned, MeshError};
use crate::input::ReadFile;

/// The payload of the MESH artifact for a cleaned mesh.
pub fn to_artifact(c: &Cleaned, source: dto::Source) -> dto::Mesh {
    let components = c
        .mesh
        .component_topology()
        .iter()
        .map(|t| dto::Component {
            n_vertices: t.n_vertices as u64,
            n_edges: t.n_edges as u64,
            n_faces: t.n_faces as u64,
            n_boundary_loops: t.n_boundary_loops as u64,
            euler_characteristic: t.euler_characteristic,
            genus: u64::from(t.genus),
        })
        .collect();
    dto::Mesh {
        source,
        positions: c.positions.clone(),
        faces: c.faces.clone(),
        input_vertex: c.input_vertex.clone(),
        vertex_of_input: c.vertex_of_input.clone(),
        input_face: c.input_face.clone(),
        face_component: c.mesh.face_components().iter().map(|k| k.0).collect(),
        components,
        other_input_positions: c.other_input_positions.clone(),
        findings: c
            .findings
            .iter()
            .map(|f| dto::Finding {
                code: f.code.into(),
                action: f.action.into(),
                count: f.count as u64,
                examples: f.examples.clone(),
            })
            .collect(),
    }
}

/// Validates and cleans a file read from disk and builds its MESH payload
/// (`file_name` is recorded as the source's base name; never pass a path).
/// This is what `mesh-io import` writes.
pub fn import(read: &ReadFile, file_name: &str, opts: &CleanOptions) -> Result<(Cleaned, dto::Mesh), MeshError> {
    import_raw(&read.raw, read.format.name(), read.digest, file_name, opts)
}

/// [`import`] of a mesh given as arrays (vertex positions and triangles,
/// 0-based), as a library caller has it: the same validation and cleaning,
/// with errors naming `input vertex i` and `input face i`. The source's
/// format is `arrays` and its digest the SHA-256 of [`arrays_bytes`].
pub fn import_arrays(
    positions: &[[f64; 3]],
    triangles: &[[i64; 3]],
    name: &str,
    opts: &CleanOptions,
) -> Result<(Cleaned, dto::Mesh), MeshError> {
    let raw = crate::RawMesh {
        positions: positions.to_vec(),
        vertex_lines: vec![0; positions.len()],
        polygons: triangles.iter().map(|t| t.to_vec()).collect(),
        polygon_lines: vec![0; triangles.len()],
    };
    let digest = incflat_artifact::sha256(&arrays_bytes(positions, triangles));
    import_raw(&raw, "arrays", digest, name, opts)
}

/// The bytes whose SHA-256 identifies an [`import_arrays`] input: the vertex
/// and triangle counts as little-endian `u64`, then the coordinates as
/// little-endian `f64` and the indices as little-endian `i64`, row by row.
pub fn arrays_bytes(positions: &[[f64; 3]], triangles: &[[i64; 3]]) -> Vec<u8> {
    let mut b = Vec::with_capacity(16 + 24 * (positions.len() + triangles.len()));
    b.extend_from_slice(&(positions.len() as u64).to_le_bytes());
    b.extend_from_slice(&(triangles.len() as u64).to_le_bytes());
    for x in positions.iter().flatten() {
        b.extend_from_slice(&x.to_le_bytes());
    }
    for i in triangles.iter().flatten() {
        b.extend_from_slice(&i.to_le_bytes());
    }
    b
}

fn import_raw(
    raw: &crate::RawMesh,
    format: &str,
    digest: [u8; 32],
    file_name: &str,
    opts: &CleanOptions,
) -> Result<(Cleaned, dto::Mesh), MeshError> {
    let cleaned = clean(raw, opts)?;
    let source = dto::Source {
        file_name: file_name.into(),
        format: format.into(),
        digest,
        n_input_vertices: raw.positions.len() as u64,
        n_input_polygons: raw.polygons.len() as u64,
    };
    let payload = to_artifact(&cleaned, source);
    Ok((cleaned, payload))
}

/// A mesh as later stages use it: connectivity plus positions.
#[derive(Clone, Debug)]
pub struct LoadedMesh {
    /// Connectivity (rebuilt deterministically from the face list).
    pub mesh: ManifoldMesh,
    /// Positions (len = #V).
    pub positions: VertexData<[f64; 3]>,
}

/// Why a MESH payload does not describe a valid mesh (only possible for
/// artifacts not written by `mesh-io`, since the checksum guards against damage).
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The face list is not a manifold mesh.
    #[error("the MESH artifact's faces are not a valid manifold mesh: {0}")]
    Topology(#[from] TopologyError),
    /// Array lengths disagree.
    #[error("the MESH artifact is inconsistent: {0}")]
    Inconsistent(String),
}

/// Rebuilds connectivity from a MESH payload and checks it against the stored
/// per-face components.
pub fn from_artifact(m: &dto::Mesh) -> Result<LoadedMesh, LoadError> {
    let mesh = ManifoldMesh::new(m.positions.len(), &m.faces)?;
    if m.face_component.len() != m.faces.len() || m.input_face.len() != m.faces.len() {
        return Err(LoadError::Inconsistent(
            "per-face arrays do not match the face count".into(),
        ));
    }
    if m.input_vertex.len() != m.positions.len() {
        return Err(LoadError::Inconsistent(
            "input_vertex does not match the vertex count".into(),
        ));
    }
    if mesh
        .face_components()
        .iter()
        .map(|c| c.0)
        .ne(m.face_component.iter().copied())
    {
        return Err(LoadError::Inconsistent(
            "stored face components differ from the connectivity".into(),
        ));
    }
    Ok(LoadedMesh {
        mesh,
        positions: VertexData::from_vec(m.positions.clone()),
    })
}
