//! The energy of one fixed constraint set as a quadratic form of its
//! right-hand side, evaluated through one KKT factorization by sparse
//! forward substitutions.
//!
//! # The math
//! Fix the constraint set `C`. The minimizer of `phi^T D phi` subject to
//! `(L phi)_i = d_i` (`i` in `C`) is linear in `d`, so its energy is a
//! quadratic form `E(d) = d^T G d`. In the scaled KKT system of the
//! [solver docs](super), `M [u; mu] = w` with `w = [0; s d]` (`s` the row
//! scaling), the multiplier block of `M^{-1}` is `-(Bhat_C Bhat_C^T)^{-1}`, so
//!
//! ```text
//!     E(d) = u^T u = -w^T M^{-1} w = sum_k W_k y_k^2,
//!     y = Lf^{-1} P^T w,   W_k = -1 / Df_kk,        (M = P Lf Df Lf^T P^T)
//! ```
//!
//! `y` is linear in `d`: with `y_v` the image of `d = e_v` (a [`Column`]),
//! changing `d` by `q` at `b` and by `-q` at `a` changes `y` by
//! `q (y_b - y_a)` and the energy by exactly
//!
//! ```text
//!     2 q (<y_b, y> - <y_a, y>) + q^2 (|y_a|^2 + |y_b|^2 - 2 <y_a, y_b>),   <x, z> = sum_k W_k x_k z_k.
//! ```
//!
//! `y_v` is sparse: its forward substitution only touches the supernodes on
//! the elimination-tree path from `v`'s multiplier to the root, a small part
//! of the factor (on kitten, 53K vertices: 2.7K of 106K entries). `W` is
//! indefinite (`Df` has `+` pivots for `u`, `-` for `mu`), but the form it
//! defines on images of right-hand sides is positive definite.
//!
//! The factorization is used as is, without iterative refinement: callers
//! use this form to *choose* (cone moves, rounding order) and recompute their
//! final metric with the accuracy-checked [`super::ConstrainedSolver`].

use faer::sparse::SparseColMat;

use super::factor::{BatchScratch, BatchTable, KktFactor};
use super::kkt::Problem;
use super::{refine_loop, Refiner, Solution, SolveError, SolveStats, SolverOptions};

/// The image `y_v` of a unit right-hand side: nonzeros in increasing permuted
/// position.
#[derive(Clone, Debug, Default)]
pub struct Column {
    idx: Vec<u32>,
    val: Vec<f64>,
}

impl Column {
    /// Stored nonzeros.
    pub fn nnz(&self) -> usize {
        self.idx.len()
    }

    /// The stored nonzeros: (position in the factor's order, value).
    pub fn entries(&self) -> impl Iterator<Item = (u32, f64)> + '_ {
        self.idx.iter().copied().zip(self.val.iter().copied())
    }
}

/// Scratch of one sparse forward substitution (all zeros / `false` between uses).
struct Scratch {
    work: Vec<f64>,
    mark: Vec<bool>,
    reached: Vec<usize>,
}

impl Scratch {
    fn new(dim: usize, n_super: usize) -> Self {
        Self {
            work: vec![0.0; dim],
            mark: vec![false; n_super],
            reached: Vec::new(),
        }
    }
}

/// Right-hand sides per batched forward substitution.
const BATCH: usize = 32;

/// `E(d)` for one fixed constraint set (see the [module docs](self)).
pub struct EnergyForm {
    problem: Problem,
    factor: KktFactor,
    constrained: Vec<bool>,
    /// `W_k = -1 / Df_kk`, permuted order.
    weight: Vec<f64>,
    scratch: Scratch,
    batch: BatchScratch,
}

impl EnergyForm {
    /// Factors the KKT matrix of the constraint set `constrained` (only those
    /// vertices get multipliers). The caller contract of
    /// [`super::ConstrainedSolver`] applies: not every vertex is constrained.
    /// Fails if the factorization shows a pivot of the wrong sign or at the
    /// regularization threshold (then this unrefined form is not trusted).
    pub fn new(laplacian: &SparseColMat<usize, f64>, areas: &[f64], constrained: &[bool]) -> Result<Self, SolveError> {
        let problem = Problem::new(laplacian.as_ref(), areas, constrained)?;
        if problem.lam_vertex.len() == problem.n {
            return Err(SolveError::AllConstrained);
        }
        let mut factor = KktFactor::new(&problem)?;
        factor.factorize(&problem, constrained)?;
        if factor.suspicious_pivots > 0 {
            return Err(SolveError::Factorization(format!(
                "{} pivots of the wrong sign or at the regularization threshold",
                factor.suspicious_pivots
            )));
        }
        let weight: Vec<f64> = factor.diag().iter().map(|d| -1.0 / d).collect();
        if !weight.iter().all(|w| w.is_finite()) {
            return Err(SolveError::Factorization("a zero pivot".into()));
        }
        let (dim, ns) = (factor.dim, factor.n_super());
        Ok(Self {
            problem,
            factor,
            constrained: constrained.to_vec(),
            weight,
            scratch: Scratch::new(dim, ns),
            batch: BatchScratch::new(ns),
        })
    }

    /// Number of vertices.
    pub fn n(&self) -> usize {
        self.problem.n
    }

    /// The image `y_v` of `d = e_v` (empty for a vertex outside the constraint
    /// set), by the single sparse forward substitution.
    pub fn column(&mut self, v: usize) -> Column {
        let p = &self.problem;
        let Some(k) = p.lam_of(v) else {
            return Column::default();
        };
        let s = &mut self.scratch;
        let (idx, val, _) =
            self.factor
                .sparse_forward(&[(p.n + k, p.scale[v])], &mut s.work, &mut s.mark, &mut s.reached);
        Column { idx, val }
    }

    /// The images of `d = e_v` for every `v` of `vs`, in order, computed in
    /// batches of [`BATCH`] that read each factor column on their paths once
    /// (bit for bit the single columns).
    pub fn columns(&mut self, vs: &[usize]) -> Vec<Column> {
        let p = &self.problem;
        let mut out = Vec::with_capacity(vs.len());
        for chunk in vs.chunks(BATCH) {
            let rhs: Vec<[(usize, f64); 1]> = chunk
                .iter()
                .filter_map(|&v| p.lam_of(v).map(|k| [(p.n + k, p.scale[v])]))
                .collect();
            let refs: Vec<&[(usize, f64)]> = rhs.iter().map(|r| &r[..]).collect();
            let mut solved = self.factor.sparse_forward_batch(&refs, &mut self.batch).into_iter();
            for &v in chunk {
                out.push(match p.lam_of(v) {
                    Some(_) => solved.next().map(|(idx, val)| Column { idx, val }).unwrap_or_default(),
                    None => Column::default(),
                });
            }
        }
        out
    }

    /// The image `y` of a dense right-hand side `d` (read where constrained).
    pub fn image(&self, d: &[f64]) -> Vec<f64> {
        let p = &self.problem;
        let inv = self.factor.inv();
        let mut y = vec![0.0; self.factor.dim];
        for (k, &v) in p.lam_vertex.iter().enumerate() {
            y[inv[p.n + k]] = p.scale[v] * d[v];
        }
        self.factor.forward(&mut y);
        y
    }

    /// `<c, y>` for a dense `y`.
    pub fn dot(&self, c: &Column, y: &[f64]) -> f64 {
        c.idx
            .iter()
            .zip(&c.val)
            .map(|(&q, &x)| self.weight[q as usize] * x * y[q as usize])
            .sum()
    }

    /// `<c, c>`.
    pub fn norm2(&self, c: &Column) -> f64 {
        c.idx
            .iter()
            .zip(&c.val)
            .map(|(&q, &x)| self.weight[q as usize] * x * x)
            .sum()
    }

    /// `<a, b>` for two columns.
    pub fn cross(&self, a: &Column, b: &Column) -> f64 {
        let (mut i, mut j, mut acc) = (0, 0, 0.0);
        while i < a.idx.len() && j < b.idx.len() {
            match a.idx[i].cmp(&b.idx[j]) {
                std::cmp::Ordering::Less => i += 1,
                std::cmp::Ordering::Greater => j += 1,
                std::cmp::Ordering::Equal => {
                    acc += self.weight[a.idx[i] as usize] * a.val[i] * b.val[j];
                    i += 1;
                    j += 1;
                }
            }
        }
        acc
    }

    /// The Gram matrix `H_ab = <c_a, c_b>` of `cols` (row-major, symmetric).
    /// Each entry is `sum_q (W_q c_a[q]) c_b[q]` over `c_b`'s entries in order
    /// (bit for bit [`EnergyForm::cross`]). Blocks of [`BATCH`] columns `a`
    /// are tabulated weighted, batch-major on the union of their entries, so
    /// each entry of every `c_b` is looked up once per block and its products
    /// with the block's columns are one contiguous row (`O(m^2 nnz)` flops,
    /// `O(m nnz)` lookups per block).
    pub fn gram(&mut self, cols: &[Column]) -> Vec<f64> {
        let m = cols.len();
        let mut h = vec![0.0; m * m];
        let mut table = BatchTable::new(self.factor.dim);
        let mut acc: Vec<f64> = Vec::new();
        for a0 in (0..m).step_by(BATCH) {
            let a1 = (a0 + BATCH).min(m);
            let block: Vec<(&[u32], &[f64])> = cols[a0..a1].iter().map(|c| (&c.idx[..], &c.val[..])).collect();
            let weight = &self.weight;
            table.fill(&block, |q, x| weight[q] * x);
            for (b, cb) in cols[..a1].iter().enumerate() {
                // Only a >= b is needed: the block's columns from max(a0, b) on.
                let lo = b.max(a0) - a0;
                acc.clear();
                acc.resize(a1 - a0 - lo, -0.0);
                table.accumulate(&cb.idx, &cb.val, lo, &mut acc);
                for (r, &v) in acc.iter().enumerate() {
                    let a = a0 + lo + r;
                    h[a * m + b] = v;
                    h[b * m + a] = v;
                }
            }
        }
        h
    }

    /// `E = <y, y>` of an image.
    pub fn energy(&self, y: &[f64]) -> f64 {
        y.iter().zip(&self.weight).map(|(x, w)| w * x * x).sum()
    }

    /// `y += q c`.
    pub fn add(&self, y: &mut [f64], q: f64, c: &Column) {
        for (&k, &x) in c.idx.iter().zip(&c.val) {
            y[k as usize] += q * x;
        }
    }

    /// The accuracy-checked solve for the right-hand side `d` (read where
    /// constrained): this factorization plus iterative refinement against the
    /// exact system, with the accuracy contract of
    /// [`super::ConstrainedSolver::solve`] (default [`SolverOptions`]).
    pub fn solve(&self, d: &[f64]) -> Result<Solution, SolveError> {
        let p = &self.problem;
        let n = p.n;
        if d.len() != n {
            return Err(SolveError::Dimension {
                what: "rhs",
                expected: n,
                got: d.len(),
            });
        }
        let mut dmax: f64 = 0.0;
        for (i, &c) in self.constrained.iter().enumerate() {
            if c {
                if !d[i].is_finite() {
                    return Err(SolveError::NonFiniteInput("rhs"));
                }
                dmax = dmax.max(d[i].abs());
            }
        }
        let mut x = vec![0.0; self.factor.dim];
        for (k, &v) in p.lam_vertex.iter().enumerate() {
            x[n + k] = p.scale[v] * d[v];
        }
        self.factor.solve(&mut x);
        let mut stats = SolveStats::default();
        let opts = SolverOptions::default();
        let (phi, lambda, residual) = refine_loop(
            p,
            &self.constrained,
            d,
            x,
            Refiner::Factor(&self.factor),
            dmax.max(1.0),
            &opts,
            &mut stats,
        )?;
        Ok(Solution {
            phi,
            lambda,
            residual,
            stats,
        })
    }

    /// The minimizer `phi` whose right-hand side has the image `y` (one
    /// backward substitution; unrefined).
    pub fn phi(&self, y: &[f64]) -> Vec<f64> {
        let mut x = y.to_vec();
        self.factor.diag_solve(&mut x);
        self.factor.backward(&mut x);
        let inv = self.factor.inv();
        (0..self.problem.n)
            .map(|j| x[inv[j]] / self.problem.sqrt_a[j])
            .collect()
    }
}
