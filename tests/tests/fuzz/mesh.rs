//! Target `obj`, `off`, `ply`, `gltf`: the mesh-io readers, then import, load and a codec round trip.

use crate::*;

pub(crate) fn mesh_target(format: InputFormat, input: &[u8]) -> Outcome {
    let raw = match format {
        InputFormat::Obj => mesh_io::obj::read_obj(input),
        InputFormat::Off => mesh_io::off::read_off(input),
        InputFormat::Ply => mesh_io::ply::read_ply(input),
        InputFormat::Gltf => mesh_io::gltf_io::read_gltf(input),
    };
    let raw = match raw {
        Ok(r) => r,
        Err(e) => {
            black_box(e.to_string());
            return Outcome::Rejected;
        }
    };
    if raw.vertex_lines.len() != raw.positions.len() || raw.polygon_lines.len() != raw.polygons.len() {
        return Outcome::Violation("reader: line tables do not match the vertex or polygon count".into());
    }
    let read = ReadFile {
        format,
        raw,
        digest: incflat_artifact::sha256(input),
    };
    let mut accepted = false;
    for weld in [false, true] {
        let (cleaned, payload) = match mesh_io::import(
            &read,
            "fuzz-input",
            &CleanOptions {
                weld,
                ..Default::default()
            },
        ) {
            Ok(x) => x,
            Err(e) => {
                black_box(e.to_string());
                continue;
            }
        };
        accepted = true;
        if cleaned.vertex_of_input.len() != read.raw.positions.len() {
            return Outcome::Violation(format!(
                "import: vertex_of_input has {} entries for {} input vertices (weld {weld})",
                cleaned.vertex_of_input.len(),
                read.raw.positions.len()
            ));
        }
        if let Err(e) = mesh_io::from_artifact(&payload) {
            return Outcome::Violation(format!(
                "from_artifact: rejects the MESH payload that import wrote (weld {weld}): {e}"
            ));
        }
        match incflat_artifact::codec::encode(&payload).map(|b| incflat_artifact::codec::decode::<Mesh>(&b)) {
            Ok(Ok(back)) if back == payload => {}
            Ok(Ok(_)) => return Outcome::Violation("codec: the round trip changed the MESH payload".into()),
            Ok(Err(e)) | Err(e) => return Outcome::Violation(format!("codec: MESH payload round trip fails: {e}")),
        }
        black_box(payload.summary());
    }
    if accepted {
        Outcome::Accepted
    } else {
        Outcome::Rejected
    }
}

/// Target `soup`: the repair (`mesh_io::clean` steps 10-12) on a random
/// triangle soup over few vertices, where non-manifold edges and vertices and
/// Moebius-like gluings are the rule. Byte 0 sets the vertex count
/// (`3 + b % 30`), every further 3 bytes a triangle (`b % n` each); positions
/// are fixed points in general position.
///
/// Guarantees checked: by default the import succeeds (or finds nothing left
/// to keep); every vertex sits at its input vertex's position; `--strict`
/// either gives the same mesh or rejects exactly what a repair finding says.
pub(crate) fn soup_target(input: &[u8]) -> Outcome {
    let Some((&b0, rest)) = input.split_first() else {
        return Outcome::Rejected;
    };
    let nv = 3 + usize::from(b0 % 30);
    let positions: Vec<[f64; 3]> = (0..nv)
        .map(|i| {
            let t = 2.399_963 * i as f64;
            let r = 1.0 + 0.3 * (i % 3) as f64;
            [r * t.cos(), r * t.sin(), (0.618_034 * i as f64).fract()]
        })
        .collect();
    let polygons: Vec<Vec<i64>> = rest
        .chunks_exact(3)
        .take(4096)
        .map(|c| c.iter().map(|&b| i64::from(b) % nv as i64).collect())
        .collect();
    let raw = mesh_io::RawMesh {
        vertex_lines: (1..=nv as u32).collect(),
        polygon_lines: (0..polygons.len() as u32).map(|i| nv as u32 + 1 + i).collect(),
        positions,
        polygons,
    };
    let repaired = match mesh_io::clean(&raw, &CleanOptions::default()) {
        Ok(c) => c,
        Err(mesh_io::MeshError::Empty { .. } | mesh_io::MeshError::NothingLeft { .. }) => return Outcome::Rejected,
        Err(e) => return Outcome::Violation(format!("repair: the default import failed: {e}")),
    };
    for (v, p) in repaired.positions.iter().enumerate() {
        if *p != raw.positions[repaired.input_vertex[v] as usize] {
            return Outcome::Violation(format!("repair: vertex {v} is not at its input vertex's position"));
        }
    }
    let repairs = [
        "non-manifold-edges",
        "non-orientable",
        "non-manifold-vertices",
        "tangled-faces",
    ];
    let repaired_something = repaired.findings.iter().any(|f| repairs.contains(&f.code));
    let strict = CleanOptions {
        strict: true,
        ..Default::default()
    };
    match mesh_io::clean(&raw, &strict) {
        Ok(s) if s.faces == repaired.faces && s.positions == repaired.positions && !repaired_something => {}
        Ok(_) => return Outcome::Violation("strict: accepted a mesh that repair changed".into()),
        Err(
            mesh_io::MeshError::NonManifoldEdge { .. }
            | mesh_io::MeshError::NonManifoldVertex { .. }
            | mesh_io::MeshError::NonOrientable { .. },
        ) if repaired_something => {}
        Err(e) => return Outcome::Violation(format!("strict: {e}, but repair found nothing to repair")),
    }
    black_box(repaired.mesh.component_topology());
    Outcome::Accepted
}
