//! The facade against the stage chain: every stage's file-based `run` (what
//! its binary calls, in the Makefile's order, through artifact files in a
//! temporary folder) and the one-process `incflat::parametrize_file` must
//! give the same payloads (same digests, so the same f64s) and the same
//! exported bytes.

use std::path::{Path, PathBuf};

use incflat::{ErrorKind, Options};
use incflat_artifact::{payload_digest, read_artifact, Payload};
use incflat_testkit::fixtures_dir;

fn fixture(name: &str) -> PathBuf {
    fixtures_dir().join(name)
}

fn repo_file(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(rel)
}

fn digest_of_file<P: Payload>(path: &Path) -> [u8; 32] {
    let art = read_artifact::<P>(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    payload_digest(&art.payload).expect("digest")
}

fn digest<P: Payload>(p: &P) -> [u8; 32] {
    payload_digest(p).expect("digest")
}

/// The facade's payload is the one the chain wrote at `path`.
fn same_payload<P: Payload>(p: &P, path: &Path) {
    assert!(digest(p) == digest_of_file::<P>(path), "{} differs", path.display());
}

/// The same f64s, bit for bit.
fn same_bits(a: &[[f64; 2]], b: &[[f64; 2]]) {
    assert_eq!(a.len(), b.len());
    assert!(a
        .iter()
        .zip(b)
        .all(|(x, y)| x[0].to_bits() == y[0].to_bits() && x[1].to_bits() == y[1].to_bits()));
}

/// `make run`'s chain (with `cones`: `make run CONES=...`) into `dir`.
fn seamless_chain(mesh: &Path, cones: Option<&Path>, dir: &Path) {
    let f = |n: &str| dir.join(n);
    mesh_io::stage::import_file(mesh, &f("mesh.art"), &Default::default()).expect("import");
    discrete_geometry::stage::run(&f("mesh.art"), &f("geometry.art")).expect("geometry");
    let round_files = cone_round::stage::Files {
        mesh: &f("mesh.art"),
        geometry: &f("geometry.art"),
        output: &f("cones.art"),
    };
    match cones {
        None => {
            let files = cone_flatten::stage::Files {
                mesh: &f("mesh.art"),
                geometry: &f("geometry.art"),
                output: &f("candidates.art"),
                stats: None,
            };
            cone_flatten::stage::run(&files, &Default::default()).expect("flatten");
            let cand = f("candidates.art");
            let src = cone_round::stage::Source::Candidates(&cand);
            cone_round::stage::run(&round_files, src, &Default::default()).expect("round");
        }
        Some(path) => {
            let src = cone_round::stage::Source::File(path);
            cone_round::stage::run(&round_files, src, &Default::default()).expect("import cones");
        }
    }
    field_and_map(dir, "cones.art", "field.art", "param.art");
    let param = f("param.art");
    mesh_io::stage::export_files(
        &f("mesh.art"),
        mesh_io::stage::Uvs::Param(&param),
        Some(&f("param.obj")),
        Some(&f("param.glb")),
    )
    .expect("export");
    mesh_io::stage::repair_map(&f("mesh.art"), &f("repair.json")).expect("repair map");
}

fn field_and_map(dir: &Path, cones: &str, field: &str, param: &str) {
    let f = |n: &str| dir.join(n);
    let files = cross_field::stage::Files {
        mesh: &f("mesh.art"),
        geometry: &f("geometry.art"),
        cones: &f(cones),
        output: &f(field),
    };
    cross_field::stage::run(&files).expect("cross-field");
    let files = arap_global::stage::Files {
        mesh: &f("mesh.art"),
        cones: &f(cones),
        field: &f(field),
        output: &f(param),
    };
    arap_global::stage::run(&files, &Default::default()).expect("arap-global");
}

/// `make quads`'s steps after `make run`, at the default density.
fn grid_chain(dir: &Path) {
    let f = |n: &str| dir.join(n);
    let files = cone_round::stage::Files {
        mesh: &f("mesh.art"),
        geometry: &f("geometry.art"),
        output: &f("grid-cones.art"),
    };
    let distance = cone_round::stage::CollapseDistance::Grid(incflat::Density::Default);
    cone_round::stage::collapse(&files, &f("cones.art"), distance, &Default::default()).expect("collapse");
    field_and_map(dir, "grid-cones.art", "grid-field.art", "grid-param.art");
    let files = integer_grid::stage::Files {
        mesh: &f("mesh.art"),
        cones: &f("grid-cones.art"),
        field: &f("grid-field.art"),
        param: &f("grid-param.art"),
        output: &f("grid.art"),
    };
    integer_grid::stage::run(&files, incflat::Density::Default, &Default::default()).expect("integer-grid");
    let grid = f("grid.art");
    mesh_io::stage::export_files(
        &f("mesh.art"),
        mesh_io::stage::Uvs::Grid(&grid),
        Some(&f("grid.obj")),
        None,
    )
    .expect("export grid");
    quad_extract::stage::run(&f("mesh.art"), &grid, &f("quads.art")).expect("quads");
    mesh_io::stage::export_quads(&f("quads.art"), Some(&f("quads.obj")), None, None).expect("export quads");
}

fn same_bytes(a: &Path, b: &Path) {
    let (x, y) = (std::fs::read(a).expect("read a"), std::fs::read(b).expect("read b"));
    assert!(x == y, "{} and {} differ", a.display(), b.display());
}

fn check_seamless(p: &incflat::Parametrization, chain: &Path, with_candidates: bool) {
    let a = &p.artifacts;
    same_payload(&a.mesh, &chain.join("mesh.art"));
    same_payload(&a.geometry, &chain.join("geometry.art"));
    if with_candidates {
        let cand = a.candidates.as_ref().expect("candidates");
        same_payload(cand, &chain.join("candidates.art"));
    } else {
        assert!(a.candidates.is_none());
    }
    same_payload(&a.cones, &chain.join("cones.art"));
    same_payload(&a.field, &chain.join("field.art"));
    let param = read_artifact::<incflat_artifact::param::Param>(&chain.join("param.art")).expect("param");
    assert_eq!(digest(&a.param), digest(&param.payload));
    // The same f64s, bit for bit, in the caller's view too.
    same_bits(&p.uvs, &param.payload.uvs);
    assert_eq!(
        p.stats.mean_distortion.to_bits(),
        param.payload.metrics.mean_distortion.to_bits()
    );
    assert_eq!(p.stats.n_cones as usize, p.cones.len());
    assert_eq!(p.stats.n_seam_edges as usize, p.seams.len());
    assert_eq!(p.face_uvs.len(), p.faces.len());
}

#[test]
fn seamless_maps_match_the_stage_chain() {
    // Two repaired meshes too: a vertex dropped, a non-manifold vertex split.
    for name in [
        "cube.obj",
        "torus.obj",
        "annulus.obj",
        "dirty/unreferenced_vertex.obj",
        "dirty/bowtie.obj",
    ] {
        let mesh = fixture(name);
        let tmp = tempfile::tempdir().expect("tempdir");
        let chain = tmp.path().join("chain");
        std::fs::create_dir_all(&chain).expect("mkdir");
        seamless_chain(&mesh, None, &chain);
        let p = incflat::parametrize_file(&mesh, &Options::default()).expect("facade");
        check_seamless(&p, &chain, true);
        let out = tmp.path().join("facade");
        let files = incflat::stage::write_outputs(&p, &out).expect("write");
        assert_eq!(files.len(), 4, "{files:?}");
        for f in ["param.obj", "param.glb", "repair.json"] {
            same_bytes(&chain.join(f), &out.join(f));
        }
        let stats: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("stats.json")).expect("stats")).expect("json");
        assert_eq!(stats["stats"]["n_faces"].as_u64(), Some(p.faces.len() as u64));
        assert_eq!(stats["cones"].as_array().map(Vec::len), Some(p.cones.len()));
    }
}

#[test]
fn external_cones_match_the_stage_chain() {
    let mesh = fixture("cube.obj");
    let cones = repo_file("fixtures/cones/cube.cones.json");
    let tmp = tempfile::tempdir().expect("tempdir");
    seamless_chain(&mesh, Some(&cones), tmp.path());
    let options = Options {
        cones: Some(incflat::ExternalCones::read(&cones).expect("cones")),
        ..Default::default()
    };
    let p = incflat::parametrize_file(&mesh, &options).expect("facade");
    check_seamless(&p, tmp.path(), false);
    // The cube's eight corners, a quarter turn each.
    assert_eq!(p.cones.len(), 8);
    assert!(p
        .cones
        .iter()
        .all(|c| c.k == 1 && (c.angle - 1.5 * std::f64::consts::PI).abs() < 1e-15));
}

#[test]
fn grid_and_quads_match_the_stage_chain() {
    let mesh = fixture("torus.obj");
    let tmp = tempfile::tempdir().expect("tempdir");
    let chain = tmp.path().join("chain");
    std::fs::create_dir_all(&chain).expect("mkdir");
    seamless_chain(&mesh, None, &chain);
    grid_chain(&chain);
    let options = Options {
        quads: true,
        ..Default::default()
    };
    let p = incflat::parametrize_file(&mesh, &options).expect("facade");
    check_seamless(&p, &chain, true);
    let a = &p.artifacts;
    let d = |n: &str| chain.join(n);
    same_payload(a.grid_cones.as_ref().expect("c"), &d("grid-cones.art"));
    same_payload(a.grid_field.as_ref().expect("f"), &d("grid-field.art"));
    same_payload(a.grid_param.as_ref().expect("p"), &d("grid-param.art"));
    same_payload(a.grid.as_ref().expect("g"), &d("grid.art"));
    same_payload(a.quads.as_ref().expect("q"), &d("quads.art"));
    let out = tmp.path().join("facade");
    incflat::stage::write_outputs(&p, &out).expect("write");
    same_bytes(&d("grid.obj"), &out.join("grid.obj"));
    same_bytes(&d("quads.obj"), &out.join("quads.obj"));
    // A valid integer-grid map: integer cone UVs, no flipped triangle; the
    // quad mesh's irregular vertices are exactly the cones.
    let g = p.grid.as_ref().expect("grid");
    assert_eq!(g.flipped, 0);
    assert!(g.achieved_quads > 100.0);
    let q = p.quads.as_ref().expect("quads");
    assert_eq!(q.irregular.len(), g.cones.len());
    assert!(!q.quads.is_empty());
}

#[test]
fn arrays_give_the_same_map_as_the_file() {
    // The torus fixture needs no repair, so its arrays are its file.
    let mesh = fixture("torus.obj");
    let raw = mesh_io::input::read_path(&mesh).expect("read").raw;
    let positions = raw.positions.clone();
    let triangles: Vec<[i64; 3]> = raw.polygons.iter().map(|f| [f[0], f[1], f[2]]).collect();
    let from_file = incflat::parametrize_file(&mesh, &Options::default()).expect("file");
    let from_arrays = incflat::parametrize(&positions, &triangles, &Options::default()).expect("arrays");
    assert_eq!(from_arrays.artifacts.mesh.source.format, "arrays");
    assert_eq!(from_arrays.faces, from_file.faces);
    assert_eq!(from_arrays.face_uvs, from_file.face_uvs);
    same_bits(&from_arrays.uvs, &from_file.uvs);
    assert_eq!(from_arrays.cones, from_file.cones);
}

#[test]
fn bad_arrays_are_invalid_input_naming_the_element() {
    let positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let e = incflat::parametrize(&positions, &[[0, 1, 2], [0, 2, 7]], &Options::default()).expect_err("range");
    assert_eq!(e.kind(), ErrorKind::InvalidInput);
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("face 1"), "{e}");
    let nan = [[0.0, 0.0, 0.0], [f64::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let e = incflat::parametrize(&nan, &[[0, 1, 2]], &Options::default()).expect_err("nan");
    assert_eq!(e.kind(), ErrorKind::InvalidInput);
    assert!(e.to_string().contains("vertex 1"), "{e}");
    let e = incflat::parametrize(&[], &[], &Options::default()).expect_err("empty");
    assert_eq!(e.kind(), ErrorKind::InvalidInput);
}

#[test]
fn default_options_are_the_shipped_configs() {
    let o = Options::default();
    let load = |n: &str| std::fs::read_to_string(repo_file(&format!("config/{n}.toml"))).expect("config");
    let flatten: incflat::FlattenConfig = incflat_stage::parse_config(&load("cone-flatten")).expect("flatten");
    let round: incflat::RoundConfig = incflat_stage::parse_config(&load("cone-round")).expect("round");
    let arap: incflat::ArapConfig = incflat_stage::parse_config(&load("arap-global")).expect("arap");
    let grid: incflat::GridConfig = incflat_stage::parse_config(&load("integer-grid")).expect("grid");
    let j = |v: &dyn erased::Json| v.json();
    assert_eq!(j(&flatten), j(&o.flatten));
    assert_eq!(j(&round), j(&o.round));
    assert_eq!(j(&arap), j(&o.arap));
    assert_eq!(j(&grid), j(&incflat::GridOptions::default().config));
}

mod erased {
    pub(crate) trait Json {
        fn json(&self) -> serde_json::Value;
    }
    impl<T: serde::Serialize> Json for T {
        fn json(&self) -> serde_json::Value {
            serde_json::to_value(self).expect("json")
        }
    }
}
