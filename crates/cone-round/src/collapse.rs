//! Cone collapse (paper Fig. 11): before an integer-grid map is made, a cone
//! of index `+1` and one of index `-1` closer than the collapse distance (the
//! stage's default is two grid edges, `stage::COLLAPSE_GRID_EDGES`) are
//! cancelled, both becoming regular vertices.
//!
//! Why: in an integer-grid map every cone sits on its own grid vertex, so two
//! cones less than a grid edge apart must be pulled at least one unit apart,
//! which costs distortion that grows as the grid gets coarser; an opposite pair
//! that close carries almost no net curvature, and cancelling it costs little.
//! Gauss-Bonnet is unchanged (`sum k` keeps its value). Two cones of the same
//! sign are never merged: that would make a vertex of index 2 (valence 2 or
//! 6), which the pipeline's `max_index = 1` forbids.
//!
//! Two cones of the same sign closer than half the distance (one grid edge
//! by default) cannot sit on distinct grid vertices either without
//! stretching the few triangles between them to a grid unit (at coarse
//! densities the integer map then degenerates there), so they are
//! *separated*: the later one (by vertex id) moves to an interior vertex at
//! least that half distance away from every other cone (at most twice it
//! from the first): one whose valence suits the cone's angle (at least 5
//! triangles for a cone of index -1, whose fan must open to `5 pi/2`; at most
//! 6 for index +1) and, preferably, whose angle defect has the cone's sign
//! (where the surface itself curves that way), the nearest to
//! where it was. A cone that finds no such vertex stays.
//!
//! Distances are shortest paths along mesh edges (an upper bound of the
//! geodesic distance, exact on edges). Pairs are cancelled closest first (ties
//! by the smaller, then the larger vertex id), each cone at most once, so the
//! result is deterministic and independent of the input order.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use incflat_mesh::{ManifoldMesh, VertexId};

/// The outcome of [`collapse_pairs`].
#[derive(Clone, Debug, PartialEq)]
pub struct Collapse {
    /// Cancelled pairs `(positive cone, negative cone, distance)`, in the order
    /// they were chosen.
    pub pairs: Vec<(VertexId, VertexId, f64)>,
    /// Cones moved away from a cone of the same sign: `(from, to)`.
    pub moved: Vec<(VertexId, VertexId)>,
    /// The cones that remain, by vertex id.
    pub kept: Vec<(VertexId, i32)>,
}

#[derive(PartialEq)]
struct Entry(f64, VertexId);

impl Eq for Entry {}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Entry {
    /// A min-heap on the distance, ties by vertex id.
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then_with(|| other.1.cmp(&self.1))
    }
}

/// Cancels the `+k` / `-k` cone pairs closer than `distance` along the mesh
/// edges (edge lengths `lengths`, indexed by edge), closest first.
pub fn collapse_pairs(
    mesh: &ManifoldMesh,
    lengths: &[f64],
    curvature: &[f64],
    cones: &[(VertexId, i32)],
    distance: f64,
) -> Collapse {
    let mut k_of = vec![0i32; mesh.n_vertices()];
    for &(v, k) in cones {
        k_of[v.index()] = k;
    }
    // Candidate pairs: Dijkstra from every positive cone, up to `distance`.
    let mut candidates: Vec<(f64, VertexId, VertexId)> = Vec::new();
    let mut ball = Ball::new(mesh.n_vertices());
    let mut sorted: Vec<(VertexId, i32)> = cones.to_vec();
    sorted.sort_by_key(|c| c.0);
    for &(a, ka) in sorted.iter().filter(|c| c.1 > 0) {
        for (v, d) in ball.grow(mesh, lengths, a, distance) {
            if v != a && k_of[v.index()] == -ka {
                candidates.push((d, a, v));
            }
        }
    }
    candidates.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
    let mut used = vec![false; mesh.n_vertices()];
    let mut pairs = Vec::new();
    for (d, a, b) in candidates {
        if !used[a.index()] && !used[b.index()] {
            used[a.index()] = true;
            used[b.index()] = true;
            pairs.push((a, b, d));
        }
    }
    let mut kept: Vec<(VertexId, i32)> = sorted.into_iter().filter(|c| !used[c.0.index()]).collect();
    let moved = separate(mesh, (lengths, curvature), &mut kept, 0.5 * distance, &mut ball);
    kept.sort_by_key(|c| c.0);
    Collapse { pairs, moved, kept }
}

/// Moves the later cone of every same-sign pair closer than `distance` (see
/// the module docs); each cone moves at most once.
fn separate(
    mesh: &ManifoldMesh,
    (lengths, curvature): (&[f64], &[f64]),
    cones: &mut [(VertexId, i32)],
    distance: f64,
    ball: &mut Ball,
) -> Vec<(VertexId, VertexId)> {
    let mut moved = Vec::new();
    if distance <= 0.0 {
        return moved;
    }
    let mut is_cone = vec![false; mesh.n_vertices()];
    for c in cones.iter() {
        is_cone[c.0.index()] = true;
    }
    let mut done = vec![false; cones.len()];
    for i in 0..cones.len() {
        let (a, ka) = cones[i];
        // The same-sign cones closer than `distance` to `a`, later ones.
        let near: Vec<VertexId> = ball
            .grow(mesh, lengths, a, distance)
            .into_iter()
            .filter(|&(v, _)| v != a && is_cone[v.index()])
            .map(|(v, _)| v)
            .collect();
        for b in near {
            let Some(j) = cones.iter().position(|c| c.0 == b) else {
                continue;
            };
            if j <= i || done[j] || cones[j].1 != ka {
                continue;
            }
            // Candidates: vertices within 2 distances of `a`, at least
            // `distance` from every other cone; the nearest to `b` wins.
            let around = ball.grow(mesh, lengths, a, 2.0 * distance);
            let from_b = ball.grow(mesh, lengths, b, 3.0 * distance);
            let mut dist_b = std::collections::BTreeMap::new();
            for (v, d) in from_b {
                dist_b.insert(v, d);
            }
            let mut best: Option<(f64, VertexId)> = None;
            for (v, _) in around {
                let valence = mesh.vertex_degree(v);
                let suits = if ka < 0 { valence >= 5 } else { valence <= 6 };
                if mesh.is_boundary_vertex(v) || is_cone[v.index()] || !suits {
                    continue;
                }
                let Some(&db) = dist_b.get(&v) else { continue };
                // A vertex curving the other way counts as one distance farther.
                let db = if curvature[v.index()] * f64::from(ka) > 0.0 {
                    db
                } else {
                    db + distance
                };
                if best.is_some_and(|(bd, bv)| (db, v) >= (bd, bv)) {
                    continue;
                }
                let clear = ball
                    .grow(mesh, lengths, v, distance)
                    .iter()
                    .all(|&(w, _)| !is_cone[w.index()] || w == b);
                if clear {
                    best = Some((db, v));
                }
            }
            if let Some((_, v)) = best {
                is_cone[b.index()] = false;
                is_cone[v.index()] = true;
                cones[j].0 = v;
                done[j] = true;
                moved.push((b, v));
            }
        }
    }
    moved
}

/// Dijkstra balls along mesh edges, with reusable scratch.
struct Ball {
    dist: Vec<f64>,
    touched: Vec<VertexId>,
}

impl Ball {
    fn new(n: usize) -> Self {
        Ball {
            dist: vec![f64::INFINITY; n],
            touched: Vec::new(),
        }
    }

    /// Every vertex closer than `radius` to `from` with its distance, in
    /// order of distance (ties by vertex id).
    fn grow(&mut self, mesh: &ManifoldMesh, lengths: &[f64], from: VertexId, radius: f64) -> Vec<(VertexId, f64)> {
        let mut out = Vec::new();
        let mut heap = BinaryHeap::from([Entry(0.0, from)]);
        self.dist[from.index()] = 0.0;
        self.touched.push(from);
        while let Some(Entry(d, v)) = heap.pop() {
            if d > self.dist[v.index()] {
                continue;
            }
            out.push((v, d));
            for h in mesh.outgoing(v) {
                let w = mesh.tip(h);
                let nd = d + lengths[h.edge().index()];
                if nd < radius && nd < self.dist[w.index()] {
                    if self.dist[w.index()] == f64::INFINITY {
                        self.touched.push(w);
                    }
                    self.dist[w.index()] = nd;
                    heap.push(Entry(nd, w));
                }
            }
        }
        for v in self.touched.drain(..) {
            self.dist[v.index()] = f64::INFINITY;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// A strip of triangles along x: vertices 2i (bottom) and 2i + 1 (top) at
    /// x = i, unit spacing.
    fn strip(n: usize) -> (ManifoldMesh, Vec<f64>) {
        let mut faces = Vec::new();
        for i in 0..n - 1 {
            let (a, b, c, d) = (2 * i as u32, 2 * i as u32 + 1, 2 * i as u32 + 2, 2 * i as u32 + 3);
            faces.push([a, c, b]);
            faces.push([b, c, d]);
        }
        let m = ManifoldMesh::new(2 * n, &faces).unwrap();
        let pos = |v: u32| [f64::from(v / 2), f64::from(v % 2), 0.0];
        let lengths = m
            .edges()
            .map(|e| {
                let [a, b] = m.edge_vertices(e);
                let (p, q) = (pos(a.0), pos(b.0));
                ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()
            })
            .collect();
        (m, lengths)
    }

    #[test]
    fn opposite_pairs_within_the_distance_cancel_closest_first() {
        let (m, len) = strip(12);
        // +1 at x=0, -1 at x=1 (distance 1), -1 at x=3 (distance 3 from x=0),
        // +1 at x=8, +1 at x=9 (same sign: never merged).
        let cones = [
            (VertexId(0), 1),
            (VertexId(2), -1),
            (VertexId(6), -1),
            (VertexId(16), 1),
            (VertexId(18), 1),
        ];
        let c = collapse_pairs(&m, &len, &vec![0.0; m.n_vertices()], &cones, 1.5);
        assert_eq!(c.pairs.len(), 1);
        assert_eq!((c.pairs[0].0, c.pairs[0].1), (VertexId(0), VertexId(2)));
        assert!((c.pairs[0].2 - 1.0).abs() < 1e-12);
        assert_eq!(c.kept, vec![(VertexId(6), -1), (VertexId(16), 1), (VertexId(18), 1)]);
        // A larger distance also pairs x=3 with x=8 (distance 5); x=9 stays.
        let c = collapse_pairs(&m, &len, &vec![0.0; m.n_vertices()], &cones, 5.5);
        assert_eq!(c.pairs.len(), 2);
        assert_eq!(c.kept, vec![(VertexId(18), 1)]);
        let sum: i32 = c.kept.iter().map(|c| c.1).sum();
        assert_eq!(sum, cones.iter().map(|c| c.1).sum::<i32>());
        // Distance 0: nothing changes.
        assert!(collapse_pairs(&m, &len, &vec![0.0; m.n_vertices()], &cones, 0.0)
            .pairs
            .is_empty());
    }

    /// Two cones of the same sign closer than the distance: the later one
    /// moves to a vertex at least the distance from every other cone, the
    /// nearest such to where it was; the signs and the count are kept.
    #[test]
    fn same_sign_cones_are_separated() {
        let s = incflat_testkit::icosphere(3);
        let m = ManifoldMesh::new(s.positions.len(), &s.faces).unwrap();
        let lengths: Vec<f64> = m
            .edges()
            .map(|e| {
                let [a, b] = m.edge_vertices(e);
                let (p, q) = (s.positions[a.index()], s.positions[b.index()]);
                ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
            })
            .collect();
        let mean = lengths.iter().sum::<f64>() / lengths.len() as f64;
        let a = VertexId(0);
        let b = m.tip(m.outgoing(a).next().unwrap());
        let d = 3.0 * mean;
        let c = collapse_pairs(&m, &lengths, &vec![1.0; m.n_vertices()], &[(a, 1), (b, 1)], d);
        assert!(c.pairs.is_empty());
        assert_eq!(c.moved.len(), 1);
        let (from, to) = c.moved[0];
        assert_eq!(from, a.max(b));
        let stay = a.min(b);
        assert_eq!(c.kept.len(), 2);
        assert!(c.kept.iter().all(|k| k.1 == 1));
        assert!(c.kept.iter().any(|k| k.0 == stay) && c.kept.iter().any(|k| k.0 == to));
        // Same-sign cones are kept half the collapse distance apart: the new
        // position is at least `d / 2` from the other cone, at most `d`.
        let mut ball = Ball::new(m.n_vertices());
        let reach = ball.grow(&m, &lengths, stay, d);
        let dist = reach.iter().find(|p| p.0 == to).map(|p| p.1).unwrap();
        assert!(dist >= 0.5 * d && dist < d, "{dist} vs {d}");
        // Far enough apart already: nothing moves.
        assert!(
            collapse_pairs(&m, &lengths, &vec![1.0; m.n_vertices()], &[(a, 1), (b, 1)], 0.5 * mean)
                .moved
                .is_empty()
        );
    }

    #[test]
    fn the_result_does_not_depend_on_the_input_order() {
        let (m, len) = strip(8);
        let mut cones = vec![(VertexId(0), 1), (VertexId(3), -1), (VertexId(4), -1), (VertexId(7), 1)];
        let a = collapse_pairs(&m, &len, &vec![0.0; m.n_vertices()], &cones, 10.0);
        cones.reverse();
        assert_eq!(collapse_pairs(&m, &len, &vec![0.0; m.n_vertices()], &cones, 10.0), a);
        assert_eq!(a.pairs.len(), 2);
    }
}
