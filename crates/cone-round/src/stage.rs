//! The `cone-round` binary's glue (the only module here that reads or writes
//! files, through `incflat-stage`): `round` (CAND in) and `import` (a cone
//! file in) write the CONE artifact, `export` writes a JSON cone file; and the
//! exit-code class of every error of this crate.

use std::path::Path;

use incflat_artifact::{candidates::Candidates, cones::Cones, geometry::Geometry};
use incflat_mesh::{VertexData, VertexId};
use incflat_stage::{note, Density, Failing, Failure, Run, StageError};

use crate::collapse::collapse_pairs;
use crate::import::{detect_source, import_cones, ImportError};
use crate::{metric_for_cones, round_candidates, round_loops, HolonomyMetric, RoundConfig, RoundError, RoundedCones};

impl Failing for RoundError {
    fn failure(&self) -> Failure {
        match self {
            RoundError::Geometry(e) => e.failure(),
            RoundError::Solve { source, .. } if source.is_breakdown() => Failure::Numerical,
            RoundError::Solve { .. } => Failure::Internal,
            // A CAND artifact's candidates come from cone-flatten, and imported
            // cones are checked at import: either failing here is our bug.
            RoundError::BadCandidate { .. } | RoundError::GaussBonnet { .. } | RoundError::Internal(_) => {
                Failure::Internal
            }
            // The rounding or its metric broke down on valid input.
            RoundError::ConeTooLarge { .. } | RoundError::Metric(_) => Failure::Numerical,
            // Artifacts that do not fit their mesh.
            RoundError::PhiLength { .. } | RoundError::Chain { .. } => Failure::InvalidInput,
        }
    }
}

impl Failing for ImportError {
    /// Every import error is about the user's cone file.
    fn failure(&self) -> Failure {
        Failure::InvalidInput
    }
}

/// The files every CONE-writing subcommand takes.
pub struct Files<'a> {
    /// The MESH artifact.
    pub mesh: &'a Path,
    /// The GEOM artifact of the same mesh.
    pub geometry: &'a Path,
    /// The CONE artifact to write.
    pub output: &'a Path,
}

/// Where the cones come from.
pub enum Source<'a> {
    /// A CAND artifact (greedy rounding and relocation).
    Candidates(&'a Path),
    /// A cone file of another method (our JSON, `_Th_hat`, `.sings`, `.rawfield`).
    File(&'a Path),
}

/// `cone-round round` and `cone-round import`.
pub fn run(files: &Files<'_>, source: Source<'_>, cfg: &RoundConfig) -> Result<(), StageError> {
    let mut run = Run::new("cone-round", env!("CARGO_PKG_VERSION"));
    let (mesh_art, loaded) = mesh_io::read_mesh(&mut run, files.mesh)?;
    let geom_art = run.input::<Geometry>(files.geometry, "geometry")?;
    let cand;
    let bytes;
    let input = match source {
        Source::Candidates(path) => {
            cand = run.input::<Candidates>(path, "candidates")?;
            ConeInput::Candidates(&cand.payload)
        }
        Source::File(path) => {
            // The format first: an unknown one is invalid input, missing or not.
            if detect_source(&incflat_stage::base_name(path)).is_none() {
                return Err(unknown_format(path));
            }
            bytes = incflat_stage::read_file(path)?;
            run.file_input("cones", path, incflat_artifact::sha256(&bytes));
            ConeInput::File { path, bytes: &bytes }
        }
    };
    let payload = compute(&mut run, &mesh_art.payload, &loaded, &geom_art.payload, input, cfg)?;
    run.write(files.output, cfg, &payload)
}

fn unknown_format(path: &Path) -> StageError {
    StageError::input(anyhow::anyhow!(
        "cannot tell the format of `{}`: use *.json, *_Th_hat, *.sings or *.rawfield",
        path.display()
    ))
}

/// Where the cones of [`compute`] come from, in memory.
pub enum ConeInput<'a> {
    /// A CAND payload (greedy rounding and relocation).
    Candidates(&'a incflat_artifact::candidates::v1::Candidates),
    /// The bytes of a cone file of another method; its name tells the format.
    File {
        /// The file's path (its name tells the format; messages show it).
        path: &'a Path,
        /// Its content.
        bytes: &'a [u8],
    },
}

/// The CONE payload of `input` on a loaded mesh (`mesh` is its MESH payload,
/// `geometry` its GEOM payload): rounding or import, then the loop
/// holonomies; diagnostics go into `run`, the summary to stderr. What [`run`]
/// writes, without files (the `incflat` facade calls it in memory).
pub fn compute(
    run: &mut Run,
    mesh: &incflat_artifact::mesh::Mesh,
    loaded: &mesh_io::LoadedMesh,
    geometry: &incflat_artifact::geometry::v1::Geometry,
    input: ConeInput<'_>,
    cfg: &RoundConfig,
) -> Result<incflat_artifact::cones::v1::Cones, StageError> {
    let stored = discrete_geometry::artifact::from_payload(&loaded.mesh, geometry)
        .map_err(|e| StageError::of(e, "loading the GEOM artifact"))?;
    let (origin, rounded): (String, RoundedCones) = match input {
        ConeInput::Candidates(cand) => {
            if cand.phi.len() != loaded.mesh.n_vertices() {
                return Err(StageError::input(anyhow::anyhow!(
                    "the CAND artifact's phi does not match the mesh"
                )));
            }
            let ids: Vec<VertexId> = cand.candidates.iter().map(|c| VertexId(c.vertex)).collect();
            let phi0 = VertexData::from_vec(cand.phi.clone());
            (
                "rounding".into(),
                round_candidates(&loaded.mesh, &loaded.positions, &ids, &phi0, cfg)?,
            )
        }
        ConeInput::File { path, bytes } => {
            let kind = detect_source(&incflat_stage::base_name(path)).ok_or_else(|| unknown_format(path))?;
            let imported = import_cones(bytes, kind, &loaded.mesh, &loaded.positions, &mesh.vertex_of_input)
                .map_err(|e| StageError::of(e, format!("importing `{}`", path.display())))?;
            for n in &imported.notes {
                note(&format!("cone-round import: {n}"));
            }
            let r = metric_for_cones(&loaded.mesh, &loaded.positions, &imported.cones, cfg)?;
            (format!("import:{}", kind.name()), r)
        }
    };
    let (loops, metric) = round_loops(&loaded.mesh, &loaded.positions, &rounded.phi, &stored.generators)?;
    for d in diagnostics(&rounded, metric) {
        note(&format!("cone-round: {d}"));
        run.diagnose(d);
    }
    let payload = crate::artifact::to_payload(&origin, &rounded, &loops);
    note(&summary(&origin, &payload));
    Ok(payload)
}

/// The provenance diagnostics: the holonomy metric, and per component the
/// relocation's moves and notes.
fn diagnostics(rounded: &RoundedCones, metric: HolonomyMetric) -> Vec<String> {
    let mut out: Vec<String> = match metric {
        HolonomyMetric::ScaledLengths => vec![],
        HolonomyMetric::Linearized => vec![
            "loop holonomies use the linearized angles: the scaled edge lengths violate the triangle inequality".into(),
        ],
    };
    let plural = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
    for (i, c) in rounded.components.iter().enumerate() {
        for w in &c.rounding_notes {
            out.push(format!("component {i}: rounding: {w}"));
        }
        if let Some(r) = &c.relocation {
            out.push(format!(
                "component {i}: relocation: {} in {} ({} in {}, {} recomputed), energy {:.6e} -> {:.6e}",
                plural(r.moves, "move"),
                plural(r.sweeps, "sweep"),
                plural(r.columns, "column"),
                plural(r.batches, "batch").replace("batchs", "batches"),
                r.recomputed,
                r.energy_before,
                r.energy_after
            ));
        }
        for w in &c.relocation_notes {
            out.push(format!("component {i}: relocation: {w}"));
        }
    }
    out
}

fn summary(origin: &str, payload: &incflat_artifact::cones::v1::Cones) -> String {
    let mut s = format!("cone-round ({origin}): {} cones", payload.cones.len());
    for (i, c) in payload.components.iter().enumerate().take(20) {
        s += &format!(
            "\n  component {i}: {} cones, sum k = {} (4 chi = {}, boundary loops {}), energy {:.6e}",
            c.n_cones, c.sum_k, c.four_chi, c.n_boundary_loops, c.energy
        );
    }
    if !payload.loops.is_empty() {
        let ks: Vec<String> = payload.loops.iter().map(|l| format!("{}", l.k)).collect();
        s += &format!("\n  loop holonomies (multiples of pi/2): [{}]", ks.join(", "));
    }
    s
}

/// The collapse distance of a grid density, in grid edges. Cones closer than
/// this either cancel (opposite signs) or are moved apart (same sign). One grid
/// edge is the least that lets two cones sit on distinct grid vertices; at the
/// coarsest densities tested (about 25 quads per cone) two edges were needed
/// for a fold-free integer map on elephant, while at the default density it
/// cancels only the pairs the seamless map barely separates.
pub const COLLAPSE_GRID_EDGES: f64 = 2.0;

/// How far apart cones must be to survive the collapse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CollapseDistance {
    /// In mesh units.
    Absolute(f64),
    /// One grid edge of this density (its length from the mesh's area).
    Grid(Density),
}

/// `cone-round collapse`: cancels the `+1`/`-1` cone pairs of a CONE artifact
/// closer than the distance (see [`crate::collapse`]), solves the metric of the
/// cones that remain and rounds the loop holonomies again. When no pair is
/// that close the cones, their metric and loops are written unchanged, so the
/// stages after it give the seamless pipeline's results.
pub fn collapse(
    files: &Files<'_>,
    cones: &Path,
    distance: CollapseDistance,
    cfg: &RoundConfig,
) -> Result<(), StageError> {
    let mut run = Run::new("cone-round", env!("CARGO_PKG_VERSION"));
    let (_, loaded) = mesh_io::read_mesh(&mut run, files.mesh)?;
    let geom_art = run.input::<Geometry>(files.geometry, "geometry")?;
    let cone_art = run.input::<Cones>(cones, "cones")?;
    let payload = compute_collapse(&mut run, &loaded, &geom_art.payload, &cone_art.payload, distance, cfg)
        .map_err(|e| e.context(format!("collapsing the cones of `{}`", cones.display())))?;
    run.write(files.output, cfg, &payload)
}

/// The CONE payload of [`collapse`] on a loaded mesh, from its GEOM payload
/// and the CONE payload `input`; diagnostics go into `run`. Without files
/// (the `incflat` facade calls it in memory).
pub fn compute_collapse(
    run: &mut Run,
    loaded: &mesh_io::LoadedMesh,
    geometry: &incflat_artifact::geometry::v1::Geometry,
    input: &incflat_artifact::cones::v1::Cones,
    distance: CollapseDistance,
    cfg: &RoundConfig,
) -> Result<incflat_artifact::cones::v1::Cones, StageError> {
    let stored = discrete_geometry::artifact::from_payload(&loaded.mesh, geometry)
        .map_err(|e| StageError::of(e, "loading the GEOM artifact"))?;
    let geom = discrete_geometry::Geometry::mollified(&loaded.mesh, &loaded.positions)?;
    let list = mesh_io::stage::cone_list(input);
    if let Some(&(v, _)) = list.iter().find(|c| c.0.index() >= loaded.mesh.n_vertices()) {
        return Err(StageError::input(anyhow::anyhow!("cone vertex {v} is out of range")));
    }
    let lengths = geom.edge_lengths().as_slice();
    let curvature = geom.vertex_curvatures().as_slice();
    let area: f64 = geom.face_areas().iter().sum();
    let (d, c) = match distance {
        CollapseDistance::Absolute(d) if d.is_finite() && d >= 0.0 => {
            (d, collapse_pairs(&loaded.mesh, lengths, curvature, &list, d))
        }
        CollapseDistance::Absolute(d) => {
            return Err(StageError::input(anyhow::anyhow!(
                "--distance {d}: the collapse distance must be a finite number >= 0 (mesh units)"
            )))
        }
        CollapseDistance::Grid(g) => {
            // Two grid edges (see `COLLAPSE_GRID_EDGES`).
            // The default density depends on the cones that remain: collapse
            // at the density of the current count until the count is stable
            // (it only falls), so integer-grid, counting the cones it gets,
            // asks for the density the collapse used.
            let mut count = list.len();
            loop {
                let d = COLLAPSE_GRID_EDGES * g.edge_length(area, count);
                let c = collapse_pairs(&loaded.mesh, lengths, curvature, &list, d);
                if c.kept.len() == count || !matches!(g, Density::Default) {
                    break (d, c);
                }
                count = c.kept.len();
            }
        }
    };
    let mut line = format!(
        "collapse: {} +1/-1 pair{} closer than {d:.6e} cancelled, {} cone{} moved away from a cone of the same sign \
         ({} -> {} cones)",
        c.pairs.len(),
        if c.pairs.len() == 1 { "" } else { "s" },
        c.moved.len(),
        if c.moved.len() == 1 { "" } else { "s" },
        list.len(),
        c.kept.len()
    );
    for (a, b, dist) in c.pairs.iter().take(5) {
        line += &format!("; {a} and {b} at {dist:.3e}");
    }
    for (a, b) in c.moved.iter().take(5) {
        line += &format!("; {a} moved to {b}");
    }
    run.diagnose(line.clone());
    note(&format!("cone-round: {line}"));
    let payload = if c.pairs.is_empty() && c.moved.is_empty() {
        input.clone()
    } else {
        let rounded = metric_for_cones(&loaded.mesh, &loaded.positions, &c.kept, cfg)?;
        let (loops, metric) = round_loops(&loaded.mesh, &loaded.positions, &rounded.phi, &stored.generators)?;
        for d in diagnostics(&rounded, metric) {
            note(&format!("cone-round: {d}"));
            run.diagnose(d);
        }
        let mut p = crate::artifact::to_payload(&format!("{}+collapse", input.origin), &rounded, &loops);
        p.rounding = input.rounding.clone();
        p
    };
    note(&summary(&payload.origin, &payload));
    Ok(payload)
}

/// `cone-round export`: a CONE artifact's cones as our JSON cone file (input-file vertex indices).
pub fn export(mesh: &Path, cones: &Path, output: &Path) -> Result<(), StageError> {
    let mut run = Run::new("cone-round", env!("CARGO_PKG_VERSION"));
    let mesh_art = run.mesh(mesh)?;
    let cone_art = run.input::<Cones>(cones, "cones")?;
    let m = &mesh_art.payload;
    let mut list = Vec::with_capacity(cone_art.payload.cones.len());
    for c in &cone_art.payload.cones {
        if c.vertex as usize >= m.input_vertex.len() {
            return Err(StageError::input(anyhow::anyhow!(
                "`{}`: cone vertex {} is out of range (the mesh has {} vertices)",
                cones.display(),
                c.vertex,
                m.input_vertex.len()
            )));
        }
        list.push((VertexId(c.vertex), c.k));
    }
    let text = crate::import::cones_to_json(&list, &m.input_vertex, m.vertex_of_input.len(), m.faces.len());
    incflat_stage::write_file(output, text.as_bytes())?;
    note(&format!(
        "cone-round export: {} cones -> {}",
        list.len(),
        output.display()
    ));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use incflat_solver::SolveError;

    /// Failures of ours are never exit code 2.
    #[test]
    fn internal_failures_are_not_invalid_input() {
        let ours = [
            RoundError::Internal("x".into()),
            RoundError::BadCandidate {
                vertex: VertexId(0),
                why: "listed twice",
            },
            RoundError::GaussBonnet {
                component: 0,
                chi: 2,
                sum_k: 7,
            },
            RoundError::Solve {
                component: 0,
                source: SolveError::NotConstrainable { vertex: 3 },
            },
        ];
        for e in ours {
            assert_eq!(e.failure(), Failure::Internal, "{e}");
        }
        let solve = RoundError::Solve {
            component: 0,
            source: SolveError::Factorization("x".into()),
        };
        assert_eq!(solve.failure(), Failure::Numerical);
        let k = RoundError::ConeTooLarge {
            vertex: VertexId(0),
            k: 4,
        };
        assert_eq!(k.failure(), Failure::Numerical);
    }
}
