//! Sanitization (QEx section 3.1): the integer-grid map in exact fixed point.
//!
//! Every corner's UV becomes a pair of `i64` multiples of `2^-bits` grid
//! units. Integers (grid points, cones, translations) are exact in it, and
//! the transition across an interior edge, `z -> i^k z + t` with `t` a
//! Gaussian integer, maps fixed-point values to fixed-point values exactly.
//! One corner of each vertex is rounded to the fixed-point grid (a cone's is
//! snapped to its integer); the others are its images through the edge
//! transitions around the vertex, so both sides of every seam agree exactly.
//! All predicates afterwards are exact `i128` arithmetic: with coordinates
//! below `2^61` in magnitude, differences stay below `2^62` and the cross
//! product of two differences below `2^125`.

use incflat_mesh::{CornerId, HalfedgeId, Idx, ManifoldMesh, VertexId};

use crate::ExtractError;

/// A fixed-point point or vector (`value * 2^bits`).
pub type P = [i64; 2];

/// The exact map: per corner coordinates and per interior halfedge the
/// transition from its face's chart to its twin's.
pub struct FixedMap {
    /// Fixed-point bits: one grid unit is `1 << bits`.
    pub bits: u32,
    /// Per corner (`3f + i`), its UV in face `f`'s chart.
    pub corner: Vec<P>,
    /// Per halfedge `h` (with a face on both sides), `(k, t)` of the map from
    /// `face(h)`'s chart to `face(twin(h))`'s: `z -> i^k z + t`, `t` in grid units.
    pub transition: Vec<(u8, [i64; 2])>,
}

/// `i^k z`, exact.
#[inline]
pub fn rot(k: u8, z: P) -> P {
    match k & 3 {
        0 => z,
        1 => [-z[1], z[0]],
        2 => [-z[0], -z[1]],
        _ => [z[1], -z[0]],
    }
}

/// `(b - a) x (c - a)`, exact.
#[inline]
pub fn orient(a: P, b: P, c: P) -> i128 {
    let (bx, by) = (b[0] as i128 - a[0] as i128, b[1] as i128 - a[1] as i128);
    let (cx, cy) = (c[0] as i128 - a[0] as i128, c[1] as i128 - a[1] as i128);
    bx * cy - by * cx
}

/// `u x v` of two vectors, exact.
#[inline]
pub fn cross(u: P, v: P) -> i128 {
    u[0] as i128 * v[1] as i128 - u[1] as i128 * v[0] as i128
}

/// `u . v` of two vectors, exact.
#[inline]
pub fn dot(u: P, v: P) -> i128 {
    u[0] as i128 * v[0] as i128 + u[1] as i128 * v[1] as i128
}

#[inline]
pub fn sub(a: P, b: P) -> P {
    [a[0] - b[0], a[1] - b[1]]
}

#[inline]
pub fn add(a: P, b: P) -> P {
    [a[0] + b[0], a[1] + b[1]]
}

impl FixedMap {
    /// Applies the transition of halfedge `h` (from its face's chart to its
    /// twin's) to a point.
    #[inline]
    pub fn point_across(&self, h: HalfedgeId, z: P) -> P {
        let (k, t) = self.transition[h.idx()];
        let r = rot(k, z);
        [r[0] + (t[0] << self.bits), r[1] + (t[1] << self.bits)]
    }

    /// The transition's rotation applied to a vector.
    #[inline]
    pub fn vector_across(&self, h: HalfedgeId, d: P) -> P {
        rot(self.transition[h.idx()].0, d)
    }

    /// One grid unit.
    #[inline]
    pub fn unit(&self) -> i64 {
        1i64 << self.bits
    }

    /// A fixed-point value in grid units.
    #[inline]
    pub fn to_f64(&self, z: P) -> [f64; 2] {
        let s = (self.bits as f64).exp2();
        [z[0] as f64 / s, z[1] as f64 / s]
    }
}

/// The corners' wedges and UVs of a GRID artifact, and its cones.
pub struct GridMap<'a> {
    /// UV of every wedge (grid units).
    pub uvs: &'a [[f64; 2]],
    /// The wedge of every corner (len 3 #F).
    pub corner_uv: &'a [u32],
    /// Cone vertices and indices.
    pub cones: &'a [(VertexId, i32)],
}

/// Tolerance (grid units) for a value of the GRID artifact that must be an
/// integer (cones, translations): it is written to round-off.
const INTEGER_TOL: f64 = 1e-6;

/// Builds the exact map. Errors name the offending edge or vertex.
pub fn sanitize(mesh: &ManifoldMesh, g: &GridMap<'_>) -> Result<FixedMap, ExtractError> {
    let n_c = mesh.n_corners();
    if g.corner_uv.len() != n_c || g.corner_uv.iter().any(|&w| w as usize >= g.uvs.len()) {
        return Err(ExtractError::Mismatch(format!(
            "the GRID artifact has {} corners (wedges below {}), the mesh {}",
            g.corner_uv.len(),
            g.uvs.len(),
            n_c
        )));
    }
    if let Some(e) = mesh.edges().find(|&e| mesh.is_boundary_edge(e)) {
        let [a, b] = mesh.edge_vertices(e);
        return Err(ExtractError::Boundary(format!(
            "edge {e} ({a} - {b}) is a boundary edge"
        )));
    }
    let uv = |c: CornerId| {
        let t = g.uvs[g.corner_uv[c.idx()] as usize];
        [t[0], t[1]]
    };
    let mut max_abs = 0.0f64;
    for t in g.uvs {
        if !t[0].is_finite() || !t[1].is_finite() {
            return Err(ExtractError::NotIntegral("a UV is not finite".into()));
        }
        max_abs = max_abs.max(t[0].abs()).max(t[1].abs());
    }
    // Room for the coordinates, their integer neighbours and translations.
    let mag = (max_abs + 4.0).log2().ceil() as u32 + 1;
    if mag > 40 {
        return Err(ExtractError::NotIntegral(format!("UVs up to {max_abs:e} grid units")));
    }
    let bits = (60 - mag).min(40);
    let scale = (bits as f64).exp2();
    let q = |x: f64| (x * scale).round() as i64;

    // Transitions from the wedge UVs, k and t rounded.
    let mut transition = vec![(0u8, [0i64; 2]); mesh.n_halfedges()];
    for h in mesh.halfedges() {
        let (Some(_), Some(_)) = (mesh.face(h), mesh.face(h.twin())) else {
            continue;
        };
        let (ca, cb) = (mesh.tail_corner(h), mesh.tail_corner(mesh.next(h)));
        let t_h = h.twin();
        let (ca2, cb2) = (mesh.tail_corner(mesh.next(t_h)), mesh.tail_corner(t_h));
        if g.corner_uv[ca.idx()] == g.corner_uv[ca2.idx()] && g.corner_uv[cb.idx()] == g.corner_uv[cb2.idx()] {
            continue;
        }
        let (a, b, a2, b2) = (uv(ca), uv(cb), uv(ca2), uv(cb2));
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let (fx, fy) = (b2[0] - a2[0], b2[1] - a2[1]);
        let n = ex * ex + ey * ey;
        // (f / e) = i^k
        let (rx, ry) = ((fx * ex + fy * ey) / n, (fy * ex - fx * ey) / n);
        let k = ((ry.atan2(rx) / std::f64::consts::FRAC_PI_2).round() as i64).rem_euclid(4) as u8;
        let ik = rot(k, [1, 0]);
        if (rx - ik[0] as f64).abs() > 1e-3 || (ry - ik[1] as f64).abs() > 1e-3 {
            return Err(ExtractError::NotIntegral(format!(
                "edge {} ({} - {}): its sides differ by no rotation of k pi/2",
                h.edge(),
                mesh.tail(h),
                mesh.tip(h)
            )));
        }
        let ra = rotf(k, a);
        let t = [a2[0] - ra[0], a2[1] - ra[1]];
        let ti = [t[0].round(), t[1].round()];
        let rb = rotf(k, b);
        let tb = [b2[0] - rb[0], b2[1] - rb[1]];
        if (t[0] - ti[0]).abs().max((t[1] - ti[1]).abs()) > INTEGER_TOL
            || (tb[0] - ti[0]).abs().max((tb[1] - ti[1]).abs()) > INTEGER_TOL
        {
            return Err(ExtractError::NotIntegral(format!(
                "edge {} ({} - {}): the translation across it, ({:.9}, {:.9}), is not an integer",
                h.edge(),
                mesh.tail(h),
                mesh.tip(h),
                t[0],
                t[1]
            )));
        }
        transition[h.idx()] = (k, [ti[0] as i64, ti[1] as i64]);
    }
    let fm = FixedMap {
        bits,
        corner: vec![[0, 0]; n_c],
        transition,
    };
    let mut corner = vec![[0i64; 2]; n_c];
    let mut is_cone = vec![false; mesh.n_vertices()];
    for &(v, _) in g.cones {
        if v.idx() < is_cone.len() {
            is_cone[v.idx()] = true;
        }
    }
    for v in mesh.vertices() {
        let out: Vec<HalfedgeId> = mesh.outgoing(v).collect();
        let c0 = mesh.tail_corner(out[0]);
        let u0 = uv(c0);
        let mut z = if is_cone[v.idx()] {
            let r = [u0[0].round(), u0[1].round()];
            if (u0[0] - r[0]).abs().max((u0[1] - r[1]).abs()) > INTEGER_TOL {
                return Err(ExtractError::NotIntegral(format!(
                    "cone vertex {v} sits at ({:.9}, {:.9}), not at an integer point",
                    u0[0], u0[1]
                )));
            }
            [(r[0] as i64) << bits, (r[1] as i64) << bits]
        } else {
            [q(u0[0]), q(u0[1])]
        };
        corner[c0.idx()] = z;
        for (j, &h) in out.iter().enumerate() {
            // From the corner of h to the next corner ccw, across prev(h).
            let p = mesh.prev(h);
            z = fm.point_across(p, z);
            let next = out[(j + 1) % out.len()];
            let c = mesh.tail_corner(next);
            if j + 1 == out.len() {
                if z != corner[c.idx()] {
                    return Err(ExtractError::Inconsistent(format!(
                        "the transitions around vertex {v} do not close (a seam rotation or translation is off)"
                    )));
                }
            } else {
                let u = uv(c);
                let zf = fm.to_f64(z);
                if (zf[0] - u[0]).abs().max((zf[1] - u[1]).abs()) > INTEGER_TOL * (1.0 + max_abs) {
                    return Err(ExtractError::Inconsistent(format!(
                        "vertex {v}: its UV in face {} is not the image of its UV in face {} through the seams",
                        mesh.corner_face(c),
                        mesh.corner_face(c0)
                    )));
                }
                corner[c.idx()] = z;
            }
        }
    }
    let fm = FixedMap { corner, ..fm };
    for f in mesh.face_ids() {
        let c = [0, 1, 2].map(|i| fm.corner[3 * f.idx() + i]);
        if orient(c[0], c[1], c[2]) <= 0 {
            return Err(ExtractError::Inconsistent(format!(
                "face {f} is flipped or degenerate in the integer-grid map"
            )));
        }
    }
    Ok(fm)
}

fn rotf(k: u8, z: [f64; 2]) -> [f64; 2] {
    match k & 3 {
        0 => z,
        1 => [-z[1], z[0]],
        2 => [-z[0], -z[1]],
        _ => [z[1], -z[0]],
    }
}
