//! The constrained minimizer when few constrainable vertices are left free:
//! a small dense problem on their right-hand sides over one [`EnergyForm`].
//!
//! # The math
//! Take the energy form of *every* constrainable (interior) vertex's row; on
//! a closed component all but one vertex `p` that stays constrained (its row
//! is implied by `sum (L phi) = 0`). A free vertex `j` has an unknown
//! right-hand side `t_j = (L phi)_j`; the others have their fixed `d_i`. With
//! `y0` the image of the fixed part and `c_j` the column of free vertex `j`,
//! a choice of `t` has the energy `E(t) = <y0 + sum t_j c_j, y0 + sum t_j c_j>`,
//! and the constrained minimizer (free vertices unconstrained) is the `t`
//! that minimizes it:
//!
//! ```text
//!     H t = -b,    H_jk = <c_j, c_k>,   b_j = <c_j, y0>,
//! ```
//!
//! on a closed component subject to `sum_j t_j = -sum_i d_i` over the fixed
//! vertices (`p` included), which is `p`'s row. Constraining free vertex `j`
//! to `v` adds `v c_j` to `y0` and removes row and column `j` of `H^{-1}` by
//! the Schur complement `H^{-1}_{-j,-j} - H^{-1}_{-j,j} H^{-1}_{j,-j} / H^{-1}_{jj}`;
//! changing a fixed `d_i` adds its change times `c_i` to `y0`. After `m`
//! columns and one `m x m` inverse every re-solve costs `O(m^2 + m nnz)`
//! instead of a constrained solve of the whole mesh. The accurate metric at
//! the end is one refined solve on the same factorization
//! ([`FreeRhs::solve`]).
//!
//! Accuracy: `H` is a block of the inverse of a squared Laplacian, so two
//! adjacent free vertices make it ill-conditioned; callers use this where
//! the free vertices are few and mostly isolated (the end of flattening, the
//! rounding candidates) and check against the constrained solver in tests.

use faer::sparse::SparseColMat;

use super::energy::{Column, EnergyForm};
use super::{Solution, SolveError};

/// The free-right-hand-side problem (module docs).
pub struct FreeRhs {
    form: EnergyForm,
    closed: bool,
    /// Constrainable vertices with a fixed right-hand side (`p` included).
    fixed: Vec<bool>,
    /// Their right-hand sides.
    d: Vec<f64>,
    /// Free vertices (increasing), their columns and `H^{-1}` (row-major).
    free: Vec<usize>,
    cols: Vec<Column>,
    hinv: Vec<f64>,
    /// Image of the fixed right-hand side.
    y0: Vec<f64>,
    /// Optimal free right-hand sides and the energy.
    t: Vec<f64>,
    energy: f64,
}

/// Inverse of a small symmetric positive definite matrix (row-major), by
/// Cholesky; `None` if a pivot is not positive.
fn spd_inverse(h: &[f64], m: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; m * m];
    for i in 0..m {
        for j in 0..=i {
            let mut s = h[i * m + j];
            for k in 0..j {
                s -= l[i * m + k] * l[j * m + k];
            }
            if i == j {
                if !(s > 0.0 && s.is_finite()) {
                    return None;
                }
                l[i * m + i] = s.sqrt();
            } else {
                l[i * m + j] = s / l[j * m + j];
            }
        }
    }
    // inv = L^-T L^-1, column by column.
    let mut inv = vec![0.0; m * m];
    let mut x = vec![0.0; m];
    for c in 0..m {
        for i in 0..m {
            let mut s = if i == c { 1.0 } else { 0.0 };
            for k in 0..i {
                s -= l[i * m + k] * x[k];
            }
            x[i] = s / l[i * m + i];
        }
        for i in (0..m).rev() {
            let mut s = x[i];
            for k in i + 1..m {
                s -= l[k * m + i] * x[k];
            }
            x[i] = s / l[i * m + i];
        }
        for i in 0..m {
            inv[i * m + c] = x[i];
        }
    }
    Some(inv)
}

impl FreeRhs {
    /// The problem with `free` vertices (a subset of `constrainable`) free and
    /// every other constrainable vertex `i` fixed at `d[i]`. `pinned` (closed
    /// components: a vertex that is and stays fixed) has its row left out of
    /// the factorization; with boundary pass `None`.
    pub fn new(
        laplacian: &SparseColMat<usize, f64>,
        areas: &[f64],
        constrainable: &[bool],
        free: &[bool],
        d: &[f64],
        pinned: Option<usize>,
    ) -> Result<Self, SolveError> {
        let n = constrainable.len();
        for (what, got) in [("free", free.len()), ("rhs", d.len()), ("areas", areas.len())] {
            if got != n {
                return Err(SolveError::Dimension { what, expected: n, got });
            }
        }
        let fixed: Vec<bool> = (0..n).map(|i| constrainable[i] && !free[i]).collect();
        if let Some(q) = pinned {
            if q >= n || !fixed[q] {
                return Err(SolveError::NotConstrainable { vertex: q });
            }
        }
        let mut rows = fixed.clone();
        for i in (0..n).filter(|&i| free[i]) {
            if !constrainable[i] {
                return Err(SolveError::NotConstrainable { vertex: i });
            }
            rows[i] = true;
        }
        if let Some(q) = pinned {
            rows[q] = false;
        }
        let mut form = EnergyForm::new(laplacian, areas, &rows)?;
        let d: Vec<f64> = (0..n).map(|i| if fixed[i] { d[i] } else { 0.0 }).collect();
        if !d.iter().all(|x| x.is_finite()) {
            return Err(SolveError::NonFiniteInput("rhs"));
        }
        let free: Vec<usize> = (0..n).filter(|&i| free[i]).collect();
        let cols = form.columns(&free);
        let m = free.len();
        let h = form.gram(&cols);
        let hinv = spd_inverse(&h, m)
            .ok_or_else(|| SolveError::Factorization("the free vertices' matrix is not positive definite".into()))?;
        let y0 = form.image(&d);
        let mut f = Self {
            form,
            closed: pinned.is_some(),
            fixed,
            d,
            free,
            cols,
            hinv,
            y0,
            t: Vec::new(),
            energy: 0.0,
        };
        f.update()?;
        Ok(f)
    }

    /// Brings the problem to the constraint set `constrained` with right-hand
    /// side `rhs` (read where constrained) and re-solves. Free vertices may
    /// become constrained and fixed right-hand sides may change; a constrained
    /// vertex may not become free again.
    pub fn sync(&mut self, constrained: &[bool], rhs: &[f64]) -> Result<(), SolveError> {
        let n = self.fixed.len();
        if constrained.len() != n || rhs.len() != n {
            return Err(SolveError::Dimension {
                what: "constrained",
                expected: n,
                got: constrained.len().min(rhs.len()),
            });
        }
        let mut k = 0;
        while k < self.free.len() {
            let i = self.free[k];
            if constrained[i] {
                self.fix(k, rhs[i])?;
            } else {
                k += 1;
            }
        }
        for i in 0..n {
            if !self.fixed[i] {
                continue;
            }
            if !constrained[i] {
                return Err(SolveError::NotConstrainable { vertex: i });
            }
            if rhs[i] != self.d[i] {
                if !rhs[i].is_finite() {
                    return Err(SolveError::NonFiniteInput("rhs"));
                }
                let c = self.form.column(i);
                self.form.add(&mut self.y0, rhs[i] - self.d[i], &c);
                self.d[i] = rhs[i];
            }
        }
        self.update()
    }

    /// Fixes free vertex number `j` at right-hand side `v`.
    fn fix(&mut self, j: usize, v: f64) -> Result<(), SolveError> {
        if !v.is_finite() {
            return Err(SolveError::NonFiniteInput("rhs"));
        }
        let i = self.free[j];
        self.form.add(&mut self.y0, v, &self.cols[j]);
        let m = self.free.len();
        let pivot = self.hinv[j * m + j];
        let mut next = Vec::with_capacity((m - 1) * (m - 1));
        for a in (0..m).filter(|&a| a != j) {
            let fa = self.hinv[a * m + j] / pivot;
            for b in (0..m).filter(|&b| b != j) {
                next.push(self.hinv[a * m + b] - fa * self.hinv[j * m + b]);
            }
        }
        self.hinv = next;
        self.free.remove(j);
        self.cols.remove(j);
        self.fixed[i] = true;
        self.d[i] = v;
        Ok(())
    }

    /// The optimal free right-hand sides and the energy.
    fn update(&mut self) -> Result<(), SolveError> {
        let m = self.free.len();
        let b: Vec<f64> = self.cols.iter().map(|c| self.form.dot(c, &self.y0)).collect();
        let mut t: Vec<f64> = (0..m)
            .map(|a| -(0..m).map(|k| self.hinv[a * m + k] * b[k]).sum::<f64>())
            .collect();
        if self.closed && m > 0 {
            // sum t = -sum of the fixed right-hand sides (the pinned row).
            let tau: f64 = -(0..self.d.len())
                .filter(|&i| self.fixed[i])
                .map(|i| self.d[i])
                .sum::<f64>();
            let h: Vec<f64> = (0..m)
                .map(|a| (0..m).map(|k| self.hinv[a * m + k]).sum::<f64>())
                .collect();
            let nu = (tau - t.iter().sum::<f64>()) / h.iter().sum::<f64>();
            for (ta, ha) in t.iter_mut().zip(&h) {
                *ta += nu * ha;
            }
        }
        let mut y = self.y0.clone();
        for (c, &ta) in self.cols.iter().zip(&t) {
            self.form.add(&mut y, ta, c);
        }
        let e = self.form.energy(&y);
        if !(e.is_finite() && t.iter().all(|x| x.is_finite())) {
            return Err(SolveError::NonFiniteInput("free right-hand sides"));
        }
        self.t = t;
        self.energy = e;
        Ok(())
    }

    /// The free vertices (increasing).
    pub fn free(&self) -> &[usize] {
        &self.free
    }

    /// Their optimal right-hand sides `(L phi)_j`, in the order of [`FreeRhs::free`].
    pub fn free_rhs(&self) -> &[f64] {
        &self.t
    }

    /// The curvatures `K + L phi` of the current minimizer on constrainable
    /// vertices (`K + d` where fixed, `K + t` where free), written into
    /// `kappa`; other entries are left as they are.
    pub fn curvatures_into(&self, curvature: &[f64], kappa: &mut [f64]) {
        for (i, k) in kappa.iter_mut().enumerate() {
            if self.fixed[i] {
                *k = curvature[i] + self.d[i];
            }
        }
        for (&j, &t) in self.free.iter().zip(&self.t) {
            kappa[j] = curvature[j] + t;
        }
    }

    /// `sum A phi^2` of the current minimizer.
    pub fn energy(&self) -> f64 {
        self.energy
    }

    /// The right-hand side of every constrainable vertex: fixed ones and the
    /// optimal free ones.
    pub fn full_rhs(&self) -> Vec<f64> {
        let mut d = self.d.clone();
        for (&j, &t) in self.free.iter().zip(&self.t) {
            d[j] = t;
        }
        d
    }

    /// The accuracy-checked minimizer (refined solve of [`FreeRhs::full_rhs`]).
    pub fn solve(&self) -> Result<Solution, SolveError> {
        self.form.solve(&self.full_rhs())
    }

    /// The energy form of every constrainable row (all but the pinned one).
    pub fn form_mut(&mut self) -> &mut EnergyForm {
        &mut self.form
    }
}
