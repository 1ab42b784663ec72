//! Snapshot tests of `cone-flatten` on small committed fixtures: one
//! data-driven `check(fixture) -> String` with the candidate set and a summary
//! of the history (floats at fixed precision).

#![allow(clippy::unwrap_used)] // a test: panics are failures

use cone_flatten::{flatten, FlattenConfig};
use incflat_mesh::VertexData;

fn f(x: f64) -> String {
    let s = format!("{x:.6}");
    if s == "-0.000000" {
        "0.000000".into()
    } else {
        s
    }
}

fn check(file: &str, cfg: &FlattenConfig) -> String {
    let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join(file)).unwrap();
    let c = mesh_io::clean(&read.raw, &mesh_io::CleanOptions::default()).unwrap();
    let out = flatten(&c.mesh, &VertexData::from_vec(c.positions.clone()), cfg).unwrap();
    let mut s = format!(
        "stage: cone-flatten  fixture: {file}  V={} F={}\n",
        c.positions.len(),
        c.faces.len()
    );
    for (i, comp) in out.components.iter().enumerate() {
        s += &format!(
            "component {i}: {} candidates, max |curvature| {}, final eps {}, {} steps, {} solves, energy {}, stop {}, flat residual < 1e-9: {}\n",
            comp.n_candidates,
            f(comp.max_abs_curvature),
            f(comp.final_eps),
            comp.n_steps,
            comp.n_solves,
            f(comp.energy),
            comp.stop_reason,
            comp.max_flat_residual < 1e-9
        );
    }
    for (v, k) in &out.candidates {
        s += &format!(
            "  candidate {v}: curvature {} ({} pi/2)\n",
            f(*k),
            f(k / std::f64::consts::FRAC_PI_2)
        );
    }
    s += "history (component, eps, new, forced, flattened, unflattened):\n";
    for h in &out.history {
        s += &format!(
            "  {} {} {} {} {} {}\n",
            h.component,
            f(h.eps),
            h.n_new,
            h.n_forced,
            h.n_flattened,
            h.n_unflattened
        );
    }
    s
}

#[test]
fn cone_flatten_fixtures() {
    for file in [
        "cube.obj",
        "double_torus.obj",
        "disk.obj",
        "annulus.obj",
        "tetrahedron.obj",
        "torus.obj",
    ] {
        let name = file.replace('.', "_");
        insta::assert_snapshot!(name, check(file, &FlattenConfig::default()));
    }
    insta::assert_snapshot!(
        "double_torus_obj_literal",
        check("double_torus.obj", &FlattenConfig::literal())
    );
}
