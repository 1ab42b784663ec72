//! Targets `cones-json`, `cones-th-hat`, `cones-sings`, `cones-rawfield`: the cone importers on five small meshes.

use crate::*;

/// A mesh that external cones are imported for.
pub(crate) struct ConeMesh {
    pub(crate) name: &'static str,
    pub(crate) mesh: ManifoldMesh,
    pub(crate) positions: VertexData<[f64; 3]>,
    pub(crate) vertex_of_input: Vec<u32>,
}

pub(crate) fn cone_meshes() -> Vec<ConeMesh> {
    [
        ("cube", "cube.obj", false),
        ("tetrahedron", "tetrahedron.obj", false),
        ("disk", "disk.obj", false),
        ("unreferenced", "dirty/unreferenced_vertex.obj", false),
        ("welded", "dirty/duplicate_positions.obj", true),
    ]
    .iter()
    .map(|&(name, file, weld)| {
        let bytes = std::fs::read(root().join("fixtures/meshes").join(file)).unwrap();
        let raw = mesh_io::obj::read_obj(&bytes).unwrap();
        let c = mesh_io::clean(
            &raw,
            &CleanOptions {
                weld,
                ..Default::default()
            },
        )
        .unwrap();
        ConeMesh {
            name,
            positions: VertexData::from_vec(c.positions),
            mesh: c.mesh,
            vertex_of_input: c.vertex_of_input,
        }
    })
    .collect()
}

pub(crate) fn cones_target(source: ConeSource, input: &[u8], meshes: &[ConeMesh]) -> Outcome {
    let mut accepted = false;
    for m in meshes {
        match import_cones(input, source, &m.mesh, &m.positions, &m.vertex_of_input) {
            Ok(c) => {
                accepted = true;
                let n = m.mesh.n_vertices();
                if let Some(bad) = c.cones.iter().find(|&&(v, k)| v.0 as usize >= n || k == 0 || k >= 4) {
                    return Outcome::Violation(format!(
                        "import_cones: cone {bad:?} on mesh `{}` ({n} vertices) is not (vertex < #V, k != 0, k < 4)",
                        m.name
                    ));
                }
                if !c.cones.windows(2).all(|w| w[0].0 < w[1].0) {
                    return Outcome::Violation(format!(
                        "import_cones: cones on mesh `{}` are not sorted by vertex without repeats",
                        m.name
                    ));
                }
                if let Some(bad) = c
                    .boundary_targets
                    .iter()
                    .find(|&&(v, a)| v.0 as usize >= n || !a.is_finite() || a <= 0.0)
                {
                    return Outcome::Violation(format!(
                        "import_cones: boundary target {bad:?} on mesh `{}` is invalid",
                        m.name
                    ));
                }
                black_box((c.sum_k(), c.notes));
            }
            Err(e) => {
                black_box(e.to_string());
            }
        }
    }
    if accepted {
        Outcome::Accepted
    } else {
        Outcome::Rejected
    }
}
