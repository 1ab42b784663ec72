//! Test meshes built in code (and a tiny OBJ `v`/`f` reader for real files).
#![allow(dead_code, unreachable_pub, clippy::unwrap_used)]

use std::f64::consts::PI;

use incflat_mesh::{ManifoldMesh, VertexData};

pub mod check;

/// A mesh with positions and its expected topology per component.
pub struct TestMesh {
    pub name: String,
    pub mesh: ManifoldMesh,
    pub pos: VertexData<[f64; 3]>,
    /// Expected (genus, boundary loops) per component, in component order.
    pub expected: Vec<(u32, usize)>,
}

pub type Soup = (Vec<[f64; 3]>, Vec<[u32; 3]>);

pub fn build(name: &str, soup: Soup, expected: Vec<(u32, usize)>) -> TestMesh {
    let (p, f) = soup;
    let mesh = ManifoldMesh::new(p.len(), &f).unwrap_or_else(|e| panic!("{name}: {e}"));
    let t = mesh.component_topology();
    let got: Vec<(u32, usize)> = t.iter().map(|c| (c.genus, c.n_boundary_loops)).collect();
    assert_eq!(got, expected, "{name}: unexpected topology");
    TestMesh {
        name: name.to_string(),
        mesh,
        pos: VertexData::from_vec(p),
        expected,
    }
}

/// Deterministic pseudo-random number in [-1, 1].
pub fn hash01(i: usize, salt: u64) -> f64 {
    let mut x = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ salt.wrapping_mul(0xD1B5_4A32_D192_ED03);
    x ^= x >> 31;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 29;
    x = x.wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^= x >> 32;
    (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

pub fn perturb(soup: Soup, amp: f64, salt: u64) -> Soup {
    let (mut p, f) = soup;
    for (i, q) in p.iter_mut().enumerate() {
        for (k, x) in q.iter_mut().enumerate() {
            *x += amp * hash01(3 * i + k, salt);
        }
    }
    (p, f)
}

/// Disjoint union.
pub fn union(parts: Vec<Soup>) -> Soup {
    let mut p = Vec::new();
    let mut f = Vec::new();
    for (pp, ff) in parts {
        let o = p.len() as u32;
        p.extend(pp);
        f.extend(ff.into_iter().map(|t| [t[0] + o, t[1] + o, t[2] + o]));
    }
    (p, f)
}

pub fn right_isosceles() -> Soup {
    (vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], vec![[0, 1, 2]])
}

/// A regular tetrahedron (`incflat-testkit`'s generator).
pub fn tetrahedron() -> Soup {
    let t = incflat_testkit::tetrahedron();
    (t.positions, t.faces)
}

/// A unit icosphere (`incflat-testkit`'s generator).
pub fn icosphere(levels: usize) -> Soup {
    let m = incflat_testkit::icosphere(levels as u32);
    (m.positions, m.faces)
}

/// An `n x m` torus of revolution (`incflat-testkit`'s generator).
pub fn torus(n: usize, m: usize, big_r: f64, r: f64) -> Soup {
    let t = incflat_testkit::torus(n as u32, m as u32, big_r, r);
    (t.positions, t.faces)
}

/// A bumpy square grid disk (`n x n` cells) with alternating diagonals.
pub fn disk(n: usize) -> Soup {
    let mut p = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (i as f64 / n as f64, j as f64 / n as f64);
            p.push([x, y, 0.3 * (3.0 * x).sin() * (2.0 * y).cos()]);
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut f = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if (i + j) % 2 == 0 {
                f.push([a, b, c]);
                f.push([a, c, d]);
            } else {
                f.push([a, b, d]);
                f.push([b, c, d]);
            }
        }
    }
    (p, f)
}

/// A wavy annulus: `rings` rings of `segs` segments between radii 1 and 2.
pub fn annulus(rings: usize, segs: usize) -> Soup {
    let mut p = Vec::new();
    for k in 0..=rings {
        let r = 1.0 + k as f64 / rings as f64;
        for s in 0..segs {
            let a = 2.0 * PI * s as f64 / segs as f64;
            p.push([r * a.cos(), r * a.sin(), 0.2 * (3.0 * a).sin() * r]);
        }
    }
    let id = |k: usize, s: usize| (k * segs + s % segs) as u32;
    let mut f = Vec::new();
    for k in 0..rings {
        for s in 0..segs {
            let (a, b, c, d) = (id(k, s), id(k, s + 1), id(k + 1, s + 1), id(k + 1, s));
            f.push([a, b, c]);
            f.push([a, c, d]);
        }
    }
    (p, f)
}

/// Boundary of a thickened `nx x ny` grid of unit squares with the cells in
/// `holes` removed: a closed surface of genus `holes.len()` (holes must be
/// interior, non-touching cells).
pub fn thickened_grid(nx: usize, ny: usize, holes: &[(usize, usize)]) -> Soup {
    let nvl = (nx + 1) * (ny + 1);
    let top = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    let bot = |i: usize, j: usize| (nvl + j * (nx + 1) + i) as u32;
    let mut p = Vec::new();
    for z in [1.0, 0.0] {
        for j in 0..=ny {
            for i in 0..=nx {
                p.push([i as f64, j as f64, z]);
            }
        }
    }
    let present = |i: isize, j: isize| {
        i >= 0 && j >= 0 && (i as usize) < nx && (j as usize) < ny && !holes.contains(&(i as usize, j as usize))
    };
    let mut f = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            if !present(i as isize, j as isize) {
                continue;
            }
            let c = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let t: Vec<u32> = c.iter().map(|&(a, b)| top(a, b)).collect();
            let b: Vec<u32> = c.iter().map(|&(a, b)| bot(a, b)).collect();
            f.push([t[0], t[1], t[2]]);
            f.push([t[0], t[2], t[3]]);
            f.push([b[0], b[2], b[1]]);
            f.push([b[0], b[3], b[2]]);
            // Walls on boundary edges (directed CCW around the cell).
            let nbr = [(0isize, -1isize), (1, 0), (0, 1), (-1, 0)];
            for k in 0..4 {
                if present(i as isize + nbr[k].0, j as isize + nbr[k].1) {
                    continue;
                }
                let (a, bb) = (c[k], c[(k + 1) % 4]);
                let (at, bt, ab, bbt) = (top(a.0, a.1), top(bb.0, bb.1), bot(a.0, a.1), bot(bb.0, bb.1));
                f.push([bt, at, ab]);
                f.push([bt, ab, bbt]);
            }
        }
    }
    (p, f)
}

/// Removes the faces with the given indices (vertices stay; they must stay used).
pub fn remove_faces(soup: Soup, remove: &[usize]) -> Soup {
    let (p, f) = soup;
    let f = f
        .into_iter()
        .enumerate()
        .filter(|(i, _)| !remove.contains(i))
        .map(|(_, t)| t)
        .collect();
    (p, f)
}

/// The standard synthetic test set.
pub fn test_meshes() -> Vec<TestMesh> {
    vec![
        build("tetrahedron", tetrahedron(), vec![(0, 0)]),
        build("icosphere2", perturb(icosphere(2), 0.02, 1), vec![(0, 0)]),
        build("torus", perturb(torus(16, 9, 2.0, 0.7), 0.02, 2), vec![(1, 0)]),
        build(
            "genus2",
            perturb(thickened_grid(5, 3, &[(1, 1), (3, 1)]), 0.03, 3),
            vec![(2, 0)],
        ),
        build("genus3", thickened_grid(7, 3, &[(1, 1), (3, 1), (5, 1)]), vec![(3, 0)]),
        build("disk", disk(7), vec![(0, 1)]),
        build("annulus", annulus(3, 14), vec![(0, 2)]),
        build(
            "punctured_torus",
            remove_faces(torus(10, 8, 2.0, 0.8), &[5, 77]),
            vec![(1, 2)],
        ),
        build(
            "union",
            union(vec![torus(8, 6, 2.0, 0.7), disk(3), icosphere(1), annulus(2, 9)]),
            vec![(1, 0), (0, 1), (0, 0), (0, 2)],
        ),
        build("triangle", right_isosceles(), vec![(0, 1)]),
    ]
}

/// Minimal OBJ reader: `v x y z` and `f a b c` (1-based, `a/b/c` forms, fan-triangulated).
pub fn read_obj(path: &std::path::Path) -> Option<Soup> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut p = Vec::new();
    let mut f = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.take(3).map(|s| s.parse().unwrap()).collect();
                p.push([c[0], c[1], c[2]]);
            }
            Some("f") => {
                let idx: Vec<u32> = it
                    .map(|s| {
                        let i: i64 = s.split('/').next().unwrap().parse().unwrap();
                        if i < 0 {
                            (p.len() as i64 + i) as u32
                        } else {
                            (i - 1) as u32
                        }
                    })
                    .collect();
                for k in 1..idx.len() - 1 {
                    f.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {}
        }
    }
    Some((p, f))
}
