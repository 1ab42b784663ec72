//! Minimal writers for OBJ, OFF and ASCII PLY. Coordinates use Rust's `{}` Display
//! for `f64` (shortest representation that round-trips exactly); NaN is written as
//! `nan` and infinities as `inf` / `-inf`.

use std::fmt::Write as _;

use crate::FaceSource;

fn num(x: f64) -> String {
    if x.is_nan() {
        "nan".to_string()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.to_string()
    } else {
        format!("{x}")
    }
}

fn comment_lines(out: &mut String, prefix: &str, header: &str) {
    for line in header.lines() {
        if line.is_empty() {
            out.push_str(prefix.trim_end());
            out.push('\n');
        } else {
            let _ = writeln!(out, "{prefix}{line}");
        }
    }
}

/// Wavefront OBJ: `header` lines as `# ` comments, then `v x y z` lines and 1-based
/// `f` lines (any arity).
pub fn to_obj(mesh: &impl FaceSource, header: &str) -> String {
    let mut out = String::new();
    comment_lines(&mut out, "# ", header);
    for p in mesh.positions() {
        let _ = writeln!(out, "v {} {} {}", num(p[0]), num(p[1]), num(p[2]));
    }
    for f in 0..mesh.n_faces() {
        out.push('f');
        for &v in mesh.face(f) {
            let _ = write!(out, " {}", u64::from(v) + 1);
        }
        out.push('\n');
    }
    out
}

/// OFF (`OFF`, `V F 0`, positions, `n i j k ...` 0-based faces), without comments.
pub fn to_off(mesh: &impl FaceSource) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "OFF\n{} {} 0", mesh.positions().len(), mesh.n_faces());
    for p in mesh.positions() {
        let _ = writeln!(out, "{} {} {}", num(p[0]), num(p[1]), num(p[2]));
    }
    for f in 0..mesh.n_faces() {
        let face = mesh.face(f);
        let _ = write!(out, "{}", face.len());
        for &v in face {
            let _ = write!(out, " {v}");
        }
        out.push('\n');
    }
    out
}

/// ASCII PLY 1.0: `header` lines as `comment` lines, `double` x/y/z vertex
/// properties and a `list uchar int vertex_indices` face property (0-based).
pub fn to_ply_ascii(mesh: &impl FaceSource, header: &str) -> String {
    let mut out = String::from("ply\nformat ascii 1.0\n");
    comment_lines(&mut out, "comment ", header);
    let _ = writeln!(out, "element vertex {}", mesh.positions().len());
    out.push_str("property double x\nproperty double y\nproperty double z\n");
    let _ = writeln!(out, "element face {}", mesh.n_faces());
    out.push_str("property list uchar int vertex_indices\nend_header\n");
    for p in mesh.positions() {
        let _ = writeln!(out, "{} {} {}", num(p[0]), num(p[1]), num(p[2]));
    }
    for f in 0..mesh.n_faces() {
        let face = mesh.face(f);
        let _ = write!(out, "{}", face.len());
        for &v in face {
            let _ = write!(out, " {v}");
        }
        out.push('\n');
    }
    out
}
