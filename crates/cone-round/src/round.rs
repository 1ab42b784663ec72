//! Greedy rounding of cone curvatures (paper section 5, algorithm "Rounding",
//! eq. 8) and rounding of loop holonomies.
//!
//! # Cones
//! Start from the flattening's metric: the flattened vertices `Omega` keep
//! `(L phi)_i = -K_i`, the candidates are free with curvature
//! `kappa = K + L phi`. Repeatedly take the candidate whose curvature is closest
//! to a multiple of `pi/2` (ties: smaller vertex id), fix it to that multiple
//! `k pi / 2` with the constraint `(L phi)_i = k pi / 2 - K_i` (eq. 8; `k = 0`
//! makes it flat), re-solve `min sum A phi^2` and update the other candidates'
//! curvatures. By default the steps run on one energy form
//! ([`crate::metric`]): the free candidates' right-hand sides solve a small
//! dense problem that shrinks by one unknown per step; with `solver =
//! "naive"` (the reference) or too many candidates, every step is one
//! constrained solve.
//!
//! Ties at exactly a multiple: the flattening's saturation freezes candidates
//! at `+-pi/2`, so its metric holds them there. Taken one at a time, each
//! re-solve frees all the others from those values. Usually harmless, but on
//! meshes where most candidates are frozen (polycube-like surfaces) the greedy
//! drifts far from the flattening's metric, and the last candidate of a closed
//! component ends far beyond `max_index` (split below onto new cones). When
//! that happens (or the greedy fails) and at least two candidates start at an
//! allowed multiple (within `1e-9` rad), the greedy runs again with every
//! candidate at an allowed multiple rounded together with the one taken, and
//! the result with the lower energy (after the split, before relocation) is
//! kept, with a diagnostic. The genus-20 plate: 175 cones and energy 8.1e3 one
//! at a time, 168 (one per candidate) and 9.0 together. Rounding together
//! whenever its energy is lower would also change 19 of the 45 shared meshes,
//! 8 for the better and 7 for the worse in mean distortion (bunny_closed
//! +7%, chassis_upright 50 more cones and 3 folded), so it is kept to the
//! drift it repairs.
//!
//! On a closed component the last candidate needs no solve: Gauss-Bonnet
//! (`sum (L phi)_i = 0`) makes its curvature `(4 chi - sum k) pi / 2`, so its
//! index is `4 chi - sum k` (integer arithmetic: the indices sum to `4 chi`
//! whatever the round-off). Its curvature in the metric agrees up to round-off;
//! on near-degenerate triangles (needles 1e-9 of their neighbours, cotangent
//! weights near 1e9) the solves lose that accuracy, and a disagreement above
//! `1e-6` becomes a diagnostic (it was an internal error). On a component with boundary the boundary
//! vertices stay free and absorb the rest.
//!
//! # Relocation
//! With `RoundConfig::relocate` (the default) the rounded cones then move to
//! neighbouring vertices while that lowers `sum A phi^2` ([`crate::relocate`];
//! not in the paper). The `order` steps are those of the greedy rounding; the
//! final `cones`, `phi` and component energies are after relocation.
//!
//! # Loops
//! With the cones fixed, the holonomy angle (eq. 2, [`discrete_geometry::chain_holonomy`])
//! of every GEOM generator loop is evaluated in the metric with edge lengths
//! `l_ij exp((phi_i + phi_j) / 2)` and rounded to the nearest multiple of `pi/2`.

use std::f64::consts::FRAC_PI_2;

use discrete_geometry::{chain_holonomy, corner_angles_from_lengths, scale_lengths, GeneratorLoop, Geometry};
use incflat_mesh::{Idx, ManifoldMesh, VertexData, VertexId};
use incflat_solver::EnergyForm;
use incflat_solver::SolverChoice;
use incflat_solver::{local_problems, LocalProblem};

use crate::error::RoundError;
use crate::metric::{energy, solve_step, Metric};
use crate::relocate::{relocate_or_keep, Limits};

/// Options of the rounding stage.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RoundConfig {
    /// The constrained solver.
    pub solver: SolverChoice,
    /// Round candidates only to indices with `|k| <= max_index` (the nearest such
    /// multiple of pi/2). With 1 every cone gets `k = +-1` (cone angles 3 pi/2
    /// and 5 pi/2): curvature that would make a `k = +-2` cone moves on to the
    /// remaining candidates. The queue key stays the distance to the nearest
    /// unrestricted multiple, so an over-full candidate is taken early and its
    /// excess spreads while many candidates remain (keying by the restricted
    /// distance defers it to the end, where the excess piles onto the last
    /// candidate: elephant then ends with a k = -4 cone). The last candidate of a
    /// closed component takes what Gauss-Bonnet leaves, split onto second-ring
    /// vertices if it exceeds the limit. `None`: any `|k| < 4`.
    pub max_index: Option<i32>,
    /// After rounding, move cones to neighbouring vertices while that lowers
    /// `sum A phi^2` (see [`crate::relocate`]; not in the paper). `false`: the
    /// paper's greedy rounding alone.
    pub relocate: bool,
    /// At most this many relocation sweeps (each moves every cone at most once,
    /// by one edge).
    pub relocate_sweeps: usize,
}

impl Default for RoundConfig {
    fn default() -> Self {
        Self {
            solver: SolverChoice::Incremental,
            max_index: Some(1),
            relocate: true,
            relocate_sweeps: 100,
        }
    }
}

/// One rounding step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoundStep {
    /// Vertex.
    pub vertex: VertexId,
    /// Its curvature before rounding.
    pub curvature: f64,
    /// The index chosen.
    pub k: i32,
    /// `sum A phi^2` after the step.
    pub energy: f64,
}

/// Per-component outcome.
#[derive(Clone, Debug, PartialEq)]
pub struct ComponentCones {
    /// Cones.
    pub n_cones: usize,
    /// Sum of indices.
    pub sum_k: i64,
    /// `4 chi`.
    pub four_chi: i64,
    /// Boundary loops.
    pub n_boundary_loops: usize,
    /// Final `sum A phi^2`.
    pub energy: f64,
    /// What cone relocation did (`None`: not run, or failed).
    pub relocation: Option<crate::relocate::Relocation>,
    /// What went wrong in relocation, if anything: a failed Cholesky
    /// factorization of a closed component (then the KKT path ran), or a
    /// failed search (then the greedy cones are kept).
    pub relocation_notes: Vec<String>,
    /// What the rounding notes: that the candidates already at a multiple of
    /// pi/2 were rounded together (their energy lower than one at a time), or
    /// that the last candidate's curvature disagreed with its index.
    pub rounding_notes: Vec<String>,
}

/// Rounded cones and the conformal metric they define.
#[derive(Clone, Debug)]
pub struct RoundedCones {
    /// Cones `(vertex, k)` with `k != 0`, by vertex id.
    pub cones: Vec<(VertexId, i32)>,
    /// Log scale factor of the metric with exactly these cones.
    pub phi: VertexData<f64>,
    /// The rounding order (empty for imported cones).
    pub order: Vec<RoundStep>,
    /// Per component.
    pub components: Vec<ComponentCones>,
}

/// An error's text without the component (the caller's note names it).
fn without_component(e: &RoundError) -> String {
    match e {
        RoundError::Solve { source, .. } => source.to_string(),
        e => e.to_string(),
    }
}

/// A candidate within this distance (radians) of an allowed multiple of
/// `pi/2` is already rounded: the flattening's saturated candidates sit at
/// `+-pi/2` up to round-off.
const EXACT: f64 = 1e-9;

fn nearest_index(kappa: f64) -> (i32, f64) {
    nearest_allowed(kappa, None)
}

/// The nearest multiple `k pi/2` with `|k| <= max` and its distance.
fn nearest_allowed(kappa: f64, max: Option<i32>) -> (i32, f64) {
    let mut k = (kappa / FRAC_PI_2).round();
    if let Some(m) = max {
        k = k.clamp(-f64::from(m), f64::from(m));
    }
    (k as i32, (kappa - k * FRAC_PI_2).abs())
}

/// The priority of a candidate: its distance to the nearest multiple of pi/2,
/// quantized to 1e-9 rad so that round-off (for example between solvers) cannot
/// reorder candidates that are equally close, such as the saturated candidates
/// at exactly +-pi/2; ties go to the smaller vertex id.
fn queue_key(kappa: f64, max: Option<i32>) -> u64 {
    (nearest_allowed(kappa, max).1 * 1e9).floor() as u64
}

fn problems(mesh: &ManifoldMesh, geom: &Geometry<'_>) -> Result<Vec<LocalProblem>, RoundError> {
    let w = geom.cotan_weights()?;
    local_problems(mesh, w, geom.vertex_areas_barycentric(), geom.vertex_curvatures())
        .map_err(|e| RoundError::Internal(e.to_string()))
}

/// Greedy rounding of flattening candidates, starting from the flattening's
/// metric `phi0` (the CAND artifact's `phi`).
pub fn round_candidates(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    candidates: &[VertexId],
    phi0: &VertexData<f64>,
    cfg: &RoundConfig,
) -> Result<RoundedCones, RoundError> {
    if phi0.len() != mesh.n_vertices() {
        return Err(RoundError::PhiLength {
            got: phi0.len(),
            expected: mesh.n_vertices(),
        });
    }
    let geom = Geometry::mollified(mesh, positions)?;
    let problems = problems(mesh, &geom)?;
    let topo = mesh.component_topology();
    let mut is_cand = vec![false; mesh.n_vertices()];
    for &v in candidates {
        if v.index() >= mesh.n_vertices() || mesh.is_boundary_vertex(v) {
            return Err(RoundError::BadCandidate {
                vertex: v,
                why: "not an interior vertex of the mesh",
            });
        }
        if std::mem::replace(&mut is_cand[v.index()], true) {
            return Err(RoundError::BadCandidate {
                vertex: v,
                why: "listed twice",
            });
        }
    }
    let mut phi = phi0.clone();
    let mut order = Vec::new();
    let mut cones = Vec::new();
    let mut components = Vec::new();
    for (c, p) in problems.iter().enumerate() {
        let comp = c as u32;
        let n = p.n();
        let closed = p.interior.iter().all(|&b| b);
        let four_chi = 4 * topo[c].euler_characteristic;
        let cand_local: Vec<bool> = p.global.iter().map(|v| is_cand[v.index()]).collect();
        let phi_start: Vec<f64> = p.global.iter().map(|&v| phi0[v]).collect();
        let kappa0 = p.curvature_of(&phi_start);
        let run = |batch: bool| greedy(p, cfg, comp, &cand_local, &phi_start, four_chi, batch);
        let mut g = run(false);
        // The one-at-a-time greedy drifted (its last candidate took more than
        // `max_index`, or it failed) from a start with ties at exactly a
        // multiple of pi/2 (the flattening's saturated candidates): round them
        // together, and keep that if its energy is lower.
        let exact = (0..n)
            .filter(|&i| cand_local[i] && nearest_allowed(kappa0[i], cfg.max_index).1 <= EXACT)
            .count();
        let mut rounding_notes = Vec::new();
        if exact >= 2 && g.as_ref().map_or(true, |one| one.excess > 0) {
            let b = run(true);
            let pick_batch = match (&g, &b) {
                (Ok(one), Ok(all)) => one.excess > 0 && all.energy < one.energy,
                (Err(_), Ok(_)) => true,
                _ => false,
            };
            if pick_batch {
                rounding_notes.push(match &g {
                    Ok(one) => format!(
                        "{exact} candidates at a multiple of pi/2 rounded together: energy {:.6e} instead of {:.6e} \
                         one at a time, whose last candidate took {} more than max_index",
                        b.as_ref().map_or(f64::NAN, |x| x.energy),
                        one.energy,
                        one.excess
                    ),
                    Err(e) => format!(
                        "{exact} candidates at a multiple of pi/2 rounded together (one at a time: {})",
                        without_component(e)
                    ),
                });
                g = b;
            }
        }
        let Greedy {
            mut metric,
            constrained,
            mut rhs,
            k_local,
            order: steps,
            solved,
            notes,
            ..
        } = g?;
        rounding_notes.extend(notes);
        let mut k_local = k_local;
        order.extend(steps);
        let mut sum_k = 0i64;
        let mut n_cones = 0usize;
        let mut relocation = None;
        let mut relocated = false;
        let mut relocation_notes = Vec::new();
        if cfg.relocate && cfg.relocate_sweeps > 0 && k_local.iter().any(|&k| k != 0) {
            // The right-hand side of every interior vertex, including the one a
            // closed component leaves unconstrained (its row is implied).
            for i in (0..n).filter(|&i| p.interior[i]) {
                rhs[i] = f64::from(k_local[i]) * FRAC_PI_2 - p.curvature[i];
            }
            // Relocation runs on the metric's energy form, or on one of this
            // constraint set (every interior vertex, on a closed component all
            // but the free last candidate, whose row Gauss-Bonnet implies);
            // should its factorization fail, the greedy cones are kept.
            let limits = Limits::new(cfg.relocate_sweeps);
            let mut own = None;
            let form = match metric.form() {
                Some(f) => Ok(f),
                None => EnergyForm::new(&p.laplacian, &p.areas, &constrained).map(|f| own.insert(f)),
            };
            let (r, failed) = match form {
                Ok(form) => relocate_or_keep(p, form, &mut rhs, &mut k_local, limits),
                Err(source) => (
                    None,
                    Some(RoundError::Solve {
                        component: comp,
                        source,
                    }),
                ),
            };
            if let Some(e) = failed {
                relocation_notes.push(format!(
                    "failed ({}); the greedy cones were kept",
                    without_component(&e)
                ));
            }
            relocated = r.is_some();
            relocation = r;
        }
        // The final metric, accuracy-checked: after relocation a solve for the
        // moved cones; else the greedy loop's last metric (the flattening's if
        // there was nothing to round).
        let lphi = if relocated {
            metric.final_phi(p, &constrained, &rhs)?
        } else if solved {
            metric.current_phi()?
        } else {
            p.global.iter().map(|&v| phi0[v]).collect()
        };
        for (i, &k) in k_local.iter().enumerate() {
            if k.abs() >= 4 {
                return Err(RoundError::ConeTooLarge { vertex: p.global[i], k });
            }
            if k != 0 {
                cones.push((p.global[i], k));
                sum_k += i64::from(k);
                n_cones += 1;
            }
        }
        if closed && sum_k != four_chi {
            return Err(RoundError::Internal(format!(
                "component {c}: indices sum to {sum_k}, not 4 chi = {four_chi}"
            )));
        }
        for (i, &v) in p.global.iter().enumerate() {
            phi[v] = lphi[i];
        }
        components.push(ComponentCones {
            n_cones,
            sum_k,
            four_chi,
            n_boundary_loops: topo[c].n_boundary_loops,
            energy: energy(p, &lphi),
            relocation,
            relocation_notes,
            rounding_notes,
        });
    }
    cones.sort_by_key(|c| c.0);
    Ok(RoundedCones {
        cones,
        phi,
        order,
        components,
    })
}

/// The greedy rounding of one component and the split of a cone beyond
/// `max_index`: the cones `k_local`, the metric, its constraints and the steps.
/// With `batch`, candidates already at an allowed multiple of pi/2 when one of
/// them is taken are rounded together with it (see [`round_candidates`]).
struct Greedy {
    metric: Metric,
    constrained: Vec<bool>,
    rhs: Vec<f64>,
    k_local: Vec<i32>,
    order: Vec<RoundStep>,
    solved: bool,
    /// `sum A phi^2` of the metric at the end.
    energy: f64,
    /// What deserves a diagnostic.
    notes: Vec<String>,
    /// How far the greedy's cones exceeded `max_index` before the split (the
    /// last candidate of a closed component takes what Gauss-Bonnet leaves).
    excess: i32,
}

fn greedy(
    p: &LocalProblem,
    cfg: &RoundConfig,
    comp: u32,
    cand_local: &[bool],
    phi_start: &[f64],
    four_chi: i64,
    batch: bool,
) -> Result<Greedy, RoundError> {
    let n = p.n();
    let closed = p.interior.iter().all(|&b| b);
    let mut constrained: Vec<bool> = (0..n).map(|i| p.interior[i] && !cand_local[i]).collect();
    let mut rhs: Vec<f64> = p.curvature.iter().map(|k| -k).collect();
    // The first choice reads the flattening's metric, every later one the
    // metric's after its latest step.
    let mut kappa: Vec<f64> = p.curvature_of(phi_start);
    let mut metric = Metric::new(p, cfg.solver, comp, cand_local, phi_start.to_vec())?;
    let mut solved = false;
    let mut remaining: Vec<usize> = (0..n).filter(|&i| cand_local[i]).collect();
    let mut k_local = vec![0i32; n];
    let mut free_last: Option<usize> = None;
    let mut order = Vec::new();
    let mut notes = Vec::new();
    while !remaining.is_empty() {
        let (pos, &i) = remaining
            .iter()
            .enumerate()
            .min_by_key(|(_, &i)| (queue_key(kappa[i], None), i))
            .ok_or_else(|| RoundError::Internal("empty candidate queue".into()))?;
        let last = closed && remaining.len() == 1;
        // The last candidate of a closed component takes what Gauss-Bonnet leaves.
        let (k, dist) = if last {
            let k = (four_chi - k_local.iter().map(|&k| i64::from(k)).sum::<i64>()) as i32;
            (k, (kappa[i] - f64::from(k) * FRAC_PI_2).abs())
        } else {
            nearest_allowed(kappa[i], cfg.max_index)
        };
        let before = kappa[i];
        let v = p.global[i];
        if k.abs() >= 4 && !(last && cfg.max_index.is_some()) {
            return Err(RoundError::ConeTooLarge { vertex: v, k });
        }
        remaining.swap_remove(pos);
        if last {
            if dist > 1e-6 {
                notes.push(format!(
                    "the last candidate {v} has curvature {:.6} in the rounding's metric, {:.2e} from its index {k} \
                     (Gauss-Bonnet's); the solves lost accuracy (near-degenerate triangles?)",
                    kappa[i], dist
                ));
            }
            order.push(RoundStep {
                vertex: v,
                curvature: before,
                k,
                energy: metric.energy(p),
            });
            k_local[i] = k;
            free_last = Some(i);
            continue;
        }
        // Candidates already at an allowed multiple of pi/2 (the ones the
        // flattening froze there) are rounded together with this one when
        // it is one of them: one at a time, each re-solve would free the
        // others from the values the flattening's metric holds them at, and
        // the rest of the greedy would drift from that metric (the genus-80
        // plate: 648 candidates at +-pi/2, rounded one by one to 765 cones
        // with energy 1.2e8). A closed component keeps one for its last step.
        let mut group = vec![(i, k, before)];
        if batch && dist <= EXACT {
            let mut rest: Vec<usize> = remaining
                .iter()
                .copied()
                .filter(|&j| nearest_allowed(kappa[j], cfg.max_index).1 <= EXACT)
                .collect();
            rest.sort_unstable();
            if closed && rest.len() == remaining.len() {
                rest.pop();
            }
            for j in rest {
                group.push((j, nearest_allowed(kappa[j], cfg.max_index).0, kappa[j]));
            }
            remaining.retain(|j| !group.iter().any(|b| b.0 == *j));
        }
        for &(j, kj, _) in &group {
            constrained[j] = true;
            rhs[j] = f64::from(kj) * FRAC_PI_2 - p.curvature[j];
        }
        metric.resolve(p, &constrained, &rhs)?;
        kappa = metric.kappa().to_vec();
        solved = true;
        let energy = metric.energy(p);
        for (j, kj, kappa_j) in group {
            order.push(RoundStep {
                vertex: p.global[j],
                curvature: kappa_j,
                k: kj,
                energy,
            });
            k_local[j] = kj;
        }
    }
    // A cone beyond `max_index` (it can only be the last one of a closed
    // component, which takes what Gauss-Bonnet leaves) is split: one unit of
    // its index moves to a vertex two edges away, not next to any cone, with
    // the input curvature of the same sign as large as possible; where there
    // is no such vertex, to a neighbour that is not a cone, else to the cone
    // of the same sign with the smallest index while that evens them out.
    let excess = cfg
        .max_index
        .map_or(0, |max| k_local.iter().map(|k| (k.abs() - max).max(0)).sum::<i32>());
    if let Some(max) = cfg.max_index {
        while let Some(i) = (0..n)
            .filter(|&i| k_local[i].abs() > max)
            .max_by_key(|&i| (k_local[i].abs(), std::cmp::Reverse(i)))
        {
            let sign = k_local[i].signum();
            let near_cone = |w: usize| k_local[w] != 0 || p.neighbors(w).iter().any(|&x| k_local[x] != 0);
            let mut best: Option<usize> = None;
            for &j in p.neighbors(i) {
                for &w in p.neighbors(j) {
                    if w == i || p.neighbors(i).contains(&w) || !p.interior[w] || near_cone(w) {
                        continue;
                    }
                    let better = match best {
                        None => true,
                        Some(b) => {
                            (f64::from(sign) * p.curvature[w], std::cmp::Reverse(w))
                                .partial_cmp(&(f64::from(sign) * p.curvature[b], std::cmp::Reverse(b)))
                                == Some(std::cmp::Ordering::Greater)
                        }
                    };
                    if better {
                        best = Some(w);
                    }
                }
            }
            // No room two edges away (tiny meshes: on a tetrahedron every
            // vertex is a neighbour of every other): a neighbour that is not
            // a cone, else the cone of the same sign with the smallest index
            // while that evens the indices out.
            let best = best.or_else(|| {
                p.neighbors(i)
                    .iter()
                    .copied()
                    .filter(|&w| p.interior[w] && k_local[w] == 0)
                    .max_by(|&a, &b| {
                        (f64::from(sign) * p.curvature[a])
                            .total_cmp(&(f64::from(sign) * p.curvature[b]))
                            .then(b.cmp(&a))
                    })
            });
            // The step records the curvature of `to` before the move; the
            // last resort (a cone of the same sign) has always recorded it
            // after the move.
            let (to, record_before) = match best {
                Some(w) => (w, true),
                None => {
                    let j = (0..n)
                        .filter(|&j| j != i && k_local[j].signum() == sign && k_local[i].abs() >= k_local[j].abs() + 2)
                        .min_by_key(|&j| (k_local[j].abs(), j));
                    let Some(j) = j else { break };
                    (j, false)
                }
            };
            let before = kappa[to];
            k_local[i] -= sign;
            k_local[to] += sign;
            for x in [i, to] {
                if free_last != Some(x) {
                    constrained[x] = true;
                    rhs[x] = f64::from(k_local[x]) * FRAC_PI_2 - p.curvature[x];
                }
            }
            metric.resolve(p, &constrained, &rhs)?;
            kappa = metric.kappa().to_vec();
            solved = true;
            order.push(RoundStep {
                vertex: p.global[to],
                curvature: if record_before { before } else { kappa[to] },
                k: k_local[to],
                energy: metric.energy(p),
            });
        }
    }
    let energy = metric.energy(p);
    Ok(Greedy {
        metric,
        constrained,
        rhs,
        k_local,
        order,
        solved,
        energy,
        notes,
        excess,
    })
}

/// The conformal metric with exactly the given cones (all other interior
/// vertices flat), for imported cones: one solve per component. On a closed
/// component the cones must satisfy Gauss-Bonnet (`sum k = 4 chi`).
pub fn metric_for_cones(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    cones: &[(VertexId, i32)],
    cfg: &RoundConfig,
) -> Result<RoundedCones, RoundError> {
    let geom = Geometry::mollified(mesh, positions)?;
    let problems = problems(mesh, &geom)?;
    let topo = mesh.component_topology();
    let mut k_of = vec![0i32; mesh.n_vertices()];
    for &(v, k) in cones {
        if v.index() >= mesh.n_vertices() || mesh.is_boundary_vertex(v) {
            return Err(RoundError::BadCandidate {
                vertex: v,
                why: "not an interior vertex of the mesh",
            });
        }
        if k.abs() >= 4 {
            return Err(RoundError::ConeTooLarge { vertex: v, k });
        }
        if k_of[v.index()] != 0 || cones.iter().filter(|c| c.0 == v).count() > 1 {
            return Err(RoundError::BadCandidate {
                vertex: v,
                why: "listed twice",
            });
        }
        k_of[v.index()] = k;
    }
    let mut phi = VertexData::from_elem(0.0, mesh.n_vertices());
    let mut components = Vec::new();
    for (c, p) in problems.iter().enumerate() {
        let n = p.n();
        let closed = p.interior.iter().all(|&b| b);
        let four_chi = 4 * topo[c].euler_characteristic;
        let sum_k: i64 = p.global.iter().map(|v| i64::from(k_of[v.index()])).sum();
        if closed && sum_k != four_chi {
            return Err(RoundError::GaussBonnet {
                component: c as u32,
                chi: topo[c].euler_characteristic,
                sum_k,
            });
        }
        let mut constrained = p.interior.clone();
        if closed {
            // Gauss-Bonnet makes one constraint redundant: leave the first vertex free.
            constrained[0] = false;
        }
        let rhs: Vec<f64> = (0..n)
            .map(|i| f64::from(k_of[p.global[i].index()]) * FRAC_PI_2 - p.curvature[i])
            .collect();
        let lphi = if constrained.iter().any(|&b| b) {
            solve_step(p, cfg.solver, c as u32, &mut None, &constrained, &rhs)?.0
        } else {
            vec![0.0; n]
        };
        for (i, &v) in p.global.iter().enumerate() {
            phi[v] = lphi[i];
        }
        components.push(ComponentCones {
            n_cones: p.global.iter().filter(|v| k_of[v.index()] != 0).count(),
            sum_k,
            four_chi,
            n_boundary_loops: topo[c].n_boundary_loops,
            energy: energy(p, &lphi),
            relocation: None,
            relocation_notes: Vec::new(),
            rounding_notes: Vec::new(),
        });
    }
    let mut cones: Vec<(VertexId, i32)> = cones.iter().copied().filter(|c| c.1 != 0).collect();
    cones.sort_by_key(|c| c.0);
    Ok(RoundedCones {
        cones,
        phi,
        order: Vec::new(),
        components,
    })
}

/// A rounded generator loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopRounding {
    /// Holonomy angle before rounding.
    pub angle: f64,
    /// Rounded index.
    pub k: i32,
}

/// Which metric the loop holonomies were evaluated in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HolonomyMetric {
    /// Edge lengths `l_ij exp((phi_i + phi_j) / 2)` (the paper's choice).
    ScaledLengths,
    /// The scaled lengths violate the triangle inequality somewhere (strong
    /// cones on a coarse mesh): corner angles linearized in `phi`,
    /// `theta_i + cot(theta_k)/2 (phi_j - phi_i) + cot(theta_j)/2 (phi_k - phi_i)`,
    /// the first-order model under which the curvature is `K + L phi`.
    Linearized,
}

/// Rounds the holonomy of every generator loop in the metric `phi`. Uses the
/// scaled edge lengths when they form a valid metric, the linearized angles
/// otherwise (see [`HolonomyMetric`]).
pub fn round_loops(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    phi: &VertexData<f64>,
    generators: &[GeneratorLoop],
) -> Result<(Vec<LoopRounding>, HolonomyMetric), RoundError> {
    let geom = Geometry::mollified(mesh, positions)?;
    let lengths = scale_lengths(mesh, geom.edge_lengths(), phi);
    let (angles, metric) = match corner_angles_from_lengths(mesh, &lengths) {
        Ok(a) => (a, HolonomyMetric::ScaledLengths),
        Err(discrete_geometry::GeometryError::TriangleInequality { .. }) => (
            linearized_angles(mesh, geom.corner_angles(), phi),
            HolonomyMetric::Linearized,
        ),
        Err(e) => return Err(RoundError::Metric(e)),
    };
    let loops = generators
        .iter()
        .enumerate()
        .map(|(index, g)| {
            let a = chain_holonomy(mesh, &angles, &g.faces).map_err(|source| RoundError::Chain { index, source })?;
            let (k, _) = nearest_index(a);
            Ok(LoopRounding { angle: a, k })
        })
        .collect::<Result<Vec<_>, RoundError>>()?;
    Ok((loops, metric))
}

/// Corner angles to first order in `phi` (Springborn et al. 2008:
/// `d theta_i / d phi_j = cot(theta_k) / 2`, `d theta_i / d phi_i = -(cot theta_j + cot theta_k) / 2`).
fn linearized_angles(
    mesh: &ManifoldMesh,
    angles: &incflat_mesh::CornerData<f64>,
    phi: &VertexData<f64>,
) -> incflat_mesh::CornerData<f64> {
    let mut out = angles.clone();
    for f in mesh.face_ids() {
        let vs = mesh.face_vertices(f);
        for i in 0..3 {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            let c = |l: usize| incflat_mesh::CornerId::new(3 * f.index() + l);
            let cot = |l: usize| {
                let t = angles[c(l)];
                t.cos() / t.sin()
            };
            let (pi, pj, pk) = (phi[vs[i]], phi[vs[j]], phi[vs[k]]);
            out[c(i)] = angles[c(i)] + 0.5 * cot(k) * (pj - pi) + 0.5 * cot(j) * (pk - pi);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The linearized angles reproduce the linearized curvature `K + L phi` on
    /// every vertex ring: the holonomy model agrees with the rounding model.
    #[test]
    fn linearized_ring_holonomy_is_the_linearized_curvature() {
        let n = 6u32;
        let m = 5u32;
        let id = |i: u32, j: u32| (i % n) * m + (j % m);
        let mut faces = Vec::new();
        let mut pos = Vec::new();
        for i in 0..n {
            for j in 0..m {
                let (a, b) = (
                    std::f64::consts::TAU * f64::from(i) / f64::from(n),
                    std::f64::consts::TAU * f64::from(j) / f64::from(m),
                );
                let r = 1.0 + 0.4 * b.cos();
                pos.push([r * a.cos(), r * a.sin(), 0.4 * b.sin()]);
                faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        let mesh = ManifoldMesh::new((n * m) as usize, &faces).unwrap();
        let positions = VertexData::from_vec(pos);
        let geom = Geometry::new(&mesh, &positions).unwrap();
        let phi: VertexData<f64> = mesh.vertices().map(|v| 0.3 * (f64::from(v.0) * 0.7).sin()).collect();
        let lin = linearized_angles(&mesh, geom.corner_angles(), &phi);
        let w = geom.cotan_weights().unwrap();
        let lphi = discrete_geometry::apply_laplacian(&mesh, w, &phi);
        for v in mesh.vertices() {
            let ring: Vec<_> = mesh.outgoing(v).filter_map(|h| mesh.face(h)).collect();
            let a = chain_holonomy(&mesh, &lin, &ring).unwrap();
            let want = geom.vertex_curvatures()[v] + lphi[v];
            assert!((a - want).abs() < 1e-12, "{v}: {a} vs {want}");
        }
    }
}
