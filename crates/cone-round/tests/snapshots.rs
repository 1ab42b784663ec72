//! Snapshot tests of `cone-round` on hand-written cone files
//! (`fixtures/cones/*.cones.json`), so they do not move when cone-flatten's
//! numbers change: import, the metric of those cones, and the loop holonomies.

#![allow(clippy::unwrap_used)] // a test: panics are failures

use cone_round::import::{import_cones, ConeSource};
use cone_round::{metric_for_cones, round_loops, RoundConfig};
use discrete_geometry::{generator_loops, tree_cotree, Geometry};
use incflat_mesh::VertexData;

fn check(cones_file: &str, mesh_file: &str) -> String {
    let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join(mesh_file)).unwrap();
    let c = mesh_io::clean(&read.raw, &mesh_io::CleanOptions::default()).unwrap();
    let positions = VertexData::from_vec(c.positions.clone());
    let path = incflat_testkit::fixtures_dir()
        .join("..")
        .join("cones")
        .join(cones_file);
    let bytes = std::fs::read(path).unwrap();
    let imported = import_cones(&bytes, ConeSource::Json, &c.mesh, &positions, &c.vertex_of_input).unwrap();
    let r = metric_for_cones(&c.mesh, &positions, &imported.cones, &RoundConfig::default()).unwrap();
    let g = Geometry::new(&c.mesh, &positions).unwrap();
    let gens = generator_loops(&c.mesh, &tree_cotree(&c.mesh, g.edge_lengths()));
    let (loops, metric) = round_loops(&c.mesh, &positions, &r.phi, &gens).unwrap();
    let mut s = format!("stage: cone-round import  cones: {cones_file}  mesh: {mesh_file}\n");
    s += &format!(
        "cones: {}\n",
        imported
            .cones
            .iter()
            .map(|(v, k)| format!("{v}:{k:+}"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    for (i, comp) in r.components.iter().enumerate() {
        s += &format!(
            "component {i}: {} cones, sum k = {} (4 chi = {}), energy {:.6}\n",
            comp.n_cones, comp.sum_k, comp.four_chi, comp.energy
        );
    }
    s += &format!("loop holonomy metric: {metric:?}\n");
    for (i, l) in loops.iter().enumerate() {
        s += &format!(
            "loop {i}: angle {:.6} rad, k = {} (mod 4: {})\n",
            l.angle,
            l.k,
            l.k.rem_euclid(4)
        );
    }
    s
}

#[test]
fn cone_round_fixtures() {
    insta::assert_snapshot!("cube", check("cube.cones.json", "cube.obj"));
    insta::assert_snapshot!("double_torus", check("double_torus.cones.json", "double_torus.obj"));
}
