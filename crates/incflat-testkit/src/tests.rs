use std::collections::{BTreeMap, BTreeSet};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

use crate::*;

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Angle at `p` between `q - p` and `r - p` (acos of the normalized dot product).
fn corner_angle(p: [f64; 3], q: [f64; 3], r: [f64; 3]) -> f64 {
    let (u, v) = (sub(q, p), sub(r, p));
    (dot(u, v) / (norm(u) * norm(v))).clamp(-1.0, 1.0).acos()
}

fn angle_defects(m: &Mesh) -> Vec<f64> {
    let mut sum = vec![0.0; m.positions.len()];
    for f in &m.faces {
        for i in 0..3 {
            let (a, b, c) = (f[i], f[(i + 1) % 3], f[(i + 2) % 3]);
            let p = |v: u32| m.positions[v as usize];
            sum[a as usize] += corner_angle(p(a), p(b), p(c));
        }
    }
    sum.into_iter().map(|s| TAU - s).collect()
}

fn undirected_edges(m: &Mesh) -> BTreeSet<(u32, u32)> {
    let mut e = BTreeSet::new();
    for f in &m.faces {
        for i in 0..3 {
            let (a, b) = (f[i], f[(i + 1) % 3]);
            e.insert((a.min(b), a.max(b)));
        }
    }
    e
}

/// V, F and V - E + F (edges counted with a BTreeSet).
fn counts(m: &Mesh) -> (usize, usize, i64) {
    let e = undirected_edges(m).len();
    (
        m.positions.len(),
        m.faces.len(),
        m.positions.len() as i64 - e as i64 + m.faces.len() as i64,
    )
}

/// Structural checks every clean generator must pass: proper faces, all vertices
/// used, edges with <= 2 faces, each directed edge once (consistent orientation),
/// welded positions, finite coordinates, non-degenerate faces.
fn assert_clean(name: &str, m: &Mesh) {
    let mut used = vec![false; m.positions.len()];
    let mut directed = BTreeSet::new();
    let mut per_edge: BTreeMap<(u32, u32), usize> = BTreeMap::new();
    for f in &m.faces {
        assert!(
            f[0] != f[1] && f[1] != f[2] && f[2] != f[0],
            "{name}: repeated vertex in {f:?}"
        );
        for i in 0..3 {
            let (a, b) = (f[i], f[(i + 1) % 3]);
            used[a as usize] = true;
            assert!(directed.insert((a, b)), "{name}: directed edge {a}->{b} twice");
            *per_edge.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
        let p = |i: usize| m.positions[f[i] as usize];
        assert!(
            norm(cross(sub(p(1), p(0)), sub(p(2), p(0)))) > 1e-6,
            "{name}: degenerate face {f:?}"
        );
    }
    assert!(used.iter().all(|&u| u), "{name}: unreferenced vertex");
    assert!(per_edge.values().all(|&k| k <= 2), "{name}: non-manifold edge");
    let keys: BTreeSet<[u64; 3]> = m.positions.iter().map(|p| p.map(f64::to_bits)).collect();
    assert_eq!(keys.len(), m.positions.len(), "{name}: duplicate positions");
    assert!(
        m.positions.iter().flatten().all(|x| x.is_finite()),
        "{name}: non-finite coordinate"
    );
    // Vertex-manifold: the faces around each vertex form one fan (link is connected).
    let mut link: Vec<Vec<(u32, u32)>> = vec![Vec::new(); m.positions.len()];
    for f in &m.faces {
        for i in 0..3 {
            link[f[i] as usize].push((f[(i + 1) % 3], f[(i + 2) % 3]));
        }
    }
    for (v, l) in link.iter().enumerate() {
        let mut reached: BTreeSet<u32> = BTreeSet::from([l[0].0, l[0].1]);
        loop {
            let before = reached.len();
            for &(a, b) in l {
                if reached.contains(&a) || reached.contains(&b) {
                    reached.insert(a);
                    reached.insert(b);
                }
            }
            if reached.len() == before {
                break;
            }
        }
        let all: BTreeSet<u32> = l.iter().flat_map(|&(a, b)| [a, b]).collect();
        assert_eq!(reached, all, "{name}: vertex {v} is non-manifold");
    }
}

/// For closed meshes star-shaped around `center`: every face normal points away from it.
fn assert_outward(name: &str, m: &Mesh, center: [f64; 3]) {
    for f in &m.faces {
        let p = |i: usize| m.positions[f[i] as usize];
        let n = cross(sub(p(1), p(0)), sub(p(2), p(0)));
        let c = [0, 1, 2].map(|k| (p(0)[k] + p(1)[k] + p(2)[k]) / 3.0);
        assert!(dot(n, sub(c, center)) > 0.0, "{name}: face {f:?} points inward");
    }
}

/// Signed area normal sum for flat meshes must point to +z for every face.
fn assert_up(name: &str, m: &Mesh) {
    for f in &m.faces {
        let p = |i: usize| m.positions[f[i] as usize];
        assert!(
            cross(sub(p(1), p(0)), sub(p(2), p(0)))[2] > 0.0,
            "{name}: face {f:?} not CCW from +z"
        );
    }
}

/// Tries to orient all faces consistently by propagation. `None` if impossible
/// (non-orientable); otherwise the per-face flips needed (true = reverse).
fn orient(m: &Mesh) -> Option<Vec<bool>> {
    let mut by_edge: BTreeMap<(u32, u32), Vec<(usize, bool)>> = BTreeMap::new();
    for (fi, f) in m.faces.iter().enumerate() {
        for i in 0..3 {
            let (a, b) = (f[i], f[(i + 1) % 3]);
            by_edge.entry((a.min(b), a.max(b))).or_default().push((fi, a < b));
        }
    }
    let mut flip: Vec<Option<bool>> = vec![None; m.faces.len()];
    for start in 0..m.faces.len() {
        if flip[start].is_some() {
            continue;
        }
        flip[start] = Some(false);
        let mut stack = vec![start];
        while let Some(fi) = stack.pop() {
            let f = m.faces[fi];
            for i in 0..3 {
                let (a, b) = (f[i], f[(i + 1) % 3]);
                let uses = &by_edge[&(a.min(b), a.max(b))];
                let fwd = a < b;
                for &(g, gfwd) in uses {
                    if g == fi {
                        continue;
                    }
                    // Consistent: (fwd xor flip_f) != (gfwd xor flip_g).
                    let want = (fwd ^ flip[fi].expect("set")) ^ gfwd ^ true;
                    match flip[g] {
                        None => {
                            flip[g] = Some(want);
                            stack.push(g);
                        }
                        Some(x) if x != want => return None,
                        Some(_) => {}
                    }
                }
            }
        }
    }
    Some(flip.into_iter().map(|x| x.expect("all set")).collect())
}

#[test]
fn icosphere_counts_and_shape() {
    for (s, v, f) in [(0, 12, 20), (1, 42, 80), (2, 162, 320), (3, 642, 1280)] {
        let m = icosphere(s);
        assert_eq!(counts(&m), (v, f, 2), "icosphere({s})");
        assert_clean("icosphere", &m);
        assert_outward("icosphere", &m, [0.0; 3]);
        assert!(m.positions.iter().all(|&p| (norm(p) - 1.0).abs() < 1e-15));
        assert_eq!((boundary_loop_count(&m), component_count(&m)), (0, 1));
    }
}

#[test]
fn torus_counts() {
    for (n, k) in [(24, 12), (3, 3), (10, 7)] {
        let m = torus(n, k, 1.0, 0.35);
        let nm = (n * k) as usize;
        assert_eq!(counts(&m), (nm, 2 * nm, 0));
        assert_clean("torus", &m);
        assert_eq!((boundary_loop_count(&m), component_count(&m)), (0, 1));
        // Outward: normal points away from the tube's centre circle.
        for f in &m.faces {
            let p = |i: usize| m.positions[f[i] as usize];
            let nrm = cross(sub(p(1), p(0)), sub(p(2), p(0)));
            let c = [0, 1, 2].map(|j| (p(0)[j] + p(1)[j] + p(2)[j]) / 3.0);
            // Mean of the vertices' points on the tube's centre circle.
            let mut axis = [0.0; 3];
            for i in 0..3 {
                let u = p(i)[1].atan2(p(i)[0]);
                axis[0] += u.cos() / 3.0;
                axis[1] += u.sin() / 3.0;
            }
            assert!(dot(nrm, sub(c, axis)) > 0.0, "torus face {f:?} inward");
        }
    }
}

#[test]
fn double_torus_counts_and_curvature() {
    let m = double_torus(2);
    assert_eq!(counts(&m), (198, 400, -2));
    assert_clean("double_torus", &m);
    assert_eq!((boundary_loop_count(&m), component_count(&m)), (0, 1));
    for k in [1, 3] {
        let m = double_torus(k);
        assert_eq!(counts(&m).2, -2);
        assert_clean("double_torus", &m);
    }
    // Polycube: defect +pi/2 at the 8 convex box corners, -pi/2 at the 16 concave hole
    // corners (4 per hole, top and bottom), 0 elsewhere; total 2 pi chi = -4 pi.
    let d = angle_defects(&m);
    let plus = d.iter().filter(|&&x| (x - FRAC_PI_2).abs() < 1e-12).count();
    let minus = d.iter().filter(|&&x| (x + FRAC_PI_2).abs() < 1e-12).count();
    let zero = d.iter().filter(|&&x| x.abs() < 1e-12).count();
    assert_eq!((plus, minus, zero), (8, 16, m.positions.len() - 24));
    assert!((d.iter().sum::<f64>() + 4.0 * PI).abs() < 1e-10);
    // Triangles are right isosceles with legs 1/2.
    for f in &m.faces {
        let p = |i: usize| m.positions[f[i] as usize];
        assert!((norm(cross(sub(p(1), p(0)), sub(p(2), p(0)))) - 0.25).abs() < 1e-15);
    }
}

/// Signed volume enclosed by a closed mesh (positive when it is oriented outward).
fn signed_volume(m: &Mesh) -> f64 {
    m.faces
        .iter()
        .map(|f| {
            let p = |i: usize| m.positions[f[i] as usize];
            dot(p(0), cross(p(1), p(2))) / 6.0
        })
        .sum()
}

#[test]
fn loop_subdivision_keeps_topology_and_smooths() {
    for m in [tetrahedron(), icosphere(0), torus(6, 5, 1.0, 0.3), double_torus(1)] {
        let (v, f, chi) = counts(&m);
        let e = undirected_edges(&m).len();
        let s = loop_subdivide(&m);
        assert_eq!(counts(&s), (v + e, 4 * f, chi));
        assert_clean("loop_subdivide", &s);
        assert!(orient(&s).expect("orientable").iter().all(|&f| !f));
        assert!(signed_volume(&s) > 0.0 && signed_volume(&s) < signed_volume(&m));
    }
    // The icosahedron's vertices (valence 5) move towards the centre by the
    // even rule; the edge points are 3/8 (a + b) + 1/8 (c + d).
    let m = icosphere(0);
    let s = loop_subdivide(&m);
    let beta = 3.0 / 40.0;
    let nb: Vec<u32> = undirected_edges(&m)
        .iter()
        .filter_map(|&(a, b)| (a == 0).then_some(b).or((b == 0).then_some(a)))
        .collect();
    assert_eq!(nb.len(), 5);
    for k in 0..3 {
        let sum: f64 = nb.iter().map(|&w| m.positions[w as usize][k]).sum();
        let want = (1.0 - 5.0 * beta) * m.positions[0][k] + beta * sum;
        assert!((s.positions[0][k] - want).abs() < 1e-15);
    }
    // Smoothing spreads the cube's corner defects (pi/2 each) over many
    // vertices, their sum stays 4 pi (Gauss-Bonnet).
    let c = loop_subdivide(&loop_subdivide(&subdivided_cube(2)));
    let d = angle_defects(&c);
    assert!((d.iter().sum::<f64>() - 4.0 * PI).abs() < 1e-10);
    assert!(
        d.iter().all(|&x| x < 0.5),
        "max defect {}",
        d.iter().fold(0.0, |a: f64, &b| a.max(b))
    );
    assert!(d.iter().filter(|&&x| x.abs() > 1e-3).count() > 8);
}

#[test]
fn genus2_blob_is_smooth_curved_and_well_shaped() {
    let m = genus2_blob();
    assert_eq!(counts(&m), (3198, 6400, -2));
    assert_clean("genus2_blob", &m);
    assert_eq!((boundary_loop_count(&m), component_count(&m)), (0, 1));
    assert!(orient(&m).expect("orientable").iter().all(|&f| !f));
    assert!(signed_volume(&m) > 0.0, "outward");
    // Coordinates on the 1e-6 grid.
    assert!(m
        .positions
        .iter()
        .flatten()
        .all(|&x| (x * 1e6 - (x * 1e6).round()).abs() < 1e-6));
    // Curved everywhere, no corner: every vertex has a nonzero defect below 0.4.
    let d = angle_defects(&m);
    assert!(d.iter().all(|&x| x.abs() > 1e-6 && x.abs() < 0.4), "defects");
    assert!((d.iter().sum::<f64>() + 4.0 * PI).abs() < 1e-9);
    // No slivers: every angle above 17 degrees, none above 140.
    for f in &m.faces {
        let p = |i: usize| m.positions[f[i] as usize];
        for i in 0..3 {
            let a = corner_angle(p(i), p((i + 1) % 3), p((i + 2) % 3)).to_degrees();
            assert!((17.0..140.0).contains(&a), "face {f:?}: angle {a}");
        }
    }
    // Not mirror-symmetric in x or y: mirrored about its bounding box's
    // mid-plane, some vertex lands far from every vertex.
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in &m.positions {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    for k in 0..2 {
        let mirror_gap = m
            .positions
            .iter()
            .map(|p| {
                let mut q = *p;
                q[k] = lo[k] + hi[k] - q[k];
                m.positions
                    .iter()
                    .map(|w| dist2(q, *w))
                    .fold(f64::INFINITY, f64::min)
                    .sqrt()
            })
            .fold(0.0, f64::max);
        assert!(mirror_gap > 0.05 * (hi[k] - lo[k]), "axis {k}: mirror gap {mirror_gap}");
    }
    assert_eq!(genus2_blob(), m, "deterministic");
}

#[test]
fn disk_and_annulus_counts() {
    for (r, s) in [(1, 3), (6, 24), (3, 8)] {
        let m = disk(r, s);
        assert_eq!(counts(&m), ((1 + r * s) as usize, (s * (2 * r - 1)) as usize, 1));
        assert_clean("disk", &m);
        assert_up("disk", &m);
        assert_eq!((boundary_loop_count(&m), component_count(&m)), (1, 1));
    }
    for (r, s) in [(1, 3), (4, 32), (2, 10)] {
        let m = annulus(r, s, 0.5, 1.0);
        assert_eq!(counts(&m), (((r + 1) * s) as usize, (2 * r * s) as usize, 0));
        assert_clean("annulus", &m);
        assert_up("annulus", &m);
        assert_eq!((boundary_loop_count(&m), component_count(&m)), (2, 1));
    }
}

#[test]
fn subdivided_cube_counts_and_corner_defects() {
    for n in 1..=5u32 {
        let m = subdivided_cube(n);
        let n2 = (n * n) as usize;
        assert_eq!(counts(&m), (6 * n2 + 2, 12 * n2, 2), "subdivided_cube({n})");
        assert_clean("cube", &m);
        assert_outward("cube", &m, [0.5; 3]);
        let d = angle_defects(&m);
        let mut corners = 0;
        for (v, &x) in d.iter().enumerate() {
            let p = m.positions[v];
            let is_corner = p.iter().all(|&c| c == 0.0 || c == 1.0);
            if is_corner {
                corners += 1;
                assert!((x - FRAC_PI_2).abs() < 1e-12, "corner {v} defect {x}");
            } else {
                assert!(x.abs() < 1e-12, "vertex {v} {p:?} defect {x}");
            }
        }
        assert_eq!(corners, 8);
    }
}

#[test]
fn small_meshes() {
    let t = tetrahedron();
    assert_eq!(counts(&t), (4, 4, 2));
    assert_clean("tetrahedron", &t);
    assert_outward("tetrahedron", &t, [0.0; 3]);
    let edges: Vec<f64> = undirected_edges(&t)
        .iter()
        .map(|&(a, b)| norm(sub(t.positions[a as usize], t.positions[b as usize])))
        .collect();
    assert!(edges.iter().all(|&l| (l - edges[0]).abs() < 1e-15), "regular");
    let s = single_triangle();
    assert_eq!(counts(&s), (3, 1, 1));
    assert_clean("single_triangle", &s);
    assert_up("single_triangle", &s);
    let two = two_spheres();
    assert_eq!(counts(&two), (84, 160, 4));
    assert_clean("two_spheres", &two);
    assert_eq!((boundary_loop_count(&two), component_count(&two)), (0, 2));
}

#[test]
fn quad_grid_polygons() {
    let q = quad_grid(4);
    assert_eq!(q.positions.len(), 25);
    assert_eq!(q.polygons.len(), 16);
    assert!(q.polygons.iter().all(|p| p.len() == 4));
    assert_eq!(euler_characteristic(&q), 1);
    assert_eq!(edge_set(&q).len(), 40);
    let t = q.triangulate_fan();
    assert_eq!(counts(&t), (25, 32, 1));
    assert_clean("quad_grid", &t);
    assert_up("quad_grid", &t);
}

#[test]
fn moebius_is_not_orientable() {
    for n in [5, 12, 20] {
        let m = moebius(n);
        assert_eq!(counts(&m), (2 * n as usize, 2 * n as usize, 0));
        assert!(orient(&m).is_none(), "moebius({n}) must be non-orientable");
        assert_eq!((boundary_loop_count(&m), component_count(&m)), (1, 1));
        // Otherwise a fine surface: edges with <= 2 faces, all faces proper.
        let per_edge = m
            .faces
            .iter()
            .flat_map(|f| (0..3).map(move |i| (f[i].min(f[(i + 1) % 3]), f[i].max(f[(i + 1) % 3]))));
        let mut k: BTreeMap<(u32, u32), usize> = BTreeMap::new();
        per_edge.for_each(|e| *k.entry(e).or_insert(0) += 1);
        assert!(k.values().all(|&c| c <= 2));
    }
    // The clean generators are orientable and already oriented.
    for m in [
        icosphere(1),
        torus(6, 5, 1.0, 0.3),
        double_torus(1),
        subdivided_cube(2),
        annulus(2, 6, 0.5, 1.0),
    ] {
        assert!(orient(&m).expect("orientable").iter().all(|&f| !f));
    }
}

#[test]
fn dirty_variants_have_their_defect() {
    let m = nonmanifold_fan();
    assert_eq!(counts(&m), (5, 3, 1));
    let shared = m.faces.iter().filter(|f| f.contains(&0) && f.contains(&1)).count();
    assert_eq!(shared, 3);

    let z = with_zero_area_face();
    assert_eq!(counts(&z), (4, 3, 1));
    let f = z.faces[2];
    let p = |i: usize| z.positions[f[i] as usize];
    assert!(f[0] != f[1] && f[1] != f[2] && f[0] != f[2]);
    assert_eq!(norm(cross(sub(p(1), p(0)), sub(p(2), p(0)))), 0.0);
    assert!(orient(&z).expect("orientable").iter().all(|&f| !f));

    let n = with_nan_vertex();
    assert_eq!(n.positions.iter().flatten().filter(|x| x.is_nan()).count(), 1);

    let d = with_duplicate_positions();
    let distinct: BTreeSet<[u64; 3]> = d.positions.iter().map(|p| p.map(f64::to_bits)).collect();
    assert_eq!((d.positions.len(), distinct.len()), (6, 4));
    assert_eq!(component_count(&d), 2);

    let u = with_unreferenced_vertex();
    let used: BTreeSet<u32> = u.faces.iter().flatten().copied().collect();
    assert_eq!((u.positions.len(), used.len()), (5, 4));

    let fl = with_flipped_faces();
    let flips = orient(&fl).expect("orientable");
    let flipped: Vec<usize> = (0..flips.len()).filter(|&i| flips[i] != flips[0]).collect();
    assert!(flipped.len() == 3 || flipped.len() == fl.faces.len() - 3);
    let mut fixed = fl.clone();
    for &i in &dirty::FLIPPED_FACES {
        fixed.faces[i].swap(1, 2);
    }
    assert_eq!(fixed, icosphere(1));

    let df = with_duplicate_face();
    assert_eq!(df.faces[0], df.faces[4]);
    let r = with_repeated_vertex_face();
    assert_eq!(r.faces[4], [0, 0, 1]);

    let b = bowtie();
    assert_eq!(b.faces.iter().filter(|f| f.contains(&0)).count(), 2);
    assert!(b.faces[0].iter().filter(|v| b.faces[1].contains(v)).eq([&0]));
    assert_up("bowtie", &b);
}

#[test]
fn writers() {
    let mut m = tetrahedron();
    m.positions[1][2] = f64::NAN;
    m.positions[2][0] = 1e-300;
    let obj = to_obj(&m, "hello\nworld");
    let lines: Vec<&str> = obj.lines().collect();
    assert_eq!(&lines[..2], ["# hello", "# world"]);
    assert!(lines[3].ends_with(" nan"), "{}", lines[3]);
    assert_eq!(lines[6], "f 1 2 3");
    // Round trip of every coordinate.
    let parsed: Vec<f64> = lines
        .iter()
        .filter(|l| l.starts_with("v "))
        .flat_map(|l| l[2..].split(' ').map(|x| x.parse::<f64>().expect("f64")))
        .collect();
    let orig: Vec<f64> = m.positions.iter().flatten().copied().collect();
    assert_eq!(parsed.len(), orig.len());
    assert!(parsed
        .iter()
        .zip(&orig)
        .all(|(a, b)| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())));
    let q = to_obj(&quad_grid(1), "");
    assert_eq!(q, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4 3\n");
    let off = to_off(&single_triangle());
    assert_eq!(off, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    let ply = to_ply_ascii(&single_triangle(), "x");
    assert_eq!(
        ply,
        "ply\nformat ascii 1.0\ncomment x\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\n\
         element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"
    );
}

#[test]
fn fixture_metadata_is_consistent() {
    let entries = all_fixtures();
    let names: BTreeSet<&str> = entries.iter().map(|e| e.name).collect();
    let files: BTreeSet<&str> = entries.iter().map(|e| e.file).collect();
    assert_eq!((names.len(), files.len()), (entries.len(), entries.len()));
    for e in &entries {
        assert_eq!(e.chi, euler_characteristic(&e.mesh), "{}", e.file);
        assert_eq!(e.components, component_count(&e.mesh), "{}", e.file);
        if e.manifold {
            assert_eq!(e.boundary_loops, Some(boundary_loop_count(&e.mesh)), "{}", e.file);
        }
        if e.clean {
            let t = e.mesh.triangulate_fan();
            assert_clean(e.name, &t);
            let (g, b, c) = (
                e.genus.expect("g") as i64,
                e.boundary_loops.expect("b") as i64,
                e.components as i64,
            );
            assert_eq!(e.chi, 2 * c - 2 * g - b, "{}", e.file);
            assert!(!e.file.contains('/'));
        } else {
            assert!(e.file.starts_with("dirty/"));
        }
    }
    let clean = clean_fixtures();
    assert_eq!(clean.len(), 13);
    let cube = clean.iter().find(|f| f.name == "cube").expect("cube");
    assert_eq!((cube.vertices, cube.faces, cube.chi), (98, 192, 2));
    let blob = clean.iter().find(|f| f.name == "genus2_blob").expect("genus2_blob");
    assert_eq!((blob.vertices, blob.faces, blob.chi, blob.genus), (3198, 6400, -2, 2));
    // genus2_blob.obj is about 200 KB of it.
    let total: usize = fixture_files().iter().map(|(_, c)| c.len()).sum();
    assert!(total < 400_000, "fixtures total {total} bytes");
    // Deterministic.
    assert_eq!(fixture_files(), fixture_files());
}

fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum()
}
