//! Tidy checks: ARCHITECTURE.md names every crate, and the workspace's
//! dependency edges follow the layering written there.

#![allow(clippy::unwrap_used)] // a test: panics are failures

use std::collections::BTreeSet;
use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

#[test]
fn architecture_md_lists_every_crate() {
    let arch = std::fs::read_to_string(root().join("ARCHITECTURE.md")).unwrap();
    for dir in ["crates", "tools"] {
        for e in std::fs::read_dir(root().join(dir)).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            let rel = format!("{dir}/{name}");
            assert!(
                arch.contains(&format!("`{rel}`")),
                "ARCHITECTURE.md does not mention `{rel}`"
            );
        }
    }
}

/// The allowed normal (non-dev) dependency edges between workspace packages.
const ALLOWED: &[(&str, &str)] = &[
    ("incflat-stage", "incflat-artifact"),
    ("mesh-io", "incflat-mesh"),
    ("mesh-io", "incflat-artifact"),
    ("mesh-io", "incflat-stage"),
    ("discrete-geometry", "incflat-mesh"),
    ("discrete-geometry", "incflat-artifact"),
    ("discrete-geometry", "incflat-stage"),
    ("discrete-geometry", "mesh-io"),
    ("cone-flatten", "incflat-mesh"),
    ("cone-flatten", "incflat-artifact"),
    ("cone-flatten", "incflat-stage"),
    ("cone-flatten", "mesh-io"),
    ("cone-flatten", "discrete-geometry"),
    ("cone-round", "incflat-mesh"),
    ("cone-round", "incflat-artifact"),
    ("cone-round", "incflat-stage"),
    ("cone-round", "mesh-io"),
    ("cone-round", "discrete-geometry"),
    ("cone-round", "cone-flatten"),
    ("cross-field", "incflat-mesh"),
    ("cross-field", "discrete-geometry"),
    ("cross-field", "incflat-artifact"),
    ("cross-field", "incflat-stage"),
    ("cross-field", "mesh-io"),
    ("arap-global", "incflat-mesh"),
    ("arap-global", "discrete-geometry"),
    ("arap-global", "incflat-artifact"),
    ("arap-global", "incflat-stage"),
    ("arap-global", "mesh-io"),
    ("arap-global", "cross-field"),
    ("incflat-report", "incflat-mesh"),
    ("incflat-report", "incflat-artifact"),
    ("incflat-report", "incflat-stage"),
    ("incflat-report", "mesh-io"),
    ("incflat-inspect", "incflat-artifact"),
    ("incflat-inspect", "incflat-stage"),
];

#[test]
fn workspace_dependency_edges_follow_the_layering() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["metadata", "--no-deps", "--format-version", "1", "--offline"])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let packages = meta["packages"].as_array().unwrap();
    let names: BTreeSet<&str> = packages.iter().map(|p| p["name"].as_str().unwrap()).collect();
    let allowed: BTreeSet<(&str, &str)> = ALLOWED.iter().copied().collect();
    for p in packages {
        let from = p["name"].as_str().unwrap();
        for d in p["dependencies"].as_array().unwrap() {
            let to = d["name"].as_str().unwrap();
            if names.contains(to) && d["kind"].is_null() {
                assert!(
                    allowed.contains(&(from, to)),
                    "dependency {from} -> {to} is not in the layering allow-list"
                );
            }
        }
    }
    // The vocabulary and artifact crates depend on no workspace crate.
    for base in ["incflat-mesh", "incflat-artifact"] {
        let p = packages.iter().find(|p| p["name"] == base).unwrap();
        for d in p["dependencies"].as_array().unwrap() {
            assert!(
                !names.contains(d["name"].as_str().unwrap()),
                "{base} must not depend on workspace crates"
            );
        }
    }
}

/// Results must not depend on the thread count: nothing in the workspace
/// spawns threads and no thread pool is linked (faer without its `rayon`
/// feature runs every factorization and solve on the calling thread). A
/// dependency that brings a thread pool in fails here; it would need a
/// determinism check across thread counts first.
#[test]
fn no_thread_pool_is_linked_and_no_stage_spawns_threads() {
    let lock = std::fs::read_to_string(root().join("Cargo.lock")).unwrap();
    for pool in ["rayon", "rayon-core", "crossbeam-deque", "threadpool"] {
        assert!(
            !lock.contains(&format!("name = \"{pool}\"")),
            "Cargo.lock links `{pool}`"
        );
    }
    for dir in ["crates", "tools"] {
        for e in std::fs::read_dir(root().join(dir)).unwrap() {
            let src = e.unwrap().path().join("src");
            let mut stack = vec![src];
            while let Some(d) = stack.pop() {
                let Ok(rd) = std::fs::read_dir(&d) else { continue };
                for f in rd {
                    let p = f.unwrap().path();
                    if p.is_dir() {
                        stack.push(p);
                    } else if p.extension().is_some_and(|x| x == "rs") {
                        let text = std::fs::read_to_string(&p).unwrap();
                        assert!(
                            !text.contains("thread::spawn") && !text.contains("thread::scope"),
                            "{} spawns threads",
                            p.display()
                        );
                    }
                }
            }
        }
    }
}
