//! Snapshot tests of `arap-global` on hand-written cone files
//! (`fixtures/cones/*.cones.json`), independent of cone-flatten's numbers: the
//! seamless space, the iteration and the quality figures.

#![allow(clippy::unwrap_used)] // a test: panics are failures

mod common;

use arap_global::ArapConfig;
use common::{run, setup};
use cone_round::import::{import_cones, ConeSource};
use incflat_mesh::VertexData;

fn check(cones_file: &str, mesh_file: &str) -> String {
    let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join(mesh_file)).unwrap();
    let c = mesh_io::clean(&read.raw, &mesh_io::CleanOptions::default()).unwrap();
    let p = VertexData::from_vec(c.positions.clone());
    let path = incflat_testkit::fixtures_dir()
        .join("..")
        .join("cones")
        .join(cones_file);
    let bytes = std::fs::read(path).unwrap();
    let cones = import_cones(&bytes, ConeSource::Json, &c.mesh, &p, &c.vertex_of_input)
        .unwrap()
        .cones;
    let s = setup(&c.mesh, &p, cones);
    let r = run(&c.mesh, &p, &s, &ArapConfig::default());
    let mt = &r.metrics;
    let mut by_k = [0usize; 4];
    for e in c.mesh.edges().filter(|&e| s.seams.seams[e]) {
        by_k[usize::from(s.seams.k[e])] += 1;
    }
    let mut out = format!("stage: arap-global  cones: {cones_file}  mesh: {mesh_file}\n");
    out += &format!(
        "cut: {} wedges, {} seam edges (k mod 4: {by_k:?}), {} chains\n",
        r.space.n_wedges(),
        mt.n_seam_edges,
        s.chains.len()
    );
    out += &format!(
        "seamless space: {} unknowns, {} free translations, pins {:?}\n",
        r.space.n_unknowns(),
        r.space.n_free_translations(),
        r.space.pins()
    );
    out += &format!(
        "arap: {} iterations, converged {}, start energy below 1e-18: {}\n",
        r.result.iterations,
        r.result.converged,
        r.result.energy_history[0] < 1e-18
    );
    out += &format!(
        "distortion: mean {:.6}, area-weighted {:.6}, max {:.6}, below 0.2 {:.4}, flipped {}\n",
        mt.mean_distortion, mt.area_weighted_distortion, mt.max_distortion, mt.fraction_below_0_2, mt.flipped
    );
    out += &format!(
        "seams: length {:.6}, residual below 1e-12: {}; cones {}, angle error below 1e-9: {}; area ratio {:.6}\n",
        mt.seam_length,
        mt.max_seam_residual < 1e-12,
        mt.n_cones,
        mt.max_cone_angle_error < 1e-9,
        mt.area_ratio
    );
    out
}

#[test]
fn arap_global_fixtures() {
    insta::assert_snapshot!("cube", check("cube.cones.json", "cube.obj"));
    insta::assert_snapshot!("double_torus", check("double_torus.cones.json", "double_torus.obj"));
}
