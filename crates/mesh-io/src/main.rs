//! The `mesh-io` binary: `mesh-io import` reads a mesh file, validates and
//! cleans it, prints the report and writes the MESH artifact; `mesh-io export`
//! writes the final parametrization (MESH + PARM or GRID) as OBJ with `vt`
//! and/or GLB; `mesh-io export-quads` writes a QUAD artifact as OBJ, GLB and
//! its vertex map.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use incflat_stage::StageError;
use mesh_io::stage::{export_files, export_quads, import_file, repair_map, Uvs};
use mesh_io::CleanOptions;

/// Read, validate and convert triangle meshes.
///
/// Exit codes: 0 success; 1 I/O or internal error; 2 invalid input (unreadable
/// file, or a mesh that is not a usable surface: the message names the face,
/// vertex or edge and its input line); 3 numerical failure (not used by mesh-io).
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
    /// Cleaning keeps the input's vertex and face order. It triangulates
    /// polygons, drops faces that repeat a vertex, duplicate faces and unused
    /// vertices, fixes orientation, zips cracks (all duplicated positions
    /// merged with --weld) and reports zero-area faces (mollified), and repairs what is
    /// not an orientable 2-manifold: non-manifold edges and vertices are split
    /// (new vertices after the input's), a non-orientable component is cut.
    /// Each repair is one report line. Non-finite coordinates and bad indices
    /// are rejected. Several components are kept.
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
        /// Reject non-manifold edges and vertices and non-orientable surfaces
        /// (an error naming the first) instead of repairing them.
        #[arg(long)]
        strict: bool,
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
        #[arg(long, required_unless_present = "grid", conflicts_with = "grid")]
        param: Option<PathBuf>,
        /// Or the GRID artifact of the same mesh (integer-grid).
        #[arg(long)]
        grid: Option<PathBuf>,
        /// The OBJ file to write (atomically).
        #[arg(long)]
        obj: Option<PathBuf>,
        /// The GLB file to write (atomically).
        #[arg(long)]
        glb: Option<PathBuf>,
    },
    /// Write `repair.json`: for every `v` line of the exported OBJ (param.obj,
    /// grid.obj) the input vertex it is, for every `f` line the input face it
    /// came from (0-based), the import's findings, and `identity`: whether the
    /// OBJ keeps the input's vertices and faces one to one.
    RepairMap {
        /// The MESH artifact.
        #[arg(long)]
        mesh: PathBuf,
        /// The JSON file to write (atomically).
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Write a quad mesh (the QUAD artifact of quad-extract) as an OBJ: `v`
    /// for every quad vertex, `vt` for the integer corner UVs (grid units),
    /// `f a/ta b/tb c/tc d/td`; and, with --map, a JSON file that gives for
    /// every quad vertex (OBJ order) the input face and barycentric
    /// coordinates it lies at, to carry per-vertex attributes over.
    ExportQuads {
        /// The QUAD artifact.
        #[arg(long)]
        quads: PathBuf,
        /// The OBJ file to write (atomically).
        #[arg(long)]
        obj: Option<PathBuf>,
        /// The GLB file to write (atomically): each quad as two triangles,
        /// `TEXCOORD_0` the integer corner UVs (v flipped to 1 - v).
        #[arg(long)]
        glb: Option<PathBuf>,
        /// The JSON map to write (atomically).
        #[arg(long)]
        map: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    incflat_stage::run("mesh-io", || match cli.command {
        Command::Import {
            input,
            output,
            weld,
            reject_zero_area,
            strict,
        } => import_file(
            &input,
            &output,
            &CleanOptions {
                weld,
                reject_zero_area,
                strict,
            },
        ),
        Command::Export {
            mesh,
            param,
            grid,
            obj,
            glb,
        } => {
            let uvs = match (&param, &grid) {
                (Some(p), _) => Uvs::Param(p),
                (None, Some(g)) => Uvs::Grid(g),
                (None, None) => return Err(StageError::input(anyhow::anyhow!("give --param or --grid"))),
            };
            export_files(&mesh, uvs, obj.as_deref(), glb.as_deref())
        }
        Command::RepairMap { mesh, output } => repair_map(&mesh, &output),
        Command::ExportQuads { quads, obj, glb, map } => {
            export_quads(&quads, obj.as_deref(), glb.as_deref(), map.as_deref())
        }
    })
}
