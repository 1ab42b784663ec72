//! The integer conditions of an integer-grid map as complex-linear functionals,
//! and a basis of them whose integrality implies all of them.
//!
//! # Unknowns
//! The seamless space gives `u = P x` with `x = (x_v, x_t)`: `n_v` vertex
//! references first, then `n_t` free translations (incflat-arap's order). It
//! pins one unknown per component against the energy's translation freedom;
//! the integer conditions are not translation invariant, so one global
//! translation `d_c` per component comes back: the map is `u = P x + d`.
//!
//! # Conditions (QUADS.md 1.1 and 1.2)
//! - chain `c` with rotation `k_c`: at its first vertex `a`, with `L` the face
//!   on the left of the walk `a -> b` along its first edge and `R` the other,
//!   `t'_c = u_R(a) - i^k u_L(a) = (P_R - i^k P_L) x + (1 - i^k) d` must lie in
//!   `Z[i]` (the same translation holds along the whole chain, so one point
//!   suffices);
//! - cone `v`: its value in one wedge, `P_w x + d`, must lie in `Z[i]` (its
//!   other wedges differ from it by the transitions, so they follow).
//!
//! The vertex references cancel in both (a cone's reference is fixed by the
//! translations; at a regular vertex the two sides differ by exactly the
//! transition), so every condition is a functional of `y = (x_t, d)` alone, of
//! dimension `n = n_t + #components`, with dyadic Gaussian-rational
//! coefficients. This is checked, not assumed.
//!
//! # The basis
//! The valid `y` form a lattice `{y : c . y in Z[i] for every condition c}`.
//! Its integer variables are a basis of the `Z[i]`-module the condition rows
//! generate, computed exactly: the rows are scaled by a power of two to
//! Gaussian integers (their coefficients are dyadic) and brought to echelon
//! form by Euclidean elimination over `Z[i]` ([`module_basis`]). The basis
//! rows generate the same module as the conditions, so integral basis values
//! imply every condition and the other way round. Why not simply a maximal
//! independent subset of the conditions: a chain next to a cone of index 1
//! can be `(1 + i)/2` times a combination of the others (the cone's closure
//! divides by `1 - i`), so rounding such a subset could leave no integer
//! value for the rest (seen on elephant and fertility).

use faer::c64;

use incflat_arap::{ipow, SeamlessSpace, Unknown};
use incflat_mesh::{EdgeData, ManifoldMesh, VertexId};

use crate::GridError;

/// What a condition constrains.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum What {
    /// The position of a cone.
    Cone {
        /// The vertex.
        vertex: VertexId,
        /// Its index.
        k: i32,
    },
    /// The translation of a seam chain.
    Chain {
        /// Index into the seam chains.
        chain: u32,
        /// Its rotation (walking direction).
        k: u8,
    },
}

/// One integer condition: `row . y` must lie in `Z[i]`.
#[derive(Clone, Debug)]
pub struct Condition {
    /// What it constrains.
    pub what: What,
    /// Dense coefficients on `y = (x_t, d)`.
    pub row: Vec<c64>,
    /// The wedges whose values define it: `(wedge, coefficient)` (for measuring
    /// it on a map directly).
    pub wedges: Vec<(usize, c64)>,
    /// Its component (the index of its `d`).
    pub component: usize,
}

/// The conditions and a basis of them.
#[derive(Clone, Debug)]
pub struct Lattice {
    /// Vertex-reference unknowns (the first `n_v` entries of `x`).
    pub n_v: usize,
    /// Translation unknowns (`x[n_v..]`, and `y[..n_t]`).
    pub n_t: usize,
    /// Components (`y[n_t..]` holds their translations `d`).
    pub n_comp: usize,
    /// Every condition: cones (by vertex id), then chains (by index).
    pub conditions: Vec<Condition>,
    /// The integer variables: a basis of the module the conditions generate.
    pub basis: Vec<Variable>,
}

/// One integer variable: `row . y` must lie in `Z[i]`.
#[derive(Clone, Debug)]
pub struct Variable {
    /// Dense coefficients on `y`.
    pub row: Vec<c64>,
    /// The condition it equals, when it is one (up to a unit).
    pub condition: Option<usize>,
}

impl Lattice {
    /// `y`'s dimension.
    pub fn dim(&self) -> usize {
        self.n_t + self.n_comp
    }

    /// The value of condition `i` at `y`.
    pub fn value(&self, i: usize, y: &[c64]) -> c64 {
        self.conditions[i].row.iter().zip(y).map(|(a, b)| a * b).sum()
    }

    /// The value of condition `i` measured on a map (UV per wedge).
    pub fn measure(&self, i: usize, uv: &[c64]) -> c64 {
        self.conditions[i].wedges.iter().map(|&(w, c)| c * uv[w]).sum()
    }
}

/// A sparse combination of `x` entries and component translations.
#[derive(Default)]
struct Combination {
    x: Vec<(u32, c64)>,
    d: c64,
}

impl Combination {
    fn add_wedge(&mut self, space: &SeamlessSpace, w: usize, c: c64) {
        for &(j, a) in space.row(w) {
            self.x.push((j, a * c));
        }
        self.d += c;
    }
}

/// The conditions of the map on `space` (chains with their first-edge
/// rotation `k`, cones with their indices) and their basis.
pub fn lattice(
    mesh: &ManifoldMesh,
    space: &SeamlessSpace,
    chains: &[discrete_geometry::SeamChain],
    k: &EdgeData<u8>,
    cones: &[(VertexId, i32)],
) -> Result<Lattice, GridError> {
    let unknowns = space.unknowns();
    let n_v = unknowns.iter().take_while(|u| matches!(u, Unknown::Vertex(_))).count();
    if unknowns[n_v..].iter().any(|u| matches!(u, Unknown::Vertex(_))) {
        return Err(GridError::Internal(
            "the seamless space's vertex unknowns are not first".into(),
        ));
    }
    let n_t = unknowns.len() - n_v;
    let n_comp = mesh.n_components();
    let n = n_t + n_comp;
    let cw = space.cut().corner_wedge();
    let mut conditions = Vec::new();
    let mut push = |what: What, comb: Combination, wedges: Vec<(usize, c64)>, component: usize| {
        let mut row = vec![c64::new(0.0, 0.0); n];
        let mut vertex_part: Vec<(u32, c64)> = Vec::new();
        for (j, a) in comb.x {
            if (j as usize) < n_v {
                vertex_part.push((j, a));
            } else {
                row[j as usize - n_v] += a;
            }
        }
        // The vertex references must cancel exactly (see the module docs).
        vertex_part.sort_by_key(|p| p.0);
        let mut i = 0;
        while i < vertex_part.len() {
            let mut s = c64::new(0.0, 0.0);
            let j = vertex_part[i].0;
            while i < vertex_part.len() && vertex_part[i].0 == j {
                s += vertex_part[i].1;
                i += 1;
            }
            if s.norm() > 1e-12 {
                return Err(GridError::Internal(format!(
                    "the integer condition of {what:?} depends on a vertex reference ({s:?})"
                )));
            }
        }
        row[n_t + component] += comb.d;
        conditions.push(Condition {
            what,
            row,
            wedges,
            component,
        });
        Ok(())
    };
    let mut sorted: Vec<(VertexId, i32)> = cones.to_vec();
    sorted.sort_by_key(|c| c.0);
    for &(v, kv) in &sorted {
        let h = mesh
            .outgoing(v)
            .find(|&h| mesh.face(h).is_some())
            .ok_or_else(|| GridError::Internal(format!("cone {v} has no face")))?;
        let w = cw[mesh.tail_corner(h)] as usize;
        let mut comb = Combination::default();
        let one = c64::new(1.0, 0.0);
        comb.add_wedge(space, w, one);
        push(
            What::Cone { vertex: v, k: kv },
            comb,
            vec![(w, one)],
            mesh.vertex_component(v).index(),
        )?;
    }
    for (ci, ch) in chains.iter().enumerate() {
        let (Some(&e), Some(&a)) = (ch.edges.first(), ch.vertices.first()) else {
            return Err(GridError::Mismatch(format!("seam chain {ci} is empty")));
        };
        let h0 = mesh.edge_halfedge(e);
        let (h, kc) = if mesh.tail(h0) == a {
            (h0, k[e] % 4)
        } else {
            (h0.twin(), (4 - k[e] % 4) % 4)
        };
        if mesh.tail(h) != a || mesh.face(h).is_none() || mesh.face(h.twin()).is_none() {
            return Err(GridError::Mismatch(format!(
                "seam chain {ci} does not start at {a} along an interior edge"
            )));
        }
        let wl = cw[mesh.tail_corner(h)] as usize;
        let wr = cw[mesh.tail_corner(mesh.next(h.twin()))] as usize;
        let r = ipow(i64::from(kc));
        let mut comb = Combination::default();
        comb.add_wedge(space, wr, c64::new(1.0, 0.0));
        comb.add_wedge(space, wl, -r);
        push(
            What::Chain {
                chain: ci as u32,
                k: kc,
            },
            comb,
            vec![(wr, c64::new(1.0, 0.0)), (wl, -r)],
            mesh.vertex_component(a).index(),
        )?;
    }
    let rows: Vec<&[c64]> = conditions.iter().map(|c| c.row.as_slice()).collect();
    let basis = module_basis(&rows, n)?;
    Ok(Lattice {
        n_v,
        n_t,
        n_comp,
        conditions,
        basis,
    })
}

/// A Gaussian integer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Gi(i128, i128);

impl Gi {
    fn is_zero(self) -> bool {
        self.0 == 0 && self.1 == 0
    }

    fn norm(self) -> i128 {
        self.0 * self.0 + self.1 * self.1
    }

    fn mul(self, o: Gi) -> Option<Gi> {
        let re = self.0.checked_mul(o.0)?.checked_sub(self.1.checked_mul(o.1)?)?;
        let im = self.0.checked_mul(o.1)?.checked_add(self.1.checked_mul(o.0)?)?;
        Some(Gi(re, im))
    }

    fn sub(self, o: Gi) -> Option<Gi> {
        Some(Gi(self.0.checked_sub(o.0)?, self.1.checked_sub(o.1)?))
    }

    /// The Gaussian integer nearest to `self / d` (Euclidean division in
    /// `Z[i]`: the remainder has a smaller norm than `d`).
    fn div_round(self, d: Gi) -> Option<Gi> {
        let n = d.norm();
        let num = self.mul(Gi(d.0, -d.1))?;
        let round = |x: i128| -> i128 {
            // nearest integer of x / n, n > 0 (ties away from zero, deterministic)
            let (q, r) = (x.div_euclid(n), x.rem_euclid(n));
            if 2 * r >= n {
                q + 1
            } else {
                q
            }
        };
        Some(Gi(round(num.0), round(num.1)))
    }
}

/// A basis of the `Z[i]`-module generated by `rows` (dense, length `n`, dyadic
/// Gaussian rationals): scaled by `2^J` to Gaussian integers, in echelon form
/// by Euclidean elimination column by column (pivot: the entry of least norm,
/// ties by row order), scaled back. A row that is a unit multiple of an input
/// row keeps that row's index.
fn module_basis(rows: &[&[c64]], n: usize) -> Result<Vec<Variable>, GridError> {
    // The common power of two.
    let mut shift = 0u32;
    'find: while shift <= 24 {
        let s = f64::from(1u32 << shift);
        for r in rows {
            for z in r.iter() {
                let (a, b) = (z.re * s, z.im * s);
                if (a - a.round()).abs() > 1e-9 * (1.0 + a.abs()) || (b - b.round()).abs() > 1e-9 * (1.0 + b.abs()) {
                    shift += 1;
                    continue 'find;
                }
            }
        }
        break;
    }
    if shift > 24 {
        return Err(GridError::Internal(
            "the integer conditions' coefficients are not dyadic Gaussian rationals".into(),
        ));
    }
    let scale = f64::from(1u32 << shift);
    let overflow = || GridError::Internal("the integer conditions' echelon form overflows 128-bit integers".into());
    let mut work: Vec<(Vec<Gi>, Option<usize>)> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let v: Vec<Gi> = r
                .iter()
                .map(|z| Gi((z.re * scale).round() as i128, (z.im * scale).round() as i128))
                .collect();
            (v, Some(i))
        })
        .filter(|(v, _)| v.iter().any(|g| !g.is_zero()))
        .collect();
    let mut basis: Vec<(Vec<Gi>, Option<usize>)> = Vec::new();
    for c in 0..n {
        loop {
            let mut pivot: Option<usize> = None;
            for (i, (v, _)) in work.iter().enumerate() {
                if !v[c].is_zero() && pivot.is_none_or(|p| v[c].norm() < work[p].0[c].norm()) {
                    pivot = Some(i);
                }
            }
            let Some(p) = pivot else { break };
            let pv = work[p].0.clone();
            let mut others = false;
            for (i, (v, label)) in work.iter_mut().enumerate() {
                if i == p || v[c].is_zero() {
                    continue;
                }
                let q = v[c].div_round(pv[c]).ok_or_else(overflow)?;
                for (x, y) in v.iter_mut().zip(&pv) {
                    *x = x.sub(q.mul(*y).ok_or_else(overflow)?).ok_or_else(overflow)?;
                }
                *label = None;
                others |= !v[c].is_zero();
            }
            if !others {
                basis.push(work.remove(p));
                break;
            }
        }
        work.retain(|(v, _)| v.iter().any(|g| !g.is_zero()));
    }
    if !work.is_empty() {
        return Err(GridError::Internal("the echelon form left rows behind".into()));
    }
    Ok(basis
        .into_iter()
        .map(|(v, label)| Variable {
            row: v
                .iter()
                .map(|g| c64::new(g.0 as f64 / scale, g.1 as f64 / scale))
                .collect(),
            condition: label,
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The module of `(1+i) e0` and `e0 + 2 e1`... : echelon basis rows
    /// generate exactly the input rows' module.
    #[test]
    fn module_basis_generates_the_same_lattice() {
        let z = |a: f64, b: f64| c64::new(a, b);
        // Rows: a = (1+i)/2 * (1, 1), b = (1, 0), c = (0, 1): the module has
        // the basis {(1+i)/2 (1,1), (1, 0)}... and contains (0,1) = (1-i) a - b.
        let a = [z(0.5, 0.5), z(0.5, 0.5)];
        let b = [z(1.0, 0.0), z(0.0, 0.0)];
        let c = [z(0.0, 0.0), z(1.0, 0.0)];
        let basis = module_basis(&[&a, &b, &c], 2).unwrap();
        assert_eq!(basis.len(), 2);
        // Every input row is a Gaussian-integer combination of the basis and
        // the other way round: the determinants agree up to a unit.
        let det = |r0: &[c64], r1: &[c64]| r0[0] * r1[1] - r0[1] * r1[0];
        let d_basis = det(&basis[0].row, &basis[1].row);
        // The module of {a, b, c}: its determinant is that of {a, b} = -(1+i)/2.
        let d_in = det(&a, &b);
        assert!((d_basis.norm() - d_in.norm()).abs() < 1e-12, "{d_basis:?} vs {d_in:?}");
        // A lone row keeps its label.
        let basis = module_basis(&[&b], 2).unwrap();
        assert_eq!(basis[0].condition, Some(0));
        // Gaussian division rounds to the nearest.
        assert_eq!(Gi(7, 3).div_round(Gi(2, 0)), Some(Gi(4, 2)));
        assert_eq!(Gi(5, 0).div_round(Gi(1, 1)), Some(Gi(3, -2)));
    }
}
