//! Snapshot tests of `mesh-io` over every committed fixture: one data-driven
//! `check(fixture) -> String`, the single place that calls the stage API.

#![allow(clippy::unwrap_used)] // tests may panic on broken fixtures

use std::path::Path;

use mesh_io::{clean, input::read_path, CleanOptions};

fn check(path: &Path, opts: CleanOptions) -> String {
    let rel = path
        .strip_prefix(incflat_testkit::fixtures_dir())
        .unwrap_or(path)
        .display()
        .to_string();
    let mut s = format!("fixture: {rel}  weld: {}\n", opts.weld);
    let read = match read_path(path) {
        Ok(r) => r,
        Err(e) => return s + &format!("read error: {e}\n"),
    };
    s += &format!(
        "input: format={} vertices={} polygons={}\n",
        read.format.name(),
        read.raw.positions.len(),
        read.raw.polygons.len()
    );
    match clean(&read.raw, &opts) {
        Err(e) => s += &format!("invalid: {e}\n"),
        Ok(c) => {
            s += &format!(
                "mesh: V={} F={} components={}\n",
                c.positions.len(),
                c.faces.len(),
                c.mesh.n_components()
            );
            for (i, t) in c.mesh.component_topology().iter().enumerate() {
                s += &format!(
                    "  component {i}: V={} E={} F={} chi={} genus={} boundary_loops={}\n",
                    t.n_vertices, t.n_edges, t.n_faces, t.euler_characteristic, t.genus, t.n_boundary_loops
                );
            }
            for f in &c.findings {
                s += &format!("  finding {}: {} {}\n", f.code, f.count, f.action);
                for e in &f.examples {
                    s += &format!("    {e}\n");
                }
            }
        }
    }
    s
}

#[test]
fn mesh_io_fixtures() {
    for fx in incflat_testkit::all_fixtures() {
        let path = incflat_testkit::fixtures_dir().join(fx.file);
        let name = fx.file.replace(['/', '.'], "_");
        insta::assert_snapshot!(name, check(&path, CleanOptions::default()));
    }
    // Welding turns the unwelded square into one component.
    let p = incflat_testkit::fixtures_dir().join("dirty/duplicate_positions.obj");
    insta::assert_snapshot!(
        "dirty_duplicate_positions_obj_weld",
        check(
            &p,
            CleanOptions {
                weld: true,
                ..Default::default()
            }
        )
    );
}

#[test]
fn clean_fixtures_have_the_registered_topology() {
    for fx in incflat_testkit::clean_fixtures() {
        let read = read_path(&fx.path()).unwrap();
        let c = clean(&read.raw, &CleanOptions::default()).unwrap();
        let topo = c.mesh.component_topology();
        assert_eq!(topo.len(), fx.components, "{}", fx.name);
        assert_eq!(
            topo.iter().map(|t| t.euler_characteristic).sum::<i64>(),
            fx.chi,
            "{}",
            fx.name
        );
        assert_eq!(
            topo.iter().map(|t| t.n_boundary_loops).sum::<usize>(),
            fx.boundary_loops,
            "{}",
            fx.name
        );
        assert_eq!(topo.iter().map(|t| t.genus).sum::<u32>(), fx.genus, "{}", fx.name);
        assert_eq!(c.positions.len(), fx.vertices, "{}", fx.name);
        assert_eq!(c.faces.len(), fx.triangles, "{}", fx.name);
    }
}
