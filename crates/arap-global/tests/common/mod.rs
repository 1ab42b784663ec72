//! Shared test pipeline: fixture -> cones -> seams -> cross-field -> ARAP.

#![allow(dead_code, unreachable_pub, clippy::unwrap_used)] // a test helper: panics are failures

use std::f64::consts::FRAC_PI_2;

use arap_global::{parametrize_with_phi, ArapConfig, Parametrization, Seams};
use cross_field::{cross_field, seam_rotations, SeamRotations};
use discrete_geometry::{generator_loops, tree_cotree, Geometry};
use discrete_geometry::{seam_chains, SeamChain};
use incflat_mesh::{FaceData, ManifoldMesh, VertexData, VertexId};

pub fn load(file: &str) -> (ManifoldMesh, VertexData<[f64; 3]>) {
    let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join(file)).unwrap();
    let c = mesh_io::clean(&read.raw, &mesh_io::CleanOptions::default()).unwrap();
    (c.mesh, VertexData::from_vec(c.positions))
}

/// The vertices whose angle defect is not zero, rounded to multiples of pi/2.
pub fn exact_cones(m: &ManifoldMesh, p: &VertexData<[f64; 3]>) -> Vec<(VertexId, i32)> {
    let g = Geometry::new(m, p).unwrap();
    m.vertices()
        .filter(|&v| !m.is_boundary_vertex(v) && g.vertex_curvatures()[v].abs() > 1e-6)
        .map(|v| (v, (g.vertex_curvatures()[v] / FRAC_PI_2).round() as i32))
        .collect()
}

/// Cones from flattening and rounding with the default configurations.
pub fn pipeline_cones(m: &ManifoldMesh, p: &VertexData<[f64; 3]>) -> Vec<(VertexId, i32)> {
    rounded_cones(m, p, &cone_round::RoundConfig::default())
}

/// Cones from flattening and the paper's greedy rounding alone (no relocation).
pub fn greedy_cones(m: &ManifoldMesh, p: &VertexData<[f64; 3]>) -> Vec<(VertexId, i32)> {
    rounded_cones(
        m,
        p,
        &cone_round::RoundConfig {
            relocate: false,
            ..Default::default()
        },
    )
}

fn rounded_cones(m: &ManifoldMesh, p: &VertexData<[f64; 3]>, cfg: &cone_round::RoundConfig) -> Vec<(VertexId, i32)> {
    let flat = cone_flatten::flatten(m, p, &cone_flatten::FlattenConfig::default()).unwrap();
    let ids: Vec<VertexId> = flat.candidates.iter().map(|c| c.0).collect();
    let r = cone_round::round_candidates(m, p, &ids, &flat.phi, cfg).unwrap();
    r.cones.clone()
}

pub struct Setup {
    pub seams: SeamRotations,
    pub chains: Vec<SeamChain>,
    pub theta: FaceData<f64>,
    pub cones: Vec<(VertexId, i32)>,
    /// The log scale factor of the cones' conformal metric (cone-round).
    pub phi: VertexData<f64>,
}

/// Seams, chains and cross-field for the given cones (loop holonomies rounded
/// in the metric with these cones, as cone-round does).
pub fn setup(m: &ManifoldMesh, p: &VertexData<[f64; 3]>, cones: Vec<(VertexId, i32)>) -> Setup {
    let g = Geometry::new(m, p).unwrap();
    let tc = tree_cotree(m, g.edge_lengths());
    let gens = generator_loops(m, &tc);
    let r = cone_round::metric_for_cones(m, p, &cones, &cone_round::RoundConfig::default()).unwrap();
    let (loops, _) = cone_round::round_loops(m, p, &r.phi, &gens).unwrap();
    let loop_k: Vec<i32> = loops.iter().map(|l| l.k).collect();
    let seams = seam_rotations(m, &tc, &gens, &cones, &loop_k).unwrap();
    let cone_v: Vec<VertexId> = cones.iter().map(|c| c.0).collect();
    let chains = seam_chains(m, &seams.seams, &cone_v);
    let field = cross_field(m, p, &tc, &gens, &seams, &cones, &loop_k).unwrap();
    Setup {
        seams,
        chains,
        theta: field.theta,
        cones,
        phi: r.phi,
    }
}

pub fn run(m: &ManifoldMesh, p: &VertexData<[f64; 3]>, s: &Setup, cfg: &ArapConfig) -> Parametrization {
    parametrize_with_phi(
        m,
        p,
        Seams {
            seams: &s.seams.seams,
            k: &s.seams.k,
            chains: &s.chains,
            cones: &s.cones,
        },
        &s.theta,
        Some(&s.phi),
        cfg,
    )
    .unwrap()
}
