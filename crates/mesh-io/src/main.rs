//! The `mesh-io` binary: `mesh-io import` reads a mesh file, validates and
//! cleans it, prints the report and writes the MESH artifact; `mesh-io export`
//! writes the final parametrization (MESH + PARM) as OBJ with `vt` and/or GLB.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use incflat_artifact::{mesh::v2 as dto, param::Param, payload_digest, ProvenanceInput};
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
    /// positions (merged only with --weld), and reports zero-area faces (the
    /// stages mollify the metric, so they parametrize; --reject-zero-area makes
    /// them an error). It rejects non-finite coordinates, out-of-range indices,
    /// non-manifold edges and vertices and non-orientable surfaces. Several
    /// components are kept.
    Import {
        /// The mesh file; the format comes from the extension.
        input: PathBuf,
        /// The MESH artifact to write (atomically).
        #[arg(short, long)]
        output: PathBuf,
        /// Merge vertices with exactly equal positions.
        #[arg(long)]
        weld: bool,
        /// Reject zero-area faces (an error naming the first) instead of reporting them.
        #[arg(long)]
        reject_zero_area: bool,
    },
    /// Write a parametrized mesh: the MESH artifact's triangles (the input's
    /// order) with the PARM artifact's per-corner UVs, as an OBJ with `vt` lines
    /// and `f v/vt` faces (the input file's vertex list and indices, unused
    /// vertices included) and/or a binary glTF (the mesh's vertices,
    /// `TEXCOORD_0`, with `v` flipped to `1 - v` as glTF's convention requires).
    Export {
        /// The MESH artifact.
        #[arg(long)]
        mesh: PathBuf,
        /// The PARM artifact of the same mesh (arap-global).
        #[arg(long)]
        param: PathBuf,
        /// The OBJ file to write (atomically).
        #[arg(long)]
        obj: Option<PathBuf>,
        /// The GLB file to write (atomically).
        #[arg(long)]
        glb: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    incflat_stage::run(|| match cli.command {
        Command::Import {
            input,
            output,
            weld,
            reject_zero_area,
        } => import(&input, &output, CleanOptions { weld, reject_zero_area }),
        Command::Export { mesh, param, obj, glb } => export(&mesh, &param, obj.as_deref(), glb.as_deref()),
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

fn export(
    mesh: &std::path::Path,
    param: &std::path::Path,
    obj: Option<&std::path::Path>,
    glb: Option<&std::path::Path>,
) -> Result<(), StageError> {
    if obj.is_none() && glb.is_none() {
        return Err(StageError::input(anyhow::anyhow!(
            "nothing to write: give --obj and/or --glb"
        )));
    }
    let (m, _) = incflat_stage::read_input::<dto::Mesh>(mesh, "mesh")?;
    let (p, _) = incflat_stage::read_input_for_mesh::<Param>(param, "param", &m.payload_digest)?;
    let (m, p) = (&m.payload, &p.payload);
    let bad = |msg: String| StageError::input(anyhow::anyhow!(msg)).context(format!("`{}`", param.display()));
    if p.corner_uv.len() != 3 * m.faces.len() {
        return Err(bad(format!(
            "{} corner UVs for {} faces",
            p.corner_uv.len(),
            m.faces.len()
        )));
    }
    if let Some(c) = p.corner_uv.iter().position(|&w| w as usize >= p.uvs.len()) {
        return Err(bad(format!(
            "corner {c} refers to UV {} of {}",
            p.corner_uv[c],
            p.uvs.len()
        )));
    }
    if let Some(i) = p.uvs.iter().position(|t| !(t[0].is_finite() && t[1].is_finite())) {
        return Err(bad(format!("UV {i} is not finite: {:?}", p.uvs[i])));
    }
    let face_uvs: Vec<[u32; 3]> = p.corner_uv.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    let write = |path: &std::path::Path, bytes: &[u8]| -> Result<(), StageError> {
        incflat_artifact::write_atomic(path, bytes).map_err(StageError::from)
    };
    if let Some(path) = obj {
        let mt = &p.metrics;
        let header = format!(
            "incflat seamless parametrization of {}\n{} cones, {} seam edges; ARAP ({} start, {} iterations): \
             mean distortion {:.6}, {} flipped",
            m.source.file_name, mt.n_cones, mt.n_seam_edges, p.init, p.iterations, mt.mean_distortion, mt.flipped
        );
        let (text, restored) = mesh_io::write_obj::obj_of_mesh(m, &p.uvs, &face_uvs, &header);
        if !restored && m.source.n_input_vertices != m.positions.len() as u64 {
            note(&format!(
                "mesh-io: note: {} of the input's {} vertices cannot be restored (an old MESH artifact, or \
                 non-finite positions); the OBJ has the {} mesh vertices",
                m.source.n_input_vertices - m.positions.len() as u64,
                m.source.n_input_vertices,
                m.positions.len()
            ));
        }
        write(path, text.as_bytes())?;
        note(&format!("mesh-io: wrote {}", path.display()));
    }
    if let Some(path) = glb {
        let bytes = mesh_io::write_glb::glb_with_uvs(&m.positions, &m.faces, &p.uvs, &face_uvs)
            .map_err(|e| StageError::input(e).context(format!("writing `{}`", path.display())))?;
        write(path, &bytes)?;
        note(&format!("mesh-io: wrote {}", path.display()));
    }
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
