//! The last cleaning steps: pairing the faces along every edge, orienting
//! them consistently and making every vertex a single fan. Strictly, a
//! surface that is not an orientable 2-manifold is rejected with an error
//! naming the first offending element; by default it is repaired.
//!
//! # Faces, slots, pairs
//! Slot `3f + i` is the edge `faces[f][i] -> faces[f][(i + 1) % 3]` of face
//! `f`. Two slots on the same undirected edge may be *paired*: their faces are
//! neighbours. Every slot has at most one partner, so around any vertex the
//! corners joined by pairs form paths (an open fan) or cycles (a closed fan):
//! once each vertex is split into one copy per such group and every edge
//! carries at most one pair, the surface is a 2-manifold.
//!
//! # Repair
//! 1. An edge of two faces pairs them. An edge of three or more faces
//!    (`non-manifold-edges`) pairs them greedily in face order, each face with
//!    the next unpaired one of opposite direction (else of any direction); a
//!    face left over keeps that edge as a boundary.
//! 2. A breadth-first walk over the pairs gives each face an orientation class;
//!    a pair whose faces cannot agree (a Moebius strip) is cut
//!    (`non-orientable`), so the walk's classes are consistent by construction.
//!    Per component the smaller class is flipped (`flipped-faces`), as without
//!    repair.
//! 3. Corners of one vertex joined through pairs form its fans; the fan with
//!    the smallest corner keeps the vertex, each other fan gets a new vertex at
//!    the same position, appended after the mesh's vertices in vertex order
//!    (`non-manifold-vertices`, counting the vertices that were split).
//! 4. If after the split an edge still carries more than one pair, or two
//!    faces that are not paired (their fans meet elsewhere), every face of it
//!    but the first pair is detached from all its neighbours
//!    (`tangled-faces`) and step 3 is redone. Detached faces never share an
//!    edge (their corners are fans of their own), so this ends.

use crate::clean::MeshError;
use crate::raw::RawMesh;

const NONE: u32 = u32::MAX;

/// What the repair did, in mesh vertex and face indices (before the split).
#[derive(Debug, Default)]
pub(crate) struct Repairs {
    /// Faces whose orientation was reversed.
    pub(crate) flipped: Vec<usize>,
    /// Edges of more than two faces: `(a, b, faces)`.
    pub(crate) split_edges: Vec<(u32, u32, Vec<usize>)>,
    /// Pairs cut to make a component orientable: `(a, b, f, g)`.
    pub(crate) cut: Vec<(u32, u32, usize, usize)>,
    /// Vertices split into several: `(vertex, fans)`.
    pub(crate) split_vertices: Vec<(u32, usize)>,
    /// Faces detached from all their neighbours.
    pub(crate) detached: Vec<usize>,
    /// For each vertex appended by the split, the vertex it copies.
    pub(crate) copies: Vec<u32>,
}

/// Names of input elements for the errors and findings.
pub(crate) struct Names<'a> {
    pub(crate) input_face: &'a [u32],
    pub(crate) input_vertex: &'a [u32],
    pub(crate) raw: &'a RawMesh,
}

impl Names<'_> {
    pub(crate) fn face(&self, f: usize) -> String {
        let p = self.input_face[f] as usize;
        format!("face {p} ({})", self.raw.polygon_location(p))
    }
    pub(crate) fn vertex(&self, v: u32) -> String {
        let iv = self.input_vertex[v as usize] as usize;
        format!("vertex {iv} ({})", self.raw.vertex_location(iv))
    }
}

fn endpoints(faces: &[[u32; 3]], s: usize) -> (u32, u32) {
    let t = faces[s / 3];
    (t[s % 3], t[(s % 3 + 1) % 3])
}

/// Slots grouped by undirected edge: `(min, max, slot)` sorted.
pub(crate) fn edge_groups(faces: &[[u32; 3]]) -> Vec<(u32, u32, u32)> {
    let mut keys: Vec<(u32, u32, u32)> = Vec::with_capacity(3 * faces.len());
    for (f, t) in faces.iter().enumerate() {
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            keys.push((a.min(b), a.max(b), (3 * f + i) as u32));
        }
    }
    keys.sort_unstable();
    keys
}

/// The runs of equal edges in `keys` (as sorted by [`edge_groups`]).
pub(crate) fn edge_runs(keys: &[(u32, u32, u32)]) -> impl Iterator<Item = &[(u32, u32, u32)]> {
    keys.chunk_by(|x, y| (x.0, x.1) == (y.0, y.1))
}

/// Pairs, orients and (unless `strict`) splits: see the module docs. On
/// success `faces` are consistently oriented and refer to
/// `n_vertices + copies.len()` vertices.
pub(crate) fn make_manifold(
    faces: &mut [[u32; 3]],
    n_vertices: usize,
    strict: bool,
    names: &Names<'_>,
) -> Result<Repairs, MeshError> {
    let nf = faces.len();
    let mut rep = Repairs::default();
    let mut pair = vec![NONE; 3 * nf];
    let keys = edge_groups(faces);
    for group in edge_runs(&keys) {
        match group.len() {
            1 => {}
            2 => {
                pair[group[0].2 as usize] = group[1].2;
                pair[group[1].2 as usize] = group[0].2;
            }
            _ => {
                let mut fs: Vec<usize> = group.iter().map(|k| (k.2 / 3) as usize).collect();
                fs.dedup();
                if strict {
                    return Err(non_manifold_edge(group, &fs, names));
                }
                let mut left: Vec<u32> = group.iter().map(|k| k.2).collect();
                while left.len() >= 2 {
                    let s = left.remove(0);
                    let (a, _) = endpoints(faces, s as usize);
                    let j = left
                        .iter()
                        .position(|&t| endpoints(faces, t as usize).1 == a)
                        .unwrap_or(0);
                    let t = left.remove(j);
                    pair[s as usize] = t;
                    pair[t as usize] = s;
                }
                rep.split_edges.push((group[0].0, group[0].1, fs));
            }
        }
    }
    orient(faces, &mut pair, strict, names, &mut rep)?;
    if !strict {
        split_fans(faces, n_vertices, &mut pair, &mut rep);
    }
    for &f in &rep.flipped {
        faces[f].swap(1, 2);
    }
    Ok(rep)
}

fn non_manifold_edge(group: &[(u32, u32, u32)], fs: &[usize], names: &Names<'_>) -> MeshError {
    let (a, b) = (
        i64::from(names.input_vertex[group[0].0 as usize]),
        i64::from(names.input_vertex[group[0].1 as usize]),
    );
    // A triangle's edge that is no edge of its input polygon is a diagonal.
    let diagonal_of = fs.iter().map(|&f| names.input_face[f] as usize).find(|&p| {
        let poly = &names.raw.polygons[p];
        poly.len() > 3
            && !(0..poly.len()).any(|k| {
                let (x, y) = (poly[k], poly[(k + 1) % poly.len()]);
                (x, y) == (a, b) || (x, y) == (b, a)
            })
    });
    MeshError::NonManifoldEdge {
        a: a as u32,
        b: b as u32,
        triangles: group.len(),
        hint: diagonal_of.map_or(String::new(), |p| {
            format!(
                "; it is a diagonal that triangulating face {p} ({}) added (both of its diagonals were edges already)",
                names.raw.polygon_location(p)
            )
        }),
        polygons: {
            let mut ps: Vec<String> = fs.iter().map(|&f| names.face(f)).collect();
            ps.dedup();
            ps
        },
    }
}

/// Step 2: orientation classes by a breadth-first walk over the pairs (its
/// fronts meet along a short cut on a Moebius strip); conflicts
/// are an error (`strict`) or cut. Records the faces to flip.
fn orient(
    faces: &[[u32; 3]],
    pair: &mut [u32],
    strict: bool,
    names: &Names<'_>,
    rep: &mut Repairs,
) -> Result<(), MeshError> {
    let nf = faces.len();
    let mut parity = vec![u8::MAX; nf];
    let mut queue = std::collections::VecDeque::new();
    for seed in 0..nf {
        if parity[seed] != u8::MAX {
            continue;
        }
        parity[seed] = 0;
        let mut members = vec![seed];
        queue.push_back(seed);
        while let Some(f) = queue.pop_front() {
            for i in 0..3 {
                let s = pair[3 * f + i];
                if s == NONE {
                    continue;
                }
                let (g, j) = ((s / 3) as usize, (s % 3) as usize);
                // Same direction on the shared edge means opposite orientation classes.
                let same_dir = faces[f][i] == faces[g][j];
                let want = parity[f] ^ u8::from(same_dir);
                if parity[g] == u8::MAX {
                    parity[g] = want;
                    members.push(g);
                    queue.push_back(g);
                } else if parity[g] != want {
                    let (a, b) = (faces[f][i], faces[f][(i + 1) % 3]);
                    if strict {
                        let (p0, p1) = (names.input_face[f] as usize, names.input_face[g] as usize);
                        return Err(MeshError::NonOrientable {
                            a: names.input_vertex[a as usize],
                            b: names.input_vertex[b as usize],
                            p0,
                            l0: names.raw.polygon_location(p0),
                            p1,
                            l1: names.raw.polygon_location(p1),
                        });
                    }
                    pair[3 * f + i] = NONE;
                    pair[s as usize] = NONE;
                    rep.cut.push((a, b, f, g));
                }
            }
        }
        let ones = members.iter().filter(|&&f| parity[f] == 1).count();
        let flip_class = if ones * 2 > members.len() { 0 } else { 1 };
        for &f in &members {
            if parity[f] == flip_class {
                rep.flipped.push(f);
            }
        }
    }
    rep.flipped.sort_unstable();
    Ok(())
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let p = parent[x as usize];
        parent[x as usize] = parent[p as usize];
        x = p;
    }
    x
}

/// Corner `3f + (position of v in face f)`.
fn corner(faces: &[[u32; 3]], f: usize, v: u32) -> u32 {
    let k = faces[f].iter().position(|&w| w == v).unwrap_or(0);
    (3 * f + k) as u32
}

/// Steps 3 and 4: one vertex per fan, detaching faces until every edge
/// carries at most one pair. Relabels `faces`.
fn split_fans(faces: &mut [[u32; 3]], n_vertices: usize, pair: &mut [u32], rep: &mut Repairs) {
    let original: Vec<[u32; 3]> = faces.to_vec();
    let nf = faces.len();
    loop {
        let mut parent: Vec<u32> = (0..3 * nf as u32).collect();
        for s in 0..3 * nf {
            let t = pair[s];
            if t == NONE || (t as usize) < s {
                continue;
            }
            let (a, b) = endpoints(&original, s);
            let (f, g) = (s / 3, t as usize / 3);
            for v in [a, b] {
                let (x, y) = (
                    find(&mut parent, corner(&original, f, v)),
                    find(&mut parent, corner(&original, g, v)),
                );
                if x != y {
                    parent[x.max(y) as usize] = x.min(y);
                }
            }
        }
        // The smallest corner of each class is its root (unions keep the
        // smaller root), so corners in increasing order meet each class's
        // root first.
        let mut class_vertex = vec![NONE; 3 * nf];
        let mut first_root = vec![NONE; n_vertices];
        let mut fans = vec![0usize; n_vertices];
        let mut copies = Vec::new();
        for c in 0..3 * nf as u32 {
            let v = original[c as usize / 3][c as usize % 3];
            let r = find(&mut parent, c);
            if class_vertex[r as usize] == NONE {
                fans[v as usize] += 1;
                class_vertex[r as usize] = if first_root[v as usize] == NONE {
                    first_root[v as usize] = r;
                    v
                } else {
                    copies.push(v);
                    (n_vertices + copies.len() - 1) as u32
                };
            }
            faces[c as usize / 3][c as usize % 3] = class_vertex[r as usize];
        }
        // An edge must now carry one pair or one face.
        let keys = edge_groups(faces);
        let mut tangled = Vec::new();
        for group in edge_runs(&keys) {
            let ok = group.len() == 1 || (group.len() == 2 && pair[group[0].2 as usize] == group[1].2);
            if ok {
                continue;
            }
            let s = group[0].2 as usize;
            let keep = if pair[s] != NONE && group.iter().any(|k| k.2 == pair[s]) {
                [s / 3, pair[s] as usize / 3]
            } else {
                [s / 3, s / 3]
            };
            tangled.extend(group.iter().map(|k| (k.2 / 3) as usize).filter(|f| !keep.contains(f)));
        }
        if tangled.is_empty() {
            rep.split_vertices = fans
                .iter()
                .enumerate()
                .filter(|(_, &n)| n > 1)
                .map(|(v, &n)| (v as u32, n))
                .collect();
            // Copies in vertex order (then fan order), as the module docs promise.
            let mut order: Vec<usize> = (0..copies.len()).collect();
            order.sort_by_key(|&i| (copies[i], i));
            let mut new_id = vec![0u32; copies.len()];
            for (rank, &i) in order.iter().enumerate() {
                new_id[i] = (n_vertices + rank) as u32;
            }
            for t in faces.iter_mut() {
                for v in t.iter_mut() {
                    if *v as usize >= n_vertices {
                        *v = new_id[*v as usize - n_vertices];
                    }
                }
            }
            rep.copies = order.iter().map(|&i| copies[i]).collect();
            rep.detached.sort_unstable();
            rep.detached.dedup();
            return;
        }
        for f in tangled {
            for i in 0..3 {
                let t = pair[3 * f + i];
                if t != NONE {
                    pair[t as usize] = NONE;
                    pair[3 * f + i] = NONE;
                }
            }
            rep.detached.push(f);
        }
    }
}
