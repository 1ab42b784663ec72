//! The fixed-pattern full-size KKT matrix, its interleaved ordering, its
//! supernodal `LDL^T` factorization and the hand-written sparse triangular
//! solves over that factor (faer exposes the supernodal storage but only
//! dense-right-hand-side solves).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Par, Side};

use super::problem::Problem;
use super::SolveError;

/// Supernodal structure copied out of faer's symbolic factor (so that the
/// sparse solves below do not depend on faer's enum layout).
struct Supernodes {
    /// First column of each supernode, plus the end (`len = n_super + 1`).
    begin: Vec<usize>,
    /// Offset of each supernode's value block in the value array (`len = n_super + 1`).
    val_ptr: Vec<usize>,
    /// Off-diagonal row pattern of each supernode: `pattern[pat_ptr[s]..pat_ptr[s + 1]]`.
    pat_ptr: Vec<usize>,
    pattern: Vec<usize>,
    /// Parent supernode in the supernodal elimination tree (`usize::MAX` at a root).
    parent: Vec<usize>,
    /// Supernode containing each (permuted) column.
    col_to_sn: Vec<usize>,
    /// Flops of a sparse forward solve along the path from `s` to its root.
    path_flops: Vec<f64>,
    /// Number of factor rows (= length of the solution) on the path from `s` to its root.
    path_len: Vec<usize>,
}

/// Scratch of [`KktFactor::sparse_forward_batch`] (`off` all `usize::MAX` between uses).
pub(super) struct BatchScratch {
    off: Vec<usize>,
    reached: Vec<usize>,
    x: Vec<f64>,
    tmp: Vec<f64>,
}

impl BatchScratch {
    pub(super) fn new(n_super: usize) -> Self {
        Self {
            off: vec![usize::MAX; n_super],
            reached: Vec::new(),
            x: Vec::new(),
            tmp: Vec::new(),
        }
    }
}

impl Supernodes {
    fn n_super(&self) -> usize {
        self.begin.len() - 1
    }
}

/// The full-size KKT system in *scaled* coordinates (see the module docs of
/// [`crate::solver`]): unknowns `u = sqrt(a) phi` (`n` of them) then one `mu`
/// per constrainable vertex. Only the lower triangle is stored:
/// column `phi_j` holds the diagonal `1` and the entries `bhat_ij` of the
/// constrainable rows `i` adjacent to `j` (zero when `i` is not constrained);
/// column `mu_k` holds only its diagonal (`-1` when free, `0` when constrained).
pub(super) struct KktFactor {
    /// Total number of unknowns `n + m`.
    pub(super) dim: usize,
    pattern: SymbolicSparseColMat<usize>,
    values: Vec<f64>,
    symbolic: SymbolicCholesky<usize>,
    /// The numeric factor values (faer's supernodal layout).
    factor: Vec<f64>,
    /// `D` of the factorization, in permuted order.
    diag: Vec<f64>,
    /// Permutation: `fwd[p]` is the original unknown at permuted position `p`.
    fwd: Vec<usize>,
    /// Inverse permutation.
    inv: Vec<usize>,
    /// Expected pivot sign in permuted order (+1 for `phi`, -1 for `mu`).
    signs_perm: Vec<i8>,
    /// Expected pivot sign in original order (what faer takes).
    signs: Vec<i8>,
    sn: Supernodes,
    mem: MemBuffer,
    /// Estimated flops of one numeric factorization.
    pub(super) factor_flops: f64,
    /// Number of stored factor values.
    pub(super) factor_len: usize,
    /// Whether a numeric factorization is present.
    pub(super) factored: bool,
    /// Pivots of the last factorization that were not of the expected sign or
    /// were below the regularization threshold.
    pub(super) suspicious_pivots: usize,
}

const REG_EPSILON: f64 = 1e-13;
const REG_DELTA: f64 = 1e-10;

impl KktFactor {
    /// Builds the pattern, the interleaved ordering and the symbolic analysis.
    pub(super) fn new(p: &Problem) -> Result<Self, SolveError> {
        let n = p.n;
        let m = p.lam_vertex.len();
        let dim = n + m;
        // Lower-triangle pattern in original order.
        let mut col_ptr = Vec::with_capacity(dim + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0usize);
        for j in 0..n {
            row_idx.push(j);
            for &i in p.lap.rows(j) {
                if let Some(k) = p.lam_of(i) {
                    row_idx.push(n + k);
                }
            }
            col_ptr.push(row_idx.len());
        }
        for k in 0..m {
            row_idx.push(n + k);
            col_ptr.push(row_idx.len());
        }
        let nnz = row_idx.len();
        let pattern = SymbolicSparseColMat::new_checked(dim, dim, col_ptr, None, row_idx);

        // Fill-reducing ordering of L's pattern (AMD through a symbolic Cholesky of L).
        let lap_sym = p.lap.symbolic();
        let l_symbolic = factorize_symbolic_cholesky(
            lap_sym.as_ref(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| SolveError::Factorization(format!("symbolic analysis of L: {e:?}")))?;
        let amd: Vec<usize> = match l_symbolic.perm() {
            Some(perm) => perm.arrays().0.to_vec(),
            None => (0..n).collect(),
        };
        // Interleave: phi_v immediately followed by lam_v.
        let mut fwd = Vec::with_capacity(dim);
        for &v in &amd {
            fwd.push(v);
            if let Some(k) = p.lam_of(v) {
                fwd.push(n + k);
            }
        }
        let mut inv = vec![0usize; dim];
        for (q, &o) in fwd.iter().enumerate() {
            inv[o] = q;
        }
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let perm = PermRef::new_checked(&fwd, &inv, dim);
        let symbolic =
            factorize_symbolic_cholesky(pattern.as_ref(), Side::Lower, SymmetricOrdering::Custom(perm), params)
                .map_err(|e| SolveError::Factorization(format!("symbolic analysis of the KKT matrix: {e:?}")))?;
        // faer keeps a custom permutation as given; read it back to be safe.
        let (fwd, inv) = match symbolic.perm() {
            Some(perm) => (perm.arrays().0.to_vec(), perm.arrays().1.to_vec()),
            None => ((0..dim).collect(), (0..dim).collect()),
        };
        let sn = match symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => {
                let ns = s.n_supernodes();
                let mut begin = s.supernode_begin().to_vec();
                begin.push(dim);
                let mut val_ptr = s.col_ptr_for_val()[..=ns].to_vec();
                if val_ptr.is_empty() {
                    val_ptr.push(0);
                }
                let mut pat_ptr = Vec::with_capacity(ns + 1);
                let mut pat = Vec::new();
                pat_ptr.push(0);
                for k in 0..ns {
                    pat.extend_from_slice(s.supernode(k).pattern());
                    pat_ptr.push(pat.len());
                }
                let mut col_to_sn = vec![0usize; dim];
                for k in 0..ns {
                    for c in begin[k]..begin[k + 1] {
                        col_to_sn[c] = k;
                    }
                }
                let mut parent = vec![usize::MAX; ns];
                for k in 0..ns {
                    if pat_ptr[k + 1] > pat_ptr[k] {
                        parent[k] = col_to_sn[pat[pat_ptr[k]]];
                    }
                }
                Supernodes {
                    begin,
                    val_ptr,
                    pat_ptr,
                    pattern: pat,
                    parent,
                    col_to_sn,
                    path_flops: Vec::new(),
                    path_len: Vec::new(),
                }
            }
            SymbolicCholeskyRaw::Simplicial(_) => {
                return Err(SolveError::Factorization(
                    "faer returned a simplicial factor although supernodal was forced".into(),
                ))
            }
        };
        let mut sn = sn;
        let ns = sn.n_super();
        let mut factor_flops = 0.0;
        let mut path_flops = vec![0.0; ns];
        let mut path_len = vec![0usize; ns];
        for s in (0..ns).rev() {
            let c = (sn.begin[s + 1] - sn.begin[s]) as f64;
            let pl = (sn.pat_ptr[s + 1] - sn.pat_ptr[s]) as f64;
            factor_flops += c * c * c / 3.0 + c * c * pl + c * pl * pl;
            let own = c * (c - 1.0) / 2.0 + c * pl;
            let (pf, plen) = match sn.parent[s] {
                usize::MAX => (0.0, 0),
                q => (path_flops[q], path_len[q]),
            };
            path_flops[s] = own + pf;
            path_len[s] = sn.begin[s + 1] - sn.begin[s] + plen;
        }
        sn.path_flops = path_flops;
        sn.path_len = path_len;

        let mut signs = vec![1i8; dim];
        for s in signs.iter_mut().skip(n) {
            *s = -1;
        }
        let signs_perm = fwd.iter().map(|&o| signs[o]).collect();
        let req = symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default());
        let mem = MemBuffer::try_new(req).map_err(|_| SolveError::OutOfMemory)?;
        let factor_len = symbolic.len_val();
        Ok(Self {
            dim,
            pattern,
            values: vec![0.0; nnz],
            factor: vec![0.0; factor_len],
            diag: vec![0.0; dim],
            symbolic,
            fwd,
            inv,
            signs_perm,
            signs,
            sn,
            mem,
            factor_flops,
            factor_len,
            factored: false,
            suspicious_pivots: 0,
        })
    }

    /// Estimated flops of a sparse forward solve for a right-hand side whose
    /// nonzeros are the unknowns `cols` (original numbering), and the
    /// estimated number of nonzeros of the result (path upper bounds).
    pub(super) fn path_estimate(&self, cols: impl Iterator<Item = usize>) -> (f64, usize) {
        let mut f: f64 = 0.0;
        let mut l = 0usize;
        for o in cols {
            let s = self.sn.col_to_sn[self.inv[o]];
            f = f.max(self.sn.path_flops[s]);
            l = l.max(self.sn.path_len[s]);
        }
        (f, l)
    }

    /// Writes the numeric values for constraint set `c` and factorizes.
    pub(super) fn factorize(&mut self, p: &Problem, c: &[bool]) -> Result<(), SolveError> {
        self.factored = false;
        let n = p.n;
        let mut t = 0usize;
        for j in 0..n {
            self.values[t] = 1.0;
            t += 1;
            for (&i, &lij) in p.lap.rows(j).iter().zip(p.lap.vals(j)) {
                if p.lam_of(i).is_some() {
                    self.values[t] = if c[i] { p.scale[i] * lij / p.sqrt_a[j] } else { 0.0 };
                    t += 1;
                }
            }
        }
        for &v in &p.lam_vertex {
            self.values[t] = if c[v] { 0.0 } else { -1.0 };
            t += 1;
        }
        let a = SparseColMatRef::new(self.pattern.as_ref(), &self.values);
        let reg = LdltRegularization {
            dynamic_regularization_signs: Some(&self.signs),
            dynamic_regularization_delta: REG_DELTA,
            dynamic_regularization_epsilon: REG_EPSILON,
        };
        self.symbolic
            .factorize_numeric_ldlt(
                &mut self.factor,
                a,
                Side::Lower,
                reg,
                Par::Seq,
                MemStack::new(&mut self.mem),
                Default::default(),
            )
            .map_err(|e| SolveError::Factorization(format!("numeric LDL^T of the KKT matrix: {e:?}")))?;
        // Extract D and check the inertia.
        let mut suspicious = 0usize;
        for s in 0..self.sn.n_super() {
            let b = self.sn.begin[s];
            let c = self.sn.begin[s + 1] - b;
            let nrows = c + self.sn.pat_ptr[s + 1] - self.sn.pat_ptr[s];
            let blk = &self.factor[self.sn.val_ptr[s]..self.sn.val_ptr[s + 1]];
            for jj in 0..c {
                let d = blk[jj * nrows + jj];
                let expect = f64::from(self.signs_perm[b + jj]);
                if !d.is_finite() {
                    return Err(SolveError::Factorization(
                        "non-finite pivot in the KKT factorization".into(),
                    ));
                }
                if d * expect <= REG_EPSILON || d.abs() == REG_DELTA {
                    suspicious += 1;
                }
                self.diag[b + jj] = d;
            }
        }
        self.suspicious_pivots = suspicious;
        self.factored = true;
        Ok(())
    }

    /// Sparse forward solve `z = Lf^{-1} P^T b` for a sparse `b` given by
    /// (original index, value) pairs. Returns the nonzeros of `z` (permuted
    /// indices, ascending) and the flop count. `work` must be all zeros on
    /// entry (length `dim`) and is left all zeros; `mark` likewise (length
    /// `n_super`, all `false`).
    pub(super) fn sparse_forward(
        &self,
        b: &[(usize, f64)],
        work: &mut [f64],
        mark: &mut [bool],
        reached: &mut Vec<usize>,
    ) -> (Vec<u32>, Vec<f64>, f64) {
        reached.clear();
        for &(o, v) in b {
            let q = self.inv[o];
            work[q] += v;
            let mut s = self.sn.col_to_sn[q];
            while s != usize::MAX && !mark[s] {
                mark[s] = true;
                reached.push(s);
                s = self.sn.parent[s];
            }
        }
        reached.sort_unstable();
        let mut flops = 0.0;
        let mut tmp = Vec::new();
        for &s in reached.iter() {
            flops += self.forward_supernode(s, work, &mut tmp);
        }
        let total: usize = reached.iter().map(|&s| self.sn.begin[s + 1] - self.sn.begin[s]).sum();
        let mut idx = Vec::with_capacity(total);
        let mut val = Vec::with_capacity(total);
        for &s in reached.iter() {
            mark[s] = false;
            for q in self.sn.begin[s]..self.sn.begin[s + 1] {
                let x = work[q];
                work[q] = 0.0;
                if x != 0.0 {
                    idx.push(q as u32);
                    val.push(x);
                }
            }
        }
        (idx, val, flops)
    }

    /// The flops [`KktFactor::sparse_forward`] counts for right-hand side `b`
    /// (`mark` all `false` on entry and exit).
    pub(super) fn forward_flops(&self, b: &[(usize, f64)], mark: &mut [bool], reached: &mut Vec<usize>) -> f64 {
        reached.clear();
        for &(o, _) in b {
            let mut s = self.sn.col_to_sn[self.inv[o]];
            while s != usize::MAX && !mark[s] {
                mark[s] = true;
                reached.push(s);
                s = self.sn.parent[s];
            }
        }
        let mut f = 0.0;
        for &s in reached.iter() {
            mark[s] = false;
            let c = self.sn.begin[s + 1] - self.sn.begin[s];
            let pl = self.sn.pat_ptr[s + 1] - self.sn.pat_ptr[s];
            f += (c * (c.saturating_sub(1)) / 2 + c * pl) as f64;
        }
        f
    }

    /// [`KktFactor::sparse_forward`] for several sparse right-hand sides at
    /// once, each given by `(original index, value)` pairs: every factor column on
    /// the union of their elimination-tree paths is read once for the whole
    /// batch instead of once per right-hand side. Each result is bit for bit
    /// the single solve's (the same operations in the same order per
    /// right-hand side). Returns the nonzeros (permuted indices, ascending).
    pub(super) fn sparse_forward_batch(
        &self,
        rhs: &[&[(usize, f64)]],
        sc: &mut BatchScratch,
    ) -> Vec<(Vec<u32>, Vec<f64>)> {
        let k = rhs.len();
        let sn = &self.sn;
        sc.reached.clear();
        for &(o, _) in rhs.iter().flat_map(|b| b.iter()) {
            let mut s = sn.col_to_sn[self.inv[o]];
            while s != usize::MAX && sc.off[s] == usize::MAX {
                sc.off[s] = 0;
                sc.reached.push(s);
                s = sn.parent[s];
            }
        }
        sc.reached.sort_unstable();
        let mut rows = 0usize;
        for &s in &sc.reached {
            sc.off[s] = rows;
            rows += sn.begin[s + 1] - sn.begin[s];
        }
        let compact = |off: &[usize], q: usize| {
            let s = sn.col_to_sn[q];
            off[s] + q - sn.begin[s]
        };
        // Column-major: right-hand side r occupies x[r * rows..(r + 1) * rows].
        sc.x.clear();
        sc.x.resize(rows * k, 0.0);
        for (r, b) in rhs.iter().enumerate() {
            for &(o, v) in b.iter() {
                let q = compact(&sc.off, self.inv[o]);
                sc.x[r * rows + q] += v;
            }
        }
        for &s in &sc.reached {
            let b = sn.begin[s];
            let c = sn.begin[s + 1] - b;
            let o = sc.off[s];
            let pat = &sn.pattern[sn.pat_ptr[s]..sn.pat_ptr[s + 1]];
            let nrows = c + pat.len();
            let blk = &self.factor[sn.val_ptr[s]..sn.val_ptr[s + 1]];
            let pl = pat.len();
            sc.tmp.clear();
            sc.tmp.resize(pl * k, 0.0);
            for jj in 0..c {
                let col = &blk[jj * nrows..(jj + 1) * nrows];
                // The factor column stays in cache across the right-hand sides.
                for r in 0..k {
                    let x = &mut sc.x[r * rows + o..r * rows + o + c];
                    let xj = x[jj];
                    if xj == 0.0 {
                        continue;
                    }
                    for (xi, &l) in x[jj + 1..].iter_mut().zip(&col[jj + 1..c]) {
                        *xi -= l * xj;
                    }
                    for (ti, &l) in sc.tmp[r * pl..(r + 1) * pl].iter_mut().zip(&col[c..]) {
                        *ti += l * xj;
                    }
                }
            }
            for (pi, &q) in pat.iter().enumerate() {
                let d = compact(&sc.off, q);
                for r in 0..k {
                    sc.x[r * rows + d] -= sc.tmp[r * pl + pi];
                }
            }
        }
        let mut out = Vec::with_capacity(k);
        for r in 0..k {
            let mut idx = Vec::new();
            let mut val = Vec::new();
            for &s in &sc.reached {
                let o = sc.off[s];
                for q in sn.begin[s]..sn.begin[s + 1] {
                    let x = sc.x[r * rows + o + q - sn.begin[s]];
                    if x != 0.0 {
                        idx.push(q as u32);
                        val.push(x);
                    }
                }
            }
            out.push((idx, val));
        }
        for &s in &sc.reached {
            sc.off[s] = usize::MAX;
        }
        out
    }

    /// One supernode of the forward substitution `x <- Lf^{-1} x` (unit lower).
    fn forward_supernode(&self, s: usize, x: &mut [f64], tmp: &mut Vec<f64>) -> f64 {
        let b = self.sn.begin[s];
        let c = self.sn.begin[s + 1] - b;
        let pat = &self.sn.pattern[self.sn.pat_ptr[s]..self.sn.pat_ptr[s + 1]];
        let nrows = c + pat.len();
        let blk = &self.factor[self.sn.val_ptr[s]..self.sn.val_ptr[s + 1]];
        tmp.clear();
        tmp.resize(pat.len(), 0.0);
        for jj in 0..c {
            let xj = x[b + jj];
            if xj == 0.0 {
                continue;
            }
            let col = &blk[jj * nrows..(jj + 1) * nrows];
            for (xi, &l) in x[b + jj + 1..b + c].iter_mut().zip(&col[jj + 1..c]) {
                *xi -= l * xj;
            }
            for (ti, &l) in tmp.iter_mut().zip(&col[c..]) {
                *ti += l * xj;
            }
        }
        for (&r, &t) in pat.iter().zip(tmp.iter()) {
            x[r] -= t;
        }
        (c * (c.saturating_sub(1)) / 2 + c * pat.len()) as f64
    }

    /// Backward substitution `x <- Lf^{-T} x` over the whole factor (permuted order).
    pub(super) fn backward(&self, x: &mut [f64]) {
        let mut tmp = Vec::new();
        for s in (0..self.sn.n_super()).rev() {
            let b = self.sn.begin[s];
            let c = self.sn.begin[s + 1] - b;
            let pat = &self.sn.pattern[self.sn.pat_ptr[s]..self.sn.pat_ptr[s + 1]];
            let nrows = c + pat.len();
            let blk = &self.factor[self.sn.val_ptr[s]..self.sn.val_ptr[s + 1]];
            tmp.clear();
            tmp.extend(pat.iter().map(|&r| x[r]));
            for jj in (0..c).rev() {
                let col = &blk[jj * nrows..(jj + 1) * nrows];
                let mut acc = 0.0;
                for (&l, &t) in col[c..].iter().zip(tmp.iter()) {
                    acc += l * t;
                }
                for (&l, &xi) in col[jj + 1..c].iter().zip(&x[b + jj + 1..b + c]) {
                    acc += l * xi;
                }
                x[b + jj] -= acc;
            }
        }
    }

    /// `x <- D^{-1} x` (permuted order).
    pub(super) fn diag_solve(&self, x: &mut [f64]) {
        for (xi, &d) in x.iter_mut().zip(&self.diag) {
            *xi /= d;
        }
    }

    /// `D` of the factorization (permuted order).
    pub(super) fn diag(&self) -> &[f64] {
        &self.diag
    }

    /// Dense forward substitution `y <- Lf^{-1} y` over the whole factor (permuted order).
    pub(super) fn forward(&self, y: &mut [f64]) {
        let mut tmp = Vec::new();
        for s in 0..self.sn.n_super() {
            self.forward_supernode(s, y, &mut tmp);
        }
    }

    /// Full solve `x <- M^{-1} x` in original order.
    pub(super) fn solve(&self, x: &mut [f64]) {
        let mut y: Vec<f64> = self.fwd.iter().map(|&o| x[o]).collect();
        self.forward(&mut y);
        self.diag_solve(&mut y);
        self.backward(&mut y);
        for (q, &o) in self.fwd.iter().enumerate() {
            x[o] = y[q];
        }
    }

    /// Original index of permuted position `q`.
    pub(super) fn fwd(&self) -> &[usize] {
        &self.fwd
    }

    /// Permuted position of original unknown `o`.
    pub(super) fn inv(&self) -> &[usize] {
        &self.inv
    }

    /// Number of supernodes.
    pub(super) fn n_super(&self) -> usize {
        self.sn.n_super()
    }
}
