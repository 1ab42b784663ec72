//! Fill-reducing orderings for the sparse factorizations of the pipeline:
//! multilevel nested dissection ([`nested_dissection`]).
//!
//! faer offers only approximate minimum degree (AMD). On mesh graphs AMD's
//! top separators are long: on kitten (53K vertices) the flattening's KKT
//! factorization costs 4.56e9 flops with AMD and 2.0e9 with METIS's nested
//! dissection. This module is a METIS-style nested dissection in the spirit of
//! Karypis & Kumar (1998), written for determinism and mesh graphs:
//!
//! 1. **Coarsening** by heavy-edge matching, visiting the vertices in index
//!    order (mesh numberings are spatially coherent; on kitten this gave
//!    slightly fewer flops than a shuffled order, and was faster), until at
//!    most [`COARSEST`] vertices remain or the matching stalls.
//! 2. **Initial bisection** of the coarsest graph by greedy graph growing from
//!    several seeds, each refined by Fiduccia–Mattheyses (FM); the smallest
//!    balanced edge cut wins.
//! 3. **Uncoarsening**: the bisection is projected level by level and refined
//!    by FM on the edge cut.
//! 4. **Vertex separator**: a minimum vertex cover of the cut edges (König,
//!    from a maximum bipartite matching), then FM on the separator itself
//!    (moving a separator vertex into a part pulls its neighbours there into
//!    the separator).
//! 5. **Recursion** on both parts; the separator is ordered after them.
//!    Subgraphs of at most [`LEAF`] vertices are ordered by faer's AMD,
//!    disconnected subgraphs component by component.
//!
//! Everything is deterministic: there is no randomness and ties are broken by
//! vertex index, so the same graph always gives the same ordering.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::amd;
use faer::sparse::SymbolicSparseColMatRef;
use std::collections::BinaryHeap;

/// Subgraphs of at most this many vertices are ordered by AMD. On kitten's
/// flattening, 120, 400 and 1000 gave 2.35e9, 2.43e9 and 2.56e9 KKT flops
/// and the ordering took about 0.58, 0.3 and 0.24 s; 400 was the fastest
/// overall.
pub const LEAF: usize = 400;
/// Coarsening stops at this many vertices.
pub const COARSEST: usize = 100;
/// The heavier part of a bisection may weigh at most this fraction of the
/// whole (METIS's nested dissection allows 0.6).
const MAX_PART: f64 = 0.55;
/// Greedy-growing seeds of the initial bisection of a subgraph of more than
/// [`MANY_SEEDS_ABOVE`] vertices (one seed below: small subgraphs hardly
/// matter for the fill, and there are many of them).
const SEEDS: usize = 6;
const MANY_SEEDS_ABOVE: usize = 3000;
/// FM gives up a pass after this many moves without a new best state.
const FM_STALL: usize = 60;
/// FM passes per level.
const FM_PASSES: usize = 6;

/// An undirected graph in compressed adjacency form with vertex and edge
/// weights (no self loops, every edge stored in both directions).
#[derive(Clone, Debug)]
struct Graph {
    xadj: Vec<usize>,
    adj: Vec<u32>,
    ew: Vec<i64>,
    vw: Vec<i64>,
}

impl Graph {
    fn n(&self) -> usize {
        self.vw.len()
    }
    fn nbrs(&self, v: usize) -> impl Iterator<Item = (usize, i64)> + '_ {
        let r = self.xadj[v]..self.xadj[v + 1];
        self.adj[r.clone()]
            .iter()
            .map(|&u| u as usize)
            .zip(self.ew[r].iter().copied())
    }
    fn total_weight(&self) -> i64 {
        self.vw.iter().sum()
    }
}

/// Error of [`nested_dissection`]: the adjacency is not a graph on `n` vertices.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OrderingError {
    /// `xadj` does not have `n + 1` nondecreasing offsets ending at `adj.len()`.
    BadOffsets,
    /// Vertex `vertex` lists a neighbour `neighbor >= n`.
    NeighborOutOfRange { vertex: usize, neighbor: usize },
    /// More than `u32::MAX` vertices (the adjacency is stored in 32 bits).
    TooLarge { n: usize },
}

impl std::fmt::Display for OrderingError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::BadOffsets => write!(
                f,
                "adjacency offsets are not n + 1 nondecreasing values ending at the list length"
            ),
            Self::NeighborOutOfRange { vertex, neighbor } => {
                write!(f, "vertex {vertex} lists neighbour {neighbor}, which is out of range")
            }
            Self::TooLarge { n } => write!(f, "{n} vertices: more than the ordering supports (2^32 - 1)"),
        }
    }
}

impl std::error::Error for OrderingError {}

/// A nested-dissection ordering of the graph with vertices `0..n` and
/// adjacency lists `adj[xadj[v]..xadj[v + 1]]`. Self loops and repeated
/// entries are ignored, and the adjacency is symmetrized, so the pattern of
/// a symmetric sparse matrix (one or both triangles) can be passed as is.
///
/// Returns `fwd`, a permutation of `0..n`: `fwd[k]` is the vertex eliminated
/// `k`-th (faer's "forward" array of a `SymmetricOrdering::Custom`).
pub fn nested_dissection(n: usize, xadj: &[usize], adj: &[usize]) -> Result<Vec<usize>, OrderingError> {
    if n > u32::MAX as usize {
        return Err(OrderingError::TooLarge { n });
    }
    if xadj.len() != n + 1 || xadj[0] != 0 || xadj[n] != adj.len() || xadj.windows(2).any(|w| w[0] > w[1]) {
        return Err(OrderingError::BadOffsets);
    }
    // Symmetrize and deduplicate: collect both directions, sort each list.
    let mut deg = vec![0usize; n];
    for v in 0..n {
        for &u in &adj[xadj[v]..xadj[v + 1]] {
            if u >= n {
                return Err(OrderingError::NeighborOutOfRange { vertex: v, neighbor: u });
            }
            if u != v {
                deg[v] += 1;
                deg[u] += 1;
            }
        }
    }
    let mut off = vec![0usize; n + 1];
    for v in 0..n {
        off[v + 1] = off[v] + deg[v];
    }
    let mut fill = off.clone();
    let mut both = vec![0u32; off[n]];
    for v in 0..n {
        for &u in &adj[xadj[v]..xadj[v + 1]] {
            if u != v {
                both[fill[v]] = u as u32;
                fill[v] += 1;
                both[fill[u]] = v as u32;
                fill[u] += 1;
            }
        }
    }
    let mut gx = Vec::with_capacity(n + 1);
    let mut ga = Vec::with_capacity(both.len());
    gx.push(0);
    for v in 0..n {
        let list = &mut both[off[v]..off[v + 1]];
        list.sort_unstable();
        let mut last = u32::MAX;
        for &u in list.iter() {
            if u != last {
                ga.push(u);
                last = u;
            }
        }
        gx.push(ga.len());
    }
    let ne = ga.len();
    let g = Graph {
        xadj: gx,
        adj: ga,
        ew: vec![1; ne],
        vw: vec![1; n],
    };
    let mut out = Vec::with_capacity(n);
    let ids: Vec<usize> = (0..n).collect();
    dissect(&g, &ids, &mut out);
    debug_assert_eq!(out.len(), n);
    Ok(out)
}

/// Orders the graph `g` whose vertex `v` is `ids[v]` in the caller's
/// numbering, appending to `out`.
fn dissect(g: &Graph, ids: &[usize], out: &mut Vec<usize>) {
    let n = g.n();
    if n <= LEAF {
        leaf_order(g, ids, out);
        return;
    }
    let (comp, ncomp) = components(g);
    if ncomp > 1 {
        // Vertices by component (ascending within each), in one pass.
        let mut start = vec![0usize; ncomp + 1];
        for &c in &comp {
            start[c + 1] += 1;
        }
        for c in 0..ncomp {
            start[c + 1] += start[c];
        }
        let mut next = start.clone();
        let mut by_comp = vec![0usize; n];
        for (v, &c) in comp.iter().enumerate() {
            by_comp[next[c]] = v;
            next[c] += 1;
        }
        let mut local = vec![u32::MAX; n];
        for c in 0..ncomp {
            let (sub, sub_ids) = induced_on(g, ids, &by_comp[start[c]..start[c + 1]], &mut local);
            dissect(&sub, &sub_ids, out);
        }
        return;
    }
    let part = separator(g);
    let na = part.iter().filter(|&&p| p == 0).count();
    let nb = part.iter().filter(|&&p| p == 1).count();
    if na == 0 || nb == 0 || 10 * na.max(nb) > 9 * n {
        // No useful separator (a near-clique, or a bisection FM could not
        // balance): minimum degree on the whole, which also bounds the
        // recursion depth by log(n) / log(10 / 9).
        leaf_order(g, ids, out);
        return;
    }
    for side in 0..2u8 {
        let keep: Vec<bool> = part.iter().map(|&p| p == side).collect();
        let (sub, sub_ids) = induced(g, ids, &keep);
        dissect(&sub, &sub_ids, out);
    }
    out.extend((0..n).filter(|&v| part[v] == 2).map(|v| ids[v]));
}

/// Connected components (label per vertex, count), labels in order of the
/// smallest vertex.
fn components(g: &Graph) -> (Vec<usize>, usize) {
    let n = g.n();
    let mut comp = vec![usize::MAX; n];
    let mut nc = 0;
    let mut stack = Vec::new();
    for s in 0..n {
        if comp[s] != usize::MAX {
            continue;
        }
        comp[s] = nc;
        stack.push(s);
        while let Some(v) = stack.pop() {
            for (u, _) in g.nbrs(v) {
                if comp[u] == usize::MAX {
                    comp[u] = nc;
                    stack.push(u);
                }
            }
        }
        nc += 1;
    }
    (comp, nc)
}

/// The subgraph induced by the vertices with `keep[v]` (unit weights), and
/// their caller ids.
fn induced(g: &Graph, ids: &[usize], keep: &[bool]) -> (Graph, Vec<usize>) {
    let verts: Vec<usize> = (0..g.n()).filter(|&v| keep[v]).collect();
    let mut local = vec![u32::MAX; g.n()];
    induced_on(g, ids, &verts, &mut local)
}

/// The subgraph induced by `verts` (ascending), with `local` a scratch map
/// of `g.n()` entries, all `u32::MAX` on entry and on return: `O(|verts| +
/// their degrees)`, so splitting a graph into many components stays linear.
fn induced_on(g: &Graph, ids: &[usize], verts: &[usize], local: &mut [u32]) -> (Graph, Vec<usize>) {
    for (k, &v) in verts.iter().enumerate() {
        local[v] = k as u32;
    }
    let mut xadj = Vec::with_capacity(verts.len() + 1);
    let mut adj = Vec::new();
    xadj.push(0);
    for &v in verts {
        for (u, _) in g.nbrs(v) {
            if local[u] != u32::MAX {
                adj.push(local[u]);
            }
        }
        xadj.push(adj.len());
    }
    for &v in verts {
        local[v] = u32::MAX;
    }
    let ne = adj.len();
    let m = verts.len();
    (
        Graph {
            xadj,
            adj,
            ew: vec![1; ne],
            vw: vec![1; m],
        },
        verts.iter().map(|&v| ids[v]).collect(),
    )
}

/// Minimum-degree (faer AMD) order of a small graph.
fn leaf_order(g: &Graph, ids: &[usize], out: &mut Vec<usize>) {
    let n = g.n();
    if n <= 2 {
        out.extend_from_slice(ids);
        return;
    }
    let col_ptr: Vec<usize> = g.xadj.clone();
    let row_idx: Vec<usize> = g.adj.iter().map(|&u| u as usize).collect();
    let pat = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
    let mut perm = vec![0usize; n];
    let mut perm_inv = vec![0usize; n];
    let ok = MemBuffer::try_new(amd::order_scratch::<usize>(n, row_idx.len()))
        .ok()
        .and_then(|mut mem| {
            amd::order(
                &mut perm,
                &mut perm_inv,
                pat,
                amd::Control::default(),
                MemStack::new(&mut mem),
            )
            .ok()
        });
    if ok.is_some() {
        out.extend(perm.iter().map(|&v| ids[v]));
    } else {
        // AMD cannot fail on a valid small pattern; keep the given order if it does.
        out.extend_from_slice(ids);
    }
}

/// A 3-way labelling of `g`'s vertices: 0 and 1 the two parts, 2 the separator.
fn separator(g: &Graph) -> Vec<u8> {
    // Coarsening hierarchy.
    let mut levels: Vec<(Graph, Vec<u32>)> = Vec::new();
    let mut cur = g.clone();
    while cur.n() > COARSEST {
        let (coarse, cmap) = coarsen(&cur);
        if coarse.n() as f64 > 0.92 * cur.n() as f64 {
            break;
        }
        levels.push((std::mem::replace(&mut cur, coarse), cmap));
    }
    // Initial bisection of the coarsest graph.
    let seeds = if g.n() > MANY_SEEDS_ABOVE { SEEDS } else { 1 };
    let mut part = initial_bisection(&cur, seeds);
    // Uncoarsen.
    while let Some((fine, cmap)) = levels.pop() {
        let mut p = vec![0u8; fine.n()];
        for v in 0..fine.n() {
            p[v] = part[cmap[v] as usize];
        }
        part = p;
        cur = fine;
        fm_edge(&cur, &mut part);
    }
    let mut sep = vertex_cover(&cur, &part);
    fm_node(&cur, &mut sep);
    sep
}

/// One level of heavy-edge matching and contraction: the coarse graph and
/// the map fine vertex -> coarse vertex.
fn coarsen(g: &Graph) -> (Graph, Vec<u32>) {
    let n = g.n();
    let max_vw = (1.5 * g.total_weight() as f64 / COARSEST as f64).max(1.0) as i64;
    let mut mate = vec![u32::MAX; n];
    for v in 0..n {
        if mate[v] != u32::MAX {
            continue;
        }
        let mut best = v;
        let mut best_w = -1i64;
        for (u, w) in g.nbrs(v) {
            if mate[u] == u32::MAX && u != v && g.vw[u] + g.vw[v] <= max_vw {
                let better = w > best_w || (w == best_w && g.vw[u] < g.vw[best]);
                if better {
                    best = u;
                    best_w = w;
                }
            }
        }
        mate[v] = best as u32;
        mate[best] = v as u32;
    }
    // Coarse numbering in order of the smaller fine vertex.
    let mut cmap = vec![u32::MAX; n];
    let mut nc = 0u32;
    for v in 0..n {
        if cmap[v] == u32::MAX {
            cmap[v] = nc;
            cmap[mate[v] as usize] = nc;
            nc += 1;
        }
    }
    let nc = nc as usize;
    let mut vw = vec![0i64; nc];
    let mut xadj = Vec::with_capacity(nc + 1);
    let mut adj: Vec<u32> = Vec::with_capacity(g.adj.len());
    let mut ew: Vec<i64> = Vec::with_capacity(g.adj.len());
    let mut slot = vec![usize::MAX; nc];
    xadj.push(0);
    let mut c = 0usize;
    for v in 0..n {
        if cmap[v] as usize != c {
            continue;
        }
        let start = adj.len();
        let m = mate[v] as usize;
        let pair = [v, m];
        let members = if m == v { &pair[..1] } else { &pair[..] };
        for &x in members {
            vw[c] += g.vw[x];
            for (u, w) in g.nbrs(x) {
                let cu = cmap[u] as usize;
                if cu == c {
                    continue;
                }
                if slot[cu] == usize::MAX {
                    slot[cu] = adj.len();
                    adj.push(cu as u32);
                    ew.push(w);
                } else {
                    ew[slot[cu]] += w;
                }
            }
        }
        for &cu in &adj[start..] {
            slot[cu as usize] = usize::MAX;
        }
        xadj.push(adj.len());
        c += 1;
    }
    debug_assert_eq!(c, nc);
    (Graph { xadj, adj, ew, vw }, cmap)
}

/// Edge cut of a bisection.
fn cut_of(g: &Graph, part: &[u8]) -> i64 {
    let mut cut = 0;
    for v in 0..g.n() {
        for (u, w) in g.nbrs(v) {
            if part[u] != part[v] {
                cut += w;
            }
        }
    }
    cut / 2
}

fn max_part_weight(total: i64) -> i64 {
    ((MAX_PART * total as f64).ceil() as i64).max(total / 2 + 1)
}

/// Greedy graph growing from several seeds, each refined by FM; the
/// smallest balanced cut (first on ties).
fn initial_bisection(g: &Graph, nseeds: usize) -> Vec<u8> {
    let n = g.n();
    let total = g.total_weight();
    let mut best: Option<(bool, i64, Vec<u8>)> = None;
    let mut seeds = vec![pseudo_peripheral(g, 0)];
    for k in 1..nseeds {
        seeds.push(k * n / nseeds);
    }
    for &seed in &seeds {
        let mut part = grow(g, seed);
        fm_edge(g, &mut part);
        let w0: i64 = (0..n).filter(|&v| part[v] == 0).map(|v| g.vw[v]).sum();
        let ok = w0.max(total - w0) <= max_part_weight(total);
        let cut = cut_of(g, &part);
        let better = match &best {
            None => true,
            Some((bok, bcut, _)) => (ok && !bok) || (ok == *bok && cut < *bcut),
        };
        if better {
            best = Some((ok, cut, part));
        }
    }
    best.map(|b| b.2).unwrap_or_else(|| vec![0; n])
}

/// The last vertex reached by two breadth-first sweeps from `s`.
fn pseudo_peripheral(g: &Graph, s: usize) -> usize {
    let mut far = s;
    for _ in 0..2 {
        let mut dist = vec![usize::MAX; g.n()];
        let mut queue = std::collections::VecDeque::new();
        dist[far] = 0;
        queue.push_back(far);
        let mut last = far;
        while let Some(v) = queue.pop_front() {
            last = v;
            for (u, _) in g.nbrs(v) {
                if dist[u] == usize::MAX {
                    dist[u] = dist[v] + 1;
                    queue.push_back(u);
                }
            }
        }
        far = last;
    }
    far
}

/// Grows part 0 from `seed` by the best-gain frontier vertex (most weight
/// towards part 0, then the smaller index) until it holds half the weight.
fn grow(g: &Graph, seed: usize) -> Vec<u8> {
    let n = g.n();
    let total = g.total_weight();
    let mut part = vec![1u8; n];
    let mut w0 = 0i64;
    let mut gain = vec![0i64; n]; // edges to part 0 minus edges to part 1
    for v in 0..n {
        gain[v] = -g.nbrs(v).map(|(_, w)| w).sum::<i64>();
    }
    let mut stamp = vec![0u32; n];
    let mut heap = BinaryHeap::new();
    let mut rest = 0usize; // scan position for a vertex of part 1 when the frontier is empty
    let mut next = Some(seed);
    while let Some(v) = next {
        if 2 * (w0 + g.vw[v]) > total + g.vw[v] {
            break;
        }
        part[v] = 0;
        w0 += g.vw[v];
        for (u, w) in g.nbrs(v) {
            gain[u] += 2 * w;
            if part[u] == 1 {
                stamp[u] = stamp[u].wrapping_add(1);
                heap.push(Entry::new(gain[u], u, stamp[u]));
            }
        }
        next = None;
        while let Some(e) = heap.pop() {
            let u = e.vertex();
            if part[u] == 1 && e.stamp == stamp[u] {
                next = Some(u);
                break;
            }
        }
        if next.is_none() {
            while rest < n && part[rest] == 0 {
                rest += 1;
            }
            next = (rest < n).then_some(rest);
        }
    }
    part
}

/// Heap entry: gain, then the smaller vertex first; `stamp` detects stale entries.
#[derive(PartialEq, Eq, PartialOrd, Ord)]
struct Entry {
    gain: i64,
    neg_v: i64,
    stamp: u32,
}

impl Entry {
    fn new(gain: i64, v: usize, stamp: u32) -> Self {
        Self {
            gain,
            neg_v: -(v as i64),
            stamp,
        }
    }
    fn vertex(&self) -> usize {
        (-self.neg_v) as usize
    }
}

/// The top entry of `heap` that `valid(vertex, stamp)` accepts (stale
/// entries are dropped): its gain and vertex.
fn top_valid(heap: &mut BinaryHeap<Entry>, valid: impl Fn(usize, u32) -> bool) -> Option<(i64, usize)> {
    while let Some(e) = heap.peek() {
        let v = e.vertex();
        if valid(v, e.stamp) {
            return Some((e.gain, v));
        }
        heap.pop();
    }
    None
}

/// The FM move among the two sides' candidates `(gain, vertex)`: the
/// feasible one of larger gain, side 0 on equal gains if `zero_on_ties`.
fn pick_move(
    cand: [Option<(i64, usize)>; 2],
    feasible: impl Fn(usize, usize) -> bool,
    zero_on_ties: bool,
) -> Option<(usize, usize)> {
    match (cand[0], cand[1]) {
        (Some((g0, v0)), Some((g1, v1))) => {
            let f0 = feasible(0, v0);
            let f1 = feasible(1, v1);
            if f0 && (!f1 || g0 > g1 || (g0 == g1 && zero_on_ties)) {
                Some((0, v0))
            } else if f1 {
                Some((1, v1))
            } else {
                None
            }
        }
        (Some((_, v0)), None) if feasible(0, v0) => Some((0, v0)),
        (None, Some((_, v1))) if feasible(1, v1) => Some((1, v1)),
        _ => None,
    }
}

/// Fiduccia–Mattheyses refinement of a bisection's edge cut under the
/// balance bound [`MAX_PART`]: passes of single-vertex moves (each vertex
/// at most once per pass), rolled back to the best state of the pass. The
/// gains (external minus internal edge weight) are computed once and kept
/// up to date through moves and rollbacks.
fn fm_edge(g: &Graph, part: &mut [u8]) {
    let n = g.n();
    let total = g.total_weight();
    let maxw = max_part_weight(total);
    let mut ed = vec![0i64; n];
    let mut degw = vec![0i64; n];
    let mut w = [0i64; 2];
    let mut cut = 0i64;
    for v in 0..n {
        let mut e = 0;
        let mut d = 0;
        for (u, wt) in g.nbrs(v) {
            d += wt;
            if part[u] != part[v] {
                e += wt;
            } else {
                e -= wt;
            }
        }
        ed[v] = e;
        degw[v] = d;
        w[part[v] as usize] += g.vw[v];
        cut += e + d; // twice the external weight
    }
    cut /= 4;
    // Moves `v` to the other side, updating gains, weights and the cut.
    let flip = |v: usize, part: &mut [u8], ed: &mut [i64], w: &mut [i64; 2], cut: &mut i64| {
        let s = part[v] as usize;
        let t = 1 - s;
        *cut -= ed[v];
        part[v] = t as u8;
        w[s] -= g.vw[v];
        w[t] += g.vw[v];
        ed[v] = -ed[v];
        for (u, wt) in g.nbrs(v) {
            if part[u] as usize == t {
                ed[u] -= 2 * wt;
            } else {
                ed[u] += 2 * wt;
            }
        }
    };
    let mut stamp = vec![0u32; n];
    let mut locked = vec![false; n];
    let mut heaps = [BinaryHeap::new(), BinaryHeap::new()];
    let mut moves: Vec<usize> = Vec::new();
    let score = |w: &[i64; 2], cut: i64| (w[0].max(w[1]) > maxw, cut, w[0].max(w[1]));
    for _pass in 0..FM_PASSES {
        heaps[0].clear();
        heaps[1].clear();
        for v in 0..n {
            if ed[v] > -degw[v] {
                stamp[v] = stamp[v].wrapping_add(1);
                heaps[part[v] as usize].push(Entry::new(ed[v], v, stamp[v]));
            }
        }
        let start = score(&w, cut);
        let mut best = start;
        let mut best_len = 0;
        while moves.len() - best_len < FM_STALL {
            let cand = [0, 1].map(|s| {
                top_valid(&mut heaps[s], |v, st| {
                    !locked[v] && st == stamp[v] && part[v] as usize == s
                })
            });
            // A move out of side `s`; on equal gains, out of the heavier side.
            let feasible = |s: usize, v: usize| w[1 - s] + g.vw[v] <= maxw || w[s] > maxw;
            let Some((s, v)) = pick_move(cand, feasible, w[0] >= w[1]) else {
                break;
            };
            heaps[s].pop();
            flip(v, part, &mut ed, &mut w, &mut cut);
            locked[v] = true;
            moves.push(v);
            for (u, _) in g.nbrs(v) {
                if !locked[u] {
                    stamp[u] = stamp[u].wrapping_add(1);
                    heaps[part[u] as usize].push(Entry::new(ed[u], u, stamp[u]));
                }
            }
            let sc = score(&w, cut);
            if sc < best {
                best = sc;
                best_len = moves.len();
            }
        }
        // Roll back to the best prefix.
        for &v in moves[best_len..].iter().rev() {
            flip(v, part, &mut ed, &mut w, &mut cut);
        }
        for &v in &moves {
            locked[v] = false;
        }
        moves.clear();
        if best >= start {
            break;
        }
    }
}

/// A minimum vertex cover of the cut edges of a bisection (unit vertex
/// weights assumed, as on the finest level): labels 0, 1 and 2 (separator).
fn vertex_cover(g: &Graph, part: &[u8]) -> Vec<u8> {
    let n = g.n();
    // Bipartite graph: boundary vertices of part 0 (left) and part 1 (right).
    let left: Vec<usize> = (0..n)
        .filter(|&v| part[v] == 0 && g.nbrs(v).any(|(u, _)| part[u] == 1))
        .collect();
    let mut mate = vec![usize::MAX; n];
    // Augmenting paths (DFS, iterative) from every left vertex.
    let mut seen = vec![usize::MAX; n];
    for (k, &l) in left.iter().enumerate() {
        // stack of (left vertex, next neighbour position)
        let mut stack: Vec<(usize, usize)> = vec![(l, g.xadj[l])];
        let mut path: Vec<usize> = Vec::new(); // right vertices chosen along the stack
        seen[l] = k;
        let mut found = false;
        while let Some(&mut (x, ref mut pos)) = stack.last_mut() {
            if *pos >= g.xadj[x + 1] {
                stack.pop();
                path.pop();
                continue;
            }
            let r = g.adj[*pos] as usize;
            *pos += 1;
            if part[r] != 1 || seen[r] == k {
                continue;
            }
            seen[r] = k;
            if mate[r] == usize::MAX {
                path.push(r);
                found = true;
                break;
            }
            let y = mate[r];
            path.push(r);
            stack.push((y, g.xadj[y]));
        }
        if found {
            // stack[i].0 is matched to path[i].
            for (i, &(x, _)) in stack.iter().enumerate() {
                let r = path[i];
                mate[x] = r;
                mate[r] = x;
            }
        }
    }
    // König: Z = vertices reachable from unmatched left vertices by alternating paths.
    let mut in_z = vec![false; n];
    let mut queue: Vec<usize> = left.iter().copied().filter(|&l| mate[l] == usize::MAX).collect();
    for &l in &queue {
        in_z[l] = true;
    }
    while let Some(x) = queue.pop() {
        for (r, _) in g.nbrs(x) {
            if part[r] == 1 && !in_z[r] {
                in_z[r] = true;
                let y = mate[r];
                if y != usize::MAX && !in_z[y] {
                    in_z[y] = true;
                    queue.push(y);
                }
            }
        }
    }
    let mut sep = part.to_vec();
    for &l in &left {
        if !in_z[l] {
            sep[l] = 2;
        }
    }
    for v in 0..n {
        if part[v] == 1 && in_z[v] {
            sep[v] = 2;
        }
    }
    sep
}

/// FM refinement of a vertex separator (labels 0, 1, 2) with unit weights:
/// moving separator vertex `v` into part `s` pulls its neighbours in the
/// other part into the separator; gain = 1 - (number pulled).
fn fm_node(g: &Graph, sep: &mut [u8]) {
    let n = g.n();
    let total = g.total_weight();
    let maxw = max_part_weight(total);
    let mut stamp = vec![0u32; n];
    let mut locked = vec![false; n];
    let gain_into = |sep: &[u8], v: usize, s: u8| -> i64 {
        let other = 1 - s;
        1 - g
            .nbrs(v)
            .filter(|&(u, _)| sep[u] == other)
            .map(|(u, _)| g.vw[u])
            .sum::<i64>()
    };
    for _pass in 0..FM_PASSES {
        let mut w = [0i64; 3];
        for v in 0..n {
            w[sep[v] as usize] += g.vw[v];
        }
        let mut heaps = [BinaryHeap::new(), BinaryHeap::new()];
        for v in 0..n {
            locked[v] = false;
            stamp[v] = stamp[v].wrapping_add(1);
            if sep[v] == 2 {
                for s in 0..2u8 {
                    heaps[s as usize].push(Entry::new(gain_into(sep, v, s), v, stamp[v]));
                }
            }
        }
        let score = |w: &[i64; 3]| (w[0].max(w[1]) > maxw, w[2], w[0].max(w[1]));
        let start = score(&w);
        let mut best = start;
        // Log: (moved vertex, target side, pulled vertices).
        let mut log: Vec<(usize, u8, Vec<usize>)> = Vec::new();
        let mut best_len = 0;
        while log.len() - best_len < FM_STALL {
            let cand = [0, 1].map(|s| top_valid(&mut heaps[s], |v, st| !locked[v] && st == stamp[v] && sep[v] == 2));
            // A move into side `s`; on equal gains, into the lighter side.
            let feasible = |s: usize, v: usize| w[s] + g.vw[v] <= maxw;
            let Some((s, v)) = pick_move(cand, feasible, w[0] <= w[1]) else {
                break;
            };
            heaps[s].pop();
            let other = (1 - s) as u8;
            sep[v] = s as u8;
            locked[v] = true;
            w[2] -= g.vw[v];
            w[s] += g.vw[v];
            let mut pulled = Vec::new();
            for (u, _) in g.nbrs(v) {
                if sep[u] == other {
                    sep[u] = 2;
                    w[other as usize] -= g.vw[u];
                    w[2] += g.vw[u];
                    pulled.push(u);
                }
            }
            // Gains change for separator vertices within distance 2 of v.
            let mut touched: Vec<usize> = Vec::new();
            for &u in &pulled {
                touched.push(u);
                for (x, _) in g.nbrs(u) {
                    if sep[x] == 2 {
                        touched.push(x);
                    }
                }
            }
            for (x, _) in g.nbrs(v) {
                if sep[x] == 2 {
                    touched.push(x);
                }
            }
            touched.sort_unstable();
            touched.dedup();
            for x in touched {
                if !locked[x] && sep[x] == 2 {
                    stamp[x] = stamp[x].wrapping_add(1);
                    for t in 0..2u8 {
                        heaps[t as usize].push(Entry::new(gain_into(sep, x, t), x, stamp[x]));
                    }
                }
            }
            log.push((v, s as u8, pulled));
            let sc = score(&w);
            if sc < best {
                best = sc;
                best_len = log.len();
            }
        }
        for (v, s, pulled) in log.drain(best_len..).rev() {
            let other = 1 - s;
            for u in pulled {
                sep[u] = other;
            }
            sep[v] = 2;
        }
        if best >= start {
            break;
        }
    }
}

#[cfg(test)]
mod tests;
