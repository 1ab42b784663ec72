//! Wavefront OBJ reader.
//!
//! A small line parser of our own rather than `tobj`: we must keep the file's
//! vertex order (external cone files index the file's vertices) and report
//! line numbers, and `tobj` gives neither.
//!
//! Supported: `v x y z [w]` (extra components such as per-vertex colors
//! `v x y z r g b` are ignored), `f` with `i`, `i/j`, `i//k` and `i/j/k`
//! corners, negative (relative) indices, line continuation with a trailing
//! backslash and `#` comments. Texture coordinates, normals, groups,
//! materials, lines, points and unknown keywords are ignored.

use crate::raw::{RawMesh, ReadError};

/// Parses an OBJ file.
///
/// Vertices are kept in file order. Face indices are converted to 0-based
/// indices: a positive index `i` becomes `i - 1`, a negative index `-k` refers
/// to the `k`-th last vertex read so far, and `0` (invalid in OBJ) becomes `-1`
/// so that validation reports it as out of range. Indices are not range-checked
/// here.
///
/// Errors: a non-numeric coordinate or index, a vertex with fewer than three
/// coordinates, or a face with fewer than three corners is a
/// [`ReadError::Syntax`] naming the (first physical) line.
pub fn read_obj(bytes: &[u8]) -> Result<RawMesh, ReadError> {
    let text = String::from_utf8_lossy(bytes);
    let mut mesh = RawMesh::default();
    let mut lines = text.split('\n').enumerate().peekable();
    let mut logical = String::new();
    while let Some((idx, first)) = lines.next() {
        let line_no = line_number(idx);
        // Join continuation lines (trailing backslash) into one logical line.
        logical.clear();
        let mut cur = strip_cr(first);
        loop {
            match cur.strip_suffix('\\') {
                Some(head) => {
                    logical.push_str(head);
                    logical.push(' ');
                    match lines.next() {
                        Some((_, next)) => cur = strip_cr(next),
                        None => break,
                    }
                }
                None => {
                    logical.push_str(cur);
                    break;
                }
            }
        }
        let content = match logical.find('#') {
            Some(p) => &logical[..p],
            None => logical.as_str(),
        };
        let mut tokens = content.split_ascii_whitespace();
        let Some(keyword) = tokens.next() else {
            continue;
        };
        match keyword {
            "v" => {
                let mut p = [0.0f64; 3];
                for (k, c) in p.iter_mut().enumerate() {
                    let tok = tokens
                        .next()
                        .ok_or_else(|| syntax(line_no, format!("vertex has {k} coordinates, expected 3")))?;
                    *c = parse_coord(tok, line_no)?;
                }
                // Optional w, or color components: must still be numbers.
                for tok in tokens {
                    parse_coord(tok, line_no)?;
                }
                mesh.positions.push(p);
                mesh.vertex_lines.push(line_no);
            }
            "f" => {
                let nv = mesh.positions.len() as i64;
                let mut poly = Vec::new();
                for tok in tokens {
                    let first = tok.split('/').next().unwrap_or("");
                    let i: i64 = first
                        .parse()
                        .map_err(|_| syntax(line_no, format!("invalid face index `{tok}`")))?;
                    let resolved = if i > 0 {
                        i - 1
                    } else if i < 0 {
                        nv + i
                    } else {
                        -1
                    };
                    poly.push(resolved);
                }
                if poly.len() < 3 {
                    return Err(syntax(
                        line_no,
                        format!("face has {} vertices, at least 3 are needed", poly.len()),
                    ));
                }
                mesh.polygons.push(poly);
                mesh.polygon_lines.push(line_no);
            }
            _ => {}
        }
    }
    Ok(mesh)
}

/// 1-based line number from a 0-based line index, saturating at `u32::MAX`.
fn line_number(idx: usize) -> u32 {
    u32::try_from(idx.saturating_add(1)).unwrap_or(u32::MAX)
}

fn strip_cr(s: &str) -> &str {
    s.strip_suffix('\r').unwrap_or(s)
}

fn parse_coord(tok: &str, line: u32) -> Result<f64, ReadError> {
    tok.parse::<f64>()
        .map_err(|_| syntax(line, format!("invalid vertex coordinate `{tok}`")))
}

fn syntax(line: u32, message: String) -> ReadError {
    ReadError::Syntax { line, message }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn basic_forms() {
        let m = read_obj(b"v 0 0 0\nv 1 0 0 1\nv 0 1 0 0.5 0.5 0.5\nf 1/1 2//3 3/4/5\nf -3 -2 -1\n").unwrap();
        assert_eq!(m.polygons, vec![vec![0, 1, 2], vec![0, 1, 2]]);
        assert_eq!(m.vertex_lines, vec![1, 2, 3]);
        assert_eq!(m.polygon_lines, vec![4, 5]);
    }

    #[test]
    fn continuation_and_comments() {
        let m = read_obj(b"# c\nv 0 0 \\\n 0 # x\nv 1 0 0\nv 0 1 0\nf 1 2 \\\r\n3\n").unwrap();
        assert_eq!(m.positions.len(), 3);
        assert_eq!(m.vertex_lines, vec![2, 4, 5]);
        assert_eq!(m.polygons, vec![vec![0, 1, 2]]);
        assert_eq!(m.polygon_lines, vec![6]);
    }

    #[test]
    fn zero_index_and_errors() {
        let m = read_obj(b"v 0 0 0\nf 0 1 1\n").unwrap();
        assert_eq!(m.polygons[0][0], -1);
        let e = read_obj(b"v 0 0 0\nv 1 x 0\n").unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("`x`"), "{e}");
        let e = read_obj(b"v 0 0 0\n\nf 1 2\n").unwrap_err().to_string();
        assert!(e.contains("line 3"), "{e}");
        let e = read_obj(b"f 1 a/2 3\n").unwrap_err().to_string();
        assert!(e.contains("`a/2`"), "{e}");
        let e = read_obj(b"v 1 2\n").unwrap_err().to_string();
        assert!(e.contains("line 1"), "{e}");
    }

    #[test]
    fn nan_is_parsed() {
        let m = read_obj(b"v nan inf -inf\n").unwrap();
        assert!(m.positions[0][0].is_nan());
        assert_eq!(m.positions[0][1], f64::INFINITY);
    }
}
