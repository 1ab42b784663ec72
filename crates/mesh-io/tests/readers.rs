//! Tests of the OBJ, OFF, PLY and glTF readers on small inline files, the
//! real meshes of /work/shared, and mutated (malicious) inputs.

#![allow(clippy::unwrap_used)]

use std::fmt::Write as _;
use std::path::Path;

use mesh_io::gltf_io::{read_gltf, read_gltf_path};
use mesh_io::obj::read_obj;
use mesh_io::off::read_off;
use mesh_io::ply::read_ply;
use mesh_io::raw::{RawMesh, ReadError};
use mesh_io::write_glb::glb_with_uvs;

/// A reader function.
type Reader = fn(&[u8]) -> Result<RawMesh, ReadError>;

// ---------------------------------------------------------------- fixtures

/// A cube of quads; coordinates are exact in f32.
fn cube() -> (Vec<[f64; 3]>, Vec<Vec<i64>>) {
    let p = vec![
        [0.0, 0.0, 0.0],
        [1.5, 0.0, 0.0],
        [1.5, 1.5, 0.0],
        [0.0, 1.5, 0.0],
        [0.0, 0.0, 1.5],
        [1.5, 0.0, 1.5],
        [1.5, 1.5, 1.5],
        [0.0, 1.5, 1.5],
    ];
    let f = vec![
        vec![0, 3, 2, 1],
        vec![4, 5, 6, 7],
        vec![0, 1, 5, 4],
        vec![1, 2, 6, 5],
        vec![2, 3, 7, 6],
        vec![3, 0, 4, 7],
    ];
    (p, f)
}

/// A tetrahedron whose vertices are first used in order 0, 1, 2, 3 (so the
/// GLB writer keeps their order); coordinates are exact in f32.
fn tetra() -> (Vec<[f64; 3]>, Vec<Vec<i64>>) {
    let p = vec![[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.25, -0.5, 1.0]];
    let f = vec![vec![0, 1, 2], vec![0, 2, 3], vec![2, 1, 3], vec![1, 0, 3]];
    (p, f)
}

fn obj_text(p: &[[f64; 3]], f: &[Vec<i64>]) -> String {
    let mut s = String::from("# test\n");
    for v in p {
        writeln!(s, "v {} {} {}", v[0], v[1], v[2]).unwrap();
    }
    for poly in f {
        s.push('f');
        for i in poly {
            write!(s, " {}", i + 1).unwrap();
        }
        s.push('\n');
    }
    s
}

fn off_text(p: &[[f64; 3]], f: &[Vec<i64>]) -> String {
    let mut s = format!("OFF\n# comment\n{} {} 0\n", p.len(), f.len());
    for v in p {
        writeln!(s, "{} {} {}", v[0], v[1], v[2]).unwrap();
    }
    for poly in f {
        write!(s, "{}", poly.len()).unwrap();
        for i in poly {
            write!(s, " {i}").unwrap();
        }
        s.push('\n');
    }
    s
}

/// PLY header with extra properties, an extra element before the faces and
/// a texcoord list before the index list.
fn ply_header(format: &str, nv: usize, nf: usize) -> String {
    format!(
        "ply\nformat {format} 1.0\ncomment made by a test\nelement vertex {nv}\nproperty float x\nproperty double y\n\
         property float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty uchar red\n\
         element material 2\nproperty list uchar int weird\nproperty ushort id\n\
         element face {nf}\nproperty list uchar float texcoord\nproperty list uchar int vertex_indices\n\
         property int flags\nend_header\n"
    )
}

fn ply_ascii(p: &[[f64; 3]], f: &[Vec<i64>]) -> String {
    let mut s = ply_header("ascii", p.len(), f.len());
    for v in p {
        writeln!(s, "{} {} {} 0 0 1 255", v[0], v[1], v[2]).unwrap();
    }
    s.push_str("3 1 2 3 7\n0 8\n");
    for poly in f {
        write!(s, "{}", 2 * poly.len()).unwrap();
        for _ in 0..2 * poly.len() {
            s.push_str(" 0.5");
        }
        write!(s, " {}", poly.len()).unwrap();
        for i in poly {
            write!(s, " {i}").unwrap();
        }
        s.push_str(" -1\n");
    }
    s
}

fn ply_binary(big: bool, p: &[[f64; 3]], f: &[Vec<i64>]) -> Vec<u8> {
    let format = if big {
        "binary_big_endian"
    } else {
        "binary_little_endian"
    };
    let mut b = ply_header(format, p.len(), f.len()).into_bytes();
    let put = |b: &mut Vec<u8>, le: &[u8]| {
        let mut x = le.to_vec();
        if big {
            x.reverse();
        }
        b.extend_from_slice(&x);
    };
    for v in p {
        put(&mut b, &(v[0] as f32).to_le_bytes());
        put(&mut b, &v[1].to_le_bytes());
        put(&mut b, &(v[2] as f32).to_le_bytes());
        for n in [0.0f32, 0.0, 1.0] {
            put(&mut b, &n.to_le_bytes());
        }
        b.push(255);
    }
    // material element: list of 3 ints then a ushort, then an empty list.
    b.push(3);
    for i in [1i32, 2, 3] {
        put(&mut b, &i.to_le_bytes());
    }
    put(&mut b, &7u16.to_le_bytes());
    b.push(0);
    put(&mut b, &8u16.to_le_bytes());
    for poly in f {
        b.push((2 * poly.len()) as u8);
        for _ in 0..2 * poly.len() {
            put(&mut b, &0.5f32.to_le_bytes());
        }
        b.push(poly.len() as u8);
        for &i in poly {
            put(&mut b, &(i as i32).to_le_bytes());
        }
        put(&mut b, &(-1i32).to_le_bytes());
    }
    b
}

fn base64(data: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in data.chunks(3) {
        let n =
            (u32::from(c[0]) << 16) | (u32::from(*c.get(1).unwrap_or(&0)) << 8) | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// Buffer of f32 positions followed by u16 indices.
fn gltf_buffer(p: &[[f64; 3]], tris: &[Vec<i64>]) -> Vec<u8> {
    let mut b = Vec::new();
    for v in p {
        for c in v {
            b.extend_from_slice(&(*c as f32).to_le_bytes());
        }
    }
    for t in tris {
        for &i in t {
            b.extend_from_slice(&(i as u16).to_le_bytes());
        }
    }
    b
}

/// A .gltf JSON document with one embedded or external buffer.
fn gltf_json(p: &[[f64; 3]], tris: &[Vec<i64>], uri: &str, nodes: &str, primitives: &str) -> String {
    let nbytes = p.len() * 12 + tris.len() * 6;
    let mut min = [f32::INFINITY; 3];
    let mut max = [f32::NEG_INFINITY; 3];
    for v in p {
        for c in 0..3 {
            min[c] = min[c].min(v[c] as f32);
            max[c] = max[c].max(v[c] as f32);
        }
    }
    format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":{nodes},
"meshes":[{{"primitives":{primitives}}}],
"buffers":[{{"byteLength":{nbytes},"uri":"{uri}"}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{pv}}},{{"buffer":0,"byteOffset":{pv},"byteLength":{iv}}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":{nv},"type":"VEC3","min":[{},{},{}],"max":[{},{},{}]}},
{{"bufferView":1,"componentType":5123,"count":{ni},"type":"SCALAR"}}]}}"#,
        min[0],
        min[1],
        min[2],
        max[0],
        max[1],
        max[2],
        pv = p.len() * 12,
        iv = tris.len() * 6,
        nv = p.len(),
        ni = tris.len() * 3,
    )
}

fn embedded_gltf(p: &[[f64; 3]], tris: &[Vec<i64>], nodes: &str, primitives: &str) -> String {
    let uri = format!("data:application/octet-stream;base64,{}", base64(&gltf_buffer(p, tris)));
    gltf_json(p, tris, &uri, nodes, primitives)
}

const SIMPLE_NODES: &str = r#"[{"mesh":0}]"#;
const SIMPLE_PRIMS: &str = r#"[{"attributes":{"POSITION":0},"indices":1}]"#;

fn assert_same(a: &RawMesh, b: &RawMesh, what: &str) {
    assert_eq!(a.positions, b.positions, "{what}: positions");
    assert_eq!(a.polygons, b.polygons, "{what}: polygons");
}

fn err_string(r: Result<RawMesh, ReadError>) -> String {
    match r {
        Ok(m) => panic!("expected an error, got {} vertices", m.positions.len()),
        Err(e) => e.to_string(),
    }
}

// ---------------------------------------------------------------- same mesh, all formats

#[test]
fn all_formats_agree_on_a_quad_cube() {
    let (p, f) = cube();
    let obj = read_obj(obj_text(&p, &f).as_bytes()).unwrap();
    assert_eq!(obj.positions, p);
    assert_eq!(obj.polygons, f);
    assert!(obj.polygons.iter().all(|q| q.len() == 4), "quads stay quads");
    let others = [
        ("off", read_off(off_text(&p, &f).as_bytes()).unwrap()),
        ("ply ascii", read_ply(ply_ascii(&p, &f).as_bytes()).unwrap()),
        ("ply le", read_ply(&ply_binary(false, &p, &f)).unwrap()),
        ("ply be", read_ply(&ply_binary(true, &p, &f)).unwrap()),
    ];
    for (name, m) in &others {
        assert_same(&obj, m, name);
    }
    // Line bookkeeping: text formats give lines, binary gives zeros.
    assert_eq!(obj.vertex_lines, (2..=9).collect::<Vec<u32>>());
    assert_eq!(obj.polygon_lines, (10..=15).collect::<Vec<u32>>());
    assert_eq!(others[0].1.vertex_lines, (4..=11).collect::<Vec<u32>>());
    assert_eq!(others[0].1.polygon_lines, (12..=17).collect::<Vec<u32>>());
    // ASCII PLY: 19 header lines, 8 vertex lines, 2 material lines, faces.
    assert_eq!(others[1].1.vertex_lines, (20..=27).collect::<Vec<u32>>());
    assert_eq!(others[1].1.polygon_lines, (30..=35).collect::<Vec<u32>>());
    assert!(others[2]
        .1
        .vertex_lines
        .iter()
        .chain(&others[2].1.polygon_lines)
        .all(|&l| l == 0));
}

#[test]
fn all_formats_agree_on_a_tetrahedron() {
    let (p, f) = tetra();
    let obj = read_obj(obj_text(&p, &f).as_bytes()).unwrap();
    assert_eq!(obj.positions, p);
    assert_eq!(obj.polygons, f);
    let faces: Vec<[u32; 3]> = f.iter().map(|t| [t[0] as u32, t[1] as u32, t[2] as u32]).collect();
    let uvs: Vec<[f64; 2]> = p.iter().map(|v| [v[0], v[1]]).collect();
    let glb = glb_with_uvs(&p, &faces, &uvs, &faces).unwrap();
    let gltf = embedded_gltf(&p, &f, SIMPLE_NODES, SIMPLE_PRIMS);
    let others = [
        ("off", read_off(off_text(&p, &f).as_bytes()).unwrap()),
        ("ply ascii", read_ply(ply_ascii(&p, &f).as_bytes()).unwrap()),
        ("ply le", read_ply(&ply_binary(false, &p, &f)).unwrap()),
        ("ply be", read_ply(&ply_binary(true, &p, &f)).unwrap()),
        ("glb", read_gltf(&glb).unwrap()),
        ("gltf", read_gltf(gltf.as_bytes()).unwrap()),
    ];
    for (name, m) in &others {
        assert_same(&obj, m, name);
        assert_eq!(m.positions.len(), m.vertex_lines.len(), "{name}");
        assert_eq!(m.polygons.len(), m.polygon_lines.len(), "{name}");
    }
    assert!(others[4].1.vertex_lines.iter().all(|&l| l == 0));
}

// ---------------------------------------------------------------- OBJ

#[test]
fn obj_index_forms_and_negative_indices() {
    let src = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n\
               f 1/1 2/1/1 3//1 4\n\
               f -4 -3 -2\n\
               v 5 5 5\n\
               f -1 -2 -3\n\
               f 0 1 2\n";
    let m = read_obj(src.as_bytes()).unwrap();
    assert_eq!(m.positions.len(), 5);
    assert_eq!(
        m.polygons,
        vec![vec![0, 1, 2, 3], vec![0, 1, 2], vec![4, 3, 2], vec![-1, 0, 1]]
    );
    assert_eq!(m.polygon_lines, vec![7, 8, 10, 11]);
    assert_eq!(m.vertex_lines, vec![1, 2, 3, 4, 9]);
}

#[test]
fn obj_ignores_other_statements_and_colors() {
    let src = "mtllib a.mtl\no one\ng grp\ns 1\nusemtl m\nv 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0\nvp 0.5\n\
               l 1 2\np 3\ncstype bspline\nf 1 2 3\n";
    let m = read_obj(src.as_bytes()).unwrap();
    assert_eq!(m.positions, vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    assert_eq!(m.polygons, vec![vec![0, 1, 2]]);
}

#[test]
fn obj_syntax_errors_name_the_line() {
    let e = err_string(read_obj(b"v 0 0 0\nv 1 0 0\n# c\nv 0 abc 0\nf 1 2 3\n"));
    assert!(e.contains("line 4") && e.contains("`abc`"), "{e}");
    let e = err_string(read_obj(b"v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 x\n"));
    assert!(e.contains("line 5") && e.contains("`x`"), "{e}");
    let e = err_string(read_obj(b"v 0 0 0\nv 1 0 0\nf 1 2\n"));
    assert!(e.contains("line 3"), "{e}");
    // A continued line reports its first physical line.
    let e = err_string(read_obj(b"v 0 0 0\nf 1 \\\n 2\n"));
    assert!(e.contains("line 2"), "{e}");
}

#[test]
fn obj_nan_and_inf_are_left_to_validation() {
    let m = read_obj(b"v nan 0 inf\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    assert!(m.positions[0][0].is_nan());
    assert!(m.positions[0][2].is_infinite());
}

/// Compares our parser with tobj on multi-group OBJs (tobj reorders vertices
/// per group in first-use order; map them back through the positions).
#[test]
fn obj_matches_tobj_oracle() {
    let fixtures = [
        // Several objects and groups, quads, negative indices, vt/vn forms.
        "o first\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvn 0 0 1\n\
         f 1/1/1 2/2/1 3/2/1 4/1/1\n\
         g second\nv 0 0 1\nv 1 0 1\nv 1 1 1\n\
         f -3 -2 -1\nf 1//1 5//1 6//1 2//1\n\
         o third\nv 2 2 2\nv 3 2 2\n\
         f 8 9 7\ng fourth\nf -1 -2 3 2\n",
        // A pentagon, an unused vertex, a vertex declared after its use group.
        "v 0 0 0\nv 2 0 0\nv 3 1 0\nv 1 3 0\nv -1 1 0\nv 9 9 9\nf 1 2 3 4 5\ng g1\nv 0 0 5\nf 1 2 7\n",
        // Continuation lines (tobj has none: it gets the joined text) and comments
        // (tobj does not strip comments after data).
        "# header\nv 0 0 0\nv 1 0 0\nv 0 \\\n 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 \\\n 4\no x\nf 2 3 4\n",
    ];
    for (k, src) in fixtures.iter().enumerate() {
        let ours = read_obj(src.as_bytes()).unwrap();
        let opts = tobj::LoadOptions {
            single_index: false,
            triangulate: false,
            ..Default::default()
        };
        let joined = src.replace("\\\n", " ");
        let (models, _) =
            tobj::load_obj_buf(&mut joined.as_bytes(), &opts, |_| Err(tobj::LoadError::OpenFileFailed)).unwrap();
        let mut theirs: Vec<Vec<i64>> = Vec::new();
        for model in &models {
            let m = &model.mesh;
            let arities: Vec<u32> = if m.face_arities.is_empty() {
                vec![3; m.indices.len() / 3]
            } else {
                m.face_arities.clone()
            };
            let mut at = 0usize;
            for a in arities {
                let poly = m.indices[at..at + a as usize]
                    .iter()
                    .map(|&i| {
                        let i = i as usize;
                        let q = [m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]];
                        let hits: Vec<usize> = (0..ours.positions.len())
                            .filter(|&j| ours.positions[j].map(|x| x as f32) == q)
                            .collect();
                        assert_eq!(hits.len(), 1, "fixture {k}: fixtures must not repeat positions");
                        hits[0] as i64
                    })
                    .collect();
                at += a as usize;
                theirs.push(poly);
            }
        }
        assert_eq!(ours.polygons, theirs, "fixture {k}");
    }
}

// ---------------------------------------------------------------- OFF

#[test]
fn off_variants_and_errors() {
    let m = read_off(b"COFF 3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n3 0 1 2 1 1 1\n").unwrap();
    assert_eq!(m.polygons, vec![vec![0, 1, 2]]);
    let m = read_off(b"NOFF\n3 1\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 2 1 0\n").unwrap();
    assert_eq!(m.polygons, vec![vec![2, 1, 0]]);
    let m = read_off(b"STOFF\n3 1 0\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n").unwrap();
    assert_eq!(m.positions[2], [0.0, 1.0, 0.0]);
    let m =
        read_off(b"CNOFF\n3 1 0\n0 0 0 0 0 1 1 1 1 1\n1 0 0 0 0 1 1 1 1 1\n0 1 0 0 0 1 1 1 1 1\n3 0 1 2\n").unwrap();
    assert_eq!(m.positions.len(), 3);
    let e = err_string(read_off(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 y 0\n3 0 1 2\n"));
    assert!(e.contains("line 5") && e.contains("`y`"), "{e}");
    let e = err_string(read_off(b"OFF\n# c\n\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 q\n"));
    assert!(e.contains("line 8") && e.contains("`q`"), "{e}");
    let e = err_string(read_off(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n"));
    assert!(e.contains("line 6"), "{e}");
    let e = err_string(read_off(b"OFF\nthree 1 0\n"));
    assert!(e.contains("line 2"), "{e}");
    let e = err_string(read_off(b"PLY\n"));
    assert!(e.contains("line 1"), "{e}");
}

// ---------------------------------------------------------------- PLY

#[test]
fn ply_ascii_error_names_the_line() {
    let (p, f) = tetra();
    let good = ply_ascii(&p, &f);
    // Break the second vertex (line 21: 19 header lines, then vertices).
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    assert_eq!(lines[20], "0 1 0 0 0 1 255");
    lines[20] = "0 zz 0 0 0 1 255".into();
    let bad = lines.join("\n");
    let e = err_string(read_ply(bad.as_bytes()));
    assert!(e.contains("line 21") && e.contains("`zz`"), "{e}");
}

#[test]
fn ply_truncated_binary_is_an_error_not_a_panic() {
    let (p, f) = cube();
    for big in [false, true] {
        let full = ply_binary(big, &p, &f);
        let format = if big {
            "binary_big_endian"
        } else {
            "binary_little_endian"
        };
        let header_len = ply_header(format, p.len(), f.len()).len();
        for cut in 0..full.len() {
            let r = read_ply(&full[..cut]);
            assert!(r.is_err(), "cut at {cut} of {}", full.len());
        }
        // A cut inside vertex 5 names it.
        let vsize = 4 + 8 + 4 + 12 + 1;
        let e = err_string(read_ply(&full[..header_len + 5 * vsize + 3]));
        assert!(e.contains("vertex 5: file ends early"), "{e}");
        // A cut in the last face names it.
        let e = err_string(read_ply(&full[..full.len() - 2]));
        assert!(e.contains("face 5: file ends early"), "{e}");
    }
}

#[test]
fn ply_header_variants() {
    // Sized type names, uint indices with a ushort list count, vertex_index name, CRLF header.
    let mut b = b"ply\r\nformat binary_little_endian 1.0\r\nobj_info x\r\nelement face 1\r\n\
property list ushort uint vertex_index\r\nelement vertex 3\r\nproperty int16 x\r\nproperty uint8 y\r\n\
property float64 z\r\nend_header\r\n"
        .to_vec();
    b.extend_from_slice(&3u16.to_le_bytes());
    for i in [2u32, 1, 0] {
        b.extend_from_slice(&i.to_le_bytes());
    }
    for (x, y, z) in [(-1i16, 0u8, 0.5f64), (1, 0, 0.0), (0, 7, 0.0)] {
        b.extend_from_slice(&x.to_le_bytes());
        b.push(y);
        b.extend_from_slice(&z.to_le_bytes());
    }
    let m = read_ply(&b).unwrap();
    assert_eq!(m.positions, vec![[-1.0, 0.0, 0.5], [1.0, 0.0, 0.0], [0.0, 7.0, 0.0]]);
    assert_eq!(m.polygons, vec![vec![2, 1, 0]]);

    // Binary big-endian triangle strips (as the Cyberware scans ship): one list
    // 0 1 2 3 -1 1 3 4 is the triangles (0 1 2), (2 1 3) and (1 3 4).
    let mut b = b"ply\nformat binary_big_endian 1.0\nelement vertex 5\nproperty float x\nproperty float y\n\
property float z\nelement tristrips 1\nproperty list int int vertex_indices\nend_header\n"
        .to_vec();
    for p in [
        [0f32, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [2.0, 1.0, 0.0],
    ] {
        for x in p {
            b.extend_from_slice(&x.to_be_bytes());
        }
    }
    b.extend_from_slice(&8i32.to_be_bytes());
    for i in [0i32, 1, 2, 3, -1, 1, 3, 4] {
        b.extend_from_slice(&i.to_be_bytes());
    }
    let m = read_ply(&b).unwrap();
    assert_eq!(m.polygons, vec![vec![0, 1, 2], vec![2, 1, 3], vec![1, 3, 4]]);
    // Strips without data where the header promises one are an error, not a panic.
    let strips = "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\n\
                  element tristrips 1\nproperty list int int vertex_indices\nend_header\n";
    assert!(matches!(read_ply(strips.as_bytes()), Err(ReadError::Syntax { .. })));
    let bad_version = "ply\nformat ascii 2.0\nend_header\n";
    assert!(matches!(
        read_ply(bad_version.as_bytes()),
        Err(ReadError::Unsupported(_))
    ));
    assert!(read_ply(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n").is_err());
    assert!(read_ply(b"not a ply").is_err());
}

// ---------------------------------------------------------------- glTF

#[test]
fn gltf_transforms_strips_and_skipped_points() {
    let (p, f) = tetra();
    let nodes = r#"[{"children":[1],"translation":[1,2,3]},{"mesh":0,"scale":[2,2,2]}]"#;
    let prims = r#"[{"attributes":{"POSITION":0},"mode":0},
                    {"attributes":{"POSITION":0},"mode":5},
                    {"attributes":{"POSITION":0},"indices":1,"mode":6}]"#;
    let m = read_gltf(embedded_gltf(&p, &f, nodes, prims).as_bytes()).unwrap();
    // Points skipped; the strip and the fan each append the 4 vertices.
    assert_eq!(m.positions.len(), 8);
    let expect: Vec<[f64; 3]> = p
        .iter()
        .map(|v| [2.0 * v[0] + 1.0, 2.0 * v[1] + 2.0, 2.0 * v[2] + 3.0])
        .collect();
    assert_eq!(&m.positions[..4], &expect[..]);
    assert_eq!(&m.positions[4..], &expect[..]);
    // Strip 0 1 2 3 -> (0 1 2) (1 3 2); fan over the 12 indices -> 10 triangles.
    assert_eq!(m.polygons[0], vec![0, 1, 2]);
    assert_eq!(m.polygons[1], vec![1, 3, 2]);
    let idx: Vec<i64> = f.concat();
    for (k, t) in m.polygons[2..].iter().enumerate() {
        assert_eq!(t, &vec![4 + idx[k + 1], 4 + idx[k + 2], 4 + idx[0]]);
    }
    assert_eq!(m.polygons.len(), 2 + 10);

    // Only points: an error.
    let only_points = r#"[{"attributes":{"POSITION":0},"mode":0}]"#;
    let e = err_string(read_gltf(embedded_gltf(&p, &f, SIMPLE_NODES, only_points).as_bytes()));
    assert!(e.contains("point or line"), "{e}");
}

#[test]
fn gltf_external_buffer_relative_to_the_file() {
    let (p, f) = tetra();
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("mesh data.bin"), gltf_buffer(&p, &f)).unwrap();
    let json = gltf_json(&p, &f, "mesh%20data.bin", SIMPLE_NODES, SIMPLE_PRIMS);
    let path = dir.path().join("m.gltf");
    std::fs::write(&path, &json).unwrap();
    let m = read_gltf_path(&path).unwrap();
    assert_eq!(m.positions, p);
    assert_eq!(m.polygons, f);
    // Without a path the external buffer cannot be resolved.
    assert!(matches!(read_gltf(json.as_bytes()), Err(ReadError::Unsupported(_))));
    // A missing .bin is an I/O error.
    std::fs::remove_file(dir.path().join("mesh data.bin")).unwrap();
    assert!(matches!(read_gltf_path(&path), Err(ReadError::Io(_))));
}

#[test]
fn gltf_inconsistent_files_are_errors() {
    let (p, f) = tetra();
    let good = embedded_gltf(&p, &f, SIMPLE_NODES, SIMPLE_PRIMS);
    // Accessor larger than its view.
    let bad = good.replacen(r#""count":12"#, r#""count":13"#, 1);
    assert!(read_gltf(bad.as_bytes()).is_err());
    let bad = good.replacen(r#""count":4"#, r#""count":4000000000"#, 1);
    assert!(read_gltf(bad.as_bytes()).is_err());
    // Index out of range of the primitive's vertices.
    let q = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let bad = embedded_gltf(&q, &[vec![0, 1, 9]], SIMPLE_NODES, SIMPLE_PRIMS);
    let e = err_string(read_gltf(bad.as_bytes()));
    assert!(e.contains("index 9"), "{e}");
    // POSITION accessor that does not exist (this panics inside gltf-json's validation).
    let bad = good.replacen(r#""POSITION":0"#, r#""POSITION":5"#, 1);
    let e = err_string(read_gltf(bad.as_bytes()));
    assert!(e.contains("POSITION accessor 5"), "{e}");
    // Sparse accessor with an index past the end.
    let sparse = good.replacen(
        r#""type":"SCALAR"}"#,
        r#""type":"SCALAR","sparse":{"count":1,"indices":{"bufferView":1,"componentType":5123,"byteOffset":0},"values":{"bufferView":1,"byteOffset":22}}}"#,
        1,
    );
    assert!(read_gltf(sparse.as_bytes()).is_ok(), "valid sparse substitution");
    let sparse_bad = sparse.replacen(r#""byteOffset":22"#, r#""byteOffset":23"#, 1);
    assert!(read_gltf(sparse_bad.as_bytes()).is_err());
    // A node cycle.
    let cyc = embedded_gltf(&p, &f, r#"[{"children":[1]},{"children":[0],"mesh":0}]"#, SIMPLE_PRIMS);
    assert!(read_gltf(cyc.as_bytes()).is_err());
    // Truncated GLB.
    let faces: Vec<[u32; 3]> = f.iter().map(|t| [t[0] as u32, t[1] as u32, t[2] as u32]).collect();
    let glb = glb_with_uvs(&p, &faces, &[[0.0, 0.0]; 4], &faces).unwrap();
    for cut in 0..glb.len() {
        assert!(read_gltf(&glb[..cut]).is_err(), "cut {cut}");
    }
}

// ---------------------------------------------------------------- mutated inputs never panic

/// Deterministic xorshift generator.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
}

#[test]
fn mutated_inputs_do_not_panic() {
    let (p, f) = cube();
    let (tp, tf) = tetra();
    let faces: Vec<[u32; 3]> = tf.iter().map(|t| [t[0] as u32, t[1] as u32, t[2] as u32]).collect();
    let inputs: Vec<(Reader, Vec<u8>)> = vec![
        (read_obj, obj_text(&p, &f).into_bytes()),
        (read_off, off_text(&p, &f).into_bytes()),
        (read_ply, ply_ascii(&p, &f).into_bytes()),
        (read_ply, ply_binary(false, &p, &f)),
        (read_ply, ply_binary(true, &p, &f)),
        (read_gltf, glb_with_uvs(&tp, &faces, &[[0.5, 0.5]; 4], &faces).unwrap()),
        (
            read_gltf,
            embedded_gltf(&tp, &tf, SIMPLE_NODES, SIMPLE_PRIMS).into_bytes(),
        ),
    ];
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let interesting = [
        0u8, 0xFF, 0x7F, 0x80, b'9', b'-', b' ', b'\n', b'#', b'/', b'\\', b'"', b'e',
    ];
    for (read, base) in &inputs {
        let (mut oks, mut errs) = (0usize, 0usize);
        for _ in 0..2000 {
            let mut b = base.clone();
            for _ in 0..1 + rng.next() % 4 {
                let at = (rng.next() % b.len() as u64) as usize;
                b[at] = if rng.next() % 2 == 0 {
                    interesting[(rng.next() % interesting.len() as u64) as usize]
                } else {
                    rng.next() as u8
                };
            }
            // Digit changes keep JSON well-formed and reach the structural checks.
            for _ in 0..rng.next() % 3 {
                let at = (rng.next() % b.len() as u64) as usize;
                if b[at].is_ascii_digit() {
                    b[at] = b'0' + (rng.next() % 10) as u8;
                }
            }
            if rng.next() % 4 == 0 {
                let cut = (rng.next() % b.len() as u64) as usize;
                b.truncate(cut);
            }
            match read(&b) {
                Ok(_) => oks += 1,
                Err(_) => errs += 1,
            }
        }
        assert!(
            oks > 0 && errs > 0,
            "mutations should give both outcomes: {oks} ok, {errs} errors"
        );
    }
}

// ---------------------------------------------------------------- real files

#[test]
fn real_files_parse_with_known_counts() {
    let shared = Path::new("/work/shared");
    if !shared.exists() {
        println!("note: /work/shared is missing, skipping the real-file test");
        return;
    }
    let cases: [(&str, Reader, usize, usize); 3] = [
        ("meshes/paper/fandisk.obj", read_obj, 7229, 14454),
        ("external-cones/eight.off", read_off, 5544, 11092),
        ("external-cones/bumpy.off", read_off, 1250, 2496),
    ];
    for (rel, read, nv, nf) in cases {
        let path = shared.join(rel);
        if !path.exists() {
            println!("note: {} is missing, skipped", path.display());
            continue;
        }
        let m = read(&std::fs::read(&path).unwrap()).unwrap();
        assert_eq!(m.positions.len(), nv, "{rel}");
        assert_eq!(m.polygons.len(), nf, "{rel}");
        assert!(m.polygons.iter().all(|t| t.len() == 3), "{rel}");
        assert!(
            m.polygons.iter().flatten().all(|&i| (0..nv as i64).contains(&i)),
            "{rel}"
        );
        assert!(m.positions.iter().flatten().all(|x| x.is_finite()), "{rel}");
    }
}
