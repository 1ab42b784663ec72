//! Validation and cleaning: from a [`RawMesh`] polygon soup to a
//! [`ManifoldMesh`] with a report of everything found and done.
//!
//! The steps, in order (each finding is recorded in [`Cleaned::findings`]):
//! 1. empty input is an error;
//! 2. every polygon index must lie in `0..#V` (error naming the polygon and its line);
//! 3. polygons are triangulated (`triangulated-polygons`): a quad along the
//!    diagonal whose two triangles have the larger smallest angle, a larger
//!    polygon as a fan from its first corner; but never along a diagonal that
//!    is already an edge of the input or of an earlier polygon's
//!    triangulation (two quads that share two consecutive edges, around a
//!    valence-2 vertex, would otherwise give one triangle twice, with opposite
//!    orientations): then from the next corner whose fan adds no existing edge;
//! 4. with `weld`, vertices at exactly equal positions are merged into the one
//!    with the smallest index (`duplicate-positions`, welded); without it they
//!    are reported, and (unless `strict`) merged only where two boundary edges
//!    at the same two positions close a crack (`cracks`, zipped; see
//!    [`crate::zip`]);
//! 5. triangles that repeat a vertex are dropped (`repeated-vertex-faces`);
//! 6. a triangle whose vertex set repeats an earlier one (either orientation)
//!    is dropped (`duplicate-faces`);
//! 7. vertices used by no remaining triangle are dropped (`unreferenced-vertices`),
//!    keeping the order of the others; [`Cleaned::input_vertex`] maps back;
//! 8. coordinates of used vertices must be finite (error naming the vertex and line);
//! 9. triangles with area at most `1e-12 * bbox_diagonal^2` are an error (their
//!    cotangent weights are infinite) naming the face and its line;
//! 10. faces are paired along their edges; an edge with more than two
//!     triangles is split (`non-manifold-edges`);
//! 11. orientation is made consistent per component by flipping the minority of
//!     faces (`flipped-faces`, fixed); a non-orientable component is cut where
//!     its orientation cannot agree (`non-orientable`);
//! 12. a vertex whose faces form several fans is split into one vertex per fan
//!     (`non-manifold-vertices`), the new vertices appended after the others.
//!
//! Steps 10-12 are [`crate::manifold`]; with [`CleanOptions::strict`] each of
//! their defects is instead an error naming the first offending edge or vertex.
//! Vertex and face order are kept: external cone files refer to input vertex
//! indices, and [`Cleaned::vertex_of_input`] translates them.

use incflat_mesh::{ManifoldMesh, TopologyError};

use crate::manifold::{make_manifold, Names, Repairs};
use crate::raw::RawMesh;

/// Options of validation and cleaning.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CleanOptions {
    /// Merge vertices with exactly equal positions.
    pub weld: bool,
    /// Reject zero-area triangles instead of reporting them (the stages
    /// mollify their intrinsic metric, so they parametrize; see
    /// `discrete_geometry::Geometry::mollified`). Not serialized when false,
    /// so artifacts of the default configuration do not change.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub reject_zero_area: bool,
    /// Reject a surface that is not an orientable 2-manifold (non-manifold
    /// edges or vertices, a non-orientable component) with an error naming the
    /// first offending element, instead of repairing it (see
    /// [`crate::manifold`]). Not serialized when false.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub strict: bool,
}

/// A finding of validation: what, how many, what was done, first examples.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Finding {
    /// Stable code (`duplicate-positions`, `flipped-faces`, ...).
    pub code: &'static str,
    /// `dropped`, `fixed`, `welded`, `reported` or `triangulated`.
    pub action: &'static str,
    /// How many elements.
    pub count: usize,
    /// Up to [`MAX_EXAMPLES`] messages naming elements.
    pub examples: Vec<String>,
}

/// Examples kept per finding.
pub const MAX_EXAMPLES: usize = 10;

/// Why an input mesh cannot be used. Every variant names the offending
/// element by its input index and, for text formats, its line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// No vertices or no faces.
    #[error("the mesh is empty ({vertices} vertices, {polygons} faces)")]
    Empty { vertices: usize, polygons: usize },
    /// Nothing is left after dropping degenerate faces.
    #[error("no valid face is left after dropping {dropped} faces that repeat a vertex")]
    NothingLeft { dropped: usize },
    /// A polygon index outside `0..#V`.
    #[error("face {polygon} ({location}) refers to vertex {index} (0-based), but the input has {n_vertices} vertices")]
    IndexOutOfRange {
        polygon: usize,
        location: String,
        index: i64,
        n_vertices: usize,
    },
    /// A used vertex with a NaN or infinite coordinate.
    #[error("vertex {vertex} ({location}) has a non-finite coordinate {value:?}")]
    NonFinite {
        vertex: usize,
        location: String,
        value: [f64; 3],
    },
    /// A mesh too large, too small or too far from the origin for the
    /// stages' f64 arithmetic (areas and cotangents take fourth powers of
    /// lengths) and the exports' f32 positions.
    #[error(
        "the mesh's {what} is {value:e}; it must lie within {MIN_EXTENT:e} to {MAX_EXTENT:e} (areas and angles in \
         f64, positions in the f32 exports): rescale or move the mesh"
    )]
    Extent { what: &'static str, value: f64 },
    /// A triangle of (numerically) zero area.
    #[error("face {polygon} ({location}) has zero area ({area:e}; vertices {vertices:?}){hint}")]
    ZeroArea {
        polygon: usize,
        location: String,
        area: f64,
        vertices: [u32; 3],
        hint: &'static str,
    },
    /// An edge shared by more than two triangles.
    #[error("edge ({a}, {b}) is non-manifold: it is shared by {triangles} triangles (of {}){hint}", polygons.join(", "))]
    NonManifoldEdge {
        a: u32,
        b: u32,
        /// How many triangles share it.
        triangles: usize,
        /// The input faces they come from.
        polygons: Vec<String>,
        /// Says when the edge is a diagonal that polygon triangulation added.
        hint: String,
    },
    /// A non-orientable component.
    #[error("the surface is not orientable (e.g. a Moebius strip): faces {p0} ({l0}) and {p1} ({l1}) cannot agree on edge ({a}, {b})")]
    NonOrientable {
        a: u32,
        b: u32,
        p0: usize,
        l0: String,
        p1: usize,
        l1: String,
    },
    /// A vertex whose faces form several fans.
    #[error("vertex {vertex} ({location}) is non-manifold: its faces form {fans} separate fans")]
    NonManifoldVertex { vertex: u32, location: String, fans: usize },
    /// A check that cannot fail did (a bug: please report it).
    #[error("internal error while building connectivity: {0}")]
    Internal(String),
    /// More elements than 32-bit indices allow.
    #[error("the mesh is too large: {0} elements exceed the 32-bit index range")]
    TooLarge(usize),
}

/// A cleaned, validated mesh.
#[derive(Clone, Debug)]
pub struct Cleaned {
    /// Vertex positions (len = #V).
    pub positions: Vec<[f64; 3]>,
    /// Triangles, consistently oriented (len = #F).
    pub faces: Vec<[u32; 3]>,
    /// Connectivity.
    pub mesh: ManifoldMesh,
    /// For each vertex, its input vertex (strictly increasing, except for the
    /// vertices split off by step 12, which come last).
    pub input_vertex: Vec<u32>,
    /// For each input vertex, its vertex or `u32::MAX` when dropped.
    pub vertex_of_input: Vec<u32>,
    /// For each triangle, its input polygon.
    pub input_face: Vec<u32>,
    /// Findings in a fixed order (only those with a non-zero count).
    pub findings: Vec<Finding>,
    /// Positions of the input vertices that are no vertex's `input_vertex`
    /// (dropped, or merged by welding), in input order; empty if any of them
    /// is not finite.
    pub other_input_positions: Vec<[f64; 3]>,
}

struct Report {
    findings: Vec<Finding>,
}

impl Report {
    fn add(&mut self, code: &'static str, action: &'static str, count: usize, examples: Vec<String>) {
        if count > 0 {
            self.findings.push(Finding {
                code,
                action,
                count,
                examples,
            });
        }
    }
}

fn examples(it: impl Iterator<Item = String>) -> Vec<String> {
    it.take(MAX_EXAMPLES).collect()
}

fn to_u32(n: usize) -> Result<u32, MeshError> {
    u32::try_from(n).map_err(|_| MeshError::TooLarge(n))
}

/// The smallest bounding-box diagonal accepted: the exports' f32 positions
/// (glTF) stay normal numbers, and the stages' fourth powers of lengths far
/// above f64's smallest.
pub const MIN_EXTENT: f64 = 1e-30;
/// The largest bounding-box diagonal and coordinate accepted (f32 positions
/// are finite; fourth powers of lengths stay below 1e120).
pub const MAX_EXTENT: f64 = 1e30;

/// Validates and cleans a raw mesh.
pub fn clean(raw: &RawMesh, opts: &CleanOptions) -> Result<Cleaned, MeshError> {
    let nv = raw.positions.len();
    if nv == 0 || raw.polygons.is_empty() {
        return Err(MeshError::Empty {
            vertices: nv,
            polygons: raw.polygons.len(),
        });
    }
    to_u32(nv)?;
    let mut report = Report { findings: Vec::new() };

    // 2-3. Range check and fan triangulation.
    let mut tris: Vec<[u32; 3]> = Vec::with_capacity(raw.polygons.len());
    let mut tri_poly: Vec<u32> = Vec::with_capacity(raw.polygons.len());
    let mut n_poly_split = 0usize;
    // The input's polygon edges and the diagonals added so far, built at the
    // first polygon with more than 3 sides.
    let mut polygon_edges: Option<std::collections::HashSet<(i64, i64)>> = None;
    let mut split_examples = Vec::new();
    for (pi, poly) in raw.polygons.iter().enumerate() {
        for &i in poly {
            if i < 0 || i as u64 >= nv as u64 {
                return Err(MeshError::IndexOutOfRange {
                    polygon: pi,
                    location: raw.polygon_location(pi),
                    index: i,
                    n_vertices: nv,
                });
            }
        }
        if poly.len() > 3 {
            n_poly_split += 1;
            if split_examples.len() < MAX_EXAMPLES {
                split_examples.push(format!(
                    "face {pi} ({}) has {} vertices",
                    raw.polygon_location(pi),
                    poly.len()
                ));
            }
        }
        let p = to_u32(pi)?;
        let n = poly.len();
        let apex = if n > 3 {
            let edges = polygon_edges.get_or_insert_with(|| undirected_polygon_edges(raw));
            let apex = triangulation_apex(poly, &raw.positions, edges);
            for k in 2..n - 1 {
                let (a, b) = (poly[apex], poly[(apex + k) % n]);
                edges.insert((a.min(b), a.max(b)));
            }
            apex
        } else {
            0
        };
        for k in 1..n.saturating_sub(1) {
            let (i, j) = ((apex + k) % n, (apex + k + 1) % n);
            tris.push([poly[apex] as u32, poly[i] as u32, poly[j] as u32]);
            tri_poly.push(p);
        }
    }
    to_u32(tris.len())?;
    report.add("triangulated-polygons", "triangulated", n_poly_split, split_examples);

    // 4. Exactly duplicated positions.
    let mut rep: Vec<u32> = (0..nv as u32).collect();
    let mut canon: Vec<u32> = (0..nv as u32).collect();
    let mut dup = vec![false; nv];
    {
        let mut order: Vec<u32> = (0..nv as u32).collect();
        let key = |i: u32| raw.positions[i as usize].map(|x| if x == 0.0 { 0u64 } else { x.to_bits() });
        order.sort_by(|&a, &b| key(a).cmp(&key(b)).then(a.cmp(&b)));
        let mut used = vec![false; nv];
        for t in &tris {
            for &v in t {
                used[v as usize] = true;
            }
        }
        let mut n_dup = 0usize;
        let mut ex = Vec::new();
        let mut g = 0;
        while g < order.len() {
            let mut e = g + 1;
            while e < order.len() && key(order[e]) == key(order[g]) {
                e += 1;
            }
            let group: Vec<u32> = order[g..e].iter().copied().filter(|&v| used[v as usize]).collect();
            if group.len() > 1 && raw.positions[group[0] as usize].iter().all(|x| x.is_finite()) {
                n_dup += group.len() - 1;
                for &v in &group {
                    canon[v as usize] = group[0];
                    dup[v as usize] = true;
                }
                if ex.len() < MAX_EXAMPLES {
                    let mut ids = group
                        .iter()
                        .take(8)
                        .map(|v| v.to_string())
                        .collect::<Vec<_>>()
                        .join(", ");
                    if group.len() > 8 {
                        ids += &format!(", ... ({} in all)", group.len());
                    }
                    ex.push(format!(
                        "vertices {ids} share position {:?}",
                        raw.positions[group[0] as usize]
                    ));
                }
                if opts.weld {
                    for &v in &group[1..] {
                        rep[v as usize] = group[0];
                    }
                }
            }
            g = e;
        }
        report.add(
            "duplicate-positions",
            if opts.weld { "welded" } else { "reported" },
            n_dup,
            ex,
        );
        if !opts.weld && !opts.strict && n_dup > 0 {
            let z = crate::zip::zip_cracks(&tris, &canon, &dup);
            rep = z.rep;
            let face = |f: usize| {
                let p = tri_poly[f] as usize;
                format!("face {p} ({})", raw.polygon_location(p))
            };
            report.add(
                "cracks",
                "zipped",
                z.pairs.len(),
                examples(z.pairs.iter().map(|(d1, f1, d2, f2)| {
                    format!(
                        "edge ({}, {}) of {} and edge ({}, {}) of {}",
                        d1[0],
                        d1[1],
                        face(*f1),
                        d2[0],
                        d2[1],
                        face(*f2)
                    )
                })),
            );
        }
        if rep.iter().enumerate().any(|(v, &r)| r as usize != v) {
            for t in &mut tris {
                for v in t.iter_mut() {
                    *v = rep[*v as usize];
                }
            }
        }
    }

    // 5. Triangles that repeat a vertex.
    let mut keep: Vec<bool> = tris
        .iter()
        .map(|t| t[0] != t[1] && t[1] != t[2] && t[2] != t[0])
        .collect();
    let n_rep = keep.iter().filter(|k| !**k).count();
    report.add(
        "repeated-vertex-faces",
        "dropped",
        n_rep,
        examples(
            tris.iter()
                .zip(&keep)
                .zip(&tri_poly)
                .filter(|((_, k), _)| !**k)
                .map(|((t, _), &p)| format!("face {p} ({}) uses vertices {t:?}", raw.polygon_location(p as usize))),
        ),
    );

    // 6. Duplicate triangles (same vertex set).
    {
        let mut order: Vec<u32> = (0..tris.len() as u32).filter(|&i| keep[i as usize]).collect();
        let skey = |i: u32| {
            let mut t = tris[i as usize];
            t.sort_unstable();
            t
        };
        order.sort_by(|&a, &b| skey(a).cmp(&skey(b)).then(a.cmp(&b)));
        let mut ex = Vec::new();
        let mut n_dup = 0usize;
        for w in 1..order.len() {
            if skey(order[w]) == skey(order[w - 1]) {
                // order is sorted by (key, index): the first of a run is kept.
                keep[order[w] as usize] = false;
                n_dup += 1;
                if ex.len() < MAX_EXAMPLES {
                    let (p, q) = (
                        tri_poly[order[w] as usize] as usize,
                        tri_poly[order[w - 1] as usize] as usize,
                    );
                    ex.push(format!(
                        "face {p} ({}) repeats face {q} ({})",
                        raw.polygon_location(p),
                        raw.polygon_location(q)
                    ));
                }
            }
        }
        report.add("duplicate-faces", "dropped", n_dup, ex);
    }
    let mut faces: Vec<[u32; 3]> = Vec::new();
    let mut input_face: Vec<u32> = Vec::new();
    for (i, t) in tris.iter().enumerate() {
        if keep[i] {
            faces.push(*t);
            input_face.push(tri_poly[i]);
        }
    }
    if faces.is_empty() {
        return Err(MeshError::NothingLeft { dropped: tris.len() });
    }

    // 7. Unreferenced vertices.
    let mut used = vec![false; nv];
    for t in &faces {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let mut vertex_of_input = vec![u32::MAX; nv];
    let mut input_vertex = Vec::new();
    for v in 0..nv {
        if used[v] {
            vertex_of_input[v] = input_vertex.len() as u32;
            input_vertex.push(v as u32);
        }
    }
    let n_unref = (0..nv).filter(|&v| !used[v] && rep[v] == v as u32).count();
    report.add(
        "unreferenced-vertices",
        "dropped",
        n_unref,
        examples(
            (0..nv)
                .filter(|&v| !used[v] && rep[v] == v as u32)
                .map(|v| format!("vertex {v} ({})", raw.vertex_location(v))),
        ),
    );
    for v in 0..nv {
        if rep[v] != v as u32 {
            vertex_of_input[v] = vertex_of_input[rep[v] as usize];
        }
    }
    for t in &mut faces {
        for v in t.iter_mut() {
            *v = vertex_of_input[*v as usize];
        }
    }
    let positions: Vec<[f64; 3]> = input_vertex.iter().map(|&v| raw.positions[v as usize]).collect();

    // 8. Finite coordinates.
    for (i, p) in positions.iter().enumerate() {
        if !p.iter().all(|x| x.is_finite()) {
            let v = input_vertex[i] as usize;
            return Err(MeshError::NonFinite {
                vertex: v,
                location: raw.vertex_location(v),
                value: *p,
            });
        }
    }

    // 9. Zero-area triangles.
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in &positions {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let diag2: f64 = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum();
    let extent = diag2.sqrt();
    if !(MIN_EXTENT..=MAX_EXTENT).contains(&extent) {
        return Err(MeshError::Extent {
            what: "bounding-box diagonal",
            value: extent,
        });
    }
    let farthest = lo.iter().chain(&hi).fold(0.0f64, |m, x| m.max(x.abs()));
    if farthest > MAX_EXTENT {
        return Err(MeshError::Extent {
            what: "largest coordinate",
            value: farthest,
        });
    }
    let tol = 1e-12 * diag2;
    let mut zero_area = Vec::new();
    for (fi, t) in faces.iter().enumerate() {
        let area = triangle_area(
            &positions[t[0] as usize],
            &positions[t[1] as usize],
            &positions[t[2] as usize],
        );
        if area <= tol {
            let p = input_face[fi] as usize;
            if opts.reject_zero_area {
                let has_dups = report.findings.iter().any(|f| f.code == "duplicate-positions") && !opts.weld;
                return Err(MeshError::ZeroArea {
                    polygon: p,
                    location: raw.polygon_location(p),
                    area,
                    vertices: t.map(|v| input_vertex[v as usize]),
                    hint: if has_dups {
                        "; the file has duplicated vertex positions: try --weld"
                    } else {
                        ""
                    },
                });
            }
            zero_area.push((p, area));
        }
    }
    report.add(
        "zero-area-faces",
        "reported",
        zero_area.len(),
        examples(
            zero_area
                .iter()
                .map(|&(p, area)| format!("face {p} ({}) has area {area:e}", raw.polygon_location(p))),
        ),
    );

    // 10-12. Edge pairs, orientation and vertex fans (repaired unless strict).
    let names = Names {
        input_face: &input_face,
        input_vertex: &input_vertex,
        raw,
    };
    let fixed = make_manifold(&mut faces, positions.len(), opts.strict, &names)?;
    report_repairs(&mut report, &fixed, &names);
    let mut positions = positions;
    for &v in &fixed.copies {
        positions.push(positions[v as usize]);
        input_vertex.push(input_vertex[v as usize]);
    }
    let mesh = ManifoldMesh::new(positions.len(), &faces).map_err(|e| match e {
        TopologyError::NonManifoldVertex { vertex, fans } if opts.strict => {
            let v = input_vertex[vertex.index()];
            MeshError::NonManifoldVertex {
                vertex: v,
                location: raw.vertex_location(v as usize),
                fans,
            }
        }
        // Everything else was excluded (or repaired) by the steps above.
        other => MeshError::Internal(other.to_string()),
    })?;

    // Kept only when every one is finite (an artifact holds no NaN; the export
    // then falls back to the mesh's own vertices).
    let mut other_input_positions: Vec<[f64; 3]> = (0..nv)
        .filter(|&i| {
            let v = vertex_of_input[i];
            v == u32::MAX || input_vertex[v as usize] as usize != i
        })
        .map(|i| raw.positions[i])
        .collect();
    if other_input_positions.iter().flatten().any(|x| !x.is_finite()) {
        other_input_positions.clear();
    }
    Ok(Cleaned {
        positions,
        faces,
        mesh,
        input_vertex,
        vertex_of_input,
        input_face,
        findings: report.findings,
        other_input_positions,
    })
}

/// Area of a 3D triangle.
pub fn triangle_area(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3]) -> f64 {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt()
}

/// The findings of [`make_manifold`], in a fixed order.
fn report_repairs(report: &mut Report, fixed: &Repairs, names: &Names<'_>) {
    report.add(
        "flipped-faces",
        "fixed",
        fixed.flipped.len(),
        examples(fixed.flipped.iter().map(|&f| format!("{} reversed", names.face(f)))),
    );
    report.add(
        "non-manifold-edges",
        "split",
        fixed.split_edges.len(),
        examples(fixed.split_edges.iter().map(|(a, b, fs)| {
            format!(
                "edge ({}, {}) is shared by {} faces ({})",
                names.input_vertex[*a as usize],
                names.input_vertex[*b as usize],
                fs.len(),
                fs.iter().take(4).map(|&f| names.face(f)).collect::<Vec<_>>().join(", ")
            )
        })),
    );
    report.add(
        "non-orientable",
        "cut",
        fixed.cut.len(),
        examples(fixed.cut.iter().map(|&(a, b, f, g)| {
            format!(
                "edge ({}, {}) between {} and {}",
                names.input_vertex[a as usize],
                names.input_vertex[b as usize],
                names.face(f),
                names.face(g)
            )
        })),
    );
    report.add(
        "non-manifold-vertices",
        "split",
        fixed.split_vertices.len(),
        examples(
            fixed
                .split_vertices
                .iter()
                .map(|&(v, n)| format!("{} split into {n} vertices", names.vertex(v))),
        ),
    );
    report.add(
        "tangled-faces",
        "detached",
        fixed.detached.len(),
        examples(
            fixed
                .detached
                .iter()
                .map(|&f| format!("{} detached from its neighbours", names.face(f))),
        ),
    );
}

/// Every polygon edge of the input, undirected.
fn undirected_polygon_edges(raw: &RawMesh) -> std::collections::HashSet<(i64, i64)> {
    let mut set = std::collections::HashSet::new();
    for poly in &raw.polygons {
        for k in 0..poly.len() {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            set.insert((a.min(b), a.max(b)));
        }
    }
    set
}

/// The corner a polygon with more than 3 sides is fanned from (see the
/// module docs, step 3).
fn triangulation_apex(poly: &[i64], positions: &[[f64; 3]], edges: &std::collections::HashSet<(i64, i64)>) -> usize {
    let n = poly.len();
    let is_edge = |a: i64, b: i64| edges.contains(&(a.min(b), a.max(b)));
    let fan_is_new = |apex: usize| (2..n - 1).all(|k| !is_edge(poly[apex], poly[(apex + k) % n]));
    let mut order: Vec<usize> = (0..n).collect();
    if n == 4 {
        let p = |k: usize| positions[poly[k] as usize];
        let quality = |apex: usize| {
            let (a, b, c, d) = (p(apex), p((apex + 1) % 4), p((apex + 2) % 4), p((apex + 3) % 4));
            min_angle(&a, &b, &c).min(min_angle(&a, &c, &d))
        };
        // Strictly better only: on a tie (or NaN) the first corner's diagonal.
        if quality(1) > quality(0) {
            order = vec![1, 0, 2, 3];
        }
    }
    order.into_iter().find(|&a| fan_is_new(a)).unwrap_or(0)
}

/// The smallest corner angle of a 3D triangle (radians; NaN when degenerate).
fn min_angle(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3]) -> f64 {
    let angle = |p: &[f64; 3], q: &[f64; 3], r: &[f64; 3]| {
        let u = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
        let v = [r[0] - p[0], r[1] - p[1], r[2] - p[2]];
        let dot = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
        let cross = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        (cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2])
            .sqrt()
            .atan2(dot)
    };
    angle(a, b, c).min(angle(b, c, a)).min(angle(c, a, b))
}
