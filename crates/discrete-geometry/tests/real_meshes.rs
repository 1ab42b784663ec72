//! Sanity checks on the real meshes of `/work/shared/meshes` (skipped when absent):
//! Gauss-Bonnet, area sums and the full tree-cotree / generator / cut-graph checks.
#![allow(clippy::unwrap_used)]

mod common;

use std::f64::consts::PI;
use std::path::Path;

use common::check::check_topology;
use common::read_obj;
use discrete_geometry::Geometry;
use incflat_mesh::{ManifoldMesh, VertexData};

const DIRS: [&str; 4] = ["small", "boundary", "genus", "paper"];

#[test]
fn real_meshes_sanity() {
    let root = Path::new("/work/shared/meshes");
    if !root.exists() {
        return;
    }
    let mut worst_rel: f64 = 0.0;
    for dir in DIRS {
        let Ok(rd) = std::fs::read_dir(root.join(dir)) else {
            continue;
        };
        let mut files: Vec<_> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
        files.sort();
        for path in files.into_iter().filter(|p| p.extension().is_some_and(|x| x == "obj")) {
            let (p, f) = read_obj(&path).unwrap();
            let name = path.file_name().unwrap().to_string_lossy().to_string();
            let Ok(mesh) = ManifoldMesh::new(p.len(), &f) else {
                continue;
            };
            let pos = VertexData::from_vec(p);
            let g = Geometry::new(&mesh, &pos).unwrap();
            let topo = mesh.component_topology();
            let res = g.gauss_bonnet_residual();
            for (c, r) in res.iter().enumerate() {
                let scale = (2.0 * PI * topo[c].euler_characteristic.abs() as f64).max(2.0 * PI);
                let rel = r.abs() / scale;
                assert!(rel < 1e-9, "{name} component {c}: Gauss-Bonnet residual {r}");
                worst_rel = worst_rel.max(rel);
            }
            let total = g.total_area();
            let mixed: f64 = g.vertex_areas_mixed_voronoi().iter().sum();
            assert!((mixed - total).abs() <= 1e-10 * total, "{name}: mixed areas");
            check_topology(&name, &mesh, g.edge_lengths());
            eprintln!(
                "{name}: V={} F={} GB residuals {:?}",
                mesh.n_vertices(),
                mesh.n_faces(),
                res
            );
        }
    }
    eprintln!("worst relative Gauss-Bonnet residual: {worst_rel:.3e}");
}

/// Timing of every stage on the largest corpus mesh (run with `--ignored --nocapture`).
#[test]
#[ignore]
fn large_mesh_timing() {
    use discrete_geometry::*;
    use std::time::Instant;
    let path = Path::new("/work/shared/meshes/large/igea_268k.obj");
    let Some((p, f)) = read_obj(path) else { return };
    let t0 = Instant::now();
    let mesh = ManifoldMesh::new(p.len(), &f).unwrap();
    let pos = VertexData::from_vec(p);
    let lap = |s: &str, t: Instant| eprintln!("{s:<28} {:8.1} ms", t.elapsed().as_secs_f64() * 1e3);
    lap("ManifoldMesh::new", t0);
    let g = Geometry::new(&mesh, &pos).unwrap();
    let t = Instant::now();
    g.edge_lengths();
    lap("edge lengths", t);
    let t = Instant::now();
    g.corner_angles();
    lap("corner angles", t);
    let t = Instant::now();
    g.vertex_curvatures();
    lap("curvatures", t);
    let t = Instant::now();
    g.vertex_areas_mixed_voronoi();
    lap("mixed voronoi areas", t);
    let t = Instant::now();
    let w = g.cotan_weights().unwrap();
    lap("cotan weights", t);
    let t = Instant::now();
    let l = cotan_laplacian(&mesh, w);
    lap("laplacian assembly", t);
    assert_eq!(l.nrows(), mesh.n_vertices());
    let t = Instant::now();
    let tc = tree_cotree(&mesh, g.edge_lengths());
    lap("tree-cotree", t);
    let t = Instant::now();
    let gens = generator_loops(&mesh, &tc);
    lap("generator loops", t);
    let t = Instant::now();
    let cones: Vec<_> = mesh.vertices().step_by(5000).collect();
    let seams = cut_graph(&mesh, &tc, &cones);
    lap("cut graph", t);
    let t = Instant::now();
    let cut = cut_mesh(&mesh, &seams);
    let topo = cut.component_topology(&mesh);
    lap("cut mesh + topology", t);
    assert_eq!(topo[0].euler_characteristic, 1);
    assert_eq!(topo[0].n_boundary_loops, 1);
    assert!(gens.is_empty());
    eprintln!("GB residual {:?}", g.gauss_bonnet_residual());
}
