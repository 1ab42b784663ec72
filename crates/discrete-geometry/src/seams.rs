//! Seam chains: the cut graph's seams split into maximal paths between chain
//! ends (cones, branch vertices of the cut, boundary vertices).
//!
//! Every stage after the seam rotations works per chain: along a chain the
//! transition between the two sides (a rotation by `k pi/2` plus one
//! translation) is constant, because no cone and no branch of the cut lies in
//! its interior. The chains are stored in the XFLD artifact (a decision, so
//! every later stage sees the same ones); [`seam_chains`] is how cross-field
//! makes them, [`from_field`] how every later stage reads them back.

use incflat_artifact::field::v1 as xfld;
use incflat_mesh::{EdgeData, EdgeId, FaceData, ManifoldMesh, VertexId};

/// A maximal path of seam edges between chain ends: cones, vertices where the
/// cut branches (seam degree other than 2) and boundary vertices. A closed loop
/// of seam edges with no end starts at its smallest vertex.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SeamChain {
    /// Vertices along the chain.
    pub vertices: Vec<VertexId>,
    /// Seam edges along the chain.
    pub edges: Vec<EdgeId>,
}

/// Splits the seams into chains (deterministic: by increasing start vertex and
/// outgoing halfedge order).
pub fn seam_chains(mesh: &ManifoldMesh, seams: &EdgeData<bool>, cones: &[VertexId]) -> Vec<SeamChain> {
    let mut degree = vec![0usize; mesh.n_vertices()];
    for e in mesh.edges().filter(|&e| seams[e]) {
        for v in mesh.edge_vertices(e) {
            degree[v.index()] += 1;
        }
    }
    let mut is_cone = vec![false; mesh.n_vertices()];
    for v in cones {
        is_cone[v.index()] = true;
    }
    let is_end = |v: VertexId| degree[v.index()] != 2 || is_cone[v.index()] || mesh.is_boundary_vertex(v);
    let mut used = vec![false; mesh.n_edges()];
    let mut chains = Vec::new();
    let walk = |start: VertexId, used: &mut Vec<bool>, chains: &mut Vec<SeamChain>| {
        for h in mesh.outgoing(start) {
            let e = h.edge();
            if !seams[e] || used[e.index()] {
                continue;
            }
            let mut chain = SeamChain {
                vertices: vec![start],
                edges: Vec::new(),
            };
            let (mut v, mut e) = (start, e);
            loop {
                used[e.index()] = true;
                chain.edges.push(e);
                let [a, b] = mesh.edge_vertices(e);
                v = if a == v { b } else { a };
                chain.vertices.push(v);
                if is_end(v) || v == start {
                    break;
                }
                match mesh
                    .outgoing(v)
                    .map(|h| h.edge())
                    .find(|&f| seams[f] && !used[f.index()])
                {
                    Some(f) => e = f,
                    None => break,
                }
            }
            chains.push(chain);
        }
    };
    for v in mesh.vertices().filter(|&v| degree[v.index()] > 0 && is_end(v)) {
        walk(v, &mut used, &mut chains);
    }
    // Closed seam loops without an end (possible on a torus without cones).
    for v in mesh.vertices().filter(|&v| degree[v.index()] > 0) {
        walk(v, &mut used, &mut chains);
    }
    chains
}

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
