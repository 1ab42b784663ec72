//! The global step: the Hermitian system on the seamless space, its assembly
//! and its right-hand side; and seamless LSCM (a start for comparison).
//!
//! # Energy and global step
//! `E(u, R) = sum_f A_f ||J_f - R_f||_F^2` (eq. 9 summed; the paper's eq. 5 has an
//! extra 1/2). With `r_f` the rotation as a unit complex number and `cot_c` the
//! cotangent at the corner opposite edge `(a, b)` of face `f`,
//! `E = sum_f sum_edges 1/2 cot_c |u_a - u_b - r_f (x_a - x_b)|^2`, a Hermitian
//! quadratic in the wedge values. On the seamless space `u = P x` the global step
//! solves `H x = P^H b(R)` with `H = P^H L P`, `L` the cotangent Laplacian of the
//! cut mesh: `H` does not depend on the rotations and is factorized once.
//!

use faer::c64;
use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Col, Side};

use incflat_mesh::{FaceData, ManifoldMesh, VertexData};

use crate::energy::Frame;
use crate::seamless::{SeamlessSpace, Unknown};
use crate::ArapError;
use discrete_geometry::vec3::{dot, sub};

/// A Hermitian positive definite system, factorized once.
pub struct System {
    llt: Llt<usize, c64>,
    /// The ordering and symbolic analysis (reference-counted, shared with `llt`).
    symbolic: SymbolicLlt<usize>,
    n: usize,
}

impl System {
    pub(crate) fn new(n: usize, trip: &[Triplet<usize, usize, c64>]) -> Result<Self, ArapError> {
        Self::with_symbolic(n, trip, None)
    }

    /// Factorizes the triplets' matrix, reusing `symbolic` (the ordering and
    /// symbolic analysis of another system with the same triplet positions)
    /// when given.
    fn with_symbolic(
        n: usize,
        trip: &[Triplet<usize, usize, c64>],
        symbolic: Option<&SymbolicLlt<usize>>,
    ) -> Result<Self, ArapError> {
        let fail = |e: String| ArapError::Factorization(e);
        let a = csc_from_triplets(n, trip)?;
        let symbolic = match symbolic {
            Some(s) => s.clone(),
            None => SymbolicLlt::try_new(a.symbolic(), Side::Lower).map_err(|e| fail(format!("{e:?}")))?,
        };
        let llt = Llt::try_new_with_symbolic(symbolic.clone(), a.as_ref(), Side::Lower)
            .map_err(|e| fail(format!("{e:?}")))?;
        Ok(System { llt, symbolic, n })
    }

    /// Factorizes a Hermitian positive definite matrix given in full (both
    /// triangles; the lower one is read).
    pub fn from_matrix(a: &SparseColMat<usize, c64>) -> Result<Self, ArapError> {
        let fail = |e: String| ArapError::Factorization(e);
        let symbolic = SymbolicLlt::try_new(a.symbolic(), Side::Lower).map_err(|e| fail(format!("{e:?}")))?;
        let llt = Llt::try_new_with_symbolic(symbolic.clone(), a.as_ref(), Side::Lower)
            .map_err(|e| fail(format!("{e:?}")))?;
        Ok(System {
            llt,
            symbolic,
            n: a.nrows(),
        })
    }

    /// The dimension.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// `X = A^-1 B` for a block of right-hand sides, in place (`b` has `dim` rows).
    pub fn solve_block(&self, b: faer::MatMut<'_, c64>) {
        self.llt.solve_in_place_with_conj(faer::Conj::No, b);
    }

    fn symbolic(&self) -> &SymbolicLlt<usize> {
        &self.symbolic
    }

    /// `x = A^-1 rhs`.
    pub fn solve(&self, rhs: &[c64]) -> Vec<c64> {
        let mut x = Col::<c64>::from_fn(self.n, |i| rhs[i]);
        self.llt.solve_in_place_with_conj(faer::Conj::No, x.as_mat_mut());
        (0..self.n).map(|i| x[i]).collect()
    }
}

/// The `n x n` matrix of the triplets, duplicates summed in input order.
///
/// A counting sort by column (stable), then a stable sort by row within
/// each column: the sum order depends only on the triplets' order, and
/// this is several times faster than faer's general `try_new_from_triplets`
/// on the million triplets of a 100K-face mesh (most columns hold a few dozen).
fn csc_from_triplets(n: usize, trip: &[Triplet<usize, usize, c64>]) -> Result<SparseColMat<usize, c64>, ArapError> {
    let mut col_ptr = vec![0usize; n + 1];
    for t in trip {
        if t.row >= n || t.col >= n {
            return Err(ArapError::Factorization(format!(
                "entry ({}, {}) outside the {n} x {n} matrix",
                t.row, t.col
            )));
        }
        col_ptr[t.col + 1] += 1;
    }
    for j in 0..n {
        col_ptr[j + 1] += col_ptr[j];
    }
    let mut next = col_ptr.clone();
    let mut order = vec![0u32; trip.len()];
    for (k, t) in trip.iter().enumerate() {
        order[next[t.col]] = k as u32;
        next[t.col] += 1;
    }
    let mut out_ptr = Vec::with_capacity(n + 1);
    let mut rows = Vec::with_capacity(trip.len() / 2);
    let mut vals = Vec::with_capacity(trip.len() / 2);
    out_ptr.push(0usize);
    for j in 0..n {
        let seg = &mut order[col_ptr[j]..col_ptr[j + 1]];
        // Stable sort by row: insertion sort for the short columns of vertex
        // unknowns, merge sort for the long ones of translation unknowns.
        if seg.len() > 32 {
            seg.sort_by_key(|&k| trip[k as usize].row);
        } else {
            for a in 1..seg.len() {
                let k = seg[a];
                let r = trip[k as usize].row;
                let mut b = a;
                while b > 0 && trip[seg[b - 1] as usize].row > r {
                    seg[b] = seg[b - 1];
                    b -= 1;
                }
                seg[b] = k;
            }
        }
        let start = rows.len();
        for &k in seg.iter() {
            let t = &trip[k as usize];
            if rows.len() > start && rows[rows.len() - 1] == t.row {
                let last = vals.len() - 1;
                vals[last] += t.val;
            } else {
                rows.push(t.row);
                vals.push(t.val);
            }
        }
        out_ptr.push(rows.len());
    }
    let sym = faer::sparse::SymbolicSparseColMat::new_checked(n, n, out_ptr, None, rows);
    Ok(SparseColMat::new(sym, vals))
}

/// Adds `w conj(q) q^T` (upper and lower) to the triplets, for `q` the reduced
/// row of `sum_c g_c u_{w_c}`.
fn push_outer(trip: &mut Vec<Triplet<usize, usize, c64>>, q: &[(u32, c64)], w: f64) {
    for &(j, cj) in q {
        for &(k, ck) in q {
            trip.push(Triplet::new(j as usize, k as usize, cj.conj() * ck * w));
        }
    }
}

/// Merges reduced rows: `sum_c g_c P_{w_c}`.
pub fn combine(space: &SeamlessSpace, terms: &[(usize, c64)], out: &mut Vec<(u32, c64)>) {
    out.clear();
    for &(w, g) in terms {
        for &(j, c) in space.row(w) {
            out.push((j, g * c));
        }
    }
    out.sort_by_key(|p| p.0);
    let mut merged: Vec<(u32, c64)> = Vec::with_capacity(out.len());
    for &(j, c) in out.iter() {
        match merged.last_mut() {
            Some((k, d)) if *k == j => *d += c,
            _ => merged.push((j, c)),
        }
    }
    *out = merged;
}

/// The right-hand side `P^H b(R)` of the global step: targets `J_f = r_f`, or
/// with `shape` (per face `(p, q)`, the map `z -> p z + q conj(z)`) the
/// targets `J_f = r_f A_f`.
pub fn global_rhs(
    mesh: &ManifoldMesh,
    space: &SeamlessSpace,
    frames: &FaceData<Frame>,
    rot: &[c64],
    shape: Option<&[(c64, c64)]>,
) -> Vec<c64> {
    let cw = space.cut().corner_wedge().as_slice();
    let mut b = vec![c64::new(0.0, 0.0); space.n_wedges()];
    for f in mesh.face_ids() {
        let fr = &frames[f];
        let r = rot[f.index()];
        let (p, q) = shape.map_or((c64::new(1.0, 0.0), c64::new(0.0, 0.0)), |s| s[f.index()]);
        for c in 0..3 {
            let (i, j) = ((c + 1) % 3, (c + 2) % 3);
            let d = fr.x[i] - fr.x[j];
            let beta = r * (p * d + q * d.conj()) * fr.half_cot[c];
            b[cw[3 * f.index() + i] as usize] += beta;
            b[cw[3 * f.index() + j] as usize] -= beta;
        }
    }
    space.project(&b)
}

/// `H = P^H L P`, the global step's matrix, factorized (with the symbolic
/// analysis of `like`, a global system of the same mesh and space, if given:
/// the pattern depends only on those).
pub fn global_system(
    mesh: &ManifoldMesh,
    space: &SeamlessSpace,
    frames: &FaceData<Frame>,
    like: Option<&System>,
) -> Result<System, ArapError> {
    let trip = global_triplets(mesh, space, frames);
    System::with_symbolic(space.n_unknowns(), &trip, like.map(System::symbolic)).map_err(|e| match e {
        // The matrix is block diagonal by component: name the failing block.
        ArapError::Factorization(msg) => match failing_component(&trip, &unknown_components(mesh, space)) {
            Some(c) => ArapError::Factorization(format!("component {c}: {msg}")),
            None => ArapError::Factorization(msg),
        },
        other => other,
    })
}

/// The triplets of `H = P^H L P` (duplicates not yet summed), in a fixed order.
fn global_triplets(
    mesh: &ManifoldMesh,
    space: &SeamlessSpace,
    frames: &FaceData<Frame>,
) -> Vec<Triplet<usize, usize, c64>> {
    let cw = space.cut().corner_wedge().as_slice();
    let mut trip = Vec::with_capacity(12 * mesh.n_faces());
    let mut q = Vec::new();
    for f in mesh.face_ids() {
        let fr = &frames[f];
        for c in 0..3 {
            let (i, j) = ((c + 1) % 3, (c + 2) % 3);
            let terms = [
                (cw[3 * f.index() + i] as usize, c64::new(1.0, 0.0)),
                (cw[3 * f.index() + j] as usize, c64::new(-1.0, 0.0)),
            ];
            combine(space, &terms, &mut q);
            push_outer(&mut trip, &q, fr.half_cot[c]);
        }
    }
    trip
}

/// `H = P^H L P` assembled (both triangles), without factorizing it: for
/// stages that work on blocks of it (the integer-grid stage's Schur complement
/// onto the translation unknowns).
pub fn global_matrix(
    mesh: &ManifoldMesh,
    space: &SeamlessSpace,
    frames: &FaceData<Frame>,
) -> Result<SparseColMat<usize, c64>, ArapError> {
    csc_from_triplets(space.n_unknowns(), &global_triplets(mesh, space, frames))
}

/// The component of every unknown (that of the faces whose wedges use it).
fn unknown_components(mesh: &ManifoldMesh, space: &SeamlessSpace) -> Vec<usize> {
    let cw = space.cut().corner_wedge().as_slice();
    let mut comp = vec![0; space.n_unknowns()];
    for f in mesh.face_ids() {
        for i in 0..3 {
            for &(j, _) in space.row(cw[3 * f.index() + i] as usize) {
                comp[j as usize] = mesh.face_component(f).index();
            }
        }
    }
    comp
}

/// For a failed factorization of a block-diagonal matrix (`comp[i]`: the
/// block of unknown `i`): the first block that does not factorize on its own
/// (`None` if every block does). Only on the error path.
fn failing_component(trip: &[Triplet<usize, usize, c64>], comp: &[usize]) -> Option<usize> {
    let n_comp = comp.iter().max().map_or(0, |&c| c + 1);
    let mut local = vec![0usize; comp.len()];
    let mut size = vec![0usize; n_comp];
    for (i, &c) in comp.iter().enumerate() {
        local[i] = size[c];
        size[c] += 1;
    }
    (0..n_comp).find(|&c| {
        let block: Vec<_> = trip
            .iter()
            .filter(|t| comp[t.row] == c && comp[t.col] == c)
            .map(|t| Triplet::new(local[t.row], local[t.col], t.val))
            .collect();
        System::new(size[c], &block).is_err()
    })
}

/// Seamless LSCM (see the module docs).
pub(crate) fn lscm(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    space: &SeamlessSpace,
    frames: &FaceData<Frame>,
) -> Result<Vec<c64>, ArapError> {
    let n = space.n_unknowns();
    // Per component, fix the vertex unknown farthest from the pin at that distance.
    let mut value: Vec<Option<c64>> = vec![None; n];
    let pin_pos: Vec<Option<[f64; 3]>> = space
        .pins()
        .iter()
        .map(|p| match p {
            Unknown::Vertex(v) => Some(positions[*v]),
            Unknown::Translation(_) => None,
        })
        .collect();
    let mut best: Vec<Option<(f64, usize)>> = vec![None; mesh.n_components()];
    for (j, u) in space.unknowns().iter().enumerate() {
        if let Unknown::Vertex(v) = *u {
            let comp = mesh.vertex_component(v).index();
            let d = pin_pos
                .get(comp)
                .copied()
                .flatten()
                .map(|p| dot(sub(positions[v], p), sub(positions[v], p)).sqrt())
                .unwrap_or(1.0);
            if best[comp].is_none_or(|(bd, _)| d > bd) {
                best[comp] = Some((d, j));
            }
        }
    }
    for (d, j) in best.into_iter().flatten() {
        value[j] = Some(c64::new(d, 0.0));
    }
    // Reduced indices of the remaining unknowns.
    let mut idx = vec![usize::MAX; n];
    let mut m = 0;
    for j in 0..n {
        if value[j].is_none() {
            idx[j] = m;
            m += 1;
        }
    }
    let cw = space.cut().corner_wedge().as_slice();
    let mut trip = Vec::new();
    let mut rhs = vec![c64::new(0.0, 0.0); m];
    let mut q = Vec::new();
    for f in mesh.face_ids() {
        let fr = &frames[f];
        let (e1, e2) = (fr.x[1] - fr.x[0], fr.x[2] - fr.x[0]);
        let det = e1 * e2.conj() - e1.conj() * e2;
        // beta = ((e2 - e1) u0 - e2 u1 + e1 u2) / det.
        let g = [(e2 - e1) / det, -e2 / det, e1 / det];
        let terms: Vec<(usize, c64)> = (0..3).map(|c| (cw[3 * f.index() + c] as usize, g[c])).collect();
        combine(space, &terms, &mut q);
        let w = 2.0 * fr.area;
        for &(j, cj) in &q {
            if value[j as usize].is_some() {
                continue;
            }
            for &(k, ck) in &q {
                let h = cj.conj() * ck * w;
                match value[k as usize] {
                    Some(val) => rhs[idx[j as usize]] -= h * val,
                    None => trip.push(Triplet::new(idx[j as usize], idx[k as usize], h)),
                }
            }
        }
    }
    let x = if m > 0 {
        System::new(m, &trip)?.solve(&rhs)
    } else {
        Vec::new()
    };
    Ok((0..n).map(|j| value[j].unwrap_or_else(|| x[idx[j]])).collect())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// The direct assembly gives faer's matrix: same pattern, duplicates
    /// summed (in input order, which for these exactly representable values
    /// makes every entry equal), including a long column (more than 32
    /// entries, the merge-sort path); an entry outside the matrix is an error.
    #[test]
    fn csc_from_triplets_matches_faer() {
        let n = 40;
        let mut trip = Vec::new();
        let mut seed = 99u64;
        for k in 0..600usize {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let (i, j) = (
                (seed >> 20) as usize % n,
                if k % 3 == 0 { 7 } else { (seed >> 40) as usize % n },
            );
            trip.push(Triplet::new(i, j, c64::new((k % 7) as f64 - 3.0, (k % 5) as f64 * 0.5)));
        }
        let ours = csc_from_triplets(n, &trip).unwrap();
        let theirs = SparseColMat::<usize, c64>::try_new_from_triplets(n, n, &trip).unwrap();
        assert!(ours.col_ptr()[8] - ours.col_ptr()[7] > 32);
        assert_eq!(ours.col_ptr(), theirs.col_ptr());
        assert_eq!(ours.row_idx(), theirs.row_idx());
        assert_eq!(ours.val(), theirs.val());
        let bad = [Triplet::new(0, n, c64::new(1.0, 0.0))];
        assert!(matches!(csc_from_triplets(n, &bad), Err(ArapError::Factorization(_))));
    }

    /// A failed factorization names the block (component) that fails alone.
    #[test]
    fn failing_component_finds_the_indefinite_block() {
        let one = c64::new(1.0, 0.0);
        // Block 0: unknowns 0, 2 (positive definite); block 1: unknowns 1, 3,
        // [[1, 2], [2, 1]] (indefinite).
        let trip = vec![
            Triplet::new(0, 0, one * 2.0),
            Triplet::new(2, 2, one * 2.0),
            Triplet::new(0, 2, one),
            Triplet::new(2, 0, one),
            Triplet::new(1, 1, one),
            Triplet::new(3, 3, one),
            Triplet::new(1, 3, one * 2.0),
            Triplet::new(3, 1, one * 2.0),
        ];
        assert!(System::new(4, &trip).is_err());
        assert_eq!(failing_component(&trip, &[0, 1, 0, 1]), Some(1));
        // Both blocks positive definite: nothing to name.
        let mut pd = trip.clone();
        pd[4] = Triplet::new(1, 1, one * 3.0);
        pd[5] = Triplet::new(3, 3, one * 3.0);
        assert!(System::new(4, &pd).is_ok());
        assert_eq!(failing_component(&pd, &[0, 1, 0, 1]), None);
    }
}
