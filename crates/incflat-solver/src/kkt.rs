//! The validated problem data shared by both solver paths: a sorted CSC copy
//! of `L`, the areas, the constraint-row scaling and the constrainable index map.

use faer::sparse::SparseColMatRef;

use super::SolveError;

/// Sorted, duplicate-free CSC copy of a square matrix.
pub(super) struct Csc {
    pub(super) n: usize,
    col_ptr: Vec<usize>,
    row: Vec<usize>,
    val: Vec<f64>,
}

impl Csc {
    pub(super) fn from_faer(a: SparseColMatRef<'_, usize, f64>) -> Self {
        let n = a.ncols();
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row = Vec::new();
        let mut val = Vec::new();
        col_ptr.push(0);
        let mut pairs: Vec<(usize, f64)> = Vec::new();
        for j in 0..n {
            pairs.clear();
            pairs.extend(a.row_idx_of_col(j).zip(a.val_of_col(j).iter().copied()));
            pairs.sort_by_key(|&(i, _)| i);
            let start = row.len();
            for &(i, v) in &pairs {
                if row.len() > start && row[row.len() - 1] == i {
                    let last = val.len() - 1;
                    val[last] += v;
                } else {
                    row.push(i);
                    val.push(v);
                }
            }
            col_ptr.push(row.len());
        }
        Self { n, col_ptr, row, val }
    }

    pub(super) fn rows(&self, j: usize) -> &[usize] {
        &self.row[self.col_ptr[j]..self.col_ptr[j + 1]]
    }

    pub(super) fn vals(&self, j: usize) -> &[f64] {
        &self.val[self.col_ptr[j]..self.col_ptr[j + 1]]
    }

    /// Entry `(i, j)` (zero if structurally absent).
    pub(super) fn get(&self, i: usize, j: usize) -> Option<f64> {
        let r = self.rows(j);
        r.binary_search(&i).ok().map(|k| self.vals(j)[k])
    }

    /// The column pointers and row indices (the pattern).
    pub(super) fn pattern(&self) -> (&[usize], &[usize]) {
        (&self.col_ptr, &self.row)
    }

    /// `(L x)_i` for symmetric `L`: column `i` dotted with `x`.
    pub(super) fn row_dot(&self, i: usize, x: &[f64]) -> f64 {
        let mut acc = 0.0;
        for (&j, &v) in self.rows(i).iter().zip(self.vals(i)) {
            acc += v * x[j];
        }
        acc
    }
}

/// Validated inputs.
pub(super) struct Problem {
    pub(super) n: usize,
    pub(super) lap: Csc,
    pub(super) sqrt_a: Vec<f64>,
    /// Row scaling `s_i = 1 / ||L_{i,:} D^{-1/2}||` (constrainable vertices; 0 elsewhere).
    pub(super) scale: Vec<f64>,
    /// `lam_index[i]` = index `k` of vertex `i`'s multiplier, `usize::MAX` if not constrainable.
    lam_index: Vec<usize>,
    /// Vertex of multiplier `k`.
    pub(super) lam_vertex: Vec<usize>,
    /// [`crate::diagonal_spread`] of the Laplacian.
    pub(super) spread: f64,
}

impl Problem {
    pub(super) fn new(
        laplacian: SparseColMatRef<'_, usize, f64>,
        areas: &[f64],
        constrainable: &[bool],
    ) -> Result<Self, SolveError> {
        let n = laplacian.nrows();
        if laplacian.ncols() != n {
            return Err(SolveError::Dimension {
                what: "laplacian columns",
                expected: n,
                got: laplacian.ncols(),
            });
        }
        for (what, got) in [("areas", areas.len()), ("constrainable", constrainable.len())] {
            if got != n {
                return Err(SolveError::Dimension { what, expected: n, got });
            }
        }
        if n == 0 {
            return Err(SolveError::Empty);
        }
        if let Some(v) = areas.iter().position(|a| !(a.is_finite() && *a > 0.0)) {
            return Err(SolveError::BadArea {
                vertex: v,
                area: areas[v],
            });
        }
        let lap = Csc::from_faer(laplacian);
        let mut max_abs: f64 = 0.0;
        for j in 0..n {
            for &v in lap.vals(j) {
                if !v.is_finite() {
                    return Err(SolveError::NonFiniteInput("laplacian"));
                }
                max_abs = max_abs.max(v.abs());
            }
        }
        for j in 0..n {
            for (&i, &v) in lap.rows(j).iter().zip(lap.vals(j)) {
                let t = lap.get(j, i).unwrap_or(0.0);
                if (t - v).abs() > 1e-12 * max_abs {
                    return Err(SolveError::NotSymmetric { row: i, col: j });
                }
            }
        }
        let spread = crate::diagonal_spread(laplacian);
        let sqrt_a: Vec<f64> = areas.iter().map(|a| a.sqrt()).collect();
        let mut lam_index = vec![usize::MAX; n];
        let mut lam_vertex = Vec::new();
        let mut scale = vec![0.0; n];
        for i in 0..n {
            if !constrainable[i] {
                continue;
            }
            let mut s2 = 0.0;
            for (&j, &v) in lap.rows(i).iter().zip(lap.vals(i)) {
                s2 += v * v / areas[j];
            }
            if !s2.is_finite() || s2 <= 0.0 {
                return Err(SolveError::ZeroConstraintRow { vertex: i });
            }
            scale[i] = 1.0 / s2.sqrt();
            lam_index[i] = lam_vertex.len();
            lam_vertex.push(i);
        }
        Ok(Self {
            n,
            lap,
            sqrt_a,
            scale,
            lam_index,
            lam_vertex,
            spread,
        })
    }

    /// Multiplier index of vertex `i`, if it is constrainable.
    pub(super) fn lam_of(&self, i: usize) -> Option<usize> {
        match self.lam_index[i] {
            usize::MAX => None,
            k => Some(k),
        }
    }

    /// The scaled constraint row `bhat_i = s_i L_{i,:} D^{-1/2}` as (phi index, value) pairs.
    pub(super) fn bhat_row(&self, i: usize, out: &mut Vec<(usize, f64)>) {
        out.clear();
        let s = self.scale[i];
        for (&j, &v) in self.lap.rows(i).iter().zip(self.lap.vals(i)) {
            out.push((j, s * v / self.sqrt_a[j]));
        }
    }

    /// `bhat_i . u` for a vector `u` indexed like `phi` (length >= n).
    pub(super) fn bhat_dot(&self, i: usize, u: &[f64]) -> f64 {
        let s = self.scale[i];
        let mut acc = 0.0;
        for (&j, &v) in self.lap.rows(i).iter().zip(self.lap.vals(i)) {
            acc += v / self.sqrt_a[j] * u[j];
        }
        s * acc
    }
}
