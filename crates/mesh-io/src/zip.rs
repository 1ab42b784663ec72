//! Zipping cracks: merging duplicated positions only where that closes a
//! crack, a pair of boundary edges at the same two positions (an unwelded
//! seam, an STL triangle soup). Unlike `--weld`, which merges every
//! duplicated position, this never merges vertices that merely touch (two
//! parts meeting at a point would become a non-manifold vertex).
//!
//! A boundary edge is an undirected edge of exactly one triangle. Boundary
//! edges are grouped by the positions of their endpoints; a group of exactly
//! two edges with different vertices is a crack, and its endpoints at equal
//! positions are merged (into the smaller index). Groups of three or more (a
//! seam where several sheets meet) are left alone: merging them would make a
//! non-manifold edge. What repair does afterwards (orientation, fans) is
//! unchanged, so a merge that joins two fans only at a vertex is split again.

use crate::manifold::{edge_groups, edge_runs};

/// The merges: `rep[v]` is the vertex `v` becomes (itself when not merged),
/// and the zipped edge pairs `((a, b, face), (c, d, face))`.
pub(crate) struct Zipped {
    pub(crate) rep: Vec<u32>,
    pub(crate) pairs: Vec<([u32; 2], usize, [u32; 2], usize)>,
}

fn find(rep: &mut [u32], mut x: u32) -> u32 {
    while rep[x as usize] != x {
        let p = rep[x as usize];
        rep[x as usize] = rep[p as usize];
        x = p;
    }
    x
}

/// Zips the cracks of `tris`. `canon[v]` names `v`'s position: equal for
/// vertices at exactly the same position (the smallest such vertex), `v`
/// itself for a position of its own; `dup[v]`: another vertex shares it.
pub(crate) fn zip_cracks(tris: &[[u32; 3]], canon: &[u32], dup: &[bool]) -> Zipped {
    let nv = canon.len();
    // Boundary edges (runs of one) with a duplicated endpoint, keyed by
    // position, with their direction and face.
    let keys = edge_groups(tris);
    let mut boundary: Vec<((u32, u32), [u32; 2], usize)> = edge_runs(&keys)
        .filter_map(|run| match run {
            &[(a, b, slot)] => {
                let (ca, cb) = (canon[a as usize], canon[b as usize]);
                let f = slot as usize / 3;
                let t = tris[f];
                let dir = [t[slot as usize % 3], t[(slot as usize + 1) % 3]];
                ((dup[a as usize] || dup[b as usize]) && ca != cb).then_some(((ca.min(cb), ca.max(cb)), dir, f))
            }
            _ => None,
        })
        .collect();
    boundary.sort_unstable();
    let mut rep: Vec<u32> = (0..nv as u32).collect();
    let mut pairs = Vec::new();
    for run in boundary.chunk_by(|x, y| x.0 == y.0) {
        let &[(_, d1, f1), (_, d2, f2)] = run else { continue };
        let same = canon[d1[0] as usize] == canon[d2[0] as usize];
        let (x0, x1) = if same { (d2[0], d2[1]) } else { (d2[1], d2[0]) };
        if (d1[0], d1[1]) != (x0, x1) {
            for (p, q) in [(d1[0], x0), (d1[1], x1)] {
                let (rp, rq) = (find(&mut rep, p), find(&mut rep, q));
                if rp != rq {
                    rep[rp.max(rq) as usize] = rp.min(rq);
                }
            }
            pairs.push((d1, f1, d2, f2));
        }
    }
    for v in 0..nv as u32 {
        let r = find(&mut rep, v);
        rep[v as usize] = r;
    }
    Zipped { rep, pairs }
}
