//! Import of external cones: the shared samples, the cube fixture and every error.

#![allow(clippy::unwrap_used)] // a test: panics are failures

use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::path::{Path, PathBuf};

use cone_round::import::{cones_to_json, detect_source, import_cones, ConeSource, ImportError, ImportedCones};
use incflat_mesh::{VertexData, VertexId};
use mesh_io::{CleanOptions, Cleaned};

const SHARED: &str = "/work/shared/external-cones";

fn clean_path(path: &Path) -> Cleaned {
    let read = mesh_io::input::read_path(path).unwrap();
    mesh_io::clean(&read.raw, &CleanOptions::default()).unwrap()
}

fn fixture(file: &str) -> Cleaned {
    clean_path(&incflat_testkit::fixtures_dir().join(file))
}

fn fixtures_root() -> PathBuf {
    incflat_testkit::fixtures_dir().join("..")
}

fn obj(text: &str) -> Cleaned {
    let raw = mesh_io::obj::read_obj(text.as_bytes()).unwrap();
    mesh_io::clean(&raw, &CleanOptions::default()).unwrap()
}

fn run(bytes: &[u8], source: ConeSource, c: &Cleaned) -> Result<ImportedCones, ImportError> {
    let pos = VertexData::from_vec(c.positions.clone());
    import_cones(bytes, source, &c.mesh, &pos, &c.vertex_of_input)
}

fn shared(file: &str) -> Option<PathBuf> {
    let p = Path::new(SHARED).join(file);
    if p.exists() {
        Some(p)
    } else {
        println!("skipping: {} is missing", p.display());
        None
    }
}

fn err(r: Result<ImportedCones, ImportError>) -> (ImportError, String) {
    let e = r.expect_err("expected an import error");
    let msg = e.to_string();
    (e, msg)
}

/// Cones as (input vertex, k), sorted.
fn input_cones(imp: &ImportedCones, c: &Cleaned) -> Vec<(u32, i32)> {
    let mut v: Vec<(u32, i32)> = imp.cones.iter().map(|&(v, k)| (c.input_vertex[v.index()], k)).collect();
    v.sort_unstable();
    v
}

const TETRA: &str = "v 1 1 1\nv 1 -1 -1\nv -1 1 -1\nv -1 -1 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n";
/// The tetrahedron with an unused fifth vertex (dropped by cleaning).
const TETRA_EXTRA: &str = "v 1 1 1\nv 1 -1 -1\nv -1 1 -1\nv -1 -1 1\nv 5 5 5\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n";

// ---------------------------------------------------------------- detection

#[test]
fn detects_sources_by_file_name() {
    assert_eq!(detect_source("a/b/cube.cones.json"), Some(ConeSource::Json));
    assert_eq!(detect_source("aircraft_Th_hat"), Some(ConeSource::ThHat));
    assert_eq!(detect_source("/x/y/Th_hat"), Some(ConeSource::ThHat));
    assert_eq!(detect_source("eight.sings"), Some(ConeSource::Sings));
    assert_eq!(detect_source("eight.RAWFIELD"), Some(ConeSource::Rawfield));
    assert_eq!(detect_source("eight.off"), None);
    assert_eq!(detect_source("th_hat_notes.md"), None);
}

// ---------------------------------------------------------------- samples

#[test]
fn aircraft_th_hat_gives_41_interior_cones() {
    let (Some(m), Some(t)) = (shared("aircraft.obj"), shared("aircraft_Th_hat")) else {
        return;
    };
    let c = clean_path(&m);
    let imp = run(&std::fs::read(t).unwrap(), ConeSource::ThHat, &c).unwrap();
    assert_eq!(imp.cones.len(), 41, "{:?}", imp.notes);
    assert_eq!(imp.count_k(1), 21);
    assert_eq!(imp.count_k(-1), 15);
    assert_eq!(imp.count_k(-2), 3);
    assert_eq!(imp.count_k(2), 2);
    assert_eq!(imp.sum_k(), 4);
    assert!(imp.cones.windows(2).all(|w| w[0].0 < w[1].0), "sorted");
    assert!(imp.cones.iter().all(|&(v, _)| !c.mesh.is_boundary_vertex(v)));
    let n_boundary = c.mesh.vertices().filter(|&v| c.mesh.is_boundary_vertex(v)).count();
    assert_eq!(imp.boundary_targets.len(), n_boundary);
    assert_eq!(n_boundary, 40);
    assert!(imp.boundary_targets.iter().all(|&(_, a)| (a - PI).abs() < 1e-9));
    println!("aircraft notes: {:?}", imp.notes);
}

#[test]
fn eight_sings_gives_24_cones() {
    let (Some(m), Some(s)) = (shared("eight.off"), shared("eight.sings")) else {
        return;
    };
    let c = clean_path(&m);
    let imp = run(&std::fs::read(s).unwrap(), ConeSource::Sings, &c).unwrap();
    assert_eq!(imp.cones.len(), 24);
    assert_eq!(imp.count_k(1), 8);
    assert_eq!(imp.count_k(-1), 16);
    assert_eq!(imp.sum_k(), 4 * c.mesh.component_topology()[0].euler_characteristic);
}

#[test]
fn bumpy_sings_gives_8_cones() {
    let (Some(m), Some(s)) = (shared("bumpy.off"), shared("bumpy.sings")) else {
        return;
    };
    let c = clean_path(&m);
    let imp = run(&std::fs::read(s).unwrap(), ConeSource::Sings, &c).unwrap();
    assert_eq!(imp.cones.len(), 8);
    assert_eq!(imp.count_k(1), 8);
}

fn fertility_mesh() -> Option<Cleaned> {
    let p = Path::new("/work/shared/meshes/genus/fertility.obj");
    if !p.exists() {
        println!("skipping: {} is missing", p.display());
        return None;
    }
    Some(clean_path(p))
}

#[test]
fn fertility_sings_malformed_line_is_an_error_naming_line_13() {
    let Some(s) = shared("fertility.sings") else { return };
    let Some(c) = fertility_mesh() else { return };
    let (e, msg) = err(run(&std::fs::read(s).unwrap(), ConeSource::Sings, &c));
    assert!(matches!(e, ImportError::Malformed { .. }), "{e:?}");
    assert!(msg.starts_with("line 13:") && msg.contains("13405-1"), "{msg}");
}

#[test]
fn eight_rawfield_reproduces_eight_sings() {
    let (Some(m), Some(s), Some(r)) = (shared("eight.off"), shared("eight.sings"), shared("eight.rawfield")) else {
        return;
    };
    let c = clean_path(&m);
    let from_sings = run(&std::fs::read(s).unwrap(), ConeSource::Sings, &c).unwrap();
    let from_field = run(&std::fs::read(r).unwrap(), ConeSource::Rawfield, &c).unwrap();
    assert_eq!(from_field.cones, from_sings.cones);
    assert_eq!(from_field.source, ConeSource::Rawfield);
}

#[test]
fn fertility_rawfield_reproduces_fertility_sings() {
    let (Some(s), Some(r)) = (shared("fertility.sings"), shared("fertility.rawfield")) else {
        return;
    };
    let Some(c) = fertility_mesh() else { return };
    // The sings file with its malformed last line repaired.
    let fixed = std::fs::read_to_string(s).unwrap().replace("13405-1", "13405 -1");
    let from_sings = run(fixed.as_bytes(), ConeSource::Sings, &c).unwrap();
    assert_eq!(from_sings.cones.len(), 12);
    assert_eq!(from_sings.count_k(-2), 12, "N = 2, index -1 is k = -2");
    let from_field = run(&std::fs::read(r).unwrap(), ConeSource::Rawfield, &c).unwrap();
    assert_eq!(input_cones(&from_field, &c), input_cones(&from_sings, &c));
}

// ---------------------------------------------------------------- fixture and JSON

#[test]
fn cube_fixture_has_the_eight_corners() {
    let c = fixture("cube.obj");
    let bytes = std::fs::read(fixtures_root().join("cones/cube.cones.json")).unwrap();
    let imp = run(&bytes, ConeSource::Json, &c).unwrap();
    assert_eq!(imp.cones.len(), 8);
    assert_eq!(imp.sum_k(), 8);
    for &(v, k) in &imp.cones {
        assert_eq!(k, 1);
        let p = c.positions[v.index()];
        assert!(p.iter().all(|&x| x == 0.0 || x == 1.0), "{p:?} is not a corner");
    }
}

#[test]
fn json_round_trip() {
    let c = fixture("cube.obj");
    let bytes = std::fs::read(fixtures_root().join("cones/cube.cones.json")).unwrap();
    let imp = run(&bytes, ConeSource::Json, &c).unwrap();
    let text = cones_to_json(&imp.cones, &c.input_vertex, c.vertex_of_input.len(), c.mesh.n_faces());
    let again = run(text.as_bytes(), ConeSource::Json, &c).unwrap();
    assert_eq!(again.cones, imp.cones);
    // Another valid set: four corners with k = 2.
    let corners: Vec<(VertexId, i32)> = imp.cones.iter().take(4).map(|&(v, _)| (v, 2)).collect();
    let text = cones_to_json(&corners, &c.input_vertex, c.vertex_of_input.len(), c.mesh.n_faces());
    let again = run(text.as_bytes(), ConeSource::Json, &c).unwrap();
    assert_eq!(again.cones, corners);
    let empty = cones_to_json(&[], &c.input_vertex, 98, 192);
    let (e, _) = err(run(empty.as_bytes(), ConeSource::Json, &c));
    assert!(
        matches!(
            e,
            ImportError::GaussBonnet {
                sum_k: 0,
                expected: 8,
                ..
            }
        ),
        "{e:?}"
    );
}

fn json_with(cones: &str, extra: &str) -> String {
    format!("{{\"format\": \"incflat-cones\", \"version\": 1{extra}, \"cones\": {cones}}}")
}

#[test]
fn json_errors() {
    let c = fixture("cube.obj");
    let corners = "[[0, 1], [4, 1], [20, 1], [24, 1], [25, 1], [29, 1], [45, 1], [49, 1]]";
    assert!(run(json_with(corners, "").as_bytes(), ConeSource::Json, &c).is_ok());

    // Unknown field.
    let (e, msg) = err(run(
        json_with(corners, ", \"extra\": 3").as_bytes(),
        ConeSource::Json,
        &c,
    ));
    assert!(
        matches!(e, ImportError::Json { line: 1, .. }) && msg.contains("extra"),
        "{msg}"
    );
    // Non-integer k, reported with its line.
    let text = "{\n \"format\": \"incflat-cones\",\n \"version\": 1,\n \"cones\": [\n  [0, 1.5]\n ]\n}";
    let (e, msg) = err(run(text.as_bytes(), ConeSource::Json, &c));
    assert!(matches!(e, ImportError::Json { line: 5, .. }), "{msg}");
    // Wrong format / version / convention / index base.
    let bad = corners;
    for extra in [", \"convention\": \"k*pi\"", ", \"index_base\": \"mesh\""] {
        let (e, _) = err(run(json_with(bad, extra).as_bytes(), ConeSource::Json, &c));
        assert!(matches!(e, ImportError::Unsupported { .. }), "{e:?}");
    }
    let (e, _) = err(run(
        br#"{"format": "cones", "version": 1, "cones": []}"#,
        ConeSource::Json,
        &c,
    ));
    assert!(matches!(e, ImportError::Unsupported { .. }), "{e:?}");
    let (e, _) = err(run(
        br#"{"format": "incflat-cones", "version": 2, "cones": []}"#,
        ConeSource::Json,
        &c,
    ));
    assert!(matches!(e, ImportError::Unsupported { .. }), "{e:?}");
    // Mesh counts.
    let (e, msg) = err(run(
        json_with(corners, ", \"mesh\": {\"n_vertices\": 99, \"n_faces\": 192}").as_bytes(),
        ConeSource::Json,
        &c,
    ));
    assert!(
        matches!(
            e,
            ImportError::MeshMismatch {
                file_vertices: 99,
                vertices: 98,
                ..
            }
        ),
        "{msg}"
    );
    // Out of range, negative, duplicate, non-positive angle: named by entry.
    let (e, msg) = err(run(json_with("[[0, 1], [98, 1]]", "").as_bytes(), ConeSource::Json, &c));
    assert!(matches!(e, ImportError::VertexOutOfRange { vertex: 98, .. }), "{e:?}");
    assert!(msg.starts_with("cones[1]:"), "{msg}");
    let (e, _) = err(run(json_with("[[-1, 1]]", "").as_bytes(), ConeSource::Json, &c));
    assert!(matches!(e, ImportError::VertexOutOfRange { vertex: -1, .. }), "{e:?}");
    let (e, msg) = err(run(
        json_with("[[0, 1], [4, 1], [0, 1]]", "").as_bytes(),
        ConeSource::Json,
        &c,
    ));
    assert!(
        matches!(
            e,
            ImportError::DuplicateVertex {
                vertex: 0,
                welded: false,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(msg.contains("cones[2]") && msg.contains("cones[0]"), "{msg}");
    let (e, _) = err(run(json_with("[[0, 4]]", "").as_bytes(), ConeSource::Json, &c));
    assert!(matches!(e, ImportError::NonPositiveConeAngle { k: 4, .. }), "{e:?}");
    // Gauss-Bonnet names the component and both numbers.
    let (e, msg) = err(run(json_with("[[0, 1], [4, 1]]", "").as_bytes(), ConeSource::Json, &c));
    assert!(
        matches!(
            e,
            ImportError::GaussBonnet {
                component: 0,
                chi: 2,
                sum_k: 2,
                expected: 8
            }
        ),
        "{e:?}"
    );
    assert!(
        msg.contains("component 0") && msg.contains("sum to 2") && msg.contains("= 8"),
        "{msg}"
    );
}

#[test]
fn json_cone_on_boundary_and_on_dropped_vertex() {
    let disk = fixture("disk.obj");
    let b = disk.mesh.vertices().find(|&v| disk.mesh.is_boundary_vertex(v)).unwrap();
    let iv = disk.input_vertex[b.index()];
    let (e, msg) = err(run(
        json_with(&format!("[[{iv}, 1]]"), "").as_bytes(),
        ConeSource::Json,
        &disk,
    ));
    assert!(matches!(e, ImportError::ConeOnBoundary { .. }), "{e:?}");
    assert!(msg.contains(&format!("vertex {iv} ")), "{msg}");
    // Interior cones on a disk: no sum check.
    assert!(run(json_with("[[0, 1]]", "").as_bytes(), ConeSource::Json, &disk).is_ok());

    let t = obj(TETRA_EXTRA);
    let (e, _) = err(run(json_with("[[4, 1]]", "").as_bytes(), ConeSource::Json, &t));
    assert!(matches!(e, ImportError::DroppedVertex { vertex: 4, .. }), "{e:?}");
}

// ---------------------------------------------------------------- .sings errors

#[test]
fn sings_errors() {
    let c = fixture("cube.obj");
    let good = "4 8\n0 1\n4 1\n20 1\n24 1\n25 1\n29 1\n45 1\n49 1\n";
    let imp = run(good.as_bytes(), ConeSource::Sings, &c).unwrap();
    assert_eq!(imp.cones.len(), 8);
    // N = 2: index -1 is k = -2; N = 8: index 2 is k = 1.
    let n8 = "8 8\n0 2\n4 2\n20 2\n24 2\n25 2\n29 2\n45 2\n49 2\n";
    assert_eq!(run(n8.as_bytes(), ConeSource::Sings, &c).unwrap().cones, imp.cones);
    let n2 = "2 4\n0 1\n4 1\n20 1\n24 1\n";
    assert!(run(n2.as_bytes(), ConeSource::Sings, &c)
        .unwrap()
        .cones
        .iter()
        .all(|c| c.1 == 2));

    let cases: Vec<(&str, &str)> = vec![
        ("", "line 1:"),
        ("4\n0 1\n", "line 1:"),
        ("0 1\n0 1\n", "line 1:"),
        ("4 2\n0 1\n4 1 7\n", "line 3:"),
        ("4 2\n0 1\n\n4 1\n", "line 3:"),
        ("4 2\n0 1\n4x 1\n", "line 3:"),
    ];
    for (text, prefix) in cases {
        let (e, msg) = err(run(text.as_bytes(), ConeSource::Sings, &c));
        assert!(matches!(e, ImportError::Malformed { .. }), "{text:?}: {e:?}");
        assert!(msg.starts_with(prefix), "{text:?}: {msg}");
    }
    let (e, msg) = err(run(b"4 3\n0 1\n4 1\n", ConeSource::Sings, &c));
    assert!(
        matches!(e, ImportError::WrongEntryCount { declared: 3, found: 2 }),
        "{msg}"
    );
    let (e, msg) = err(run(b"4 2\n0 1\n98 1\n", ConeSource::Sings, &c));
    assert!(
        matches!(
            e,
            ImportError::VertexOutOfRange {
                vertex: 98,
                n_vertices: 98,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(msg.starts_with("line 3:"), "{msg}");
    let (e, msg) = err(run(b"4 2\n0 1\n0 -1\n", ConeSource::Sings, &c));
    assert!(matches!(e, ImportError::DuplicateVertex { vertex: 0, .. }), "{e:?}");
    assert!(msg.starts_with("line 3:") && msg.contains("line 2"), "{msg}");
    let (e, msg) = err(run(b"3 1\n0 1\n", ConeSource::Sings, &c));
    assert!(
        matches!(e, ImportError::NonIntegerIndex { index: 1, n: 3, .. }),
        "{e:?}"
    );
    assert!(msg.starts_with("line 2:"), "{msg}");
    let (e, msg) = err(run(b"4 1\n0 4\n", ConeSource::Sings, &c));
    assert!(matches!(e, ImportError::NonPositiveConeAngle { k: 4, .. }), "{msg}");
    let (e, msg) = err(run(
        b"4 7\n0 1\n4 1\n20 1\n24 1\n25 1\n29 1\n45 1\n",
        ConeSource::Sings,
        &c,
    ));
    assert!(
        matches!(
            e,
            ImportError::GaussBonnet {
                sum_k: 7,
                expected: 8,
                ..
            }
        ),
        "{msg}"
    );
    let (e, _) = err(run(&[b'4', b' ', b'1', b'\n', 0xff, b'\n'], ConeSource::Sings, &c));
    assert!(matches!(e, ImportError::NotUtf8 { line: 2 }), "{e:?}");

    let disk = fixture("disk.obj");
    let b = disk.mesh.vertices().find(|&v| disk.mesh.is_boundary_vertex(v)).unwrap();
    let iv = disk.input_vertex[b.index()];
    let (e, msg) = err(run(format!("4 1\n{iv} 1\n").as_bytes(), ConeSource::Sings, &disk));
    assert!(matches!(e, ImportError::ConeOnBoundary { .. }), "{e:?}");
    assert!(msg.starts_with("line 2:"), "{msg}");
    let t = obj(TETRA_EXTRA);
    let (e, msg) = err(run(b"4 1\n4 2\n", ConeSource::Sings, &t));
    assert!(matches!(e, ImportError::DroppedVertex { vertex: 4, .. }), "{e:?}");
    assert!(msg.starts_with("line 2:"), "{msg}");
}

// ---------------------------------------------------------------- Th_hat

fn th_hat(values: &[f64]) -> String {
    values.iter().map(|v| format!("{v:.17}\n")).collect()
}

#[test]
fn th_hat_tetrahedron_and_errors() {
    let t = obj(TETRA);
    let imp = run(th_hat(&[PI; 4]).as_bytes(), ConeSource::ThHat, &t).unwrap();
    assert_eq!(imp.cones, (0..4).map(|v| (VertexId(v), 2)).collect::<Vec<_>>());
    assert!(imp.boundary_targets.is_empty());

    let (e, msg) = err(run(th_hat(&[PI; 3]).as_bytes(), ConeSource::ThHat, &t));
    assert!(
        matches!(e, ImportError::WrongLineCount { expected: 4, found: 3 }),
        "{msg}"
    );
    let (e, msg) = err(run(b"3.14159265358979\nabc\n3.1\n3.1\n", ConeSource::ThHat, &t));
    assert!(
        matches!(e, ImportError::Malformed { .. }) && msg.starts_with("line 2:"),
        "{msg}"
    );
    let (e, msg) = err(run(th_hat(&[PI, PI, 3.0, PI]).as_bytes(), ConeSource::ThHat, &t));
    assert!(matches!(e, ImportError::NotQuarterMultiple { vertex: 2, .. }), "{e:?}");
    assert!(msg.starts_with("line 3:") && msg.contains("vertex 2"), "{msg}");
    // Within 1e-6 is accepted, beyond is not.
    assert!(run(th_hat(&[PI + 5e-7, PI, PI, PI]).as_bytes(), ConeSource::ThHat, &t).is_ok());
    assert!(run(th_hat(&[PI + 5e-6, PI, PI, PI]).as_bytes(), ConeSource::ThHat, &t).is_err());
    let (e, msg) = err(run(th_hat(&[PI, PI, PI, -1.0]).as_bytes(), ConeSource::ThHat, &t));
    assert!(
        matches!(e, ImportError::BadValue { .. }) && msg.starts_with("line 4:"),
        "{msg}"
    );
    let (e, msg) = err(run(th_hat(&[PI, PI, PI, TAU]).as_bytes(), ConeSource::ThHat, &t));
    assert!(
        matches!(
            e,
            ImportError::GaussBonnet {
                sum_k: 6,
                expected: 8,
                ..
            }
        ),
        "{msg}"
    );

    // Dropped vertex: flat entries are ignored, cones are an error.
    let te = obj(TETRA_EXTRA);
    let imp = run(th_hat(&[PI, PI, PI, PI, TAU]).as_bytes(), ConeSource::ThHat, &te).unwrap();
    assert_eq!(imp.cones.len(), 4);
    let (e, msg) = err(run(th_hat(&[PI, PI, PI, PI, PI]).as_bytes(), ConeSource::ThHat, &te));
    assert!(
        matches!(e, ImportError::DroppedVertex { vertex: 4, .. }) && msg.starts_with("line 5:"),
        "{msg}"
    );
}

#[test]
fn th_hat_boundary_targets_on_a_disk() {
    let d = fixture("disk.obj");
    let nv = d.vertex_of_input.len();
    let boundary: Vec<usize> = (0..nv)
        .filter(|&i| d.mesh.is_boundary_vertex(VertexId(d.vertex_of_input[i])))
        .collect();
    assert!(boundary.len() >= 4);
    // Straight boundary and flat interior: (pi/2)*0 + 0 != 2*pi*chi.
    let mut values = vec![TAU; nv];
    for &i in &boundary {
        values[i] = PI;
    }
    let (e, msg) = err(run(th_hat(&values).as_bytes(), ConeSource::ThHat, &d));
    assert!(
        matches!(
            e,
            ImportError::GaussBonnetBoundary {
                component: 0,
                chi: 1,
                sum_k: 0,
                ..
            }
        ),
        "{msg}"
    );
    // Four right-angle corners make it a square: consistent.
    let step = boundary.len() / 4;
    for q in 0..4 {
        values[boundary[q * step]] = FRAC_PI_2;
    }
    let imp = run(th_hat(&values).as_bytes(), ConeSource::ThHat, &d).unwrap();
    assert!(imp.cones.is_empty());
    assert_eq!(imp.boundary_targets.len(), boundary.len());
    assert!(imp.notes.iter().any(|n| n.contains("k_b = 1 x4")), "{:?}", imp.notes);
    // One interior cone k = 1 and three right-angle corners are consistent too.
    values[boundary[0]] = PI;
    values[0] = TAU - FRAC_PI_2;
    assert!(!d.mesh.is_boundary_vertex(VertexId(d.vertex_of_input[0])));
    let imp = run(th_hat(&values).as_bytes(), ConeSource::ThHat, &d).unwrap();
    assert_eq!(imp.cones, vec![(VertexId(d.vertex_of_input[0]), 1)]);
}

// ---------------------------------------------------------------- .rawfield

/// An edge-aligned field on the cube: in each face the first `n` of its in-plane axis directions
/// (counter-clockwise); `n` = 4 gives a parallel cross field.
fn cube_cross_field(c: &Cleaned, n: usize) -> String {
    let mut s = format!("{n} {}\n", c.mesh.n_faces());
    for f in c.mesh.face_ids() {
        let [a, b, d] = c.mesh.face_vertices(f).map(|v| c.positions[v.index()]);
        let (u, w) = (
            [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
            [d[0] - a[0], d[1] - a[1], d[2] - a[2]],
        );
        let nrm = [
            u[1] * w[2] - u[2] * w[1],
            u[2] * w[0] - u[0] * w[2],
            u[0] * w[1] - u[1] * w[0],
        ];
        let axis = (0..3).max_by(|&i, &j| nrm[i].abs().total_cmp(&nrm[j].abs())).unwrap();
        let sgn = nrm[axis].signum();
        let mut e0 = [0.0; 3];
        e0[(axis + 1) % 3] = 1.0;
        // normal x e0
        let mut nn = [0.0; 3];
        nn[axis] = sgn;
        let e1 = [
            nn[1] * e0[2] - nn[2] * e0[1],
            nn[2] * e0[0] - nn[0] * e0[2],
            nn[0] * e0[1] - nn[1] * e0[0],
        ];
        let dirs = [e0, e1, e0.map(|x| -x), e1.map(|x| -x)];
        let step = 4 / n;
        let line: Vec<String> = (0..n).flat_map(|j| dirs[j * step]).map(|x| x.to_string()).collect();
        s += &line.join(" ");
        s += "\n";
    }
    s
}

#[test]
fn rawfield_on_the_cube_has_the_eight_corners() {
    let c = fixture("cube.obj");
    let imp = run(cube_cross_field(&c, 4).as_bytes(), ConeSource::Rawfield, &c).unwrap();
    let json = std::fs::read(fixtures_root().join("cones/cube.cones.json")).unwrap();
    assert_eq!(imp.cones, run(&json, ConeSource::Json, &c).unwrap().cones);
}

#[test]
fn rawfield_errors() {
    let c = fixture("cube.obj");
    let good = cube_cross_field(&c, 4);
    let mut lines: Vec<&str> = good.lines().collect();

    let (e, msg) = err(run(b"4\n", ConeSource::Rawfield, &c));
    assert!(
        matches!(e, ImportError::Malformed { .. }) && msg.starts_with("line 1:"),
        "{msg}"
    );
    let (e, msg) = err(run(b"0 192\n", ConeSource::Rawfield, &c));
    assert!(
        matches!(e, ImportError::Malformed { .. }) && msg.starts_with("line 1:"),
        "{msg}"
    );
    // Too few numbers on line 3.
    let short = "1 0 0";
    lines[2] = short;
    let (e, msg) = err(run(lines.join("\n").as_bytes(), ConeSource::Rawfield, &c));
    assert!(
        matches!(e, ImportError::Malformed { .. }) && msg.starts_with("line 3:"),
        "{msg}"
    );
    // A vector normal to its face on line 2 (face 0).
    let good_lines: Vec<&str> = good.lines().collect();
    let mut lines = good_lines.clone();
    let normal_line = {
        let f = c
            .mesh
            .face_vertices(incflat_mesh::FaceId(0))
            .map(|v| c.positions[v.index()]);
        let axis = (0..3).find(|&i| f.iter().all(|p| p[i] == f[0][i])).unwrap();
        let mut nvec = [0.0; 3];
        nvec[axis] = 1.0;
        (0..4)
            .flat_map(|_| nvec)
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(" ")
    };
    lines[1] = &normal_line;
    let (e, msg) = err(run(lines.join("\n").as_bytes(), ConeSource::Rawfield, &c));
    assert!(
        matches!(e, ImportError::BadValue { .. }) && msg.starts_with("line 2:"),
        "{msg}"
    );
    let nan_line = good_lines[1].replacen(|ch: char| ch.is_ascii_digit(), "NaN", 1);
    let mut lines = good_lines.clone();
    lines[1] = &nan_line;
    assert!(run(lines.join("\n").as_bytes(), ConeSource::Rawfield, &c).is_err());
    // Header count differs from the lines, and from the mesh.
    let mut lines = good_lines.clone();
    lines.pop();
    let (e, _) = err(run(lines.join("\n").as_bytes(), ConeSource::Rawfield, &c));
    assert!(
        matches!(
            e,
            ImportError::WrongEntryCount {
                declared: 192,
                found: 191
            }
        ),
        "{e:?}"
    );
    let header = "4 191".to_string();
    lines[0] = &header;
    let (e, msg) = err(run(lines.join("\n").as_bytes(), ConeSource::Rawfield, &c));
    assert!(
        matches!(
            e,
            ImportError::FaceCountMismatch {
                expected: 192,
                found: 191
            }
        ),
        "{msg}"
    );
}
