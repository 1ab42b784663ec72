//! Corpus test: every mesh in `../shared/meshes` loads. A clean one has the
//! topology that its `index.json` records; a dirty one is repaired with the
//! findings its defect calls for, and with `strict` fails with the expected
//! typed error instead; no panic. Every loaded mesh also goes through
//! discrete-geometry, with Gauss-Bonnet, generator counts and the cut-to-disk
//! check.
//!
//! Skipped (with a note) when the shared folder is missing; set
//! `INCFLAT_SHARED` to use another location.

#![allow(clippy::unwrap_used, clippy::print_stderr)] // a test: panics are failures, notes go to stderr

use std::f64::consts::PI;

use discrete_geometry::{cut_graph, cut_mesh, generator_loops, tree_cotree, Geometry, LoopKind};
use incflat_mesh::VertexData;
use mesh_io::{clean, input::read_path, CleanOptions, MeshError};
use serde_json::Value;

/// What the dirty meshes must give with `strict` (without `--weld`), and the
/// finding that repairs it by default, by name.
fn expected_error(name: &str) -> Option<(&'static str, &'static str)> {
    Some(match name {
        "beetle_sutherland" | "bunny_trimesh" | "degenerated" | "fan3" => ("NonManifoldEdge", "non-manifold-edges"),
        "cow_nmvertex" | "hourglass_ico" | "teapot" => ("NonManifoldVertex", "non-manifold-vertices"),
        "moebius" => ("NonOrientable", "non-orientable"),
        _ => return None,
    })
}

fn variant(e: &MeshError) -> &'static str {
    match e {
        MeshError::Empty { .. } => "Empty",
        MeshError::NothingLeft { .. } => "NothingLeft",
        MeshError::IndexOutOfRange { .. } => "IndexOutOfRange",
        MeshError::NonFinite { .. } => "NonFinite",
        MeshError::Extent { .. } => "Extent",
        MeshError::ZeroArea { .. } => "ZeroArea",
        MeshError::NonManifoldEdge { .. } => "NonManifoldEdge",
        MeshError::NonOrientable { .. } => "NonOrientable",
        MeshError::NonManifoldVertex { .. } => "NonManifoldVertex",
        MeshError::Internal(_) => "Internal",
        MeshError::TooLarge(_) => "TooLarge",
    }
}

#[test]
fn shared_corpus_topology_and_errors() {
    let Some(root) = incflat_e2e::shared_dir() else {
        eprintln!("note: ../shared/meshes not found; corpus test skipped");
        return;
    };
    let index: Value = serde_json::from_slice(&std::fs::read(root.join("meshes/index.json")).unwrap()).unwrap();
    let meshes = index["meshes"].as_array().unwrap();
    assert!(meshes.len() >= 40, "index lists {} meshes", meshes.len());
    let mut n_ok = 0;
    for m in meshes {
        let name = m["name"].as_str().unwrap();
        let file = root.join("meshes").join(m["file"].as_str().unwrap());
        let read = read_path(&file).unwrap_or_else(|e| panic!("{name}: read error {e}"));
        assert_eq!(
            read.raw.positions.len() as u64,
            m["V"].as_u64().unwrap(),
            "{name}: file vertices"
        );
        assert_eq!(
            read.raw.polygons.len() as u64,
            m["F"].as_u64().unwrap(),
            "{name}: file faces"
        );
        let strict = CleanOptions {
            strict: true,
            ..Default::default()
        };
        let repaired = clean(&read.raw, &CleanOptions::default());
        // Strict: the file as it is (the index's topology), or the typed error.
        let as_is = match (expected_error(name), clean(&read.raw, &strict)) {
            (Some((want, _)), Err(e)) => {
                assert_eq!(variant(&e), want, "{name}: {e}");
                assert!(
                    e.to_string().contains("line "),
                    "{name}: the message must name the line: {e}"
                );
                None
            }
            (Some((want, _)), Ok(_)) => panic!("{name}: expected {want} with strict, but it loaded"),
            (None, Err(e)) => panic!("{name}: unexpected error {e}"),
            (None, Ok(c)) => Some(c),
        };
        let c = repaired.unwrap_or_else(|e| panic!("{name}: repair failed: {e}"));
        if let Some((_, code)) = expected_error(name) {
            let f = c.findings.iter().find(|f| f.code == code);
            assert!(
                f.is_some_and(|f| f.count > 0),
                "{name}: no {code} finding: {:?}",
                c.findings
            );
        }
        check_geometry(name, &c);
        let Some(s) = as_is else { continue };
        // The default differs from strict only where it zipped cracks.
        let zipped = c.findings.iter().find(|f| f.code == "cracks").map_or(0, |f| f.count);
        assert!(
            zipped > 0 || (c.faces == s.faces && c.positions == s.positions),
            "{name}: repair changed a mesh it found nothing to repair in"
        );
        if name == "busted_soup" {
            // An unwelded STL soup of a closed surface: every edge a crack.
            let t = c.mesh.component_topology();
            assert_eq!((t.len(), t[0].euler_characteristic, t[0].n_boundary_loops), (1, 2, 0));
            assert_eq!(zipped, t[0].n_edges);
        }
        n_ok += 1;
        let unref = m["unreferenced_vertices"].as_u64().unwrap();
        let dup_f = m["duplicate_faces"].as_u64().unwrap();
        assert_eq!(s.positions.len() as u64, m["V"].as_u64().unwrap() - unref, "{name}: V");
        assert_eq!(s.faces.len() as u64, m["F"].as_u64().unwrap() - dup_f, "{name}: F");
        let topo = s.mesh.component_topology();
        assert_eq!(
            topo.len() as u64,
            m["components"].as_u64().unwrap(),
            "{name}: components"
        );
        let b: usize = topo.iter().map(|t| t.n_boundary_loops).sum();
        assert_eq!(
            b as u64,
            m["boundary_loops"].as_u64().unwrap(),
            "{name}: boundary loops"
        );
        let chi: i64 = topo.iter().map(|t| t.euler_characteristic).sum();
        assert_eq!(chi, m["euler_characteristic"].as_i64().unwrap(), "{name}: chi");
        if let Some(g) = m["genus"].as_u64() {
            if topo.len() == 1 {
                assert_eq!(u64::from(topo[0].genus), g, "{name}: genus");
            }
        }
        let zero_area = s
            .findings
            .iter()
            .find(|f| f.code == "zero-area-faces")
            .map_or(0, |f| f.count);
        let want = if name == "capsule_degenerate" { 200 } else { 0 };
        assert_eq!(zero_area, want, "{name}: zero-area faces reported");
    }
    assert!(n_ok >= 30, "only {n_ok} meshes loaded");
    // capsule_degenerate's 200 zero-area faces load (reported; the stages
    // mollify), or are an error naming the first one's line when asked.
    let capsule = root.join("meshes/dirty/capsule_degenerate.obj");
    let strict = CleanOptions {
        reject_zero_area: true,
        ..Default::default()
    };
    let e = clean(&read_path(&capsule).unwrap().raw, &strict).unwrap_err();
    assert_eq!(variant(&e), "ZeroArea", "{e}");
    assert!(
        e.to_string().contains("line ") && e.to_string().contains("try --weld"),
        "{e}"
    );
    // It is an unwelded closed capsule: welding repairs it.
    let capsule = root.join("meshes/dirty/capsule_degenerate.obj");
    let c = clean(
        &read_path(&capsule).unwrap().raw,
        &CleanOptions {
            weld: true,
            ..Default::default()
        },
    )
    .unwrap();
    let t = c.mesh.component_topology();
    assert_eq!((t.len(), t[0].euler_characteristic, t[0].n_boundary_loops), (1, 2, 0));
}

fn check_geometry(name: &str, c: &mesh_io::Cleaned) {
    let positions = VertexData::from_vec(c.positions.clone());
    let geom = Geometry::new(&c.mesh, &positions).unwrap();
    let topo = c.mesh.component_topology();
    for (i, r) in geom.gauss_bonnet_residual().iter().enumerate() {
        let scale = (2.0 * PI * topo[i].euler_characteristic as f64).abs().max(1.0);
        assert!(
            r.abs() <= 1e-9 * scale,
            "{name}: component {i} Gauss-Bonnet residual {r:e}"
        );
    }
    let tc = tree_cotree(&c.mesh, geom.edge_lengths());
    let gens = generator_loops(&c.mesh, &tc);
    let expected: usize = topo
        .iter()
        .map(|t| 2 * t.genus as usize + t.n_boundary_loops.saturating_sub(1))
        .sum();
    assert_eq!(gens.len(), expected, "{name}: generators");
    let handles = gens
        .iter()
        .filter(|g| matches!(g.kind, LoopKind::Handle { .. }))
        .count();
    assert_eq!(
        handles,
        topo.iter().map(|t| 2 * t.genus as usize).sum::<usize>(),
        "{name}: handle loops"
    );
    if topo.len() <= 10 {
        let cut = cut_mesh(&c.mesh, &cut_graph(&c.mesh, &tc, &[]));
        for t in cut.component_topology(&c.mesh) {
            assert_eq!(
                (t.euler_characteristic, t.n_boundary_loops),
                (1, 1),
                "{name}: cut is not a disk"
            );
        }
    }
}
