//! Seam rotations `omega_e = k_e pi/2` (paper section 3 and Proposition 2).
//!
//! # Convention
//! For a seam edge `e`, let `f0` be the face of halfedge `2e` and `f1` the face
//! of its twin. The parametrization on the `f1` side is the one on the `f0`
//! side rotated by `k_e pi/2` (plus a translation): `J_{f1} e = R(k_e pi/2) J_{f0} e`
//! (eq. 1). Walking a chain of faces, crossing `e` from `f0` to `f1` adds `+k_e`
//! to the accumulated rotation, crossing it from `f1` to `f0` adds `-k_e`; by
//! eq. 4 the sum along a closed chain is its holonomy.
//!
//! # Equations (all modulo 4)
//! - every interior vertex `v`: the counter-clockwise ring around it accumulates
//!   the cone index, `sum = k_v` (0 for a non-cone; Proposition 1). Circulating
//!   counter-clockwise, the walk crosses an edge from the face of the halfedge
//!   entering `v` to the face of the halfedge leaving `v`, so a seam edge counts
//!   `+k_e` at the tip of `2e` and `-k_e` at its tail;
//! - every generator loop of the GEOM artifact: its chain accumulates its rounded
//!   holonomy index.
//!
//! Boundary vertices carry no equation (their curvature is free).
//!
//! # Solution
//! The seams are the cut graph of the tree-cotree with the cones
//! (`discrete_geometry::cut_graph`): a primal forest plus the `2g` leftover
//! edges. Each handle loop crosses exactly one seam edge (its leftover edge; the
//! rest of the loop runs through the dual tree), which fixes that edge. Peeling
//! then determines the forest: an equation with a single unknown edge (a leaf of
//! the remaining seam forest at an interior vertex, or a boundary loop whose
//! connecting seams are otherwise known) fixes it. On a closed component the last
//! vertex equation is implied by Gauss-Bonnet (`sum k_v = 4 chi`, `0 mod 4`) and
//! holds automatically. Every equation is verified at the end.

use discrete_geometry::{cut_graph, GeneratorLoop, TreeCotree};
use incflat_mesh::{EdgeData, EdgeId, FaceId, ManifoldMesh, VertexId};

/// Seams and their rotation indices.
#[derive(Clone, Debug)]
pub struct SeamRotations {
    /// Seam flags (boundary edges are never seams).
    pub seams: EdgeData<bool>,
    /// `k_e` in `0..4` on seam edges (0 elsewhere): rotation `k_e pi/2` from the
    /// side of halfedge `2e` to the side of `2e + 1`.
    pub k: EdgeData<u8>,
}

/// Why seam rotations could not be found.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SeamError {
    /// The loop indices do not match the generators.
    #[error("{given} loop holonomies for {expected} generator loops")]
    LoopCount { given: usize, expected: usize },
    /// A cone is not an interior vertex.
    #[error("cone {vertex} is not an interior vertex")]
    BadCone { vertex: VertexId },
    /// Some seam edges are not determined by the equations.
    #[error("{count} seam edges are not determined by the holonomy equations (first: {first})")]
    Undetermined { count: usize, first: EdgeId },
    /// The holonomies are inconsistent (for example cone indices that violate Gauss-Bonnet).
    #[error("the holonomy equation of {what} fails: the seam rotations give {got} (mod 4), it needs {want}")]
    Inconsistent { what: String, got: i32, want: i32 },
}

/// One equation: `sum coeff * k_e = rhs (mod 4)`.
struct Equation {
    what: String,
    terms: Vec<(EdgeId, i32)>,
    rhs: i32,
}

fn shared_edge(mesh: &ManifoldMesh, f: FaceId, g: FaceId) -> Option<(EdgeId, bool)> {
    mesh.face_halfedges(f)
        .into_iter()
        .find(|h| mesh.face(h.twin()) == Some(g))
        .map(|h| (h.edge(), h.0 % 2 == 0))
}

/// Seam rotation indices for the cut through `cones`, from the cone indices and
/// the rounded holonomy index of every generator loop (same order as `generators`).
pub fn seam_rotations(
    mesh: &ManifoldMesh,
    tc: &TreeCotree,
    generators: &[GeneratorLoop],
    cones: &[(VertexId, i32)],
    loop_k: &[i32],
) -> Result<SeamRotations, SeamError> {
    if loop_k.len() != generators.len() {
        return Err(SeamError::LoopCount {
            given: loop_k.len(),
            expected: generators.len(),
        });
    }
    let mut cone_k = vec![0i32; mesh.n_vertices()];
    for &(v, k) in cones {
        if v.index() >= mesh.n_vertices() || mesh.is_boundary_vertex(v) {
            return Err(SeamError::BadCone { vertex: v });
        }
        cone_k[v.index()] = k;
    }
    let cone_vertices: Vec<VertexId> = cones.iter().map(|c| c.0).collect();
    let seams = cut_graph(mesh, tc, &cone_vertices);

    let mut eqs: Vec<Equation> = Vec::new();
    // Generator loops first: a handle loop has a single unknown, its leftover edge.
    for (g, (gl, &k)) in generators.iter().zip(loop_k).enumerate() {
        let n = gl.faces.len();
        let mut terms = Vec::new();
        for m in 0..n {
            let (f, next) = (gl.faces[m], gl.faces[(m + 1) % n]);
            if let Some((e, from_f0)) = shared_edge(mesh, f, next) {
                if seams[e] {
                    terms.push((e, if from_f0 { 1 } else { -1 }));
                }
            }
        }
        eqs.push(Equation {
            what: format!("generator loop {g}"),
            terms,
            rhs: k,
        });
    }
    for v in mesh.vertices() {
        if mesh.is_boundary_vertex(v) {
            continue;
        }
        let mut terms = Vec::new();
        for h in mesh.outgoing(v) {
            let e = h.edge();
            if seams[e] {
                // h leaves v: v is the tail of h; +1 when v is the tip of 2e.
                let v_is_tip_of_2e = h.0 % 2 == 1;
                terms.push((e, if v_is_tip_of_2e { 1 } else { -1 }));
            }
        }
        eqs.push(Equation {
            what: format!("the ring around {v}"),
            terms,
            rhs: cone_k[v.index()],
        });
    }

    // Peeling: solve equations with a single unknown of unit coefficient.
    let mut value: Vec<Option<i32>> = vec![None; mesh.n_edges()];
    let mut uses: Vec<Vec<usize>> = vec![Vec::new(); mesh.n_edges()];
    for (i, eq) in eqs.iter().enumerate() {
        for &(e, _) in &eq.terms {
            uses[e.index()].push(i);
        }
    }
    let unknown_coeff = |eq: &Equation, value: &[Option<i32>]| -> Option<(EdgeId, i32)> {
        let mut found: Option<(EdgeId, i32)> = None;
        for &(e, c) in &eq.terms {
            if value[e.index()].is_some() {
                continue;
            }
            match &mut found {
                None => found = Some((e, c)),
                Some((f, fc)) if *f == e => *fc += c,
                Some(_) => return None, // two different unknowns
            }
        }
        found
    };
    let mut queue: std::collections::VecDeque<usize> = (0..eqs.len()).collect();
    while let Some(i) = queue.pop_front() {
        let Some((e, c)) = unknown_coeff(&eqs[i], &value) else {
            continue;
        };
        let c = c.rem_euclid(4);
        if c != 1 && c != 3 {
            continue;
        }
        let known: i32 = eqs[i]
            .terms
            .iter()
            .filter_map(|&(f, cf)| value[f.index()].map(|x| cf * x))
            .sum();
        // c * k = rhs - known (mod 4), c = +-1.
        let k = (if c == 1 { 1 } else { -1 }) * (eqs[i].rhs - known);
        value[e.index()] = Some(k.rem_euclid(4));
        queue.extend(uses[e.index()].iter().copied());
    }
    let missing: Vec<EdgeId> = mesh
        .edges()
        .filter(|&e| seams[e] && value[e.index()].is_none())
        .collect();
    if let Some(&first) = missing.first() {
        return Err(SeamError::Undetermined {
            count: missing.len(),
            first,
        });
    }
    for eq in &eqs {
        let got: i32 = eq.terms.iter().map(|&(e, c)| c * value[e.index()].unwrap_or(0)).sum();
        if (got - eq.rhs).rem_euclid(4) != 0 {
            return Err(SeamError::Inconsistent {
                what: eq.what.clone(),
                got: got.rem_euclid(4),
                want: eq.rhs.rem_euclid(4),
            });
        }
    }
    let k: EdgeData<u8> = mesh.edges().map(|e| value[e.index()].unwrap_or(0) as u8).collect();
    Ok(SeamRotations { seams, k })
}
