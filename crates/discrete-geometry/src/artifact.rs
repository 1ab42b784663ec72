//! Conversions between this crate's results and the GEOM artifact DTO.
//!
//! The artifact stores the decisions (spanning trees, leftover edges, generator
//! loops) so that every later stage sees the same homology basis; per-component
//! curvature totals are stored for reference only and are never read back as
//! inputs (stages recompute curvature through [`crate::Geometry`]).

use incflat_artifact::geometry::v1 as dto;
use incflat_mesh::{ComponentId, EdgeId, FaceData, FaceId, HalfedgeId, Idx, ManifoldMesh, VertexData};

use crate::generators::{check_face_chain, ChainError, GeneratorLoop, LoopKind};
use crate::tree_cotree::{TreeCotree, TreeCotreeError};
use crate::Geometry;

const NONE: u32 = u32::MAX;

/// Computes the tree-cotree and generator loops of a mesh and returns its GEOM
/// payload with the loops (what the `discrete-geometry` binary writes).
pub fn compute(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
) -> Result<(dto::Geometry, Vec<GeneratorLoop>), crate::GeometryError> {
    let geom = Geometry::mollified(mesh, positions)?;
    let tc = crate::tree_cotree(mesh, geom.edge_lengths());
    let generators = crate::generator_loops(mesh, &tc);
    Ok((to_payload(&geom, &tc, &generators), generators))
}

/// The GEOM payload for a mesh, its geometry and its tree-cotree.
pub fn to_payload(geom: &Geometry<'_>, tc: &TreeCotree, generators: &[GeneratorLoop]) -> dto::Geometry {
    let mesh = geom.mesh();
    let topo = mesh.component_topology();
    let curv = geom.vertex_curvatures();
    let nc = topo.len();
    let (mut interior, mut boundary) = (vec![0.0f64; nc], vec![0.0f64; nc]);
    for v in mesh.vertices() {
        let c = mesh.vertex_component(v).idx();
        if mesh.is_boundary_vertex(v) {
            boundary[c] += curv[v];
        } else {
            interior[c] += curv[v];
        }
    }
    let residuals = geom.gauss_bonnet_residual();
    let components = topo
        .iter()
        .enumerate()
        .map(|(c, t)| dto::Component {
            n_vertices: t.n_vertices as u64,
            n_edges: t.n_edges as u64,
            n_faces: t.n_faces as u64,
            n_boundary_loops: t.n_boundary_loops as u64,
            euler_characteristic: t.euler_characteristic,
            genus: u64::from(t.genus),
            root_vertex: tc.primal_roots()[c].0,
            root_face: tc.dual_roots()[c].0,
            interior_curvature: interior[c],
            boundary_curvature: boundary[c],
            gauss_bonnet_residual: residuals[c],
        })
        .collect();
    let boundary_loops = mesh
        .boundary_loops()
        .iter()
        .map(|l| dto::BoundaryLoop {
            component: mesh.face(l[0]).map(|f| mesh.face_component(f).0).unwrap_or(NONE),
            vertices: l.iter().map(|&h| mesh.tail(h).0).collect(),
        })
        .collect();
    let generators = generators
        .iter()
        .map(|g| {
            let (kind, index) = match g.kind {
                LoopKind::Handle { edge } => (0u8, edge.0),
                LoopKind::Boundary { boundary_loop } => (1u8, boundary_loop as u32),
            };
            dto::Generator {
                component: g.component.0,
                kind,
                index,
                faces: g.faces.iter().map(|f| f.0).collect(),
            }
        })
        .collect();
    dto::Geometry {
        components,
        primal_parent: tc.primal_parent().iter().map(|p| p.map_or(NONE, |h| h.0)).collect(),
        dual_parent: tc.dual_parent().iter().map(|p| p.map_or(NONE, |h| h.0)).collect(),
        leftover_edges: tc.leftover().iter().map(|e| e.0).collect(),
        boundary_loops,
        generators,
    }
}

/// Why a GEOM payload does not fit the mesh it claims to describe.
#[derive(Debug, thiserror::Error)]
pub enum GeomArtifactError {
    /// The stored trees are not a valid tree-cotree of this mesh.
    #[error("the GEOM artifact's trees do not fit the mesh: {0}")]
    Trees(#[from] TreeCotreeError),
    /// A stored id is out of range.
    #[error("the GEOM artifact has {what} {id} out of range (the mesh has {n})")]
    OutOfRange { what: &'static str, id: u32, n: usize },
    /// A generator is not a closed face chain.
    #[error("GEOM generator {index} is not a closed face chain: {source}")]
    Chain { index: usize, source: ChainError },
    /// A generator's kind byte is unknown.
    #[error("GEOM generator {index} has unknown kind {kind}")]
    Kind { index: usize, kind: u8 },
}

/// The decisions stored in a GEOM artifact, validated against the mesh.
#[derive(Clone, Debug)]
pub struct StoredGeometry {
    /// The tree-cotree decomposition.
    pub tree_cotree: TreeCotree,
    /// The generator loops, in stored order.
    pub generators: Vec<GeneratorLoop>,
}

fn opt_halfedge(mesh: &ManifoldMesh, h: u32) -> Result<Option<HalfedgeId>, GeomArtifactError> {
    if h == NONE {
        Ok(None)
    } else if (h as usize) < mesh.n_halfedges() {
        Ok(Some(HalfedgeId(h)))
    } else {
        Err(GeomArtifactError::OutOfRange {
            what: "halfedge",
            id: h,
            n: mesh.n_halfedges(),
        })
    }
}

/// Reads the decisions back from a GEOM payload and validates them.
pub fn from_payload(mesh: &ManifoldMesh, g: &dto::Geometry) -> Result<StoredGeometry, GeomArtifactError> {
    let primal: VertexData<Option<HalfedgeId>> = g
        .primal_parent
        .iter()
        .map(|&h| opt_halfedge(mesh, h))
        .collect::<Result<_, _>>()?;
    let dual: FaceData<Option<HalfedgeId>> = g
        .dual_parent
        .iter()
        .map(|&h| opt_halfedge(mesh, h))
        .collect::<Result<_, _>>()?;
    let mut leftover = Vec::with_capacity(g.leftover_edges.len());
    for &e in &g.leftover_edges {
        if e as usize >= mesh.n_edges() {
            return Err(GeomArtifactError::OutOfRange {
                what: "edge",
                id: e,
                n: mesh.n_edges(),
            });
        }
        leftover.push(EdgeId(e));
    }
    let tree_cotree = TreeCotree::from_parts(mesh, primal, dual, leftover)?;
    let mut generators = Vec::with_capacity(g.generators.len());
    for (index, s) in g.generators.iter().enumerate() {
        let kind = match s.kind {
            0 => LoopKind::Handle { edge: EdgeId(s.index) },
            1 => LoopKind::Boundary {
                boundary_loop: s.index as usize,
            },
            kind => return Err(GeomArtifactError::Kind { index, kind }),
        };
        let faces: Vec<FaceId> = s.faces.iter().map(|&f| FaceId(f)).collect();
        check_face_chain(mesh, &faces).map_err(|source| GeomArtifactError::Chain { index, source })?;
        generators.push(GeneratorLoop {
            component: ComponentId(s.component),
            kind,
            faces,
        });
    }
    Ok(StoredGeometry {
        tree_cotree,
        generators,
    })
}
