//! Singularities of a Directional `.rawfield` (an N-direction field per face).
//!
//! # Formula
//!
//! For an interior edge with faces `f` and `g` and shared edge direction `d`, the
//! discrete Levi-Civita transport from `f` to `g` unfolds `f` onto `g` about the
//! edge, so it preserves angles measured from `d`. Let `a_j` be the angle of
//! `f`'s vector `j` from `d` in `f`'s plane and `b_j` that of `g`'s vector `j` in
//! `g`'s plane (signed, counter-clockwise about each face's normal). The
//! *principal matching* picks the shift `m` minimising `|r_m|`, where
//! `r_m = (1/N) sum_j wrap(b_{j+m} - a_j)` and `wrap` maps to `(-pi, pi]`; the
//! effective rotation of the field across the dual edge `f -> g` is
//! `delta(f -> g) = r_m` (for a symmetric N-RoSy field, the smallest rotation
//! taking `f`'s vector set to `g`'s), and `delta(g -> f) = -delta(f -> g)`.
//!
//! Around an interior vertex `v` with faces `f_0 .. f_{d-1}` counter-clockwise and
//! angle defect `K_v = 2 pi - sum of corner angles`, unfolding the one-ring shows
//! that the field turns by `sum_i delta(f_i -> f_{i+1})` while the frame closes
//! with holonomy `K_v`, so
//!
//! `index_v = N (sum_i delta(f_i -> f_{i+1}) + K_v) / (2 pi)`,
//!
//! an integer up to round-off (checked to 1e-3); the cone index is
//! `k_v = 4 index_v / N` (cone curvature `index_v 2 pi / N`). A parallel field at a
//! cube corner (`K = pi/2`, all `delta = 0`) gives index 1 for `N = 4`; a radial
//! vector field at a flat vertex gives index 1 for `N = 1`. The indices sum to
//! `N chi` on a closed surface. Boundary vertices are skipped.

use std::f64::consts::{PI, TAU};

use incflat_mesh::{EdgeData, FaceData, FaceId, HalfedgeId, Idx, VertexId};

use super::{text_lines, trim_trailing_blank, ConeSource, Ctx, ImportError, ImportedCones, Location};
use discrete_geometry::vec3::{cross, dot, sub};

type V3 = [f64; 3];

fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

/// Maps an angle to `(-pi, pi]`.
fn wrap(a: f64) -> f64 {
    let r = a - TAU * (a / TAU).round();
    if r <= -PI {
        r + TAU
    } else {
        r
    }
}

/// A parsed field: `n` directions per face.
pub struct RawField {
    /// Number of directions.
    pub n: u32,
    /// Per face, its `n` vectors.
    pub vectors: Vec<Vec<V3>>,
    /// The 1-based line of each face.
    pub lines: Vec<usize>,
}

/// Parses a `.rawfield`: `N faceCount`, then `faceCount` lines of `3N` numbers.
pub fn parse_rawfield(bytes: &[u8]) -> Result<RawField, ImportError> {
    let lines = trim_trailing_blank(text_lines(bytes)?);
    let malformed = |ln: usize, text: &str, expected: String| ImportError::Malformed {
        at: Location::Line(ln),
        text: text.trim_end().to_string(),
        expected,
    };
    let Some(&(l0, header)) = lines.first() else {
        return Err(malformed(
            1,
            "",
            "expected a header `N faceCount`, the file is empty".into(),
        ));
    };
    let toks: Vec<&str> = header.split_whitespace().collect();
    let parsed = match toks.as_slice() {
        [a, b] => a.parse::<u32>().ok().zip(b.parse::<usize>().ok()),
        _ => None,
    };
    let Some((n, count)) = parsed.filter(|&(n, _)| (1..=64).contains(&n)) else {
        return Err(malformed(
            l0,
            header,
            "expected a header `N faceCount` with 1 <= N <= 64".into(),
        ));
    };
    let per = 3 * n as usize;
    // The header's count is untrusted: never allocate more than the file holds.
    let mut vectors = Vec::with_capacity(count.min(lines.len()));
    let mut face_lines = Vec::with_capacity(count.min(lines.len()));
    for &(ln, line) in &lines[1..] {
        let nums: Option<Vec<f64>> = line.split_whitespace().map(|t| t.parse::<f64>().ok()).collect();
        let nums = match nums {
            Some(v) if v.len() == per => v,
            _ => return Err(malformed(ln, line, format!("expected {per} numbers ({n} 3D vectors)"))),
        };
        if nums.iter().any(|x| !x.is_finite()) {
            return Err(ImportError::BadValue {
                at: Location::Line(ln),
                message: "field vectors must be finite".into(),
            });
        }
        vectors.push(nums.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect());
        face_lines.push(ln);
    }
    if vectors.len() != count {
        return Err(ImportError::WrongEntryCount {
            declared: count,
            found: vectors.len(),
        });
    }
    Ok(RawField {
        n,
        vectors,
        lines: face_lines,
    })
}

/// The signed (counter-clockwise about `normal`) angle of `u` from `d`.
fn angle_from(d: V3, u: V3, normal: V3) -> f64 {
    dot(cross(d, u), normal).atan2(dot(d, u))
}

/// Per-vertex field index (`None` for boundary vertices) of a field on the mesh's faces.
pub(super) fn vertex_indices(field: &RawField, ctx: &Ctx<'_>) -> Result<Vec<Option<i64>>, ImportError> {
    let mesh = ctx.mesh;
    let pos = ctx.positions;
    let n = field.n as usize;
    if field.vectors.len() != mesh.n_faces() {
        return Err(ImportError::FaceCountMismatch {
            expected: mesh.n_faces(),
            found: field.vectors.len(),
        });
    }
    // Unit normals; the field's vectors must have a non-zero in-plane part.
    let mut normals: FaceData<V3> = FaceData::from_elem([0.0; 3], mesh.n_faces());
    for f in mesh.face_ids() {
        let [a, b, c] = mesh.face_vertices(f).map(|v| pos[v]);
        let nn = cross(sub(b, a), sub(c, a));
        let l = norm(nn);
        if l <= 0.0 || !l.is_finite() {
            return Err(ImportError::BadValue {
                at: Location::Line(field.lines[f.idx()]),
                message: format!("face {} is degenerate", f.0),
            });
        }
        normals[f] = nn.map(|x| x / l);
        for (j, &u) in field.vectors[f.idx()].iter().enumerate() {
            let inplane = norm(cross(normals[f], u));
            if inplane <= 1e-12 * norm(u).max(f64::MIN_POSITIVE) || norm(u) == 0.0 {
                return Err(ImportError::BadValue {
                    at: Location::Line(field.lines[f.idx()]),
                    message: format!("vector {j} of face {} is zero or normal to the face", f.0),
                });
            }
        }
    }
    // Effective rotation across each interior edge, from the face of 2e to the face of 2e+1.
    let mut delta: EdgeData<f64> = EdgeData::from_elem(0.0, mesh.n_edges());
    let mut a = vec![0.0; n];
    let mut b = vec![0.0; n];
    for e in mesh.edges() {
        let (f, Some(g)) = mesh.edge_faces(e) else { continue };
        let [p, q] = mesh.edge_vertices(e);
        let d = sub(pos[q], pos[p]);
        for j in 0..n {
            a[j] = angle_from(d, field.vectors[f.idx()][j], normals[f]);
            b[j] = angle_from(d, field.vectors[g.idx()][j], normals[g]);
        }
        let mut best = f64::INFINITY;
        for m in 0..n {
            let r = (0..n).map(|j| wrap(b[(j + m) % n] - a[j])).sum::<f64>() / n as f64;
            if r.abs() < best.abs() {
                best = r;
            }
        }
        delta[e] = best;
    }
    let face_of = |h: HalfedgeId| -> Option<FaceId> { mesh.face(h) };
    let mut out = vec![None; mesh.n_vertices()];
    for v in mesh.vertices() {
        if mesh.is_boundary_vertex(v) {
            continue;
        }
        let mut turn = 0.0;
        let mut angle_sum = 0.0;
        for h in mesh.outgoing(v) {
            // Face f_i = face(h) = [v, tip(h), tip(h')], h' = twin(prev(h)) the next outgoing halfedge.
            let Some(f) = face_of(h) else { continue };
            let hn = mesh.prev(h).twin();
            let (e0, e1) = (sub(pos[mesh.tip(h)], pos[v]), sub(pos[mesh.tip(hn)], pos[v]));
            angle_sum += norm(cross(e0, e1)).atan2(dot(e0, e1));
            // Crossing the edge of hn from f to the next face.
            let e = hn.edge();
            let (f2e, _) = mesh.edge_faces(e);
            turn += if f2e == f { delta[e] } else { -delta[e] };
        }
        let k_v = TAU - angle_sum;
        let x = n as f64 * (turn + k_v) / TAU;
        let idx = x.round();
        if (x - idx).abs() > 1e-3 {
            return Err(ImportError::FieldIndex {
                at: Location::MeshVertex(v),
                value: x,
            });
        }
        out[v.idx()] = Some(idx as i64);
    }
    Ok(out)
}

/// Imports the singularities of a `.rawfield` as cones.
pub(super) fn import_rawfield(bytes: &[u8], ctx: &Ctx<'_>) -> Result<ImportedCones, ImportError> {
    let field = parse_rawfield(bytes)?;
    let indices = vertex_indices(&field, ctx)?;
    let n = i64::from(field.n);
    let mut input_of = vec![-1i64; ctx.mesh.n_vertices()];
    for (iv, &mv) in ctx.vertex_of_input.iter().enumerate().rev() {
        if let Some(slot) = input_of.get_mut(mv as usize) {
            *slot = iv as i64;
        }
    }
    let mut cones = Vec::new();
    for (vi, idx) in indices.iter().enumerate() {
        let Some(index) = *idx else { continue };
        if index == 0 {
            continue;
        }
        let v = VertexId::new(vi);
        let at = Location::MeshVertex(v);
        let vertex = input_of[vi];
        if (4 * index) % n != 0 {
            return Err(ImportError::NonIntegerIndex {
                at,
                vertex,
                index,
                n: field.n,
            });
        }
        let k = 4 * index / n;
        if k >= 4 {
            return Err(ImportError::NonPositiveConeAngle {
                at,
                vertex: vertex as u32,
                k,
            });
        }
        cones.push((v, k as i32));
    }
    let notes = vec![format!(
        "{} singularities of a {}-direction field (principal matching), as cones",
        cones.len(),
        field.n
    )];
    Ok(ImportedCones {
        cones,
        boundary_targets: Vec::new(),
        source: ConeSource::Rawfield,
        notes,
    })
}
