//! Clean procedural meshes (and the two topologically invalid ones, Moebius strip
//! and non-manifold fan, which are "clean" in the sense of being well shaped).

use std::collections::BTreeMap;
use std::f64::consts::TAU;

use crate::{Mesh, PolyMesh};

fn normalize(p: [f64; 3]) -> [f64; 3] {
    let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    [p[0] / l, p[1] / l, p[2] / l]
}

/// Unit icosphere: the icosahedron, each subdivision splitting every triangle into 4
/// and projecting the new vertices onto the sphere.
///
/// `V = 10 * 4^s + 2`, `F = 20 * 4^s`: 0 → 12 / 20, 1 → 42 / 80, 2 → 162 / 320.
pub fn icosphere(subdivisions: u32) -> Mesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let raw = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let mut positions: Vec<[f64; 3]> = raw.iter().map(|&p| normalize(p)).collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut mid: BTreeMap<(u32, u32), u32> = BTreeMap::new();
        let mut midpoint = |a: u32, b: u32, positions: &mut Vec<[f64; 3]>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let (pa, pb) = (positions[a as usize], positions[b as usize]);
                positions.push(normalize([
                    (pa[0] + pb[0]) / 2.0,
                    (pa[1] + pb[1]) / 2.0,
                    (pa[2] + pb[2]) / 2.0,
                ]));
                (positions.len() - 1) as u32
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for &[a, b, c] in &faces {
            let ab = midpoint(a, b, &mut positions);
            let bc = midpoint(b, c, &mut positions);
            let ca = midpoint(c, a, &mut positions);
            next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    Mesh { positions, faces }
}

/// Torus of revolution around `z`: `n` vertices around the big circle (radius `big_r`),
/// `m` around the tube (radius `small_r`). `V = n m`, `F = 2 n m`, genus 1.
pub fn torus(n: u32, m: u32, big_r: f64, small_r: f64) -> Mesh {
    assert!(n >= 3 && m >= 3, "torus needs n, m >= 3");
    let mut positions = Vec::with_capacity((n * m) as usize);
    for i in 0..n {
        let u = TAU * f64::from(i) / f64::from(n);
        for j in 0..m {
            let v = TAU * f64::from(j) / f64::from(m);
            let rho = big_r + small_r * v.cos();
            positions.push([rho * u.cos(), rho * u.sin(), small_r * v.sin()]);
        }
    }
    let id = |i: u32, j: u32| (i % n) * m + (j % m);
    let mut faces = Vec::with_capacity((2 * n * m) as usize);
    for i in 0..n {
        for j in 0..m {
            // d/du x d/dv points outward, so (u, v)-counter-clockwise quads are CCW from outside.
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            faces.push([a, b, c]);
            faces.push([a, c, d]);
        }
    }
    Mesh { positions, faces }
}

/// Welds vertices on an integer lattice (positions = lattice / scale) and emits
/// subdivided planar rectangles.
struct Lattice {
    scale: f64,
    map: BTreeMap<[i64; 3], u32>,
    mesh: Mesh,
}

impl Lattice {
    fn new(scale: u32) -> Self {
        Lattice {
            scale: f64::from(scale),
            map: BTreeMap::new(),
            mesh: Mesh::default(),
        }
    }

    fn vertex(&mut self, p: [i64; 3]) -> u32 {
        let positions = &mut self.mesh.positions;
        let scale = self.scale;
        *self.map.entry(p).or_insert_with(|| {
            positions.push([p[0] as f64 / scale, p[1] as f64 / scale, p[2] as f64 / scale]);
            (positions.len() - 1) as u32
        })
    }

    /// Rectangle `origin + [0, nu] u + [0, nv] v` as an `nu x nv` grid of quads, two
    /// triangles each, counter-clockwise around `u x v`.
    fn patch(&mut self, origin: [i64; 3], u: [i64; 3], v: [i64; 3], nu: i64, nv: i64) {
        let at = |i: i64, j: i64| [0, 1, 2].map(|k| origin[k] + i * u[k] + j * v[k]);
        let mut ids = Vec::with_capacity(((nu + 1) * (nv + 1)) as usize);
        for j in 0..=nv {
            for i in 0..=nu {
                ids.push(self.vertex(at(i, j)));
            }
        }
        let id = |i: i64, j: i64| ids[(j * (nu + 1) + i) as usize];
        for j in 0..nv {
            for i in 0..nu {
                let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                self.mesh.faces.push([a, b, c]);
                self.mesh.faces.push([a, c, d]);
            }
        }
    }
}

const PX: [i64; 3] = [1, 0, 0];
const PY: [i64; 3] = [0, 1, 0];
const PZ: [i64; 3] = [0, 0, 1];

/// Surface of the unit cube `[0, 1]^3`, each side an `n x n` grid of quads split in two.
/// Sides are exactly planar, so the angle defect is `pi/2` at the 8 corners and 0
/// elsewhere. `V = 6 n^2 + 2`, `F = 12 n^2`, genus 0.
pub fn subdivided_cube(n: u32) -> Mesh {
    assert!(n >= 1, "subdivided_cube needs n >= 1");
    let k = i64::from(n);
    let mut l = Lattice::new(n);
    // (origin, u, v) with u x v the outward normal.
    l.patch([0, 0, 0], PY, PX, k, k); // z = 0, normal -z
    l.patch([0, 0, k], PX, PY, k, k); // z = 1, normal +z
    l.patch([0, 0, 0], PX, PZ, k, k); // y = 0, normal -y
    l.patch([0, k, 0], PZ, PX, k, k); // y = 1, normal +y
    l.patch([0, 0, 0], PZ, PY, k, k); // x = 0, normal -x
    l.patch([k, 0, 0], PY, PZ, k, k); // x = 1, normal +x
    l.mesh
}

/// Closed genus-2 surface: the boundary of a slab of thickness 1 over a 5 x 3 grid
/// of unit squares with the cells (1, 1) and (3, 1) removed (two square holes).
/// Every unit length is split into `k` segments, so all triangles are right
/// isosceles with legs `1/k`. `k = 2` gives 198 vertices and 400 faces.
pub fn double_torus(k: u32) -> Mesh {
    assert!(k >= 1, "double_torus needs k >= 1");
    const NX: i64 = 5;
    const NY: i64 = 3;
    let hole = |x: i64, y: i64| (x, y) == (1, 1) || (x, y) == (3, 1);
    let solid = |x: i64, y: i64| (0..NX).contains(&x) && (0..NY).contains(&y) && !hole(x, y);
    let s = i64::from(k);
    let mut l = Lattice::new(k);
    for y in 0..NY {
        for x in 0..NX {
            if !solid(x, y) {
                continue;
            }
            let (x0, y0) = (x * s, y * s);
            l.patch([x0, y0, s], PX, PY, s, s); // top, +z
            l.patch([x0, y0, 0], PY, PX, s, s); // bottom, -z
            if !solid(x + 1, y) {
                l.patch([x0 + s, y0, 0], PY, PZ, s, s); // +x wall
            }
            if !solid(x - 1, y) {
                l.patch([x0, y0, 0], PZ, PY, s, s); // -x wall
            }
            if !solid(x, y + 1) {
                l.patch([x0, y0 + s, 0], PZ, PX, s, s); // +y wall
            }
            if !solid(x, y - 1) {
                l.patch([x0, y0, 0], PX, PZ, s, s); // -y wall
            }
        }
    }
    l.mesh
}

/// Flat unit disk in the plane `z = 0` (CCW seen from `+z`): a center vertex and
/// `rings` concentric rings of `sectors` vertices at radii `1/rings, ..., 1`.
/// `V = 1 + rings * sectors`, `F = sectors * (2 rings - 1)`, one boundary loop.
pub fn disk(rings: u32, sectors: u32) -> Mesh {
    assert!(rings >= 1 && sectors >= 3, "disk needs rings >= 1, sectors >= 3");
    let mut positions = vec![[0.0, 0.0, 0.0]];
    for r in 1..=rings {
        let rho = f64::from(r) / f64::from(rings);
        for s in 0..sectors {
            let t = TAU * f64::from(s) / f64::from(sectors);
            positions.push([rho * t.cos(), rho * t.sin(), 0.0]);
        }
    }
    let id = |r: u32, s: u32| 1 + (r - 1) * sectors + s % sectors;
    let mut faces = Vec::new();
    for s in 0..sectors {
        faces.push([0, id(1, s), id(1, s + 1)]);
    }
    for r in 1..rings {
        for s in 0..sectors {
            let (a, b, c, d) = (id(r, s), id(r + 1, s), id(r + 1, s + 1), id(r, s + 1));
            faces.push([a, b, c]);
            faces.push([a, c, d]);
        }
    }
    Mesh { positions, faces }
}

/// Flat annulus `r_in <= |p| <= r_out` in the plane `z = 0` (CCW seen from `+z`):
/// `rings` layers of faces between `rings + 1` circles of `sectors` vertices.
/// `V = (rings + 1) sectors`, `F = 2 rings sectors`, two boundary loops.
pub fn annulus(rings: u32, sectors: u32, r_in: f64, r_out: f64) -> Mesh {
    assert!(rings >= 1 && sectors >= 3, "annulus needs rings >= 1, sectors >= 3");
    let mut positions = Vec::new();
    for r in 0..=rings {
        let rho = r_in + (r_out - r_in) * f64::from(r) / f64::from(rings);
        for s in 0..sectors {
            let t = TAU * f64::from(s) / f64::from(sectors);
            positions.push([rho * t.cos(), rho * t.sin(), 0.0]);
        }
    }
    let id = |r: u32, s: u32| r * sectors + s % sectors;
    let mut faces = Vec::new();
    for r in 0..rings {
        for s in 0..sectors {
            let (a, b, c, d) = (id(r, s), id(r + 1, s), id(r + 1, s + 1), id(r, s + 1));
            faces.push([a, b, c]);
            faces.push([a, c, d]);
        }
    }
    Mesh { positions, faces }
}

/// Regular tetrahedron inscribed in the unit sphere.
pub fn tetrahedron() -> Mesh {
    let c = 1.0 / 3f64.sqrt();
    Mesh {
        positions: vec![[c, c, c], [c, -c, -c], [-c, c, -c], [-c, -c, c]],
        faces: vec![[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]],
    }
}

/// One triangle `(0,0,0), (1,0,0), (0,1,0)`, CCW seen from `+z`.
pub fn single_triangle() -> Mesh {
    Mesh {
        positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        faces: vec![[0, 1, 2]],
    }
}

/// Moebius strip with `n` segments (two vertices across the width): `V = 2n`,
/// `F = 2n`, chi 0, one boundary loop. Non-orientable: with the natural orientation
/// the last segment (closing the half twist) traverses its edges inconsistently,
/// and no other choice of orientations is consistent either.
pub fn moebius(n: u32) -> Mesh {
    assert!(n >= 5, "moebius needs n >= 5");
    let half_width = 0.3;
    let mut positions = Vec::with_capacity(2 * n as usize);
    for i in 0..n {
        let t = TAU * f64::from(i) / f64::from(n);
        for s in [-half_width, half_width] {
            let rho = 1.0 + s * (t / 2.0).cos();
            positions.push([rho * t.cos(), rho * t.sin(), s * (t / 2.0).sin()]);
        }
    }
    let id = |i: u32, side: u32| 2 * i + side;
    let mut faces = Vec::with_capacity(2 * n as usize);
    for i in 0..n {
        // Crossing t = 2 pi the half twist swaps the two sides.
        let (b, c) = if i + 1 < n {
            (id(i + 1, 0), id(i + 1, 1))
        } else {
            (id(0, 1), id(0, 0))
        };
        let (a, d) = (id(i, 0), id(i, 1));
        faces.push([a, b, c]);
        faces.push([a, c, d]);
    }
    Mesh { positions, faces }
}

/// Three triangles sharing the edge `(0, 1)`: a non-manifold edge.
pub fn nonmanifold_fan() -> Mesh {
    Mesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.5, 1.0, 0.0],
            [0.5, -0.5, 0.8],
            [0.5, -0.5, -0.8],
        ],
        faces: vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
    }
}

/// Two disjoint unit icospheres (1 subdivision each), the second centred at `(3, 0, 0)`.
pub fn two_spheres() -> Mesh {
    let mut m = icosphere(1);
    m.append(&icosphere(1).translated([3.0, 0.0, 0.0]));
    m
}

/// Planar `n x n` grid of quads over the unit square, CCW seen from `+z`;
/// vertex `(i, j)` (x = i/n, y = j/n) has index `j (n + 1) + i`.
pub fn quad_grid(n: u32) -> PolyMesh {
    assert!(n >= 1, "quad_grid needs n >= 1");
    let mut positions = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            positions.push([f64::from(i) / f64::from(n), f64::from(j) / f64::from(n), 0.0]);
        }
    }
    let id = |i: u32, j: u32| j * (n + 1) + i;
    let mut polygons = Vec::new();
    for j in 0..n {
        for i in 0..n {
            polygons.push(vec![id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    PolyMesh { positions, polygons }
}

/// One round of Loop subdivision of a closed triangle mesh (every edge has two
/// faces; panics otherwise), with Warren's weights so that only `+ - * /` are
/// used and the result is bit-for-bit the same on every platform.
///
/// Every triangle splits into four (the corner triangles in the order of the
/// face's corners, then the middle one, as in [`icosphere`]); the old vertices
/// keep their indices and are moved to `(1 - n beta) p + beta * sum of the n
/// neighbours`, `beta = 3 / (8 n)` (`3/16` for `n = 3`); the new vertex of edge
/// `ab` with opposite vertices `c`, `d` is `3/8 (a + b) + 1/8 (c + d)`, indexed
/// after the old ones in the order of the sorted edges `(min, max)`.
/// `V' = V + E`, `F' = 4 F`, orientation and topology unchanged.
pub fn loop_subdivide(m: &Mesh) -> Mesh {
    // Edge (min, max) -> the two vertices opposite to it.
    let mut opposite: BTreeMap<(u32, u32), Vec<u32>> = BTreeMap::new();
    for f in &m.faces {
        for i in 0..3 {
            let (a, b, c) = (f[i], f[(i + 1) % 3], f[(i + 2) % 3]);
            opposite.entry((a.min(b), a.max(b))).or_default().push(c);
        }
    }
    let n_old = m.positions.len();
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); n_old];
    let mut edge_vertex: BTreeMap<(u32, u32), u32> = BTreeMap::new();
    let mut positions = Vec::with_capacity(n_old + opposite.len());
    positions.resize(n_old, [0.0; 3]);
    for (&(a, b), opp) in &opposite {
        assert!(
            opp.len() == 2,
            "loop_subdivide needs a closed manifold mesh: edge {a}-{b}"
        );
        neighbours[a as usize].push(b);
        neighbours[b as usize].push(a);
        let p = |v: u32| m.positions[v as usize];
        let (pa, pb, pc, pd) = (p(a), p(b), p(opp[0]), p(opp[1]));
        positions.push([0, 1, 2].map(|k| 0.375 * (pa[k] + pb[k]) + 0.125 * (pc[k] + pd[k])));
        edge_vertex.insert((a, b), (positions.len() - 1) as u32);
    }
    for (v, nb) in neighbours.iter().enumerate() {
        let n = nb.len() as f64;
        let beta = if nb.len() == 3 { 3.0 / 16.0 } else { 3.0 / (8.0 * n) };
        let mut sum = [0.0; 3];
        for &w in nb {
            for k in 0..3 {
                sum[k] += m.positions[w as usize][k];
            }
        }
        let p = m.positions[v];
        positions[v] = [0, 1, 2].map(|k| (1.0 - n * beta) * p[k] + beta * sum[k]);
    }
    let mid = |a: u32, b: u32| edge_vertex[&(a.min(b), a.max(b))];
    let mut faces = Vec::with_capacity(4 * m.faces.len());
    for &[a, b, c] in &m.faces {
        let (ab, bc, ca) = (mid(a, b), mid(b, c), mid(c, a));
        faces.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
    }
    Mesh { positions, faces }
}

/// `1 / (1 + r^2 / s^2)^2`: a smooth bump of height 1 at `r = 0` and width `s`
/// (rational, so platform independent).
fn bump(r2: f64, s: f64) -> f64 {
    let t = 1.0 + r2 / (s * s);
    1.0 / (t * t)
}

/// A smooth, curved, asymmetric closed genus-2 surface ("blob"): the polycube
/// [`double_torus`]`(1)` (48 vertices, 100 faces), three rounds of
/// [`loop_subdivide`], then a smooth deformation of space:
///
/// 1. centre the slab (`x` in `[-2.5, 2.5]`, `y` in `[-1.5, 1.5]`) and thicken it
///    (`z` in `[-0.65, 0.65]`);
/// 2. round the outline: `x *= 1 - 0.2 (y / 1.5)^2`, `y *= 1 - 0.2 (x / 2.5)^2`;
/// 3. the right lobe grows: `(x, y)` scaled about the right hole's centre `(1, 0)`
///    by `1 + 0.45 b(r, 1.1)`, with `b(r, s) = 1 / (1 + r^2 / s^2)^2` a bump of
///    height 1 and width `s`;
/// 4. the left lobe swells: `z *= 1 + 0.9 b(|(x, y) - (-1.3, 0.4)|, 0.9)`;
/// 5. bend and twist: `y += 0.08 x^2`, `z += 0.05 x^2 + 0.12 x y - 0.1 y^2`.
///
/// Every step has a positive Jacobian determinant over the slab's box (2: at
/// least 0.48; 3: the radial map `r (1 + a b(r))` is increasing for `a < 8`; 4 and
/// 5 move `z` only, by a positive factor or a shift), so the surface stays
/// embedded (checked: no two non-adjacent triangles intersect). Coordinates are then rounded
/// to multiples of `1e-6` (short OBJ lines). Only `+ - * /` and rounding are
/// used, so the output is the same on every platform.
///
/// `V = 3198`, `F = 6400`, chi = -2, no boundary; the angle defect is nonzero at
/// almost every vertex, the smallest triangle angle about 17.6 degrees.
pub fn genus2_blob() -> Mesh {
    let mut m = double_torus(1);
    for _ in 0..3 {
        m = loop_subdivide(&m);
    }
    for p in &mut m.positions {
        let (mut x, mut y, mut z) = (p[0] - 2.5, p[1] - 1.5, 1.3 * (p[2] - 0.5));
        (x, y) = (x * (1.0 - 0.2 * y * y / 2.25), y * (1.0 - 0.2 * x * x / 6.25));
        let g = 1.0 + 0.45 * bump((x - 1.0) * (x - 1.0) + y * y, 1.1);
        x = 1.0 + (x - 1.0) * g;
        y *= g;
        z *= 1.0 + 0.9 * bump((x + 1.3) * (x + 1.3) + (y - 0.4) * (y - 0.4), 0.9);
        y += 0.08 * x * x;
        z += 0.05 * x * x + 0.12 * x * y - 0.1 * y * y;
        *p = [x, y, z].map(|c| (c * 1e6).round() / 1e6);
    }
    m
}
