//! Backward compatibility: the committed artifacts in `fixtures/artifacts/v1`
//! (and `v2`, for kinds at schema 2) still decode with the current code, with
//! the values they were written with, and their payloads re-encode to the same
//! bytes (the codec is stable). Older schemas migrate forward: a v1 MESH
//! decodes as the current MESH with an empty `other_input_positions`.

#![allow(clippy::unwrap_used)] // a test: panics are failures

use std::path::PathBuf;

use incflat_artifact::{
    candidates::Candidates, codec, cones::Cones, decode, field::Field, geometry::Geometry, grid::Grid, mesh::Mesh,
    param::Param, quads::Quads, Payload,
};

fn golden(name: &str) -> Vec<u8> {
    golden_in("v1", name)
}

fn golden_in(dir: &str, name: &str) -> Vec<u8> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures/artifacts")
        .join(dir)
        .join(name);
    std::fs::read(p).unwrap()
}

fn payload_round_trips<P: Payload + PartialEq + std::fmt::Debug>(bytes: &[u8]) -> P {
    let a = decode::<P>(bytes).unwrap();
    let env = incflat_artifact::read_envelope(bytes).unwrap();
    assert_eq!(env.schema_version, P::SCHEMA);
    assert_eq!(
        codec::encode(&a.payload).unwrap(),
        env.payload,
        "re-encoding changes the payload bytes"
    );
    a.payload
}

#[test]
fn v1_artifacts_still_decode() {
    let mesh_bytes = golden("cube.mesh.art");
    let env = incflat_artifact::read_envelope(&mesh_bytes).unwrap();
    assert_eq!(env.schema_version, 1);
    let v1: incflat_artifact::mesh::v1::Mesh = codec::decode(env.payload).unwrap();
    assert_eq!(
        codec::encode(&v1).unwrap(),
        env.payload,
        "re-encoding changes the payload bytes"
    );
    let mesh: Mesh = decode::<Mesh>(&mesh_bytes).unwrap().payload;
    assert_eq!(mesh.positions, v1.positions, "migrated from v1");
    assert!(mesh.other_input_positions.is_empty());
    assert!(
        mesh.input_vertices().is_some(),
        "nothing was dropped: the input list is the mesh's"
    );
    assert_eq!((mesh.positions.len(), mesh.faces.len()), (98, 192));
    assert_eq!(mesh.components[0].euler_characteristic, 2);
    let digest = decode::<Mesh>(&mesh_bytes).unwrap().payload_digest;

    let g_bytes = golden("cube.geometry.art");
    let g: Geometry = payload_round_trips(&g_bytes);
    assert_eq!(g.primal_parent.len(), 98);
    assert!(g.generators.is_empty());
    decode::<Geometry>(&g_bytes).unwrap().check_mesh(&digest).unwrap();

    let c_bytes = golden("cube.candidates.art");
    let c: Candidates = payload_round_trips(&c_bytes);
    assert_eq!(c.candidates.len(), 8);
    assert!(c
        .candidates
        .iter()
        .all(|k| (k.curvature - std::f64::consts::FRAC_PI_2).abs() < 1e-9));
    decode::<Candidates>(&c_bytes).unwrap().check_mesh(&digest).unwrap();

    let k_bytes = golden("cube.cones.art");
    let k: Cones = payload_round_trips(&k_bytes);
    assert_eq!(k.cones.len(), 8);
    assert!(k.cones.iter().all(|c| c.k == 1));
    assert_eq!(k.components[0].sum_k, 8);
    decode::<Cones>(&k_bytes).unwrap().check_mesh(&digest).unwrap();

    let f_bytes = golden("cube.field.art");
    let f: Field = payload_round_trips(&f_bytes);
    assert_eq!(f.seam_edges.len(), f.seam_k.len());
    assert!(!f.seam_edges.is_empty());
    assert_eq!(f.theta.len(), 192);
    assert!(f.energy < 1e-18, "the cube's edge-aligned cross-field has zero energy");
    decode::<Field>(&f_bytes).unwrap().check_mesh(&digest).unwrap();

    let p_bytes = golden("cube.param.art");
    let p: Param = payload_round_trips(&p_bytes);
    assert_eq!(p.corner_uv.len(), 3 * 192);
    assert!(p.corner_uv.iter().all(|&w| (w as usize) < p.uvs.len()));
    assert_eq!(p.init, "cross-field");
    assert_eq!(p.metrics.n_cones, 8);
    assert!(p.metrics.max_distortion < 1e-9, "the cube unfolds isometrically");
    decode::<Param>(&p_bytes).unwrap().check_mesh(&digest).unwrap();
}

#[test]
fn v2_mesh_artifacts_decode_and_restore_the_input_vertices() {
    let cube: Mesh = payload_round_trips(&golden_in("v2", "cube.mesh.art"));
    let old: Mesh = decode::<Mesh>(&golden("cube.mesh.art")).unwrap().payload;
    assert_eq!(cube, old, "v1 and v2 of the same input agree once migrated");
    // A tetrahedron plus an unused vertex 4 at (2, 2, 2): dropped from the
    // mesh, kept in other_input_positions, restored in input order.
    let m: Mesh = payload_round_trips(&golden_in("v2", "unreferenced_vertex.mesh.art"));
    assert_eq!((m.positions.len(), m.source.n_input_vertices), (4, 5));
    assert_eq!(m.other_input_positions, vec![[2.0, 2.0, 2.0]]);
    let (all, index) = m.input_vertices().unwrap();
    assert_eq!(all.len(), 5);
    assert_eq!(all[4], [2.0, 2.0, 2.0]);
    assert_eq!(&all[..4], &m.positions[..]);
    assert_eq!(index, vec![0, 1, 2, 3]);
}

#[test]
fn v1_grid_artifact_decodes_with_its_integers() {
    // `make grid MESH=fixtures/meshes/cube.obj GRID_ARGS="--quads 96"`, on the
    // v2 cube mesh: a 4 x 4 grid on every face of the cube.
    let mesh = decode::<Mesh>(&golden_in("v2", "cube.mesh.art")).unwrap();
    let digest = mesh.payload_digest;
    let corners: Vec<u32> = mesh.payload.faces.iter().flatten().copied().collect();
    let bytes = golden("cube.grid.art");
    let g: Grid = payload_round_trips(&bytes);
    decode::<Grid>(&bytes).unwrap().check_mesh(&digest).unwrap();
    assert_eq!(g.corner_uv.len(), 3 * 192);
    assert!(g.corner_uv.iter().all(|&w| (w as usize) < g.uvs.len()));
    assert_eq!(g.requested_quads, 96.0);
    assert!((g.achieved_quads - 96.0).abs() < 1e-9);
    assert_eq!(g.cones.len(), 8);
    assert!(g.cones.iter().all(|c| c.k == 1));
    for c in &g.cones {
        let corner = corners.iter().position(|&w| w == c.vertex).unwrap();
        let uv = g.uvs[g.corner_uv[corner] as usize];
        assert!((uv[0] - c.uv[0] as f64).abs() < 1e-9 && (uv[1] - c.uv[1] as f64).abs() < 1e-9);
    }
    assert!(!g.transitions.is_empty());
    assert!(g.transitions.iter().all(|t| t.k < 4));
    assert_eq!(g.metrics.flipped, 0);
    assert!(g.metrics.max_distortion < 1e-9, "the cube's 4 x 4 grid is isometric");
}

#[test]
fn v1_quads_artifact_decodes_with_its_quads() {
    // `quad-extract --mesh v2/cube.mesh.art --grid v1/cube.grid.art`: the 4 x 4
    // grid of every cube face as 96 quads, the 8 corners of valence 3.
    let mesh = decode::<Mesh>(&golden_in("v2", "cube.mesh.art")).unwrap();
    let bytes = golden("cube.quads.art");
    let q: Quads = payload_round_trips(&bytes);
    decode::<Quads>(&bytes)
        .unwrap()
        .check_mesh(&mesh.payload_digest)
        .unwrap();
    assert_eq!(q.source_file, "cube.obj");
    assert_eq!(q.quads.len(), 96);
    assert_eq!(q.positions.len(), 98);
    assert_eq!(q.sources.len(), 98);
    assert_eq!(q.irregular.len(), 8);
    assert!(q.irregular.iter().all(|i| i.valence == 3));
    assert!((q.edge_length - 0.25).abs() < 1e-12);
    assert_eq!(q.requested_quads, 96.0);
    // Every vertex of the cube's 4 x 4 grids is a multiple of 1/4 and
    // interpolates from its source face.
    for (p, s) in q.positions.iter().zip(&q.sources) {
        let f = mesh.payload.faces[s.face as usize];
        for (j, x) in p.iter().enumerate() {
            assert!((4.0 * x - (4.0 * x).round()).abs() < 1e-9, "{p:?}");
            let y: f64 = (0..3)
                .map(|i| s.bary[i] * mesh.payload.positions[f[i] as usize][j])
                .sum();
            assert!((x - y).abs() < 1e-12);
        }
    }
    assert!(q.distortion.iter().all(|&d| d < 1e-9));
}
