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
    // Undirected edges by vertex id, with their face and direction.
    let mut edges: Vec<(u32, u32, usize, [u32; 2])> = Vec::with_capacity(3 * tris.len());
    for (f, t) in tris.iter().enumerate() {
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            if a != b {
                edges.push((a.min(b), a.max(b), f, [a, b]));
            }
        }
    }
    edges.sort_unstable();
    // Boundary edges with a duplicated endpoint, keyed by position.
    let mut boundary: Vec<((u32, u32), [u32; 2], usize)> = Vec::new();
    let mut g = 0;
    while g < edges.len() {
        let mut e = g + 1;
        while e < edges.len() && (edges[e].0, edges[e].1) == (edges[g].0, edges[g].1) {
            e += 1;
        }
        if e - g == 1 {
            let (a, b, f, dir) = edges[g];
            let (ca, cb) = (canon[a as usize], canon[b as usize]);
            if (dup[a as usize] || dup[b as usize]) && ca != cb {
                boundary.push(((ca.min(cb), ca.max(cb)), dir, f));
            }
        }
        g = e;
    }
    boundary.sort_unstable();
    let mut rep: Vec<u32> = (0..nv as u32).collect();
    let mut pairs = Vec::new();
    let mut g = 0;
    while g < boundary.len() {
        let mut e = g + 1;
        while e < boundary.len() && boundary[e].0 == boundary[g].0 {
            e += 1;
        }
        if e - g == 2 {
            let ((_, d1, f1), (_, d2, f2)) = (boundary[g], boundary[g + 1]);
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
        g = e;
    }
    for v in 0..nv as u32 {
        let r = find(&mut rep, v);
        rep[v as usize] = r;
    }
    Zipped { rep, pairs }
}
