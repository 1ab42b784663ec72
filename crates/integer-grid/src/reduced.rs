//! The linearized ARAP energy reduced to the translation unknowns.
//!
//! With the seamless map's per-face best rotations `R_f` held fixed, the ARAP
//! energy in grid units (frames scaled by `s`) is the global step's quadratic
//! `E(x) = x^H H x - 2 s Re(x^H b) + s^2 c`, `H = P^H L P` (incflat-arap;
//! the cotangent weights do not change with the scale, the right-hand side
//! scales with it). Split `x = (x_v, x_t)` into vertex references and
//! translations. For fixed `x_t` the best `x_v` solves
//! `H_vv x_v = s b_v - H_vt x_t`; what is left is the dense problem
//! `E(x_t) = x_t^H S x_t - 2 s Re(x_t^H g) + const` with the Schur complement
//! `S = H_tt - H_tv H_vv^-1 H_vt` and `g = b_t - H_tv H_vv^-1 b_v`: a few
//! hundred unknowns at most (one per free seam chain). `H_vv^-1 H_vt` is
//! computed in blocks of up to 64 right-hand sides with one sparse factorization,
//! which the vertex solve after the rounding reuses.

use faer::c64;
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::Mat;

use incflat_arap::global::{global_matrix, global_rhs, System};
use incflat_arap::{ArapError, Frame, SeamlessSpace};
use incflat_mesh::{FaceData, ManifoldMesh};

/// The reduced problem (at scale 1).
pub struct Reduced {
    /// Vertex-reference unknowns.
    pub n_v: usize,
    /// Translation unknowns.
    pub n_t: usize,
    /// `H_vv`, factorized (`None` when there are no vertex unknowns).
    hvv: Option<System>,
    /// Column `j` of `H_vt`: `(row, value)`.
    hvt: Vec<Vec<(usize, c64)>>,
    /// `b_v` at scale 1.
    b_v: Vec<c64>,
    /// The Schur complement `S` (`n_t x n_t`, Hermitian positive definite).
    pub s: Mat<c64>,
    /// `g` at scale 1.
    pub g: Vec<c64>,
    /// The diagonal of `H_vv`.
    pub diag: Vec<f64>,
}

const BLOCK: usize = 64;

/// Builds the reduced problem of the energy with rotations `rot` (one unit
/// complex number per face) on `space`, with `frames` at scale 1.
pub fn reduce(
    mesh: &ManifoldMesh,
    space: &SeamlessSpace,
    frames: &FaceData<Frame>,
    rot: &[c64],
    n_v: usize,
) -> Result<Reduced, ArapError> {
    let n = space.n_unknowns();
    let n_t = n - n_v;
    let h = global_matrix(mesh, space, frames)?;
    let b = global_rhs(mesh, space, frames, rot, None);
    // H_vv straight from H's columns (sorted rows, so a valid CSC matrix):
    // the same matrix as through triplets, without their sort.
    let mut col_ptr = Vec::with_capacity(n_v + 1);
    let mut row_idx = Vec::new();
    let mut vals = Vec::new();
    col_ptr.push(0usize);
    let mut diag = vec![0.0; n_v];
    let mut hvt: Vec<Vec<(usize, c64)>> = vec![Vec::new(); n_t];
    let mut s = Mat::<c64>::zeros(n_t, n_t);
    for j in 0..n {
        for (&i, &v) in h.row_idx_of_col_raw(j).iter().zip(h.val_of_col(j)) {
            match (i < n_v, j < n_v) {
                (true, true) => {
                    if i == j {
                        diag[i] = v.re;
                    }
                    row_idx.push(i);
                    vals.push(v);
                }
                (true, false) => hvt[j - n_v].push((i, v)),
                (false, false) => s[(i - n_v, j - n_v)] = v,
                (false, true) => {}
            }
        }
        if j < n_v {
            col_ptr.push(row_idx.len());
        }
    }
    let hvv = if n_v > 0 {
        let sym = SymbolicSparseColMat::new_checked(n_v, n_v, col_ptr, None, row_idx);
        let m = SparseColMat::<usize, c64>::new(sym, vals);
        Some(System::from_matrix(&m)?)
    } else {
        None
    };
    let b_v = b[..n_v].to_vec();
    let mut g = b[n_v..].to_vec();
    if let Some(sys) = &hvv {
        // g = b_t - H_tv H_vv^-1 b_v.
        let z = sys.solve(&b_v);
        for (gi, col) in g.iter_mut().zip(&hvt) {
            *gi -= col.iter().map(|&(k, a)| a.conj() * z[k]).sum::<c64>();
        }
        // S = H_tt - H_tv (H_vv^-1 H_vt), in blocks of columns.
        let mut j0 = 0;
        while j0 < n_t {
            let nb = BLOCK.min(n_t - j0);
            let mut x = Mat::<c64>::zeros(n_v, nb);
            for c in 0..nb {
                for &(k, a) in &hvt[j0 + c] {
                    x[(k, c)] = a;
                }
            }
            sys.solve_block(x.as_mut());
            for i in 0..n_t {
                for c in 0..nb {
                    let dotp: c64 = hvt[i].iter().map(|&(k, a)| a.conj() * x[(k, c)]).sum();
                    s[(i, j0 + c)] -= dotp;
                }
            }
            j0 += nb;
        }
    }
    // Symmetrize the round-off.
    for i in 0..n_t {
        for j in 0..i {
            let m = (s[(i, j)] + s[(j, i)].conj()) * 0.5;
            s[(i, j)] = m;
            s[(j, i)] = m.conj();
        }
        s[(i, i)] = c64::new(s[(i, i)].re, 0.0);
    }
    Ok(Reduced {
        n_v,
        n_t,
        hvv,
        hvt,
        b_v,
        s,
        g,
        diag,
    })
}

impl Reduced {
    /// The best vertex references for translations `x_t` at scale `scale`:
    /// `H_vv x_v = scale b_v - H_vt x_t`.
    pub fn vertex_refs(&self, scale: f64, x_t: &[c64]) -> Vec<c64> {
        let Some(sys) = &self.hvv else {
            return Vec::new();
        };
        let mut rhs: Vec<c64> = self.b_v.iter().map(|b| b * scale).collect();
        for (col, &t) in self.hvt.iter().zip(x_t) {
            for &(k, a) in col {
                rhs[k] -= a * t;
            }
        }
        sys.solve(&rhs)
    }

    /// `H_vv^-1 r` (the preconditioner of the minimization with the
    /// translations fixed); `r` has `n_v` entries.
    pub fn solve_vertices(&self, r: &[c64]) -> Vec<c64> {
        match &self.hvv {
            Some(sys) => sys.solve(r),
            None => Vec::new(),
        }
    }
}
