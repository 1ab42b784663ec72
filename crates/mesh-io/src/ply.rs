//! Stanford PLY reader: `ascii`, `binary_little_endian` and
//! `binary_big_endian`, version 1.0.
//!
//! The header may declare any elements with scalar properties of any type
//! (`char uchar short ushort int uint float double` and the sized names
//! `int8 uint8 int16 uint16 int32 uint32 float32 float64`) and list
//! properties. The reader takes `x`, `y`, `z` of the `vertex` element (of any
//! numeric type) and the list property `vertex_indices` (or `vertex_index`)
//! of the `face` element; every other element and property is skipped.
//! A file with a `tristrips` element (list `vertex_indices`) instead of a
//! `face` element is read as triangle strips: each list is a sequence of
//! strips separated by the index `-1`, a strip `s0 s1 s2 s3 ...` gives the
//! triangles `(s0 s1 s2), (s2 s1 s3), (s2 s3 s4), ...` (every other one
//! reversed, so that all share the first one's orientation), and triangles
//! that repeat a vertex, which strips use to turn corners, are skipped. Every
//! triangle is a face of its own, located at its list's line.
//!
//! Robustness: every read is bounds-checked, and no buffer is sized from a
//! count in the file before that count has been checked against the bytes
//! that remain. Binary errors name the element and its index
//! (`vertex 12: file ends early`); ASCII errors name the line.

use crate::raw::{RawMesh, ReadError};

/// Parses a PLY file (ASCII or binary).
pub fn read_ply(bytes: &[u8]) -> Result<RawMesh, ReadError> {
    let header = parse_header(bytes)?;
    let data = bytes.get(header.data_start..).unwrap_or(&[]);
    let roles = Roles::find(&header.elements)?;
    let mut mesh = RawMesh::default();
    let mut src = match header.format {
        Format::Ascii => Source::Ascii(Ascii::new(data, header.lines)),
        Format::BinaryLe => Source::Binary(Binary {
            data,
            pos: 0,
            big_endian: false,
        }),
        Format::BinaryBe => Source::Binary(Binary {
            data,
            pos: 0,
            big_endian: true,
        }),
    };
    for (ei, el) in header.elements.iter().enumerate() {
        if el.props.is_empty() {
            continue; // no data at all, whatever the count
        }
        let role = if Some(ei) == roles.vertex {
            Role::Vertex
        } else if Some(ei) == roles.face {
            Role::Face
        } else {
            Role::Other
        };
        let min_row = el.min_row_size();
        let cap = usize::try_from(el.count)
            .unwrap_or(usize::MAX)
            .min(src.remaining() / min_row.max(1));
        match role {
            Role::Vertex => {
                mesh.positions.reserve(cap);
                mesh.vertex_lines.reserve(cap);
            }
            Role::Face => {
                mesh.polygons.reserve(cap);
                mesh.polygon_lines.reserve(cap);
            }
            Role::Other => {}
        }
        let mut k: u64 = 0;
        while k < el.count {
            let line = src.line();
            let mut pos = [0.0f64; 3];
            let mut poly: Vec<i64> = Vec::new();
            for (pi, prop) in el.props.iter().enumerate() {
                match prop.kind {
                    PropKind::Scalar(s) => {
                        let v = src.read(s, el, k)?;
                        if role == Role::Vertex {
                            for (c, &idx) in roles.xyz.iter().enumerate() {
                                if idx == pi {
                                    pos[c] = v;
                                }
                            }
                        }
                    }
                    PropKind::List { count, item } => {
                        let n = src.read(count, el, k)?;
                        let n = list_len(n).ok_or_else(|| src.error(el, k, format!("invalid list length {n}")))?;
                        let wanted = role == Role::Face && roles.face_list == pi;
                        if wanted {
                            if n < 3 && !roles.strips {
                                return Err(src.error(el, k, format!("face has {n} vertices, at least 3 are needed")));
                            }
                            if !src.can_hold(n, item.size()) {
                                return Err(src.error(el, k, "file ends early".into()));
                            }
                            poly.reserve_exact(n);
                            for _ in 0..n {
                                let v = src.read(item, el, k)?;
                                let i =
                                    to_index(v).ok_or_else(|| src.error(el, k, format!("invalid vertex index {v}")))?;
                                poly.push(i);
                            }
                        } else {
                            src.skip(n, item, el, k)?;
                        }
                    }
                }
            }
            match role {
                Role::Vertex => {
                    mesh.positions.push(pos);
                    mesh.vertex_lines.push(line);
                }
                Role::Face if roles.strips => {
                    for t in strip_triangles(&poly) {
                        mesh.polygons.push(t.to_vec());
                        mesh.polygon_lines.push(line);
                    }
                }
                Role::Face => {
                    mesh.polygons.push(poly);
                    mesh.polygon_lines.push(line);
                }
                Role::Other => {}
            }
            k += 1;
        }
    }
    Ok(mesh)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Ascii,
    BinaryLe,
    BinaryBe,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn from_name(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Clone, Copy, Debug)]
enum PropKind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Clone, Debug)]
struct Property {
    name: String,
    kind: PropKind,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: u64,
    props: Vec<Property>,
}

impl Element {
    /// Smallest number of bytes one binary row can take (lists may be empty).
    fn min_row_size(&self) -> usize {
        self.props
            .iter()
            .map(|p| match p.kind {
                PropKind::Scalar(s) => s.size(),
                PropKind::List { count, .. } => count.size(),
            })
            .sum()
    }
}

struct Header {
    format: Format,
    elements: Vec<Element>,
    /// Offset of the first data byte.
    data_start: usize,
    /// Number of header lines (the data starts on the next line).
    lines: u32,
}

fn parse_header(bytes: &[u8]) -> Result<Header, ReadError> {
    let mut pos = 0usize;
    let mut line_no: u32 = 0;
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        if pos >= bytes.len() {
            return Err(ReadError::Malformed("PLY header has no `end_header` line".into()));
        }
        let rest = &bytes[pos..];
        let (raw_line, next) = match rest.iter().position(|&b| b == b'\n') {
            Some(p) => (&rest[..p], pos + p + 1),
            None => (rest, bytes.len()),
        };
        pos = next;
        line_no = line_no.saturating_add(1);
        let line = String::from_utf8_lossy(raw_line);
        let line = line.trim_end_matches('\r');
        let mut tok = line.split_ascii_whitespace();
        let syntax = |message: String| ReadError::Syntax { line: line_no, message };
        if line_no == 1 {
            if line.trim() != "ply" {
                return Err(ReadError::Malformed("not a PLY file (no `ply` magic line)".into()));
            }
            continue;
        }
        let Some(keyword) = tok.next() else {
            continue;
        };
        match keyword {
            "format" => {
                let kind = tok.next().unwrap_or("");
                let version = tok.next().unwrap_or("");
                format = Some(match kind {
                    "ascii" => Format::Ascii,
                    "binary_little_endian" => Format::BinaryLe,
                    "binary_big_endian" => Format::BinaryBe,
                    _ => return Err(syntax(format!("unknown PLY format `{kind}`"))),
                });
                if version.parse::<f64>().ok() != Some(1.0) {
                    return Err(ReadError::Unsupported(format!("PLY version `{version}` (only 1.0)")));
                }
            }
            "comment" | "obj_info" => {}
            "element" => {
                let name = tok.next().ok_or_else(|| syntax("element without a name".into()))?;
                let count_tok = tok.next().unwrap_or("");
                let count = count_tok
                    .parse::<u64>()
                    .map_err(|_| syntax(format!("invalid element count `{count_tok}`")))?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    props: Vec::new(),
                });
            }
            "property" => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| syntax("property before any element".into()))?;
                let t = tok.next().unwrap_or("");
                let kind = if t == "list" {
                    let c = tok.next().unwrap_or("");
                    let i = tok.next().unwrap_or("");
                    let count = Scalar::from_name(c).ok_or_else(|| syntax(format!("unknown property type `{c}`")))?;
                    let item = Scalar::from_name(i).ok_or_else(|| syntax(format!("unknown property type `{i}`")))?;
                    if count.is_float() {
                        return Err(syntax(format!("list count type `{c}` is not an integer type")));
                    }
                    PropKind::List { count, item }
                } else {
                    PropKind::Scalar(
                        Scalar::from_name(t).ok_or_else(|| syntax(format!("unknown property type `{t}`")))?,
                    )
                };
                let name = tok.next().ok_or_else(|| syntax("property without a name".into()))?;
                el.props.push(Property {
                    name: name.to_string(),
                    kind,
                });
            }
            "end_header" => break,
            other => return Err(syntax(format!("unknown PLY header keyword `{other}`"))),
        }
    }
    let format = format.ok_or_else(|| ReadError::Malformed("PLY header has no `format` line".into()))?;
    Ok(Header {
        format,
        elements,
        data_start: pos,
        lines: line_no,
    })
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Role {
    Vertex,
    Face,
    Other,
}

/// Which elements and properties hold the mesh.
struct Roles {
    vertex: Option<usize>,
    xyz: [usize; 3],
    face: Option<usize>,
    face_list: usize,
    /// The face element is `tristrips`.
    strips: bool,
}

impl Roles {
    fn find(elements: &[Element]) -> Result<Roles, ReadError> {
        let unique = |name: &str| -> Result<Option<usize>, ReadError> {
            let mut it = elements
                .iter()
                .enumerate()
                .filter(|(_, e)| e.name == name)
                .map(|(i, _)| i);
            let first = it.next();
            if it.next().is_some() {
                return Err(ReadError::Malformed(format!(
                    "PLY header declares the `{name}` element twice"
                )));
            }
            Ok(first)
        };
        let vertex = unique("vertex")?;
        let face = unique("face")?;
        let Some(vi) = vertex else {
            return Err(ReadError::Malformed("PLY file has no `vertex` element".into()));
        };
        let strips = unique("tristrips")?;
        let (fi, strips) = match (face, strips) {
            (Some(fi), _) => (fi, false),
            (None, Some(si)) => (si, true),
            (None, None) => {
                return Err(ReadError::Unsupported(
                    "PLY file has no `face` element (a point cloud?)".into(),
                ))
            }
        };
        let mut xyz = [0usize; 3];
        for (c, name) in ["x", "y", "z"].iter().enumerate() {
            let Some((pi, p)) = elements[vi].props.iter().enumerate().find(|(_, p)| p.name == *name) else {
                return Err(ReadError::Malformed(format!(
                    "PLY vertex element has no `{name}` property"
                )));
            };
            if matches!(p.kind, PropKind::List { .. }) {
                return Err(ReadError::Unsupported(format!(
                    "PLY vertex property `{name}` is a list"
                )));
            }
            xyz[c] = pi;
        }
        let Some((face_list, p)) = elements[fi]
            .props
            .iter()
            .enumerate()
            .find(|(_, p)| p.name == "vertex_indices" || p.name == "vertex_index")
        else {
            return Err(ReadError::Malformed(format!(
                "PLY {} element has no `vertex_indices` (or `vertex_index`) property",
                elements[fi].name
            )));
        };
        if let PropKind::Scalar(_) = p.kind {
            return Err(ReadError::Malformed(format!(
                "PLY {} property `{}` is not a list",
                elements[fi].name, p.name
            )));
        }
        Ok(Roles {
            vertex,
            xyz,
            face: Some(fi),
            face_list,
            strips,
        })
    }
}

/// The triangles of a `tristrips` list (see the module docs).
fn strip_triangles(list: &[i64]) -> Vec<[i64; 3]> {
    let mut out = Vec::new();
    for strip in list.split(|&i| i == -1) {
        for (k, w) in strip.windows(3).enumerate() {
            let t = if k % 2 == 0 {
                [w[0], w[1], w[2]]
            } else {
                [w[1], w[0], w[2]]
            };
            if t[0] != t[1] && t[1] != t[2] && t[2] != t[0] {
                out.push(t);
            }
        }
    }
    out
}

/// A list length read as f64: a non-negative integer.
fn list_len(v: f64) -> Option<usize> {
    if v >= 0.0 && v.fract() == 0.0 && v <= (u32::MAX as f64) {
        Some(v as usize)
    } else {
        None
    }
}

/// A vertex index read as f64: an integer (range is checked by validation).
fn to_index(v: f64) -> Option<i64> {
    if v.is_finite() && v.fract() == 0.0 && v.abs() <= 9.0e15 {
        Some(v as i64)
    } else {
        None
    }
}

enum Source<'a> {
    Ascii(Ascii<'a>),
    Binary(Binary<'a>),
}

impl Source<'_> {
    fn line(&mut self) -> u32 {
        match self {
            Source::Ascii(a) => a.peek_line(),
            Source::Binary(_) => 0,
        }
    }

    fn remaining(&self) -> usize {
        match self {
            // One token takes at least two bytes (value and separator).
            Source::Ascii(a) => a.remaining() / 2 + 1,
            Source::Binary(b) => b.data.len().saturating_sub(b.pos),
        }
    }

    /// Whether `n` items of `size` bytes can still be in the file.
    fn can_hold(&self, n: usize, size: usize) -> bool {
        match self {
            Source::Ascii(a) => n <= a.remaining() / 2 + 1,
            Source::Binary(b) => n
                .checked_mul(size)
                .is_some_and(|need| need <= b.data.len().saturating_sub(b.pos)),
        }
    }

    fn error(&self, el: &Element, k: u64, message: String) -> ReadError {
        match self {
            Source::Ascii(a) => ReadError::Syntax {
                line: a.last_line,
                message: format!("{} {k}: {message}", el.name),
            },
            Source::Binary(_) => ReadError::Malformed(format!("{} {k}: {message}", el.name)),
        }
    }

    fn read(&mut self, s: Scalar, el: &Element, k: u64) -> Result<f64, ReadError> {
        match self {
            Source::Ascii(a) => {
                let Some(tok) = a.next_token() else {
                    return Err(ReadError::Syntax {
                        line: a.last_line,
                        message: format!("{} {k}: file ends early", el.name),
                    });
                };
                let v = if s.is_float() {
                    tok.parse::<f64>().ok()
                } else {
                    tok.parse::<i64>().ok().map(|i| i as f64)
                };
                v.ok_or_else(|| ReadError::Syntax {
                    line: a.last_line,
                    message: format!("{} {k}: invalid {} value `{tok}`", el.name, type_name(s)),
                })
            }
            Source::Binary(b) => b
                .read(s)
                .ok_or_else(|| ReadError::Malformed(format!("{} {k}: file ends early", el.name))),
        }
    }

    fn skip(&mut self, n: usize, item: Scalar, el: &Element, k: u64) -> Result<(), ReadError> {
        match self {
            Source::Ascii(_) => {
                for _ in 0..n {
                    self.read(item, el, k)?;
                }
                Ok(())
            }
            Source::Binary(b) => {
                let end = n.checked_mul(item.size()).and_then(|len| b.pos.checked_add(len));
                match end {
                    Some(end) if end <= b.data.len() => {
                        b.pos = end;
                        Ok(())
                    }
                    _ => Err(ReadError::Malformed(format!("{} {k}: file ends early", el.name))),
                }
            }
        }
    }
}

fn type_name(s: Scalar) -> &'static str {
    match s {
        Scalar::I8 => "int8",
        Scalar::U8 => "uint8",
        Scalar::I16 => "int16",
        Scalar::U16 => "uint16",
        Scalar::I32 => "int32",
        Scalar::U32 => "uint32",
        Scalar::F32 => "float32",
        Scalar::F64 => "float64",
    }
}

struct Binary<'a> {
    data: &'a [u8],
    pos: usize,
    big_endian: bool,
}

impl Binary<'_> {
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let end = self.pos.checked_add(N)?;
        let slice = self.data.get(self.pos..end)?;
        let mut out = [0u8; N];
        out.copy_from_slice(slice);
        if self.big_endian {
            out.reverse();
        }
        self.pos = end;
        Some(out)
    }

    /// Reads one value (bytes put in little-endian order by `take`).
    fn read(&mut self, s: Scalar) -> Option<f64> {
        Some(match s {
            Scalar::I8 => f64::from(i8::from_le_bytes(self.take::<1>()?)),
            Scalar::U8 => f64::from(u8::from_le_bytes(self.take::<1>()?)),
            Scalar::I16 => f64::from(i16::from_le_bytes(self.take::<2>()?)),
            Scalar::U16 => f64::from(u16::from_le_bytes(self.take::<2>()?)),
            Scalar::I32 => f64::from(i32::from_le_bytes(self.take::<4>()?)),
            Scalar::U32 => f64::from(u32::from_le_bytes(self.take::<4>()?)),
            Scalar::F32 => f64::from(f32::from_le_bytes(self.take::<4>()?)),
            Scalar::F64 => f64::from_le_bytes(self.take::<8>()?),
        })
    }
}

/// Whitespace-separated tokens of the ASCII body, with line numbers.
struct Ascii<'a> {
    data: &'a [u8],
    pos: usize,
    /// Line of the byte at `pos`.
    line: u32,
    /// Line of the last token returned (or of the end of the file).
    last_line: u32,
}

impl<'a> Ascii<'a> {
    fn new(data: &'a [u8], header_lines: u32) -> Self {
        let line = header_lines.saturating_add(1);
        Ascii {
            data,
            pos: 0,
            line,
            last_line: line,
        }
    }

    fn remaining(&self) -> usize {
        self.data.len().saturating_sub(self.pos)
    }

    fn skip_space(&mut self) {
        while let Some(&b) = self.data.get(self.pos) {
            if b == b'\n' {
                self.line = self.line.saturating_add(1);
            } else if !b.is_ascii_whitespace() {
                break;
            }
            self.pos += 1;
        }
    }

    /// Line of the next token.
    fn peek_line(&mut self) -> u32 {
        self.skip_space();
        self.line
    }

    fn next_token(&mut self) -> Option<&'a str> {
        self.skip_space();
        let start = self.pos;
        while self.data.get(self.pos).is_some_and(|b| !b.is_ascii_whitespace()) {
            self.pos += 1;
        }
        self.last_line = self.line;
        if start == self.pos {
            return None;
        }
        // Non-UTF-8 bytes make the token invalid; report it as such.
        Some(std::str::from_utf8(&self.data[start..self.pos]).unwrap_or("<invalid UTF-8>"))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    const HEAD: &str =
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n";

    #[test]
    fn ascii_basic() {
        let s = format!(
            "{HEAD}element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"
        );
        let m = read_ply(s.as_bytes()).unwrap();
        assert_eq!(m.polygons, vec![vec![0, 1, 2]]);
        assert_eq!(m.vertex_lines, vec![10, 11, 12]);
        assert_eq!(m.polygon_lines, vec![13]);
    }

    #[test]
    fn ascii_errors() {
        let s = format!(
            "{HEAD}element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 x\n"
        );
        let e = read_ply(s.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("line 13") && e.contains("`x`"), "{e}");
        let s = format!(
            "{HEAD}element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n"
        );
        let e = read_ply(s.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("face 0: file ends early"), "{e}");
        // Triangle strips: 0 1 2 3 is (0 1 2), (2 1 3); -1 restarts; the
        // repeated 3 3 turns a corner without a triangle.
        let s = "ply\nformat ascii 1.0\nelement vertex 6\nproperty float x\nproperty float y\nproperty float z\n\
                 element tristrips 1\nproperty list int int vertex_indices\nend_header\n\
                 0 0 0\n1 0 0\n0 1 0\n1 1 0\n2 0 0\n2 1 0\n9 0 1 2 3 -1 3 4 5 5\n";
        let m = read_ply(s.as_bytes()).unwrap();
        assert_eq!(m.polygons, vec![vec![0, 1, 2], vec![2, 1, 3], vec![3, 4, 5]]);
        assert_eq!(m.polygon_lines, vec![16, 16, 16]);
        // The parity counts from the strip's start, skipped triangles included.
        assert_eq!(
            strip_triangles(&[0, 1, 2, 3, 4, 4, 5, 6]),
            vec![[0, 1, 2], [2, 1, 3], [2, 3, 4], [5, 4, 6]]
        );
    }

    #[test]
    fn binary_huge_counts_do_not_allocate() {
        let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty double x\nproperty double y\nproperty double z\nelement face 4000000000\nproperty list uint int vertex_indices\nend_header\n".to_vec();
        b.extend_from_slice(&[0u8; 30]);
        let e = read_ply(&b).unwrap_err().to_string();
        assert!(e.contains("vertex 1: file ends early"), "{e}");
        let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty double x\nproperty double y\nproperty double z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n".to_vec();
        b.extend_from_slice(&u32::MAX.to_le_bytes());
        let e = read_ply(&b).unwrap_err().to_string();
        assert!(e.contains("face 0: file ends early"), "{e}");
    }
}
