//! Global ARAP on the seamless space (paper section 6.1; Liu et al. 2008).
//!
//! # Per-triangle quantities
//! Face `f = [v0, v1, v2]` is laid out isometrically in its own frame, the
//! first edge along the real axis: `x0 = 0`, `x1 = l0`, `x2` in the upper
//! half plane (counter-clockwise), from the intrinsic edge lengths of
//! `discrete_geometry::Geometry::mollified` (the Euclidean lengths, unless the
//! mesh has near-degenerate triangles; then every length is longer by the
//! mollification's `eps` and every frame has positive area). Every real-linear map of the plane is
//! `z -> alpha z + beta conj(z)`; the Jacobian `J_f` of the map from the frame to
//! the UVs `u0, u1, u2` solves `u_j - u_0 = alpha e_j + beta conj(e_j)` for the
//! two edges `e_j = x_j - x_0`. Then `||J||_F^2 = 2 (|alpha|^2 + |beta|^2)`,
//! `det J = |alpha|^2 - |beta|^2`, the closest rotation is `alpha / |alpha|`, and
//! the distortion is `min_R ||J - R||_F = sqrt(2 ((|alpha| - 1)^2 + |beta|^2))`.
//!
//! # Energy and global step
//! `E(u, R) = sum_f A_f ||J_f - R_f||_F^2` (eq. 9 summed; the paper's eq. 5 has an
//! extra 1/2). With `r_f` the rotation as a unit complex number and `cot_c` the
//! cotangent at the corner opposite edge `(a, b)` of face `f`,
//! `E = sum_f sum_edges 1/2 cot_c |u_a - u_b - r_f (x_a - x_b)|^2`, a Hermitian
//! quadratic in the wedge values. On the seamless space `u = P x` the global step
//! solves `H x = P^H b(R)` with `H = P^H L P`, `L` the cotangent Laplacian of the
//! cut mesh: `H` does not depend on the rotations and is factorized once.
//!
//! # Local step
//! `r_f = alpha_f / |alpha_f|` (the identity when `alpha_f = 0`). Each step of
//! the alternation minimizes `E` over one block, so `E(u, R(u))` never increases
//! (up to round-off). The iteration stops when the relative decrease falls
//! below the tolerance, or when `E <= 1e-20 * area` (an exact isometry up to
//! round-off, where relative changes are noise).
//!
//! # Initializations
//! - *Cross-field* (paper 6.2, eq. 11): `r_f = exp(-i theta_f)`, which maps the
//!   cross direction at angle `theta_f` from the face's first edge to the `u`
//!   axis; one global step gives the start (eq. 12).
//! - *Conformal* (experimental): the same rotations times the triangle shapes
//!   of cone-round's flattened metric, targets `J_f = r_f A_f` with `A_f` the
//!   map from the face to its triangle with lengths `l_ij exp((phi_i + phi_j)/2)`
//!   (*conformal-scale*: `A_f = exp(phi_f)`, same angles). Its fans around the
//!   cones have (nearly) the cone angle instead of the 3D angle sum. Either
//!   start can weight the faces near the cones (`cone_weight`, `cone_rings`;
//!   by default 10 within two rings),
//!   so that the fans, not the far field through the seam translations, place
//!   the cones: without that, the global step wraps some fans of index -1 to
//!   `pi/2` (a folded cone).
//! - *LSCM* (Levy et al. 2002) for comparison: minimizes the conformal energy
//!   `sum_f 2 A_f |beta_f|^2` on the seamless space with, per component, the
//!   translation pin and one more vertex fixed at its 3D distance from the pin
//!   (removing the similarity freedom).

use faer::c64;
use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Col, Side};

use incflat_mesh::{ComponentId, FaceData, FaceId, ManifoldMesh, VertexData, VertexId};

use crate::seamless::{SeamlessSpace, Unknown};
use discrete_geometry::vec3::{dot, sub};

/// How ARAP is started.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Init {
    /// One global step with the cross-field rotations (paper 6.2).
    CrossField,
    /// Seamless LSCM.
    Lscm,
    /// One global step with the cross-field rotations times the triangle
    /// shapes of the flattened conformal metric (see [`conformal_shapes`]):
    /// targets `J_f = r_f A_f` instead of `r_f`.
    Conformal,
    /// One global step with the cross-field rotations scaled by the conformal
    /// factor: targets `J_f = exp(phi_f) r_f` (same angles, scaled size).
    ConformalScale,
}

impl Init {
    /// The name recorded in the artifact.
    pub fn name(self) -> &'static str {
        match self {
            Init::CrossField => "cross-field",
            Init::Lscm => "lscm",
            Init::Conformal => "conformal",
            Init::ConformalScale => "conformal-scale",
        }
    }
}

/// How the ARAP energy is minimized from the start.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Local-global iterations (Liu et al. 2008), the paper's choice.
    LocalGlobal,
    /// Repair the start's inverted triangles, then minimize the ARAP energy plus
    /// the inversion penalty of `untangle` by L-BFGS (preconditioned by the
    /// global matrix): far fewer cone fans fold than with local-global, whose
    /// minimum folds them. The penalty is finite, so a long step can still
    /// carry a triangle through `det J = 0` and change a fan's winding; with
    /// `step_guard` no step does, and the map keeps the start's class.
    FoldAware,
}

/// Options of the local-global iteration.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArapConfig {
    /// Initialization.
    pub init: Init,
    /// Minimization after the start.
    pub method: Method,
    /// Stop when `(E_prev - E) / E` falls below this.
    pub tolerance: f64,
    /// At most this many local-global iterations (also per repair round).
    pub max_iterations: u32,
    /// Rounds of flip repair after convergence (0: none); see `untangle`.
    pub flip_repair_rounds: u32,
    /// Weight `mu` of the inversion penalty in the first repair round (times 10
    /// per further round).
    pub flip_penalty: f64,
    /// Starts other than [`Init::Lscm`]: local-global iterations towards the
    /// start's targets (`r_f A_f`, rotations refitted) after its global step.
    pub conformal_iterations: u32,
    /// Starts other than [`Init::Lscm`]: weight of the faces within
    /// `cone_rings` rings of a cone in the start's global step (1: unweighted).
    pub cone_weight: f64,
    /// Rings around each cone weighted by `cone_weight`.
    pub cone_rings: u32,
    /// [`Method::FoldAware`]: limit every L-BFGS step so that no triangle with
    /// `det J > 0` degenerates (then the map keeps its winding class).
    pub step_guard: bool,
}

impl Default for ArapConfig {
    fn default() -> Self {
        ArapConfig {
            init: Init::CrossField,
            method: Method::FoldAware,
            tolerance: 1e-5,
            max_iterations: 300,
            flip_repair_rounds: 4,
            flip_penalty: 300.0,
            conformal_iterations: 0,
            cone_weight: 10.0,
            cone_rings: 2,
            step_guard: true,
        }
    }
}

/// Why ARAP failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArapError {
    /// A triangle has (numerically) zero area.
    #[error("{face} has zero area; ARAP needs non-degenerate triangles")]
    Degenerate {
        /// The face.
        face: FaceId,
    },
    /// The positions do not fit the mesh (count, non-finite coordinate).
    #[error("{0}")]
    Geometry(#[from] discrete_geometry::GeometryError),
    /// The configuration is invalid.
    #[error("invalid ARAP configuration: {0}")]
    Config(String),
    /// The factorization failed.
    #[error("the ARAP system (all components) could not be factorized: {0}")]
    Factorization(String),
    /// A non-finite value appeared.
    #[error("the ARAP iteration produced a non-finite value at iteration {iteration} (component {component})")]
    NonFinite {
        /// Iteration (0: initialization).
        iteration: u32,
        /// Component of the first face with a non-finite UV.
        component: usize,
    },
}

/// One triangle in its own frame.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    /// Corner positions `x0 = 0, x1 (real), x2`.
    pub x: [c64; 3],
    /// Area.
    pub area: f64,
    /// `1/2 cot` of the corner opposite edge `(i+1, i+2)`, for corner `i`.
    pub half_cot: [f64; 3],
}

/// The frames of all faces, from the mollified intrinsic metric: with the
/// lengths `l_i = |v_i v_{i+1}|` and area `A` (Heron), `x1 = l0` and
/// `x2 = ((l0^2 + l2^2 - l1^2) / (2 l0), 2 A / l0)`.
pub fn frames(mesh: &ManifoldMesh, positions: &VertexData<[f64; 3]>) -> Result<FaceData<Frame>, ArapError> {
    let geom = discrete_geometry::Geometry::mollified(mesh, positions)?;
    let (lengths, areas) = (geom.edge_lengths(), geom.face_areas());
    mesh.face_ids()
        .map(|f| {
            let hs = mesh.face_halfedges(f);
            let [l0, l1, l2] = hs.map(|h| lengths[h.edge()]);
            let twice_area = 2.0 * areas[f];
            let ok = l0 > 0.0 && twice_area > 1e-300 && twice_area.is_finite();
            if !ok {
                return Err(ArapError::Degenerate { face: f });
            }
            let x = [
                c64::new(0.0, 0.0),
                c64::new(l0, 0.0),
                c64::new((l0 * l0 + l2 * l2 - l1 * l1) / (2.0 * l0), twice_area / l0),
            ];
            let mut half_cot = [0.0; 3];
            for i in 0..3 {
                let (p, q) = (x[(i + 1) % 3] - x[i], x[(i + 2) % 3] - x[i]);
                half_cot[i] = 0.5 * (p.re * q.re + p.im * q.im) / twice_area;
            }
            Ok(Frame {
                x,
                area: 0.5 * twice_area,
                half_cot,
            })
        })
        .collect()
}

/// Per face, the map `A_f` (as `(p, q)`: `z -> p z + q conj(z)`) from the
/// face's frame to the triangle of the conformal metric with lengths
/// `l_ij exp((phi_i + phi_j) / 2)`, laid out the same way (first edge along the
/// real axis, third corner in the upper half plane). Where those lengths do
/// not make a triangle with some margin, or with `scale_only`, `A_f` is the
/// scaling by `exp` of the face's mean `phi`.
pub fn conformal_shapes(
    mesh: &ManifoldMesh,
    frames: &FaceData<Frame>,
    phi: &VertexData<f64>,
    scale_only: bool,
) -> Vec<(c64, c64)> {
    mesh.face_ids()
        .map(|f| {
            let fr = &frames[f];
            let v = mesh.face_vertices(f);
            let ph = [phi[v[0]], phi[v[1]], phi[v[2]]];
            let scaled = c64::new(((ph[0] + ph[1] + ph[2]) / 3.0).exp(), 0.0);
            let zero = c64::new(0.0, 0.0);
            if scaled.re.is_nan() || !scaled.re.is_finite() {
                return (c64::new(1.0, 0.0), zero);
            }
            if scale_only {
                return (scaled, zero);
            }
            // Lengths of the edges (0,1), (1,2), (2,0), 3D and scaled.
            let l3 = [
                (fr.x[1] - fr.x[0]).norm(),
                (fr.x[2] - fr.x[1]).norm(),
                (fr.x[0] - fr.x[2]).norm(),
            ];
            let l: [f64; 3] = std::array::from_fn(|e| l3[e] * (0.5 * (ph[e] + ph[(e + 1) % 3])).exp());
            // Triangle-inequality slack relative to the perimeter, scaled vs 3D.
            let slack = |l: &[f64; 3]| {
                let per = l[0] + l[1] + l[2];
                (0..3).map(|e| (per - 2.0 * l[e]) / per).fold(f64::INFINITY, f64::min)
            };
            let (sl, need) = (slack(&l), (0.5 * slack(&l3)).min(1e-3));
            if sl.is_nan() || sl < need {
                return (scaled, zero);
            }
            let xc = (l[0] * l[0] + l[2] * l[2] - l[1] * l[1]) / (2.0 * l[0]);
            let h2 = l[2] * l[2] - xc * xc;
            if h2.is_nan() || h2 <= 0.0 {
                return (scaled, zero);
            }
            let y = [zero, c64::new(l[0], 0.0), c64::new(xc, h2.sqrt())];
            let (p, q) = jacobian(fr, y);
            if p.norm_sqr() - q.norm_sqr() > 0.0 {
                (p, q)
            } else {
                (scaled, zero)
            }
        })
        .collect()
}

/// The frames with the faces within `rings` rings of a cone weighted by `w`
/// (area and cotangent weights scaled), for a global step that holds the cone
/// fans to their targets: the fan's shape, not the far field through the
/// seam translations, then places the cone (which those translations fix).
fn cone_weighted_frames(
    mesh: &ManifoldMesh,
    frames: &FaceData<Frame>,
    cones: &[(VertexId, i32)],
    w: f64,
    rings: u32,
) -> FaceData<Frame> {
    let mut near = vec![false; mesh.n_vertices()];
    for &(v, _) in cones {
        near[v.index()] = true;
    }
    let mut faces = vec![false; mesh.n_faces()];
    for _ in 0..rings {
        for f in mesh.face_ids() {
            if mesh.face_vertices(f).iter().any(|v| near[v.index()]) {
                faces[f.index()] = true;
            }
        }
        for f in mesh.face_ids() {
            if faces[f.index()] {
                for v in mesh.face_vertices(f) {
                    near[v.index()] = true;
                }
            }
        }
    }
    let mut out = frames.clone();
    for f in mesh.face_ids() {
        if faces[f.index()] {
            let fr = &mut out[f];
            fr.area *= w;
            for h in &mut fr.half_cot {
                *h *= w;
            }
        }
    }
    out
}

/// `(alpha, beta)` of the map from the frame to the UVs `u`.
pub fn jacobian(frame: &Frame, u: [c64; 3]) -> (c64, c64) {
    let (e1, e2) = (frame.x[1] - frame.x[0], frame.x[2] - frame.x[0]);
    let (d1, d2) = (u[1] - u[0], u[2] - u[0]);
    let det = e1 * e2.conj() - e1.conj() * e2;
    let alpha = (d1 * e2.conj() - d2 * e1.conj()) / det;
    let beta = (e1 * d2 - e2 * d1) / det;
    (alpha, beta)
}

/// `min_R ||J - R||_F` from `(alpha, beta)`.
pub fn distortion(alpha: c64, beta: c64) -> f64 {
    (2.0 * ((alpha.norm_sqr().sqrt() - 1.0).powi(2) + beta.norm_sqr())).sqrt()
}

/// Closest rotation (unit complex number).
fn closest_rotation(alpha: c64) -> c64 {
    // sqrt rather than hypot: O(1) values, and this runs per face per iteration.
    let n = alpha.norm_sqr().sqrt();
    if n > 0.0 && n.is_finite() {
        alpha / n
    } else {
        c64::new(1.0, 0.0)
    }
}

/// One round of flip repair (see the `untangle` module).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RepairRound {
    /// Flipped faces before the round.
    pub flipped_before: usize,
    /// Iterations of the round.
    pub iterations: u32,
    /// Flipped faces after it.
    pub flipped_after: usize,
    /// ARAP energy after it.
    pub energy_after: f64,
    /// Cones whose angle is off by a multiple of `2 pi` after it.
    pub folded_cones_after: usize,
}

/// The result of [`solve`].
#[derive(Clone, Debug)]
pub struct ArapResult {
    /// UV per wedge.
    pub uv: Vec<c64>,
    /// Energy after the initialization and after each iteration.
    pub energy_history: Vec<f64>,
    /// Iterations run.
    pub iterations: u32,
    /// Whether the tolerance was reached.
    pub converged: bool,
    /// Flip repair rounds after the main iteration.
    pub repair: Vec<RepairRound>,
}

fn face_uv(mesh: &ManifoldMesh, space: &SeamlessSpace, uv: &[c64], f: FaceId) -> [c64; 3] {
    let cw = space.cut().corner_wedge();
    let base = 3 * f.index();
    let _ = mesh;
    [
        uv[cw.as_slice()[base] as usize],
        uv[cw.as_slice()[base + 1] as usize],
        uv[cw.as_slice()[base + 2] as usize],
    ]
}

/// `sum_f A_f min_R ||J_f - R||^2` and the best rotations.
pub fn energy_and_rotations(
    mesh: &ManifoldMesh,
    space: &SeamlessSpace,
    frames: &FaceData<Frame>,
    uv: &[c64],
) -> (f64, Vec<c64>) {
    let mut e = 0.0;
    let rot = mesh
        .face_ids()
        .map(|f| {
            let (a, b) = jacobian(&frames[f], face_uv(mesh, space, uv, f));
            e += frames[f].area * distortion(a, b).powi(2);
            closest_rotation(a)
        })
        .collect();
    (e, rot)
}

/// A Hermitian system factorized once.
struct System {
    llt: Llt<usize, c64>,
    /// The ordering and symbolic analysis (reference-counted, shared with `llt`).
    symbolic: SymbolicLlt<usize>,
    n: usize,
}

impl System {
    fn new(n: usize, trip: &[Triplet<usize, usize, c64>]) -> Result<Self, ArapError> {
        Self::with_symbolic(n, trip, None)
    }

    /// Factorizes the triplets' matrix, reusing `symbolic` (the ordering and
    /// symbolic analysis of another system with the same triplet positions)
    /// when given.
    fn with_symbolic(
        n: usize,
        trip: &[Triplet<usize, usize, c64>],
        symbolic: Option<&SymbolicLlt<usize>>,
    ) -> Result<Self, ArapError> {
        let fail = |e: String| ArapError::Factorization(e);
        let a = csc_from_triplets(n, trip)?;
        let symbolic = match symbolic {
            Some(s) => s.clone(),
            None => SymbolicLlt::try_new(a.symbolic(), Side::Lower).map_err(|e| fail(format!("{e:?}")))?,
        };
        let llt = Llt::try_new_with_symbolic(symbolic.clone(), a.as_ref(), Side::Lower)
            .map_err(|e| fail(format!("{e:?}")))?;
        Ok(System { llt, symbolic, n })
    }

    fn symbolic(&self) -> &SymbolicLlt<usize> {
        &self.symbolic
    }

    fn solve(&self, rhs: &[c64]) -> Vec<c64> {
        let mut x = Col::<c64>::from_fn(self.n, |i| rhs[i]);
        self.llt.solve_in_place_with_conj(faer::Conj::No, x.as_mat_mut());
        (0..self.n).map(|i| x[i]).collect()
    }
}

/// The `n x n` matrix of the triplets, duplicates summed in input order.
///
/// A counting sort by column (stable), then a stable sort by row within
/// each column: the sum order depends only on the triplets' order, and
/// this is several times faster than faer's general `try_new_from_triplets`
/// on the million triplets of a 100K-face mesh (most columns hold a few dozen).
fn csc_from_triplets(n: usize, trip: &[Triplet<usize, usize, c64>]) -> Result<SparseColMat<usize, c64>, ArapError> {
    let mut col_ptr = vec![0usize; n + 1];
    for t in trip {
        if t.row >= n || t.col >= n {
            return Err(ArapError::Factorization(format!(
                "entry ({}, {}) outside the {n} x {n} matrix",
                t.row, t.col
            )));
        }
        col_ptr[t.col + 1] += 1;
    }
    for j in 0..n {
        col_ptr[j + 1] += col_ptr[j];
    }
    let mut next = col_ptr.clone();
    let mut order = vec![0u32; trip.len()];
    for (k, t) in trip.iter().enumerate() {
        order[next[t.col]] = k as u32;
        next[t.col] += 1;
    }
    let mut out_ptr = Vec::with_capacity(n + 1);
    let mut rows = Vec::with_capacity(trip.len() / 2);
    let mut vals = Vec::with_capacity(trip.len() / 2);
    out_ptr.push(0usize);
    for j in 0..n {
        let seg = &mut order[col_ptr[j]..col_ptr[j + 1]];
        // Stable sort by row: insertion sort for the short columns of vertex
        // unknowns, merge sort for the long ones of translation unknowns.
        if seg.len() > 32 {
            seg.sort_by_key(|&k| trip[k as usize].row);
        } else {
            for a in 1..seg.len() {
                let k = seg[a];
                let r = trip[k as usize].row;
                let mut b = a;
                while b > 0 && trip[seg[b - 1] as usize].row > r {
                    seg[b] = seg[b - 1];
                    b -= 1;
                }
                seg[b] = k;
            }
        }
        let start = rows.len();
        for &k in seg.iter() {
            let t = &trip[k as usize];
            if rows.len() > start && rows[rows.len() - 1] == t.row {
                let last = vals.len() - 1;
                vals[last] += t.val;
            } else {
                rows.push(t.row);
                vals.push(t.val);
            }
        }
        out_ptr.push(rows.len());
    }
    let sym = faer::sparse::SymbolicSparseColMat::new_checked(n, n, out_ptr, None, rows);
    Ok(SparseColMat::new(sym, vals))
}

/// Adds `w conj(q) q^T` (upper and lower) to the triplets, for `q` the reduced
/// row of `sum_c g_c u_{w_c}`.
fn push_outer(trip: &mut Vec<Triplet<usize, usize, c64>>, q: &[(u32, c64)], w: f64) {
    for &(j, cj) in q {
        for &(k, ck) in q {
            trip.push(Triplet::new(j as usize, k as usize, cj.conj() * ck * w));
        }
    }
}

/// Merges reduced rows: `sum_c g_c P_{w_c}`.
fn combine(space: &SeamlessSpace, terms: &[(usize, c64)], out: &mut Vec<(u32, c64)>) {
    out.clear();
    for &(w, g) in terms {
        for &(j, c) in space.row(w) {
            out.push((j, g * c));
        }
    }
    out.sort_by_key(|p| p.0);
    let mut merged: Vec<(u32, c64)> = Vec::with_capacity(out.len());
    for &(j, c) in out.iter() {
        match merged.last_mut() {
            Some((k, d)) if *k == j => *d += c,
            _ => merged.push((j, c)),
        }
    }
    *out = merged;
}

/// The right-hand side `P^H b(R)` of the global step: targets `J_f = r_f`, or
/// with `shape` (per face `(p, q)`, the map `z -> p z + q conj(z)`) the
/// targets `J_f = r_f A_f`.
fn global_rhs(
    mesh: &ManifoldMesh,
    space: &SeamlessSpace,
    frames: &FaceData<Frame>,
    rot: &[c64],
    shape: Option<&[(c64, c64)]>,
) -> Vec<c64> {
    let cw = space.cut().corner_wedge().as_slice();
    let mut b = vec![c64::new(0.0, 0.0); space.n_wedges()];
    for f in mesh.face_ids() {
        let fr = &frames[f];
        let r = rot[f.index()];
        let (p, q) = shape.map_or((c64::new(1.0, 0.0), c64::new(0.0, 0.0)), |s| s[f.index()]);
        for c in 0..3 {
            let (i, j) = ((c + 1) % 3, (c + 2) % 3);
            let d = fr.x[i] - fr.x[j];
            let beta = r * (p * d + q * d.conj()) * fr.half_cot[c];
            b[cw[3 * f.index() + i] as usize] += beta;
            b[cw[3 * f.index() + j] as usize] -= beta;
        }
    }
    space.project(&b)
}

/// `H = P^H L P`, the global step's matrix, factorized (with the symbolic
/// analysis of `like`, a global system of the same mesh and space, if given:
/// the pattern depends only on those).
fn global_system(
    mesh: &ManifoldMesh,
    space: &SeamlessSpace,
    frames: &FaceData<Frame>,
    like: Option<&System>,
) -> Result<System, ArapError> {
    let cw = space.cut().corner_wedge().as_slice();
    let mut trip = Vec::with_capacity(12 * mesh.n_faces());
    let mut q = Vec::new();
    for f in mesh.face_ids() {
        let fr = &frames[f];
        for c in 0..3 {
            let (i, j) = ((c + 1) % 3, (c + 2) % 3);
            let terms = [
                (cw[3 * f.index() + i] as usize, c64::new(1.0, 0.0)),
                (cw[3 * f.index() + j] as usize, c64::new(-1.0, 0.0)),
            ];
            combine(space, &terms, &mut q);
            push_outer(&mut trip, &q, fr.half_cot[c]);
        }
    }
    System::with_symbolic(space.n_unknowns(), &trip, like.map(System::symbolic)).map_err(|e| match e {
        // The matrix is block diagonal by component: name the failing block.
        ArapError::Factorization(msg) => match failing_component(&trip, &unknown_components(mesh, space)) {
            Some(c) => ArapError::Factorization(format!("component {c}: {msg}")),
            None => ArapError::Factorization(msg),
        },
        other => other,
    })
}

/// The component of every unknown (that of the faces whose wedges use it).
fn unknown_components(mesh: &ManifoldMesh, space: &SeamlessSpace) -> Vec<usize> {
    let cw = space.cut().corner_wedge().as_slice();
    let mut comp = vec![0; space.n_unknowns()];
    for f in mesh.face_ids() {
        for i in 0..3 {
            for &(j, _) in space.row(cw[3 * f.index() + i] as usize) {
                comp[j as usize] = mesh.face_component(f).index();
            }
        }
    }
    comp
}

/// For a failed factorization of a block-diagonal matrix (`comp[i]`: the
/// block of unknown `i`): the first block that does not factorize on its own
/// (`None` if every block does). Only on the error path.
fn failing_component(trip: &[Triplet<usize, usize, c64>], comp: &[usize]) -> Option<usize> {
    let n_comp = comp.iter().max().map_or(0, |&c| c + 1);
    let mut local = vec![0usize; comp.len()];
    let mut size = vec![0usize; n_comp];
    for (i, &c) in comp.iter().enumerate() {
        local[i] = size[c];
        size[c] += 1;
    }
    (0..n_comp).find(|&c| {
        let block: Vec<_> = trip
            .iter()
            .filter(|t| comp[t.row] == c && comp[t.col] == c)
            .map(|t| Triplet::new(local[t.row], local[t.col], t.val))
            .collect();
        System::new(size[c], &block).is_err()
    })
}

/// Fails with [`ArapError::NonFinite`] naming the component of the first face
/// with a non-finite UV.
fn check_finite(mesh: &ManifoldMesh, space: &SeamlessSpace, uv: &[c64], iteration: u32) -> Result<(), ArapError> {
    if uv.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
        return Ok(());
    }
    let cw = space.cut().corner_wedge().as_slice();
    let component = mesh
        .face_ids()
        .find(|f| {
            (0..3).any(|i| {
                let z = uv[cw[3 * f.index() + i] as usize];
                !(z.re.is_finite() && z.im.is_finite())
            })
        })
        .map_or(0, |f| mesh.face_component(f).index());
    Err(ArapError::NonFinite { iteration, component })
}

/// Faces with `det J <= 0`.
fn flipped_faces(mesh: &ManifoldMesh, space: &SeamlessSpace, frames: &FaceData<Frame>, uv: &[c64]) -> Vec<FaceId> {
    mesh.face_ids()
        .filter(|&f| {
            let (a, b) = jacobian(&frames[f], face_uv(mesh, space, uv, f));
            let det = a.norm_sqr() - b.norm_sqr();
            det.is_nan() || det <= 0.0
        })
        .collect()
}

/// The current map: the reduced unknowns and the UVs `u = P x` they give.
struct State {
    x: Vec<c64>,
    uv: Vec<c64>,
}

impl State {
    fn new(space: &SeamlessSpace, x: Vec<c64>) -> Self {
        let uv = space.expand(&x);
        State { x, uv }
    }
}

/// Local-global iterations until the relative energy decrease falls below the
/// tolerance; pushes the energy after every iteration. Returns (iterations,
/// converged).
fn iterate(
    ctx: &Ctx<'_>,
    system: &System,
    st: &mut State,
    history: &mut Vec<f64>,
    max_iterations: u32,
    first_iteration: u32,
) -> Result<(u32, bool), ArapError> {
    let (mut energy, mut rot) = energy_and_rotations(ctx.mesh, ctx.space, ctx.frames, &st.uv);
    let mut iterations = 0;
    while iterations < max_iterations {
        iterations += 1;
        *st = State::new(
            ctx.space,
            system.solve(&global_rhs(ctx.mesh, ctx.space, ctx.frames, &rot, None)),
        );
        check_finite(ctx.mesh, ctx.space, &st.uv, first_iteration + iterations)?;
        let (e, r) = energy_and_rotations(ctx.mesh, ctx.space, ctx.frames, &st.uv);
        let change = (energy - e) / e.max(f64::MIN_POSITIVE);
        energy = e;
        rot = r;
        history.push(e);
        // Relative decrease below the tolerance, or an energy at round-off level
        // (mean squared distortion 1e-20: the map is exactly isometric).
        if change.abs() < ctx.cfg.tolerance || e <= 1e-20 * ctx.total_area {
            return Ok((iterations, true));
        }
    }
    Ok((iterations, false))
}

/// Penalty rounds (see the `untangle` module): while triangles are inverted, at
/// most `flip_repair_rounds` times, L-BFGS on the ARAP energy plus `mu` times the
/// inversion penalty until nothing is inverted, `mu` starting at `flip_penalty`
/// and growing tenfold per round. Pushes the ARAP energy after each round;
/// returns the rounds and the `mu` a further round would use.
fn unflip_rounds(
    ctx: &Ctx<'_>,
    system: &System,
    st: &mut State,
    history: &mut Vec<f64>,
    iterations: &mut u32,
) -> Result<(Vec<RepairRound>, f64), ArapError> {
    let (mesh, space, frames, cfg) = (ctx.mesh, ctx.space, ctx.frames, ctx.cfg);
    let precondition = |g: &[c64]| -> Vec<c64> { system.solve(g).into_iter().map(|v| v * 0.5).collect() };
    let unfolded = |x: &[c64]| flipped_faces(mesh, space, frames, &space.expand(x)).is_empty();
    let mut rounds = Vec::new();
    let mut flipped = flipped_faces(mesh, space, frames, &st.uv);
    let mut mu = cfg.flip_penalty;
    for _ in 0..cfg.flip_repair_rounds {
        if flipped.is_empty() {
            break;
        }
        let mut x = st.x.clone();
        let m = crate::untangle::lbfgs(
            mesh,
            space,
            frames,
            &mut x,
            mu,
            cfg.max_iterations,
            1e-9,
            &precondition,
            &unfolded,
            None,
            false,
        );
        *st = State::new(space, x);
        *iterations += m.iterations;
        check_finite(mesh, space, &st.uv, *iterations)?;
        let now = flipped_faces(mesh, space, frames, &st.uv);
        let e = energy_and_rotations(mesh, space, frames, &st.uv).0;
        history.push(e);
        rounds.push(RepairRound {
            flipped_before: flipped.len(),
            iterations: m.iterations,
            flipped_after: now.len(),
            energy_after: e,
            folded_cones_after: crate::metrics::cone_angle_errors(mesh, space, ctx.cones, &st.uv)
                .iter()
                .filter(|&&e| e > 1e-6)
                .count(),
        });
        flipped = now;
        mu *= 10.0;
    }
    Ok((rounds, mu))
}

/// [`Method::FoldAware`]: penalty rounds on the start's inverted triangles (as
/// in the flip repair), then L-BFGS on the ARAP energy plus the inversion
/// penalty until its relative decrease per iteration falls below a tenth of the
/// tolerance (L-BFGS steps are smaller than local-global ones). Pushes the ARAP
/// energy after every L-BFGS step.
fn fold_aware(
    ctx: &Ctx<'_>,
    system: &System,
    st: &mut State,
    history: &mut Vec<f64>,
) -> Result<(u32, bool), ArapError> {
    let (mesh, space, frames, cfg) = (ctx.mesh, ctx.space, ctx.frames, ctx.cfg);
    let mut iterations = 0;
    let (_, mu) = unflip_rounds(ctx, system, st, history, &mut iterations)?;
    // An exact isometry (energy at round-off level) has nothing to minimize.
    if energy_and_rotations(mesh, space, frames, &st.uv).0 <= 1e-20 * ctx.total_area {
        return Ok((iterations, true));
    }
    let precondition = |g: &[c64]| -> Vec<c64> { system.solve(g).into_iter().map(|v| v * 0.5).collect() };
    let never = |_: &[c64]| false;
    let mut x = st.x.clone();
    let m = crate::untangle::lbfgs(
        mesh,
        space,
        frames,
        &mut x,
        mu,
        cfg.max_iterations,
        0.1 * cfg.tolerance,
        &precondition,
        &never,
        Some(history),
        cfg.step_guard,
    );
    iterations += m.iterations;
    *st = State::new(space, x);
    check_finite(mesh, space, &st.uv, iterations)?;
    Ok((iterations, m.iterations < cfg.max_iterations))
}

struct Ctx<'a> {
    mesh: &'a ManifoldMesh,
    space: &'a SeamlessSpace,
    frames: &'a FaceData<Frame>,
    cones: &'a [(VertexId, i32)],
    cfg: &'a ArapConfig,
    total_area: f64,
}

/// Runs the initialization, the local-global iteration and the flip repair.
///
/// `theta` is the cross-field (one angle per face) used by [`Init::CrossField`];
/// `cones` (with their indices) keep their angles during the flip repair;
/// `phi` (the cones' log conformal scale factor per vertex) is needed by
/// [`Init::Conformal`] and [`Init::ConformalScale`].
pub fn solve(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    space: &SeamlessSpace,
    theta: &FaceData<f64>,
    cones: &[(VertexId, i32)],
    phi: Option<&VertexData<f64>>,
    cfg: &ArapConfig,
) -> Result<ArapResult, ArapError> {
    if cfg.tolerance.is_nan() || cfg.tolerance < 0.0 {
        return Err(ArapError::Config(format!("tolerance {} must be >= 0", cfg.tolerance)));
    }
    if !(cfg.cone_weight.is_finite() && cfg.cone_weight > 0.0) {
        return Err(ArapError::Config(format!(
            "cone_weight {} must be > 0",
            cfg.cone_weight
        )));
    }
    if !(cfg.flip_penalty.is_finite() && cfg.flip_penalty > 0.0) {
        return Err(ArapError::Config(format!(
            "flip_penalty {} must be > 0",
            cfg.flip_penalty
        )));
    }
    if theta.len() != mesh.n_faces() {
        return Err(ArapError::Config(format!(
            "{} cross-field angles for {} faces",
            theta.len(),
            mesh.n_faces()
        )));
    }
    let frames = frames(mesh, positions)?;
    let ctx = Ctx {
        mesh,
        space,
        frames: &frames,
        cones,
        cfg,
        total_area: frames.iter().map(|f| f.area).sum(),
    };
    let system = global_system(mesh, space, &frames, None)?;
    let mut st = match cfg.init {
        Init::Lscm => State::new(space, lscm(mesh, positions, space, &frames)?),
        Init::CrossField | Init::Conformal | Init::ConformalScale => {
            let shape = match cfg.init {
                Init::Conformal | Init::ConformalScale => {
                    let phi = phi.ok_or_else(|| {
                        ArapError::Config(format!("init = \"{}\" needs the cones' phi", cfg.init.name()))
                    })?;
                    if phi.len() != mesh.n_vertices() {
                        return Err(ArapError::Config(format!(
                            "{} phi values for {} vertices",
                            phi.len(),
                            mesh.n_vertices()
                        )));
                    }
                    Some(conformal_shapes(mesh, &frames, phi, cfg.init == Init::ConformalScale))
                }
                _ => None,
            };
            let shape = shape.as_deref();
            let mut rot: Vec<c64> = theta.iter().map(|&t| c64::new(t.cos(), -t.sin())).collect();
            // The cone fans weighted by `cone_weight` (a system of its own, for
            // the start only).
            let (weighted, wsys);
            let (sys, fr) = if cfg.cone_weight == 1.0 {
                (&system, &frames)
            } else {
                weighted = cone_weighted_frames(mesh, &frames, cones, cfg.cone_weight, cfg.cone_rings);
                wsys = global_system(mesh, space, &weighted, Some(&system))?;
                (&wsys, &weighted)
            };
            let mut st = State::new(space, sys.solve(&global_rhs(mesh, space, fr, &rot, shape)));
            // Local-global iterations towards the target shapes (rotations
            // r_f = polar(J_f A_f^T)).
            for it in 0..cfg.conformal_iterations {
                check_finite(mesh, space, &st.uv, it)?;
                for f in mesh.face_ids() {
                    let (a, b) = jacobian(&frames[f], face_uv(mesh, space, &st.uv, f));
                    let (p, q) = shape.map_or((c64::new(1.0, 0.0), c64::new(0.0, 0.0)), |s| s[f.index()]);
                    rot[f.index()] = closest_rotation(a * p.conj() + b * q.conj());
                }
                st = State::new(space, sys.solve(&global_rhs(mesh, space, fr, &rot, shape)));
            }
            st
        }
    };
    check_finite(mesh, space, &st.uv, 0)?;
    let mut history = vec![energy_and_rotations(mesh, space, &frames, &st.uv).0];
    let (mut iterations, converged) = match cfg.method {
        Method::LocalGlobal => iterate(&ctx, &system, &mut st, &mut history, cfg.max_iterations, 0)?,
        Method::FoldAware => fold_aware(&ctx, &system, &mut st, &mut history)?,
    };
    // Flip repair (see the `untangle` module): penalty rounds until no triangle
    // is inverted. (Local-global iterations afterwards, with the step cut short
    // of any inversion, pull the repaired triangles back towards zero area:
    // the ARAP minimum is folded. So the repaired map is the result.)
    let (repair, _) = unflip_rounds(&ctx, &system, &mut st, &mut history, &mut iterations)?;
    let uv = st.uv;
    Ok(ArapResult {
        uv,
        energy_history: history,
        iterations,
        converged,
        repair,
    })
}

/// The first entry of an energy history within `frac` (relative) of its last
/// entry: the iterations needed to get that close to the final energy.
pub fn iterations_within(history: &[f64], frac: f64) -> usize {
    let last = history.last().copied().unwrap_or(0.0);
    history
        .iter()
        .position(|&e| e <= last * (1.0 + frac))
        .unwrap_or(history.len().saturating_sub(1))
}

/// Seamless LSCM (see the module docs).
fn lscm(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    space: &SeamlessSpace,
    frames: &FaceData<Frame>,
) -> Result<Vec<c64>, ArapError> {
    let n = space.n_unknowns();
    // Per component, fix the vertex unknown farthest from the pin at that distance.
    let mut value: Vec<Option<c64>> = vec![None; n];
    let pin_pos: Vec<Option<[f64; 3]>> = space
        .pins()
        .iter()
        .map(|p| match p {
            Unknown::Vertex(v) => Some(positions[*v]),
            Unknown::Translation(_) => None,
        })
        .collect();
    let mut best: Vec<Option<(f64, usize)>> = vec![None; mesh.n_components()];
    for (j, u) in space.unknowns().iter().enumerate() {
        if let Unknown::Vertex(v) = *u {
            let comp = mesh.vertex_component(v).index();
            let d = pin_pos
                .get(comp)
                .copied()
                .flatten()
                .map(|p| dot(sub(positions[v], p), sub(positions[v], p)).sqrt())
                .unwrap_or(1.0);
            if best[comp].is_none_or(|(bd, _)| d > bd) {
                best[comp] = Some((d, j));
            }
        }
    }
    for (d, j) in best.into_iter().flatten() {
        value[j] = Some(c64::new(d, 0.0));
    }
    // Reduced indices of the remaining unknowns.
    let mut idx = vec![usize::MAX; n];
    let mut m = 0;
    for j in 0..n {
        if value[j].is_none() {
            idx[j] = m;
            m += 1;
        }
    }
    let cw = space.cut().corner_wedge().as_slice();
    let mut trip = Vec::new();
    let mut rhs = vec![c64::new(0.0, 0.0); m];
    let mut q = Vec::new();
    for f in mesh.face_ids() {
        let fr = &frames[f];
        let (e1, e2) = (fr.x[1] - fr.x[0], fr.x[2] - fr.x[0]);
        let det = e1 * e2.conj() - e1.conj() * e2;
        // beta = ((e2 - e1) u0 - e2 u1 + e1 u2) / det.
        let g = [(e2 - e1) / det, -e2 / det, e1 / det];
        let terms: Vec<(usize, c64)> = (0..3).map(|c| (cw[3 * f.index() + c] as usize, g[c])).collect();
        combine(space, &terms, &mut q);
        let w = 2.0 * fr.area;
        for &(j, cj) in &q {
            if value[j as usize].is_some() {
                continue;
            }
            for &(k, ck) in &q {
                let h = cj.conj() * ck * w;
                match value[k as usize] {
                    Some(val) => rhs[idx[j as usize]] -= h * val,
                    None => trip.push(Triplet::new(idx[j as usize], idx[k as usize], h)),
                }
            }
        }
    }
    let x = if m > 0 {
        System::new(m, &trip)?.solve(&rhs)
    } else {
        Vec::new()
    };
    Ok((0..n).map(|j| value[j].unwrap_or_else(|| x[idx[j]])).collect())
}

/// Places the components side by side along `u` (in component order, bottoms
/// aligned, a gap of 5% of the widest component between them). Translating a
/// whole component keeps it seamless.
pub fn layout_components(mesh: &ManifoldMesh, space: &SeamlessSpace, uv: &mut [c64]) {
    let nc = mesh.n_components();
    if nc <= 1 {
        return;
    }
    let comp_of_wedge: Vec<ComponentId> = space
        .cut()
        .wedge_vertex()
        .iter()
        .map(|&v: &VertexId| mesh.vertex_component(v))
        .collect();
    let mut lo = vec![c64::new(f64::INFINITY, f64::INFINITY); nc];
    let mut hi = vec![c64::new(f64::NEG_INFINITY, f64::NEG_INFINITY); nc];
    for (w, z) in uv.iter().enumerate() {
        let c = comp_of_wedge[w].index();
        lo[c] = c64::new(lo[c].re.min(z.re), lo[c].im.min(z.im));
        hi[c] = c64::new(hi[c].re.max(z.re), hi[c].im.max(z.im));
    }
    let widest = (0..nc).map(|c| (hi[c] - lo[c]).re).fold(0.0, f64::max);
    let gap = 0.05 * widest;
    let mut x = 0.0;
    let mut shift = vec![c64::new(0.0, 0.0); nc];
    for c in 0..nc {
        shift[c] = c64::new(x - lo[c].re, -lo[c].im);
        x += (hi[c] - lo[c]).re + gap;
    }
    for (w, z) in uv.iter_mut().enumerate() {
        *z += shift[comp_of_wedge[w].index()];
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// The direct assembly gives faer's matrix: same pattern, duplicates
    /// summed (in input order, which for these exactly representable values
    /// makes every entry equal), including a long column (more than 32
    /// entries, the merge-sort path); an entry outside the matrix is an error.
    #[test]
    fn csc_from_triplets_matches_faer() {
        let n = 40;
        let mut trip = Vec::new();
        let mut seed = 99u64;
        for k in 0..600usize {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let (i, j) = (
                (seed >> 20) as usize % n,
                if k % 3 == 0 { 7 } else { (seed >> 40) as usize % n },
            );
            trip.push(Triplet::new(i, j, c64::new((k % 7) as f64 - 3.0, (k % 5) as f64 * 0.5)));
        }
        let ours = csc_from_triplets(n, &trip).unwrap();
        let theirs = SparseColMat::<usize, c64>::try_new_from_triplets(n, n, &trip).unwrap();
        assert!(ours.col_ptr()[8] - ours.col_ptr()[7] > 32);
        assert_eq!(ours.col_ptr(), theirs.col_ptr());
        assert_eq!(ours.row_idx(), theirs.row_idx());
        assert_eq!(ours.val(), theirs.val());
        let bad = [Triplet::new(0, n, c64::new(1.0, 0.0))];
        assert!(matches!(csc_from_triplets(n, &bad), Err(ArapError::Factorization(_))));
    }

    /// A failed factorization names the block (component) that fails alone.
    #[test]
    fn failing_component_finds_the_indefinite_block() {
        let one = c64::new(1.0, 0.0);
        // Block 0: unknowns 0, 2 (positive definite); block 1: unknowns 1, 3,
        // [[1, 2], [2, 1]] (indefinite).
        let trip = vec![
            Triplet::new(0, 0, one * 2.0),
            Triplet::new(2, 2, one * 2.0),
            Triplet::new(0, 2, one),
            Triplet::new(2, 0, one),
            Triplet::new(1, 1, one),
            Triplet::new(3, 3, one),
            Triplet::new(1, 3, one * 2.0),
            Triplet::new(3, 1, one * 2.0),
        ];
        assert!(System::new(4, &trip).is_err());
        assert_eq!(failing_component(&trip, &[0, 1, 0, 1]), Some(1));
        // Both blocks positive definite: nothing to name.
        let mut pd = trip.clone();
        pd[4] = Triplet::new(1, 1, one * 3.0);
        pd[5] = Triplet::new(3, 3, one * 3.0);
        assert!(System::new(4, &pd).is_ok());
        assert_eq!(failing_component(&pd, &[0, 1, 0, 1]), None);
    }

    /// A non-finite UV is reported with the component it appeared in.
    #[test]
    fn non_finite_values_name_their_component() {
        let m = ManifoldMesh::new(6, &[[0u32, 1, 2], [3, 4, 5]]).unwrap();
        let space = SeamlessSpace::without_seams(&m);
        let mut uv = vec![c64::new(0.5, 0.5); space.n_wedges()];
        assert_eq!(check_finite(&m, &space, &uv, 3), Ok(()));
        // Face 1, corner 2 (corner 3 * 1 + 2).
        let w = space.cut().corner_wedge().as_slice()[5] as usize;
        uv[w] = c64::new(f64::NAN, 0.0);
        let e = check_finite(&m, &space, &uv, 3).unwrap_err();
        assert_eq!(
            e,
            ArapError::NonFinite {
                iteration: 3,
                component: 1
            }
        );
        assert!(e.to_string().contains("component 1"), "{e}");
    }

    /// The cotangent edge form of the global step's energy equals the
    /// Jacobian form `A ||J - R||_F^2` for any UVs and rotation.
    #[test]
    fn edge_form_equals_jacobian_form() {
        let faces = [[0u32, 1, 2]];
        let m = ManifoldMesh::new(3, &faces).unwrap();
        let p: VertexData<[f64; 3]> = VertexData::from_vec(vec![[0.1, 0.0, 0.3], [1.3, 0.2, -0.1], [0.4, 0.9, 0.5]]);
        let fr = frames(&m, &p).unwrap()[FaceId(0)];
        let u = [c64::new(0.3, -0.2), c64::new(1.1, 0.4), c64::new(0.2, 1.3)];
        for r in [c64::new(1.0, 0.0), c64::new(0.6, 0.8), c64::new(0.0, -1.0)] {
            let (a, b) = jacobian(&fr, u);
            // ||J - R||^2 = 2 (|alpha - r|^2 + |beta|^2) for J z = alpha z + beta conj z.
            let jac = fr.area * 2.0 * ((a - r).norm_sqr() + b.norm_sqr());
            let mut edge = 0.0;
            for c in 0..3 {
                let (i, j) = ((c + 1) % 3, (c + 2) % 3);
                edge += fr.half_cot[c] * (u[i] - u[j] - r * (fr.x[i] - fr.x[j])).norm_sqr();
            }
            assert!((jac - edge).abs() < 1e-12 * jac.max(1.0), "{jac} vs {edge}");
        }
        // The Jacobian maps the frame's edges to the UV edges.
        let (a, b) = jacobian(&fr, u);
        for j in 1..3 {
            let e = fr.x[j] - fr.x[0];
            let img = a * e + b * e.conj();
            assert!((img - (u[j] - u[0])).norm() < 1e-12);
        }
        assert!((fr.x[1] - fr.x[0]).norm() > 0.0 && fr.x[2].im > 0.0);
    }

    /// The conformal shapes have the scaled lengths `l_ij exp((phi_i + phi_j)/2)`
    /// and the frame's layout; `scale_only` is the mean-phi similarity.
    #[test]
    fn conformal_shapes_have_the_scaled_lengths() {
        let faces = [[0u32, 1, 2]];
        let m = ManifoldMesh::new(3, &faces).unwrap();
        let p: VertexData<[f64; 3]> = VertexData::from_vec(vec![[0.1, 0.0, 0.3], [1.3, 0.2, -0.1], [0.4, 0.9, 0.5]]);
        let fr = frames(&m, &p).unwrap();
        let phi: VertexData<f64> = VertexData::from_vec(vec![0.2, -0.1, 0.05]);
        let (a, b) = conformal_shapes(&m, &fr, &phi, false)[0];
        let x = fr[FaceId(0)].x;
        let y: Vec<c64> = x.iter().map(|&z| a * z + b * z.conj()).collect();
        for e in 0..3 {
            let (i, j) = (e, (e + 1) % 3);
            let want = (x[j] - x[i]).norm() * (0.5 * (phi.as_slice()[i] + phi.as_slice()[j])).exp();
            assert!(((y[j] - y[i]).norm() - want).abs() < 1e-12, "edge {e}");
        }
        assert!(y[0].norm() < 1e-12 && y[1].im.abs() < 1e-12 && y[1].re > 0.0 && y[2].im > 0.0);
        let (a, b) = conformal_shapes(&m, &fr, &phi, true)[0];
        assert!((a.re - (0.15f64 / 3.0).exp()).abs() < 1e-12 && a.im == 0.0 && b.norm() == 0.0);
        let zero: VertexData<f64> = VertexData::from_vec(vec![0.0; 3]);
        let (a, b) = conformal_shapes(&m, &fr, &zero, false)[0];
        assert!((a - c64::new(1.0, 0.0)).norm() < 1e-12 && b.norm() < 1e-12);
    }
}
