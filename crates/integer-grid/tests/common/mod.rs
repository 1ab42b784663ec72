//! Seamless maps of fixtures through the library stages, and their artifacts,
//! for the integer-grid tests.

#![allow(dead_code, unreachable_pub, clippy::unwrap_used)] // test helpers: panics are failures

use std::f64::consts::FRAC_PI_2;
use std::path::{Path, PathBuf};

use arap_global::{parametrize_with_phi, ArapConfig, Seams};
use discrete_geometry::{generator_loops, seam_chains, tree_cotree, Geometry};
use faer::c64;
use incflat_mesh::{EdgeData, ManifoldMesh, VertexData, VertexId};
use incflat_stage::Density;
use integer_grid::{integer_grid, invalid_triangles, scaled_frames, winding_defects, GridConfig, GridMap, Inputs};

/// A mesh, its seams and its seamless map for the given cones.
pub struct Seamless {
    pub mesh: ManifoldMesh,
    pub positions: VertexData<[f64; 3]>,
    pub seams: EdgeData<bool>,
    pub k: EdgeData<u8>,
    pub chains: Vec<discrete_geometry::SeamChain>,
    pub cones: Vec<(VertexId, i32)>,
    pub uv: Vec<c64>,
    pub mean_distortion: f64,
    /// The artifacts written so far: (MESH, CONE, XFLD, PARM) payloads.
    artifacts: Option<Box<Artifacts>>,
}

impl Seamless {
    pub fn new(mesh: ManifoldMesh, positions: VertexData<[f64; 3]>, cones: Option<Vec<(VertexId, i32)>>) -> Self {
        let cones = cones.unwrap_or_else(|| {
            let f = cone_flatten::flatten(&mesh, &positions, &cone_flatten::FlattenConfig::default()).unwrap();
            let ids: Vec<VertexId> = f.candidates.iter().map(|c| c.0).collect();
            cone_round::round_candidates(&mesh, &positions, &ids, &f.phi, &cone_round::RoundConfig::default())
                .unwrap()
                .cones
        });
        let g = Geometry::mollified(&mesh, &positions).unwrap();
        let tc = tree_cotree(&mesh, g.edge_lengths());
        let gens = generator_loops(&mesh, &tc);
        let r = cone_round::metric_for_cones(&mesh, &positions, &cones, &cone_round::RoundConfig::default()).unwrap();
        let (loops, _) = cone_round::round_loops(&mesh, &positions, &r.phi, &gens).unwrap();
        let loop_k: Vec<i32> = loops.iter().map(|l| l.k).collect();
        let s = cross_field::seam_rotations(&mesh, &tc, &gens, &cones, &loop_k).unwrap();
        let field = cross_field::cross_field(&mesh, &positions, &tc, &gens, &s, &cones, &loop_k).unwrap();
        let cone_v: Vec<VertexId> = cones.iter().map(|c| c.0).collect();
        let chains = seam_chains(&mesh, &s.seams, &cone_v);
        let seams = Seams {
            seams: &s.seams,
            k: &s.k,
            chains: &chains,
            cones: &cones,
        };
        let p = parametrize_with_phi(
            &mesh,
            &positions,
            seams,
            &field.theta,
            Some(&r.phi),
            &ArapConfig::default(),
        )
        .unwrap();
        let artifacts = Some(Box::new(Artifacts {
            cones: cone_round::artifact::to_payload("test", &r, &loops),
            field: cross_field::artifact::to_payload(&mesh, &s, &chains, &field),
            param: arap_global::artifact::to_payload(&p, arap_global::Init::CrossField),
        }));
        Seamless {
            artifacts,
            uv: p.result.uv,
            mean_distortion: p.metrics.mean_distortion,
            mesh,
            positions,
            seams: s.seams,
            k: s.k,
            chains,
            cones,
        }
    }

    pub fn fixture(file: &str, cones: Option<Vec<(VertexId, i32)>>) -> Self {
        let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join(file)).unwrap();
        let c = mesh_io::clean(&read.raw, &mesh_io::CleanOptions::default()).unwrap();
        Self::new(c.mesh, VertexData::from_vec(c.positions), cones)
    }

    pub fn grid(&self, density: Density) -> GridMap {
        let inputs = Inputs {
            mesh: &self.mesh,
            positions: &self.positions,
            seams: Seams {
                seams: &self.seams,
                k: &self.k,
                chains: &self.chains,
                cones: &self.cones,
            },
            uv: &self.uv,
        };
        integer_grid(&inputs, density, &GridConfig::default()).unwrap()
    }

    /// The checks every integer-grid map must pass, measured on the map itself.
    pub fn check_valid(&self, g: &GridMap, what: &str) {
        let cw = g.space.cut().corner_wedge();
        // Every cone on an integer point in every triangle around it.
        for &(v, _) in &self.cones {
            for h in self.mesh.outgoing(v).filter(|&h| self.mesh.face(h).is_some()) {
                let z = g.uv[cw[self.mesh.tail_corner(h)] as usize];
                assert!(
                    (z.re - z.re.round()).abs() < 1e-9 && (z.im - z.im.round()).abs() < 1e-9,
                    "{what}: cone {v} at {z:?}"
                );
            }
        }
        // Every seam edge's transition: rotation k pi/2 and an integer translation.
        for e in self.mesh.edges().filter(|&e| self.seams[e]) {
            let h0 = self.mesh.edge_halfedge(e);
            let h1 = h0.twin();
            let r = incflat_arap::ipow(i64::from(self.k[e]));
            for (a0, a1) in [
                (self.mesh.tail_corner(h0), self.mesh.tail_corner(self.mesh.next(h1))),
                (self.mesh.tail_corner(self.mesh.next(h0)), self.mesh.tail_corner(h1)),
            ] {
                // u_side1 = i^k u_side0 + s_e at both ends, s_e integral.
                let s = g.uv[cw[a1] as usize] - r * g.uv[cw[a0] as usize];
                assert!(
                    (s.re - s.re.round()).abs() < 1e-9 && (s.im - s.im.round()).abs() < 1e-9,
                    "{what}: seam {e}: {s:?}"
                );
            }
        }
        assert!(
            g.max_translation_deviation < 1e-9 && g.max_cone_deviation < 1e-9,
            "{what}"
        );
        let frames = scaled_frames(&incflat_arap::frames(&self.mesh, &self.positions).unwrap(), g.scale);
        assert_eq!(
            invalid_triangles(&self.mesh, &g.space, &frames, &g.uv),
            0,
            "{what}: flipped or degenerate"
        );
        assert_eq!(
            winding_defects(&self.mesh, &g.space, &self.cones, &g.uv),
            0,
            "{what}: folded fans"
        );
        assert_eq!(g.metrics.flipped, 0, "{what}");
    }
}

/// The cube's 8 corners (defect pi/2 each) as cones of index 1.
pub fn corners(s: &Seamless) -> Vec<(VertexId, i32)> {
    let g = Geometry::new(&s.mesh, &s.positions).unwrap();
    s.mesh
        .vertices()
        .filter(|&v| g.vertex_curvatures()[v].abs() > 1e-6)
        .map(|v| (v, (g.vertex_curvatures()[v] / FRAC_PI_2).round() as i32))
        .collect()
}

/// A deterministic perturbation of every position by up to `amount` of the
/// bounding box (splitmix64 of `seed`).
pub fn perturbed(file: &str, seed: u64, amount: f64) -> (ManifoldMesh, VertexData<[f64; 3]>) {
    let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join(file)).unwrap();
    let c = mesh_io::clean(&read.raw, &mesh_io::CleanOptions::default()).unwrap();
    let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03;
    let mut next = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for q in &c.positions {
        for k in 0..3 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    let positions = c
        .positions
        .iter()
        .map(|q| std::array::from_fn(|k| q[k] + amount * (hi[k] - lo[k]) * next()))
        .collect();
    (c.mesh, VertexData::from_vec(positions))
}

/// The CONE, XFLD and PARM payloads of a seamless map.
pub struct Artifacts {
    pub cones: incflat_artifact::cones::v1::Cones,
    pub field: incflat_artifact::field::v1::Field,
    pub param: incflat_artifact::param::v1::Param,
}

/// MESH, CONE, XFLD and PARM artifacts of a fixture with the given cones, in `dir`.
pub fn write_inputs(fixture: &str, cones: Option<Vec<(VertexId, i32)>>, dir: &Path) -> [PathBuf; 4] {
    let read = mesh_io::input::read_path(&incflat_testkit::fixtures_dir().join(fixture)).unwrap();
    let (c, mesh_payload) = mesh_io::import(&read, fixture, &mesh_io::CleanOptions::default()).unwrap();
    let digest = incflat_artifact::payload_digest(&mesh_payload).unwrap();
    let mut run = incflat_stage::Run::new("test", "0");
    run.set_mesh_digest(digest);
    let prov = run.provenance(&incflat_stage::NoConfig {}).unwrap();
    let s = Seamless::new(c.mesh, VertexData::from_vec(c.positions), cones);
    let a = s.artifacts.as_ref().unwrap();
    let paths = ["mesh", "cones", "field", "param"].map(|k| dir.join(format!("{fixture}.{k}.art")));
    incflat_artifact::write_artifact(&paths[0], &prov, &mesh_payload).unwrap();
    incflat_artifact::write_artifact(&paths[1], &prov, &a.cones).unwrap();
    let mut field_prov = prov.clone();
    field_prov.producer = "cross-field".into();
    incflat_artifact::write_artifact(&paths[2], &field_prov, &a.field).unwrap();
    incflat_artifact::write_artifact(&paths[3], &prov, &a.param).unwrap();
    paths
}
