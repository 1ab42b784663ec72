//! The stage chain of `make run` (and `make grid`, `make quads`) in one
//! process: each stage's `stage::compute` on the payloads the previous ones
//! returned, in the Makefile's order and with its producers, so every payload
//! is the one `make` would have written (a test compares their digests).

use std::time::Instant;

use incflat_artifact::{candidates::Candidates, cones::Cones, field::Field, geometry::Geometry, grid::Grid};
use incflat_artifact::{mesh::Mesh, param::Param, quads::Quads};
use incflat_mesh::EdgeId;
use incflat_stage::{note, Run, StageError};

use crate::{Cone, Error, GridCone, GridMap, Options, Parametrization, QuadMesh, Repair, Stats};

/// Every stage's output, as the payloads of the artifacts `make` writes
/// (`mesh.art`, `geometry.art`, ...; `grid-*.art` for the grid step).
#[derive(Clone, Debug)]
pub struct Artifacts {
    /// MESH: the cleaned mesh.
    pub mesh: Mesh,
    /// GEOM.
    pub geometry: Geometry,
    /// CAND (none with external cones).
    pub candidates: Option<Candidates>,
    /// CONE.
    pub cones: Cones,
    /// XFLD.
    pub field: Field,
    /// PARM: the seamless map.
    pub param: Param,
    /// The grid step's CONE (`grid-cones.art`), XFLD and PARM, and GRID.
    pub grid_cones: Option<Cones>,
    /// `grid-field.art`.
    pub grid_field: Option<Field>,
    /// `grid-param.art`.
    pub grid_param: Option<Param>,
    /// `grid.art`.
    pub grid: Option<Grid>,
    /// QUAD (`quads.art`).
    pub quads: Option<Quads>,
}

/// Times the stages, keeps their diagnostics and classes their errors.
struct Clock {
    seconds: Vec<(String, f64)>,
    diagnostics: Vec<String>,
}

impl Clock {
    /// Runs one stage on payloads of ours (its invalid-input errors are our
    /// bugs); `run` collects its diagnostics.
    fn stage<T>(&mut self, name: &'static str, f: impl FnOnce(&mut Run) -> Result<T, StageError>) -> Result<T, Error> {
        self.stage_on(name, false, f)
    }

    /// [`Clock::stage`]; with `user_input` its invalid-input errors are the
    /// caller's (a cone file of theirs).
    fn stage_on<T>(
        &mut self,
        name: &'static str,
        user_input: bool,
        f: impl FnOnce(&mut Run) -> Result<T, StageError>,
    ) -> Result<T, Error> {
        let t = Instant::now();
        let mut run = Run::new(name, env!("CARGO_PKG_VERSION"));
        let r = f(&mut run).map_err(|e| {
            if user_input {
                Error::of(name, e)
            } else {
                Error::ours(name, e)
            }
        });
        self.seconds.push((name.to_string(), t.elapsed().as_secs_f64()));
        self.diagnostics
            .extend(run.diagnostics().iter().map(|d| format!("{name}: {d}")));
        r
    }
}

/// Runs every stage on a MESH payload (what `mesh-io import` made of the
/// input in `import_seconds`).
pub(crate) fn run(mesh: Mesh, import_seconds: f64, options: &Options) -> Result<Parametrization, Error> {
    note(&mesh_io::stage::import_summary(&mesh));
    let t = Instant::now();
    let loaded = mesh_io::from_artifact(&mesh)
        .map_err(|e| Error::ours("mesh-io", StageError::of(e, "loading the MESH artifact")))?;
    let mut clock = Clock {
        seconds: vec![("mesh-io".into(), import_seconds + t.elapsed().as_secs_f64())],
        diagnostics: mesh
            .findings
            .iter()
            .map(|f| format!("mesh-io: {}: {} {}", f.code, f.count, f.action))
            .collect(),
    };
    let geometry = clock.stage("discrete-geometry", |r| discrete_geometry::stage::compute(r, &loaded))?;
    let (candidates, cones) = match &options.cones {
        Some(ext) => {
            let path = std::path::Path::new(&ext.name);
            let input = cone_round::stage::ConeInput::File {
                path,
                bytes: &ext.bytes,
            };
            let cones = clock.stage_on("cone-round", true, |r| {
                cone_round::stage::compute(r, &mesh, &loaded, &geometry, input, &options.round)
            })?;
            (None, cones)
        }
        None => {
            let (cand, _) = clock.stage("cone-flatten", |_| {
                cone_flatten::stage::compute(&loaded, &options.flatten)
            })?;
            let cones = clock.stage("cone-round", |r| {
                let input = cone_round::stage::ConeInput::Candidates(&cand);
                cone_round::stage::compute(r, &mesh, &loaded, &geometry, input, &options.round)
            })?;
            (Some(cand), cones)
        }
    };
    let field = clock.stage("cross-field", |_| {
        cross_field::stage::compute(&loaded, &geometry, &cones, "cone-round")
    })?;
    let param = clock.stage("arap-global", |r| {
        arap_global::stage::compute(r, &loaded, &cones, &field, "cross-field", &options.arap)
    })?;

    let grid_options = match (options.grid, options.quads) {
        (Some(g), _) => Some(g),
        (None, true) => Some(crate::GridOptions::default()),
        (None, false) => None,
    };
    let mut arts = Artifacts {
        mesh,
        geometry,
        candidates,
        cones,
        field,
        param,
        grid_cones: None,
        grid_field: None,
        grid_param: None,
        grid: None,
        quads: None,
    };
    if let Some(g) = grid_options {
        let distance = cone_round::stage::CollapseDistance::Grid(g.density);
        let grid_cones = clock.stage("cone-round collapse", |r| {
            cone_round::stage::compute_collapse(r, &loaded, &arts.geometry, &arts.cones, distance, &options.round)
        })?;
        let grid_field = clock.stage("cross-field (grid)", |_| {
            cross_field::stage::compute(&loaded, &arts.geometry, &grid_cones, "cone-round")
        })?;
        let grid_param = clock.stage("arap-global (grid)", |r| {
            arap_global::stage::compute(r, &loaded, &grid_cones, &grid_field, "cross-field", &options.arap)
        })?;
        let grid = clock.stage("integer-grid", |r| {
            let inputs = integer_grid::stage::GridInputs {
                cones: &grid_cones,
                field: &grid_field,
                field_producer: "cross-field",
                param: &grid_param,
            };
            integer_grid::stage::compute(r, &loaded, &inputs, g.density, &g.config)
        })?;
        if options.quads {
            let quads = clock.stage("quad-extract", |_| {
                quad_extract::stage::compute(&arts.mesh.source.file_name, &loaded, &grid)
            })?;
            arts.quads = Some(quads);
        }
        arts.grid_cones = Some(grid_cones);
        arts.grid_field = Some(grid_field);
        arts.grid_param = Some(grid_param);
        arts.grid = Some(grid);
    }
    assemble(arts, &loaded, clock)
}

/// The caller's view of the payloads: indices in `param.obj`'s numbering.
fn assemble(arts: Artifacts, loaded: &mesh_io::LoadedMesh, clock: Clock) -> Result<Parametrization, Error> {
    let Clock { seconds, diagnostics } = clock;
    let m = &arts.mesh;
    let (vertices, index, _) = mesh_io::write_obj::obj_vertices(m);
    let at = |v: u32| index[v as usize];
    let faces: Vec<[u32; 3]> = m.faces.iter().map(|f| f.map(at)).collect();
    let p = &arts.param;
    let face_uvs = mesh_io::stage::face_uvs_of(m, &p.uvs, &p.corner_uv).map_err(|e| Error::ours("arap-global", e))?;
    let cones = arts
        .cones
        .cones
        .iter()
        .map(|c| Cone {
            vertex: at(c.vertex),
            k: c.k,
            angle: 2.0 * std::f64::consts::PI - f64::from(c.k) * std::f64::consts::FRAC_PI_2,
        })
        .collect();
    let seams = arts
        .field
        .seam_edges
        .iter()
        .map(|&e| loaded.mesh.edge_vertices(EdgeId(e)).map(|v| at(v.0)))
        .collect();
    let mt = &p.metrics;
    let n_below = p.distortion.iter().filter(|&&d| d < 0.2).count();
    let stats = Stats {
        n_vertices: m.positions.len(),
        n_faces: m.faces.len(),
        n_components: m.components.len(),
        mean_distortion: mt.mean_distortion,
        area_weighted_distortion: mt.area_weighted_distortion,
        max_distortion: mt.max_distortion,
        fraction_below_0_2: n_below as f64 / p.distortion.len().max(1) as f64,
        flipped: mt.flipped,
        folded_cones: mt.folded_cones,
        n_cones: mt.n_cones,
        n_seam_edges: mt.n_seam_edges,
        max_seam_residual: mt.max_seam_residual,
        iterations: p.iterations,
        seconds,
    };
    let repairs = m
        .findings
        .iter()
        .map(|f| Repair {
            code: f.code.clone(),
            action: f.action.clone(),
            count: f.count,
        })
        .collect();
    let grid = match &arts.grid {
        Some(g) => Some(GridMap {
            face_uvs: mesh_io::stage::face_uvs_of(m, &g.uvs, &g.corner_uv)
                .map_err(|e| Error::ours("integer-grid", e))?,
            uvs: g.uvs.clone(),
            cones: g
                .cones
                .iter()
                .map(|c| GridCone {
                    vertex: at(c.vertex),
                    k: c.k,
                    uv: c.uv,
                })
                .collect(),
            scale: g.scale,
            requested_quads: g.requested_quads,
            achieved_quads: g.achieved_quads,
            mean_distortion: g.metrics.mean_distortion,
            flipped: g.metrics.flipped,
        }),
        None => None,
    };
    let quads = arts.quads.as_ref().map(|q| QuadMesh {
        positions: q.positions.clone(),
        quads: q.quads.clone(),
        irregular: q.irregular.iter().map(|i| (i.vertex, i.valence)).collect(),
        edge_length: q.edge_length,
    });
    Ok(Parametrization {
        vertices,
        faces,
        uvs: p.uvs.clone(),
        face_uvs,
        distortion: p.distortion.clone(),
        cones,
        seams,
        stats,
        repairs,
        grid,
        diagnostics,
        quads,
        artifacts: arts,
    })
}
