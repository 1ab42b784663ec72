//! Intrinsic and extrinsic discrete geometry of a triangle mesh.
//!
//! # Conventions
//! - Face `f = [v0, v1, v2]` has halfedges `h_i = v_i -> v_{i+1}` and lengths
//!   `l_i = |h_i|` (the length of edge `h_i.edge()`).
//! - Corner `3f + i` sits at `v_i`; its *opposite* edge is `h_{(i+1)%3}`
//!   (`v_{i+1} -> v_{i+2}`), its adjacent edges are `h_i` and `h_{(i+2)%3}`.
//!
//! # Formulas
//! For one triangle with lengths `a >= b >= c` (sorted), the area is Kahan's
//! numerically stable Heron formula
//! `A = 1/4 sqrt((a + (b + c)) (c - (a - b)) (c + (a - b)) (a + (b - c)))`.
//! The triangle inequality is *violated* when the computed `c - (a - b)` is
//! negative; equality (a degenerate, zero-area triangle) is allowed.
//!
//! For a corner with opposite length `a` and adjacent lengths `b, c`, let
//! `d = b^2 + c^2 - a^2 = 2 b c cos(theta)` and `4A = 2 b c sin(theta)`. Then
//! - `theta = atan2(4A, d)` (accurate for small, right and near-straight angles
//!   of well-shaped triangles; never NaN). In slivers, where `d` cancels, the
//!   angle comes from Kahan's needle-safe formula instead (`kahan_angle`). In a
//!   zero-area triangle the angles are `0` or `pi`, `pi/2` for the
//!   two corners next to a zero-length edge, and `pi/3` when all lengths are 0, so
//!   the three angles always sum to `pi`;
//! - `cot(theta) = d / (4A)` (undefined, hence an error, when `A = 0`).
//!
//! **Cotangent weights**: `w_e = (cot alpha + cot beta) / 2` where `alpha, beta`
//! are the corners opposite `e` in its two faces; a boundary edge has the single
//! term `cot alpha / 2`. These are the weights of the P1 finite-element
//! stiffness matrix: `sum_e w_e (u_i - u_j)^2 = integral |grad u|^2`.
//!
//! **Vertex areas**: barycentric (`A_f / 3` to each corner) or the mixed Voronoi
//! area of Meyer et al. 2003: in a non-obtuse triangle vertex `i` gets its Voronoi
//! part `(l_ij^2 cot theta_k + l_ik^2 cot theta_j) / 8`; in an obtuse triangle the
//! obtuse corner gets `A_f / 2` and the two others `A_f / 4`. Both sum to the
//! total area. Zero-area triangles contribute nothing.
//!
//! **Curvature**: for an interior vertex the angle defect `K_v = 2 pi - sum of its
//! corner angles` (discrete Gaussian curvature); for a boundary vertex the
//! discrete geodesic curvature `k_v = pi - sum of its corner angles`. Discrete
//! Gauss-Bonnet: on every connected component,
//! `sum_v K_v (interior) + sum_v k_v (boundary) = 2 pi chi` with
//! `chi = V - E + F` (it is an identity: each face contributes angle sum `pi`).
//! This holds for *any* edge lengths satisfying the triangle inequality, which
//! is what makes the `*_from_lengths` functions usable on scaled metrics.
//!
//! **Conformal scaling**: a log scale factor `phi` per vertex maps lengths to
//! `l_ij exp((phi_i + phi_j) / 2)` ([`scale_lengths`]). To first order the
//! curvature of the scaled metric is `K + L phi` with the positive semidefinite
//! cotangent Laplacian of [`crate::laplacian`].
//!
//! **Intrinsic mollification** (Sharp & Crane 2020, "A Laplacian for
//! nonmanifold triangle meshes", section 4.5): slivers, caps and zero-area
//! faces make cotangents huge or undefined. With a tolerance
//! `delta = MOLLIFY_DELTA_REL * (mean edge length)`, let
//! `eps = max over corners of max(0, delta - (l_j + l_k - l_i))`, where `l_i`
//! is the edge opposite the corner and `l_j, l_k` the adjacent ones; adding
//! `eps` to *every* edge length makes every triangle satisfy the triangle
//! inequality with margin at least `delta` (each margin grows by exactly `eps`),
//! so every intrinsic triangle has positive area and finite cotangents. The
//! connectivity is unchanged, so a map computed on the mollified metric is a
//! map of the input triangles. `eps = 0` (nothing changes) on a mesh whose
//! triangles all have margin `>= delta`: with the default `MOLLIFY_DELTA_REL`
//! of the shared corpus only bunny_closed (4 hole-fill caps) and
//! capsule_degenerate (200 zero-area faces) are touched.
//! [`Geometry::mollified`] is the geometry every pipeline stage uses.

use std::cell::OnceCell;
use std::f64::consts::PI;

use incflat_mesh::{CornerData, CornerId, EdgeData, EdgeId, FaceData, FaceId, Idx, ManifoldMesh, VertexData, VertexId};

/// Why geometric quantities could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// The position array does not have one entry per vertex.
    #[error("expected {expected} vertex positions, got {got}")]
    PositionCount {
        /// Vertices of the mesh.
        expected: usize,
        /// Positions given.
        got: usize,
    },
    /// A vertex position has a NaN or infinite coordinate.
    #[error("vertex {vertex} has a non-finite position {position:?}")]
    NonFinitePosition {
        /// The vertex.
        vertex: VertexId,
        /// Its position.
        position: [f64; 3],
    },
    /// An array of per-element values does not match the mesh.
    #[error("expected {expected} {what}, got {got}")]
    WrongLength {
        /// What was counted ("edge lengths", "corner angles", ...).
        what: &'static str,
        /// Elements in the mesh.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// An edge length is negative, NaN or infinite.
    #[error("edge {edge} has invalid length {length}")]
    InvalidLength {
        /// The edge.
        edge: EdgeId,
        /// Its length.
        length: f64,
    },
    /// The lengths of a face violate the triangle inequality.
    #[error("face {face} violates the triangle inequality: lengths {lengths:?}")]
    TriangleInequality {
        /// The face.
        face: FaceId,
        /// Its lengths `[l_0, l_1, l_2]` (`l_i = |v_i v_{i+1}|`).
        lengths: [f64; 3],
    },
    /// A face has zero area (or a zero/straight angle), so a cotangent is undefined.
    #[error("face {face} is degenerate (zero area): its cotangents are undefined")]
    DegenerateFace {
        /// The face.
        face: FaceId,
    },
}

/// Geometry of one triangle computed from its three lengths.
#[derive(Clone, Copy, Debug)]
struct Triangle {
    /// `l_i = |v_i v_{i+1}|`.
    l: [f64; 3],
    /// Area (0 for a degenerate triangle).
    area: f64,
    /// Per corner `i`: `d_i = (adjacent)^2 + (adjacent)^2 - (opposite)^2 = 2 b c cos(theta_i)`.
    d: [f64; 3],
}

impl Triangle {
    /// `None` when the triangle inequality is violated (computed `c - (a - b) < 0`).
    #[inline]
    fn new(l: [f64; 3]) -> Option<Self> {
        let mut s = l;
        // Sort descending: a >= b >= c.
        if s[0] < s[1] {
            s.swap(0, 1);
        }
        if s[1] < s[2] {
            s.swap(1, 2);
        }
        if s[0] < s[1] {
            s.swap(0, 1);
        }
        let [a, b, c] = s;
        let f2 = c - (a - b);
        if f2 < 0.0 {
            return None;
        }
        let p = (a + (b + c)) * f2 * (c + (a - b)) * (a + (b - c));
        let area = 0.25 * p.max(0.0).sqrt();
        let sq = [l[0] * l[0], l[1] * l[1], l[2] * l[2]];
        // Corner i: adjacent l_i and l_{i+2}, opposite l_{i+1}.
        let d = [sq[0] + sq[2] - sq[1], sq[1] + sq[0] - sq[2], sq[2] + sq[1] - sq[0]];
        Some(Self { l, area, d })
    }

    /// Like [`Triangle::new`], but a violation (from rounding in extrinsic
    /// lengths) is clamped to a zero-area triangle.
    #[inline]
    fn new_clamped(l: [f64; 3]) -> Self {
        Self::new(l).unwrap_or_else(|| {
            let sq = [l[0] * l[0], l[1] * l[1], l[2] * l[2]];
            let d = [sq[0] + sq[2] - sq[1], sq[1] + sq[0] - sq[2], sq[2] + sq[1] - sq[0]];
            Self { l, area: 0.0, d }
        })
    }

    /// Interior angle at corner `i`: `atan2(4A, d_i)`, Kahan's formula for
    /// slivers (see [`kahan_angle`]), the module docs' conventions for
    /// zero-area triangles.
    #[inline]
    fn angle(&self, i: usize) -> f64 {
        if self.area == 0.0 {
            if self.l[0] == 0.0 && self.l[1] == 0.0 && self.l[2] == 0.0 {
                return PI / 3.0;
            }
            if self.d[i] == 0.0 {
                return PI / 2.0;
            }
            return (4.0 * self.area).atan2(self.d[i]);
        }
        // Well-shaped triangles (every angle above about 0.6 degrees): the
        // atan2 form, accurate there. Slivers: Kahan's formula, which stays
        // accurate where the cosine term cancels.
        let sum_sq = self.l[0] * self.l[0] + self.l[1] * self.l[1] + self.l[2] * self.l[2];
        if 4.0 * self.area >= SLIVER_RATIO * sum_sq {
            (4.0 * self.area).atan2(self.d[i])
        } else {
            kahan_angle(self.l[i], self.l[(i + 2) % 3], self.l[(i + 1) % 3])
        }
    }

    /// `cot` of the angle at corner `i`; `None` for a zero-area triangle.
    #[inline]
    fn cot(&self, i: usize) -> Option<f64> {
        (self.area > 0.0).then(|| self.d[i] / (4.0 * self.area))
    }

    /// Mixed Voronoi area (Meyer et al. 2003) of corner `i`.
    #[inline]
    fn mixed_area(&self, i: usize) -> f64 {
        if self.area <= 0.0 {
            return 0.0;
        }
        if let Some(obtuse) = (0..3).find(|&k| self.d[k] < 0.0) {
            return if obtuse == i { 0.5 * self.area } else { 0.25 * self.area };
        }
        // Voronoi part: (|v_i v_{i+1}|^2 cot theta_{i+2} + |v_{i+2} v_i|^2 cot theta_{i+1}) / 8.
        let j = (i + 1) % 3;
        let k = (i + 2) % 3;
        let li = self.l[i];
        let lk = self.l[k];
        (li * li * self.d[k] + lk * lk * self.d[j]) / (32.0 * self.area)
    }
}

/// A triangle with `4 A < SLIVER_RATIO (l0^2 + l1^2 + l2^2)` is a sliver
/// (4A / sum l^2 is sqrt(3)/3 for an equilateral triangle).
const SLIVER_RATIO: f64 = 1e-2;

/// The angle opposite `c` between sides `x` and `y`, accurate to a few ulps
/// even for needles and caps (W. Kahan, "Miscalculating area and angles of a
/// needle-like triangle", 2014): with `a >= b` the two adjacent sides,
/// `mu = c - (a - b)` if `b >= c`, else `b - (a - c)`, and
/// `C = 2 atan(sqrt(((a - b) + c) mu / ((a + (b + c)) ((a - c) + b))))`.
/// (`atan2(4A, b^2 + c^2 - a^2)` loses about `1e-10` rad at the right angles
/// of a needle with a `1e-6` short side, from the cancellation in the cosine
/// term.) The parentheses matter. Only for lengths satisfying the triangle
/// inequality; a violation is clamped to 0 or pi.
#[inline]
fn kahan_angle(x: f64, y: f64, c: f64) -> f64 {
    let (a, b) = if x >= y { (x, y) } else { (y, x) };
    let mu = if b >= c { c - (a - b) } else { b - (a - c) };
    let num = ((a - b) + c) * mu;
    let den = (a + (b + c)) * ((a - c) + b);
    if num <= 0.0 {
        return 0.0;
    }
    if den <= 0.0 {
        return PI;
    }
    2.0 * (num / den).sqrt().atan()
}

#[inline]
fn face_lengths(mesh: &ManifoldMesh, lengths: &EdgeData<f64>, f: FaceId) -> [f64; 3] {
    let hs = mesh.face_halfedges(f);
    [lengths[hs[0].edge()], lengths[hs[1].edge()], lengths[hs[2].edge()]]
}

fn check_lengths(mesh: &ManifoldMesh, lengths: &EdgeData<f64>) -> Result<(), GeometryError> {
    if lengths.len() != mesh.n_edges() {
        return Err(GeometryError::WrongLength {
            what: "edge lengths",
            expected: mesh.n_edges(),
            got: lengths.len(),
        });
    }
    for (e, &l) in lengths.iter_enumerated() {
        if !(l.is_finite() && l >= 0.0) {
            return Err(GeometryError::InvalidLength { edge: e, length: l });
        }
    }
    Ok(())
}

/// Calls `each(f, triangle)` for every face, failing on the first face that
/// violates the triangle inequality.
fn for_each_triangle(
    mesh: &ManifoldMesh,
    lengths: &EdgeData<f64>,
    mut each: impl FnMut(FaceId, &Triangle) -> Result<(), GeometryError>,
) -> Result<(), GeometryError> {
    check_lengths(mesh, lengths)?;
    for f in mesh.face_ids() {
        let l = face_lengths(mesh, lengths, f);
        let t = Triangle::new(l).ok_or(GeometryError::TriangleInequality { face: f, lengths: l })?;
        each(f, &t)?;
    }
    Ok(())
}

/// Default relative mollification tolerance: `delta = MOLLIFY_DELTA_REL *
/// (mean edge length)`. Sharp & Crane use `1e-4`; that moves the near-180
/// degree caps of real meshes by up to about 2 degrees, enough to change the
/// cone set the greedy flattening picks, while `1e-6` leaves those meshes'
/// results unchanged and still gives zero-area faces a positive area
/// (ARCHITECTURE.md, discrete-geometry).
pub const MOLLIFY_DELTA_REL: f64 = 1e-6;

/// What intrinsic mollification did (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Mollification {
    /// The margin `delta` every triangle inequality holds with afterwards.
    pub delta: f64,
    /// The length `eps` added to every edge (0: the lengths are unchanged).
    pub epsilon: f64,
    /// Faces whose margin was below `delta` before.
    pub faces: usize,
}

/// Intrinsic mollification of edge lengths (see the module docs): returns the
/// lengths with `eps` added to every edge and what was done. `delta_rel <= 0`,
/// a mesh without edges or all-zero lengths leave the lengths unchanged.
pub fn mollify_lengths(mesh: &ManifoldMesh, lengths: &EdgeData<f64>, delta_rel: f64) -> (EdgeData<f64>, Mollification) {
    let n = lengths.len().max(1) as f64;
    let mut mean = CompensatedSum::default();
    lengths.iter().for_each(|&l| mean.add(l));
    let delta = delta_rel.max(0.0) * mean.value() / n;
    let (mut epsilon, mut faces) = (0.0f64, 0usize);
    if delta > 0.0 {
        for f in mesh.face_ids() {
            let l = face_lengths(mesh, lengths, f);
            let short = (0..3)
                .map(|i| delta - (l[(i + 1) % 3] + l[(i + 2) % 3] - l[i]))
                .fold(f64::NEG_INFINITY, f64::max);
            if short > 0.0 {
                faces += 1;
                epsilon = epsilon.max(short);
            }
        }
    }
    let out = if epsilon > 0.0 {
        lengths.iter().map(|&l| l + epsilon).collect()
    } else {
        lengths.clone()
    };
    (out, Mollification { delta, epsilon, faces })
}

/// Euclidean edge lengths `|p_tip - p_tail|` from vertex positions.
///
/// Panics if `positions` does not have one entry per vertex.
pub fn edge_lengths_from_positions(mesh: &ManifoldMesh, positions: &VertexData<[f64; 3]>) -> EdgeData<f64> {
    assert_eq!(positions.len(), mesh.n_vertices(), "one position per vertex");
    mesh.edges()
        .map(|e| {
            let [a, b] = mesh.edge_vertices(e);
            let (p, q) = (positions[a], positions[b]);
            let d = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
        })
        .collect()
}

/// Corner angles (radians, in `[0, pi]`) from edge lengths alone: corner
/// `3f + i` gets `atan2(4 A_f, b^2 + c^2 - a^2)` (see the module docs).
///
/// Errors on invalid lengths or a face violating the triangle inequality;
/// zero-area faces are allowed (angles `0`, `pi/2` or `pi`).
pub fn corner_angles_from_lengths(
    mesh: &ManifoldMesh,
    lengths: &EdgeData<f64>,
) -> Result<CornerData<f64>, GeometryError> {
    let mut angles = Vec::with_capacity(mesh.n_corners());
    for_each_triangle(mesh, lengths, |_, t| {
        angles.extend((0..3).map(|i| t.angle(i)));
        Ok(())
    })?;
    Ok(CornerData::from_vec(angles))
}

/// Face areas from edge lengths (Kahan's stable Heron formula).
///
/// Errors on invalid lengths or a face violating the triangle inequality.
pub fn face_areas_from_lengths(mesh: &ManifoldMesh, lengths: &EdgeData<f64>) -> Result<FaceData<f64>, GeometryError> {
    let mut areas = Vec::with_capacity(mesh.n_faces());
    for_each_triangle(mesh, lengths, |_, t| {
        areas.push(t.area);
        Ok(())
    })?;
    Ok(FaceData::from_vec(areas))
}

/// Mixed Voronoi vertex areas (Meyer et al. 2003) from edge lengths.
///
/// Errors on invalid lengths or a face violating the triangle inequality.
pub fn vertex_areas_mixed_voronoi_from_lengths(
    mesh: &ManifoldMesh,
    lengths: &EdgeData<f64>,
) -> Result<VertexData<f64>, GeometryError> {
    let mut areas = VertexData::from_elem(0.0, mesh.n_vertices());
    for_each_triangle(mesh, lengths, |f, t| {
        let vs = mesh.face_vertices(f);
        for i in 0..3 {
            areas[vs[i]] += t.mixed_area(i);
        }
        Ok(())
    })?;
    Ok(areas)
}

/// Cotangent weights `w_e = (cot alpha + cot beta) / 2` (a single term on boundary
/// edges) from edge lengths, with `cot = (b^2 + c^2 - a^2) / (4A)`.
///
/// Errors on invalid lengths, a triangle-inequality violation, or a zero-area
/// face ([`GeometryError::DegenerateFace`]).
pub fn cotan_weights_from_lengths(
    mesh: &ManifoldMesh,
    lengths: &EdgeData<f64>,
) -> Result<EdgeData<f64>, GeometryError> {
    let mut w = EdgeData::from_elem(0.0, mesh.n_edges());
    for_each_triangle(mesh, lengths, |f, t| {
        let hs = mesh.face_halfedges(f);
        for i in 0..3 {
            let cot = t.cot(i).ok_or(GeometryError::DegenerateFace { face: f })?;
            w[hs[(i + 1) % 3].edge()] += 0.5 * cot;
        }
        Ok(())
    })?;
    Ok(w)
}

/// Cotangent weights `w_e = (cot alpha + cot beta) / 2` (a single term on boundary
/// edges) from corner angles, with `cot = cos / sin`.
///
/// Errors if the array does not match the mesh, or if a corner angle has
/// `sin = 0` (or is not finite): [`GeometryError::DegenerateFace`].
pub fn cotan_weights_from_angles(
    mesh: &ManifoldMesh,
    angles: &CornerData<f64>,
) -> Result<EdgeData<f64>, GeometryError> {
    if angles.len() != mesh.n_corners() {
        return Err(GeometryError::WrongLength {
            what: "corner angles",
            expected: mesh.n_corners(),
            got: angles.len(),
        });
    }
    let mut w = EdgeData::from_elem(0.0, mesh.n_edges());
    for f in mesh.face_ids() {
        let hs = mesh.face_halfedges(f);
        for i in 0..3 {
            let (s, c) = angles[CornerId::new(3 * f.index() + i)].sin_cos();
            let cot = c / s;
            if !cot.is_finite() {
                return Err(GeometryError::DegenerateFace { face: f });
            }
            w[hs[(i + 1) % 3].edge()] += 0.5 * cot;
        }
    }
    Ok(w)
}

/// Discrete curvature per vertex from corner angles: `2 pi - sum(angles)` at
/// interior vertices (angle defect), `pi - sum(angles)` at boundary vertices
/// (geodesic curvature). Per component these sum to `2 pi chi`.
///
/// Panics if `angles` does not have one entry per corner.
pub fn vertex_curvatures_from_angles(mesh: &ManifoldMesh, angles: &CornerData<f64>) -> VertexData<f64> {
    assert_eq!(angles.len(), mesh.n_corners(), "one angle per corner");
    let mut sum = VertexData::from_elem(0.0, mesh.n_vertices());
    for (c, &a) in angles.iter_enumerated() {
        sum[mesh.corner_vertex(c)] += a;
    }
    for v in mesh.vertices() {
        // `(hi - sum) + lo` with `hi + lo = pi or 2 pi` to twice the f64 precision, so the
        // rounding of the constant does not accumulate over many vertices.
        sum[v] = if mesh.is_boundary_vertex(v) {
            (PI - sum[v]) + PI_LO
        } else {
            (2.0 * PI - sum[v]) + 2.0 * PI_LO
        };
    }
    sum
}

/// `pi - PI` (the rounding error of the f64 constant).
const PI_LO: f64 = 1.224_646_799_147_353_2e-16;

/// Neumaier (compensated) summation.
#[derive(Clone, Copy, Default)]
struct CompensatedSum {
    sum: f64,
    c: f64,
}

impl CompensatedSum {
    #[inline]
    fn add(&mut self, x: f64) {
        let t = self.sum + x;
        if self.sum.abs() >= x.abs() {
            self.c += (self.sum - t) + x;
        } else {
            self.c += (x - t) + self.sum;
        }
        self.sum = t;
    }
    fn value(self) -> f64 {
        self.sum + self.c
    }
}

/// Total curvature `sum_v K_v` of each component (indexed by `ComponentId`),
/// with compensated summation.
///
/// Panics if `curvatures` does not have one entry per vertex.
pub fn total_curvature_per_component(mesh: &ManifoldMesh, curvatures: &VertexData<f64>) -> Vec<f64> {
    assert_eq!(curvatures.len(), mesh.n_vertices(), "one curvature per vertex");
    let mut sums = vec![CompensatedSum::default(); mesh.n_components()];
    for (v, &k) in curvatures.iter_enumerated() {
        sums[mesh.vertex_component(v).index()].add(k);
    }
    sums.into_iter().map(CompensatedSum::value).collect()
}

/// Gauss-Bonnet residual of each component: `sum_v K_v - 2 pi chi` (0 up to
/// rounding for curvatures from [`vertex_curvatures_from_angles`]).
pub fn gauss_bonnet_residuals(mesh: &ManifoldMesh, curvatures: &VertexData<f64>) -> Vec<f64> {
    let totals = total_curvature_per_component(mesh, curvatures);
    mesh.component_topology()
        .iter()
        .zip(totals)
        .map(|(t, k)| {
            let chi = t.euler_characteristic as f64;
            (k - 2.0 * PI * chi) - 2.0 * PI_LO * chi
        })
        .collect()
}

/// Conformally scaled lengths `l_ij exp((phi_i + phi_j) / 2)` for a log scale
/// factor `phi` per vertex.
///
/// Panics if the arrays do not match the mesh.
pub fn scale_lengths(mesh: &ManifoldMesh, lengths: &EdgeData<f64>, phi: &VertexData<f64>) -> EdgeData<f64> {
    assert_eq!(lengths.len(), mesh.n_edges(), "one length per edge");
    assert_eq!(phi.len(), mesh.n_vertices(), "one scale factor per vertex");
    lengths
        .iter_enumerated()
        .map(|(e, &l)| {
            let [a, b] = mesh.edge_vertices(e);
            l * (0.5 * (phi[a] + phi[b])).exp()
        })
        .collect()
}

/// Extrinsic geometry of a mesh with 3D vertex positions. Every quantity is
/// computed on first use and cached; getters return references.
///
/// Quantities derived from positions never fail: rounding can make the lengths
/// of a (nearly) degenerate face violate the triangle inequality by an ulp, and
/// such a face is treated as a zero-area face. Only the cotangent weights, which
/// are undefined on zero-area faces, return a `Result`.
pub struct Geometry<'m> {
    mesh: &'m ManifoldMesh,
    positions: &'m VertexData<[f64; 3]>,
    mollification: Mollification,
    edge_lengths: OnceCell<EdgeData<f64>>,
    corner_angles: OnceCell<CornerData<f64>>,
    face_areas: OnceCell<FaceData<f64>>,
    vertex_areas_barycentric: OnceCell<VertexData<f64>>,
    vertex_areas_mixed_voronoi: OnceCell<VertexData<f64>>,
    vertex_curvatures: OnceCell<VertexData<f64>>,
    cotan_weights: OnceCell<Result<EdgeData<f64>, GeometryError>>,
}

impl<'m> Geometry<'m> {
    /// Wraps a mesh and its positions; checks one finite position per vertex.
    pub fn new(mesh: &'m ManifoldMesh, positions: &'m VertexData<[f64; 3]>) -> Result<Self, GeometryError> {
        if positions.len() != mesh.n_vertices() {
            return Err(GeometryError::PositionCount {
                expected: mesh.n_vertices(),
                got: positions.len(),
            });
        }
        if let Some((vertex, &position)) = positions
            .iter_enumerated()
            .find(|(_, p)| p.iter().any(|x| !x.is_finite()))
        {
            return Err(GeometryError::NonFinitePosition { vertex, position });
        }
        Ok(Self {
            mesh,
            positions,
            mollification: Mollification::default(),
            edge_lengths: OnceCell::new(),
            corner_angles: OnceCell::new(),
            face_areas: OnceCell::new(),
            vertex_areas_barycentric: OnceCell::new(),
            vertex_areas_mixed_voronoi: OnceCell::new(),
            vertex_curvatures: OnceCell::new(),
            cotan_weights: OnceCell::new(),
        })
    }

    /// Like [`Geometry::new`], but every intrinsic quantity (lengths, angles,
    /// areas, curvature, cotangent weights) comes from the mollified edge
    /// lengths ([`mollify_lengths`] with [`MOLLIFY_DELTA_REL`]): the geometry of
    /// every pipeline stage. Identical to [`Geometry::new`] when no triangle is
    /// close to degenerate; positive areas and finite cotangents otherwise.
    pub fn mollified(mesh: &'m ManifoldMesh, positions: &'m VertexData<[f64; 3]>) -> Result<Self, GeometryError> {
        let mut g = Self::new(mesh, positions)?;
        let (lengths, m) = mollify_lengths(mesh, &edge_lengths_from_positions(mesh, positions), MOLLIFY_DELTA_REL);
        g.mollification = m;
        let _ = g.edge_lengths.set(lengths);
        Ok(g)
    }

    /// What mollification did (all zero for [`Geometry::new`]).
    pub fn mollification(&self) -> Mollification {
        self.mollification
    }

    /// The mesh.
    pub fn mesh(&self) -> &'m ManifoldMesh {
        self.mesh
    }

    /// The vertex positions.
    pub fn positions(&self) -> &'m VertexData<[f64; 3]> {
        self.positions
    }

    fn triangle(&self, f: FaceId) -> Triangle {
        Triangle::new_clamped(face_lengths(self.mesh, self.edge_lengths(), f))
    }

    /// Edge lengths: Euclidean, plus the mollification's `eps` for
    /// [`Geometry::mollified`].
    pub fn edge_lengths(&self) -> &EdgeData<f64> {
        self.edge_lengths
            .get_or_init(|| edge_lengths_from_positions(self.mesh, self.positions))
    }

    /// Corner angles in `[0, pi]`, from the edge lengths (see the module docs).
    pub fn corner_angles(&self) -> &CornerData<f64> {
        self.corner_angles.get_or_init(|| {
            let mut angles = Vec::with_capacity(self.mesh.n_corners());
            for f in self.mesh.face_ids() {
                let t = self.triangle(f);
                angles.extend((0..3).map(|i| t.angle(i)));
            }
            CornerData::from_vec(angles)
        })
    }

    /// Face areas (Kahan's Heron formula on the edge lengths).
    pub fn face_areas(&self) -> &FaceData<f64> {
        self.face_areas
            .get_or_init(|| self.mesh.face_ids().map(|f| self.triangle(f).area).collect())
    }

    /// Total surface area (all components).
    pub fn total_area(&self) -> f64 {
        let mut s = CompensatedSum::default();
        self.face_areas().iter().for_each(|&a| s.add(a));
        s.value()
    }

    /// Barycentric vertex areas: a third of each incident face's area.
    pub fn vertex_areas_barycentric(&self) -> &VertexData<f64> {
        self.vertex_areas_barycentric.get_or_init(|| {
            let areas = self.face_areas();
            let mut va = VertexData::from_elem(0.0, self.mesh.n_vertices());
            for (f, &a) in areas.iter_enumerated() {
                for v in self.mesh.face_vertices(f) {
                    va[v] += a / 3.0;
                }
            }
            va
        })
    }

    /// Mixed Voronoi vertex areas (Meyer et al. 2003): Voronoi areas in
    /// non-obtuse triangles, `A/2` at an obtuse corner and `A/4` at the others.
    pub fn vertex_areas_mixed_voronoi(&self) -> &VertexData<f64> {
        self.vertex_areas_mixed_voronoi.get_or_init(|| {
            let mut va = VertexData::from_elem(0.0, self.mesh.n_vertices());
            for f in self.mesh.face_ids() {
                let t = self.triangle(f);
                let vs = self.mesh.face_vertices(f);
                for i in 0..3 {
                    va[vs[i]] += t.mixed_area(i);
                }
            }
            va
        })
    }

    /// Angle defect `2 pi - sum(angles)` at interior vertices, geodesic
    /// curvature `pi - sum(angles)` at boundary vertices.
    pub fn vertex_curvatures(&self) -> &VertexData<f64> {
        self.vertex_curvatures
            .get_or_init(|| vertex_curvatures_from_angles(self.mesh, self.corner_angles()))
    }

    /// Cotangent weights `(cot alpha + cot beta) / 2` (one term on boundary edges).
    /// Fails with [`GeometryError::DegenerateFace`] naming the first zero-area face.
    pub fn cotan_weights(&self) -> Result<&EdgeData<f64>, GeometryError> {
        self.cotan_weights
            .get_or_init(|| {
                let mut w = EdgeData::from_elem(0.0, self.mesh.n_edges());
                for f in self.mesh.face_ids() {
                    let t = self.triangle(f);
                    let hs = self.mesh.face_halfedges(f);
                    for i in 0..3 {
                        let cot = t.cot(i).ok_or(GeometryError::DegenerateFace { face: f })?;
                        w[hs[(i + 1) % 3].edge()] += 0.5 * cot;
                    }
                }
                Ok(w)
            })
            .as_ref()
            .map_err(Clone::clone)
    }

    /// Total curvature of each component (indexed by `ComponentId`).
    pub fn total_curvature(&self) -> Vec<f64> {
        total_curvature_per_component(self.mesh, self.vertex_curvatures())
    }

    /// Gauss-Bonnet residual `sum K - 2 pi chi` of each component.
    pub fn gauss_bonnet_residual(&self) -> Vec<f64> {
        gauss_bonnet_residuals(self.mesh, self.vertex_curvatures())
    }
}
