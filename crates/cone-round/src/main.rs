//! The `cone-round` binary: `cone-round round` (CAND in) and `cone-round
//! import` (an external cone file in) both write the CONE artifact.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use cone_round::stage::{collapse, export, run, CollapseDistance, Files, Source};
use cone_round::RoundConfig;
use incflat_stage::{Density, StageError};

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
/// Exit codes: 0 success; 1 I/O or internal error; 2 invalid input (bad or mismatched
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
    /// Cancel the +1/-1 cone pairs of a CONE artifact closer than a distance
    /// (two grid edges of `--quads N` or `--edge H`, or `--distance D` in mesh
    /// units) and move same-sign cones that close apart, before an
    /// integer-grid map is made (paper Fig. 11); the metric and loop
    /// holonomies of the remaining cones are computed again.
    Collapse {
        #[command(flatten)]
        common: Common,
        /// The CONE artifact whose cones are collapsed.
        #[arg(long)]
        cones: PathBuf,
        /// The collapse distance in mesh units.
        #[arg(long, conflicts_with_all = ["quads", "edge"], allow_hyphen_values = true)]
        distance: Option<f64>,
        /// Two grid edges of about this many quads (the grid density of `integer-grid`).
        #[arg(long, allow_hyphen_values = true)]
        quads: Option<f64>,
        /// Two grid edges of this length (mesh units).
        #[arg(long, allow_hyphen_values = true)]
        edge: Option<f64>,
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
    incflat_stage::run("cone-round", || {
        let (common, source) = match &cli.command {
            Command::Round { common, candidates } => (common, Some(Source::Candidates(candidates))),
            Command::Import { common, cones } => (common, Some(Source::File(cones))),
            Command::Collapse { common, .. } => (common, None),
            Command::Export { mesh, cones, output } => return export(mesh, cones, output),
        };
        let cfg: RoundConfig = incflat_stage::load_config(common.config.as_deref())?;
        let files = Files {
            mesh: &common.mesh,
            geometry: &common.geometry,
            output: &common.output,
        };
        match (source, &cli.command) {
            (Some(source), _) => run(&files, source, &cfg),
            (
                None,
                Command::Collapse {
                    cones,
                    distance,
                    quads,
                    edge,
                    ..
                },
            ) => {
                let d = match distance {
                    Some(d) => CollapseDistance::Absolute(*d),
                    None => CollapseDistance::Grid(Density::from_options(*quads, *edge)?),
                };
                collapse(&files, cones, d, &cfg)
            }
            (None, _) => Err(StageError::internal(anyhow::anyhow!("no cone source"))),
        }
    })
}
