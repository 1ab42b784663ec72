//! # incflat: one call from a triangle mesh to its seamless parametrization
//!
//! The facade of the incflat pipeline (Myles and Zorin, *Global
//! Parametrization by Incremental Flattening*): [`parametrize`] runs the same
//! stage libraries as `make run`, in the same order and with the same
//! configurations, in one process with no files in between, and returns
//! exactly the UVs `make run` writes to `param.obj` (the same `f64`s). With
//! [`Options::grid`] and [`Options::quads`] it goes on like `make grid` and
//! `make quads`. The facade adds no algorithm of its own: every number comes
//! from a stage's `stage::compute`, the function its binary runs between
//! reading and writing artifacts.
//!
//! ```
//! // A regular octahedron: 6 vertices, 8 triangles.
//! let positions = vec![
//!     [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0],
//!     [0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0],
//! ];
//! let triangles = vec![
//!     [0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
//!     [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5],
//! ];
//! let p = incflat::parametrize(&positions, &triangles, &incflat::Options::default())?;
//! // Every vertex has curvature 2 pi / 3; the cones carry 4 chi = 8 quarter turns.
//! assert_eq!(p.cones.iter().map(|c| c.k).sum::<i32>(), 8);
//! assert_eq!(p.face_uvs.len(), 8);
//! assert_eq!(p.stats.flipped, 0);
//! assert!(p.stats.max_seam_residual < 1e-9);
//! # Ok::<(), incflat::Error>(())
//! ```
//!
//! The UVs are per wedge (a vertex has one UV per side of the seams through
//! it): `face_uvs[f][i]` is the index into `uvs` of corner `i` of
//! `faces[f]`, and `vertices`/`faces` are the `v` and `f` lines of
//! `param.obj` (the input's vertices and triangles when nothing was
//! repaired).
//!
//! Errors carry the stages' messages and their class ([`ErrorKind`]): invalid
//! input names the offending vertex or face; an internal or numerical failure
//! says that the input was fine.

mod pipeline;
pub mod stage;

/// The README's Rust quick start (its ```rust blocks), compiled and run as
/// doc tests.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeDoctests;

use std::path::Path;

use serde::Serialize;

pub use arap_global::ArapConfig;
pub use cone_flatten::FlattenConfig;
pub use cone_round::RoundConfig;
pub use incflat_stage::Density;
pub use integer_grid::GridConfig;
pub use mesh_io::CleanOptions;
pub use pipeline::Artifacts;

/// Everything the stage configurations expose, plus the choices `make`
/// makes through its variables. `Options::default()` is `make run` with the
/// shipped `config/*.toml` (which equal the defaults; a test checks it).
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// Import: `weld` (`make run WELD=1`), `strict` (refuse to repair).
    pub clean: CleanOptions,
    /// `cone-flatten` (`config/cone-flatten.toml`).
    pub flatten: FlattenConfig,
    /// `cone-round` (`config/cone-round.toml`; also the grid's cone collapse).
    pub round: RoundConfig,
    /// `arap-global` (`config/arap-global.toml`).
    pub arap: ArapConfig,
    /// Cones of another method in place of flattening and rounding
    /// (`make run CONES=...`).
    pub cones: Option<ExternalCones>,
    /// The integer-grid map too (`make grid`).
    pub grid: Option<GridOptions>,
    /// The quad mesh too (`make quads`); implies the grid map (at the default
    /// density when [`Options::grid`] is `None`).
    pub quads: bool,
    /// Print the stages' progress and summary lines on stderr, as the
    /// binaries do (off by default: a library call prints nothing).
    pub verbose: bool,
}

/// The integer-grid step's density and configuration.
#[derive(Clone, Copy, Debug)]
pub struct GridOptions {
    /// Quad count, edge length or the default `max(4000, 400 per cone)` quads
    /// (`make grid GRID_ARGS="--quads N"` or `"--edge H"`).
    pub density: Density,
    /// `integer-grid` (`config/integer-grid.toml`).
    pub config: GridConfig,
}

impl Default for GridOptions {
    fn default() -> Self {
        Self {
            density: Density::Default,
            config: GridConfig::default(),
        }
    }
}

/// A cone file of another method: our JSON, `*_Th_hat`, Directional `.sings`
/// or `.rawfield`; the name tells the format.
#[derive(Clone, Debug)]
pub struct ExternalCones {
    /// The file's name (its ending tells the format).
    pub name: String,
    /// Its content.
    pub bytes: Vec<u8>,
}

impl ExternalCones {
    /// Reads a cone file.
    pub fn read(path: &Path) -> Result<Self, Error> {
        let bytes = incflat_stage::read_file(path).map_err(|e| Error::of("cone-round", e))?;
        Ok(Self {
            name: path.display().to_string(),
            bytes,
        })
    }
}

impl Options {
    /// Overrides fields of one stage's configuration from a JSON object (the
    /// keys of its TOML file): `section` is `clean`, `cone-flatten`,
    /// `cone-round`, `arap-global` or `integer-grid` (which also turns the
    /// grid step on, at the default density unless set). Unknown keys and
    /// values of the wrong type are invalid input.
    ///
    /// ```
    /// let mut o = incflat::Options::default();
    /// o.configure("arap-global", r#"{"max_iterations": 50}"#)?;
    /// assert_eq!(o.arap.max_iterations, 50);
    /// assert!(o.configure("arap-global", r#"{"max_iteration": 50}"#).is_err());
    /// # Ok::<(), incflat::Error>(())
    /// ```
    pub fn configure(&mut self, section: &str, json: &str) -> Result<(), Error> {
        let overrides: serde_json::Value = serde_json::from_str(json)
            .map_err(|e| Error::invalid("options", format!("{section}: not a JSON object: {e}")))?;
        match section {
            "clean" => self.clean = overlay(section, &self.clean, &overrides)?,
            "cone-flatten" => self.flatten = overlay(section, &self.flatten, &overrides)?,
            "cone-round" => self.round = overlay(section, &self.round, &overrides)?,
            "arap-global" => self.arap = overlay(section, &self.arap, &overrides)?,
            "integer-grid" => {
                let mut g = self.grid.unwrap_or_default();
                g.config = overlay(section, &g.config, &overrides)?;
                self.grid = Some(g);
            }
            _ => {
                return Err(Error::invalid(
                    "options",
                    format!(
                        "unknown section `{section}`: use clean, cone-flatten, cone-round, arap-global or integer-grid"
                    ),
                ))
            }
        }
        Ok(())
    }
}

/// `base` with the fields of the JSON object `overrides` replaced.
fn overlay<C: Serialize + serde::de::DeserializeOwned>(
    section: &str,
    base: &C,
    overrides: &serde_json::Value,
) -> Result<C, Error> {
    let bad = |m: String| Error::invalid("options", format!("{section}: {m}"));
    let serde_json::Value::Object(o) = overrides else {
        return Err(bad(format!("expected a JSON object, got `{overrides}`")));
    };
    let mut v = serde_json::to_value(base).map_err(|e| Error::internal("options", e.to_string()))?;
    if let serde_json::Value::Object(b) = &mut v {
        for (k, x) in o {
            b.insert(k.clone(), x.clone());
        }
    }
    serde_json::from_value(v).map_err(|e| bad(e.to_string()))
}

/// A seamless parametrization and what came with it.
#[derive(Clone, Debug)]
pub struct Parametrization {
    /// Vertex positions: `param.obj`'s `v` lines (the input's vertices, unused
    /// ones included, when the mesh was repaired without losing track of them).
    pub vertices: Vec<[f64; 3]>,
    /// Triangles as indices into `vertices`: `param.obj`'s faces.
    pub faces: Vec<[u32; 3]>,
    /// UVs, one per wedge: `param.obj`'s `vt` lines, in order.
    pub uvs: Vec<[f64; 2]>,
    /// Per face of `faces`, the index into `uvs` of each corner.
    pub face_uvs: Vec<[u32; 3]>,
    /// Per face of `faces`, the distortion `min_R ||J - R||_F`.
    pub distortion: Vec<f64>,
    /// The cones.
    pub cones: Vec<Cone>,
    /// The seam edges, as pairs of indices into `vertices`.
    pub seams: Vec<[u32; 2]>,
    /// Quality, counts and timings.
    pub stats: Stats,
    /// What the import repaired (empty for a clean mesh).
    pub repairs: Vec<Repair>,
    /// The integer-grid map, when asked for.
    pub grid: Option<GridMap>,
    /// The stages' diagnostics and warnings, `stage: line` (what the stage
    /// binaries record in their artifacts' provenance).
    pub diagnostics: Vec<String>,
    /// The quad mesh, when asked for.
    pub quads: Option<QuadMesh>,
    /// Every stage's output, as the artifact payloads `make` would write.
    pub artifacts: Artifacts,
}

/// A cone: curvature `k pi / 2`, cone angle `2 pi - k pi / 2`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Cone {
    /// Index into [`Parametrization::vertices`].
    pub vertex: u32,
    /// Cone index (quarter turns of curvature).
    pub k: i32,
    /// Cone angle in radians.
    pub angle: f64,
}

/// One kind of repair the import made.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Repair {
    /// Stable code (`duplicate-positions`, `flipped-faces`, ...).
    pub code: String,
    /// `dropped`, `fixed`, `welded`, `reported` or `triangulated`.
    pub action: String,
    /// How many elements.
    pub count: u64,
}

/// The seamless map's quality (arap-global's summary line), counts and the
/// time of each stage.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stats {
    /// Mesh vertices (after cleaning).
    pub n_vertices: usize,
    /// Mesh triangles.
    pub n_faces: usize,
    /// Connected components.
    pub n_components: usize,
    /// Mean per-face distortion `min_R ||J - R||_F`.
    pub mean_distortion: f64,
    /// Area-weighted mean distortion.
    pub area_weighted_distortion: f64,
    /// Largest distortion.
    pub max_distortion: f64,
    /// Fraction of faces with distortion below 0.2.
    pub fraction_below_0_2: f64,
    /// Inverted triangles.
    pub flipped: u64,
    /// Cones whose fan folds over (a branch point).
    pub folded_cones: u64,
    /// Cones.
    pub n_cones: u64,
    /// Seam edges.
    pub n_seam_edges: u64,
    /// Largest seam residual (UV units).
    pub max_seam_residual: f64,
    /// ARAP iterations.
    pub iterations: u32,
    /// Seconds per stage, in pipeline order.
    pub seconds: Vec<(String, f64)>,
}

/// An integer-grid map: UVs in grid units, integer seam translations and
/// cone positions.
#[derive(Clone, Debug)]
pub struct GridMap {
    /// UVs per wedge (grid units: one unit is one quad edge).
    pub uvs: Vec<[f64; 2]>,
    /// Per face of [`Parametrization::faces`], the index into `uvs` of each corner.
    pub face_uvs: Vec<[u32; 3]>,
    /// The cones after the collapse, with their integer UVs.
    pub cones: Vec<GridCone>,
    /// Grid units per mesh unit.
    pub scale: f64,
    /// Quads asked for.
    pub requested_quads: f64,
    /// Quads the map has (its UV area).
    pub achieved_quads: f64,
    /// Mean distortion (in grid units rescaled to the mesh).
    pub mean_distortion: f64,
    /// Inverted triangles (0 for a valid map).
    pub flipped: u64,
}

/// A cone of the integer-grid map.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct GridCone {
    /// Index into [`Parametrization::vertices`].
    pub vertex: u32,
    /// Cone index.
    pub k: i32,
    /// Its UV (integers).
    pub uv: [i64; 2],
}

/// A quad mesh read off the integer-grid map.
#[derive(Clone, Debug)]
pub struct QuadMesh {
    /// Vertex positions.
    pub positions: Vec<[f64; 3]>,
    /// Quads, counter-clockwise.
    pub quads: Vec<[u32; 4]>,
    /// Irregular vertices as (vertex, valence): exactly the cones.
    pub irregular: Vec<(u32, u32)>,
    /// Quad edge length in mesh units.
    pub edge_length: f64,
}

/// The class of an [`Error`]: the stage binaries' own classes (`InvalidInput`
/// exit code 2, `Io` and `Internal` 1, `Numerical` 3).
pub use incflat_stage::Failure as ErrorKind;

/// A failure of a stage, with its message.
#[derive(Debug)]
pub struct Error {
    kind: ErrorKind,
    stage: &'static str,
    message: String,
}

impl Error {
    /// The class.
    pub fn kind(&self) -> ErrorKind {
        self.kind
    }
    /// The stage that failed (`mesh-io`, `cone-flatten`, ...).
    pub fn stage(&self) -> &'static str {
        self.stage
    }
    /// The message, without the stage's name.
    pub fn message(&self) -> &str {
        &self.message
    }
    /// The binaries' exit code for this error.
    pub fn exit_code(&self) -> u8 {
        self.kind.code()
    }
    /// A stage's error, classified like its binary's exit code.
    pub fn from_stage(stage: &'static str, e: incflat_stage::StageError) -> Self {
        Self::of(stage, e)
    }
    pub(crate) fn of(stage: &'static str, e: incflat_stage::StageError) -> Self {
        Self {
            kind: e.failure,
            stage,
            message: e.message(stage),
        }
    }
    /// A stage's error on payloads that our own stages made: invalid input
    /// there is an inconsistency between our stages, so our bug.
    pub(crate) fn ours(stage: &'static str, e: incflat_stage::StageError) -> Self {
        if e.failure == incflat_stage::Failure::InvalidInput {
            let detail = e.message(stage);
            Self::internal(
                stage,
                format!("an artifact made by another stage of ours was rejected: {detail}"),
            )
        } else {
            Self::of(stage, e)
        }
    }
    pub(crate) fn invalid(stage: &'static str, message: String) -> Self {
        Self {
            kind: ErrorKind::InvalidInput,
            stage,
            message,
        }
    }
    /// Our bug, with the stages' wording of what that means and what to report.
    pub(crate) fn internal(stage: &'static str, message: String) -> Self {
        Self::of(stage, incflat_stage::StageError::internal(anyhow::anyhow!(message)))
    }
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.stage, self.message)
    }
}

impl std::error::Error for Error {}

/// Parametrizes a mesh given as arrays: vertex positions and triangles
/// (0-based indices into `positions`). The mesh goes through `mesh-io`'s
/// validation and repair first, exactly as a file would (errors name `input
/// vertex i` and `input face i`), then through every stage.
pub fn parametrize(
    positions: &[[f64; 3]],
    triangles: &[[i64; 3]],
    options: &Options,
) -> Result<Parametrization, Error> {
    guarded(options, || {
        let t = std::time::Instant::now();
        let (_, mesh) = mesh_io::import_arrays(positions, triangles, "arrays", &options.clean)
            .map_err(|e| Error::of("mesh-io", incflat_stage::StageError::of(e, "validating the arrays")))?;
        pipeline::run(mesh, t.elapsed().as_secs_f64(), options)
    })
}

/// Parametrizes a mesh file (OBJ, OFF, PLY, glTF/GLB): what `make run
/// MESH=path` computes.
pub fn parametrize_file(path: &Path, options: &Options) -> Result<Parametrization, Error> {
    guarded(options, || {
        let t = std::time::Instant::now();
        let read = mesh_io::input::read_path(path).map_err(|e| {
            Error::of(
                "mesh-io",
                incflat_stage::StageError::of(e, format!("reading `{}`", path.display())),
            )
        })?;
        let (_, mesh) = mesh_io::import(&read, &incflat_stage::base_name(path), &options.clean).map_err(|e| {
            Error::of(
                "mesh-io",
                incflat_stage::StageError::of(e, format!("validating `{}`", path.display())),
            )
        })?;
        pipeline::run(mesh, t.elapsed().as_secs_f64(), options)
    })
}

/// Runs `f` quietly unless `options.verbose`, and turns a panic (a bug of
/// ours: no input may cause one) into an internal [`Error`] instead of
/// unwinding into the caller (a Python interpreter, say).
fn guarded(options: &Options, f: impl FnOnce() -> Result<Parametrization, Error>) -> Result<Parametrization, Error> {
    let run = std::panic::AssertUnwindSafe(|| incflat_stage::quietly(!options.verbose, f));
    std::panic::catch_unwind(run).unwrap_or_else(|panic| {
        let what = panic
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic".into());
        Err(Error::internal("incflat", format!("a stage panicked: {what}")))
    })
}
