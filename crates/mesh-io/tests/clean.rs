//! Validation and cleaning on small hand-made polygon soups.

#![allow(clippy::unwrap_used)] // tests may panic on broken fixtures

use mesh_io::{clean, CleanOptions, MeshError, RawMesh};

fn raw(positions: &[[f64; 3]], polys: &[&[i64]]) -> RawMesh {
    RawMesh {
        positions: positions.to_vec(),
        vertex_lines: (1..=positions.len() as u32).collect(),
        polygons: polys.iter().map(|p| p.to_vec()).collect(),
        polygon_lines: (0..polys.len() as u32).map(|i| 100 + i).collect(),
    }
}

const TET: [[f64; 3]; 4] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
const TET_F: [&[i64]; 4] = [&[0, 2, 1], &[0, 1, 3], &[1, 2, 3], &[0, 3, 2]];
/// Three triangles on the edge (0, 1) (the input line of face `f` is `100 + f`).
const FAN3: [[f64; 3]; 5] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [0.5, 1.0, 0.0],
    [0.5, -1.0, 0.0],
    [0.5, 0.0, 1.0],
];
const FAN3_F: [&[i64]; 3] = [&[0, 1, 2], &[1, 0, 3], &[0, 1, 4]];
/// Two triangles that share only vertex 0.
const BOWTIE: [[f64; 3]; 5] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [1.0, 1.0, 0.0],
    [-1.0, 0.0, 0.0],
    [-1.0, -1.0, 0.0],
];
const BOWTIE_F: [&[i64]; 2] = [&[0, 1, 2], &[0, 3, 4]];

fn codes(c: &mesh_io::Cleaned) -> Vec<(&'static str, usize)> {
    c.findings.iter().map(|f| (f.code, f.count)).collect()
}

#[test]
fn clean_tetrahedron_has_no_findings() {
    let c = clean(&raw(&TET, &TET_F), &CleanOptions::default()).unwrap();
    assert!(c.findings.is_empty(), "{:?}", c.findings);
    assert_eq!(c.faces, vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]);
    assert_eq!(c.input_vertex, vec![0, 1, 2, 3]);
    let t = c.mesh.component_topology();
    assert_eq!((t[0].euler_characteristic, t[0].genus), (2, 0));
}

#[test]
fn polygons_are_fan_triangulated_in_order() {
    let sq = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [2.0, 0.5, 0.0],
    ];
    let c = clean(&raw(&sq, &[&[0, 1, 2, 3], &[1, 4, 2]]), &CleanOptions::default()).unwrap();
    assert_eq!(c.faces, vec![[0, 1, 2], [0, 2, 3], [1, 4, 2]]);
    assert_eq!(c.input_face, vec![0, 0, 1]);
    assert_eq!(codes(&c), vec![("triangulated-polygons", 1)]);
    assert!(c.findings[0].examples[0].contains("line 100"));
}

#[test]
fn out_of_range_index_names_face_and_line() {
    let e = clean(&raw(&TET, &[&[0, 2, 1], &[0, 1, 7]]), &CleanOptions::default()).unwrap_err();
    assert_eq!(
        e,
        MeshError::IndexOutOfRange {
            polygon: 1,
            location: "line 101".into(),
            index: 7,
            n_vertices: 4
        }
    );
    let e = clean(&raw(&TET, &[&[-1, 2, 1]]), &CleanOptions::default()).unwrap_err();
    assert!(e.to_string().contains("vertex -1"), "{e}");
}

#[test]
fn empty_inputs_are_errors() {
    assert!(matches!(
        clean(&raw(&[], &[]), &CleanOptions::default()),
        Err(MeshError::Empty { .. })
    ));
    assert!(matches!(
        clean(&raw(&TET, &[]), &CleanOptions::default()),
        Err(MeshError::Empty { .. })
    ));
    assert!(matches!(
        clean(&raw(&TET, &[&[0, 0, 1], &[2, 2, 2]]), &CleanOptions::default()),
        Err(MeshError::NothingLeft { dropped: 2 })
    ));
}

#[test]
fn non_finite_used_vertex_is_an_error_unused_one_is_dropped() {
    let mut p = TET.to_vec();
    p[3][1] = f64::NAN;
    let e = clean(&raw(&p, &TET_F), &CleanOptions::default()).unwrap_err();
    match e {
        MeshError::NonFinite {
            vertex: 3, location, ..
        } => assert_eq!(location, "line 4"),
        other => panic!("{other:?}"),
    }
    p.push([f64::INFINITY, 0.0, 0.0]);
    p[3][1] = 0.0;
    let c = clean(&raw(&p, &TET_F), &CleanOptions::default()).unwrap();
    assert_eq!(codes(&c), vec![("unreferenced-vertices", 1)]);
    assert_eq!(c.vertex_of_input, vec![0, 1, 2, 3, u32::MAX]);
}

#[test]
fn zero_area_face_is_reported_or_an_error_naming_its_line() {
    // A tetrahedron plus a needle triangle of three collinear points hanging off it.
    let mut p = TET.to_vec();
    p.push([2.0, 0.0, 0.0]);
    p.push([3.0, 0.0, 0.0]);
    let mut f: Vec<&[i64]> = TET_F.to_vec();
    f.push(&[1, 4, 5]);
    let strict = CleanOptions {
        reject_zero_area: true,
        ..Default::default()
    };
    let e = clean(&raw(&p, &f), &strict).unwrap_err();
    assert!(matches!(e, MeshError::ZeroArea { polygon: 4, .. }), "{e:?}");
    assert!(e.to_string().contains("line 104"), "{e}");
    // By default it is reported and kept: a triangle with a collinear face
    // along its bottom side (the fixture dirty/zero_area_face.obj).
    let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, 1.0, 0.0]];
    let c = clean(
        &raw(&p, &[&[0, 1, 3], &[1, 2, 3], &[0, 2, 1]]),
        &CleanOptions::default(),
    )
    .unwrap();
    assert_eq!(codes(&c), vec![("zero-area-faces", 1)]);
    assert_eq!(c.findings[0].action, "reported");
    assert!(
        c.findings[0].examples[0].starts_with("face 2 (line 102) has area 0"),
        "{:?}",
        c.findings[0]
    );
    assert_eq!(c.faces.len(), 3, "the face is kept");
}

#[test]
fn duplicate_positions_are_reported_or_welded() {
    // Two triangles of a square, each with its own copy of the diagonal's vertices.
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    let r = raw(&p, &[&[0, 1, 2], &[3, 4, 5]]);
    // Strict: reported only, two components.
    let c = clean(&r, &STRICT).unwrap();
    assert_eq!(codes(&c), vec![("duplicate-positions", 2)]);
    assert_eq!(c.findings[0].action, "reported");
    assert_eq!(c.mesh.n_components(), 2);
    // By default the two boundary edges at the diagonal's positions are a
    // crack: zipped, as welding would.
    let z = clean(&r, &CleanOptions::default()).unwrap();
    assert_eq!(codes(&z), vec![("duplicate-positions", 2), ("cracks", 1)]);
    assert_eq!(z.findings[1].action, "zipped");
    assert!(
        z.findings[1].examples[0].contains("edge (2, 0) of face 0 (line 100) and edge (3, 4) of face 1 (line 101)"),
        "{:?}",
        z.findings[1]
    );
    assert_eq!(z.faces, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(z.vertex_of_input, vec![0, 1, 2, 0, 2, 3]);
    assert_eq!(z.mesh.n_components(), 1);
    let w = clean(
        &r,
        &CleanOptions {
            weld: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(w.findings[0].action, "welded");
    assert_eq!(w.positions.len(), 4);
    assert_eq!(w.faces, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(w.vertex_of_input, vec![0, 1, 2, 0, 2, 3]);
    assert_eq!(w.input_vertex, vec![0, 1, 2, 5]);
    assert_eq!(w.mesh.n_components(), 1);
}

#[test]
fn duplicates_that_only_touch_are_not_zipped() {
    // Two triangles meeting at one point, each with its own copy of it:
    // merging would make a non-manifold vertex, so they stay apart (only
    // --weld merges them, and repair splits the vertex again).
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [-1.0, -1.0, 0.0],
    ];
    let c = clean(&raw(&p, &[&[0, 1, 2], &[3, 4, 5]]), &CleanOptions::default()).unwrap();
    assert_eq!(codes(&c), vec![("duplicate-positions", 1)]);
    assert_eq!((c.positions.len(), c.mesh.n_components()), (6, 2));
    // Three sheets on one edge: a group of three boundary edges is no crack.
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.5, 1.0, 0.0],
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.5, -1.0, 0.0],
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.5, 0.0, 1.0],
    ];
    let c = clean(
        &raw(&p, &[&[0, 1, 2], &[4, 3, 5], &[6, 7, 8]]),
        &CleanOptions::default(),
    )
    .unwrap();
    assert_eq!(codes(&c), vec![("duplicate-positions", 4)]);
    assert_eq!(c.mesh.n_components(), 3);
}

#[test]
fn repeated_vertex_and_duplicate_faces_are_dropped() {
    let mut f: Vec<&[i64]> = TET_F.to_vec();
    f.insert(1, &[1, 1, 2]);
    f.push(&[1, 3, 2]); // same vertex set as face [1, 2, 3], opposite orientation
    let c = clean(&raw(&TET, &f), &CleanOptions::default()).unwrap();
    assert_eq!(codes(&c), vec![("repeated-vertex-faces", 1), ("duplicate-faces", 1)]);
    assert!(c.findings[0].examples[0].contains("line 101"), "{:?}", c.findings[0]);
    assert!(
        c.findings[1].examples[0].contains("face 5 (line 105) repeats face 3 (line 103)"),
        "{:?}",
        c.findings[1]
    );
    assert_eq!(c.input_face, vec![0, 2, 3, 4]);
}

#[test]
fn inconsistent_orientation_is_fixed_by_flipping_the_minority() {
    let f: Vec<&[i64]> = vec![&[0, 2, 1], &[0, 3, 1], &[1, 2, 3], &[0, 3, 2]];
    let c = clean(&raw(&TET, &f), &CleanOptions::default()).unwrap();
    assert_eq!(codes(&c), vec![("flipped-faces", 1)]);
    assert_eq!(c.faces[1], [0, 1, 3]);
    assert!(c.findings[0].examples[0].contains("face 1 (line 101)"));
}

#[test]
fn moebius_strip_is_not_orientable() {
    // A 5-segment Moebius band: vertices t_i, b_i, glued with a half twist.
    let n = 5usize;
    let mut p = Vec::new();
    for i in 0..n {
        let a = std::f64::consts::TAU * i as f64 / n as f64;
        let t = a / 2.0;
        for s in [-0.3, 0.3] {
            let r = 1.0 + s * t.cos();
            p.push([r * a.cos(), r * a.sin(), s * t.sin()]);
        }
    }
    let mut polys: Vec<Vec<i64>> = Vec::new();
    for i in 0..n {
        let (a0, a1) = (2 * i as i64, 2 * i as i64 + 1);
        let (b0, b1) = if i + 1 < n {
            (2 * (i + 1) as i64, 2 * (i + 1) as i64 + 1)
        } else {
            (1, 0)
        };
        polys.push(vec![a0, b0, b1]);
        polys.push(vec![a0, b1, a1]);
    }
    let refs: Vec<&[i64]> = polys.iter().map(|v| v.as_slice()).collect();
    let e = clean(&raw(&p, &refs), &STRICT).unwrap_err();
    assert!(matches!(e, MeshError::NonOrientable { .. }), "{e:?}");
    assert!(e.to_string().contains("not orientable"));
    // Repaired: cut along one edge across the strip (the breadth-first fronts
    // meet there), which leaves a disk: chi 0 -> 1, one boundary loop, and
    // the cut edge's two vertices doubled.
    let c = clean(&raw(&p, &refs), &CleanOptions::default()).unwrap();
    let t = c.mesh.component_topology();
    assert_eq!(t.len(), 1);
    assert_eq!((t[0].euler_characteristic, t[0].n_boundary_loops), (1, 1));
    assert_eq!(count(&c, "non-orientable"), 1);
    assert_eq!(count(&c, "non-manifold-vertices"), 2);
    assert_eq!(c.positions.len(), 2 * n + 2);
    // The copies come last and name their input vertex.
    assert_eq!(c.input_vertex.len(), 2 * n + 2);
    assert!(c.input_vertex[..2 * n]
        .iter()
        .enumerate()
        .all(|(i, &v)| v as usize == i));
    for v in 2 * n..2 * n + 2 {
        assert_eq!(c.positions[v], p[c.input_vertex[v] as usize]);
    }
}

const STRICT: CleanOptions = CleanOptions {
    weld: false,
    reject_zero_area: false,
    strict: true,
};

fn count(c: &mesh_io::Cleaned, code: &str) -> usize {
    c.findings.iter().find(|f| f.code == code).map_or(0, |f| f.count)
}

#[test]
fn non_manifold_edge_and_vertex_are_named() {
    let e = clean(&raw(&FAN3, &FAN3_F), &STRICT).unwrap_err();
    match &e {
        MeshError::NonManifoldEdge {
            a: 0,
            b: 1,
            triangles: 3,
            polygons,
            hint,
        } => assert_eq!((polygons.len(), hint.as_str()), (3, "")),
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("line 102"), "{e}");
    let e = clean(&raw(&BOWTIE, &BOWTIE_F), &STRICT).unwrap_err();
    assert!(matches!(e, MeshError::NonManifoldVertex { vertex: 0, .. }), "{e:?}");
    assert!(e.to_string().contains("line 1"), "{e}");
}

#[test]
fn non_manifold_edges_and_vertices_are_split() {
    // Three faces on edge (0, 1): faces 0 and 1 (opposite directions) stay
    // neighbours, face 2 keeps the edge as its own boundary, with its own
    // copies of vertices 0 and 1.
    let c = clean(&raw(&FAN3, &FAN3_F), &CleanOptions::default()).unwrap();
    assert_eq!(c.faces, vec![[0, 1, 2], [1, 0, 3], [5, 6, 4]]);
    assert_eq!(c.input_vertex, vec![0, 1, 2, 3, 4, 0, 1]);
    assert_eq!(c.mesh.n_components(), 2);
    assert_eq!(
        (count(&c, "non-manifold-edges"), count(&c, "non-manifold-vertices")),
        (1, 2)
    );
    let f = c.findings.iter().find(|f| f.code == "non-manifold-edges").unwrap();
    assert!(f.examples[0].contains("edge (0, 1) is shared by 3 faces") && f.examples[0].contains("line 102"));
    // A bowtie: two triangles that share only vertex 0 become two components.
    let c = clean(&raw(&BOWTIE, &BOWTIE_F), &CleanOptions::default()).unwrap();
    assert_eq!(c.faces, vec![[0, 1, 2], [5, 3, 4]]);
    assert_eq!(c.mesh.n_components(), 2);
    let f = c.findings.iter().find(|f| f.code == "non-manifold-vertices").unwrap();
    assert_eq!(f.examples, vec!["vertex 0 (line 1) split into 2 vertices".to_string()]);
}

#[test]
fn components_are_kept_and_marked() {
    let mut p = TET.to_vec();
    p.extend(TET.iter().map(|q| [q[0] + 5.0, q[1], q[2]]));
    let mut polys: Vec<Vec<i64>> = TET_F.iter().map(|f| f.to_vec()).collect();
    polys.extend(TET_F.iter().map(|f| f.iter().map(|v| v + 4).collect()));
    let refs: Vec<&[i64]> = polys.iter().map(|v| v.as_slice()).collect();
    let c = clean(&raw(&p, &refs), &CleanOptions::default()).unwrap();
    assert_eq!(c.mesh.n_components(), 2);
    assert_eq!(
        c.mesh.face_components().iter().map(|k| k.0).collect::<Vec<_>>(),
        vec![0, 0, 0, 0, 1, 1, 1, 1]
    );
}

#[test]
fn quads_around_a_valence_2_vertex_stay_manifold() {
    // Two quads that share the consecutive edges q-v and v-p (v has valence 2),
    // each listed from a corner that makes the first-corner fans of both use
    // the diagonal p-q: that gave the triangle (p, q, v) twice, with opposite
    // orientations. Now the second quad takes its other diagonal.
    let p = [
        [0.0, 0.0, 0.0],    // v
        [1.0, 0.0, 0.0],    // p
        [0.0, 1.0, 0.0],    // q
        [1.0, 1.0, 0.2],    // x
        [-0.2, -0.2, -1.0], // y
    ];
    let (v, pp, q, x, y) = (0, 1, 2, 3, 4);
    let c = clean(&raw(&p, &[&[pp, x, q, v], &[q, y, pp, v]]), &STRICT).unwrap();
    assert_eq!(c.faces.len(), 4);
    assert!(
        c.findings.iter().all(|f| f.code == "triangulated-polygons"),
        "{:?}",
        c.findings
    );
    let t = c.mesh.component_topology();
    assert_eq!((t.len(), t[0].n_edges, t[0].n_boundary_loops), (1, 8, 1));
    let pqv = c
        .faces
        .iter()
        .filter(|f| [pp, q, v].iter().all(|&w| f.contains(&(w as u32))))
        .count();
    assert!(pqv <= 1, "{:?}", c.faces);
    // A square split by the diagonal whose triangles have the larger smallest
    // angle: in the kite (0,0), (4,0), (5,5), (0,4) that is 1-3 (smallest
    // angles 45 deg against 33.7 deg for 0-2), whichever corner is listed first.
    let k = [[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [5.0, 5.0, 0.0], [0.0, 4.0, 0.0]];
    for poly in [[0, 1, 2, 3], [1, 2, 3, 0]] {
        let c = clean(&raw(&k, &[&poly]), &STRICT).unwrap();
        let diag: Vec<bool> = c.faces.iter().map(|f| f.contains(&1) && f.contains(&3)).collect();
        assert_eq!(diag, vec![true, true], "{poly:?}: {:?}", c.faces);
    }
}

#[test]
fn a_non_manifold_triangulation_diagonal_is_named_as_such() {
    // Both diagonals of the quad are edges of other faces already, so one of
    // them (0-2) ends up on three triangles: the message says that it is a
    // diagonal the triangulation added.
    let p = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.5, 0.5, 1.0],
        [0.5, 0.5, -1.0],
    ];
    let e = clean(&raw(&p, &[&[0, 1, 2, 3], &[0, 2, 4], &[2, 0, 5], &[1, 3, 4]]), &STRICT).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("shared by 4 triangles"), "{msg}");
    assert!(
        msg.contains("a diagonal that triangulating face 0 (line 100) added"),
        "{msg}"
    );
}

/// A mesh whose size or position the f64 stages and the f32 exports cannot
/// hold is invalid input naming the offending quantity; just inside the range
/// it cleans.
#[test]
fn meshes_out_of_the_representable_range_are_errors() {
    let faces: &[&[i64]] = &[&[0, 2, 1], &[0, 1, 3], &[0, 3, 2], &[1, 2, 3]];
    let scaled = |s: f64, offset: f64| -> Vec<[f64; 3]> { TET.iter().map(|p| p.map(|x| x * s + offset)).collect() };
    for (s, offset, what) in [
        (1e-31, 0.0, "bounding-box diagonal"),
        (1e31, 0.0, "bounding-box diagonal"),
        (1e200, 0.0, "bounding-box diagonal"),
        (1e28, 2e30, "largest coordinate"),
    ] {
        let e = clean(&raw(&scaled(s, offset), faces), &CleanOptions::default()).unwrap_err();
        assert!(
            matches!(e, MeshError::Extent { what: w, .. } if w == what),
            "scale {s}, offset {offset}: {e}"
        );
        let failure = incflat_stage::Failing::failure(&e);
        assert_eq!(failure, incflat_stage::Failure::InvalidInput);
        assert!(e.to_string().contains("rescale or move the mesh"), "{e}");
    }
    for (s, offset) in [(1e-29, 0.0), (1e29, 0.0), (1e26, 1e29)] {
        let c = clean(&raw(&scaled(s, offset), faces), &CleanOptions::default());
        assert!(c.is_ok(), "scale {s}, offset {offset}: {:?}", c.err());
    }
}
