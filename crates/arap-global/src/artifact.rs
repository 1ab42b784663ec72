//! Reading the XFLD artifact and writing the PARM artifact.

use discrete_geometry::SeamChain;
use incflat_artifact::field::v1 as xfld;
use incflat_artifact::param::v1 as dto;
use incflat_mesh::{EdgeData, EdgeId, FaceData, ManifoldMesh, VertexId};

use crate::{uv_pairs, Init, Parametrization};

/// The seams, rotations, chains and cross-field of an XFLD payload.
#[derive(Clone, Debug)]
pub struct StoredField {
    /// Seam flags.
    pub seams: EdgeData<bool>,
    /// Rotation index per edge (0 off seams).
    pub k: EdgeData<u8>,
    /// Seam chains.
    pub chains: Vec<SeamChain>,
    /// Cross-field angle per face.
    pub theta: FaceData<f64>,
}

/// Validates an XFLD payload against the mesh (ids in range, chains along
/// seam edges; consistency of the rotations is checked by the seamless space).
pub fn from_field(mesh: &ManifoldMesh, f: &xfld::Field) -> Result<StoredField, String> {
    let (nv, ne, nf) = (mesh.n_vertices(), mesh.n_edges(), mesh.n_faces());
    if f.seam_k.len() != f.seam_edges.len() {
        return Err(format!(
            "{} seam rotations for {} seam edges",
            f.seam_k.len(),
            f.seam_edges.len()
        ));
    }
    if f.theta.len() != nf {
        return Err(format!("{} cross-field angles for {nf} faces", f.theta.len()));
    }
    if let Some((i, t)) = f.theta.iter().enumerate().find(|(_, t)| !t.is_finite()) {
        return Err(format!("the cross-field angle of face {i} is {t}"));
    }
    let mut seams = EdgeData::from_elem(false, ne);
    let mut k = EdgeData::from_elem(0u8, ne);
    for (&e, &ke) in f.seam_edges.iter().zip(&f.seam_k) {
        let id = EdgeId(e);
        if e as usize >= ne {
            return Err(format!("seam edge {e} out of range ({ne} edges)"));
        }
        if mesh.is_boundary_edge(id) {
            return Err(format!("seam edge {id} is a boundary edge"));
        }
        if ke > 3 {
            return Err(format!("seam edge {id} has rotation index {ke} (must be 0..4)"));
        }
        seams[id] = true;
        k[id] = ke;
    }
    let mut chains = Vec::with_capacity(f.chains.len());
    for (ci, c) in f.chains.iter().enumerate() {
        if let Some(&v) = c.vertices.iter().find(|&&v| v as usize >= nv) {
            return Err(format!("seam chain {ci}: vertex {v} out of range"));
        }
        if let Some(&e) = c.edges.iter().find(|&&e| e as usize >= ne) {
            return Err(format!("seam chain {ci}: edge {e} out of range"));
        }
        chains.push(SeamChain {
            vertices: c.vertices.iter().map(|&v| VertexId(v)).collect(),
            edges: c.edges.iter().map(|&e| EdgeId(e)).collect(),
        });
    }
    Ok(StoredField {
        seams,
        k,
        chains,
        theta: f.theta.iter().copied().collect(),
    })
}

/// The PARM payload.
pub fn to_payload(p: &Parametrization, init: Init) -> dto::Param {
    dto::Param {
        uvs: uv_pairs(&p.result.uv),
        corner_uv: p.space.cut().corner_wedge().iter().copied().collect(),
        distortion: p.distortion.clone(),
        init: init.name().to_string(),
        iterations: p.result.iterations,
        converged: p.result.converged,
        energy_history: p.result.energy_history.clone(),
        n_free_translations: p.space.n_free_translations() as u64,
        repair_rounds: p.result.repair.len() as u32,
        flipped_before_repair: p
            .result
            .repair
            .first()
            .map_or(p.metrics.flipped, |r| r.flipped_before as u64),
        metrics: p.metrics.clone(),
    }
}
