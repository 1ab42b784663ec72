//! Greedy rounding of the integer variables (Bommes, Zimmer, Kobbelt 2009).
//!
//! # The relaxed problem
//! Over `y = (x_t, d)`: minimize `y^H A y - 2 Re(ghat^H y)` with
//! `A = blkdiag(S, eps I)` and `ghat = (s g, 0)` (the reduced energy of
//! [`crate::reduced`]; the energy does not see the global translations `d`,
//! so a tiny `eps` makes `A` definite without moving the minimum of the other
//! unknowns), subject to `B_F y = z_F`: the basis conditions fixed so far, at
//! their Gaussian integers.
//!
//! With `W = B A^-1 B^H` and `v0 = B A^-1 ghat`, the multipliers solve
//! `W_FF lambda = v0_F - z_F`, the minimizer is `y = A^-1 (ghat - B_F^H lambda)`,
//! and the values of all basis conditions are `B y = v0 - W_{:,F} lambda`.
//! Keeping `W_FF = L L^H` (Cholesky, one row per fixed condition),
//! `G = W_{:,F} L^-H` and `q = L^-1 (v0_F - z_F)`, the values are
//! `v0 - G q`, and fixing one more condition `j` appends the column
//! `(W_{:,j} - G l) / delta` to `G` with `l = conj(G_j,:)` and
//! `delta^2 = W_jj - |l|^2`: a step costs `O(n |F|)`.
//!
//! # The greedy choice
//! Each step fixes the free variable nearest to `Z[i]` (its largest
//! coordinate distance, quantized to 1e-9 so round-off cannot reorder near
//! ties; ties by basis order), to the nearest Gaussian integer.
//!
//! # Local search and the exact solution
//! With every variable fixed, the energy above the relaxed minimum is
//! `(v0 - z)^H W^-1 (v0 - z)`; unit moves of single integers (`+-1`, `+-i`,
//! `+-1 +-i`) are taken while they lower it. Then `y = A^-1 ghat - M W^-1 (v0 - z)`,
//! and because `eps` makes that solve ill-conditioned in the `d` directions,
//! `y` is projected onto `B y = z` by least-norm corrections, so every
//! condition holds to round-off (1e-13 on the paper's meshes).
//!
//! # Offsets
//! The energy does not see the global translations, so the relaxed solution
//! may be centred at any `d`; [`Rounder::round`] takes the centre as an
//! offset, and a failed attempt retries with the grid shifted by half a unit.

use faer::linalg::solvers::Solve;
use faer::{c64, Mat, Side};

use crate::lattice::Lattice;
use crate::reduced::Reduced;
use crate::GridError;

/// One rounding decision.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// The integer variable (index into the lattice's basis).
    pub variable: usize,
    /// Its relaxed value just before.
    pub relaxed: c64,
    /// The Gaussian integer it was fixed to.
    pub rounded: (i64, i64),
}

/// The rounded solution.
#[derive(Clone, Debug)]
pub struct Rounded {
    /// `y = (x_t, d)`.
    pub y: Vec<c64>,
    /// The decisions in order (`rounded`: the final integer, after the local search).
    pub steps: Vec<Step>,
    /// Unit moves of the local search after the greedy rounding.
    pub moves: usize,
}

/// The dense pieces that do not depend on the scale.
pub struct Rounder {
    /// `A^-1` applied: `M = A^-1 B^H` (`n x nb`).
    m: Mat<c64>,
    /// `W = B A^-1 B^H`.
    w: Mat<c64>,
    /// `A^-1 ghat_1` (scale 1).
    y0: Vec<c64>,
}

impl Rounder {
    /// Factorizes `A` and forms `M`, `W` and `A^-1 ghat` (scale 1).
    pub fn new(lat: &Lattice, red: &Reduced) -> Result<Self, GridError> {
        let (n, n_t, nb) = (lat.dim(), lat.n_t, lat.basis.len());
        let mut a = Mat::<c64>::zeros(n, n);
        let mut trace = 0.0;
        for i in 0..n_t {
            for j in 0..n_t {
                a[(i, j)] = red.s[(i, j)];
            }
            trace += red.s[(i, i)].re;
        }
        let eps = 1e-9 * if n_t > 0 { trace / n_t as f64 } else { 1.0 }.max(1e-300);
        for i in n_t..n {
            a[(i, i)] = c64::new(eps, 0.0);
        }
        let llt = a
            .llt(Side::Lower)
            .map_err(|e| GridError::Numerical(format!("the reduced energy is not positive definite: {e:?}")))?;
        // B^H as columns, then M = A^-1 B^H.
        let mut bh = Mat::<c64>::zeros(n, nb);
        for (c, bi) in lat.basis.iter().enumerate() {
            for (k, v) in bi.row.iter().enumerate() {
                bh[(k, c)] = v.conj();
            }
        }
        let m = llt.solve(&bh);
        let mut w = Mat::<c64>::zeros(nb, nb);
        for r in 0..nb {
            let row = &lat.basis[r].row;
            for c in 0..nb {
                w[(r, c)] = (0..n).map(|k| row[k] * m[(k, c)]).sum();
            }
        }
        let mut ghat = Mat::<c64>::zeros(n, 1);
        for i in 0..n_t {
            ghat[(i, 0)] = red.g[i];
        }
        let y0m = llt.solve(&ghat);
        let y0: Vec<c64> = (0..n).map(|i| y0m[(i, 0)]).collect();
        Ok(Rounder { m, w, y0 })
    }

    /// `W^-1` (dense).
    fn w_inverse(&self) -> Result<Mat<c64>, GridError> {
        let nb = self.w.nrows();
        let llt = self
            .w
            .llt(Side::Lower)
            .map_err(|e| GridError::Numerical(format!("the conditions' Gram matrix is not definite: {e:?}")))?;
        Ok(llt.solve(Mat::<c64>::identity(nb, nb)))
    }

    /// The relaxed solution at `scale` (no condition fixed).
    pub fn relaxed(&self, scale: f64) -> Vec<c64> {
        self.y0.iter().map(|v| v * scale).collect()
    }

    /// The relaxed solution at `scale` with the global translations centred
    /// at `offset` (the energy does not see them, so every offset is a
    /// minimizer; different offsets round differently).
    fn start(&self, lat: &Lattice, scale: f64, offset: c64) -> Vec<c64> {
        let mut y: Vec<c64> = self.y0.iter().map(|v| v * scale).collect();
        for d in &mut y[lat.n_t..] {
            *d += offset;
        }
        y
    }

    /// Greedy rounding at `scale`, from the relaxed solution whose global
    /// translations are centred at `offset` (see [`Rounder::start`]).
    pub fn round(&self, lat: &Lattice, scale: f64, offset: c64) -> Result<Rounded, GridError> {
        let nb = lat.basis.len();
        let n = lat.dim();
        let y_start = self.start(lat, scale, offset);
        let v0: Vec<c64> = lat
            .basis
            .iter()
            .map(|b| b.row.iter().zip(&y_start).map(|(r, y)| r * y).sum())
            .collect();
        let mut val = v0.clone();
        let mut fixed = vec![false; nb];
        let mut order: Vec<usize> = Vec::with_capacity(nb);
        let mut z: Vec<c64> = Vec::with_capacity(nb);
        // G (nb x |F|) as columns, and q.
        let mut g_cols: Vec<Vec<c64>> = Vec::with_capacity(nb);
        let mut q: Vec<c64> = Vec::with_capacity(nb);
        let mut steps = Vec::with_capacity(nb);
        for _ in 0..nb {
            let mut best: Option<(u64, usize)> = None;
            for j in (0..nb).filter(|&j| !fixed[j]) {
                let v = val[j];
                let d = (v.re - v.re.round()).abs().max((v.im - v.im.round()).abs());
                let key = (d * 1e9).floor() as u64;
                if best.is_none_or(|(bk, _)| key < bk) {
                    best = Some((key, j));
                }
            }
            let Some((_, j)) = best else { break };
            let zj = c64::new(val[j].re.round(), val[j].im.round());
            steps.push(Step {
                variable: j,
                relaxed: val[j],
                rounded: (zj.re as i64, zj.im as i64),
            });
            // l = conj(G_j,:), delta^2 = W_jj - |l|^2.
            let l: Vec<c64> = g_cols.iter().map(|c| c[j].conj()).collect();
            let d2 = self.w[(j, j)].re - l.iter().map(|x| x.norm_sqr()).sum::<f64>();
            let floor = 1e-14 * self.w[(j, j)].re.abs().max(1e-300);
            if d2.is_nan() || d2 <= floor {
                return Err(GridError::Internal(format!(
                    "basis condition {j} became dependent during the rounding (pivot {d2:e})"
                )));
            }
            let delta = d2.sqrt();
            let mut col: Vec<c64> = (0..nb).map(|r| self.w[(r, j)]).collect();
            for (c, lc) in g_cols.iter().zip(&l) {
                for (x, gc) in col.iter_mut().zip(c) {
                    *x -= gc * lc;
                }
            }
            for x in &mut col {
                *x /= delta;
            }
            let r = v0[j] - zj;
            let qj = (r - l.iter().zip(&q).map(|(a, b)| a.conj() * b).sum::<c64>()) / delta;
            for (vr, cr) in val.iter_mut().zip(&col) {
                *vr -= cr * qj;
            }
            g_cols.push(col);
            q.push(qj);
            fixed[j] = true;
            order.push(j);
            z.push(zj);
        }
        // Local search on the integers: the energy above the relaxed minimum is
        // (v0 - z)^H W^-1 (v0 - z); move single integers by a unit while it drops.
        let mut zb = vec![c64::new(0.0, 0.0); nb];
        for (&jj, &zz) in order.iter().zip(&z) {
            zb[jj] = zz;
        }
        let winv = self.w_inverse()?;
        let moves = local_search(&winv, &v0, &mut zb);
        // lambda = W^-1 (v0 - z), y = scale y0 - M lambda, projected exactly.
        let e: Vec<c64> = v0.iter().zip(&zb).map(|(a, b)| a - b).collect();
        let mut y = y_start;
        for c in 0..nb {
            let lambda: c64 = (0..nb).map(|r| winv[(c, r)] * e[r]).sum();
            for (k, yk) in y.iter_mut().enumerate().take(n) {
                *yk -= self.m[(k, c)] * lambda;
            }
        }
        let all: Vec<usize> = (0..nb).collect();
        project(lat, &all, &zb, &mut y)?;
        for st in &mut steps {
            st.rounded = (zb[st.variable].re as i64, zb[st.variable].im as i64);
        }
        Ok(Rounded { y, steps, moves })
    }
}

/// Coordinate descent over `Z[i]^nb` on `(v0 - z)^H W^-1 (v0 - z)`: per
/// sweep, every integer takes its best unit move (`+-1`, `+-i`, `+-1 +-i`)
/// when that lowers the energy by more than round-off; at most 50 sweeps.
/// Returns the number of moves.
fn local_search(winv: &Mat<c64>, v0: &[c64], z: &mut [c64]) -> usize {
    let nb = z.len();
    let mut e: Vec<c64> = v0.iter().zip(z.iter()).map(|(a, b)| a - b).collect();
    let mut pe: Vec<c64> = (0..nb).map(|r| (0..nb).map(|c| winv[(r, c)] * e[c]).sum()).collect();
    let mut energy: f64 = e.iter().zip(&pe).map(|(a, b)| (a.conj() * b).re).sum();
    let deltas = [
        c64::new(1.0, 0.0),
        c64::new(-1.0, 0.0),
        c64::new(0.0, 1.0),
        c64::new(0.0, -1.0),
        c64::new(1.0, 1.0),
        c64::new(1.0, -1.0),
        c64::new(-1.0, 1.0),
        c64::new(-1.0, -1.0),
    ];
    let mut moves = 0;
    for _ in 0..50 {
        let mut changed = false;
        for j in 0..nb {
            let mut best: Option<(f64, c64)> = None;
            for &d in &deltas {
                // e_j -> e_j - d: dE = -2 Re(conj(d) (P e)_j) + |d|^2 P_jj.
                let de = -2.0 * (d.conj() * pe[j]).re + d.norm_sqr() * winv[(j, j)].re;
                if de < -1e-12 * (1.0 + energy.abs()) && best.is_none_or(|(b, _)| de < b) {
                    best = Some((de, d));
                }
            }
            if let Some((de, d)) = best {
                z[j] += d;
                e[j] -= d;
                for (r, p) in pe.iter_mut().enumerate() {
                    *p -= winv[(r, j)] * d;
                }
                energy += de;
                moves += 1;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    moves
}

/// Moves `y` by the least-norm correction onto `B_F y = z_F` (twice, which
/// leaves round-off): `y += B_F^H (B_F B_F^H)^-1 (z_F - B_F y)`.
fn project(lat: &Lattice, order: &[usize], z: &[c64], y: &mut [c64]) -> Result<(), GridError> {
    let f = order.len();
    if f == 0 {
        return Ok(());
    }
    let rows: Vec<&[c64]> = order.iter().map(|&j| lat.basis[j].row.as_slice()).collect();
    let mut bbh = Mat::<c64>::zeros(f, f);
    for a in 0..f {
        for b in 0..f {
            bbh[(a, b)] = rows[a].iter().zip(rows[b]).map(|(p, q)| p * q.conj()).sum();
        }
    }
    let llt = bbh
        .llt(Side::Lower)
        .map_err(|e| GridError::Internal(format!("the fixed conditions are dependent: {e:?}")))?;
    for _ in 0..2 {
        let mut r = Mat::<c64>::zeros(f, 1);
        for a in 0..f {
            r[(a, 0)] = z[a] - rows[a].iter().zip(y.iter()).map(|(p, q)| p * q).sum::<c64>();
        }
        let c = llt.solve(&r);
        for a in 0..f {
            for (yk, p) in y.iter_mut().zip(rows[a]) {
                *yk += p.conj() * c[(a, 0)];
            }
        }
    }
    Ok(())
}
