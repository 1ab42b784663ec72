//! The sparse Hermitian `L L^H` factorization behind [`crate::global::System`]:
//! faer's symbolic analysis (its default AMD ordering and supernode choice)
//! and numeric factorization into a value array we own, and a hand-written
//! single-right-hand-side solve over the supernodal factor.
//!
//! # Why a solve of our own
//! faer's solve treats one right-hand side as an `n x 1` matrix: per
//! supernode a triangular solve and a matrix product through its general
//! dense kernels, plus a scratch buffer allocated per call. On kitten's
//! `H_vv` (53K complex unknowns) that costs about 16 ms per solve, and the
//! fold-aware minimization and the integer-grid walk run one per iteration.
//! The loops below read each factor column once, contiguously
//! (column-major blocks), which is what a memory-bound solve needs.
//!
//! # Layout (faer's supernodal storage)
//! The permuted matrix `P A P^T = L L^H`. Supernode `s` owns columns
//! `begin[s]..begin[s + 1]` (`c` of them) and an off-diagonal row pattern
//! `pat` (permuted indices, ascending, all `>= begin[s + 1]`); its values are
//! one column-major block of `c + |pat|` rows and `c` columns: the lower
//! triangle of the diagonal block `L_ss` (real positive diagonal) on top of
//! `L_ps`.
//!
//! Forward `L y = P b`, supernodes in order: `y_s <- L_ss^-1 y_s`, then
//! `y_pat -= L_ps y_s`. Backward `L^H x = y`, in reverse:
//! `x_s <- L_ss^-H (x_s - L_ps^H x_pat)`. The results equal faer's to
//! round-off (the sums run in another order).

use std::sync::Arc;

use faer::c64;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky, SymbolicCholeskyRaw,
};
use faer::sparse::SparseColMatRef;
use faer::{Conj, MatMut, Par, Side};

/// The supernodal structure, copied out of faer's symbolic factor.
struct Supernodes {
    /// First column of each supernode, then the dimension (`n_super + 1`).
    begin: Vec<usize>,
    /// Offset of each supernode's value block (`n_super + 1`).
    val_ptr: Vec<usize>,
    /// Off-diagonal rows of supernode `s`: `pattern[pat_ptr[s]..pat_ptr[s + 1]]`.
    pat_ptr: Vec<usize>,
    pattern: Vec<usize>,
}

/// The symbolic analysis, shareable between factorizations of one pattern.
#[derive(Clone)]
pub struct Symbolic {
    inner: Arc<SymbolicCholesky<usize>>,
    /// `None` when faer chose a simplicial factor (small matrices).
    sn: Option<Arc<Supernodes>>,
    /// `fwd[q]`: the unknown at permuted position `q`; `None`: identity.
    fwd: Option<Arc<Vec<usize>>>,
}

impl Symbolic {
    /// The analysis of the lower triangle of `a`'s pattern (faer's defaults).
    pub fn new(a: SparseColMatRef<'_, usize, c64>) -> Result<Self, String> {
        Self::with_params(a, Default::default())
    }

    /// [`Symbolic::new`] with faer's parameters (tests force supernodes).
    fn with_params(a: SparseColMatRef<'_, usize, c64>, params: CholeskySymbolicParams<'_>) -> Result<Self, String> {
        let inner = factorize_symbolic_cholesky(a.symbolic(), Side::Lower, Default::default(), params)
            .map_err(|e| format!("{e:?}"))?;
        let n = inner.nrows();
        let sn = match inner.raw() {
            SymbolicCholeskyRaw::Supernodal(s) => {
                let ns = s.n_supernodes();
                let mut begin = s.supernode_begin()[..ns].to_vec();
                begin.push(n);
                let val_ptr = s.col_ptr_for_val()[..=ns].to_vec();
                let mut pat_ptr = Vec::with_capacity(ns + 1);
                let mut pattern = Vec::new();
                pat_ptr.push(0);
                for k in 0..ns {
                    pattern.extend_from_slice(s.supernode(k).pattern());
                    pat_ptr.push(pattern.len());
                }
                Some(Arc::new(Supernodes {
                    begin,
                    val_ptr,
                    pat_ptr,
                    pattern,
                }))
            }
            SymbolicCholeskyRaw::Simplicial(_) => None,
        };
        let fwd = inner.perm().map(|p| Arc::new(p.arrays().0.to_vec()));
        Ok(Self {
            inner: Arc::new(inner),
            sn,
            fwd,
        })
    }
}

/// A numeric `L L^H` factor.
pub struct Factor {
    symbolic: Symbolic,
    values: Vec<c64>,
}

impl Factor {
    /// Factorizes `a` (lower triangle read) with `symbolic`, which must come
    /// from `a`'s pattern. Fails when `a` is not numerically positive definite.
    pub fn new(symbolic: Symbolic, a: SparseColMatRef<'_, usize, c64>) -> Result<Self, String> {
        let inner = &symbolic.inner;
        let mut values = Vec::new();
        values
            .try_reserve_exact(inner.len_val())
            .map_err(|_| "out of memory for the factor".to_string())?;
        values.resize(inner.len_val(), c64::new(0.0, 0.0));
        let req = inner.factorize_numeric_llt_scratch::<c64>(Par::Seq, Default::default());
        let mut mem = MemBuffer::try_new(req).map_err(|_| "out of memory for the factorization".to_string())?;
        inner
            .factorize_numeric_llt::<c64>(
                &mut values,
                a,
                Side::Lower,
                Default::default(),
                Par::Seq,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|e| format!("{e:?}"))?;
        Ok(Self { symbolic, values })
    }

    /// The symbolic analysis (to factorize another matrix of the same pattern).
    pub fn symbolic(&self) -> &Symbolic {
        &self.symbolic
    }

    /// `X = A^-1 B` for a block of right-hand sides, in place (faer's solve,
    /// which pays off from a few columns on).
    pub fn solve_block(&self, b: MatMut<'_, c64>) {
        let inner = &self.symbolic.inner;
        let req = inner.solve_in_place_scratch::<c64>(b.ncols(), Par::Seq);
        let mut mem = MemBuffer::new(req);
        LltRef::new(inner, &self.values).solve_in_place_with_conj(Conj::No, b, Par::Seq, MemStack::new(&mut mem));
    }

    /// `x = A^-1 rhs`.
    pub fn solve(&self, rhs: &[c64]) -> Vec<c64> {
        let Some(sn) = &self.symbolic.sn else {
            let mut x = faer::Mat::<c64>::from_fn(rhs.len(), 1, |i, _| rhs[i]);
            self.solve_block(x.as_mut());
            return (0..rhs.len()).map(|i| x[(i, 0)]).collect();
        };
        let mut y: Vec<c64> = match &self.symbolic.fwd {
            Some(fwd) => fwd.iter().map(|&o| rhs[o]).collect(),
            None => rhs.to_vec(),
        };
        let zero = c64::new(0.0, 0.0);
        pulp::Arch::new().dispatch(Substitute {
            sn,
            values: &self.values,
            y: &mut y,
        });
        match &self.symbolic.fwd {
            Some(fwd) => {
                let mut x = vec![zero; y.len()];
                for (q, &o) in fwd.iter().enumerate() {
                    x[o] = y[q];
                }
                x
            }
            None => y,
        }
    }
}

/// Forward and backward substitution over the whole factor, as a
/// [`pulp::WithSimd`] so that the loops are compiled for the CPU's vector
/// units (AVX2 where present). Multiplications and additions stay separate
/// (no fused multiply-add) and every sum runs in a fixed order, so the
/// results do not depend on the CPU.
struct Substitute<'a> {
    sn: &'a Supernodes,
    values: &'a [c64],
    y: &'a mut [c64],
}

impl pulp::WithSimd for Substitute<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        substitute(self.sn, self.values, self.y);
    }
}

/// `y -= l * a` elementwise (complex).
#[inline(always)]
fn axpy_sub(y: &mut [c64], l: &[c64], a: c64) {
    for (yi, li) in y.iter_mut().zip(l) {
        yi.re -= li.re * a.re - li.im * a.im;
        yi.im -= li.re * a.im + li.im * a.re;
    }
}

/// `t += l * a` elementwise (complex).
#[inline(always)]
fn axpy_add(t: &mut [c64], l: &[c64], a: c64) {
    for (ti, li) in t.iter_mut().zip(l) {
        ti.re += li.re * a.re - li.im * a.im;
        ti.im += li.re * a.im + li.im * a.re;
    }
}

/// `sum_i conj(l_i) x_i`, in four interleaved partial sums (a fixed order).
#[inline(always)]
fn dot_conj(l: &[c64], x: &[c64]) -> c64 {
    let mut re = [0.0f64; 4];
    let mut im = [0.0f64; 4];
    let (lc, xc) = (l.chunks_exact(4), x.chunks_exact(4));
    let (lr, xr) = (lc.remainder(), xc.remainder());
    for (a, b) in lc.zip(xc) {
        for k in 0..4 {
            re[k] += a[k].re * b[k].re + a[k].im * b[k].im;
            im[k] += a[k].re * b[k].im - a[k].im * b[k].re;
        }
    }
    for (k, (a, b)) in lr.iter().zip(xr).enumerate() {
        re[k] += a.re * b.re + a.im * b.im;
        im[k] += a.re * b.im - a.im * b.re;
    }
    c64::new((re[0] + re[1]) + (re[2] + re[3]), (im[0] + im[1]) + (im[2] + im[3]))
}

#[inline(always)]
fn substitute(sn: &Supernodes, values: &[c64], y: &mut [c64]) {
    let zero = c64::new(0.0, 0.0);
    let mut tmp: Vec<c64> = Vec::new();
    let ns = sn.begin.len() - 1;
    for s in 0..ns {
        let (b, c) = (sn.begin[s], sn.begin[s + 1] - sn.begin[s]);
        let pat = &sn.pattern[sn.pat_ptr[s]..sn.pat_ptr[s + 1]];
        let rows = c + pat.len();
        let blk = &values[sn.val_ptr[s]..sn.val_ptr[s + 1]];
        tmp.clear();
        tmp.resize(pat.len(), zero);
        for j in 0..c {
            let col = &blk[j * rows..(j + 1) * rows];
            let yj = y[b + j] / col[j].re;
            y[b + j] = yj;
            axpy_sub(&mut y[b + j + 1..b + c], &col[j + 1..c], yj);
            axpy_add(&mut tmp, &col[c..], yj);
        }
        for (&r, t) in pat.iter().zip(&tmp) {
            y[r] -= t;
        }
    }
    for s in (0..ns).rev() {
        let (b, c) = (sn.begin[s], sn.begin[s + 1] - sn.begin[s]);
        let pat = &sn.pattern[sn.pat_ptr[s]..sn.pat_ptr[s + 1]];
        let rows = c + pat.len();
        let blk = &values[sn.val_ptr[s]..sn.val_ptr[s + 1]];
        tmp.clear();
        tmp.extend(pat.iter().map(|&r| y[r]));
        for j in (0..c).rev() {
            let col = &blk[j * rows..(j + 1) * rows];
            let acc = dot_conj(&col[c..], &tmp) + dot_conj(&col[j + 1..c], &y[b + j + 1..b + c]);
            y[b + j] = (y[b + j] - acc) / col[j].re;
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use faer::sparse::{SparseColMat, Triplet};

    /// A Hermitian positive definite matrix with complex off-diagonals on a
    /// 9-point grid stencil (big enough for faer to choose supernodes),
    /// solved by both paths.
    #[test]
    fn single_rhs_solve_matches_faer_and_the_residual_is_tiny() {
        let k = 30usize;
        let n = k * k;
        let mut trip = Vec::new();
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut diag = vec![0.1; n];
        for i in 0..k {
            for j in 0..k {
                let a = i * k + j;
                let right = j + 1 < k;
                let down = i + 1 < k;
                let diag_l = down && j > 0;
                let nbrs = [
                    down.then(|| a + k),
                    right.then(|| a + 1),
                    (down && right).then(|| a + k + 1),
                    diag_l.then(|| a + k - 1),
                ];
                for b in nbrs.into_iter().flatten() {
                    let w = c64::new(1.0 + rnd(), rnd());
                    trip.push(Triplet::new(a, b, -w));
                    trip.push(Triplet::new(b, a, -w.conj()));
                    diag[a] += w.norm();
                    diag[b] += w.norm();
                }
            }
        }
        for (i, d) in diag.iter().enumerate() {
            trip.push(Triplet::new(i, i, c64::new(*d, 0.0)));
        }
        let a = SparseColMat::<usize, c64>::try_new_from_triplets(n, n, &trip).unwrap();
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: faer::sparse::linalg::SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let sym = Symbolic::with_params(a.as_ref(), params).unwrap();
        let sn = sym.sn.as_ref().unwrap();
        assert!(
            (0..sn.begin.len() - 1).any(|s| sn.begin[s + 1] - sn.begin[s] > 8),
            "the test should cover supernodes of several columns"
        );
        let f = Factor::new(sym, a.as_ref()).unwrap();
        let rhs: Vec<c64> = (0..n).map(|_| c64::new(rnd(), rnd())).collect();
        let x = f.solve(&rhs);
        let mut xb = faer::Mat::<c64>::from_fn(n, 1, |i, _| rhs[i]);
        f.solve_block(xb.as_mut());
        let mut diff: f64 = 0.0;
        for i in 0..n {
            diff = diff.max((x[i] - xb[(i, 0)]).norm());
        }
        assert!(diff < 1e-12, "custom vs faer solve: {diff}");
        // Residual A x - rhs.
        let mut r = rhs.iter().map(|v| -v).collect::<Vec<_>>();
        for j in 0..n {
            for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                r[i] += v * x[j];
            }
        }
        let res = r.iter().map(|v| v.norm()).fold(0.0, f64::max);
        assert!(res < 1e-12, "residual {res}");
        // faer's own choice for a matrix this small is a simplicial factor;
        // the solve then goes through faer's path and gives the same x.
        let simplicial = Symbolic::new(a.as_ref()).unwrap();
        assert!(simplicial.sn.is_none());
        let xs = Factor::new(simplicial, a.as_ref()).unwrap().solve(&rhs);
        let d2 = x.iter().zip(&xs).map(|(p, q)| (p - q).norm()).fold(0.0, f64::max);
        assert!(d2 < 1e-12, "supernodal vs simplicial: {d2}");
    }
}
