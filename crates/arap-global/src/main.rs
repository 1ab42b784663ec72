//! The `arap-global` binary: MESH + CONE + XFLD in, PARM out.

use std::path::PathBuf;
use std::process::ExitCode;

use arap_global::{parametrize_with_phi, ArapConfig, ArapError, ParamError, Seams};
use clap::Parser;
use incflat_artifact::{cones::Cones, field::Field, mesh::Mesh};
use incflat_mesh::{VertexData, VertexId};
use incflat_stage::{note, StageError};

/// Global ARAP parametrization with exact seams (Myles & Zorin, section 6).
///
/// Cuts the mesh along the seams of the XFLD artifact, restricts the per-wedge
/// UVs to the seamless ones (the two sides of every seam differ exactly by the
/// seam's rotation k pi/2 plus one translation per seam chain), starts from one
/// global step with the cross-field rotations (or from seamless LSCM), and
/// minimizes the ARAP energy with one factorization: by default fold-aware
/// (the start's inverted triangles repaired, then L-BFGS on ARAP plus an
/// inversion penalty), or with the paper's local-global iterations; a flip
/// repair (the same penalty) runs where triangles are still inverted.
/// Components are laid out side by side. Writes the PARM artifact: UVs per wedge, the wedge of every
/// corner, per-face distortion min_R ||J - R||, the energy history and a
/// summary (mean and area-weighted distortion, fraction below 0.2, max, flips,
/// folded cones, branch points, min det J, cones, seam length, seam residual). `mesh-io export` turns it into OBJ/GLB.
///
/// Exit codes: 0 success; 1 I/O error; 2 invalid input (bad or mismatched
/// artifacts, inconsistent seam rotations, invalid config); 3 numerical failure.
#[derive(Parser)]
#[command(version, about, long_about)]
struct Args {
    /// The MESH artifact.
    #[arg(long)]
    mesh: PathBuf,
    /// The CONE artifact of the same mesh.
    #[arg(long)]
    cones: PathBuf,
    /// The XFLD artifact of the same mesh (cross-field).
    #[arg(long)]
    field: PathBuf,
    /// A TOML config (fields: init = "cross-field" | "lscm" | "conformal" |
    /// "conformal-scale", method = "fold-aware" | "local-global", tolerance,
    /// max_iterations, flip_repair_rounds, flip_penalty, conformal_iterations,
    /// cone_weight, cone_rings, step_guard; see config/arap-global.toml and
    /// config/arap-global-unguarded.toml).
    #[arg(long)]
    config: Option<PathBuf>,
    /// The PARM artifact to write.
    #[arg(short, long)]
    output: PathBuf,
}

fn main() -> ExitCode {
    let args = Args::parse();
    incflat_stage::run(|| {
        let cfg: ArapConfig = incflat_stage::load_config(args.config.as_deref())?;
        let (mesh_art, mesh_input) = incflat_stage::read_input::<Mesh>(&args.mesh, "mesh")?;
        let digest = mesh_art.payload_digest;
        let (cone_art, cone_input) = incflat_stage::read_input_for_mesh::<Cones>(&args.cones, "cones", &digest)?;
        let (field_art, field_input) = incflat_stage::read_input_for_mesh::<Field>(&args.field, "field", &digest)?;
        let loaded = mesh_io::from_artifact(&mesh_art.payload)
            .map_err(|e| StageError::input(e).context(format!("loading `{}`", args.mesh.display())))?;
        let field = arap_global::artifact::from_field(&loaded.mesh, &field_art.payload).map_err(|e| {
            StageError::input(anyhow::anyhow!(e)).context(format!("loading `{}`", args.field.display()))
        })?;
        let cones: Vec<(VertexId, i32)> = cone_art
            .payload
            .cones
            .iter()
            .map(|c| (VertexId(c.vertex), c.k))
            .collect();
        let phi = VertexData::from_vec(cone_art.payload.phi.clone());
        let p = parametrize_with_phi(
            &loaded.mesh,
            &loaded.positions,
            Seams {
                seams: &field.seams,
                k: &field.k,
                chains: &field.chains,
                cones: &cones,
            },
            &field.theta,
            Some(&phi),
            &cfg,
        )
        .map_err(|e| match e {
            ParamError::Seams(_)
            | ParamError::Arap(ArapError::Config(_) | ArapError::Degenerate { .. } | ArapError::Geometry(_)) => {
                StageError::input(e)
            }
            ParamError::Arap(_) => StageError::numerical(e),
        })?;
        let payload = arap_global::artifact::to_payload(&p, cfg.init);
        let prov = incflat_stage::provenance(
            "arap-global",
            env!("CARGO_PKG_VERSION"),
            &cfg,
            vec![mesh_input, cone_input, field_input],
            digest,
            vec![],
        );
        incflat_stage::write_output(&args.output, &prov, &payload)?;
        let m = &p.metrics;
        note(&format!(
            "arap-global: {} iterations ({}, within 1% of the final energy after {}), energy {:.6e}; distortion mean {:.4}, area-weighted {:.4}, max {:.3}, \
             {:.1}% below 0.2, {} flipped, {} cones folded, {} branch points, min det J {:.2e}; {} cones, {} seam edges, seam residual {:.1e}",
            p.result.iterations,
            if p.result.converged { "converged" } else { "not converged" },
            arap_global::arap::iterations_within(&p.result.energy_history, 0.01),
            m.energy,
            m.mean_distortion,
            m.area_weighted_distortion,
            m.max_distortion,
            100.0 * m.fraction_below_0_2,
            m.flipped,
            m.folded_cones,
            m.branch_points,
            m.min_det,
            m.n_cones,
            m.n_seam_edges,
            m.max_seam_residual
        ));
        Ok(())
    })
}
