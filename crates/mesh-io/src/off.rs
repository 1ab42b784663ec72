//! Object File Format (OFF) reader, ASCII only.
//!
//! Layout: an optional header keyword (`OFF`, or a variant with prefixes
//! `ST`, `C`, `N` such as `COFF`, `NOFF`, `CNOFF`, `STOFF`), the counts
//! `nv nf [ne]` (on the header line or on the next line), `nv` vertex lines
//! `x y z [extras...]` and `nf` face lines `n i0 ... i(n-1) [color...]`.
//! The parser is line based: everything after the expected numbers of a
//! vertex or face line (normals, colors, texture coordinates) is skipped.
//! `#` starts a comment anywhere; blank lines are skipped. Indices are 0-based.

use crate::raw::{RawMesh, ReadError};

/// Parses an OFF file. Errors ([`ReadError::Syntax`]) name the line.
pub fn read_off(bytes: &[u8]) -> Result<RawMesh, ReadError> {
    let text = String::from_utf8_lossy(bytes);
    let mut lines = ContentLines::new(&text);
    let mut mesh = RawMesh::default();

    // Header and counts.
    let Some((line_no, mut tokens)) = lines.next_line() else {
        return Err(ReadError::Malformed("empty OFF file".into()));
    };
    let first = tokens.first().copied().unwrap_or("");
    let mut counts: Vec<&str> = if first.parse::<u64>().is_ok() {
        // Header keyword omitted: this line has the counts.
        std::mem::take(&mut tokens)
    } else {
        check_header(first, line_no)?;
        if tokens.get(1).is_some_and(|t| t.eq_ignore_ascii_case("BINARY")) {
            return Err(ReadError::Unsupported("binary OFF".into()));
        }
        tokens.split_off(1)
    };
    let mut counts_line = line_no;
    if counts.is_empty() {
        let Some((l, t)) = lines.next_line() else {
            return Err(syntax(line_no, "file ends before the counts line `nv nf ne`".into()));
        };
        counts = t;
        counts_line = l;
    }
    if counts.len() < 2 {
        return Err(syntax(counts_line, "expected the counts `nv nf [ne]`".into()));
    }
    let nv = parse_count(counts[0], counts_line)?;
    let nf = parse_count(counts[1], counts_line)?;
    if let Some(ne) = counts.get(2) {
        parse_count(ne, counts_line)?;
    }

    // Every vertex and face needs at least a few bytes: bound preallocation.
    let cap_bound = bytes.len() / 4;
    mesh.positions.reserve(nv.min(cap_bound));
    mesh.vertex_lines.reserve(nv.min(cap_bound));
    for k in 0..nv {
        let Some((l, t)) = lines.next_line() else {
            return Err(syntax(
                lines.last_line(),
                format!("file ends after {k} of {nv} vertices"),
            ));
        };
        if t.len() < 3 {
            return Err(syntax(l, format!("vertex {k} has {} coordinates, expected 3", t.len())));
        }
        let mut p = [0.0f64; 3];
        for (c, tok) in p.iter_mut().zip(&t) {
            *c = tok
                .parse()
                .map_err(|_| syntax(l, format!("invalid vertex coordinate `{tok}`")))?;
        }
        mesh.positions.push(p);
        mesh.vertex_lines.push(l);
    }

    mesh.polygons.reserve(nf.min(cap_bound));
    mesh.polygon_lines.reserve(nf.min(cap_bound));
    for k in 0..nf {
        let Some((l, t)) = lines.next_line() else {
            return Err(syntax(lines.last_line(), format!("file ends after {k} of {nf} faces")));
        };
        let n_tok = t.first().copied().unwrap_or("");
        let n: usize = n_tok
            .parse()
            .map_err(|_| syntax(l, format!("invalid face vertex count `{n_tok}`")))?;
        if n < 3 {
            return Err(syntax(l, format!("face has {n} vertices, at least 3 are needed")));
        }
        if t.len() - 1 < n {
            return Err(syntax(
                l,
                format!("face has {n} vertices but only {} indices", t.len() - 1),
            ));
        }
        let poly = t[1..=n]
            .iter()
            .map(|tok| {
                tok.parse::<i64>()
                    .map_err(|_| syntax(l, format!("invalid face index `{tok}`")))
            })
            .collect::<Result<Vec<_>, _>>()?;
        mesh.polygons.push(poly);
        mesh.polygon_lines.push(l);
    }
    Ok(mesh)
}

/// Accepts `OFF` with optional `ST`, `C`, `N` prefixes; rejects `4OFF`/`nOFF`.
fn check_header(tok: &str, line: u32) -> Result<(), ReadError> {
    let Some(mut prefix) = tok.strip_suffix("OFF") else {
        return Err(syntax(line, format!("expected an `OFF` header, found `{tok}`")));
    };
    for p in ["ST", "C", "N"] {
        prefix = prefix.strip_prefix(p).unwrap_or(prefix);
    }
    match prefix {
        "" => Ok(()),
        p if p.contains('4') || p.contains('n') => Err(ReadError::Unsupported(format!(
            "OFF variant `{tok}` (homogeneous or n-dimensional coordinates)"
        ))),
        _ => Err(syntax(line, format!("unknown OFF header `{tok}`"))),
    }
}

fn parse_count(tok: &str, line: u32) -> Result<usize, ReadError> {
    tok.parse::<usize>()
        .map_err(|_| syntax(line, format!("invalid count `{tok}`")))
}

fn syntax(line: u32, message: String) -> ReadError {
    ReadError::Syntax { line, message }
}

/// Iterates over non-empty lines with comments removed, with 1-based numbers.
struct ContentLines<'a> {
    inner: std::iter::Enumerate<std::str::Split<'a, char>>,
    last: u32,
}

impl<'a> ContentLines<'a> {
    fn new(text: &'a str) -> Self {
        ContentLines {
            inner: text.split('\n').enumerate(),
            last: 0,
        }
    }

    fn next_line(&mut self) -> Option<(u32, Vec<&'a str>)> {
        for (idx, line) in self.inner.by_ref() {
            let no = u32::try_from(idx.saturating_add(1)).unwrap_or(u32::MAX);
            self.last = no;
            let content = match line.find('#') {
                Some(p) => &line[..p],
                None => line,
            };
            let tokens: Vec<&str> = content.split_ascii_whitespace().collect();
            if !tokens.is_empty() {
                return Some((no, tokens));
            }
        }
        None
    }

    /// Number of the last line looked at (for "file ends early" messages).
    fn last_line(&self) -> u32 {
        self.last
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn header_variants() {
        let m = read_off(b"OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
        assert_eq!(m.polygons, vec![vec![0, 1, 2]]);
        let m = read_off(b"# c\nCOFF\n# c\n3 1 3\n0 0 0 255 0 0 255\n1 0 0 1 2 3 4\n0 1 0 1 1 1 1\n3 0 1 2 9 9 9\n")
            .unwrap();
        assert_eq!(m.vertex_lines, vec![5, 6, 7]);
        assert_eq!(m.polygon_lines, vec![8]);
        assert!(read_off(b"4OFF\n").is_err());
        assert!(read_off(b"OFF BINARY\n").is_err());
    }

    #[test]
    fn errors_name_lines() {
        let e = read_off(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1\n3 0 1 2\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 5"), "{e}");
        let e = read_off(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 6"), "{e}");
        let e = read_off(b"OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("1 of 2 faces"), "{e}");
        let e = read_off(b"OFF\n99999999999 2 0\n").unwrap_err().to_string();
        assert!(e.contains("0 of 99999999999 vertices"), "{e}");
    }
}
