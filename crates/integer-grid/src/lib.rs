//! `integer-grid`: a valid integer-grid map from the seamless map (the
//! paper's section 3 and Fig. 11: "rounding seam translations and cone
//! parametric coordinates"; Bommes, Zimmer, Kobbelt 2009 for the greedy
//! rounding; Bommes et al. 2013 for what makes the map valid).
//!
//! # What a valid integer-grid map is (`../shared/design/QUADS.md`, 1)
//! UVs in grid units (one unit is one quad edge) such that
//! 1. across every seam chain the two sides differ by a grid automorphism
//!    `u_R = i^k u_L + t` with `t` in `Z[i]` (rotations are exact already:
//!    the seamless map has them);
//! 2. every cone sits on a point of `Z[i]`;
//! 3. every triangle keeps `det J > 0` (none flipped, none degenerate).
//!
//! Boundary edges are not aligned to iso-lines yet (a later stage's work):
//! meshes with boundary get conditions 1 to 3 with a free boundary. On a
//! closed surface the quad count of a valid map is its UV area, so a
//! requested count can be checked before any quad is extracted.
//!
//! # The method
//! 1. **Scale** the seamless map (arap-global's PARM, computed for the cones
//!    that `cone-round collapse` left) so that its UV area is the requested
//!    quad count: `s = sqrt(N / A_uv)`, or `s = 1 / h` for an edge length.
//! 2. **Conditions and basis** ([`lattice`]): every chain translation and
//!    every cone position is a complex-linear functional of the translation
//!    unknowns and the per-component global translation `y = (x_t, d)`; a
//!    basis of them, cones first, is the set of integer variables, and every
//!    condition is checked to be a Gaussian-integer combination of the basis.
//! 3. **Energy** ([`reduced`]): the ARAP energy linearized at the seamless
//!    map (its per-face best rotations fixed) is the global step's quadratic;
//!    its Schur complement onto `x_t` is a dense problem of at most a few
//!    hundred unknowns.
//! 4. **Greedy rounding** ([`round`]): fix the free integer variable nearest
//!    to `Z[i]` to its rounding, update the relaxed solution (a rank-one
//!    extension of a dense factorization, no sparse solve), repeat. Once all
//!    are fixed, the translations and cones are determined; the vertex
//!    references follow from one sparse solve.
//! 5. **Validity** ([`refine`]): the rounded linear map itself when it is
//!    valid, otherwise a fold-free walk from the seamless map to the rounded
//!    integers (translations moved along the linearized response as far as
//!    no triangle degenerates, vertex references relaxed by incflat-arap's
//!    guarded L-BFGS, repeated); then the ARAP energy itself minimized over
//!    the vertex references with the integers fixed. A map with a flipped or
//!    degenerate triangle is never written: the stage retries with the grid
//!    shifted by half a unit (the offset whose rounded linear map has fewer
//!    folds goes first), then slightly finer (up to `max_attempts`), says so
//!    in a warning and records requested and achieved quad counts; with no
//!    valid attempt it fails (exit code 3).
//!
//! **Why greedy rounding** (not QGP's T-mesh quantization): at the densities
//! of a few thousand quads and finer the rounding moves every integer by at
//! most half a unit and the map's distortion barely changes (the paper's
//! Fig. 11), while the reduced problem makes a rounding step cost a dense
//! rank-one update. Coarse layouts, where rounding decisions interact over
//! many units, are where QGP/Bi-MDF would do better; BENCHMARKS.md measures
//! how much worse greedy rounding gets at 2x and 4x coarser densities.

pub mod artifact;
pub mod lattice;
pub mod reduced;
pub mod refine;
pub mod round;
pub mod stage;

use faer::c64;

use incflat_arap::{frames, ArapError, ArapProblem, Frame, SeamlessError, SeamlessSpace, Seams};
use incflat_artifact::param::v1::Metrics;
use incflat_mesh::{FaceData, ManifoldMesh, VertexData, VertexId};
use incflat_stage::Density;

use lattice::{Lattice, What};
use refine::Refined;
use round::Rounder;

/// Options of the stage (`config/integer-grid.toml`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GridConfig {
    /// L-BFGS iterations at most (also per flip-repair round).
    pub max_iterations: u32,
    /// Stop the minimization when the relative energy decrease of a step falls below this.
    pub tolerance: f64,
    /// Flip-repair rounds at most, before and after the minimization.
    pub flip_repair_rounds: u32,
    /// Inversion penalty weight of the first repair round (times 10 per round).
    pub flip_penalty: f64,
    /// Scales tried at most (the first is the requested density).
    pub max_attempts: u32,
    /// The written map's quad count may differ from the request by this
    /// fraction before the stage tries another scale.
    pub quad_tolerance: f64,
}

impl Default for GridConfig {
    fn default() -> Self {
        GridConfig {
            max_iterations: 300,
            tolerance: 1e-6,
            flip_repair_rounds: 4,
            flip_penalty: 300.0,
            max_attempts: 8,
            quad_tolerance: 0.02,
        }
    }
}

/// Why no integer-grid map was made.
#[derive(Debug, thiserror::Error)]
pub enum GridError {
    /// The seam data do not give a seamless space.
    #[error(transparent)]
    Seams(#[from] SeamlessError),
    /// An ARAP building block failed.
    #[error(transparent)]
    Arap(#[from] ArapError),
    /// The inputs do not fit each other (PARM, XFLD, CONE, MESH).
    #[error("{0}")]
    Mismatch(String),
    /// The requested density is below the coarsest valid one.
    #[error("{option} {requested}: {why}; use {minimum}")]
    TooCoarse {
        /// The option (`--quads` or `--edge`).
        option: &'static str,
        /// Its value.
        requested: f64,
        /// What is wrong.
        why: String,
        /// What works at least (as an option value).
        minimum: String,
    },
    /// No attempt gave a map without flipped or degenerate triangles.
    #[error("no valid integer-grid map in {attempts} attempts, up to {quads:.0} quads: {last}")]
    NoValidMap {
        /// Attempts made.
        attempts: usize,
        /// The largest quad count tried.
        quads: f64,
        /// What the last attempt ran into.
        last: String,
    },
    /// A dense factorization failed.
    #[error("{0}")]
    Numerical(String),
    /// An invariant of ours broke.
    #[error("internal error: {0}")]
    Internal(String),
    /// The configuration is invalid.
    #[error("invalid integer-grid config: {0}")]
    Config(String),
}

/// The stage's inputs.
#[derive(Clone, Copy)]
pub struct Inputs<'a> {
    /// The mesh.
    pub mesh: &'a ManifoldMesh,
    /// Its positions.
    pub positions: &'a VertexData<[f64; 3]>,
    /// Seams, rotations, chains and cones (XFLD and CONE).
    pub seams: Seams<'a>,
    /// The seamless map, one UV per wedge of the cut mesh (PARM).
    pub uv: &'a [c64],
}

/// One attempt at a scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attempt {
    /// Grid units per mesh unit.
    pub scale: f64,
    /// UV area of its map.
    pub quads: f64,
    /// Flipped or degenerate triangles and folded fans after its minimization.
    pub invalid: u64,
    /// Whether the walk to the integers stalled (no map to count).
    pub stalled: bool,
}

/// The integer-grid map.
#[derive(Clone, Debug)]
pub struct GridMap {
    /// The seamless space it lives in.
    pub space: SeamlessSpace,
    /// UV per wedge, grid units.
    pub uv: Vec<c64>,
    /// Grid units per mesh unit.
    pub scale: f64,
    /// The requested quad count.
    pub requested_quads: f64,
    /// The map's UV area.
    pub achieved_quads: f64,
    /// The conditions and their basis.
    pub lattice: Lattice,
    /// The rounding decisions of the written attempt.
    pub steps: Vec<round::Step>,
    /// Every attempt, the written one last.
    pub attempts: Vec<Attempt>,
    /// The minimization of the written attempt.
    pub refined: Refined,
    /// Per chain: its rotation and integer translation.
    pub transitions: Vec<(u32, u8, [i64; 2])>,
    /// Per cone: vertex, index and integer position (in its condition's wedge).
    pub cones: Vec<(VertexId, i32, [i64; 2])>,
    /// Largest distance of a chain translation coordinate to its integer.
    pub max_translation_deviation: f64,
    /// Largest distance of a cone UV coordinate (every wedge) to its integer.
    pub max_cone_deviation: f64,
    /// Distortion per face of the map scaled back to mesh units.
    pub distortion: Vec<f64>,
    /// Quality figures of the map scaled back to mesh units.
    pub metrics: Metrics,
    /// What the user should know.
    pub warnings: Vec<String>,
}

/// The frames of `f1` (scale 1) at scale `s`: lengths times `s`, areas times
/// `s^2`, the same cotangents.
pub fn scaled_frames(f1: &FaceData<Frame>, s: f64) -> FaceData<Frame> {
    f1.iter()
        .map(|f| Frame::new(f.x.map(|z| z * s), f.area * s * s, f.half_cot))
        .collect()
}

/// Signed UV area of a map (per wedge): the quad count of a valid closed map.
pub fn uv_area(mesh: &ManifoldMesh, space: &SeamlessSpace, uv: &[c64]) -> f64 {
    mesh.face_ids()
        .map(|f| {
            let u = incflat_arap::energy::face_uv(mesh, space, uv, f);
            let (p, q) = (u[1] - u[0], u[2] - u[0]);
            0.5 * (p.re * q.im - p.im * q.re)
        })
        .sum()
}

/// Triangles whose `det J` is not positive or at most `1e-8` times the
/// area-weighted mean `|det J|` (the evaluator calls `1e-10` degenerate).
pub fn invalid_triangles(mesh: &ManifoldMesh, space: &SeamlessSpace, frames: &FaceData<Frame>, uv: &[c64]) -> u64 {
    let dets: Vec<f64> = mesh
        .face_ids()
        .map(|f| {
            let (a, b) = incflat_arap::jacobian(&frames[f], incflat_arap::energy::face_uv(mesh, space, uv, f));
            a.norm_sqr() - b.norm_sqr()
        })
        .collect();
    let (mut wsum, mut asum) = (0.0, 0.0);
    for (f, d) in mesh.face_ids().zip(&dets) {
        wsum += frames[f].area * d.abs();
        asum += frames[f].area;
    }
    let mean = wsum / asum.max(f64::MIN_POSITIVE);
    dets.iter().filter(|&&d| d.is_nan() || d <= 1e-8 * mean).count() as u64
}

/// Vertices whose UV angle sum is not what the map needs: cones off their
/// angle by a multiple of `2 pi` (folded fans) and regular interior vertices
/// whose fan wraps more than once (branch points).
pub fn winding_defects(mesh: &ManifoldMesh, space: &SeamlessSpace, cones: &[(VertexId, i32)], uv: &[c64]) -> u64 {
    let mut is_cone = vec![false; mesh.n_vertices()];
    for c in cones {
        is_cone[c.0.index()] = true;
    }
    let mut all: Vec<(VertexId, i32)> = cones.to_vec();
    all.extend(
        mesh.vertices()
            .filter(|&v| !mesh.is_boundary_vertex(v) && !is_cone[v.index()])
            .map(|v| (v, 0)),
    );
    incflat_arap::cone_angle_errors(mesh, space, &all, uv)
        .iter()
        .filter(|&&e| e > 1e-6)
        .count() as u64
}

/// The map `u = P x + d`, with `d` the component translations of `y`.
fn map_of(mesh: &ManifoldMesh, space: &SeamlessSpace, lat: &Lattice, x: &[c64], y: &[c64]) -> Vec<c64> {
    let mut u = space.expand(x);
    for (w, uw) in u.iter_mut().enumerate() {
        let c = mesh.vertex_component(space.cut().wedge_vertex()[w]).index();
        *uw += y[lat.n_t + c];
    }
    u
}

fn coordinate_distance(z: c64) -> f64 {
    (z.re - z.re.round()).abs().max((z.im - z.im.round()).abs())
}

/// Makes the integer-grid map of `inp` at `density` (see the crate docs).
pub fn integer_grid(inp: &Inputs<'_>, density: Density, cfg: &GridConfig) -> Result<GridMap, GridError> {
    let valid = cfg.tolerance.is_finite()
        && cfg.tolerance >= 0.0
        && cfg.flip_penalty.is_finite()
        && cfg.flip_penalty > 0.0
        && cfg.quad_tolerance.is_finite()
        && cfg.quad_tolerance > 0.0
        && cfg.max_attempts > 0;
    if !valid {
        return Err(GridError::Config(
            "tolerance >= 0, flip_penalty > 0, quad_tolerance > 0 and max_attempts >= 1 are required".into(),
        ));
    }
    let mesh = inp.mesh;
    let space = SeamlessSpace::new(mesh, inp.seams)?;
    if inp.uv.len() != space.n_wedges() {
        return Err(GridError::Mismatch(format!(
            "the seamless map has {} UVs, the cut of the seams has {} wedges",
            inp.uv.len(),
            space.n_wedges()
        )));
    }
    let frames1 = frames(mesh, inp.positions)?;
    let rot = incflat_arap::energy::energy_and_rotations(mesh, &space, &frames1, inp.uv).1;
    let lat = lattice::lattice(mesh, &space, inp.seams.chains, inp.seams.k, inp.seams.cones)?;
    let red = reduced::reduce(mesh, &space, &frames1, &rot, lat.n_v)?;
    let rounder = Rounder::new(&lat, &red)?;
    let start = Start::of(mesh, &space, &lat, inp.uv)?;
    let area_uv = uv_area(mesh, &space, inp.uv);
    if !(area_uv.is_finite() && area_uv > 0.0) {
        return Err(GridError::Mismatch(format!("the seamless map's UV area is {area_uv}")));
    }
    let n_cones_used = inp.seams.cones.len();
    let (s0, requested, option, value) = match density {
        Density::Edge(h) => (1.0 / h, area_uv / (h * h), "--edge", h),
        Density::Quads(_) | Density::Default => {
            let n = density.quads(area_uv, n_cones_used);
            ((n / area_uv).sqrt(), n, "--quads", n)
        }
    };
    // A closed quad mesh with Q quads has Q + chi vertices, and every cone
    // needs one of them: Q >= cones - chi (the cube: 8 cones, 6 quads).
    let chi: i64 = mesh.component_topology().iter().map(|t| t.euler_characteristic).sum();
    let n_cones = inp.seams.cones.len() as f64;
    let least = (n_cones - chi as f64).max(1.0);
    if requested < least {
        let minimum = match density {
            Density::Edge(_) => format!("--edge {:.6e}", (area_uv / least).sqrt()),
            _ => format!("--quads {least}"),
        };
        return Err(GridError::TooCoarse {
            option,
            requested: value,
            why: format!(
                "the map has {n_cones} cones and every cone needs its own grid vertex; a closed quad mesh with Q \
                 quads has Q + {chi} vertices (Euler characteristic {chi}), so it needs at least {least} quads \
                 ({requested:.1} asked for)"
            ),
            minimum,
        });
    }
    let mut attempts = Vec::new();
    let mut best: Option<(f64, GridMapParts)> = None;
    let mut s = s0;
    // The quad count an attempt aims at: the request, or more after an
    // attempt that found no valid map.
    let mut aim = requested;
    let solver = Solver {
        inp,
        space: &space,
        lat: &lat,
        red: &red,
        rounder: &rounder,
        frames1: &frames1,
        cfg,
    };
    // The offsets in the order to try them, with their roundings at the
    // requested scale (the first attempts at that scale reuse them).
    let mut offsets = solver.offset_order(s0, requested)?;
    for a in 0..cfg.max_attempts {
        // The global translation is free in the energy; an invalid attempt
        // first tries the grid shifted by half a unit (other integers), then
        // a finer grid.
        let (offset, pre) = &mut offsets[(a as usize) % OFFSETS.len()];
        let jump = match pre.take() {
            Some(j) if s == s0 && aim == requested => j,
            _ => solver.round_at(s, *offset, aim)?,
        };
        let parts = solver.attempt(jump, &start)?;
        attempts.push(Attempt {
            scale: parts.scale,
            quads: parts.quads,
            invalid: parts.invalid,
            stalled: parts.stalled,
        });
        let miss = (parts.quads / requested - 1.0).abs();
        let (invalid, quads, scale) = (parts.invalid + u64::from(parts.stalled), parts.quads, parts.scale);
        if invalid == 0 && best.as_ref().is_none_or(|(m, _)| miss < *m) {
            best = Some((miss, parts));
        }
        if invalid == 0 && miss <= cfg.quad_tolerance {
            break;
        }
        // A valid map off the count: aim again; an invalid one: a finer grid.
        if invalid == 0 {
            s = scale * (requested / quads).sqrt();
        } else if (a as usize + 1) % OFFSETS.len() == 0 {
            aim *= 1.1;
            s = scale * 1.1f64.sqrt();
        }
    }
    let Some((miss, parts)) = best else {
        let quads = attempts.iter().map(|a| a.quads).fold(0.0, f64::max);
        let last = match attempts.last() {
            Some(a) if a.stalled => "the last stalled on its way to the integers (a triangle would have had to \
                                     degenerate)"
                .to_string(),
            Some(a) => format!(
                "the last had {} flipped or degenerate triangles or folded fans",
                a.invalid
            ),
            None => "no attempt was made".to_string(),
        };
        return Err(GridError::NoValidMap {
            attempts: attempts.len(),
            quads,
            last,
        });
    };
    let mut warnings = Vec::new();
    if miss > 0.05 {
        warnings.push(format!(
            "{option} {value}: the nearest valid density has {:.0} quads ({:+.1}% of the {requested:.0} asked for)",
            parts.quads,
            100.0 * (parts.quads / requested - 1.0)
        ));
    }
    finish(inp, space, lat, parts, requested, attempts, warnings)
}

/// The seamless map in the reduced unknowns: `uv = P x + d`.
struct Start {
    x: Vec<c64>,
}

impl Start {
    /// Recovers `x` from the UVs (exactly: the seamless map lies in the
    /// space, up to each component's layout translation `d`): `d` from a wedge
    /// whose row is empty (the pinned reference), each vertex reference from
    /// its reference wedge (row `[(j, 1)]`), the translations from the chain
    /// conditions by least squares. Checks the reconstruction.
    fn of(mesh: &ManifoldMesh, space: &SeamlessSpace, lat: &Lattice, uv: &[c64]) -> Result<Self, GridError> {
        let nw = space.n_wedges();
        let comp_of = |w: usize| mesh.vertex_component(space.cut().wedge_vertex()[w]).index();
        let mut d: Vec<Option<c64>> = vec![None; lat.n_comp];
        let mut x = vec![c64::new(0.0, 0.0); lat.n_v + lat.n_t];
        let mut known = vec![false; lat.n_v];
        for w in 0..nw {
            let row = space.row(w);
            if row.is_empty() {
                d[comp_of(w)].get_or_insert(uv[w]);
            }
        }
        let d: Vec<c64> = d.into_iter().map(|v| v.unwrap_or(c64::new(0.0, 0.0))).collect();
        for w in 0..nw {
            if let [(j, c)] = space.row(w) {
                let j = *j as usize;
                if j < lat.n_v && !known[j] && (c - c64::new(1.0, 0.0)).norm() == 0.0 {
                    x[j] = uv[w] - d[comp_of(w)];
                    known[j] = true;
                }
            }
        }
        if let Some(j) = known.iter().position(|k| !k) {
            return Err(GridError::Internal(format!(
                "vertex unknown {j} has no reference wedge"
            )));
        }
        // Translations: rows over x_t of every condition, measured values minus d.
        let nt = lat.n_t;
        if nt > 0 {
            let mut ata = faer::Mat::<c64>::zeros(nt, nt);
            let mut atb = faer::Mat::<c64>::zeros(nt, 1);
            for (i, c) in lat.conditions.iter().enumerate() {
                let val = lat.measure(i, uv) - c.row[nt + c.component] * d[c.component];
                for a in 0..nt {
                    if c.row[a].norm() == 0.0 {
                        continue;
                    }
                    for b in 0..nt {
                        ata[(a, b)] += c.row[a].conj() * c.row[b];
                    }
                    atb[(a, 0)] += c.row[a].conj() * val;
                }
            }
            use faer::linalg::solvers::Solve;
            let llt = ata.llt(faer::Side::Lower).map_err(|e| {
                GridError::Internal(format!("the chain conditions do not determine the translations: {e:?}"))
            })?;
            let t = llt.solve(&atb);
            for a in 0..nt {
                x[lat.n_v + a] = t[(a, 0)];
            }
        }
        let back = space.expand(&x);
        let scale = uv.iter().map(|z| z.norm()).fold(1.0, f64::max);
        let worst = (0..nw)
            .map(|w| (back[w] + d[comp_of(w)] - uv[w]).norm())
            .fold(0.0, f64::max);
        if worst > 1e-8 * scale {
            return Err(GridError::Mismatch(format!(
                "the seamless map is not seamless for these seams (reconstruction error {worst:e})"
            )));
        }
        Ok(Start { x })
    }
}

/// The grid offsets tried at one density before a finer one.
const OFFSETS: [c64; 2] = [c64 { re: 0.0, im: 0.0 }, c64 { re: 0.5, im: 0.5 }];

/// What one attempt produced.
struct GridMapParts {
    scale: f64,
    quads: f64,
    invalid: u64,
    stalled: bool,
    uv: Vec<c64>,
    steps: Vec<round::Step>,
    refined: Refined,
}

/// What every attempt shares: the inputs and the pieces that do not depend
/// on the scale.
struct Solver<'a, 'b> {
    inp: &'a Inputs<'b>,
    space: &'a SeamlessSpace,
    lat: &'a Lattice,
    red: &'a reduced::Reduced,
    rounder: &'a Rounder,
    frames1: &'a FaceData<Frame>,
    cfg: &'a GridConfig,
}

/// A rounding at one scale and grid offset and the linearized energy's
/// minimizer for its integers (unknowns `x`, UVs `uv`).
struct Jump {
    rounded: round::Rounded,
    s: f64,
    x: Vec<c64>,
    uv: Vec<c64>,
}

impl Solver<'_, '_> {
    /// The greedy rounding at scale `s` with the grid shifted by `offset`,
    /// rescaled (at most four times) until the linearized map's area is
    /// within half the quad tolerance of `requested`.
    fn round_at(&self, mut s: f64, offset: c64, requested: f64) -> Result<Jump, GridError> {
        let (mesh, space, lat) = (self.inp.mesh, self.space, self.lat);
        let mut tries = 0;
        loop {
            let rounded = self.rounder.round(lat, s, offset)?;
            let x_t = &rounded.y[..lat.n_t];
            let mut x = self.red.vertex_refs(s, x_t);
            x.extend_from_slice(x_t);
            let uv = map_of(mesh, space, lat, &x, &rounded.y);
            let area = uv_area(mesh, space, &uv);
            tries += 1;
            if tries >= 4
                || area.is_nan()
                || area <= 0.0
                || (area / requested - 1.0).abs() <= 0.5 * self.cfg.quad_tolerance
            {
                return Ok(Jump { rounded, s, x, uv });
            }
            s *= (requested / area).sqrt();
        }
    }

    /// Inverted or degenerate triangles plus fans of the wrong winding.
    fn folds(&self, frames: &FaceData<Frame>, uv: &[c64]) -> u64 {
        let (mesh, space) = (self.inp.mesh, self.space);
        invalid_triangles(mesh, space, frames, uv) + winding_defects(mesh, space, self.inp.seams.cones, uv)
    }

    /// The grid offsets in the order to try them, each with its rounding at
    /// `s`: fewest folds of the rounded linear map first (ties keep
    /// [`OFFSETS`]' order). A jump with fewer folds is a shorter, safer walk.
    fn offset_order(&self, s: f64, requested: f64) -> Result<Vec<(c64, Option<Jump>)>, GridError> {
        let mut scored = Vec::with_capacity(OFFSETS.len());
        for (i, &o) in OFFSETS.iter().enumerate() {
            let jump = self.round_at(s, o, requested)?;
            let bad = self.folds(&scaled_frames(self.frames1, jump.s), &jump.uv);
            scored.push((bad, i, o, jump));
        }
        scored.sort_by_key(|&(bad, i, _, _)| (bad, i));
        Ok(scored.into_iter().map(|(_, _, o, j)| (o, Some(j))).collect())
    }

    /// Minimizes from a rounding: its linear map when valid, otherwise the
    /// walk from the seamless map `start`; then the ARAP energy with the
    /// integers fixed.
    fn attempt(&self, jump: Jump, start: &Start) -> Result<GridMapParts, GridError> {
        let (inp, space, lat, red, cfg) = (self.inp, self.space, self.lat, self.red, self.cfg);
        let mesh = inp.mesh;
        let Jump {
            rounded,
            s,
            x: x_jump,
            uv: uv_jump,
        } = jump;
        let frames = scaled_frames(self.frames1, s);
        let p = ArapProblem {
            mesh,
            space,
            frames: &frames,
        };
        // The start: the linearized energy's minimizer for the rounded integers
        // when it has no inverted or degenerate triangle and every fan its
        // winding (no fold to repair, so no branch point can appear); otherwise
        // the seamless map at this scale (fold-free) and the walk to the integers.
        let direct = self.folds(&frames, &uv_jump) == 0;
        let mut x: Vec<c64> = if direct {
            x_jump
        } else {
            start.x.iter().map(|v| v * s).collect()
        };
        let mut refined = Refined {
            history: vec![incflat_arap::energy::energy_and_rotations(mesh, space, &frames, &space.expand(&x)).0],
            ..Default::default()
        };
        let reached = direct || refine::continuation(p, red, &mut x, &rounded.y[..lat.n_t], cfg, &mut refined);
        if reached {
            let more = refine::refine(p, red, &mut x, inp.seams.cones, cfg)?;
            refined.history.extend(more.history);
            refined.iterations += more.iterations;
            refined.repair_rounds += more.repair_rounds;
        }
        let uv = map_of(mesh, space, lat, &x, &rounded.y);
        let invalid = if reached { self.folds(&frames, &uv) } else { 0 };
        Ok(GridMapParts {
            scale: s,
            quads: uv_area(mesh, space, &uv),
            invalid,
            stalled: !reached,
            uv,
            steps: rounded.steps,
            refined,
        })
    }
}

/// Measures the written attempt: integer values, deviations, metrics.
fn finish(
    inp: &Inputs<'_>,
    space: SeamlessSpace,
    lat: Lattice,
    parts: GridMapParts,
    requested: f64,
    attempts: Vec<Attempt>,
    warnings: Vec<String>,
) -> Result<GridMap, GridError> {
    let mesh = inp.mesh;
    let uv = parts.uv;
    let mut transitions = Vec::new();
    let mut cones = Vec::new();
    let (mut tdev, mut cdev) = (0.0f64, 0.0f64);
    let round = |z: c64| [z.re.round() as i64, z.im.round() as i64];
    for i in 0..lat.conditions.len() {
        let z = lat.measure(i, &uv);
        match lat.conditions[i].what {
            What::Chain { chain, k } => {
                tdev = tdev.max(coordinate_distance(z));
                transitions.push((chain, k, round(z)));
            }
            What::Cone { vertex, k } => cones.push((vertex, k, round(z))),
        }
    }
    let cw = space.cut().corner_wedge();
    for &(v, _) in inp.seams.cones {
        for h in mesh.outgoing(v).filter(|&h| mesh.face(h).is_some()) {
            cdev = cdev.max(coordinate_distance(uv[cw[mesh.tail_corner(h)] as usize]));
        }
    }
    let back: Vec<c64> = uv.iter().map(|z| z / parts.scale).collect();
    let (distortion, metrics) =
        incflat_arap::metrics(mesh, inp.positions, &space, inp.seams.k, inp.seams.cones, &back)?;
    Ok(GridMap {
        space,
        uv,
        scale: parts.scale,
        requested_quads: requested,
        achieved_quads: parts.quads,
        lattice: lat,
        steps: parts.steps,
        attempts,
        refined: parts.refined,
        transitions,
        cones,
        max_translation_deviation: tdev,
        max_cone_deviation: cdev,
        distortion,
        metrics,
        warnings,
    })
}
