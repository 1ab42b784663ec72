//! The `discrete-geometry` binary: MESH in, GEOM out, topology and curvature
//! totals on stderr.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use discrete_geometry::{artifact, LoopKind};
use incflat_artifact::mesh::Mesh;
use incflat_stage::{note, StageError};

/// Compute per-component topology, curvature totals and a tree-cotree homology
/// basis of a mesh, and write the GEOM artifact.
///
/// Reads the MESH artifact written by `mesh-io import`. Writes (atomically) the
/// GEOM artifact: the primal spanning tree (shortest paths from each
/// component's smallest vertex, boundary edges weighted 0), the dual spanning
/// tree (maximum spanning tree of Erickson-Whittlesey loop lengths), the 2g
/// leftover edges per component, and the generator loops as closed face chains
/// (one per leftover edge, and one around every boundary loop but the last of
/// each component). Prints V, E, F, chi, genus, boundary loops, total curvature
/// and the Gauss-Bonnet residual per component.
///
/// Exit codes: 0 success; 1 I/O error; 2 invalid input (not a MESH artifact,
/// corrupted, unsupported version); 3 numerical failure.
#[derive(Parser)]
#[command(version, about, long_about)]
struct Args {
    /// The MESH artifact (`mesh.art`).
    #[arg(long)]
    mesh: PathBuf,
    /// The GEOM artifact to write.
    #[arg(short, long)]
    output: PathBuf,
}

fn main() -> ExitCode {
    let args = Args::parse();
    incflat_stage::run(|| {
        let (mesh_art, mesh_input) = incflat_stage::read_input::<Mesh>(&args.mesh, "mesh")?;
        let loaded = mesh_io::from_artifact(&mesh_art.payload)
            .map_err(|e| StageError::input(e).context(format!("loading `{}`", args.mesh.display())))?;
        let (payload, gens) = artifact::compute(&loaded.mesh, &loaded.positions).map_err(StageError::input)?;

        let mut diagnostics = Vec::new();
        // Every stage uses the mollified metric; say when it differs from the
        // Euclidean one (provenance diagnostics do not change the schema).
        let moll = discrete_geometry::Geometry::mollified(&loaded.mesh, &loaded.positions)
            .map_err(StageError::input)?
            .mollification();
        if moll.epsilon > 0.0 {
            diagnostics.push(format!(
                "mollified: {} near-degenerate faces; every edge length + {:e} (delta {:e})",
                moll.faces, moll.epsilon, moll.delta
            ));
        }
        for (i, c) in payload.components.iter().enumerate() {
            let handles = gens
                .iter()
                .filter(|g| g.component.0 as usize == i && matches!(g.kind, LoopKind::Handle { .. }))
                .count();
            if handles as u64 != 2 * c.genus {
                return Err(StageError::other(anyhow::anyhow!(
                    "internal error: component {i} has genus {} but {handles} handle loops",
                    c.genus
                )));
            }
            let scale = (2.0 * std::f64::consts::PI * c.euler_characteristic as f64)
                .abs()
                .max(1.0);
            if c.gauss_bonnet_residual.abs() > 1e-9 * scale {
                diagnostics.push(format!(
                    "component {i}: Gauss-Bonnet residual {:e} exceeds 1e-9 relative",
                    c.gauss_bonnet_residual
                ));
            }
        }
        let prov = incflat_stage::provenance(
            "discrete-geometry",
            env!("CARGO_PKG_VERSION"),
            &incflat_stage::NoConfig {},
            vec![mesh_input],
            mesh_art.payload_digest,
            diagnostics,
        );
        incflat_stage::write_output(&args.output, &prov, &payload)?;
        note(&summary(&payload, &loaded.mesh));
        if moll.epsilon > 0.0 {
            note(&format!(
                "  mollified metric: {} near-degenerate faces (triangle inequality margin below {:.3e}); \
                 every edge length + {:.3e}",
                moll.faces, moll.delta, moll.epsilon
            ));
        }
        Ok(())
    })
}

fn summary(g: &incflat_artifact::geometry::Geometry, mesh: &incflat_mesh::ManifoldMesh) -> String {
    let mut s = format!(
        "discrete-geometry: V={} E={} F={} components={} generators={}",
        mesh.n_vertices(),
        mesh.n_edges(),
        mesh.n_faces(),
        g.components.len(),
        g.generators.len()
    );
    for (i, c) in g.components.iter().enumerate().take(20) {
        s += &format!(
            "\n  component {i}: V={} E={} F={} chi={} genus={} boundary_loops={} total_curvature={:.12} \
             (interior {:.6}, boundary {:.6}) gauss_bonnet_residual={:.3e}",
            c.n_vertices,
            c.n_edges,
            c.n_faces,
            c.euler_characteristic,
            c.genus,
            c.n_boundary_loops,
            c.interior_curvature + c.boundary_curvature,
            c.interior_curvature,
            c.boundary_curvature,
            c.gauss_bonnet_residual
        );
    }
    if g.components.len() > 20 {
        s += &format!("\n  ... {} more components", g.components.len() - 20);
    }
    s
}
