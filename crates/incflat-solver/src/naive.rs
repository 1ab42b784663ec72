//! The reference path: for every solve, the reduced KKT system of exactly the
//! current constraint set, in the original (unscaled) variables
//! `[D L_C^T; L_C 0]`, factorized from scratch with faer's sparse LU (COLAMD
//! ordering, partial pivoting). Slow but independent of the `LDL^T`
//! machinery of the incremental path.

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::Lu;
use faer::sparse::{SparseColMat, Triplet};
use faer::Mat;

use super::kkt::Problem;
use super::SolveError;

pub(super) struct NaiveSystem {
    lu: Lu<usize, f64>,
    /// Constrained vertices, in increasing order (row `n + c` of the system).
    cons: Vec<usize>,
}

impl NaiveSystem {
    pub(super) fn new(p: &Problem, c: &[bool], areas: &[f64]) -> Result<Self, SolveError> {
        let n = p.n;
        let cons: Vec<usize> = (0..n).filter(|&i| c[i]).collect();
        let dim = n + cons.len();
        let mut trip = Vec::with_capacity(n + 2 * cons.len() * 8);
        for (j, &a) in areas.iter().enumerate() {
            trip.push(Triplet::new(j, j, a));
        }
        for (r, &i) in cons.iter().enumerate() {
            for (&j, &v) in p.lap.rows(i).iter().zip(p.lap.vals(i)) {
                trip.push(Triplet::new(n + r, j, v));
                trip.push(Triplet::new(j, n + r, v));
            }
        }
        let a = SparseColMat::try_new_from_triplets(dim, dim, &trip)
            .map_err(|e| SolveError::Factorization(format!("assembling the reduced KKT matrix: {e:?}")))?;
        let lu = a
            .sp_lu()
            .map_err(|e| SolveError::Factorization(format!("sparse LU of the reduced KKT matrix: {e:?}")))?;
        Ok(Self { lu, cons })
    }

    /// Applies the inverse of the reduced KKT matrix to a residual given in
    /// the solver's scaled coordinates `[r1 (u rows); r2 (mu rows)]`, and
    /// returns the correction in the same coordinates.
    pub(super) fn apply_inverse(&self, p: &Problem, r: &[f64]) -> Result<Vec<f64>, SolveError> {
        let n = p.n;
        let dim = n + self.cons.len();
        // Scaled row j of the stationarity block = original row / sqrt(a_j);
        // scaled constraint row i = s_i * original row.
        let mut rhs = Mat::<f64>::zeros(dim, 1);
        for j in 0..n {
            rhs[(j, 0)] = r[j] * p.sqrt_a[j];
        }
        for (c, &i) in self.cons.iter().enumerate() {
            let k = p.lam_of(i).ok_or(SolveError::NotConstrainable { vertex: i })?;
            rhs[(n + c, 0)] = r[n + k] / p.scale[i];
        }
        self.lu.solve_in_place(rhs.as_mut());
        let mut out = vec![0.0; r.len()];
        for j in 0..n {
            out[j] = rhs[(j, 0)] * p.sqrt_a[j];
        }
        for (c, &i) in self.cons.iter().enumerate() {
            let k = p.lam_of(i).ok_or(SolveError::NotConstrainable { vertex: i })?;
            out[n + k] = rhs[(n + c, 0)] / p.scale[i];
        }
        Ok(out)
    }
}
