//! The whole pipeline as library calls, for the end-to-end tests.
#![allow(clippy::unwrap_used, dead_code)] // test helpers: panics are failures

use std::path::{Path, PathBuf};

use discrete_geometry::Geometry;
use incflat_mesh::VertexData;
use mesh_io::{clean, input::read_path, CleanOptions};

/// Runs every stage with its default configuration (arap-global with `cfg`);
/// returns the parametrization, the mollification the stages used and the
/// number of zero-area faces mesh-io reported.
pub(crate) fn pipeline(
    path: &Path,
    cfg: &arap_global::ArapConfig,
) -> (arap_global::Parametrization, discrete_geometry::Mollification, u64) {
    let read = read_path(path).unwrap();
    let c = clean(&read.raw, &CleanOptions::default()).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let zero_area = c
        .findings
        .iter()
        .find(|f| f.code == "zero-area-faces")
        .map_or(0, |f| f.count as u64);
    let positions = VertexData::from_vec(c.positions.clone());
    let geom = Geometry::mollified(&c.mesh, &positions).unwrap();
    let moll = geom.mollification();
    assert!(geom.cotan_weights().unwrap().iter().all(|w| w.is_finite()));
    assert!(
        geom.face_areas().iter().all(|&a| a > 0.0),
        "mollified areas are positive"
    );
    let f = cone_flatten::flatten(&c.mesh, &positions, &cone_flatten::FlattenConfig::default()).unwrap();
    let ids: Vec<_> = f.candidates.iter().map(|c| c.0).collect();
    let r =
        cone_round::round_candidates(&c.mesh, &positions, &ids, &f.phi, &cone_round::RoundConfig::default()).unwrap();
    let tc = discrete_geometry::tree_cotree(&c.mesh, geom.edge_lengths());
    let gens = discrete_geometry::generator_loops(&c.mesh, &tc);
    let (loops, _) = cone_round::round_loops(&c.mesh, &positions, &r.phi, &gens).unwrap();
    let loop_k: Vec<i32> = loops.iter().map(|l| l.k).collect();
    let seams = cross_field::seam_rotations(&c.mesh, &tc, &gens, &r.cones, &loop_k).unwrap();
    let field = cross_field::cross_field(&c.mesh, &positions, &tc, &gens, &seams, &r.cones, &loop_k).unwrap();
    let cone_v: Vec<_> = r.cones.iter().map(|c| c.0).collect();
    let chains = discrete_geometry::seam_chains(&c.mesh, &seams.seams, &cone_v);
    let p = arap_global::parametrize_with_phi(
        &c.mesh,
        &positions,
        arap_global::Seams {
            seams: &seams.seams,
            k: &seams.k,
            chains: &chains,
            cones: &r.cones,
        },
        &field.theta,
        Some(&r.phi),
        cfg,
    )
    .unwrap();
    (p, moll, zero_area)
}

/// Writes a generated mesh as `name.obj` to the tests' scratch directory (the
/// pipeline starts from a file, as a user's does) and returns its path.
pub(crate) fn write_generated(mesh: &incflat_testkit::Mesh, name: &str) -> PathBuf {
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}.obj"));
    std::fs::write(&path, incflat_testkit::to_obj(mesh, name)).unwrap();
    path
}
