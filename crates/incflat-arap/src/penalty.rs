//! The inversion penalty of the flip repair and the fold-aware minimization,
//! and the step guard that keeps positive triangles positive.
//!
//! ARAP's energy is finite on inverted triangles, and at some cones (mostly of
//! index -1 at nearly flat vertices, whose fan of 5 to 7 triangles must open to
//! `5 pi/2`) its minimum inverts one triangle of the fan instead of opening all
//! of them: the cone's image, fixed by the seam translations, sits outside the
//! right sheet of its link. A local fix is impossible (the cone moves only with
//! its chain's translation), so the repair works on the whole seamless space:
//!
//! `F(x) = sum_f A_f [ 2 ((|alpha_f| - 1)^2 + |beta_f|^2) + mu max(0, delta - det J_f)^2 ]`,
//!
//! the ARAP energy plus a penalty on triangles whose `det J = |alpha|^2 - |beta|^2`
//! is below `delta`, minimized by L-BFGS over the reduced unknowns `x` with the
//! ARAP global matrix `H` as preconditioner (`H` is the Hessian of the ARAP
//! energy for fixed rotations, so the first step is the local-global step).
//! `mu` grows tenfold per round until no triangle is inverted.
//!
//! What the repair cannot change: a cone's angle sum. It is fixed modulo
//! `2 pi` by the seams and otherwise locally constant (moving a link vertex
//! changes two corner angles at the cone by opposite amounts), so a fan that
//! ARAP closed to the cone angle minus `2 pi` (for example `pi/2` instead of
//! `5 pi/2`, all triangles positive) stays closed; `metrics::folded_cones`
//! counts such cones.
//!
//! Gradients are complex: for a real function `f` of a complex `z` the gradient
//! is `df/d(re z) + i df/d(im z)`, and through a complex-linear map `z = c w`
//! it pulls back to `conj(c)` times it. `alpha` and `beta` are complex-linear
//! in the UV edge vectors, and the UVs in `x` (`u = P x`), so the gradient in
//! `x` is `P^H` of the per-wedge gradients.

use faer::c64;

use crate::energy::jacobian;
use crate::ArapProblem;

/// Penalty threshold on `det J` (maps near isometric have `det J` near 1).
pub(crate) const DELTA: f64 = 0.05;

/// The weight of the inversion penalty: `mu`, times each face's area but at
/// least `area_floor` (0: the plain area weights). A floor lets the penalty
/// lift slivers, whose tiny area would otherwise make it vanish.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Penalty {
    /// The weight `mu`.
    pub mu: f64,
    /// The least area a face's penalty is weighted with.
    pub area_floor: f64,
}

/// The objective and, if asked, its gradient in `x`.
pub(crate) fn objective(p: ArapProblem<'_>, x: &[c64], pen: Penalty, grad: Option<&mut Vec<c64>>) -> f64 {
    objective_parts(p, x, pen, grad).0
}

/// The objective, its ARAP part (bit for bit `objective(.., 0.0, ..)`: the
/// same terms summed in the same order) and, if asked, its gradient in `x`.
pub(crate) fn objective_parts(p: ArapProblem<'_>, x: &[c64], pen: Penalty, grad: Option<&mut Vec<c64>>) -> (f64, f64) {
    let ArapProblem { mesh, space, frames } = p;
    let mu = pen.mu;
    let uv = space.expand(x);
    let cw = space.cut().corner_wedge().as_slice();
    let want_grad = grad.is_some();
    let mut g_wedge = if want_grad {
        vec![c64::new(0.0, 0.0); space.n_wedges()]
    } else {
        Vec::new()
    };
    let mut total = 0.0;
    let mut arap_total = 0.0;
    for f in mesh.face_ids() {
        let fr = &frames[f];
        let b = 3 * f.index();
        let w = [cw[b] as usize, cw[b + 1] as usize, cw[b + 2] as usize];
        // alpha = c1 d1 + c2 d2, beta = b1 d1 + b2 d2 with d_j = u_j - u_0.
        let [c1, c2, b1, b2] = fr.coefficients();
        let (d1, d2) = (uv[w[1]] - uv[w[0]], uv[w[2]] - uv[w[0]]);
        let alpha = c1 * d1 + c2 * d2;
        let beta = b1 * d1 + b2 * d2;
        // |alpha| by sqrt, not hypot (a libm call): values are O(1), and this is the hot loop.
        let na = alpha.norm_sqr().sqrt();
        let det = alpha.norm_sqr() - beta.norm_sqr();
        let m = (DELTA - det).max(0.0);
        let a = fr.area;
        let ap = a.max(pen.area_floor);
        let arap = 2.0 * ((na - 1.0).powi(2) + beta.norm_sqr());
        // Bit for bit the unfloored sum when the floor does not apply.
        total += if ap == a {
            a * (arap + mu * m * m)
        } else {
            a * arap + ap * mu * m * m
        };
        // `arap + 0.0 * m * m` is `arap` exactly (`m` is finite or the map is
        // already non-finite), so this is the `mu = 0` objective's sum.
        arap_total += a * (arap + 0.0 * m * m);
        if want_grad {
            // d/dalpha of 2 (|alpha| - 1)^2 and of mu m^2 with m = delta - |alpha|^2 + |beta|^2.
            let unit = if na > 0.0 { alpha / na } else { c64::new(0.0, 0.0) };
            let g_alpha = unit * (4.0 * a * (na - 1.0)) - alpha * (4.0 * ap * mu * m);
            let g_beta = beta * (4.0 * a) + beta * (4.0 * ap * mu * m);
            let g1 = c1.conj() * g_alpha + b1.conj() * g_beta;
            let g2 = c2.conj() * g_alpha + b2.conj() * g_beta;
            g_wedge[w[1]] += g1;
            g_wedge[w[2]] += g2;
            g_wedge[w[0]] -= g1 + g2;
        }
    }
    if let Some(g) = grad {
        *g = space.project(&g_wedge);
    }
    (total, arap_total)
}

/// The largest step `t` along `d` from `x` before a triangle with `det J > 0`
/// at `x` reaches `det J = 0` (infinity if none does): `det J` is quadratic in
/// `t` per face.
pub fn max_step(p: ArapProblem<'_>, x: &[c64], d: &[c64]) -> f64 {
    max_step_margin(p, x, d, 0.0)
}

/// [`max_step`] with a margin: the step before a triangle with `det J > 0`
/// reaches `det J = min(margin, det_0 / 2)` (`margin = 0`: [`max_step`] bit
/// for bit), so no triangle is pushed to round-off level, where the next
/// step could flip it unguarded.
pub fn max_step_margin(p: ArapProblem<'_>, x: &[c64], d: &[c64], margin: f64) -> f64 {
    let ArapProblem { mesh, space, frames } = p;
    let (uv, du) = (space.expand(x), space.expand(d));
    let cw = space.cut().corner_wedge().as_slice();
    let mut t_max = f64::INFINITY;
    for f in mesh.face_ids() {
        let fr = &frames[f];
        let b = 3 * f.index();
        let w = [cw[b] as usize, cw[b + 1] as usize, cw[b + 2] as usize];
        let u = [uv[w[0]], uv[w[1]], uv[w[2]]];
        let v = [du[w[0]], du[w[1]], du[w[2]]];
        let (a0, b0) = jacobian(fr, u);
        let (a1, b1) = jacobian(fr, v);
        // det(t) = c0 + c1 t + c2 t^2.
        let det0 = a0.norm_sqr() - b0.norm_sqr();
        if det0.is_nan() || det0 <= 0.0 {
            continue;
        }
        // Roots of det(t) - level.
        let c0 = if margin > 0.0 {
            det0 - margin.min(0.5 * det0)
        } else {
            det0
        };
        let c1 = 2.0 * ((a0.conj() * a1).re - (b0.conj() * b1).re);
        let c2 = a1.norm_sqr() - b1.norm_sqr();
        // Smallest positive root.
        let root = if c2.abs() <= 1e-14 * (c1.abs() + c0) {
            if c1 < 0.0 {
                -c0 / c1
            } else {
                f64::INFINITY
            }
        } else {
            let disc = c1 * c1 - 4.0 * c2 * c0;
            if disc < 0.0 {
                f64::INFINITY
            } else {
                let sq = disc.sqrt();
                // Stable roots.
                let qq = -0.5 * (c1 + c1.signum() * sq);
                let r = [qq / c2, if qq != 0.0 { c0 / qq } else { f64::INFINITY }];
                r.into_iter().filter(|&t| t > 0.0).fold(f64::INFINITY, f64::min)
            }
        };
        t_max = t_max.min(root);
    }
    t_max
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::lbfgs::re_dot;
    use crate::seamless::SeamlessSpace;
    use incflat_mesh::{ManifoldMesh, VertexData};

    /// The gradient matches central differences of the objective, with the
    /// penalty active (some triangles inverted).
    #[test]
    fn gradient_matches_finite_differences() {
        let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join("disk.obj")).unwrap();
        let c = mesh_io::clean(&read.raw, &mesh_io::CleanOptions::default()).unwrap();
        let (m, p) = (c.mesh, VertexData::from_vec(c.positions));
        let space = SeamlessSpace::without_seams(&m);
        let frames = crate::energy::frames(&m, &p).unwrap();
        // A deterministic pseudo-random map, far from isometric.
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let x: Vec<c64> = space
            .unknowns()
            .iter()
            .map(|u| match u {
                crate::seamless::Unknown::Vertex(v) => {
                    let q = p[*v];
                    c64::new(q[0] + 0.3 * rnd(), q[1] + 0.3 * rnd())
                }
                crate::seamless::Unknown::Translation(_) => c64::new(rnd(), rnd()),
            })
            .collect();
        let mu = 7.0;
        let mut g = Vec::new();
        let p = ArapProblem {
            mesh: &m,
            space: &space,
            frames: &frames,
        };
        let pen = Penalty { mu, area_floor: 0.0 };
        let f0 = objective(p, &x, pen, Some(&mut g));
        assert!(f0 > 0.0);
        let d: Vec<c64> = (0..x.len()).map(|_| c64::new(rnd(), rnd())).collect();
        let h = 1e-6;
        let plus: Vec<c64> = x.iter().zip(&d).map(|(a, b)| a + b * h).collect();
        let minus: Vec<c64> = x.iter().zip(&d).map(|(a, b)| a - b * h).collect();
        let fd = (objective(p, &plus, pen, None) - objective(p, &minus, pen, None)) / (2.0 * h);
        let an = re_dot(&g, &d);
        assert!(
            (fd - an).abs() < 1e-5 * an.abs().max(1.0),
            "finite difference {fd} vs gradient {an}"
        );
    }

    /// `max_step` finds where a shrinking triangle degenerates.
    #[test]
    fn max_step_stops_at_the_degenerate_triangle() {
        let m = ManifoldMesh::new(3, &[[0u32, 1, 2]]).unwrap();
        let p: VertexData<[f64; 3]> = VertexData::from_vec(vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
        let space = SeamlessSpace::without_seams(&m);
        let frames = crate::energy::frames(&m, &p).unwrap();
        // Moving the apex (0, 1) straight down by 2 t flattens it at t = 1/2.
        let x: Vec<c64> = space
            .unknowns()
            .iter()
            .map(|u| match u {
                crate::seamless::Unknown::Vertex(v) => c64::new(p[*v][0], p[*v][1]),
                crate::seamless::Unknown::Translation(_) => c64::new(0.0, 0.0),
            })
            .collect();
        let d: Vec<c64> = space
            .unknowns()
            .iter()
            .map(|u| match u {
                crate::seamless::Unknown::Vertex(v) if v.index() == 2 => c64::new(0.0, -2.0),
                _ => c64::new(0.0, 0.0),
            })
            .collect();
        let p = ArapProblem {
            mesh: &m,
            space: &space,
            frames: &frames,
        };
        let t = max_step(p, &x, &d);
        assert!((t - 0.5).abs() < 1e-12, "{t}");
        let back: Vec<c64> = d.iter().map(|v| -v).collect();
        assert_eq!(max_step(p, &x, &back), f64::INFINITY);
    }
}
