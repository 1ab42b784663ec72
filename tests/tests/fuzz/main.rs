//! A deterministic mutation fuzzer for every reader of untrusted bytes, on stable
//! Rust and without dependencies (cargo-fuzz needs a nightly toolchain).
//!
//! Targets (`INCFLAT_FUZZ_ONLY` names):
//! - `obj`, `off`, `ply`, `gltf`: the `mesh-io` readers; every successful read
//!   then goes through `mesh_io::import` (clean + MESH payload) with and without
//!   welding, the payload through `mesh_io::from_artifact` and a codec round trip;
//! - `cones-json`, `cones-th-hat`, `cones-sings`, `cones-rawfield`:
//!   `cone_round::import::import_cones` on five small meshes (the cube, the
//!   tetrahedron, the disk, the tetrahedron with an unreferenced vertex, a welded
//!   square);
//! - `artifact`: `incflat_artifact::read_envelope` and `decode::<P>` for every
//!   payload kind, then `from_artifact` on a decoded MESH payload;
//! - `soup`: the repair of `mesh_io::clean` on random triangle soups over a
//!   few vertices (non-manifold edges and vertices, Moebius gluings): it must
//!   succeed, keep positions, and `strict` must reject exactly what it repairs.
//!
//! Property: every call returns Ok or Err: no panic, no abort (allocation
//! failure under a 2 GiB address-space limit, stack overflow), no input taking
//! more than 2 s, and what `import` accepts loads back (`from_artifact`).
//!
//! How: input `i` of a target is a pure function of (target, `INCFLAT_FUZZ_SEED`,
//! `i`). The first inputs are the seeds as they are (the committed fixtures,
//! `fixtures/fuzz/seeds/<target>/` and `fixtures/fuzz/crashes/<target>/`), later
//! ones a seed with 1 to 8 stacked mutations from a splitmix64 generator: bit
//! flips, interesting bytes, insert / delete / duplicate / splice ranges,
//! truncation, interesting integers and small deltas; for text formats line
//! duplication / deletion / swaps and number tokens replaced by huge, negative,
//! NaN, inf or empty values; for JSON (glTF, cones) edits of the parsed tree; for
//! glTF the decoded base64 buffers and the GLB chunks, re-framed; for artifacts
//! the payload, provenance, header fields and bincode length fields, re-framed
//! with a valid checksum (otherwise no mutation gets past the checksum).
//!
//! Inputs run in worker processes (this test binary run again with
//! `INCFLAT_FUZZ_WORKER` set, under `ulimit -v`), so an abort or a hang is
//! reported like a panic, and the run goes on after it. A finding's signature is
//! its kind and the innermost workspace source line of its backtrace (aborts:
//! of the backtrace the allocation-failure handler prints; fuzz workers run
//! without one for speed, so most aborts already explained by a `.pending` file
//! are attributed to it without a rerun, a few are rerun to check). A failing input is
//! written to `target/tmp/incflat-fuzz/<target>/` (with a `.min` file minimized
//! by delta debugging, and a `.txt` description); reproduce one in-process with
//! `INCFLAT_FUZZ_REPLAY=<file> INCFLAT_FUZZ_ONLY=<target>`.
//!
//! Regressions: every file in `fixtures/fuzz/crashes/<target>/` must pass on every
//! run. Files ending in `.pending` are known open bugs: they are run only to learn
//! their failure signature, and fuzz findings with that signature are listed as
//! known instead of failing the test (a `.pending` file that passes is noted, so
//! it can be renamed once its bug is fixed).
//!
//! Budget: by default a fixed number of inputs per target (a few seconds in
//! release). Environment:
//! - `INCFLAT_FUZZ_SECONDS=T`: about T seconds of wall time in total, split over
//!   the targets (time-bounded, no iteration limit);
//! - `INCFLAT_FUZZ_ITERS=N`: N inputs per target;
//! - `INCFLAT_FUZZ_SEED=S` (default 0), `INCFLAT_FUZZ_ONLY=obj,ply`,
//!   `INCFLAT_FUZZ_JOBS=J` (parallel workers), `INCFLAT_FUZZ_MEM_MB=M` (worker
//!   address-space limit, 0 = none), `INCFLAT_FUZZ_HANG_SECS=H` (default 20),
//!   `INCFLAT_FUZZ_OUT=dir`.

#![allow(clippy::unwrap_used, clippy::print_stdout, clippy::print_stderr)] // a test: panics are failures

pub(crate) use std::backtrace::Backtrace;
pub(crate) use std::cell::RefCell;
pub(crate) use std::collections::{BTreeMap, BTreeSet};
pub(crate) use std::fmt::Write as _;
pub(crate) use std::hint::black_box;
pub(crate) use std::io::{BufRead, BufReader, Read, Write};
pub(crate) use std::panic::{self, AssertUnwindSafe};
pub(crate) use std::path::{Path, PathBuf};
pub(crate) use std::process::{Child, Command, ExitStatus, Stdio};
pub(crate) use std::sync::mpsc::{self, RecvTimeoutError};
pub(crate) use std::sync::Mutex;
pub(crate) use std::time::{Duration, Instant};

pub(crate) use cone_round::import::{import_cones, ConeSource};
pub(crate) use incflat_artifact::candidates::Candidates;
pub(crate) use incflat_artifact::cones::Cones;
pub(crate) use incflat_artifact::field::Field;
pub(crate) use incflat_artifact::geometry::Geometry;
pub(crate) use incflat_artifact::mesh::Mesh;
pub(crate) use incflat_artifact::param::Param;
pub(crate) use incflat_artifact::{Payload, Summary};
pub(crate) use incflat_mesh::{ManifoldMesh, VertexData};
pub(crate) use mesh_io::input::ReadFile;
pub(crate) use mesh_io::{CleanOptions, InputFormat};
pub(crate) use serde_json::Value;

/// An input taking longer than this is a finding.
pub(crate) const SLOW: Duration = Duration::from_secs(2);
/// A worker that reports no progress for this long is killed (a hang), unless
/// `INCFLAT_FUZZ_HANG_SECS` says otherwise.
pub(crate) const HANG_SECS: f64 = 20.0;
/// Inputs per target of the default (quick) run.
pub(crate) const DEFAULT_ITERS: u64 = 3000;
/// Wall-time cap per target of the default run (slow machines run fewer inputs).
pub(crate) const DEFAULT_CAP_SECS: f64 = 4.0;
/// Generated inputs are truncated to this size.
pub(crate) const MAX_INPUT: usize = 1 << 20;
/// The worker's address-space limit (MiB) unless `INCFLAT_FUZZ_MEM_MB` says otherwise.
pub(crate) const DEFAULT_MEM_MB: u64 = 2048;
/// Name of the test that is the worker's entry point.
pub(crate) const WORKER_TEST: &str = "worker_process_entry";
/// Prefix of the worker's protocol lines on stdout.
pub(crate) const PREFIX: &str = "@@FZ ";

mod artifact;
mod catch;
mod cones;
mod gltf;
mod json;
mod mesh;
mod minimize;
mod mutate;
mod parent;
mod seeds;
mod target;
mod text;
mod worker;

pub(crate) use artifact::*;
pub(crate) use catch::*;
pub(crate) use cones::*;
pub(crate) use gltf::*;
pub(crate) use json::*;
pub(crate) use mesh::*;
pub(crate) use minimize::*;
pub(crate) use mutate::*;
pub(crate) use parent::*;
pub(crate) use seeds::*;
pub(crate) use target::*;
pub(crate) use text::*;
pub(crate) use worker::*;

/// The worker process's entry point (does nothing in a normal test run).
#[test]
fn worker_process_entry() {
    if let Ok(mode) = std::env::var("INCFLAT_FUZZ_WORKER") {
        worker_main(&mode);
    }
}

#[test]
fn fuzz_readers() {
    if std::env::var_os("INCFLAT_FUZZ_WORKER").is_some() {
        return;
    }
    if let Some(file) = std::env::var_os("INCFLAT_FUZZ_REPLAY") {
        // Reproduce one input in-process (panics surface with their backtrace).
        let cones = cone_meshes();
        let file = PathBuf::from(file);
        let file = if file.exists() { file } else { root().join(file) };
        let bytes = std::fs::read(&file).unwrap();
        for t in selected_targets() {
            let out = exec(t, &bytes, &cones);
            println!("{}: {:?}", t.name(), out);
            assert!(!matches!(out, Outcome::Violation(_)), "{out:?}");
        }
        return;
    }
    let targets = selected_targets();
    let seed = env_u64("INCFLAT_FUZZ_SEED").unwrap_or(0);
    let jobs = env_u64("INCFLAT_FUZZ_JOBS")
        .map(|j| j.max(1) as usize)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get()).min(4))
        .min(targets.len());
    let (plan, desc) = match (env_u64("INCFLAT_FUZZ_SECONDS"), env_u64("INCFLAT_FUZZ_ITERS")) {
        (Some(total), iters) => {
            let per = total as f64 * jobs as f64 / targets.len() as f64;
            (
                Plan {
                    iters: iters.unwrap_or(u64::MAX),
                    secs: per,
                    seed,
                },
                format!("about {total} s: {per:.1} s per target, {jobs} in parallel, seed {seed}"),
            )
        }
        (None, Some(n)) => (
            Plan {
                iters: n,
                secs: f64::INFINITY,
                seed,
            },
            format!("{n} inputs per target, {jobs} in parallel, seed {seed}"),
        ),
        (None, None) => (
            Plan {
                iters: DEFAULT_ITERS,
                secs: DEFAULT_CAP_SECS,
                seed,
            },
            format!(
                "quick run: {DEFAULT_ITERS} inputs per target (capped at {DEFAULT_CAP_SECS} s), {jobs} in parallel, seed {seed}"
            ),
        ),
    };
    let queue = Mutex::new(targets.clone());
    let results = Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| loop {
                let Some(t) = queue.lock().unwrap().pop() else { break };
                let r = fuzz_target(t, &plan);
                results.lock().unwrap().push((t, r));
            });
        }
    });
    let mut reports = results.into_inner().unwrap();
    reports.sort_by_key(|(t, _)| *t);
    let text = format_report(&reports, &desc);
    let _ = std::fs::create_dir_all(out_dir());
    let _ = std::fs::write(out_dir().join("report.txt"), &text);
    println!("{text}");
    let new: Vec<String> = reports
        .iter()
        .flat_map(|(t, r)| {
            r.finds
                .values()
                .filter(|f| !f.known)
                .map(move |f| format!("{}: {} ({})", t.name(), f.signature, f.kind))
        })
        .collect();
    assert!(
        new.is_empty(),
        "the fuzzer found {} problem(s):\n  {}\n\n{text}\nfailing inputs are in {}",
        new.len(),
        new.join("\n  "),
        out_dir().display()
    );
}

/// The hand-made seeds are accepted (so mutations start from valid inputs), and
/// every target has seeds.
#[test]
fn hand_made_seeds_are_accepted() {
    let meshes = cone_meshes();
    for t in TARGETS {
        assert!(!seed_files(t).is_empty(), "no seeds for {}", t.name());
        for p in files_in(&root().join("fixtures/fuzz/seeds").join(t.name()), "") {
            let bytes = std::fs::read(&p).unwrap();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            match t.cone_source() {
                Some(source) => {
                    let m = meshes
                        .iter()
                        .find(|m| name.starts_with(m.name))
                        .unwrap_or_else(|| panic!("{name}: name must start with a cone mesh name"));
                    let r = import_cones(&bytes, source, &m.mesh, &m.positions, &m.vertex_of_input);
                    assert!(r.is_ok(), "{}: {:?}", rel(&p), r.err().map(|e| e.to_string()));
                }
                None => {
                    let out = exec(t, &bytes, &meshes);
                    assert!(matches!(out, Outcome::Accepted), "{}: {out:?}", rel(&p));
                }
            }
        }
    }
}

#[test]
fn generation_is_deterministic_and_mutates() {
    for t in TARGETS {
        let c = Corpus::load(t);
        let n = c.seeds.len() as u64;
        assert_eq!(generate(&c, 0, 0).0, c.seeds[0]);
        let mut changed = 0;
        for i in n..n + 200 {
            let (a, si) = generate(&c, 7, i);
            assert_eq!(a, generate(&c, 7, i).0, "{}: input {i} differs between calls", t.name());
            changed += usize::from(a != c.seeds[si]);
        }
        assert!(
            changed > 150,
            "{}: only {changed} of 200 inputs differ from their seed",
            t.name()
        );
    }
}

#[test]
fn artifact_reframing_keeps_the_checksum_valid() {
    for p in files_in(&root().join("fixtures/artifacts/v1"), "art") {
        let bytes = std::fs::read(&p).unwrap();
        let parts = parse_art(&bytes).unwrap();
        assert_eq!(build_art(&parts), bytes, "{}", rel(&p));
    }
    let glb = std::fs::read(root().join("fixtures/fuzz/seeds/gltf/tetra.glb")).unwrap();
    let (json, bin) = parse_glb(&glb).unwrap();
    assert_eq!(build_glb(&json, bin.as_deref()), glb);
    let data = b"any bytes \x00\xff\x10";
    assert_eq!(b64_decode(&b64_encode(data)).unwrap(), data);
}

#[test]
fn minimizer_keeps_the_failure() {
    let input = b"line one\nline two has BUG inside\nline three\n".repeat(3);
    let mut fails = |c: &[u8]| find(c, b"BUG").is_some();
    let m = minimize(&input, &mut fails, 10_000, Duration::from_secs(5));
    assert_eq!(m, b"BUG");
}
