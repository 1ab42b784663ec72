//! glTF 2.0 reader (`.glb`, and `.gltf` with embedded base64 or external buffers).
//!
//! The `gltf` crate parses and validates the JSON document; the buffer data is
//! resolved and every accessor is read here, with all offsets, strides and
//! counts checked against the actual buffer sizes (the crate's own accessor
//! readers can panic on inconsistent files).
//!
//! What is read: the node trees of the default scene (or of every scene in
//! order when there is no default scene, or every mesh untransformed when
//! there are no scenes), depth first in node order. Each node's world
//! transform is applied to its mesh's positions, and all primitives are
//! concatenated in that order (node order, then primitive order). Every
//! primitive's vertices are appended as they are: glTF files often split
//! vertices at UV seams, which validation later reports as duplicated
//! positions. `TRIANGLES`, `TRIANGLE_STRIP` and `TRIANGLE_FAN` primitives
//! give triangles (strips and fans are converted following the glTF spec;
//! strip triangles with a repeated index, the usual strip restarts, are
//! dropped); `POINTS` and `LINES*` primitives are skipped, and a file with
//! nothing else is an error. Non-indexed primitives use the indices `0..n`.
//! `vertex_lines` and `polygon_lines` are all 0.

use std::borrow::Cow;
use std::path::Path;

use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;

use crate::raw::{RawMesh, ReadError};

/// Upper bound on the number of vertices (and of triangles) a glTF file may
/// produce once instancing is expanded; larger files are reported as
/// unsupported instead of exhausting memory.
pub const MAX_GLTF_ELEMENTS: usize = 1 << 27;

/// Largest accessor without a buffer view (all zeros but its sparse entries):
/// such an accessor costs memory, not file bytes, so its bound is much lower.
pub const MAX_DATALESS_ELEMENTS: usize = 1 << 20;

/// Parses a `.glb` file or a `.gltf` file whose buffers are all embedded
/// (`data:` URIs). A `.gltf` with external buffer files needs
/// [`read_gltf_path`].
pub fn read_gltf(bytes: &[u8]) -> Result<RawMesh, ReadError> {
    read_impl(bytes, None)
}

/// Reads a `.gltf` or `.glb` file from disk; external buffer URIs are
/// resolved relative to the file's folder.
pub fn read_gltf_path(path: &Path) -> Result<RawMesh, ReadError> {
    let bytes = std::fs::read(path)?;
    let dir = path.parent().unwrap_or_else(|| Path::new("."));
    read_impl(&bytes, Some(dir))
}

/// Like [`read_gltf_path`] for bytes already read from a file in `base_dir`
/// (external buffer URIs are resolved relative to it), so a caller that
/// hashes the file's bytes parses exactly those bytes.
pub fn read_gltf_in_dir(bytes: &[u8], base_dir: &Path) -> Result<RawMesh, ReadError> {
    read_impl(bytes, Some(base_dir))
}

type Mat4 = [[f64; 4]; 4];

const IDENTITY: Mat4 = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, 0.0, 1.0],
];

fn read_impl(bytes: &[u8], base_dir: Option<&Path>) -> Result<RawMesh, ReadError> {
    check_glb_header(bytes)?;
    let gltf = parse_validated(bytes)?;
    let buffers = load_buffers(&gltf, base_dir)?;
    let doc = &gltf.document;

    // Meshes to emit, with their world transforms, in traversal order.
    let mut instances: Vec<(usize, Mat4)> = Vec::new();
    let n_nodes = doc.nodes().len();
    let scenes: Vec<gltf::Scene> = match doc.default_scene() {
        Some(s) => vec![s],
        None => doc.scenes().collect(),
    };
    if scenes.is_empty() {
        instances.extend(doc.meshes().map(|m| (m.index(), IDENTITY)));
    }
    for scene in &scenes {
        let mut seen = vec![false; n_nodes];
        // Explicit stack, children pushed in reverse: pre-order depth first.
        let mut stack: Vec<(gltf::Node, Mat4)> = scene.nodes().map(|n| (n, IDENTITY)).collect();
        stack.reverse();
        while let Some((node, parent)) = stack.pop() {
            let seen_flag = seen
                .get_mut(node.index())
                .ok_or_else(|| ReadError::Malformed(format!("node {} does not exist", node.index())))?;
            if *seen_flag {
                return Err(ReadError::Malformed(format!(
                    "node {} is reached twice in scene {} (a cycle, or a node with two parents)",
                    node.index(),
                    scene.index()
                )));
            }
            *seen_flag = true;
            let world = mul(&parent, &local_matrix(&node));
            if let Some(mesh) = node.mesh() {
                if instances.len() >= MAX_GLTF_ELEMENTS {
                    return Err(ReadError::Unsupported("too many mesh instances".into()));
                }
                instances.push((mesh.index(), world));
            }
            let children: Vec<gltf::Node> = node.children().collect();
            stack.extend(children.into_iter().rev().map(|c| (c, world)));
        }
    }

    let mut mesh = RawMesh::default();
    let mut skipped = 0usize;
    for (mesh_index, world) in instances {
        let Some(m) = doc.meshes().nth(mesh_index) else {
            return Err(ReadError::Malformed(format!("mesh {mesh_index} does not exist")));
        };
        for prim in m.primitives() {
            let ctx = format!("mesh {mesh_index} primitive {}", prim.index());
            let mode = prim.mode();
            if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
                skipped += 1;
                continue;
            }
            let pos_acc = prim
                .get(&gltf::Semantic::Positions)
                .ok_or_else(|| ReadError::Malformed(format!("{ctx}: no POSITION attribute")))?;
            if pos_acc.dimensions() != Dimensions::Vec3 {
                return Err(ReadError::Malformed(format!("{ctx}: POSITION is not a VEC3 accessor")));
            }
            let nv = pos_acc.count();
            if mesh.positions.len().saturating_add(nv) > MAX_GLTF_ELEMENTS {
                return Err(ReadError::Unsupported(format!(
                    "more than {MAX_GLTF_ELEMENTS} vertices"
                )));
            }
            let flat = read_accessor(&pos_acc, &buffers, &ctx)?;
            let indices: Vec<u64> = match prim.indices() {
                Some(acc) => {
                    if acc.dimensions() != Dimensions::Scalar
                        || !matches!(acc.data_type(), DataType::U8 | DataType::U16 | DataType::U32)
                    {
                        return Err(ReadError::Malformed(format!(
                            "{ctx}: indices are not unsigned integer scalars"
                        )));
                    }
                    // Integer components are exact in f64.
                    read_accessor(&acc, &buffers, &ctx)?
                        .into_iter()
                        .map(|v| v as u64)
                        .collect()
                }
                None => (0..nv as u64).collect(),
            };
            if let Some(&bad) = indices.iter().find(|&&i| i >= nv as u64) {
                return Err(ReadError::Malformed(format!(
                    "{ctx}: index {bad} is out of range ({nv} vertices)"
                )));
            }
            let tris = triangles(mode, &indices).map_err(|m| ReadError::Malformed(format!("{ctx}: {m}")))?;
            if mesh.polygons.len().saturating_add(tris.len()) > MAX_GLTF_ELEMENTS {
                return Err(ReadError::Unsupported(format!(
                    "more than {MAX_GLTF_ELEMENTS} triangles"
                )));
            }
            let base = mesh.positions.len() as i64;
            let identity = world == IDENTITY;
            for p in flat.chunks_exact(3) {
                let p = [p[0], p[1], p[2]];
                mesh.positions.push(if identity { p } else { transform(&world, p) });
                mesh.vertex_lines.push(0);
            }
            for t in tris {
                mesh.polygons.push(t.iter().map(|&i| base + i as i64).collect());
                mesh.polygon_lines.push(0);
            }
        }
    }
    if mesh.polygons.is_empty() {
        return Err(if skipped > 0 {
            ReadError::Unsupported(format!(
                "the glTF file has only point or line primitives ({skipped} skipped), no triangles"
            ))
        } else {
            ReadError::Malformed("the glTF file has no triangle primitives in its scene".into())
        });
    }
    Ok(mesh)
}

/// Parses and validates the document. The `gltf` crate's validation indexes
/// the POSITION accessor without a bounds check, so that index is checked
/// first; any other panic inside the crate is still caught and reported as a
/// malformed file.
fn parse_validated(bytes: &[u8]) -> Result<gltf::Gltf, ReadError> {
    let failed = |_| ReadError::Malformed("invalid glTF file (the glTF parser failed)".into());
    let invalid = |e: gltf::Error| ReadError::Malformed(format!("invalid glTF file: {e}"));
    let raw = std::panic::catch_unwind(|| gltf::Gltf::from_slice_without_validation(bytes))
        .map_err(failed)?
        .map_err(invalid)?;
    let root = raw.document.into_json();
    for (mi, m) in root.meshes.iter().enumerate() {
        for (pi, p) in m.primitives.iter().enumerate() {
            let pos = p
                .attributes
                .get(&gltf::json::validation::Checked::Valid(gltf::Semantic::Positions));
            if let Some(index) = pos {
                if index.value() >= root.accessors.len() {
                    return Err(ReadError::Malformed(format!(
                        "mesh {mi} primitive {pi}: POSITION accessor {} does not exist",
                        index.value()
                    )));
                }
            }
        }
    }
    let document = std::panic::catch_unwind(move || gltf::Document::from_json(root))
        .map_err(failed)?
        .map_err(invalid)?;
    Ok(gltf::Gltf {
        document,
        blob: raw.blob,
    })
}

/// Checks the 12-byte GLB header before the `gltf` crate sees it (a length
/// field below 12 would underflow there).
fn check_glb_header(bytes: &[u8]) -> Result<(), ReadError> {
    if !bytes.starts_with(b"glTF") {
        return Ok(());
    }
    let field = |i: usize| -> Option<u32> {
        let b: [u8; 4] = bytes.get(i..i + 4)?.try_into().ok()?;
        Some(u32::from_le_bytes(b))
    };
    let (Some(version), Some(length)) = (field(4), field(8)) else {
        return Err(ReadError::Malformed("GLB file ends inside its header".into()));
    };
    if version != 2 {
        return Err(ReadError::Unsupported(format!("GLB version {version} (only 2)")));
    }
    if length < 20 || length as usize > bytes.len() {
        return Err(ReadError::Malformed(format!(
            "GLB header gives a length of {length} bytes, the file has {}",
            bytes.len()
        )));
    }
    Ok(())
}

/// The data of every buffer, in buffer order.
fn load_buffers<'a>(gltf: &'a gltf::Gltf, base_dir: Option<&Path>) -> Result<Vec<Cow<'a, [u8]>>, ReadError> {
    let mut out = Vec::new();
    for buffer in gltf.document.buffers() {
        let i = buffer.index();
        let data: Cow<[u8]> = match buffer.source() {
            gltf::buffer::Source::Bin => match gltf.blob.as_deref() {
                Some(b) => Cow::Borrowed(b),
                None => {
                    return Err(ReadError::Malformed(format!(
                        "buffer {i} refers to a missing GLB binary chunk"
                    )));
                }
            },
            gltf::buffer::Source::Uri(uri) => {
                if let Some(rest) = uri.strip_prefix("data:") {
                    Cow::Owned(decode_data_uri(rest).map_err(|m| ReadError::Malformed(format!("buffer {i}: {m}")))?)
                } else {
                    let Some(dir) = base_dir else {
                        return Err(ReadError::Unsupported(format!(
                            "buffer {i} is the external file `{uri}`: read the .gltf file from its path"
                        )));
                    };
                    let rel = percent_decode(uri);
                    if rel.contains("://") || rel.starts_with('/') || rel.starts_with('\\') {
                        return Err(ReadError::Unsupported(format!(
                            "buffer {i}: URI `{uri}` is not a relative path"
                        )));
                    }
                    let path = dir.join(&rel);
                    let bytes = std::fs::read(&path).map_err(|e| {
                        ReadError::Io(std::io::Error::new(
                            e.kind(),
                            format!("buffer {i} `{}`: {e}", path.display()),
                        ))
                    })?;
                    Cow::Owned(bytes)
                }
            }
        };
        if data.len() < buffer.length() {
            return Err(ReadError::Malformed(format!(
                "buffer {i} has {} bytes, its byteLength is {}",
                data.len(),
                buffer.length()
            )));
        }
        out.push(data);
    }
    Ok(out)
}

/// Decodes the part of a data URI after `data:`; only base64 is supported.
fn decode_data_uri(rest: &str) -> Result<Vec<u8>, String> {
    let (meta, payload) = rest.split_once(',').ok_or("data URI without a comma")?;
    if !meta.ends_with(";base64") {
        return Err("data URI is not base64-encoded".into());
    }
    base64_decode(payload)
}

/// Standard base64 (RFC 4648) with optional padding; whitespace is ignored.
fn base64_decode(s: &str) -> Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(s.len() / 4 * 3 + 3);
    let mut acc: u32 = 0;
    let mut bits = 0u32;
    let mut padding = false;
    for (pos, c) in s.bytes().enumerate() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' => {
                padding = true;
                continue;
            }
            c if c.is_ascii_whitespace() => continue,
            _ => return Err(format!("invalid base64 character at offset {pos}")),
        };
        if padding {
            return Err("base64 data continues after padding".into());
        }
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    if bits >= 6 {
        return Err("truncated base64 data".into());
    }
    Ok(out)
}

/// Decodes `%XX` escapes in a URI (invalid escapes are kept as they are).
fn percent_decode(uri: &str) -> String {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let hex = std::str::from_utf8(&b[i + 1..i + 3])
                .ok()
                .and_then(|h| u8::from_str_radix(h, 16).ok());
            if let Some(v) = hex {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Reads an accessor as `count * components` f64 values (normalized integer
/// types are mapped to [0, 1] or [-1, 1]), with sparse substitution.
fn read_accessor(acc: &gltf::Accessor, buffers: &[Cow<[u8]>], ctx: &str) -> Result<Vec<f64>, ReadError> {
    let err = |m: String| ReadError::Malformed(format!("{ctx}: accessor {}: {m}", acc.index()));
    let dims = acc.dimensions().multiplicity();
    let ctype = acc.data_type();
    let csize = ctype.size();
    let elem = dims * csize;
    let count = acc.count();
    let normalized = acc.normalized();
    let mut out: Vec<f64>;
    match acc.view() {
        Some(view) => {
            let stride = view.stride().unwrap_or(elem);
            if stride < elem {
                return Err(err(format!(
                    "byteStride {stride} is smaller than an element ({elem} bytes)"
                )));
            }
            let data = view_slice(&view, buffers).ok_or_else(|| err("buffer view exceeds its buffer".into()))?;
            let need = if count == 0 {
                Some(0)
            } else {
                (count - 1)
                    .checked_mul(stride)
                    .and_then(|x| x.checked_add(elem))
                    .and_then(|x| x.checked_add(acc.offset()))
            };
            if need.is_none_or(|n| n > data.len()) {
                return Err(err(format!(
                    "{count} elements do not fit in the buffer view ({} bytes)",
                    data.len()
                )));
            }
            out = Vec::with_capacity(count * dims);
            for k in 0..count {
                let start = acc.offset() + k * stride;
                for c in 0..dims {
                    out.push(component(data, start + c * csize, ctype, normalized).ok_or_else(|| err("read".into()))?);
                }
            }
        }
        None => {
            // Zeros (plus sparse entries) cost memory without costing file bytes:
            // keep them far below MAX_GLTF_ELEMENTS.
            if count > MAX_DATALESS_ELEMENTS {
                return Err(ReadError::Unsupported(format!(
                    "{ctx}: accessor without a buffer view of {count} elements (at most {MAX_DATALESS_ELEMENTS})"
                )));
            }
            out = vec![0.0; count * dims];
        }
    }
    if let Some(sparse) = acc.sparse() {
        let n = sparse.count();
        let idx = sparse.indices();
        let ityp = match idx.index_type() {
            gltf::accessor::sparse::IndexType::U8 => DataType::U8,
            gltf::accessor::sparse::IndexType::U16 => DataType::U16,
            gltf::accessor::sparse::IndexType::U32 => DataType::U32,
        };
        let idata =
            view_slice(&idx.view(), buffers).ok_or_else(|| err("sparse index view exceeds its buffer".into()))?;
        let vals = sparse.values();
        let vdata =
            view_slice(&vals.view(), buffers).ok_or_else(|| err("sparse value view exceeds its buffer".into()))?;
        let ifits = n
            .checked_mul(ityp.size())
            .and_then(|x| x.checked_add(idx.offset()))
            .is_some_and(|x| x <= idata.len());
        let vfits = n
            .checked_mul(elem)
            .and_then(|x| x.checked_add(vals.offset()))
            .is_some_and(|x| x <= vdata.len());
        if !ifits || !vfits {
            return Err(err(format!("{n} sparse elements do not fit in their buffer views")));
        }
        for s in 0..n {
            let target = component(idata, idx.offset() + s * ityp.size(), ityp, false)
                .ok_or_else(|| err("read".into()))? as usize;
            if target >= count {
                return Err(err(format!("sparse index {target} is out of range ({count} elements)")));
            }
            for c in 0..dims {
                let v = component(vdata, vals.offset() + s * elem + c * csize, ctype, normalized)
                    .ok_or_else(|| err("read".into()))?;
                out[target * dims + c] = v;
            }
        }
    }
    Ok(out)
}

/// The bytes of a buffer view, if it lies inside its buffer.
fn view_slice<'b>(view: &gltf::buffer::View, buffers: &'b [Cow<[u8]>]) -> Option<&'b [u8]> {
    let data = buffers.get(view.buffer().index())?;
    let end = view.offset().checked_add(view.length())?;
    data.get(view.offset()..end)
}

/// One little-endian component at byte offset `at`.
fn component(data: &[u8], at: usize, ty: DataType, normalized: bool) -> Option<f64> {
    let bytes = data.get(at..at.checked_add(ty.size())?)?;
    Some(match ty {
        DataType::I8 => {
            let v = f64::from(bytes[0] as i8);
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        DataType::U8 => {
            let v = f64::from(bytes[0]);
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        DataType::I16 => {
            let v = f64::from(i16::from_le_bytes([bytes[0], bytes[1]]));
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        DataType::U16 => {
            let v = f64::from(u16::from_le_bytes([bytes[0], bytes[1]]));
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
        DataType::U32 => {
            let v = f64::from(u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]));
            if normalized {
                v / f64::from(u32::MAX)
            } else {
                v
            }
        }
        DataType::F32 => f64::from(f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]])),
    })
}

/// Triangles of a primitive from its index list, following the glTF spec.
fn triangles(mode: Mode, idx: &[u64]) -> Result<Vec<[u64; 3]>, String> {
    Ok(match mode {
        Mode::Triangles => {
            if idx.len() % 3 != 0 {
                return Err(format!("{} triangle indices is not a multiple of 3", idx.len()));
            }
            idx.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect()
        }
        Mode::TriangleStrip => (0..idx.len().saturating_sub(2))
            .map(|i| {
                if i % 2 == 0 {
                    [idx[i], idx[i + 1], idx[i + 2]]
                } else {
                    [idx[i], idx[i + 2], idx[i + 1]]
                }
            })
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .collect(),
        Mode::TriangleFan => (1..idx.len().saturating_sub(1))
            .map(|i| [idx[i], idx[i + 1], idx[0]])
            .collect(),
        _ => Vec::new(),
    })
}

/// A node's local transform in f64, column-major.
fn local_matrix(node: &gltf::Node) -> Mat4 {
    match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => matrix.map(|col| col.map(f64::from)),
        gltf::scene::Transform::Decomposed {
            translation: t,
            rotation: q,
            scale: s,
        } => {
            let [mut x, mut y, mut z, mut w] = q.map(f64::from);
            let norm = (x * x + y * y + z * z + w * w).sqrt();
            if norm > 0.0 && norm.is_finite() {
                x /= norm;
                y /= norm;
                z /= norm;
                w /= norm;
            }
            // Rotation matrix columns (R * S scales each column).
            let r = [
                [
                    1.0 - 2.0 * (y * y + z * z),
                    2.0 * (x * y + z * w),
                    2.0 * (x * z - y * w),
                ],
                [
                    2.0 * (x * y - z * w),
                    1.0 - 2.0 * (x * x + z * z),
                    2.0 * (y * z + x * w),
                ],
                [
                    2.0 * (x * z + y * w),
                    2.0 * (y * z - x * w),
                    1.0 - 2.0 * (x * x + y * y),
                ],
            ];
            let s = s.map(f64::from);
            let t = t.map(f64::from);
            [
                [r[0][0] * s[0], r[0][1] * s[0], r[0][2] * s[0], 0.0],
                [r[1][0] * s[1], r[1][1] * s[1], r[1][2] * s[1], 0.0],
                [r[2][0] * s[2], r[2][1] * s[2], r[2][2] * s[2], 0.0],
                [t[0], t[1], t[2], 1.0],
            ]
        }
    }
}

/// `a * b` for column-major matrices.
fn mul(a: &Mat4, b: &Mat4) -> Mat4 {
    let mut out = [[0.0; 4]; 4];
    for c in 0..4 {
        for r in 0..4 {
            out[c][r] = (0..4).map(|k| a[k][r] * b[c][k]).sum();
        }
    }
    out
}

/// Applies an affine column-major matrix to a point.
fn transform(m: &Mat4, p: [f64; 3]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for r in 0..3 {
        out[r] = m[0][r] * p[0] + m[1][r] * p[1] + m[2][r] * p[2] + m[3][r];
    }
    out
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn base64_roundtrip_known() {
        assert_eq!(base64_decode("aGVsbG8=").unwrap(), b"hello");
        assert_eq!(base64_decode("aGVsbG8").unwrap(), b"hello");
        assert_eq!(base64_decode("").unwrap(), b"");
        assert!(base64_decode("a").is_err());
        assert!(base64_decode("a*b=").is_err());
    }

    #[test]
    fn percent() {
        assert_eq!(percent_decode("a%20b.bin"), "a b.bin");
        assert_eq!(percent_decode("a%2"), "a%2");
        assert_eq!(percent_decode("%"), "%");
    }

    #[test]
    fn strip_and_fan() {
        let t = triangles(Mode::TriangleStrip, &[0, 1, 2, 3]).unwrap();
        assert_eq!(t, vec![[0, 1, 2], [1, 3, 2]]);
        let t = triangles(Mode::TriangleFan, &[0, 1, 2, 3]).unwrap();
        assert_eq!(t, vec![[1, 2, 0], [2, 3, 0]]);
    }

    #[test]
    fn bad_glb_header() {
        let mut b = b"glTF".to_vec();
        b.extend_from_slice(&2u32.to_le_bytes());
        b.extend_from_slice(&4u32.to_le_bytes());
        assert!(read_gltf(&b).is_err());
        assert!(read_gltf(b"glTF").is_err());
        assert!(read_gltf(b"{").is_err());
    }
}
