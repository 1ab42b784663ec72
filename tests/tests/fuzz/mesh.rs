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
