use super::*;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::SymbolicSparseColMat;
use faer::Side;

/// Adjacency lists (both directions) from an edge list.
fn csr(n: usize, edges: &[(usize, usize)]) -> (Vec<usize>, Vec<usize>) {
    let mut lists = vec![Vec::new(); n];
    for &(a, b) in edges {
        lists[a].push(b);
        lists[b].push(a);
    }
    let mut xadj = vec![0];
    let mut adj = Vec::new();
    for l in &mut lists {
        l.sort_unstable();
        l.dedup();
        adj.extend_from_slice(l);
        xadj.push(adj.len());
    }
    (xadj, adj)
}

/// A `w x h` grid of vertices triangulated with one diagonal per square (the
/// graph of a planar triangle mesh), offset by `base`.
fn tri_grid(w: usize, h: usize, base: usize) -> Vec<(usize, usize)> {
    let id = |i: usize, j: usize| base + j * w + i;
    let mut e = Vec::new();
    for j in 0..h {
        for i in 0..w {
            if i + 1 < w {
                e.push((id(i, j), id(i + 1, j)));
            }
            if j + 1 < h {
                e.push((id(i, j), id(i, j + 1)));
            }
            if i + 1 < w && j + 1 < h {
                e.push((id(i, j), id(i + 1, j + 1)));
            }
        }
    }
    e
}

fn assert_permutation(p: &[usize], n: usize) {
    assert_eq!(p.len(), n);
    let mut seen = vec![false; n];
    for &v in p {
        assert!(v < n && !seen[v], "not a permutation at {v}");
        seen[v] = true;
    }
}

/// Flops (sum of squared column counts) of the Cholesky factorization of a
/// matrix with the graph's pattern (plus the diagonal) under `ordering`
/// (faer's simplicial symbolic analysis, so no supernode padding).
fn factor_flops(n: usize, xadj: &[usize], adj: &[usize], ordering: SymmetricOrdering<'_, usize>) -> usize {
    // Lower triangle with the diagonal, column by column.
    let mut cp = vec![0usize];
    let mut ri = Vec::new();
    for j in 0..n {
        ri.push(j);
        ri.extend(adj[xadj[j]..xadj[j + 1]].iter().copied().filter(|&i| i > j));
        cp.push(ri.len());
    }
    let pat = SymbolicSparseColMat::new_checked(n, n, cp, None, ri);
    let params = CholeskySymbolicParams {
        supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
        ..Default::default()
    };
    let sym = factorize_symbolic_cholesky(pat.as_ref(), Side::Lower, ordering, params).unwrap();
    match sym.raw() {
        SymbolicCholeskyRaw::Simplicial(s) => {
            let cp = s.col_ptr();
            // Flops of the factorization: sum of squared column counts.
            (0..n).map(|j| (cp[j + 1] - cp[j]).pow(2)).sum()
        }
        SymbolicCholeskyRaw::Supernodal(_) => unreachable!("simplicial was forced"),
    }
}

fn nd_flops(n: usize, xadj: &[usize], adj: &[usize]) -> usize {
    let fwd = nested_dissection(n, xadj, adj).unwrap();
    assert_permutation(&fwd, n);
    let mut inv = vec![0; n];
    for (k, &v) in fwd.iter().enumerate() {
        inv[v] = k;
    }
    let perm = faer::perm::PermRef::new_checked(&fwd, &inv, n);
    factor_flops(n, xadj, adj, SymmetricOrdering::Custom(perm))
}

#[test]
fn closed_surfaces_factor_with_far_fewer_flops_than_amd() {
    // On closed surfaces of some size AMD's top separators are long: at 40K
    // to 45K vertices ND needs 0.52 of AMD's flops on both meshes. (On small
    // regular ones AMD is as good: a 160 x 80 torus gives ND 5.1e7, METIS's
    // ND 4.7e7 and AMD 4.6e7 flops.)
    for (name, m) in [
        ("icosphere(6)", incflat_testkit::icosphere(6)),
        ("torus", incflat_testkit::torus(300, 150, 3.0, 1.0)),
    ] {
        let n = m.n_vertices();
        let (xadj, adj) = csr(n, &mesh_edges(&m));
        let nd = nd_flops(n, &xadj, &adj);
        let amd = factor_flops(n, &xadj, &adj, SymmetricOrdering::Amd);
        eprintln!("{name} ({n} vertices): factorization flops ND {nd}, AMD {amd}");
        assert!((nd as f64) < 0.7 * amd as f64, "{name}: ND {nd} vs AMD {amd}");
    }
}

#[test]
fn planar_grid_is_no_worse_than_amd() {
    // On a regular planar grid AMD is already good; ND must not lose.
    let (w, h) = (150, 150);
    let n = w * h;
    let (xadj, adj) = csr(n, &tri_grid(w, h, 0));
    let nd = nd_flops(n, &xadj, &adj);
    let amd = factor_flops(n, &xadj, &adj, SymmetricOrdering::Amd);
    eprintln!("grid {w}x{h}: factorization flops ND {nd}, AMD {amd}");
    assert!(nd <= amd, "ND {nd} vs AMD {amd}");
}

#[test]
fn deterministic_and_insensitive_to_how_the_pattern_is_given() {
    let (w, h) = (70, 40);
    let n = w * h;
    let edges = tri_grid(w, h, 0);
    let (xadj, adj) = csr(n, &edges);
    let a = nested_dissection(n, &xadj, &adj).unwrap();
    let b = nested_dissection(n, &xadj, &adj).unwrap();
    assert_eq!(a, b);
    // One direction per edge, with self loops and repeats: same graph, same order.
    let mut lists = vec![Vec::new(); n];
    for &(p, q) in &edges {
        lists[p.min(q)].push(p.max(q));
        lists[p.min(q)].push(p.max(q));
    }
    for (v, l) in lists.iter_mut().enumerate() {
        l.push(v);
    }
    let mut x2 = vec![0];
    let mut a2 = Vec::new();
    for l in &lists {
        a2.extend_from_slice(l);
        x2.push(a2.len());
    }
    assert_eq!(nested_dissection(n, &x2, &a2).unwrap(), a);
}

#[test]
fn disconnected_and_degenerate_graphs_give_permutations() {
    // Two grids and isolated vertices.
    let mut e = tri_grid(30, 30, 0);
    e.extend(tri_grid(20, 25, 900));
    let n = 900 + 500 + 7;
    let (xadj, adj) = csr(n, &e);
    let p = nested_dissection(n, &xadj, &adj).unwrap();
    assert_permutation(&p, n);
    // Each connected piece is ordered contiguously (no separator spans them).
    let first_grid: Vec<bool> = p.iter().map(|&v| v < 900).collect();
    let switches = first_grid.windows(2).filter(|w| w[0] != w[1]).count();
    assert!(switches <= 2, "components interleaved: {switches} switches");

    // Many components (linear, not one pass per component): 60000 isolated
    // vertices and 20000 disjoint edges.
    let pairs: Vec<(usize, usize)> = (0..20000).map(|i| (60000 + 2 * i, 60000 + 2 * i + 1)).collect();
    let (x, a) = csr(100000, &pairs);
    let p = nested_dissection(100000, &x, &a).unwrap();
    assert_permutation(&p, 100000);
    let mut pos = vec![0usize; 100000];
    for (k, &v) in p.iter().enumerate() {
        pos[v] = k;
    }
    for i in 0..20000 {
        let (u, v) = (60000 + 2 * i, 60000 + 2 * i + 1);
        assert_eq!(pos[u].abs_diff(pos[v]), 1, "edge {u}-{v} split");
    }

    // Empty, single vertex, path, star, clique.
    assert_eq!(nested_dissection(0, &[0], &[]).unwrap(), Vec::<usize>::new());
    assert_eq!(nested_dissection(1, &[0, 0], &[]).unwrap(), vec![0]);
    let path: Vec<(usize, usize)> = (0..999).map(|i| (i, i + 1)).collect();
    let (x, a) = csr(1000, &path);
    assert_permutation(&nested_dissection(1000, &x, &a).unwrap(), 1000);
    // A path has fill-free orderings; ND's factor has at most a few extra entries per level.
    let path_flops = nd_flops(1000, &x, &a);
    // A path has fill-free orderings (about 4 flops per column); ND's
    // separators add a little per level, nothing quadratic.
    assert!(path_flops < 3 * 4000, "path factorization flops {path_flops}");
    let star: Vec<(usize, usize)> = (1..2000).map(|i| (0, i)).collect();
    let (x, a) = csr(2000, &star);
    assert_permutation(&nested_dissection(2000, &x, &a).unwrap(), 2000);
    let mut clique = Vec::new();
    for i in 0..200 {
        for j in i + 1..200 {
            clique.push((i, j));
        }
    }
    let (x, a) = csr(200, &clique);
    assert_permutation(&nested_dissection(200, &x, &a).unwrap(), 200);
}

#[test]
fn malformed_adjacency_is_rejected() {
    assert_eq!(nested_dissection(2, &[0, 1], &[1]), Err(OrderingError::BadOffsets));
    assert_eq!(
        nested_dissection(2, &[0, 2, 1], &[1, 0]),
        Err(OrderingError::BadOffsets)
    );
    assert_eq!(
        nested_dissection(2, &[0, 1, 2], &[1, 5]),
        Err(OrderingError::NeighborOutOfRange { vertex: 1, neighbor: 5 })
    );
}

#[test]
fn separator_separates() {
    // On a connected grid the top-level labelling must leave no edge between
    // the two parts, and both parts must be within the balance bound.
    let (w, h) = (60, 45);
    let n = w * h;
    let (xadj, adj) = csr(n, &tri_grid(w, h, 0));
    let fwd = nested_dissection(n, &xadj, &adj).unwrap();
    assert_permutation(&fwd, n);
    let mut g_adj = Vec::new();
    for &u in &adj {
        g_adj.push(u as u32);
    }
    let g = Graph {
        xadj: xadj.clone(),
        adj: g_adj,
        ew: vec![1; adj.len()],
        vw: vec![1; n],
    };
    let sep = separator(&g);
    for v in 0..n {
        for (u, _) in g.nbrs(v) {
            assert!(!(sep[v] == 0 && sep[u] == 1), "edge {v}-{u} crosses the separator");
        }
    }
    let count = |k: u8| sep.iter().filter(|&&s| s == k).count();
    let (a, b, s) = (count(0), count(1), count(2));
    assert!(a.max(b) as f64 <= MAX_PART * n as f64 + 1.0, "parts {a} {b}");
    // A straight cut of this grid needs 45 vertices; allow a ragged one.
    assert!(s <= 80, "separator of {s} vertices");
}

fn mesh_edges(m: &incflat_testkit::Mesh) -> Vec<(usize, usize)> {
    let mut e = Vec::new();
    for f in &m.faces {
        for k in 0..3 {
            e.push((f[k] as usize, f[(k + 1) % 3] as usize));
        }
    }
    e
}
