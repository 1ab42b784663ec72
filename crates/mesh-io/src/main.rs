//! The `mesh-io` binary: `mesh-io import` reads a mesh file, validates and
//! cleans it, prints the report and writes the MESH artifact.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use incflat_artifact::{mesh::v1 as dto, payload_digest, ProvenanceInput};
use incflat_stage::{base_name, note, StageError};
use mesh_io::CleanOptions;

/// Read, validate and convert triangle meshes.
///
/// Exit codes: 0 success; 1 I/O error; 2 invalid input (unreadable file, or a
/// mesh that is not a usable surface: the message names the face, vertex or
/// edge and its input line); 3 numerical failure (not used by mesh-io).
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Read a mesh file (OBJ, OFF, PLY ASCII/binary, glTF/GLB), validate and clean
    /// it, and write the MESH artifact.
    ///
    /// Cleaning keeps the input's vertex and face order; it triangulates polygons
    /// (fan), drops faces that repeat a vertex, duplicate faces and unused
    /// vertices, fixes inconsistent orientation, and reports exactly duplicated
    /// positions (merged only with --weld). It rejects non-finite coordinates,
    /// out-of-range indices, zero-area faces, non-manifold edges and vertices and
    /// non-orientable surfaces. Several components are kept.
    Import {
        /// The mesh file; the format comes from the extension.
        input: PathBuf,
        /// The MESH artifact to write (atomically).
        #[arg(short, long)]
        output: PathBuf,
        /// Merge vertices with exactly equal positions.
        #[arg(long)]
        weld: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    incflat_stage::run(|| match cli.command {
        Command::Import { input, output, weld } => import(&input, &output, CleanOptions { weld }),
    })
}

fn import(input: &std::path::Path, output: &std::path::Path, opts: CleanOptions) -> Result<(), StageError> {
    let read = mesh_io::input::read_path(input).map_err(|e| {
        let ctx = format!("reading `{}`", input.display());
        match e {
            mesh_io::ReadError::Io(_) => StageError::other(e).context(ctx),
            _ => StageError::input(e).context(ctx),
        }
    })?;
    let (_, payload) = mesh_io::import(&read, &base_name(input), &opts)
        .map_err(|e| StageError::input(e).context(format!("validating `{}`", input.display())))?;
    let digest = payload_digest(&payload)?;
    let diagnostics = payload
        .findings
        .iter()
        .map(|f| format!("{}: {} {}", f.code, f.count, f.action))
        .collect();
    let prov = incflat_stage::provenance(
        "mesh-io",
        env!("CARGO_PKG_VERSION"),
        &opts,
        vec![ProvenanceInput {
            role: "source".into(),
            kind: "FILE".into(),
            name: base_name(input),
            digest: read.digest,
        }],
        digest,
        diagnostics,
    );
    incflat_stage::write_output(output, &prov, &payload)?;
    note(&report(&payload));
    Ok(())
}

fn report(m: &dto::Mesh) -> String {
    let mut s = format!(
        "mesh-io: {} ({}): {} vertices, {} faces, {} component(s)",
        m.source.file_name,
        m.source.format,
        m.positions.len(),
        m.faces.len(),
        m.components.len()
    );
    for (i, c) in m.components.iter().enumerate().take(20) {
        s += &format!(
            "\n  component {i}: V={} E={} F={} chi={} genus={} boundary_loops={}",
            c.n_vertices, c.n_edges, c.n_faces, c.euler_characteristic, c.genus, c.n_boundary_loops
        );
    }
    if m.components.len() > 20 {
        s += &format!("\n  ... {} more components", m.components.len() - 20);
    }
    for f in &m.findings {
        s += &format!("\n  {}: {} {}", f.code, f.count, f.action);
        for e in f.examples.iter().take(3) {
            s += &format!("\n    {e}");
        }
    }
    s
}
