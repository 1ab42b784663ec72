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

/// Every workspace package and its layer. A normal dependency must point to a
/// strictly lower layer; algorithm stages (layer [`STAGE`]) never depend on
/// each other, and their dev-dependencies may use only *upstream* stages (to
/// build realistic test inputs). A package missing here fails the test: a new
/// crate has to be placed on purpose.
const LAYERS: &[(&str, u32)] = &[
    // Vocabulary and the on-disk contract: no workspace dependency at all.
    ("incflat-mesh", 0),
    ("incflat-artifact", 0),
    // What every binary shares.
    ("incflat-stage", 1),
    // Foundation libraries.
    ("mesh-io", 2),
    ("discrete-geometry", 3),
    ("incflat-solver", 4),
    ("incflat-arap", 4),
    // Algorithm stages (see PIPELINE for their order).
    ("cone-flatten", STAGE),
    ("cone-round", STAGE),
    ("cross-field", STAGE),
    ("arap-global", STAGE),
    ("integer-grid", STAGE),
    ("quad-extract", STAGE),
    // Tools: read artifacts, never call a stage's library.
    ("incflat-inspect", 6),
    ("incflat-report", 6),
    // The one-call facade over every stage (same layer as the tools: neither
    // uses the other), and its Python bindings.
    ("incflat", 6),
    ("incflat-py", 7),
    // Dev-dependency only (checked below).
    ("incflat-testkit", 1),
    // The end-to-end tests may use everything.
    ("incflat-e2e", 8),
];

/// The layer of the algorithm stages.
const STAGE: u32 = 5;

/// The stages in pipeline order (a stage's dev-dependencies may name earlier ones).
const PIPELINE: &[&str] = &[
    "cone-flatten",
    "cone-round",
    "cross-field",
    "arap-global",
    "integer-grid",
    "quad-extract",
];

fn metadata() -> serde_json::Value {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["metadata", "--no-deps", "--format-version", "1", "--offline"])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn layer(name: &str) -> u32 {
    LAYERS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, l)| *l)
        .unwrap_or_else(|| panic!("workspace package `{name}` has no layer in tidy.rs: place it on purpose"))
}

/// The dependency edges between workspace packages as (from, to, kind), kind
/// `None` for normal dependencies, `Some("dev")` or `Some("build")`.
fn edges() -> Vec<(String, String, Option<String>)> {
    let meta = metadata();
    let packages = meta["packages"].as_array().unwrap();
    let names: BTreeSet<&str> = packages.iter().map(|p| p["name"].as_str().unwrap()).collect();
    let mut out = Vec::new();
    for p in packages {
        let from = p["name"].as_str().unwrap();
        layer(from);
        for d in p["dependencies"].as_array().unwrap() {
            let to = d["name"].as_str().unwrap();
            if names.contains(to) {
                out.push((from.to_string(), to.to_string(), d["kind"].as_str().map(String::from)));
            }
        }
    }
    out
}

#[test]
fn workspace_dependency_edges_follow_the_layering() {
    let edges = edges();
    for (from, to, kind) in &edges {
        let (lf, lt) = (layer(from), layer(to));
        match kind.as_deref() {
            None | Some("build") => {
                assert!(
                    lt < lf,
                    "dependency {from} -> {to} runs sideways or upward (layers {lf} -> {lt}); see ARCHITECTURE.md"
                );
                assert!(
                    to != "incflat-testkit",
                    "{from} depends on incflat-testkit outside dev-dependencies"
                );
                if lf == STAGE {
                    assert!(
                        lt != STAGE,
                        "stage {from} depends on stage {to}: stages meet through artifacts"
                    );
                }
            }
            _ => {
                // Tests of a stage may build their inputs with an upstream stage.
                if lf == STAGE && lt == STAGE {
                    let pos = |n: &str| PIPELINE.iter().position(|p| *p == n).unwrap();
                    assert!(pos(to) < pos(from), "the tests of {from} use the downstream stage {to}");
                }
                if lf < STAGE {
                    assert!(lt < STAGE, "the tests of foundation crate {from} use stage {to}");
                }
            }
        }
    }
    // The vocabulary and artifact crates depend on no workspace crate.
    for (from, to, _) in &edges {
        assert!(
            layer(from) > 0,
            "{from} must not depend on workspace crates (it depends on {to})"
        );
    }
    // The check can fail: a stage-to-stage edge is refused.
    assert!(layer("cone-round") == STAGE && layer("cone-flatten") == STAGE);
}

/// Every source file of a crate or tool stays under 1,000 lines, and every
/// binary's `main.rs` is argument parsing plus one call (at most 150 lines).
#[test]
fn source_files_stay_small_and_binaries_thin() {
    for dir in ["crates", "tools"] {
        for path in rust_sources(&root().join(dir)) {
            let lines = std::fs::read_to_string(&path).unwrap().lines().count();
            let rel = path.strip_prefix(root()).unwrap().display().to_string();
            if rel.contains("/src/") {
                assert!(lines <= 1000, "{rel} has {lines} lines (at most 1,000)");
            }
            if path.file_name().is_some_and(|n| n == "main.rs") {
                assert!(lines <= 150, "{rel} has {lines} lines (a main.rs is at most 150)");
            }
        }
    }
}

/// Only the I/O crates and the binaries' glue touch the file system: the
/// algorithm modules of a stage are pure (`stage.rs` and `main.rs` read and
/// write, through incflat-stage).
#[test]
fn algorithm_modules_do_not_touch_files() {
    let allowed_crates = ["incflat-artifact", "incflat-stage", "mesh-io", "incflat-testkit"];
    for e in std::fs::read_dir(root().join("crates")).unwrap() {
        let krate = e.unwrap().path();
        let name = krate.file_name().unwrap().to_string_lossy().into_owned();
        if allowed_crates.contains(&name.as_str()) {
            continue;
        }
        for path in rust_sources(&krate.join("src")) {
            let file = path.file_name().unwrap().to_string_lossy().into_owned();
            if file == "main.rs" || file == "stage.rs" {
                continue;
            }
            let text = std::fs::read_to_string(&path).unwrap();
            for needle in ["std::fs", "File::", "fs::read", "fs::write"] {
                assert!(
                    !text.contains(needle),
                    "{} uses `{needle}`: only main.rs and stage.rs may touch files",
                    path.display()
                );
            }
        }
    }
}

/// Every `.rs` file below `dir` (not `target/`).
fn rust_sources(dir: &std::path::Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else { continue };
        for f in rd {
            let p = f.unwrap().path();
            if p.is_dir() {
                if p.file_name().is_some_and(|n| n != "target") {
                    stack.push(p);
                }
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// Results must not depend on the thread count. Threads come only from
/// `incflat_stage::par` (coarse independent jobs, such as the report's
/// pictures, each computed by the same code whichever thread runs it;
/// `tools/tests/test_common.py`'s `ThreadCountDoesNotChangeOutputs` compares
/// a run on 1 and 2 threads byte for byte), and no thread pool is linked
/// (faer without its `rayon` feature runs every factorization and solve on
/// the calling thread; with it, kitten's flattening was slower, not faster).
/// A dependency that brings a thread pool in fails here; it would need a
/// determinism check across thread counts first.
#[test]
fn no_thread_pool_is_linked_and_no_stage_spawns_threads() {
    const PAR: &str = "crates/incflat-stage/src/par.rs";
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
                    } else if p.extension().is_some_and(|x| x == "rs") && !p.ends_with(PAR) {
                        let text = std::fs::read_to_string(&p).unwrap();
                        assert!(
                            !text.contains("thread::spawn") && !text.contains("thread::scope"),
                            "{} spawns threads: use incflat_stage::par (results independent of the thread count)",
                            p.display()
                        );
                    }
                }
            }
        }
    }
}
