//! Quad meshes from integer-grid maps: QEx (Ebke, Bommes, Campen, Kobbelt
//! 2013), on a closed surface.
//!
//! # What is extracted
//! The input is a valid integer-grid map (the GRID artifact): per corner UVs
//! in grid units, every seam transition `z -> i^k z + t` with `t` a Gaussian
//! integer, every cone on an integer point, no flipped triangle. Its integer
//! iso-lines cut the surface into unit squares; their vertices are the grid
//! points (integer UVs), their edges the unit segments between neighbouring
//! grid points. A regular grid point has 4 grid edges, a cone of index `k`
//! (angle `2 pi - k pi/2`) has `4 - k`: the quad mesh's only irregular
//! vertices are the cones.
//!
//! # Steps
//! 1. **Sanitize** ([`fixed`]): every corner's UV in fixed point (`i64`
//!    multiples of `2^-bits` grid units), one corner per vertex rounded (a
//!    cone's snapped to its integer) and the others its exact images through
//!    the edge transitions, so that every predicate below is exact.
//! 2. **Grid points** ([`trace::Tracer::grid_points`]): the integer points of
//!    every closed triangle, classified by exact orientation as at a vertex,
//!    inside an edge or inside a face, each once.
//! 3. **Trace** ([`trace::Tracer::trace`]): from every grid point, along each
//!    outgoing direction, the unit segment through the triangles to the next
//!    grid point; the arrival direction reversed names the twin grid edge.
//!    Every grid edge must be found from both of its ends (a check).
//! 4. **Faces**: walk the half-edge graph (at the tip of a half-edge, the
//!    next one is the clockwise neighbour of its twin), every face must be a
//!    quad; the Euler characteristic must be the input's.
//!
//! Each quad's UVs are the unit square `P, P + D, P + D + iD, P + iD` of its
//! first half-edge's chart; each quad vertex keeps the input face and
//! barycentric coordinates it lies at, and its 3D position is interpolated
//! there.
//!
//! 5. **Relax** ([`relax`]): an irregular vertex whose quads have a nearly
//!    straight or reflex corner (sine below [`relax::MIN_CORNER_SINE`]) moves
//!    towards the centroid of its neighbours, on the input surface (its
//!    source is the new point); every other vertex stays at its grid point.
//!
//! # Distortion (the paper's Fig. 11)
//! A quad as the bilinear map of the unit square onto its corners `x_0..x_3`:
//! at the centre, `J = [(x_1 - x_0 + x_2 - x_3) / 2, (x_3 - x_0 + x_2 - x_1) / 2] / h`
//! with `h` the target edge length (mesh units per grid unit), and its
//! distortion `min_R ||J - R||_F = sqrt((s_1 - 1)^2 + (s_2 - 1)^2)` over its
//! singular values.

pub mod fixed;
pub mod relax;
pub mod stage;
pub mod trace;

use std::collections::BTreeMap;

use incflat_mesh::{FaceId, Idx, ManifoldMesh, VertexData, VertexId};

use crate::fixed::{sanitize, GridMap};
use crate::trace::{Loc, Tracer};

/// Why extraction failed.
#[derive(Debug, thiserror::Error)]
pub enum ExtractError {
    /// The GRID artifact does not fit the mesh.
    #[error("mismatched inputs: {0}")]
    Mismatch(String),
    /// The mesh has a boundary: boundary alignment is not there yet.
    #[error("quad extraction needs a closed surface (boundary alignment to grid lines is not implemented yet): {0}")]
    Boundary(String),
    /// The map is not an integer-grid map (a seam translation or a cone off the integers).
    #[error("the grid map is not integral: {0}")]
    NotIntegral(String),
    /// The map is integral but the grid does not close into quads.
    #[error("the grid map does not give a quad mesh: {0}")]
    Inconsistent(String),
}

/// Where a quad vertex lies on the input surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Source {
    /// 0 at a mesh vertex, 1 inside an edge, 2 inside a face.
    pub kind: u8,
    /// The vertex, edge or face.
    pub element: u32,
    /// A face holding it.
    pub face: FaceId,
    /// Its barycentric coordinates in that face (the face's vertex order).
    pub bary: [f64; 3],
}

/// An irregular quad vertex (a cone).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Irregular {
    /// The quad vertex.
    pub vertex: u32,
    /// Its valence.
    pub valence: u32,
    /// The mesh vertex (the cone).
    pub cone: VertexId,
}

/// An extracted quad mesh.
#[derive(Clone, Debug)]
pub struct QuadMesh {
    /// 3D positions of the quad vertices.
    pub positions: Vec<[f64; 3]>,
    /// Where each quad vertex lies on the input.
    pub sources: Vec<Source>,
    /// The quads, counter-clockwise (the input's orientation).
    pub quads: Vec<[u32; 4]>,
    /// Each quad's corner UVs (integers, in one chart).
    pub quad_uv: Vec<[[i64; 2]; 4]>,
    /// Per quad distortion (Fig. 11).
    pub distortion: Vec<f64>,
    /// The irregular vertices.
    pub irregular: Vec<Irregular>,
    /// Fixed-point bits of the sanitized map.
    pub bits: u32,
    /// Grid edges.
    pub n_edges: usize,
    /// Irregular vertices moved off their cone by [`relax::relax_irregular`].
    pub relaxed: usize,
}

/// Extracts the quad mesh of an integer-grid map of a closed mesh.
/// `edge_length` is the target edge length in mesh units (one grid unit).
pub fn extract(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    grid: &GridMap<'_>,
    edge_length: f64,
) -> Result<QuadMesh, ExtractError> {
    if positions.len() != mesh.n_vertices() {
        return Err(ExtractError::Mismatch(format!(
            "{} positions for {} vertices",
            positions.len(),
            mesh.n_vertices()
        )));
    }
    let fm = sanitize(mesh, grid)?;
    let tr = Tracer { mesh, fm: &fm };
    let locs = tr.grid_points();
    let index: BTreeMap<Loc, usize> = locs.iter().enumerate().map(|(i, &l)| (l, i)).collect();
    let slots: Vec<Vec<trace::Slot>> = locs.iter().map(|&l| tr.slots(l)).collect();
    let mut offset = Vec::with_capacity(locs.len() + 1);
    offset.push(0usize);
    for s in &slots {
        offset.push(offset.last().copied().unwrap_or(0) + s.len());
    }
    let n_he = *offset.last().unwrap_or(&0);
    // Valences: 4 everywhere but at cones.
    let mut cone_k = BTreeMap::new();
    for &(v, k) in grid.cones {
        cone_k.insert(v, k);
    }
    let mut irregular = Vec::new();
    for (i, (&l, s)) in locs.iter().zip(&slots).enumerate() {
        let k = match l {
            Loc::Vertex(v) => cone_k.get(&v).copied().unwrap_or(0),
            _ => 0,
        };
        if s.len() as i64 != 4 - k as i64 {
            return Err(ExtractError::Inconsistent(format!(
                "the grid point {l:?} has {} grid edges, not {}",
                s.len(),
                4 - k
            )));
        }
        if let (Loc::Vertex(v), true) = (l, k != 0) {
            irregular.push(Irregular {
                vertex: i as u32,
                valence: s.len() as u32,
                cone: v,
            });
        }
    }
    if irregular.len() != cone_k.len() {
        let missing = cone_k
            .keys()
            .find(|v| !index.contains_key(&Loc::Vertex(**v)))
            .map(|v| v.to_string())
            .unwrap_or_default();
        return Err(ExtractError::Inconsistent(format!(
            "cone vertex {missing} is not a grid point"
        )));
    }
    // Trace every grid edge; the twin of each half-edge.
    let mut twin = vec![usize::MAX; n_he];
    for (i, &l) in locs.iter().enumerate() {
        for (j, s) in slots[i].iter().enumerate() {
            let (b, t, d) = tr.trace(s)?;
            let bi = *index.get(&b).ok_or_else(|| {
                ExtractError::Inconsistent(format!(
                    "the grid edge from {l:?} arrives at {b:?}, which is not among the grid points"
                ))
            })?;
            let bj = tr.slot_of(b, &slots[bi], t, (d + 2) % 4).ok_or_else(|| {
                ExtractError::Inconsistent(format!(
                    "the grid edge from {l:?} arrives at {b:?} from no grid direction of it"
                ))
            })?;
            twin[offset[i] + j] = offset[bi] + bj;
        }
    }
    // The grid point of half-edge `h` (the one whose slots hold it).
    let loc_of = |h: usize| offset.partition_point(|&o| o <= h) - 1;
    for h in 0..n_he {
        let t = twin[h];
        if t >= n_he || twin[t] != h {
            let i = loc_of(h);
            return Err(ExtractError::Inconsistent(format!(
                "the grid edge {} of grid point {:?} is not traced back from its other end",
                h - offset[i],
                locs[i]
            )));
        }
    }
    // next: at the tip, the clockwise neighbour of the twin.
    let next = |h: usize| {
        let t = twin[h];
        let b = loc_of(t);
        let deg = offset[b + 1] - offset[b];
        offset[b] + (t - offset[b] + deg - 1) % deg
    };
    let mut seen = vec![false; n_he];
    let mut quads = Vec::new();
    let mut quad_uv = Vec::new();
    for h0 in 0..n_he {
        if seen[h0] {
            continue;
        }
        let mut cycle = Vec::new();
        let mut h = h0;
        loop {
            seen[h] = true;
            cycle.push(h);
            h = next(h);
            if h == h0 || cycle.len() > 4 {
                break;
            }
        }
        if cycle.len() != 4 || h != h0 {
            let i = loc_of(h0);
            return Err(ExtractError::Inconsistent(format!(
                "the face left of grid edge {} of grid point {:?} is not a quad",
                h0 - offset[i],
                locs[i]
            )));
        }
        quads.push([0, 1, 2, 3].map(|k| loc_of(cycle[k]) as u32));
        let i = loc_of(h0);
        let s = &slots[i][h0 - offset[i]];
        let p = [s.start[0] >> fm.bits, s.start[1] >> fm.bits];
        let d = fixed::rot(s.dir, [1, 0]);
        let e = fixed::rot(1, d);
        quad_uv.push([
            p,
            [p[0] + d[0], p[1] + d[1]],
            [p[0] + d[0] + e[0], p[1] + d[1] + e[1]],
            [p[0] + e[0], p[1] + e[1]],
        ]);
    }
    let n_edges = n_he / 2;
    let chi = locs.len() as i64 - n_edges as i64 + quads.len() as i64;
    let chi_mesh: i64 = mesh.component_topology().iter().map(|c| c.euler_characteristic).sum();
    if chi != chi_mesh {
        return Err(ExtractError::Inconsistent(format!(
            "the quad mesh has Euler characteristic {chi}, the input {chi_mesh}"
        )));
    }
    // Positions and sources.
    let mut pos = Vec::with_capacity(locs.len());
    let mut sources = Vec::with_capacity(locs.len());
    for &l in &locs {
        let src = source_of(mesh, &fm, l);
        let fv = mesh.face_vertices(src.face);
        let mut x = [0.0; 3];
        for (b, v) in src.bary.iter().zip(fv) {
            for (xi, pi) in x.iter_mut().zip(positions[v]) {
                *xi += b * pi;
            }
        }
        pos.push(x);
        sources.push(src);
    }
    let relaxed = relax::relax_irregular(mesh, positions, &mut pos, &mut sources, &quads, &irregular);
    let distortion = quads.iter().map(|q| quad_distortion(&pos, q, edge_length)).collect();
    Ok(QuadMesh {
        positions: pos,
        sources,
        quads,
        quad_uv,
        distortion,
        irregular,
        bits: fm.bits,
        n_edges,
        relaxed,
    })
}

fn source_of(mesh: &ManifoldMesh, fm: &fixed::FixedMap, l: Loc) -> Source {
    let f64p = |z: fixed::P| fm.to_f64(z);
    match l {
        Loc::Vertex(v) => {
            let h = mesh.outgoing(v).next().unwrap_or_default();
            let f = mesh.face(h).unwrap_or(FaceId::new(0));
            let i = mesh.local_index(h);
            let mut bary = [0.0; 3];
            bary[i] = 1.0;
            Source {
                kind: 0,
                element: v.0,
                face: f,
                bary,
            }
        }
        Loc::Edge(h, z) => {
            let f = mesh.face(h).unwrap_or(FaceId::new(0));
            let a = f64p(fm.corner[mesh.tail_corner(h).idx()]);
            let b = f64p(fm.corner[mesh.tail_corner(mesh.next(h)).idx()]);
            let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
            let (zx, zy) = (z[0] as f64 - a[0], z[1] as f64 - a[1]);
            let t = ((zx * ex + zy * ey) / (ex * ex + ey * ey)).clamp(0.0, 1.0);
            let i = mesh.local_index(h);
            let mut bary = [0.0; 3];
            bary[i] = 1.0 - t;
            bary[(i + 1) % 3] = t;
            Source {
                kind: 1,
                element: h.edge().0,
                face: f,
                bary,
            }
        }
        Loc::Face(f, z) => {
            let c = [0, 1, 2].map(|i| f64p(fm.corner[3 * f.idx() + i]));
            let zf = [z[0] as f64, z[1] as f64];
            let area =
                |a: [f64; 2], b: [f64; 2], p: [f64; 2]| (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
            let w = [area(c[1], c[2], zf), area(c[2], c[0], zf), area(c[0], c[1], zf)];
            let s = w[0] + w[1] + w[2];
            Source {
                kind: 2,
                element: f.0,
                face: f,
                bary: [w[0] / s, w[1] / s, w[2] / s],
            }
        }
    }
}

/// `min_R ||J - R||_F` of the quad's bilinear map at its centre, `J` in
/// units of the target edge length `h`.
pub fn quad_distortion(pos: &[[f64; 3]], q: &[u32; 4], h: f64) -> f64 {
    let x = q.map(|i| pos[i as usize]);
    let mut ju = [0.0; 3];
    let mut jv = [0.0; 3];
    for k in 0..3 {
        ju[k] = (x[1][k] - x[0][k] + x[2][k] - x[3][k]) / (2.0 * h);
        jv[k] = (x[3][k] - x[0][k] + x[2][k] - x[1][k]) / (2.0 * h);
    }
    let dot = |a: &[f64; 3], b: &[f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let (a, b, c) = (dot(&ju, &ju), dot(&ju, &jv), dot(&jv, &jv));
    // Eigenvalues of the Gram matrix [[a, b], [b, c]].
    let m = 0.5 * (a + c);
    let r = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let s1 = (m + r).max(0.0).sqrt();
    let s2 = (m - r).max(0.0).sqrt();
    ((s1 - 1.0).powi(2) + (s2 - 1.0).powi(2)).sqrt()
}
