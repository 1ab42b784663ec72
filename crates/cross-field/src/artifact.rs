//! Conversion to the XFLD artifact DTO.

use incflat_artifact::field::v1 as dto;
use incflat_mesh::ManifoldMesh;

use crate::{CrossField, SeamRotations};
use discrete_geometry::SeamChain;

/// The XFLD payload.
pub fn to_payload(mesh: &ManifoldMesh, seams: &SeamRotations, chains: &[SeamChain], field: &CrossField) -> dto::Field {
    let seam_edges: Vec<u32> = mesh.edges().filter(|&e| seams.seams[e]).map(|e| e.0).collect();
    dto::Field {
        seam_k: seam_edges.iter().map(|&e| seams.k[incflat_mesh::EdgeId(e)]).collect(),
        seam_edges,
        chains: chains
            .iter()
            .map(|c| dto::Chain {
                vertices: c.vertices.iter().map(|v| v.0).collect(),
                edges: c.edges.iter().map(|e| e.0).collect(),
            })
            .collect(),
        theta: field.theta.iter().copied().collect(),
        energy: field.energy,
    }
}
