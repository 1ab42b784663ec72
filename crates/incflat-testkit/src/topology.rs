//! Small, dependency-free topology counts on raw face lists (any arity).

use std::collections::BTreeSet;

use crate::FaceSource;

/// Undirected edges `(min, max)` of all faces (consecutive vertices, cyclically);
/// self-loops from repeated vertices are skipped.
pub fn edge_set(mesh: &impl FaceSource) -> BTreeSet<(u32, u32)> {
    let mut edges = BTreeSet::new();
    for f in 0..mesh.n_faces() {
        let p = mesh.face(f);
        for i in 0..p.len() {
            let (a, b) = (p[i], p[(i + 1) % p.len()]);
            if a != b {
                edges.insert((a.min(b), a.max(b)));
            }
        }
    }
    edges
}

/// `V - E + F` with `V` = all positions (referenced or not) and `E` from [`edge_set`].
pub fn euler_characteristic(mesh: &impl FaceSource) -> i64 {
    mesh.positions().len() as i64 - edge_set(mesh).len() as i64 + mesh.n_faces() as i64
}

fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

fn union(parent: &mut [usize], a: usize, b: usize) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        parent[ra.max(rb)] = ra.min(rb);
    }
}

/// Connected components of the vertices used by faces (unreferenced vertices are ignored).
pub fn component_count(mesh: &impl FaceSource) -> usize {
    let n = mesh.positions().len();
    let mut parent: Vec<usize> = (0..n).collect();
    let mut used = vec![false; n];
    for f in 0..mesh.n_faces() {
        let p = mesh.face(f);
        for &v in p {
            used[v as usize] = true;
            union(&mut parent, p[0] as usize, v as usize);
        }
    }
    (0..n).filter(|&v| used[v] && find(&mut parent, v) == v).count()
}

/// Boundary loops: connected components of the graph of edges used by exactly one
/// face. Meaningful for manifold meshes (every boundary vertex has two boundary edges).
pub fn boundary_loop_count(mesh: &impl FaceSource) -> usize {
    let mut uses: std::collections::BTreeMap<(u32, u32), usize> = std::collections::BTreeMap::new();
    for f in 0..mesh.n_faces() {
        let p = mesh.face(f);
        for i in 0..p.len() {
            let (a, b) = (p[i], p[(i + 1) % p.len()]);
            if a != b {
                *uses.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
    }
    let n = mesh.positions().len();
    let mut parent: Vec<usize> = (0..n).collect();
    let mut on_boundary = vec![false; n];
    for (&(a, b), &k) in &uses {
        if k == 1 {
            on_boundary[a as usize] = true;
            on_boundary[b as usize] = true;
            union(&mut parent, a as usize, b as usize);
        }
    }
    (0..n).filter(|&v| on_boundary[v] && find(&mut parent, v) == v).count()
}
