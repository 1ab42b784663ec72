//! Snapshot tests of `discrete-geometry` over the committed clean fixtures:
//! one data-driven `check(fixture) -> String`.

#![allow(clippy::unwrap_used)] // tests may panic on broken fixtures

use std::f64::consts::PI;

use discrete_geometry::{cut_graph, cut_mesh, generator_loops, tree_cotree, Geometry, LoopKind};
use incflat_mesh::{VertexData, VertexId};
use mesh_io::{clean, input::read_path, CleanOptions};

/// Fixed-precision float, `-0.000000` normalised.
fn f(x: f64) -> String {
    let s = format!("{x:.6}");
    if s == "-0.000000" {
        "0.000000".into()
    } else {
        s
    }
}

fn ok(b: bool) -> &'static str {
    if b {
        "ok"
    } else {
        "FAIL"
    }
}

fn check(file: &str) -> String {
    let read = read_path(&incflat_testkit::fixtures_dir().join(file)).unwrap();
    let c = clean(&read.raw, &CleanOptions::default()).unwrap();
    let positions = VertexData::from_vec(c.positions.clone());
    let mesh = &c.mesh;
    let geom = Geometry::new(mesh, &positions).unwrap();
    let curv = geom.vertex_curvatures();
    let mut s = format!(
        "stage: discrete-geometry  fixture: {file}  V={} E={} F={} components={}\n",
        mesh.n_vertices(),
        mesh.n_edges(),
        mesh.n_faces(),
        mesh.n_components()
    );
    s += &format!("total area = {}\n", f(geom.total_area()));
    let mixed: f64 = geom.vertex_areas_mixed_voronoi().iter().sum();
    s += &format!(
        "mixed voronoi area sum = total area: {}\n",
        ok((mixed - geom.total_area()).abs() < 1e-9)
    );
    let tc = tree_cotree(mesh, geom.edge_lengths());
    let gens = generator_loops(mesh, &tc);
    let residuals = geom.gauss_bonnet_residual();
    for (i, t) in mesh.component_topology().iter().enumerate() {
        let total: f64 = mesh
            .vertices()
            .filter(|&v| mesh.vertex_component(v).0 as usize == i)
            .map(|v| curv[v])
            .sum();
        s += &format!(
            "component {i}: chi={} genus={} boundary_loops={} total curvature = {} = 2 pi chi: {}\n",
            t.euler_characteristic,
            t.genus,
            t.n_boundary_loops,
            f(total),
            ok(residuals[i].abs() <= 1e-9 * (2.0 * PI * t.euler_characteristic as f64).abs().max(1.0))
        );
    }
    // Curvature concentration: the vertices with |K| > 1e-9, at most 12 of them.
    let mut cones: Vec<(VertexId, f64)> = mesh
        .vertices()
        .filter(|&v| !mesh.is_boundary_vertex(v) && curv[v].abs() > 1e-9)
        .map(|v| (v, curv[v]))
        .collect();
    s += &format!("interior vertices with |K| > 1e-9: {}\n", cones.len());
    if cones.len() <= 12 {
        cones.sort_by_key(|c| c.0);
        for (v, k) in cones {
            s += &format!("  {v}: K = {} (= {} pi/2)\n", f(k), f(k / (PI / 2.0)));
        }
    }
    s += &format!("leftover edges: {}\n", tc.leftover().len());
    for g in &gens {
        let kind = match g.kind {
            LoopKind::Handle { edge } => format!("handle closed by {edge}"),
            LoopKind::Boundary { boundary_loop } => format!("around boundary loop {boundary_loop}"),
        };
        s += &format!(
            "generator (component {}): {kind}, {} faces\n",
            g.component.0,
            g.faces.len()
        );
    }
    for cones in [vec![], mesh.vertices().step_by(17).collect::<Vec<_>>()] {
        let seams = cut_graph(mesh, &tc, &cones);
        let cut = cut_mesh(mesh, &seams);
        let disks = cut
            .component_topology(mesh)
            .iter()
            .all(|t| t.euler_characteristic == 1 && t.n_boundary_loops == 1);
        s += &format!(
            "cut with {} cones: {} seam edges, {} wedges, every component a disk: {}\n",
            cones.len(),
            cut.n_seam_edges(),
            cut.n_wedges(),
            ok(disks)
        );
    }
    s
}

#[test]
fn discrete_geometry_fixtures() {
    for fx in incflat_testkit::clean_fixtures() {
        let name = fx.file.replace(['/', '.'], "_");
        insta::assert_snapshot!(name, check(fx.file));
    }
}
