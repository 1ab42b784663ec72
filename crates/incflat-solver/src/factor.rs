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

use std::sync::{Arc, Mutex};

use discrete_geometry::nested_dissection;

use super::kkt::{Csc, Problem};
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
    /// Per supernode: the last batch-local right-hand side whose path was
    /// walked through it, plus one (0: none); all 0 between uses.
    last: Vec<u32>,
    /// Per reached supernode (by its position in `reached`): the right-hand
    /// sides whose paths pass it, `act[act_ptr[t]..act_ptr[t + 1]]`, ascending.
    act_ptr: Vec<usize>,
    act: Vec<u32>,
    /// Position of each reached supernode in `reached`.
    pos: Vec<usize>,
    /// Offsets of one supernode's right-hand sides in `x`, and the packing
    /// buffer of its kernels.
    xo: Vec<usize>,
    pack: Vec<f64>,
}

impl BatchScratch {
    pub(super) fn new(n_super: usize) -> Self {
        Self {
            off: vec![usize::MAX; n_super],
            reached: Vec::new(),
            x: Vec::new(),
            tmp: Vec::new(),
            last: vec![0; n_super],
            act_ptr: Vec::new(),
            act: Vec::new(),
            pos: vec![0; n_super],
            xo: Vec::new(),
            pack: Vec::new(),
        }
    }
}

/// A batch of sparse columns (at most a few dozen) tabulated batch-major on
/// the union of their entries, `table[t * k + r]` for the `t`-th entry of the
/// union and column `r`, so that products of the whole batch with other
/// sparse columns cost one lookup per entry of those (the border rows' Gram
/// entries, the energy form's Gram matrix).
pub(super) struct BatchTable {
    /// Position in the union of each factor row (`u32::MAX` outside it).
    pos: Vec<u32>,
    union: Vec<u32>,
    table: Vec<f64>,
    k: usize,
}

impl BatchTable {
    pub(super) fn new(dim: usize) -> Self {
        Self {
            pos: vec![u32::MAX; dim],
            union: Vec::new(),
            table: Vec::new(),
            k: 0,
        }
    }

    /// Tabulates `scale(q, x)` for every entry `(q, x)` of every column.
    pub(super) fn fill(&mut self, cols: &[(&[u32], &[f64])], scale: impl Fn(usize, f64) -> f64) {
        for &q in &self.union {
            self.pos[q as usize] = u32::MAX;
        }
        self.union.clear();
        for (idx, _) in cols {
            for &q in idx.iter() {
                if self.pos[q as usize] == u32::MAX {
                    self.pos[q as usize] = self.union.len() as u32;
                    self.union.push(q);
                }
            }
        }
        self.k = cols.len();
        self.table.clear();
        self.table.resize(self.union.len() * self.k, 0.0);
        for (r, (idx, val)) in cols.iter().enumerate() {
            for (&q, &x) in idx.iter().zip(val.iter()) {
                self.table[self.pos[q as usize] as usize * self.k + r] = scale(q as usize, x);
            }
        }
    }

    /// `acc[r - lo] += table_r[q] * x` over the entries `(q, x)` of one column
    /// in order, for the tabulated columns `r` in `lo..k` (entries outside the
    /// union would only add exact zeros and are skipped).
    pub(super) fn accumulate(&self, idx: &[u32], val: &[f64], lo: usize, acc: &mut [f64]) {
        let k = self.k;
        for (&q, &x) in idx.iter().zip(val) {
            let t = self.pos[q as usize];
            if t != u32::MAX {
                let row = &self.table[t as usize * k + lo..(t as usize + 1) * k];
                for (a, &w) in acc.iter_mut().zip(row) {
                    *a += w * x;
                }
            }
        }
    }
}

/// Rows of one register tile of the batched forward substitution.
const MR: usize = 8;
/// Width of the column panels of its triangular part.
const PANEL: usize = 16;

impl Supernodes {
    fn n_super(&self) -> usize {
        self.begin.len() - 1
    }
}

/// Most recent vertex orderings, keyed by the Laplacian's pattern: a stage
/// builds several factorizations of one component (the flattening's solver
/// and its `FreeRhs` switch; cone-round's energy form, metric and solver),
/// and the ordering is a pure function of the pattern.
static ORDERINGS: Mutex<Vec<MemoEntry>> = Mutex::new(Vec::new());
/// A pattern (column pointers, row indices) and its ordering.
type MemoEntry = (Vec<usize>, Vec<usize>, Arc<Vec<usize>>);
/// Orderings kept in [`ORDERINGS`].
const ORDERINGS_KEPT: usize = 4;

/// The nested-dissection ordering of `L`'s graph
/// ([`discrete_geometry::nested_dissection`]), `fwd[k]` = vertex eliminated `k`-th.
fn vertex_ordering(lap: &Csc) -> Result<Arc<Vec<usize>>, SolveError> {
    let (cp, ri) = lap.pattern();
    let same = |e: &MemoEntry| e.0 == cp && e.1 == ri;
    if let Ok(memo) = ORDERINGS.lock() {
        if let Some(e) = memo.iter().find(|e| same(e)) {
            return Ok(Arc::clone(&e.2));
        }
    }
    let fwd = nested_dissection(lap.n, cp, ri).map_err(|e| SolveError::Factorization(format!("ordering of L: {e}")))?;
    let fwd = Arc::new(fwd);
    if let Ok(mut memo) = ORDERINGS.lock() {
        if memo.len() == ORDERINGS_KEPT {
            memo.remove(0);
        }
        memo.push((cp.to_vec(), ri.to_vec(), Arc::clone(&fwd)));
    }
    Ok(fwd)
}

/// The full-size KKT system in *scaled* coordinates (see the module docs of
/// [the crate docs](crate)): unknowns `u = sqrt(a) phi` (`n` of them) then one `mu`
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

        // Fill-reducing ordering of L's pattern: nested dissection (half
        // AMD's flops on kitten's KKT matrix), memoized per pattern.
        let order = vertex_ordering(&p.lap)?;
        // Interleave: phi_v immediately followed by lam_v.
        let mut fwd = Vec::with_capacity(dim);
        for &v in order.iter() {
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
        // Which right-hand sides pass each reached supernode (ascending).
        for (t, &s) in sc.reached.iter().enumerate() {
            sc.pos[s] = t;
        }
        sc.act_ptr.clear();
        sc.act_ptr.resize(sc.reached.len() + 1, 0);
        for pass in 0..2 {
            for (r, b) in rhs.iter().enumerate() {
                let tag = r as u32 + 1;
                for &(o, _) in b.iter() {
                    let mut s = sn.col_to_sn[self.inv[o]];
                    while s != usize::MAX && sc.last[s] != tag {
                        sc.last[s] = tag;
                        let t = sc.pos[s];
                        if pass == 0 {
                            sc.act_ptr[t + 1] += 1;
                        } else {
                            sc.act[sc.act_ptr[t]] = r as u32;
                            sc.act_ptr[t] += 1;
                        }
                        s = sn.parent[s];
                    }
                }
            }
            for &s in &sc.reached {
                sc.last[s] = 0;
            }
            if pass == 0 {
                for t in 0..sc.reached.len() {
                    sc.act_ptr[t + 1] += sc.act_ptr[t];
                }
                sc.act.clear();
                sc.act.resize(sc.act_ptr[sc.reached.len()], 0);
            } else {
                // The fill advanced every start to the next one's: shift back.
                for t in (1..=sc.reached.len()).rev() {
                    sc.act_ptr[t] = sc.act_ptr[t - 1];
                }
                sc.act_ptr[0] = 0;
            }
        }
        for (t, &s) in sc.reached.iter().enumerate() {
            let b = sn.begin[s];
            let c = sn.begin[s + 1] - b;
            let o = sc.off[s];
            let pat = &sn.pattern[sn.pat_ptr[s]..sn.pat_ptr[s + 1]];
            let nrows = c + pat.len();
            let blk = &self.factor[sn.val_ptr[s]..sn.val_ptr[s + 1]];
            let pl = pat.len();
            let act = &sc.act[sc.act_ptr[t]..sc.act_ptr[t + 1]];
            sc.tmp.clear();
            sc.tmp.resize(pl * act.len(), 0.0);
            sc.xo.clear();
            sc.xo.extend(act.iter().map(|&r| r as usize * rows + o));
            pulp::Arch::new().dispatch(SupernodeForward {
                blk,
                ld: nrows,
                c,
                x: &mut sc.x,
                xo: &sc.xo,
                tmp: &mut sc.tmp,
                pack: &mut sc.pack,
            });
            for (pi, &q) in pat.iter().enumerate() {
                let d = compact(&sc.off, q);
                for (a, &r) in act.iter().enumerate() {
                    sc.x[r as usize * rows + d] -= sc.tmp[a * pl + pi];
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

/// One supernode's forward substitution for the right-hand sides at the
/// given offsets of `x` ([`forward_batch`]), as a [`pulp::WithSimd`] so that
/// the kernels are compiled for the CPU's vector units (AVX2 where present).
/// Multiplications and additions stay separate (no fused multiply-add), so
/// the results do not depend on the CPU.
struct SupernodeForward<'a> {
    blk: &'a [f64],
    ld: usize,
    c: usize,
    x: &'a mut [f64],
    xo: &'a [usize],
    tmp: &'a mut [f64],
    pack: &'a mut Vec<f64>,
}

impl pulp::WithSimd for SupernodeForward<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        forward_batch(self.blk, self.ld, self.c, self.x, self.xo, self.tmp, self.pack);
    }
}

/// `acc[r][i] (-|+)= a[row0 + i, p0 + t] * bp[t * NR + r]` for every `t`, one
/// multiplication and one addition per term in increasing `t` (exactly the
/// scalar loop's operations). `a` is column-major with leading dimension
/// `ld`; `bp` holds the right-hand sides' entries `p0..` packed by column.
#[inline(always)]
fn tile<const NR: usize, const SUB: bool>(
    a: &[f64],
    ld: usize,
    row0: usize,
    p0: usize,
    bp: &[f64],
    acc: &mut [[f64; MR]; NR],
) {
    let a = &a[p0 * ld + row0..];
    for (t, b) in bp.chunks_exact(NR).enumerate() {
        let col = &a[t * ld..t * ld + MR];
        for r in 0..NR {
            let xv = b[r];
            for i in 0..MR {
                if SUB {
                    acc[r][i] -= col[i] * xv;
                } else {
                    acc[r][i] += col[i] * xv;
                }
            }
        }
    }
}

/// Packs `x[g[r] + jj]` for `jj` in `p0..p1` as `out[(jj - p0) * NR + r]`.
#[inline(always)]
fn pack<const NR: usize>(x: &[f64], g: &[usize; NR], p0: usize, p1: usize, out: &mut [f64]) {
    for (t, o) in out.chunks_exact_mut(NR).take(p1 - p0).enumerate() {
        for r in 0..NR {
            o[r] = x[g[r] + p0 + t];
        }
    }
}

/// The right-hand sides of `xo` in groups of 4 (the last one shorter).
enum Group {
    G4([usize; 4]),
    G3([usize; 3]),
    G2([usize; 2]),
    G1([usize; 1]),
}

fn groups(xo: &[usize]) -> Vec<Group> {
    xo.chunks(4)
        .filter_map(|ch| match *ch {
            [a, b, c, d] => Some(Group::G4([a, b, c, d])),
            [a, b, c] => Some(Group::G3([a, b, c])),
            [a, b] => Some(Group::G2([a, b])),
            [a] => Some(Group::G1([a])),
            _ => None,
        })
        .collect()
}

/// Packs every group's entries `p0..p1` into `buf` (group `q` at `q * 4 * (p1 - p0)`).
#[inline(always)]
fn pack_groups(gs: &[Group], x: &[f64], p0: usize, p1: usize, buf: &mut [f64]) {
    let w = 4 * (p1 - p0);
    for (q, grp) in gs.iter().enumerate() {
        let out = &mut buf[q * w..(q + 1) * w];
        match grp {
            Group::G4(g) => pack::<4>(x, g, p0, p1, out),
            Group::G3(g) => pack::<3>(x, g, p0, p1, out),
            Group::G2(g) => pack::<2>(x, g, p0, p1, out),
            Group::G1(g) => pack::<1>(x, g, p0, p1, out),
        }
    }
}

/// One register tile of `x`'s rows `i0..i0 + MR` for the group `g`: loaded,
/// updated by the packed panel `bp` (columns `p0..`), stored.
#[inline(always)]
fn tri_tile<const NR: usize>(blk: &[f64], ld: usize, i0: usize, p0: usize, x: &mut [f64], g: &[usize; NR], bp: &[f64]) {
    let mut acc = [[0.0; MR]; NR];
    for r in 0..NR {
        acc[r].copy_from_slice(&x[g[r] + i0..g[r] + i0 + MR]);
    }
    tile::<NR, true>(blk, ld, i0, p0, bp, &mut acc);
    for r in 0..NR {
        x[g[r] + i0..g[r] + i0 + MR].copy_from_slice(&acc[r]);
    }
}

/// One register tile of the pattern rows `i0..i0 + MR` (partial sums in
/// `tmp`, right-hand sides `base..base + NR`), over the packed columns `bp`
/// starting at `k0`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn pat_tile<const NR: usize>(
    blk: &[f64],
    ld: usize,
    c: usize,
    i0: usize,
    k0: usize,
    bp: &[f64],
    tmp: &mut [f64],
    base: usize,
) {
    let pl = ld - c;
    let mut acc = [[0.0; MR]; NR];
    for r in 0..NR {
        let t = (base + r) * pl + i0;
        acc[r].copy_from_slice(&tmp[t..t + MR]);
    }
    tile::<NR, false>(blk, ld, c + i0, k0, bp, &mut acc);
    for r in 0..NR {
        let t = (base + r) * pl + i0;
        tmp[t..t + MR].copy_from_slice(&acc[r]);
    }
}

/// Column-block width of the pattern rows' products (their partial sums are
/// kept in `tmp` between blocks, which changes no operation).
const KBLOCK: usize = 256;

/// One supernode's forward substitution for the right-hand sides at the
/// offsets `xo` of `x` (each `c` long): the unit lower triangle in place, then
/// `tmp[r * pl + i] = sum_jj L[c + i, jj] x_r[jj]` for the `pl` pattern rows.
/// Per entry, the operations of [`KktFactor::forward_supernode`] in the same
/// order (terms with `x_jj = 0` are exact zeros there and are skipped), so the
/// results are bit for bit the scalar ones. The right-hand sides' entries are
/// packed per column panel, and each tile of the factor is read once per
/// batch (GEMM-style blocking).
#[inline(always)]
fn forward_batch(blk: &[f64], ld: usize, c: usize, x: &mut [f64], xo: &[usize], tmp: &mut [f64], buf: &mut Vec<f64>) {
    let pl = ld - c;
    let gs = groups(xo);
    // Triangle, by column panels: the panel's own triangle by the scalar loop,
    // the rows below it by register tiles.
    let mut p0 = 0;
    while p0 < c {
        let p1 = (p0 + PANEL).min(c);
        for &xr in xo {
            for jj in p0..p1 {
                let xj = x[xr + jj];
                if xj == 0.0 {
                    continue;
                }
                let col = &blk[jj * ld..jj * ld + c];
                for i in jj + 1..p1 {
                    x[xr + i] -= col[i] * xj;
                }
            }
        }
        if p1 + MR <= c {
            let w = 4 * (p1 - p0);
            buf.clear();
            buf.resize(w * gs.len(), 0.0);
            pack_groups(&gs, x, p0, p1, buf);
            let mut i0 = p1;
            while i0 + MR <= c {
                for (q, grp) in gs.iter().enumerate() {
                    match grp {
                        Group::G4(g) => tri_tile::<4>(blk, ld, i0, p0, x, g, &buf[q * w..q * w + 4 * (p1 - p0)]),
                        Group::G3(g) => tri_tile::<3>(blk, ld, i0, p0, x, g, &buf[q * w..q * w + 3 * (p1 - p0)]),
                        Group::G2(g) => tri_tile::<2>(blk, ld, i0, p0, x, g, &buf[q * w..q * w + 2 * (p1 - p0)]),
                        Group::G1(g) => tri_tile::<1>(blk, ld, i0, p0, x, g, &buf[q * w..q * w + (p1 - p0)]),
                    }
                }
                i0 += MR;
            }
        }
        let i0 = if p1 + MR <= c { p1 + (c - p1) / MR * MR } else { p1 };
        for &xr in xo {
            for i in i0..c {
                let mut v = x[xr + i];
                for jj in p0..p1 {
                    v -= blk[jj * ld + i] * x[xr + jj];
                }
                x[xr + i] = v;
            }
        }
        p0 = p1;
    }
    // Pattern rows, by column blocks.
    let mut k0 = 0;
    while k0 < c {
        let k1 = (k0 + KBLOCK).min(c);
        let full = pl / MR * MR;
        if full > 0 {
            let w = 4 * (k1 - k0);
            buf.clear();
            buf.resize(w * gs.len(), 0.0);
            pack_groups(&gs, x, k0, k1, buf);
            let mut i0 = 0;
            while i0 < full {
                for (q, grp) in gs.iter().enumerate() {
                    let base = 4 * q;
                    let n = k1 - k0;
                    match grp {
                        Group::G4(_) => pat_tile::<4>(blk, ld, c, i0, k0, &buf[q * w..q * w + 4 * n], tmp, base),
                        Group::G3(_) => pat_tile::<3>(blk, ld, c, i0, k0, &buf[q * w..q * w + 3 * n], tmp, base),
                        Group::G2(_) => pat_tile::<2>(blk, ld, c, i0, k0, &buf[q * w..q * w + 2 * n], tmp, base),
                        Group::G1(_) => pat_tile::<1>(blk, ld, c, i0, k0, &buf[q * w..q * w + n], tmp, base),
                    }
                }
                i0 += MR;
            }
        }
        for (r, &xr) in xo.iter().enumerate() {
            for i in full..pl {
                let mut v = tmp[r * pl + i];
                for jj in k0..k1 {
                    v += blk[jj * ld + c + i] * x[xr + jj];
                }
                tmp[r * pl + i] = v;
            }
        }
        k0 = k1;
    }
}
