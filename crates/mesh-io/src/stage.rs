//! What the stage binaries share about meshes: the exit-code class of every
//! mesh-io error, reading the MESH artifact back into a mesh, the cone list of
//! a CONE artifact, and the glue of the `mesh-io` binary.

use std::fmt::Write as _;
use std::path::Path;

use incflat_artifact::{grid::Grid, mesh::v2 as dto, mesh::Mesh, param::Param, payload_digest, Artifact};
use incflat_stage::{base_name, note, Failing, Failure, Run, StageError};

use crate::write_glb::WriteError;
use crate::{from_artifact, CleanOptions, LoadError, LoadedMesh, MeshError, ReadError};

impl Failing for ReadError {
    fn failure(&self) -> Failure {
        match self {
            ReadError::Io(_) => Failure::Io,
            ReadError::Syntax { .. } | ReadError::Malformed(_) | ReadError::Unsupported(_) => Failure::InvalidInput,
        }
    }
}

impl Failing for MeshError {
    fn failure(&self) -> Failure {
        match self {
            MeshError::Internal(_) => Failure::Internal,
            MeshError::Empty { .. }
            | MeshError::NothingLeft { .. }
            | MeshError::IndexOutOfRange { .. }
            | MeshError::NonFinite { .. }
            | MeshError::Extent { .. }
            | MeshError::ZeroArea { .. }
            | MeshError::NonManifoldEdge { .. }
            | MeshError::NonOrientable { .. }
            | MeshError::NonManifoldVertex { .. }
            | MeshError::TooLarge(_) => Failure::InvalidInput,
        }
    }
}

impl Failing for LoadError {
    /// A MESH artifact that decodes (its checksum holds) but does not describe a
    /// mesh was not written by `mesh-io`: a malformed input.
    fn failure(&self) -> Failure {
        match self {
            LoadError::Topology(_) | LoadError::Inconsistent(_) => Failure::InvalidInput,
        }
    }
}

impl Failing for WriteError {
    fn failure(&self) -> Failure {
        match self {
            // The PARM artifact does not fit the MESH artifact, or a value does
            // not fit the file format.
            WriteError::LengthMismatch { .. }
            | WriteError::IndexOutOfRange { .. }
            | WriteError::NonFinite { .. }
            | WriteError::Empty
            | WriteError::TooLarge => Failure::InvalidInput,
            WriteError::Gltf(_) => Failure::Internal,
        }
    }
}

/// Reads the MESH artifact at `path` as the run's mesh (later inputs must
/// refer to it) and rebuilds its connectivity.
pub fn read_mesh(run: &mut Run, path: &Path) -> Result<(Artifact<Mesh>, LoadedMesh), StageError> {
    let art = run.mesh(path)?;
    let loaded = from_artifact(&art.payload).map_err(|e| StageError::of(e, format!("loading `{}`", path.display())))?;
    Ok((art, loaded))
}

/// The cones of a CONE payload as `(vertex, k)`, in the artifact's order.
pub fn cone_list(cones: &incflat_artifact::cones::v1::Cones) -> Vec<(incflat_mesh::VertexId, i32)> {
    cones
        .cones
        .iter()
        .map(|c| (incflat_mesh::VertexId(c.vertex), c.k))
        .collect()
}

/// `mesh-io import`: reads a mesh file, validates and cleans it, and writes
/// the MESH artifact; prints the report.
pub fn import_file(input: &Path, output: &Path, opts: &CleanOptions) -> Result<(), StageError> {
    let read =
        crate::input::read_path(input).map_err(|e| StageError::of(e, format!("reading `{}`", input.display())))?;
    let (_, payload) = crate::import(&read, &base_name(input), opts)
        .map_err(|e| StageError::of(e, format!("validating `{}`", input.display())))?;
    let mut run = Run::new("mesh-io", env!("CARGO_PKG_VERSION"));
    run.file_input("source", input, read.digest);
    run.set_mesh_digest(payload_digest(&payload)?);
    for f in &payload.findings {
        run.diagnose(format!("{}: {} {}", f.code, f.count, f.action));
    }
    run.write(output, opts, &payload)?;
    note(&import_summary(&payload));
    Ok(())
}

/// The UV map to export: a seamless map (PARM) or an integer-grid map (GRID).
#[derive(Clone, Copy, Debug)]
pub enum Uvs<'a> {
    /// A PARM artifact.
    Param(&'a Path),
    /// A GRID artifact.
    Grid(&'a Path),
}

/// `mesh-io export`: the MESH artifact's triangles with the per-corner UVs of
/// a PARM or GRID artifact as OBJ (`vt`) and/or GLB (`TEXCOORD_0`).
pub fn export_files(mesh: &Path, uvs: Uvs<'_>, obj: Option<&Path>, glb: Option<&Path>) -> Result<(), StageError> {
    if obj.is_none() && glb.is_none() {
        return Err(StageError::input(anyhow::anyhow!(
            "nothing to write: give --obj and/or --glb"
        )));
    }
    let mut run = Run::new("mesh-io", env!("CARGO_PKG_VERSION"));
    let m = run.mesh(mesh)?;
    let m = &m.payload;
    let (path, uv, corner_uv, header) = match uvs {
        Uvs::Param(path) => {
            let p = run.input::<Param>(path, "param")?.payload;
            let header = param_header(m, &p);
            (path, p.uvs, p.corner_uv, header)
        }
        Uvs::Grid(path) => {
            let g = run.input::<Grid>(path, "grid")?.payload;
            let header = grid_header(m, &g);
            (path, g.uvs, g.corner_uv, header)
        }
    };
    let face_uvs = face_uvs_of(m, &uv, &corner_uv).map_err(|e| e.context(format!("`{}`", path.display())))?;
    if let Some(path) = obj {
        write_obj_file(path, m, &uv, &face_uvs, &header)?;
    }
    if let Some(path) = glb {
        write_glb_file(path, m, &uv, &face_uvs)?;
    }
    Ok(())
}

/// The header comment of a seamless map's OBJ.
pub fn param_header(m: &dto::Mesh, p: &Param) -> String {
    let mt = &p.metrics;
    format!(
        "incflat seamless parametrization of {}\n{} cones, {} seam edges; ARAP ({} start, {} iterations): \
         mean distortion {:.6}, {} flipped",
        m.source.file_name, mt.n_cones, mt.n_seam_edges, p.init, p.iterations, mt.mean_distortion, mt.flipped
    )
}

/// The header comment of an integer-grid map's OBJ.
pub fn grid_header(m: &dto::Mesh, g: &Grid) -> String {
    let mt = &g.metrics;
    format!(
        "incflat integer-grid map of {} (UVs in grid units: one unit is one quad edge)\n{} cones, {} seam \
         chains with integer translations; {:.0} quads ({:.0} requested); mean distortion {:.6}, {} flipped",
        m.source.file_name,
        g.cones.len(),
        g.transitions.len(),
        g.achieved_quads,
        g.requested_quads,
        mt.mean_distortion,
        mt.flipped
    )
}

/// `mesh-io export-quads`: the QUAD artifact as an OBJ with integer `vt`
/// corners and/or its vertex sources as JSON. The source mesh's file name
/// comes from the QUAD artifact (no mesh is read).
pub fn export_quads(
    quads: &Path,
    obj: Option<&Path>,
    glb: Option<&Path>,
    map: Option<&Path>,
) -> Result<(), StageError> {
    if obj.is_none() && glb.is_none() && map.is_none() {
        return Err(StageError::input(anyhow::anyhow!(
            "nothing to write: give --obj, --glb and/or --map"
        )));
    }
    let art = incflat_artifact::read_artifact::<incflat_artifact::quads::Quads>(quads)
        .map_err(|e| StageError::of(e, format!("reading `{}`", quads.display())))?;
    write_quads(&art.payload, obj, glb, map).map_err(|e| e.context(format!("`{}`", quads.display())))
}

/// The files of [`export_quads`] from a QUAD payload in memory.
pub fn write_quads(
    q: &incflat_artifact::quads::Quads,
    obj: Option<&Path>,
    glb: Option<&Path>,
    map: Option<&Path>,
) -> Result<(), StageError> {
    let n = q.positions.len();
    let bad = |msg: String| StageError::input(anyhow::anyhow!(msg));
    if q.sources.len() != n || q.quad_uv.len() != q.quads.len() {
        return Err(bad(format!(
            "{} sources for {n} vertices, {} UV quads for {} quads",
            q.sources.len(),
            q.quad_uv.len(),
            q.quads.len()
        )));
    }
    if let Some(i) = q.quads.iter().position(|f| f.iter().any(|&v| v as usize >= n)) {
        return Err(bad(format!("quad {i} refers to a vertex beyond the {n} vertices")));
    }
    // vt: every distinct integer corner once, in order of first use.
    let mut vt_index = std::collections::BTreeMap::new();
    let mut vts: Vec<[i64; 2]> = Vec::new();
    let mut face_vt = Vec::with_capacity(q.quads.len());
    for uv in &q.quad_uv {
        face_vt.push(uv.map(|c| {
            *vt_index.entry(c).or_insert_with(|| {
                vts.push(c);
                vts.len() - 1
            })
        }));
    }
    if let Some(path) = obj {
        let mut out = String::new();
        let source = &q.source_file;
        let (mean, p95) = incflat_artifact::quads::mean_p95(&q.distortion);
        let _ = writeln!(
            out,
            "# incflat quad mesh ({source}): {} quads, {} vertices, {} irregular (the cones)\n\
             # vt: corner UVs in grid units (one unit is one quad edge, {} mesh units)\n\
             # distortion (Fig. 11, per quad): mean {mean:.6}, p95 {p95:.6}",
            q.quads.len(),
            n,
            q.irregular.len(),
            crate::write_obj::format_f64(q.edge_length)
        );
        for p in &q.positions {
            let f = crate::write_obj::format_f64;
            let _ = writeln!(out, "v {} {} {}", f(p[0]), f(p[1]), f(p[2]));
        }
        for c in &vts {
            let _ = writeln!(out, "vt {} {}", c[0], c[1]);
        }
        for (f, t) in q.quads.iter().zip(&face_vt) {
            let _ = writeln!(
                out,
                "f {}/{} {}/{} {}/{} {}/{}",
                f[0] + 1,
                t[0] + 1,
                f[1] + 1,
                t[1] + 1,
                f[2] + 1,
                t[2] + 1,
                f[3] + 1,
                t[3] + 1
            );
        }
        incflat_stage::write_file(path, out.as_bytes())?;
        note(&format!("mesh-io: wrote {}", path.display()));
    }
    if let Some(path) = glb {
        // glTF has no quads: each quad as the triangles (0, 1, 2), (0, 2, 3).
        let tris: Vec<[u32; 3]> = q
            .quads
            .iter()
            .flat_map(|f| [[f[0], f[1], f[2]], [f[0], f[2], f[3]]])
            .collect();
        let tri_uv: Vec<[u32; 3]> = face_vt
            .iter()
            .flat_map(|t| {
                let t = t.map(|i| i as u32);
                [[t[0], t[1], t[2]], [t[0], t[2], t[3]]]
            })
            .collect();
        let uvs: Vec<[f64; 2]> = vts.iter().map(|c| [c[0] as f64, c[1] as f64]).collect();
        let bytes = crate::write_glb::glb_with_uvs(&q.positions, &tris, &uvs, &tri_uv)
            .map_err(|e| StageError::of(e, format!("writing `{}`", path.display())))?;
        incflat_stage::write_file(path, &bytes)?;
        note(&format!("mesh-io: wrote {}", path.display()));
    }
    if let Some(path) = map {
        let kinds = ["vertex", "edge", "face"];
        let vertices: Vec<serde_json::Value> = q
            .sources
            .iter()
            .map(|s| {
                serde_json::json!({
                    "face": s.face,
                    "bary": s.bary,
                    "on": kinds.get(s.kind as usize).copied().unwrap_or("face"),
                    "element": s.element,
                })
            })
            .collect();
        let doc = serde_json::json!({
            "format": "incflat quads map v1",
            "about": "per quad vertex (OBJ order, 0-based): the input face (0-based, in the MESH artifact's order: the \
                      input's triangles after cleaning) and barycentric coordinates in its vertex order; `on` says \
                      whether the point is at a mesh vertex, inside an edge or inside a face",
            "vertices": vertices,
        });
        let text = serde_json::to_string(&doc).map_err(StageError::internal)?;
        incflat_stage::write_file(path, text.as_bytes())?;
        note(&format!("mesh-io: wrote {}", path.display()));
    }
    Ok(())
}

/// The per-face UV indices of a UV set, checked against the mesh: one UV per
/// corner, every index in range, every UV finite.
pub fn checked_face_uvs(m: &dto::Mesh, p: &Param) -> Result<Vec<[u32; 3]>, StageError> {
    face_uvs_of(m, &p.uvs, &p.corner_uv)
}

/// [`checked_face_uvs`] for any UV set (`uvs`, and `corner_uv`: one index per corner).
pub fn face_uvs_of(m: &dto::Mesh, uvs: &[[f64; 2]], corner_uv: &[u32]) -> Result<Vec<[u32; 3]>, StageError> {
    let bad = |msg: String| StageError::input(anyhow::anyhow!(msg));
    if corner_uv.len() != 3 * m.faces.len() {
        return Err(bad(format!(
            "{} corner UVs for {} faces",
            corner_uv.len(),
            m.faces.len()
        )));
    }
    if let Some(c) = corner_uv.iter().position(|&w| w as usize >= uvs.len()) {
        return Err(bad(format!(
            "corner {c} refers to UV {} of {}",
            corner_uv[c],
            uvs.len()
        )));
    }
    if let Some(i) = uvs.iter().position(|t| !(t[0].is_finite() && t[1].is_finite())) {
        return Err(bad(format!("UV {i} is not finite: {:?}", uvs[i])));
    }
    Ok(corner_uv.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// Writes an OBJ with `vt` lines (the input file's vertex list, see
/// [`crate::write_obj::obj_of_mesh`]) atomically.
pub fn write_obj_file(
    path: &Path,
    m: &dto::Mesh,
    uvs: &[[f64; 2]],
    face_uvs: &[[u32; 3]],
    header: &str,
) -> Result<(), StageError> {
    let (text, restored) = crate::write_obj::obj_of_mesh(m, uvs, face_uvs, header);
    if !restored && m.source.n_input_vertices != m.positions.len() as u64 {
        note(&format!(
            "mesh-io: note: {} of the input's {} vertices cannot be restored (an old MESH artifact, or \
             non-finite positions); the OBJ has the {} mesh vertices",
            m.source.n_input_vertices - m.positions.len() as u64,
            m.source.n_input_vertices,
            m.positions.len()
        ));
    }
    incflat_stage::write_file(path, text.as_bytes())?;
    note(&format!("mesh-io: wrote {}", path.display()));
    Ok(())
}

/// `mesh-io repair-map`: the `repair.json` of a MESH artifact (see
/// [`crate::write_obj::repair_map_json`]).
pub fn repair_map(mesh: &Path, output: &Path) -> Result<(), StageError> {
    let mut run = Run::new("mesh-io", env!("CARGO_PKG_VERSION"));
    let m = run.mesh(mesh)?;
    incflat_stage::write_file(output, crate::write_obj::repair_map_json(&m.payload).as_bytes())?;
    note(&format!("mesh-io: wrote {}", output.display()));
    Ok(())
}

/// Writes a binary glTF with `TEXCOORD_0` atomically.
pub fn write_glb_file(path: &Path, m: &dto::Mesh, uvs: &[[f64; 2]], face_uvs: &[[u32; 3]]) -> Result<(), StageError> {
    let bytes = crate::write_glb::glb_with_uvs(&m.positions, &m.faces, uvs, face_uvs)
        .map_err(|e| StageError::of(e, format!("writing `{}`", path.display())))?;
    incflat_stage::write_file(path, &bytes)?;
    note(&format!("mesh-io: wrote {}", path.display()));
    Ok(())
}

/// The import report: counts per component and the cleaning findings.
pub fn import_summary(m: &dto::Mesh) -> String {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The only mesh-io error that is a bug of ours is not exit code 2.
    #[test]
    fn internal_errors_are_not_invalid_input() {
        assert_eq!(MeshError::Internal("x".into()).failure(), Failure::Internal);
        assert_eq!(WriteError::Gltf("x".into()).failure(), Failure::Internal);
        assert_eq!(ReadError::Io(std::io::Error::other("x")).failure(), Failure::Io);
        assert_eq!(MeshError::TooLarge(1).failure(), Failure::InvalidInput);
    }
}
