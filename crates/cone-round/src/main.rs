//! The `cone-round` binary: `cone-round round` (CAND in) and `cone-round
//! import` (an external cone file in) both write the CONE artifact.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use cone_round::import::{detect_source, import_cones};
use cone_round::{metric_for_cones, round_candidates, round_loops, RoundConfig, RoundError, RoundedCones};
use incflat_artifact::{candidates::Candidates, geometry::Geometry, mesh::Mesh, ProvenanceInput};
use incflat_mesh::{VertexData, VertexId};
use incflat_stage::{note, StageError};

/// Round cone curvatures to multiples of pi/2 and loop holonomies (Myles &
/// Zorin, section 5), or import cones made by another method.
///
/// Both subcommands write the CONE artifact: cones (vertex, k) with cone angle
/// 2 pi - k pi/2, the rounded holonomy of every GEOM generator loop, the final
/// log scale factor phi, and (for `round`) the rounding order with the energy
/// after each step. `round` then relocates the cones (not in the paper): a cone
/// moves to a neighbouring vertex while that lowers the rounding energy
/// sum A phi^2 (config `relocate = false` turns this off). `export` writes a
/// CONE artifact's cones as a JSON cone file that `import` reads back.
///
/// Exit codes: 0 success; 1 I/O error; 2 invalid input (bad or mismatched
/// artifacts, malformed cone files: the message names the line, a vertex out of
/// range, Gauss-Bonnet violated); 3 numerical failure.
#[derive(Parser)]
#[command(version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args)]
struct Common {
    /// The MESH artifact.
    #[arg(long)]
    mesh: PathBuf,
    /// The GEOM artifact of the same mesh (its generator loops are rounded).
    #[arg(long)]
    geometry: PathBuf,
    /// The CONE artifact to write.
    #[arg(short, long)]
    output: PathBuf,
    /// A TOML config (fields: solver = "incremental" | "naive", max_index,
    /// relocate, relocate_sweeps; see config/cone-round.toml).
    #[arg(long)]
    config: Option<PathBuf>,
}

#[derive(Subcommand)]
enum Command {
    /// Greedy rounding of the cone candidates of a CAND artifact (cone-flatten).
    Round {
        #[command(flatten)]
        common: Common,
        /// The CAND artifact of the same mesh.
        #[arg(long)]
        candidates: PathBuf,
    },
    /// Import cones from another method: our JSON format (`*.json`, see
    /// docs/formats.md), per-vertex target angles (`*_Th_hat`), Directional
    /// singularities (`*.sings`) or a Directional cross-field (`*.rawfield`).
    /// Vertex indices refer to the input mesh file's vertices.
    Import {
        #[command(flatten)]
        common: Common,
        /// The cone file.
        #[arg(long)]
        cones: PathBuf,
    },
    /// Write the cones of a CONE artifact as our JSON cone file (input-file
    /// vertex indices; docs/formats.md), e.g. to edit them and import them back.
    Export {
        /// The MESH artifact the cones belong to.
        #[arg(long)]
        mesh: PathBuf,
        /// The CONE artifact.
        #[arg(long)]
        cones: PathBuf,
        /// The JSON file to write.
        #[arg(short, long)]
        output: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    incflat_stage::run(|| match &cli.command {
        Command::Round { common, candidates } => run(common, Source::Candidates(candidates)),
        Command::Import { common, cones } => run(common, Source::File(cones)),
        Command::Export { mesh, cones, output } => export(mesh, cones, output),
    })
}

fn export(mesh: &Path, cones: &Path, output: &Path) -> Result<(), StageError> {
    let (mesh_art, _) = incflat_stage::read_input::<Mesh>(mesh, "mesh")?;
    let (cone_art, _) =
        incflat_stage::read_input_for_mesh::<incflat_artifact::cones::Cones>(cones, "cones", &mesh_art.payload_digest)?;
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
    let text = cone_round::import::cones_to_json(&list, &m.input_vertex, m.vertex_of_input.len(), m.faces.len());
    incflat_artifact::write_atomic(output, text.as_bytes())?;
    note(&format!(
        "cone-round export: {} cones -> {}",
        list.len(),
        output.display()
    ));
    Ok(())
}

enum Source<'a> {
    Candidates(&'a Path),
    File(&'a Path),
}

fn numerical(e: RoundError) -> StageError {
    match e {
        RoundError::Solve { .. } | RoundError::Metric(_) => StageError::numerical(e),
        RoundError::Internal(_) => StageError::other(e),
        _ => StageError::input(e),
    }
}

fn run(common: &Common, source: Source<'_>) -> Result<(), StageError> {
    let cfg: RoundConfig = incflat_stage::load_config(common.config.as_deref())?;
    let (mesh_art, mesh_input) = incflat_stage::read_input::<Mesh>(&common.mesh, "mesh")?;
    let digest = mesh_art.payload_digest;
    let (geom_art, geom_input) = incflat_stage::read_input_for_mesh::<Geometry>(&common.geometry, "geometry", &digest)?;
    let loaded = mesh_io::from_artifact(&mesh_art.payload)
        .map_err(|e| StageError::input(e).context(format!("loading `{}`", common.mesh.display())))?;
    let stored = discrete_geometry::artifact::from_payload(&loaded.mesh, &geom_art.payload)
        .map_err(|e| StageError::input(e).context(format!("loading `{}`", common.geometry.display())))?;
    let mut inputs = vec![mesh_input, geom_input];
    let (origin, rounded): (String, RoundedCones) = match source {
        Source::Candidates(path) => {
            let (cand, input) = incflat_stage::read_input_for_mesh::<Candidates>(path, "candidates", &digest)?;
            inputs.push(input);
            if cand.payload.phi.len() != loaded.mesh.n_vertices() {
                return Err(StageError::input(anyhow::anyhow!(
                    "the CAND artifact's phi does not match the mesh"
                )));
            }
            let ids: Vec<VertexId> = cand.payload.candidates.iter().map(|c| VertexId(c.vertex)).collect();
            let phi0 = VertexData::from_vec(cand.payload.phi.clone());
            let r = round_candidates(&loaded.mesh, &loaded.positions, &ids, &phi0, &cfg).map_err(numerical)?;
            ("rounding".into(), r)
        }
        Source::File(path) => {
            let name = incflat_stage::base_name(path);
            let kind = detect_source(&name).ok_or_else(|| {
                StageError::input(anyhow::anyhow!(
                    "cannot tell the format of `{}`: use *.json, *_Th_hat, *.sings or *.rawfield",
                    path.display()
                ))
            })?;
            let bytes = std::fs::read(path)
                .map_err(|e| StageError::other(e).context(format!("cannot read `{}`", path.display())))?;
            inputs.push(ProvenanceInput {
                role: "cones".into(),
                kind: "FILE".into(),
                name: name.clone(),
                digest: incflat_artifact::sha256(&bytes),
            });
            let imported = import_cones(
                &bytes,
                kind,
                &loaded.mesh,
                &loaded.positions,
                &mesh_art.payload.vertex_of_input,
            )
            .map_err(|e| StageError::input(e).context(format!("importing `{}`", path.display())))?;
            for n in &imported.notes {
                note(&format!("cone-round import: {n}"));
            }
            let r = metric_for_cones(&loaded.mesh, &loaded.positions, &imported.cones, &cfg).map_err(numerical)?;
            (format!("import:{}", kind.name()), r)
        }
    };
    let (loops, metric) =
        round_loops(&loaded.mesh, &loaded.positions, &rounded.phi, &stored.generators).map_err(numerical)?;
    let mut diagnostics: Vec<String> = match metric {
        cone_round::HolonomyMetric::ScaledLengths => vec![],
        cone_round::HolonomyMetric::Linearized => vec![
            "loop holonomies use the linearized angles: the scaled edge lengths violate the triangle inequality".into(),
        ],
    };
    for (i, c) in rounded.components.iter().enumerate() {
        if let Some(r) = &c.relocation {
            let plural = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
            diagnostics.push(format!(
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
            diagnostics.push(format!("component {i}: relocation: {w}"));
        }
    }
    for d in &diagnostics {
        note(&format!("cone-round: {d}"));
    }
    let payload = cone_round::artifact::to_payload(&origin, &rounded, &loops);
    let prov = incflat_stage::provenance(
        "cone-round",
        env!("CARGO_PKG_VERSION"),
        &cfg,
        inputs,
        digest,
        diagnostics,
    );
    incflat_stage::write_output(&common.output, &prov, &payload)?;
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
    note(&s);
    Ok(())
}
