//! The `cross-field` binary on the cube: the XFLD artifact, determinism, and a
//! CONE artifact of another mesh rejected.

#![allow(clippy::unwrap_used)] // a test: panics are failures

use std::path::{Path, PathBuf};
use std::process::Command;

use incflat_artifact::{field::Field, read_artifact};
use incflat_mesh::{VertexData, VertexId};

/// MESH, GEOM and CONE artifacts of a fixture (cones: the exact corners).
fn inputs(fixture: &str, dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join(fixture)).unwrap();
    let (c, mesh_payload) = mesh_io::import(&read, fixture, &mesh_io::CleanOptions::default()).unwrap();
    let digest = incflat_artifact::payload_digest(&mesh_payload).unwrap();
    let mut run = incflat_stage::Run::new("test", "0");
    run.set_mesh_digest(digest);
    let prov = run.provenance(&incflat_stage::NoConfig {}).unwrap();
    let m = dir.join(format!("{fixture}.mesh.art"));
    incflat_artifact::write_artifact(&m, &prov, &mesh_payload).unwrap();
    let positions = VertexData::from_vec(c.positions.clone());
    let (geom_payload, gens) = discrete_geometry::artifact::compute(&c.mesh, &positions).unwrap();
    let geom = discrete_geometry::Geometry::new(&c.mesh, &positions).unwrap();
    let g = dir.join(format!("{fixture}.geom.art"));
    incflat_artifact::write_artifact(&g, &prov, &geom_payload).unwrap();
    let cones: Vec<(VertexId, i32)> = c
        .mesh
        .vertices()
        .filter(|&v| geom.vertex_curvatures()[v].abs() > 1e-6)
        .map(|v| {
            (
                v,
                (geom.vertex_curvatures()[v] / std::f64::consts::FRAC_PI_2).round() as i32,
            )
        })
        .collect();
    let r = cone_round::metric_for_cones(&c.mesh, &positions, &cones, &cone_round::RoundConfig::default()).unwrap();
    let (loops, _) = cone_round::round_loops(&c.mesh, &positions, &r.phi, &gens).unwrap();
    let k = dir.join(format!("{fixture}.cones.art"));
    incflat_artifact::write_artifact(&k, &prov, &cone_round::artifact::to_payload("test", &r, &loops)).unwrap();
    (m, g, k)
}

fn run(m: &Path, g: &Path, k: &Path, out: &Path) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_cross-field"))
        .args(["--mesh".as_ref(), m.as_os_str(), "--geometry".as_ref(), g.as_os_str()])
        .args(["--cones".as_ref(), k.as_os_str(), "-o".as_ref(), out.as_os_str()])
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn writes_a_deterministic_field_and_rejects_other_meshes_cones() {
    let dir = tempfile::tempdir().unwrap();
    let (m, g, k) = inputs("cube.obj", dir.path());
    let (a, b) = (dir.path().join("a.art"), dir.path().join("b.art"));
    let (code, err) = run(&m, &g, &k, &a);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("seam edges"), "{err}");
    assert_eq!(run(&m, &g, &k, &b).0, 0);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let f = read_artifact::<Field>(&a).unwrap();
    assert!(f.payload.energy < 1e-18);
    assert_eq!(f.payload.theta.len(), 192);
    let (_, _, k_other) = inputs("double_torus.obj", dir.path());
    let out = dir.path().join("x.art");
    let (code, err) = run(&m, &g, &k_other, &out);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("mesh mismatch"), "{err}");
    assert!(!out.exists());
}
