//! Quad extraction on known grids: the cube's golden GRID (8 cones of
//! valence 3, 6 k^2 quads), flat tori whose grid points sit exactly on
//! vertices and inside edges everywhere (every special case of QEx), and
//! maps that are not integer-grid maps.

#![allow(clippy::unwrap_used)] // a test: panics are failures

use std::path::PathBuf;

use incflat_artifact::grid::Grid;
use incflat_mesh::{ManifoldMesh, VertexData, VertexId};
use quad_extract::fixed::GridMap;
use quad_extract::{extract, ExtractError, QuadMesh};

fn golden(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures/artifacts")
        .join(name)
}

fn cube() -> (mesh_io::LoadedMesh, Grid) {
    let m = incflat_artifact::read_artifact::<incflat_artifact::mesh::Mesh>(&golden("v2/cube.mesh.art")).unwrap();
    let g = incflat_artifact::read_artifact::<Grid>(&golden("v1/cube.grid.art")).unwrap();
    (mesh_io::from_artifact(&m.payload).unwrap(), g.payload)
}

fn cones_of(g: &Grid) -> Vec<(VertexId, i32)> {
    g.cones.iter().map(|c| (VertexId(c.vertex), c.k)).collect()
}

/// Every quad's UV corners are a unit square, counter-clockwise.
fn assert_unit_squares(q: &QuadMesh) {
    for (i, c) in q.quad_uv.iter().enumerate() {
        let d = [c[1][0] - c[0][0], c[1][1] - c[0][1]];
        assert_eq!(d[0].abs() + d[1].abs(), 1, "quad {i}: {c:?}");
        let e = [-d[1], d[0]];
        assert_eq!(c[2], [c[1][0] + e[0], c[1][1] + e[1]], "quad {i}");
        assert_eq!(c[3], [c[0][0] + e[0], c[0][1] + e[1]], "quad {i}");
    }
}

/// Every undirected quad edge is used by exactly two quads, once in each direction.
fn assert_closed_manifold(q: &QuadMesh) {
    let mut directed = std::collections::BTreeMap::new();
    for f in &q.quads {
        for i in 0..4 {
            *directed.entry((f[i], f[(i + 1) % 4])).or_insert(0) += 1;
        }
    }
    for (&(a, b), &n) in &directed {
        assert_eq!(n, 1, "edge {a} -> {b} used {n} times");
        assert_eq!(directed.get(&(b, a)), Some(&1), "edge {a} -> {b} has no twin");
    }
    assert_eq!(directed.len() / 2, q.n_edges);
}

/// The cube's golden GRID (4 x 4 quads per side): 96 quads, 98 vertices,
/// exactly the 8 corners irregular with valence 3, every quad a square of
/// edge 1/4, so no distortion.
#[test]
fn cube_gives_k_by_k_quads_per_side_and_valence_3_corners() {
    let (m, g) = cube();
    let cones = cones_of(&g);
    assert_eq!(cones.len(), 8);
    let map = GridMap {
        uvs: &g.uvs,
        corner_uv: &g.corner_uv,
        cones: &cones,
    };
    let q = extract(&m.mesh, &m.positions, &map, 1.0 / g.scale).unwrap();
    let k = g.scale.round() as usize;
    assert_eq!(k, 4);
    assert_eq!(q.quads.len(), 6 * k * k);
    assert_eq!(q.positions.len(), 6 * k * k + 2);
    assert_eq!(q.irregular.len(), 8);
    assert!(q.irregular.iter().all(|i| i.valence == 3));
    let mut corners: Vec<u32> = q.irregular.iter().map(|i| i.cone.0).collect();
    corners.sort_unstable();
    let mut expected: Vec<u32> = cones.iter().map(|c| c.0 .0).collect();
    expected.sort_unstable();
    assert_eq!(corners, expected);
    assert_unit_squares(&q);
    assert_closed_manifold(&q);
    let worst = q.distortion.iter().copied().fold(0.0, f64::max);
    assert!(worst < 1e-9, "{worst}");
    // Every vertex on the cube's surface (the fixture is [0, 1]^3): one
    // coordinate at 0 or 1, every coordinate a multiple of 1/4; its source
    // reproduces it.
    for (i, (p, s)) in q.positions.iter().zip(&q.sources).enumerate() {
        assert!(
            p.iter().any(|x| x.abs() < 1e-12 || (x - 1.0).abs() < 1e-12),
            "vertex {i}: {p:?}"
        );
        assert!(
            p.iter().all(|x| (4.0 * x - (4.0 * x).round()).abs() < 1e-9),
            "vertex {i}: {p:?}"
        );
        let fv = m.mesh.face_vertices(s.face);
        let mut x = [0.0; 3];
        for (b, v) in s.bary.iter().zip(fv) {
            for (xi, pi) in x.iter_mut().zip(m.positions[v]) {
                *xi += b * pi;
            }
        }
        assert!((0..3).all(|j| (x[j] - p[j]).abs() < 1e-12), "vertex {i}");
        assert!(s.bary.iter().all(|&b| (-1e-12..=1.0 + 1e-12).contains(&b)));
    }
}

/// A mesh, its positions, per-wedge UVs and the wedge of every corner.
type Torus = (ManifoldMesh, VertexData<[f64; 3]>, Vec<[f64; 2]>, Vec<u32>);

/// A flat torus: an n x n periodic grid of vertices, each square split by a
/// diagonal, UV of vertex (i, j) = s (i, j) per corner (each corner its own
/// wedge, so every edge is a seam whose transition is a translation by
/// 0 or s n). At s = 1 and 2 every grid point is a vertex or inside an edge
/// (an axis edge or a diagonal), and grid lines run along mesh edges; at
/// s = 3 some lie inside faces.
fn flat_torus(n: usize, s: f64) -> Torus {
    let id = |i: usize, j: usize| ((i % n) * n + (j % n)) as u32;
    let mut faces = Vec::new();
    let mut uvs = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let corners = [
                [(i, j), (i + 1, j), (i + 1, j + 1)],
                [(i, j), (i + 1, j + 1), (i, j + 1)],
            ];
            for tri in corners {
                faces.push(tri.map(|(a, b)| id(a, b)));
                for (a, b) in tri {
                    uvs.push([s * a as f64, s * b as f64]);
                }
            }
        }
    }
    let mesh = ManifoldMesh::new(n * n, &faces).unwrap();
    let (big, small) = (3.0, 1.0);
    let mut pos = vec![[0.0; 3]; n * n];
    for i in 0..n {
        for j in 0..n {
            let (a, b) = (
                std::f64::consts::TAU * i as f64 / n as f64,
                std::f64::consts::TAU * j as f64 / n as f64,
            );
            pos[id(i, j) as usize] = [
                (big + small * b.cos()) * a.cos(),
                (big + small * b.cos()) * a.sin(),
                small * b.sin(),
            ];
        }
    }
    let corner_uv = (0..uvs.len() as u32).collect();
    (mesh, VertexData::from_vec(pos), uvs, corner_uv)
}

/// Grid points on vertices, inside axis edges and diagonals, and inside
/// faces, grid lines along mesh edges: (s n)^2 quads, no irregular vertex,
/// Euler characteristic 0.
#[test]
fn flat_torus_with_grid_points_on_vertices_and_edges() {
    let n = 6;
    for s in [1.0, 2.0, 3.0] {
        let (mesh, pos, uvs, corner_uv) = flat_torus(n, s);
        let map = GridMap {
            uvs: &uvs,
            corner_uv: &corner_uv,
            cones: &[],
        };
        let q = extract(&mesh, &pos, &map, 1.0).unwrap();
        let m = (s as usize) * n;
        assert_eq!(q.quads.len(), m * m, "s = {s}");
        assert_eq!(q.positions.len(), m * m, "s = {s}");
        assert_eq!(q.n_edges, 2 * m * m, "s = {s}");
        assert!(q.irregular.is_empty());
        assert_unit_squares(&q);
        assert_closed_manifold(&q);
        let on = |k: u8| q.sources.iter().filter(|x| x.kind == k).count();
        assert_eq!(on(0), n * n, "s = {s}: every mesh vertex is a grid point");
        match s as usize {
            1 => assert_eq!(on(1) + on(2), 0),
            // Midpoints of the axis edges (2 per vertex) and of the diagonals (1).
            2 => assert_eq!((on(1), on(2)), (3 * n * n, 0)),
            // Two thirds along the axis edges (4 per vertex) and the diagonals
            // (2), and one point inside each triangle.
            _ => assert_eq!((on(1), on(2)), (6 * n * n, 2 * n * n)),
        }
    }
}

/// The same torus shifted by a fraction: no grid point on any vertex.
#[test]
fn shifted_flat_torus() {
    let n = 5;
    let (mesh, pos, mut uvs, corner_uv) = flat_torus(n, 2.0);
    for t in &mut uvs {
        t[0] += 0.25;
        t[1] += 0.125;
    }
    let map = GridMap {
        uvs: &uvs,
        corner_uv: &corner_uv,
        cones: &[],
    };
    let q = extract(&mesh, &pos, &map, 1.0).unwrap();
    assert_eq!(q.quads.len(), 4 * n * n);
    assert_eq!(q.sources.iter().filter(|x| x.kind == 0).count(), 0);
    assert_closed_manifold(&q);
}

/// A translation off the integers is refused (our bug, not the user's input),
/// naming the edge; so is a cone off its integer point.
#[test]
fn non_integral_maps_are_refused() {
    let n = 4;
    let (mesh, pos, mut uvs, corner_uv) = flat_torus(n, 1.0);
    // Move the corners of the last column of faces (UV u = n) a little: the
    // transition across the wrap is no longer an integer translation.
    for t in &mut uvs {
        if t[0] == n as f64 {
            t[0] += 0.3;
        }
    }
    let map = GridMap {
        uvs: &uvs,
        corner_uv: &corner_uv,
        cones: &[],
    };
    let e = extract(&mesh, &pos, &map, 1.0).unwrap_err();
    assert!(matches!(e, ExtractError::NotIntegral(_)), "{e}");
    assert!(e.to_string().contains("edge"), "{e}");

    let (m, g) = cube();
    let mut uv = g.uvs.clone();
    let c = g.cones[0];
    for (w, t) in uv.iter_mut().enumerate() {
        let used_by_cone = g.corner_uv.iter().enumerate().any(|(corner, &cw)| {
            cw as usize == w && m.mesh.face_vertices(incflat_mesh::FaceId(corner as u32 / 3))[corner % 3].0 == c.vertex
        });
        if used_by_cone {
            t[0] += 0.01;
        }
    }
    let cones = cones_of(&g);
    let map = GridMap {
        uvs: &uv,
        corner_uv: &g.corner_uv,
        cones: &cones,
    };
    let e = extract(&m.mesh, &m.positions, &map, 1.0).unwrap_err();
    assert!(matches!(e, ExtractError::NotIntegral(_)), "{e}");
}

/// A mesh with boundary is refused (boundary alignment comes later), naming an edge.
#[test]
fn boundary_is_refused() {
    let mesh = ManifoldMesh::new(3, &[[0, 1, 2]]).unwrap();
    let pos = VertexData::from_vec(vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    let uvs = vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
    let map = GridMap {
        uvs: &uvs,
        corner_uv: &[0, 1, 2],
        cones: &[],
    };
    let e = extract(&mesh, &pos, &map, 1.0).unwrap_err();
    assert!(matches!(e, ExtractError::Boundary(_)), "{e}");
    assert!(e.to_string().contains("edge"), "{e}");
}

/// The cube's QUAD summary, as a snapshot.
#[test]
fn cube_quads_snapshot() {
    let (m, g) = cube();
    let cones = cones_of(&g);
    let map = GridMap {
        uvs: &g.uvs,
        corner_uv: &g.corner_uv,
        cones: &cones,
    };
    let q = extract(&m.mesh, &m.positions, &map, 1.0 / g.scale).unwrap();
    let p = quad_extract::stage::to_payload(&q, "cube.obj", 1.0 / g.scale, g.requested_quads);
    let (mean, p95) = incflat_artifact::quads::mean_p95(&p.distortion);
    let mut val: Vec<u32> = p.irregular.iter().map(|i| i.valence).collect();
    val.sort_unstable();
    let mut text = format!(
        "vertices: {}\nquads: {}\nrequested: {}\nirregular valences: {val:?}\nedge length: {:.9}\n\
         distortion below 1e-12: {}\nfixed-point bits: {}\n",
        p.positions.len(),
        p.quads.len(),
        p.requested_quads,
        p.edge_length,
        mean < 1e-12 && p95 < 1e-12,
        p.fixed_point_bits
    );
    text.push_str(&format!("first quads: {:?}\n", &p.quads[..4]));
    text.push_str(&format!("first uv: {:?}\n", &p.quad_uv[..2]));
    insta::assert_snapshot!(text);
}
