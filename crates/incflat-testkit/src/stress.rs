//! Stress families: generated meshes that real-world input looks like at its
//! worst (many holes, high genus, extreme aspect, slivers, far-off or tiny
//! coordinates, many components, small defects). `gen-stress DIR` writes them
//! as OBJ; `make stress` runs each through the seamless pipeline.
//!
//! Every generator is deterministic (a seeded SplitMix64, no global state).

use crate::generators::{icosphere, moebius, single_triangle, torus};
use crate::Mesh;

/// SplitMix64: small, deterministic, good enough to pick faces.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator with the given seed.
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform integer in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// `mesh` with `holes` holes punched around random faces: each hole is the
/// faces within 1 to `max_rings` vertex rings of its centre face (rings grow
/// through shared vertices, so holes may touch or merge, and a hole may pinch
/// a vertex). Vertices are kept (unused ones are dropped at import).
pub fn punched(mesh: &Mesh, holes: usize, seed: u64, max_rings: usize) -> Mesh {
    let mut rng = Rng::new(seed);
    let nv = mesh.positions.len();
    let mut vf: Vec<Vec<u32>> = vec![Vec::new(); nv];
    for (f, t) in mesh.faces.iter().enumerate() {
        for &v in t {
            vf[v as usize].push(f as u32);
        }
    }
    let mut removed = vec![false; mesh.faces.len()];
    for _ in 0..holes {
        let centre = rng.below(mesh.faces.len());
        let rings = 1 + rng.below(max_rings.max(1));
        let mut cur = vec![centre as u32];
        let mut seen = vec![false; mesh.faces.len()];
        seen[centre] = true;
        for _ in 1..rings {
            let mut next = cur.clone();
            for &f in &cur {
                for &v in &mesh.faces[f as usize] {
                    for &g in &vf[v as usize] {
                        if !std::mem::replace(&mut seen[g as usize], true) {
                            next.push(g);
                        }
                    }
                }
            }
            cur = next;
        }
        for f in cur {
            removed[f as usize] = true;
        }
    }
    // Never punch everything away: keep the first face at least.
    if removed.iter().all(|&r| r) {
        removed[0] = false;
    }
    Mesh {
        positions: mesh.positions.clone(),
        faces: mesh
            .faces
            .iter()
            .zip(&removed)
            .filter(|(_, &r)| !r)
            .map(|(t, _)| *t)
            .collect(),
    }
}

/// A closed surface of genus `g`: the boundary of a plate, `(2g + 1) n` by
/// `3n` cells of size `1/n`, with `g` square holes of `n x n` cells in a row,
/// thickness one cell; every cell face split into two triangles.
pub fn plate_with_holes(g: u32, n: u32) -> Mesh {
    let (w, h) = ((2 * g + 1) * n, 3 * n);
    let hole = |i: u32, j: u32| j >= n && j < 2 * n && (i / n) % 2 == 1;
    let solid = |i: i64, j: i64| i >= 0 && j >= 0 && (i as u32) < w && (j as u32) < h && !hole(i as u32, j as u32);
    let s = 1.0 / f64::from(n);
    // Grid vertices, top (z = +s/2) and bottom (z = -s/2), created on first use.
    let mut id = std::collections::BTreeMap::new();
    let mut positions = Vec::new();
    let mut vertex = |i: u32, j: u32, top: bool| -> u32 {
        *id.entry((i, j, top)).or_insert_with(|| {
            positions.push([f64::from(i) * s, f64::from(j) * s, if top { 0.5 * s } else { -0.5 * s }]);
            (positions.len() - 1) as u32
        })
    };
    let mut faces = Vec::new();
    let quad = |faces: &mut Vec<[u32; 3]>, q: [u32; 4]| {
        faces.push([q[0], q[1], q[2]]);
        faces.push([q[0], q[2], q[3]]);
    };
    for j in 0..h {
        for i in 0..w {
            if !solid(i64::from(i), i64::from(j)) {
                continue;
            }
            let c = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let top = c.map(|(a, b)| vertex(a, b, true));
            let bot = c.map(|(a, b)| vertex(a, b, false));
            quad(&mut faces, top);
            quad(&mut faces, [bot[0], bot[3], bot[2], bot[1]]);
            // Walls on the cell's edges that border a hole or the outside: the
            // top quad runs a -> b along the edge, the wall b -> a.
            let nbr = [(0i64, -1i64), (1, 0), (0, 1), (-1, 0)];
            for k in 0..4 {
                let (di, dj) = nbr[k];
                if solid(i64::from(i) + di, i64::from(j) + dj) {
                    continue;
                }
                let (a, b) = (k, (k + 1) % 4);
                quad(&mut faces, [top[b], top[a], bot[a], bot[b]]);
            }
        }
    }
    Mesh { positions, faces }
}

/// A planar strip `length` by `width` in `nx` by `ny` cells (two triangles each).
pub fn ribbon(length: f64, width: f64, nx: u32, ny: u32) -> Mesh {
    let id = |i: u32, j: u32| j * (nx + 1) + i;
    let mut positions = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            positions.push([
                length * f64::from(i) / f64::from(nx),
                width * f64::from(j) / f64::from(ny),
                0.0,
            ]);
        }
    }
    let mut faces = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    Mesh { positions, faces }
}

/// An open cylinder of circumference 1 and the given length, `around` by
/// `along` cells (two triangles each), outward oriented.
pub fn cylinder(length: f64, around: u32, along: u32) -> Mesh {
    let r = 1.0 / std::f64::consts::TAU;
    let id = |i: u32, j: u32| j * around + (i % around);
    let mut positions = Vec::new();
    for j in 0..=along {
        for i in 0..around {
            let a = std::f64::consts::TAU * f64::from(i) / f64::from(around);
            positions.push([r * a.cos(), r * a.sin(), length * f64::from(j) / f64::from(along)]);
        }
    }
    let mut faces = Vec::new();
    for j in 0..along {
        for i in 0..around {
            faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    Mesh { positions, faces }
}

/// `mesh` with every `every`-th face `(a, b, c)` split in three at the point
/// `at(pa, pb, pc)` (a new vertex `s`: faces `(a, b, s)`, `(b, c, s)`, `(c, a, s)`).
fn split_every(mesh: &Mesh, every: usize, at: impl Fn([f64; 3], [f64; 3], [f64; 3]) -> [f64; 3]) -> Mesh {
    let mut out = Mesh {
        positions: mesh.positions.clone(),
        faces: Vec::with_capacity(mesh.faces.len() + 2 * mesh.faces.len() / every.max(1)),
    };
    for (f, &[a, b, c]) in mesh.faces.iter().enumerate() {
        if f % every.max(1) != 0 {
            out.faces.push([a, b, c]);
            continue;
        }
        let p = at(
            mesh.positions[a as usize],
            mesh.positions[b as usize],
            mesh.positions[c as usize],
        );
        out.positions.push(p);
        let s = (out.positions.len() - 1) as u32;
        out.faces.push([a, b, s]);
        out.faces.push([b, c, s]);
        out.faces.push([c, a, s]);
    }
    out
}

/// `mesh` with every `every`-th face split in three at a point that lies at
/// `eps` (relative to the edge) off the midpoint of its first edge: one sliver
/// (angles about `2 eps` radians) and two half triangles per split face.
pub fn with_slivers(mesh: &Mesh, every: usize, eps: f64) -> Mesh {
    split_every(mesh, every, |pa, pb, pc| {
        let m: [f64; 3] = std::array::from_fn(|k| 0.5 * (pa[k] + pb[k]));
        std::array::from_fn(|k| m[k] + eps * (pc[k] - m[k]))
    })
}

/// `mesh` with every `every`-th face `(a, b, c)` split in three at a point
/// `p = a + eps (m - a)`, `m` the midpoint of `bc`: `p` almost on top of `a`,
/// so two needles (angles about `eps` radians, at `b` and at `c`) and one
/// nearly whole triangle per split face.
pub fn with_needles(mesh: &Mesh, every: usize, eps: f64) -> Mesh {
    split_every(mesh, every, |pa, pb, pc| {
        std::array::from_fn(|k| pa[k] + eps * (0.5 * (pb[k] + pc[k]) - pa[k]))
    })
}

/// `mesh` with every position scaled by `s` and then moved by `t`.
pub fn transformed(mesh: &Mesh, s: f64, t: [f64; 3]) -> Mesh {
    Mesh {
        positions: mesh
            .positions
            .iter()
            .map(|p| std::array::from_fn(|k| s * p[k] + t[k]))
            .collect(),
        faces: mesh.faces.clone(),
    }
}

/// `n` icosahedra (12 vertices, 20 faces each) in a row.
pub fn many_components(n: usize) -> Mesh {
    let ico = icosphere(0);
    let mut out = Mesh::default();
    for k in 0..n {
        out.append(&ico.clone().translated([3.0 * k as f64, 0.0, 0.0]));
    }
    out
}

/// One stress mesh: its file name, what it stresses, and whether the CI
/// subset runs it.
#[derive(Clone, Debug)]
pub struct StressCase {
    /// File name (`.obj`).
    pub name: String,
    /// Which family.
    pub family: &'static str,
    /// In the small subset that CI runs.
    pub ci: bool,
    /// The mesh.
    pub mesh: Mesh,
}

/// Every stress mesh (see the module docs). `bunny` is the base of the
/// punched family when given (the shared `paper/bunny_closed.obj`); the
/// generated icosphere and plate are punched too.
pub fn stress_cases(bunny: Option<&Mesh>) -> Vec<StressCase> {
    let mut out = Vec::new();
    let mut add = |name: String, family: &'static str, ci: bool, mesh: Mesh| {
        out.push(StressCase { name, family, ci, mesh });
    };
    let sphere = icosphere(4);
    for (holes, seed) in [(1, 1), (10, 2), (40, 3), (200, 4)] {
        add(
            format!("punched_sphere_h{holes}_s{seed}.obj"),
            "punched holes",
            holes <= 40,
            punched(&sphere, holes, seed, 3),
        );
    }
    if let Some(b) = bunny {
        for (holes, seed) in [(40, 1), (40, 2), (40, 3), (100, 4), (200, 5)] {
            add(
                format!("punched_bunny_h{holes}_s{seed}.obj"),
                "punched holes",
                false,
                punched(b, holes, seed, 6),
            );
        }
    }
    for g in [20, 50, 80] {
        let plate = plate_with_holes(g, 2);
        add(format!("genus{g}_closed.obj"), "high genus", g == 20, plate.clone());
        add(
            format!("genus{g}_punched.obj"),
            "high genus with boundary",
            g == 20,
            punched(&plate, 10, u64::from(g), 1),
        );
    }
    add(
        "ribbon_1000.obj".into(),
        "thin ribbon 1:1000",
        true,
        ribbon(1000.0, 1.0, 2000, 2),
    );
    add(
        "cylinder_1000.obj".into(),
        "long cylinder 1:1000",
        false,
        cylinder(1000.0, 8, 2000),
    );
    add(
        "slivers.obj".into(),
        "slivers (min angle < 0.01 deg)",
        true,
        with_slivers(&icosphere(3), 7, 1e-5),
    );
    add(
        "needles.obj".into(),
        "needles (edges 1e-7 of their neighbours)",
        true,
        with_needles(&icosphere(2), 5, 1e-7),
    );
    // Jittered, so that no two vertices tie exactly: a perfectly symmetric
    // torus lets round-off pick among tied cone candidates, which a change of
    // scale changes.
    let mut t = torus(48, 24, 1.0, 0.35);
    crate::jitter(&mut t.positions, 0.002);
    add(
        "reference_torus.obj".into(),
        "scale 1 (reference for the next three)",
        true,
        t.clone(),
    );
    add(
        "offset_1e6.obj".into(),
        "offset 1e6",
        true,
        transformed(&t, 1.0, [1e6, -1e6, 1e6]),
    );
    add(
        "scale_1e-6.obj".into(),
        "scale 1e-6",
        true,
        transformed(&t, 1e-6, [0.0; 3]),
    );
    add(
        "scale_1e6.obj".into(),
        "scale 1e6",
        true,
        transformed(&t, 1e6, [0.0; 3]),
    );
    add(
        "components_1000.obj".into(),
        "1000 components",
        false,
        many_components(1000),
    );
    add("one_triangle.obj".into(), "one triangle", true, single_triangle());
    let mut flipped = icosphere(3);
    flipped.faces[0].swap(1, 2);
    add("one_flipped_face.obj".into(), "closed, one flipped face", true, flipped);
    let mut dup = icosphere(3);
    let extra: Vec<[u32; 3]> = dup.faces.iter().step_by(50).copied().collect();
    dup.faces.extend(extra);
    add("duplicated_faces.obj".into(), "duplicated faces", true, dup);
    add("moebius.obj".into(), "non-orientable strip", true, moebius(40));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topology::{boundary_loop_count, component_count, euler_characteristic};

    #[test]
    fn plate_has_the_genus_it_promises() {
        for g in [0, 1, 3] {
            let m = plate_with_holes(g, 2);
            assert_eq!(euler_characteristic(&m), 2 - 2 * i64::from(g), "g = {g}");
            assert_eq!((component_count(&m), boundary_loop_count(&m)), (1, 0));
        }
    }

    #[test]
    fn punching_is_deterministic_and_makes_holes() {
        let s = icosphere(3);
        let a = punched(&s, 10, 7, 3);
        assert_eq!(a, punched(&s, 10, 7, 3));
        assert!(a.faces.len() < s.faces.len());
        assert!(boundary_loop_count(&a) >= 1);
        assert_ne!(a, punched(&s, 10, 8, 3));
    }

    #[test]
    fn slivers_have_tiny_angles() {
        let m = with_slivers(&icosphere(1), 1, 1e-5);
        assert_eq!(m.faces.len(), 3 * 80);
        assert_eq!(euler_characteristic(&m), 2);
        let min_deg = m
            .faces
            .iter()
            .map(|t| {
                let p = t.map(|v| m.positions[v as usize]);
                let ang = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| {
                    let u: [f64; 3] = std::array::from_fn(|k| b[k] - a[k]);
                    let v: [f64; 3] = std::array::from_fn(|k| c[k] - a[k]);
                    let d: f64 = (0..3).map(|k| u[k] * v[k]).sum();
                    let n = |x: [f64; 3]| x.iter().map(|y| y * y).sum::<f64>().sqrt();
                    (d / (n(u) * n(v))).clamp(-1.0, 1.0).acos()
                };
                ang(p[0], p[1], p[2])
                    .min(ang(p[1], p[2], p[0]))
                    .min(ang(p[2], p[0], p[1]))
            })
            .fold(f64::INFINITY, f64::min)
            .to_degrees();
        assert!(min_deg < 0.01, "{min_deg}");
    }

    #[test]
    fn cylinder_and_ribbon_are_open_and_connected() {
        let c = cylinder(100.0, 8, 200);
        assert_eq!((euler_characteristic(&c), boundary_loop_count(&c)), (0, 2));
        let r = ribbon(1000.0, 1.0, 100, 2);
        assert_eq!((euler_characteristic(&r), boundary_loop_count(&r)), (1, 1));
        assert_eq!(component_count(&many_components(5)), 5);
    }
}
