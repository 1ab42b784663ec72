//! The `cross-field` binary: MESH + GEOM + CONE in, XFLD out.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use cross_field::{cross_field, seam_chains, seam_rotations};
use incflat_artifact::{cones::Cones, geometry::Geometry, mesh::Mesh};
use incflat_mesh::VertexId;
use incflat_stage::{note, StageError};

/// Seam rotations and the smooth cross-field (Myles & Zorin, section 3 and 6.2).
///
/// Cuts the mesh through the cones of the CONE artifact along the GEOM
/// artifact's tree-cotree (one disk per component), finds the seam rotation
/// k_e pi/2 of every seam edge from the cone indices and rounded loop
/// holonomies (Proposition 2), and minimizes the cross-field energy of eq. 10.
/// Writes the XFLD artifact: seam edges with their rotations, the seam chains,
/// one cross-field angle per face and the energy.
///
/// Exit codes: 0 success; 1 I/O error; 2 invalid input (bad or mismatched
/// artifacts, inconsistent holonomies); 3 numerical failure.
#[derive(Parser)]
#[command(version, about, long_about)]
struct Args {
    /// The MESH artifact.
    #[arg(long)]
    mesh: PathBuf,
    /// The GEOM artifact of the same mesh.
    #[arg(long)]
    geometry: PathBuf,
    /// The CONE artifact of the same mesh (cone-round).
    #[arg(long)]
    cones: PathBuf,
    /// The XFLD artifact to write.
    #[arg(short, long)]
    output: PathBuf,
}

fn main() -> ExitCode {
    let args = Args::parse();
    incflat_stage::run(|| {
        let (mesh_art, mesh_input) = incflat_stage::read_input::<Mesh>(&args.mesh, "mesh")?;
        let digest = mesh_art.payload_digest;
        let (geom_art, geom_input) =
            incflat_stage::read_input_for_mesh::<Geometry>(&args.geometry, "geometry", &digest)?;
        let (cone_art, cone_input) = incflat_stage::read_input_for_mesh::<Cones>(&args.cones, "cones", &digest)?;
        let loaded = mesh_io::from_artifact(&mesh_art.payload)
            .map_err(|e| StageError::input(e).context(format!("loading `{}`", args.mesh.display())))?;
        let stored = discrete_geometry::artifact::from_payload(&loaded.mesh, &geom_art.payload)
            .map_err(|e| StageError::input(e).context(format!("loading `{}`", args.geometry.display())))?;
        let cones: Vec<(VertexId, i32)> = cone_art
            .payload
            .cones
            .iter()
            .map(|c| (VertexId(c.vertex), c.k))
            .collect();
        let loop_k: Vec<i32> = cone_art.payload.loops.iter().map(|l| l.k).collect();
        let seams = seam_rotations(&loaded.mesh, &stored.tree_cotree, &stored.generators, &cones, &loop_k)
            .map_err(StageError::input)?;
        let cone_vertices: Vec<VertexId> = cones.iter().map(|c| c.0).collect();
        let chains = seam_chains(&loaded.mesh, &seams.seams, &cone_vertices);
        let field = cross_field(
            &loaded.mesh,
            &loaded.positions,
            &stored.tree_cotree,
            &stored.generators,
            &seams,
            &cones,
            &loop_k,
        )
        .map_err(|e| match e {
            cross_field::FieldError::Solve(_) => StageError::numerical(e),
            cross_field::FieldError::Inconsistent(_) => StageError::input(e),
        })?;
        let payload = cross_field::artifact::to_payload(&loaded.mesh, &seams, &chains, &field);
        let prov = incflat_stage::provenance(
            "cross-field",
            env!("CARGO_PKG_VERSION"),
            &incflat_stage::NoConfig {},
            vec![mesh_input, geom_input, cone_input],
            digest,
            vec![],
        );
        incflat_stage::write_output(&args.output, &prov, &payload)?;
        note(&format!(
            "cross-field: {} seam edges in {} chains, cross-field energy {:.6e} ({:.3e} per edge)",
            payload.seam_edges.len(),
            payload.chains.len(),
            payload.energy,
            payload.energy / loaded.mesh.n_edges().max(1) as f64
        ));
        Ok(())
    })
}
