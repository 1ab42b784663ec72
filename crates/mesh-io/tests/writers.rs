//! Round trips of the OBJ and GLB writers through our readers, tobj and the
//! gltf crate.

#![allow(clippy::unwrap_used)]

use std::collections::BTreeSet;

use mesh_io::gltf_io::read_gltf;
use mesh_io::obj::read_obj;
use mesh_io::write_glb::{glb_with_uvs, WriteError};
use mesh_io::write_obj::{obj_plain, obj_with_uvs};

struct Fixture {
    positions: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
    uvs: Vec<[f64; 2]>,
    face_uvs: Vec<[u32; 3]>,
}

/// A cube whose six quads are separate uv islands (every position has three
/// uvs), with coordinates that need all 17 significant digits.
fn cube() -> Fixture {
    let xs = [0.1, 1.0 / 3.0 + 1.0];
    let ys = [-1e-7, std::f64::consts::E];
    let zs = [-123.456, 6.02214076e23];
    let mut positions = Vec::new();
    for &z in &zs {
        for &(x, y) in &[(xs[0], ys[0]), (xs[1], ys[0]), (xs[1], ys[1]), (xs[0], ys[1])] {
            positions.push([x, y, z]);
        }
    }
    let quads = [
        [0u32, 3, 2, 1],
        [4, 5, 6, 7],
        [0, 1, 5, 4],
        [1, 2, 6, 5],
        [2, 3, 7, 6],
        [3, 0, 4, 7],
    ];
    let mut faces = Vec::new();
    let mut uvs = Vec::new();
    let mut face_uvs = Vec::new();
    for (q, c) in quads.iter().enumerate() {
        let base = uvs.len() as u32;
        let u0 = q as f64 / 8.0;
        uvs.extend_from_slice(&[[u0, 0.0], [u0 + 0.125, 0.0], [u0 + 0.125, 0.125], [u0, 0.125]]);
        faces.push([c[0], c[1], c[2]]);
        face_uvs.push([base, base + 1, base + 2]);
        faces.push([c[0], c[2], c[3]]);
        face_uvs.push([base, base + 2, base + 3]);
    }
    Fixture {
        positions,
        faces,
        uvs,
        face_uvs,
    }
}

/// A tetrahedron cut open along one edge: vertex 0 has two uvs.
fn tetra() -> Fixture {
    Fixture {
        positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.3, 0.3, 0.9]],
        faces: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]],
        uvs: vec![[0.0, 0.0], [0.5, 0.0], [0.25, 0.5], [0.5, 1.0], [1.0, 0.25]],
        face_uvs: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 4, 3]],
    }
}

fn distinct_pairs(fx: &Fixture) -> usize {
    let mut set = BTreeSet::new();
    for (f, t) in fx.faces.iter().zip(&fx.face_uvs) {
        for c in 0..3 {
            set.insert((f[c], t[c]));
        }
    }
    set.len()
}

#[test]
fn obj_round_trip_through_our_reader_and_tobj() {
    for (name, fx) in [("cube", cube()), ("tetra", tetra())] {
        let text = obj_with_uvs(
            &fx.positions,
            &fx.faces,
            &fx.uvs,
            &fx.face_uvs,
            "incflat test\nsecond line",
        );
        assert!(text.starts_with("# incflat test\n# second line\n"), "{name}");
        assert_eq!(
            text.lines().filter(|l| l.starts_with("vt ")).count(),
            fx.uvs.len(),
            "{name}"
        );

        // Our reader: positions bit-identical, faces identical.
        let raw = read_obj(text.as_bytes()).unwrap();
        assert_eq!(raw.positions.len(), fx.positions.len());
        for (a, b) in raw.positions.iter().zip(&fx.positions) {
            for c in 0..3 {
                assert_eq!(a[c].to_bits(), b[c].to_bits(), "{name}: {a:?} vs {b:?}");
            }
        }
        let faces: Vec<Vec<i64>> = fx
            .faces
            .iter()
            .map(|f| f.iter().map(|&i| i64::from(i)).collect())
            .collect();
        assert_eq!(raw.polygons, faces, "{name}");

        // tobj: per-corner texcoord indices give our uvs.
        let opts = tobj::LoadOptions {
            single_index: false,
            triangulate: false,
            ..Default::default()
        };
        let (models, _) =
            tobj::load_obj_buf(&mut text.as_bytes(), &opts, |_| Err(tobj::LoadError::OpenFileFailed)).unwrap();
        assert_eq!(models.len(), 1, "{name}");
        let m = &models[0].mesh;
        assert_eq!(m.indices.len(), 3 * fx.faces.len(), "{name}");
        assert_eq!(m.texcoord_indices.len(), m.indices.len(), "{name}");
        for (k, (f, t)) in fx.faces.iter().zip(&fx.face_uvs).enumerate() {
            for c in 0..3 {
                let corner = 3 * k + c;
                let pi = m.indices[corner] as usize;
                let want_p = fx.positions[f[c] as usize].map(|x| x as f32);
                assert_eq!(
                    [m.positions[3 * pi], m.positions[3 * pi + 1], m.positions[3 * pi + 2]],
                    want_p
                );
                let ti = m.texcoord_indices[corner] as usize;
                let want_t = fx.uvs[t[c] as usize];
                assert_eq!(
                    [m.texcoords[2 * ti], m.texcoords[2 * ti + 1]],
                    [want_t[0] as f32, want_t[1] as f32]
                );
            }
        }
    }
}

#[test]
fn obj_plain_round_trip() {
    let fx = cube();
    let text = obj_plain(&fx.positions, &fx.faces, "");
    assert!(!text.contains("vt") && !text.contains('#'));
    let raw = read_obj(text.as_bytes()).unwrap();
    assert_eq!(raw.positions, fx.positions);
    assert_eq!(raw.polygons.len(), fx.faces.len());
    assert_eq!(obj_plain(&fx.positions, &fx.faces, ""), text, "deterministic");
}

#[test]
fn glb_round_trip_through_the_gltf_crate() {
    for (name, fx) in [("cube", cube()), ("tetra", tetra())] {
        let bytes = glb_with_uvs(&fx.positions, &fx.faces, &fx.uvs, &fx.face_uvs).unwrap();
        assert_eq!(
            bytes,
            glb_with_uvs(&fx.positions, &fx.faces, &fx.uvs, &fx.face_uvs).unwrap(),
            "deterministic"
        );
        let gltf = gltf::Gltf::from_slice(&bytes).unwrap();
        let blob = gltf.blob.clone().unwrap();
        let meshes: Vec<_> = gltf.meshes().collect();
        assert_eq!(meshes.len(), 1);
        assert_eq!(gltf.nodes().count(), 1);
        assert_eq!(gltf.scenes().count(), 1);
        let prims: Vec<_> = meshes[0].primitives().collect();
        assert_eq!(prims.len(), 1);
        let prim = &prims[0];
        assert_eq!(prim.mode(), gltf::mesh::Mode::Triangles);
        let reader = prim.reader(|_| Some(&blob[..]));
        let pos: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
        let uv: Vec<[f32; 2]> = reader.read_tex_coords(0).unwrap().into_f32().collect();
        let idx: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
        assert_eq!(
            pos.len(),
            distinct_pairs(&fx),
            "{name}: one glTF vertex per distinct (v, vt)"
        );
        assert_eq!(uv.len(), pos.len());
        assert_eq!(idx.len(), 3 * fx.faces.len(), "{name}: triangle count");
        // Bounds are present and right.
        let acc = prim.get(&gltf::Semantic::Positions).unwrap();
        let min: Vec<f32> = serde_json::from_value(acc.min().unwrap()).unwrap();
        let max: Vec<f32> = serde_json::from_value(acc.max().unwrap()).unwrap();
        for c in 0..3 {
            assert_eq!(min[c], pos.iter().map(|p| p[c]).fold(f32::INFINITY, f32::min));
            assert_eq!(max[c], pos.iter().map(|p| p[c]).fold(f32::NEG_INFINITY, f32::max));
        }
        for (k, (f, t)) in fx.faces.iter().zip(&fx.face_uvs).enumerate() {
            for c in 0..3 {
                let g = idx[3 * k + c] as usize;
                assert_eq!(pos[g], fx.positions[f[c] as usize].map(|x| x as f32), "{name}");
                let want = fx.uvs[t[c] as usize];
                // Undo the v flip.
                assert!((f64::from(uv[g][0]) - want[0]).abs() < 1e-7, "{name}");
                assert!((1.0 - f64::from(uv[g][1]) - want[1]).abs() < 1e-7, "{name}");
            }
        }
        // Our own reader sees the same triangles.
        let raw = read_gltf(&bytes).unwrap();
        assert_eq!(raw.positions.len(), pos.len());
        assert_eq!(raw.polygons.len(), fx.faces.len());
        for (t, chunk) in raw.polygons.iter().zip(idx.chunks(3)) {
            assert_eq!(t, &chunk.iter().map(|&i| i64::from(i)).collect::<Vec<_>>());
        }
    }
}

#[test]
fn glb_vertices_in_first_use_order() {
    let fx = tetra();
    let bytes = glb_with_uvs(&fx.positions, &fx.faces, &fx.uvs, &fx.face_uvs).unwrap();
    let raw = read_gltf(&bytes).unwrap();
    // Corners (0,0) (2,2) (1,1) (3,3) (2,4)->new: vertex order 0 2 1 3 0'.
    let expect: Vec<[f64; 3]> = [0usize, 2, 1, 3, 0]
        .iter()
        .map(|&i| fx.positions[i].map(|x| f64::from(x as f32)))
        .collect();
    assert_eq!(raw.positions, expect);
    assert_eq!(
        raw.polygons,
        vec![vec![0, 1, 2], vec![0, 2, 3], vec![2, 1, 3], vec![1, 4, 3]]
    );
}

#[test]
fn glb_rejects_bad_input() {
    let fx = tetra();
    let r = glb_with_uvs(&fx.positions, &fx.faces, &fx.uvs, &fx.face_uvs[..3]);
    assert!(matches!(r, Err(WriteError::LengthMismatch { .. })));
    let r = glb_with_uvs(&fx.positions[..3], &fx.faces, &fx.uvs, &fx.face_uvs);
    assert!(matches!(r, Err(WriteError::IndexOutOfRange { what: "position", .. })));
    let r = glb_with_uvs(&fx.positions, &fx.faces, &fx.uvs[..4], &fx.face_uvs);
    assert!(matches!(r, Err(WriteError::IndexOutOfRange { what: "uv", .. })));
    let mut p = fx.positions.clone();
    p[1][0] = f64::NAN;
    assert!(matches!(
        glb_with_uvs(&p, &fx.faces, &fx.uvs, &fx.face_uvs),
        Err(WriteError::NonFinite { .. })
    ));
    p[1][0] = 1e300; // overflows f32
    assert!(matches!(
        glb_with_uvs(&p, &fx.faces, &fx.uvs, &fx.face_uvs),
        Err(WriteError::NonFinite { .. })
    ));
    assert!(matches!(
        glb_with_uvs(&fx.positions, &[], &fx.uvs, &[]),
        Err(WriteError::Empty)
    ));
}
