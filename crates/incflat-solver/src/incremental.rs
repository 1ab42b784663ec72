//! The incremental path: one numeric factorization of the full-size KKT
//! matrix for a base set `C_0`, constraints added since then handled by a
//! bordered (Schur-complement) update with a dense Cholesky factor of `G = -S`.

use std::time::Instant;

use super::factor::{BatchScratch, BatchTable, KktFactor};
use super::kkt::Problem;
use super::{RefactorReason, SolveError, SolverOptions};

/// One bordered constraint: vertex, sparse `z = Lf^{-1} P^T bhat` and `bhat . w0`.
struct BorderRow {
    vertex: usize,
    z_idx: Vec<u32>,
    z_val: Vec<f64>,
    bw0: f64,
}

pub(super) struct Incremental {
    factor: KktFactor,
    /// Constraint set of the base factorization.
    base_c: Vec<bool>,
    /// Current constraint set `C_0 ∪ N`.
    cur_c: Vec<bool>,
    /// The right-hand side `d` last seen for every currently constrained vertex.
    cur_d: Vec<f64>,
    /// `w0 = M_0^{-1} [0; s d]` with the right-hand side on `C_0` only (original order).
    w0: Vec<f64>,
    border: Vec<BorderRow>,
    /// Dense Cholesky factor `R` of `G` (lower, packed by rows).
    chol: Vec<f64>,
    /// Dense scratch (permuted order), kept all zeros between uses.
    work: Vec<f64>,
    mark: Vec<bool>,
    reached: Vec<usize>,
    batch: BatchScratch,
    /// The new rows of one batch, for [`Incremental::gram_against_border`].
    table: BatchTable,
    row_buf: Vec<(usize, f64)>,
    /// Weighted border flops spent since the last factorization (ski-rental policy).
    spent: f64,
}

/// What happened while bringing the state up to date with a call.
#[derive(Default)]
pub(super) struct UpdateReport {
    pub(super) refactor: Option<RefactorReason>,
    pub(super) added: usize,
    pub(super) rhs_resolve: bool,
    pub(super) t_factor: f64,
    pub(super) t_update: f64,
    pub(super) t_solve: f64,
    pub(super) update_flops: f64,
}

/// Relative size below which the new pivot of the dense Cholesky of `G`
/// is considered lost to cancellation (the constraint is then nearly
/// dependent on the base ones under the base factorization's accuracy).
const CANCEL_TOL: f64 = 1e-8;

/// Cost of one border flop (sparse gathers and scatters, small dense
/// kernels) in units of one flop of faer's supernodal factorization (dense
/// SIMD kernels). Measured on kitten (53K vertices) with the batched kernels
/// of the border rows: weights 16, 8, 4 and 2 gave 17, 14, 11 and 9
/// factorizations and flattening times in the ratio 1.34 : 1.14 : 1 : 1.15
/// (means of two alternating runs); 4 is the cheapest.
const BORDER_FLOP_WEIGHT: f64 = 4.0;

/// New border rows per batched forward substitution.
const BATCH: usize = 32;

impl Incremental {
    pub(super) fn new(p: &Problem) -> Result<Self, SolveError> {
        let factor = KktFactor::new(p)?;
        let dim = factor.dim;
        let ns = factor.n_super();
        Ok(Self {
            factor,
            base_c: vec![false; p.n],
            cur_c: vec![false; p.n],
            cur_d: vec![0.0; p.n],
            w0: vec![0.0; dim],
            border: Vec::new(),
            chol: Vec::new(),
            work: vec![0.0; dim],
            mark: vec![false; ns],
            reached: Vec::new(),
            batch: BatchScratch::new(ns),
            table: BatchTable::new(dim),
            row_buf: Vec::new(),
            spent: 0.0,
        })
    }

    pub(super) fn factor(&self) -> &KktFactor {
        &self.factor
    }

    fn border_len(&self) -> usize {
        self.border.iter().map(|r| r.z_idx.len()).sum()
    }

    pub(super) fn bordered(&self) -> usize {
        self.border.len()
    }

    /// Whether (and why) bringing the state up to `c` refactorizes: the
    /// update policy of the [module docs](super), without side effects.
    /// `new` are the vertices of `c` not yet constrained.
    pub(super) fn decide(
        &self,
        p: &Problem,
        c: &[bool],
        new: &[usize],
        opts: &SolverOptions,
    ) -> Option<RefactorReason> {
        if !self.factor.factored {
            return Some(RefactorReason::Initial);
        }
        if (0..p.n).any(|i| self.cur_c[i] && !c[i]) {
            return Some(RefactorReason::NotSuperset);
        }
        if new.is_empty() && self.border.is_empty() {
            return None;
        }
        if self.border.len() + new.len() > opts.max_bordered {
            return Some(RefactorReason::BorderCap);
        }
        // Ski rental: refactor once the border work spent since the last
        // factorization plus the estimate for this call exceeds the cost
        // of a refactorization.
        let mut est = 0.0;
        let mut zlen = self.border_len();
        for (t, &i) in new.iter().enumerate() {
            let (f, l) = self.factor.path_estimate(p.lap.rows(i).iter().copied());
            est += f + ((self.border.len() + t + 1) * l) as f64;
            zlen += l;
        }
        let nb = (self.border.len() + new.len()) as f64;
        est += 2.0 * zlen as f64 + nb * nb;
        let refactor_cost = self.factor.factor_flops + 4.0 * self.factor.factor_len as f64;
        (self.spent + BORDER_FLOP_WEIGHT * est > opts.refactor_ratio * refactor_cost)
            .then_some(RefactorReason::CostModel)
    }

    /// Brings the factorization / border up to date with `(c, d)`.
    pub(super) fn update(
        &mut self,
        p: &Problem,
        c: &[bool],
        d: &[f64],
        opts: &SolverOptions,
    ) -> Result<UpdateReport, SolveError> {
        let mut rep = UpdateReport::default();
        let new: Vec<usize> = (0..p.n).filter(|&i| c[i] && !self.cur_c[i]).collect();
        let mut reason = self.decide(p, c, &new, opts);
        if reason.is_none() {
            // d changed on the base set: recompute w0 (one solve), no refactorization.
            let base_changed = (0..p.n).any(|i| self.base_c[i] && self.cur_d[i].to_bits() != d[i].to_bits());
            for i in 0..p.n {
                if c[i] {
                    self.cur_d[i] = d[i];
                }
            }
            if base_changed {
                let t = Instant::now();
                self.compute_w0(p);
                for row in &mut self.border {
                    row.bw0 = p.bhat_dot(row.vertex, &self.w0[..p.n]);
                }
                rep.rhs_resolve = true;
                rep.t_solve += t.elapsed().as_secs_f64();
            }
            let t = Instant::now();
            // The new rows' forward substitutions, batched (bit for bit the single ones).
            let mut rows: Vec<Vec<(usize, f64)>> = Vec::with_capacity(new.len());
            for &i in &new {
                p.bhat_row(i, &mut self.row_buf);
                rows.push(self.row_buf.clone());
            }
            'batches: for (vs, chunk) in new.chunks(BATCH).zip(rows.chunks(BATCH)) {
                let refs: Vec<&[(usize, f64)]> = chunk.iter().map(|r| &r[..]).collect();
                let zs = self.factor.sparse_forward_batch(&refs, &mut self.batch);
                let g_old = self.gram_against_border(&zs);
                let k = zs.len();
                for (r, ((&i, row), (z_idx, z_val))) in vs.iter().zip(chunk).zip(zs).enumerate() {
                    let flops = self.factor.forward_flops(row, &mut self.mark, &mut self.reached);
                    match self.add_row(p, i, z_idx, z_val, flops, &g_old, r, k) {
                        Some(f) => {
                            rep.update_flops += f;
                            rep.added += 1;
                        }
                        None => {
                            reason = Some(RefactorReason::Cancellation);
                            break 'batches;
                        }
                    }
                }
            }
            rep.t_update += t.elapsed().as_secs_f64();
            // Charge this call's border work (row updates and the per-solve border terms).
            let nb = self.border.len() as f64;
            self.spent += BORDER_FLOP_WEIGHT * (rep.update_flops + 2.0 * self.border_len() as f64 + nb * nb);
        }
        if let Some(r) = reason {
            let t = Instant::now();
            self.factor.factorize(p, c)?;
            rep.t_factor += t.elapsed().as_secs_f64();
            let t = Instant::now();
            self.base_c.copy_from_slice(c);
            self.cur_c.copy_from_slice(c);
            for i in 0..p.n {
                self.cur_d[i] = if c[i] { d[i] } else { 0.0 };
            }
            self.border.clear();
            self.chol.clear();
            self.spent = 0.0;
            self.compute_w0(p);
            rep.t_solve += t.elapsed().as_secs_f64();
            rep.refactor = Some(r);
            rep.added = 0;
        }
        Ok(rep)
    }

    fn compute_w0(&mut self, p: &Problem) {
        self.w0.iter_mut().for_each(|x| *x = 0.0);
        for (k, &v) in p.lam_vertex.iter().enumerate() {
            if self.base_c[v] {
                self.w0[p.n + k] = p.scale[v] * self.cur_d[v];
            }
        }
        self.factor.solve(&mut self.w0);
    }

    /// Adds vertex `i` to the border given `z = Lf^{-1} P^T bhat_i` (and the
    /// flops of its forward substitution); `None` if its Schur pivot is lost
    /// to cancellation.
    ///
    /// `g_old[j * k + r]` (from [`Incremental::gram_against_border`]) holds
    /// this row's entries of `G` against the first `g_old.len() / k` border
    /// rows, `r` being its place in a batch of `k`; the entries against the
    /// rows added since are computed here.
    #[allow(clippy::too_many_arguments)]
    fn add_row(
        &mut self,
        p: &Problem,
        i: usize,
        z_idx: Vec<u32>,
        z_val: Vec<f64>,
        mut flops: f64,
        g_old: &[f64],
        r: usize,
        k: usize,
    ) -> Option<f64> {
        let diag = self.factor.diag();
        let mut gjj = 0.0;
        let mut gabs = 0.0;
        for (&q, &z) in z_idx.iter().zip(&z_val) {
            let q = q as usize;
            let w = z / diag[q];
            self.work[q] = w;
            gjj += z * w;
            gabs += (z * w).abs();
        }
        let nb = self.border.len();
        let n_old = g_old.len() / k.max(1);
        let mut g = Vec::with_capacity(nb);
        for (j, row) in self.border.iter().enumerate() {
            if j < n_old {
                g.push(g_old[j * k + r]);
            } else {
                let mut acc = 0.0;
                for (&q, &z) in row.z_idx.iter().zip(&row.z_val) {
                    acc += z * self.work[q as usize];
                }
                g.push(acc);
            }
            flops += row.z_idx.len() as f64;
        }
        for &q in &z_idx {
            self.work[q as usize] = 0.0;
        }
        // l = R^{-1} g, l_jj = sqrt(g_jj - |l|^2).
        let mut l = g;
        let mut ll = 0.0;
        for r in 0..nb {
            let off = r * (r + 1) / 2;
            let mut acc = l[r];
            for c in 0..r {
                acc -= self.chol[off + c] * l[c];
            }
            acc /= self.chol[off + r];
            l[r] = acc;
            ll += acc * acc;
        }
        flops += (nb * nb) as f64 / 2.0;
        let piv = gjj - ll;
        if !piv.is_finite() || piv <= CANCEL_TOL * gabs {
            return None;
        }
        self.chol.extend_from_slice(&l);
        self.chol.push(piv.sqrt());
        let bw0 = p.bhat_dot(i, &self.w0[..p.n]);
        self.border.push(BorderRow {
            vertex: i,
            z_idx,
            z_val,
            bw0,
        });
        self.cur_c[i] = true;
        Some(flops)
    }

    /// The entries of `G` between a batch of new rows `zs` (`k` of them) and
    /// every current border row: `out[j * k + r] = sum_q z_j[q] z_r[q] / D_qq`,
    /// summed in the order of `z_j`'s entries, as [`Incremental::add_row`]'s
    /// scalar loop does (so bit for bit its values). Each border entry is
    /// looked up once for the whole batch, and its `k` products are one
    /// contiguous row of a batch-major table.
    fn gram_against_border(&mut self, zs: &[(Vec<u32>, Vec<f64>)]) -> Vec<f64> {
        let k = zs.len();
        let nb = self.border.len();
        let mut out = vec![0.0; nb * k];
        if nb == 0 || k == 0 {
            return out;
        }
        let diag = self.factor.diag();
        let cols: Vec<(&[u32], &[f64])> = zs.iter().map(|(i, v)| (&i[..], &v[..])).collect();
        self.table.fill(&cols, |q, z| z / diag[q]);
        for (row, acc) in self.border.iter().zip(out.chunks_exact_mut(k)) {
            self.table.accumulate(&row.z_idx, &row.z_val, 0, acc);
        }
        out
    }

    /// Solves `G y = b` in place with the dense Cholesky factor.
    fn chol_solve(&self, y: &mut [f64]) {
        let nb = self.border.len();
        for r in 0..nb {
            let off = r * (r + 1) / 2;
            let mut acc = y[r];
            for c in 0..r {
                acc -= self.chol[off + c] * y[c];
            }
            y[r] = acc / self.chol[off + r];
        }
        for r in (0..nb).rev() {
            let off = r * (r + 1) / 2;
            y[r] /= self.chol[off + r];
            let yr = y[r];
            for c in 0..r {
                y[c] -= self.chol[off + c] * yr;
            }
        }
    }

    /// Given `w = M_0r^{-1} r` (with `r`'s border multiplier rows zeroed) and
    /// `t = r_N - B_N w`, completes the bordered solve in place: `w` becomes the
    /// solution of the current KKT system for right-hand side `r`.
    fn finish(&mut self, p: &Problem, w: &mut [f64], mut t: Vec<f64>) {
        if self.border.is_empty() {
            return;
        }
        // S y = t with S = -G  =>  y = -G^{-1} t.
        self.chol_solve(&mut t);
        let y: Vec<f64> = t.iter().map(|x| -x).collect();
        // w -= M_0r^{-1} B_N^T y = P Lf^{-T} Df^{-1} sum_i y_i z_i.
        for (row, &yi) in self.border.iter().zip(&y) {
            for (&q, &z) in row.z_idx.iter().zip(&row.z_val) {
                self.work[q as usize] += yi * z;
            }
        }
        self.factor.diag_solve(&mut self.work);
        self.factor.backward(&mut self.work);
        for (q, &o) in self.factor.fwd().iter().enumerate() {
            w[o] -= self.work[q];
            self.work[q] = 0.0;
        }
        for (row, &yi) in self.border.iter().zip(&y) {
            if let Some(k) = p.lam_of(row.vertex) {
                w[p.n + k] = yi;
            }
        }
    }

    /// The solution of the current system in scaled KKT coordinates `[u; mu]`.
    pub(super) fn initial(&mut self, p: &Problem) -> Vec<f64> {
        let mut w = self.w0.clone();
        let t: Vec<f64> = self
            .border
            .iter()
            .map(|row| p.scale[row.vertex] * self.cur_d[row.vertex] - row.bw0)
            .collect();
        self.finish(p, &mut w, t);
        w
    }

    /// Applies the inverse of the current KKT matrix to a residual `r` (scaled coordinates).
    pub(super) fn apply_inverse(&mut self, p: &Problem, r: &[f64]) -> Vec<f64> {
        let mut w = r.to_vec();
        let mut rn = Vec::with_capacity(self.border.len());
        for row in &self.border {
            if let Some(k) = p.lam_of(row.vertex) {
                rn.push(w[p.n + k]);
                w[p.n + k] = 0.0;
            }
        }
        self.factor.solve(&mut w);
        let t: Vec<f64> = self
            .border
            .iter()
            .zip(&rn)
            .map(|(row, &r)| r - p.bhat_dot(row.vertex, &w[..p.n]))
            .collect();
        self.finish(p, &mut w, t);
        w
    }
}
