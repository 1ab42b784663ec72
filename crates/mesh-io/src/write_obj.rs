//! Wavefront OBJ writer for the final output.
//!
//! Numbers are written with Rust's shortest round-trip formatting, so every
//! `f64` parses back bit-identically (including `-0`, `NaN` and `inf`, which
//! Rust's parser accepts). Vertex and face order are kept as given; the output
//! is deterministic.

use std::fmt::Write as _;

/// Formats an `f64` so that it parses back to the same bits: plain decimal
/// for ordinary magnitudes, exponent form for very small or large ones.
pub fn format_f64(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || !a.is_finite() || (1e-5..1e16).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn write_header(out: &mut String, header_comment: &str) {
    if header_comment.is_empty() {
        return;
    }
    for line in header_comment.lines() {
        if line.is_empty() {
            out.push_str("#\n");
        } else {
            let _ = writeln!(out, "# {line}");
        }
    }
}

fn write_positions(out: &mut String, positions: &[[f64; 3]]) {
    for p in positions {
        let _ = writeln!(out, "v {} {} {}", format_f64(p[0]), format_f64(p[1]), format_f64(p[2]));
    }
}

/// An OBJ with texture coordinates: `# header` lines, `v x y z`, `vt u v` and
/// `f a/ta b/tb c/tc` (1-based), in the given orders.
///
/// `face_uvs[i]` gives the `uvs` indices of the corners of `faces[i]`. A face
/// without an entry in `face_uvs` (when `face_uvs` is shorter than `faces`)
/// is written without texture indices. Every line of `header_comment` becomes
/// one comment line; an empty string writes none.
pub fn obj_with_uvs(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    uvs: &[[f64; 2]],
    face_uvs: &[[u32; 3]],
    header_comment: &str,
) -> String {
    let mut out = String::with_capacity(40 * positions.len() + 30 * uvs.len() + 30 * faces.len() + 64);
    write_header(&mut out, header_comment);
    write_positions(&mut out, positions);
    for t in uvs {
        let _ = writeln!(out, "vt {} {}", format_f64(t[0]), format_f64(t[1]));
    }
    for (i, f) in faces.iter().enumerate() {
        match face_uvs.get(i) {
            Some(t) => {
                let _ = writeln!(
                    out,
                    "f {}/{} {}/{} {}/{}",
                    u64::from(f[0]) + 1,
                    u64::from(t[0]) + 1,
                    u64::from(f[1]) + 1,
                    u64::from(t[1]) + 1,
                    u64::from(f[2]) + 1,
                    u64::from(t[2]) + 1
                );
            }
            None => write_plain_face(&mut out, f),
        }
    }
    out
}

fn write_plain_face(out: &mut String, f: &[u32; 3]) {
    let _ = writeln!(
        out,
        "f {} {} {}",
        u64::from(f[0]) + 1,
        u64::from(f[1]) + 1,
        u64::from(f[2]) + 1
    );
}

/// An OBJ without texture coordinates: `# header` lines, `v x y z` and
/// `f a b c` (1-based), in the given orders.
pub fn obj_plain(positions: &[[f64; 3]], faces: &[[u32; 3]], header_comment: &str) -> String {
    let mut out = String::with_capacity(40 * positions.len() + 20 * faces.len() + 64);
    write_header(&mut out, header_comment);
    write_positions(&mut out, positions);
    for f in faces {
        write_plain_face(&mut out, f);
    }
    out
}

/// The OBJ of a parametrized MESH payload: its triangles with per-corner UVs,
/// over the input file's vertex list where it can be restored (a v2 MESH whose
/// dropped or welded input vertices all have finite positions), so the file
/// has the input's vertex indices, unused vertices included; over the mesh's
/// own vertices otherwise. Returns the text and whether the input's list was
/// used.
pub fn obj_of_mesh(
    m: &incflat_artifact::mesh::Mesh,
    uvs: &[[f64; 2]],
    face_uvs: &[[u32; 3]],
    header_comment: &str,
) -> (String, bool) {
    let (positions, index, restored) = obj_vertices(m);
    let faces: Vec<[u32; 3]> = m.faces.iter().map(|f| f.map(|v| index[v as usize])).collect();
    (
        obj_with_uvs(&positions, &faces, uvs, face_uvs, header_comment),
        restored,
    )
}

/// The `v` lines of [`obj_of_mesh`] and the `v` line (0-based) of every mesh
/// vertex: the input file's vertex list where it can be restored (the third
/// value is then true), the mesh's own vertices otherwise.
pub fn obj_vertices(m: &incflat_artifact::mesh::Mesh) -> (Vec<[f64; 3]>, Vec<u32>, bool) {
    let restored = m
        .input_vertices()
        .filter(|(all, _)| all.iter().all(|q| q.iter().all(|x| x.is_finite())));
    match restored {
        Some((all, index)) => (all, index, true),
        None => (m.positions.clone(), (0..m.positions.len() as u32).collect(), false),
    }
}

/// What `repair.json` says about an OBJ of [`obj_of_mesh`]: for each of its
/// `v` lines the input vertex it is (0-based), for each `f` line the input
/// face it came from, and whether both are the identity (the OBJ has the
/// input's vertices and faces, one to one and in order).
pub fn repair_map_json(m: &incflat_artifact::mesh::Mesh) -> String {
    let vertices: Vec<u32> = match m.input_vertices() {
        Some((all, index)) if all.iter().all(|q| q.iter().all(|x| x.is_finite())) => {
            let n = m.vertex_of_input.len();
            let mut v: Vec<u32> = (0..n as u32).collect();
            v.resize(all.len(), 0);
            for (mv, &line) in index.iter().enumerate() {
                if line as usize >= n {
                    v[line as usize] = m.input_vertex[mv];
                }
            }
            v
        }
        _ => m.input_vertex.clone(),
    };
    let identity = vertices.len() as u64 == m.source.n_input_vertices
        && vertices.iter().enumerate().all(|(i, &v)| v as usize == i)
        && m.input_face.len() as u64 == m.source.n_input_polygons
        && m.input_face.iter().enumerate().all(|(i, &f)| f as usize == i);
    let findings: Vec<serde_json::Value> = m
        .findings
        .iter()
        .map(|f| serde_json::json!({"code": f.code, "action": f.action, "count": f.count}))
        .collect();
    let doc = serde_json::json!({
        "format": "incflat-repair",
        "version": 1,
        "source": m.source.file_name,
        "identity": identity,
        "findings": findings,
        "vertices": vertices,
        "faces": m.input_face,
    });
    let mut text = serde_json::to_string(&doc).unwrap_or_default();
    text.push('\n');
    text
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn floats_round_trip() {
        for x in [
            0.1,
            -0.0,
            1e-300,
            1e300,
            123456.789,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            1.0 / 3.0,
            2.5e-5,
        ] {
            let s = format_f64(x);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
        }
        assert_eq!(format_f64(1.0), "1");
        assert_eq!(format_f64(1e-7), "1e-7");
    }

    #[test]
    fn layout() {
        let s = obj_with_uvs(
            &[[0.0, 0.0, 0.0]; 3],
            &[[0, 1, 2]],
            &[[0.5, 0.25]],
            &[[0, 0, 0]],
            "a\nb",
        );
        assert_eq!(s, "# a\n# b\nv 0 0 0\nv 0 0 0\nv 0 0 0\nvt 0.5 0.25\nf 1/1 2/1 3/1\n");
        let s = obj_plain(&[[1.5, 2.0, -3.0]], &[[0, 0, 0]], "");
        assert_eq!(s, "v 1.5 2 -3\nf 1 1 1\n");
    }
}
