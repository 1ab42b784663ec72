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
//!   payload kind, then `from_artifact` on a decoded MESH payload.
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

use std::backtrace::Backtrace;
use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::hint::black_box;
use std::io::{BufRead, BufReader, Read, Write};
use std::panic::{self, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use cone_round::import::{import_cones, ConeSource};
use incflat_artifact::candidates::Candidates;
use incflat_artifact::cones::Cones;
use incflat_artifact::field::Field;
use incflat_artifact::geometry::Geometry;
use incflat_artifact::mesh::Mesh;
use incflat_artifact::param::Param;
use incflat_artifact::{Payload, Summary};
use incflat_mesh::{ManifoldMesh, VertexData};
use mesh_io::input::ReadFile;
use mesh_io::{CleanOptions, InputFormat};
use serde_json::Value;

/// An input taking longer than this is a finding.
const SLOW: Duration = Duration::from_secs(2);
/// A worker that reports no progress for this long is killed (a hang), unless
/// `INCFLAT_FUZZ_HANG_SECS` says otherwise.
const HANG_SECS: f64 = 20.0;
/// Inputs per target of the default (quick) run.
const DEFAULT_ITERS: u64 = 3000;
/// Wall-time cap per target of the default run (slow machines run fewer inputs).
const DEFAULT_CAP_SECS: f64 = 4.0;
/// Generated inputs are truncated to this size.
const MAX_INPUT: usize = 1 << 20;
/// The worker's address-space limit (MiB) unless `INCFLAT_FUZZ_MEM_MB` says otherwise.
const DEFAULT_MEM_MB: u64 = 2048;
/// Name of the test that is the worker's entry point.
const WORKER_TEST: &str = "worker_process_entry";
/// Prefix of the worker's protocol lines on stdout.
const PREFIX: &str = "@@FZ ";

// ---------------------------------------------------------------------------
// Targets and what one input does

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Target {
    Obj,
    Off,
    Ply,
    Gltf,
    ConesJson,
    ConesThHat,
    ConesSings,
    ConesRawfield,
    Artifact,
}

const TARGETS: [Target; 9] = [
    Target::Obj,
    Target::Off,
    Target::Ply,
    Target::Gltf,
    Target::ConesJson,
    Target::ConesThHat,
    Target::ConesSings,
    Target::ConesRawfield,
    Target::Artifact,
];

impl Target {
    fn name(self) -> &'static str {
        match self {
            Target::Obj => "obj",
            Target::Off => "off",
            Target::Ply => "ply",
            Target::Gltf => "gltf",
            Target::ConesJson => "cones-json",
            Target::ConesThHat => "cones-th-hat",
            Target::ConesSings => "cones-sings",
            Target::ConesRawfield => "cones-rawfield",
            Target::Artifact => "artifact",
        }
    }

    fn from_name(s: &str) -> Option<Target> {
        TARGETS.iter().copied().find(|t| t.name() == s.trim())
    }

    fn cone_source(self) -> Option<ConeSource> {
        Some(match self {
            Target::ConesJson => ConeSource::Json,
            Target::ConesThHat => ConeSource::ThHat,
            Target::ConesSings => ConeSource::Sings,
            Target::ConesRawfield => ConeSource::Rawfield,
            _ => return None,
        })
    }

    /// Committed fixtures used as seeds: (folder, extension or "" for all files).
    fn fixture_seeds(self) -> &'static [(&'static str, &'static str)] {
        match self {
            Target::Obj => &[("fixtures/meshes", "obj"), ("fixtures/meshes/dirty", "")],
            Target::Off => &[("fixtures/meshes", "off")],
            Target::Ply => &[("fixtures/meshes", "ply")],
            Target::ConesJson => &[("fixtures/cones", "json")],
            Target::Artifact => &[("fixtures/artifacts/v1", "art"), ("fixtures/artifacts/v2", "art")],
            _ => &[],
        }
    }

    fn is_text(self) -> bool {
        self != Target::Artifact
    }

    /// Tokens worth inserting (keywords, headers, typical lines).
    fn dictionary(self) -> &'static [&'static str] {
        match self {
            Target::Obj => &[
                "v ",
                "f ",
                "vt ",
                "vn ",
                "\\\n",
                "\\",
                "#",
                "/",
                "//",
                " -1",
                " 0",
                "\r\n",
                "f 1 2 3\n",
                "v 0 0 0\n",
                "f -1 -2 -3\n",
                "f 1/1/1 2/2/2 3/3/3 4/4/4\n",
                "v 1e400 nan -inf\n",
                "o x\n",
            ],
            Target::Off => &[
                "OFF",
                "COFF",
                "NOFF",
                "STCNOFF",
                "4OFF",
                "nOFF",
                "CNOFF ",
                "BINARY",
                "#",
                "\n",
                "3 0 1 2\n",
                "0 0 0\n",
                "4 0 1 2 3\n",
                "OFF\n3 1 0\n",
            ],
            Target::Ply => &[
                "ply\n",
                "format ascii 1.0\n",
                "format binary_little_endian 1.0\n",
                "format binary_big_endian 1.0\n",
                "format ascii 2.0\n",
                "element vertex 3\n",
                "element face 1\n",
                "element vertex 4294967296\n",
                "property float x\n",
                "property list uchar int vertex_indices\n",
                "property list uint int vertex_index\n",
                "property list float int vertex_indices\n",
                "property list int list\n",
                "element tristrips 1\n",
                "end_header\n",
                "comment ",
                "char ",
                "uchar ",
                "short ",
                "ushort ",
                "int ",
                "uint ",
                "float ",
                "double ",
                "int8 ",
                "uint16 ",
                "float64 ",
                "list ",
            ],
            Target::Gltf => &[
                "\"bufferView\":0,",
                "\"byteOffset\":4,",
                "\"byteStride\":4,",
                "\"count\":",
                "\"mode\":5,",
                "\"indices\":0,",
                "\"sparse\":{}",
                "5120",
                "5121",
                "5122",
                "5123",
                "5125",
                "5126",
                "\"VEC3\"",
                "\"SCALAR\"",
                "\"MAT4\"",
                "\"POSITION\"",
                "data:application/octet-stream;base64,",
                "glTF",
                "JSON",
                "BIN\0",
                "\"children\":[0],",
                "\"matrix\":[0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0],",
                "null",
                "\"scene\":1,",
            ],
            Target::ConesJson => &[
                "\"format\"",
                "\"incflat-cones\"",
                "\"version\"",
                "\"cones\"",
                "\"mesh\"",
                "\"n_vertices\"",
                "[0, 1]",
                "[-1, 4]",
                "[4294967296, 1]",
                "\"index_base\"",
                "\"input\"",
                "\"convention\"",
                "null",
                "{}",
                "[]",
                ",",
            ],
            Target::ConesThHat => &[
                "6.283185307179586\n",
                "3.141592653589793\n",
                "4.71238898038469\n",
                "7.853981633974483\n",
                "1.5707963267948966\n",
                "12.566370614359172\n",
                "0\n",
                "-1\n",
                "nan\n",
                "inf\n",
                "\n",
                "  \n",
                "1 2\n",
            ],
            Target::ConesSings => &[
                "4 8\n",
                "1 0\n",
                "0 1\n",
                "0 -1\n",
                "-1 1\n",
                "4294967296 1\n",
                "9223372036854775807 1\n",
                "0 9223372036854775807\n",
                "0 -9223372036854775808\n",
                "64 1\n",
                "0 4\n",
                "\n",
            ],
            Target::ConesRawfield => &[
                "4 192\n", "1 4\n", "64 1\n", "0 0 0 ", "1 0 0 ", "nan ", "1e308 ", "\n", "2 4\n", "1e-300 ",
            ],
            Target::Artifact => &[
                "IFLA",
                "MESH",
                "GEOM",
                "CAND",
                "CONE",
                "XFLD",
                "PARM",
                "\u{1}\0",
                "\0\0\0\0\0\0\0\0",
            ],
        }
    }
}

/// A mesh that external cones are imported for.
struct ConeMesh {
    name: &'static str,
    mesh: ManifoldMesh,
    positions: VertexData<[f64; 3]>,
    vertex_of_input: Vec<u32>,
}

fn cone_meshes() -> Vec<ConeMesh> {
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

/// What an input did (panics are caught around [`exec`]).
#[derive(Debug)]
enum Outcome {
    /// Some reader or importer accepted it.
    Accepted,
    /// Every call returned an error.
    Rejected,
    /// A call returned something that breaks a documented guarantee.
    Violation(String),
}

fn exec(t: Target, input: &[u8], cones: &[ConeMesh]) -> Outcome {
    match t {
        Target::Obj => mesh_target(InputFormat::Obj, input),
        Target::Off => mesh_target(InputFormat::Off, input),
        Target::Ply => mesh_target(InputFormat::Ply, input),
        Target::Gltf => mesh_target(InputFormat::Gltf, input),
        Target::Artifact => artifact_target(input),
        _ => cones_target(t.cone_source().unwrap(), input, cones),
    }
}

fn mesh_target(format: InputFormat, input: &[u8]) -> Outcome {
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

fn cones_target(source: ConeSource, input: &[u8], meshes: &[ConeMesh]) -> Outcome {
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

fn artifact_target(input: &[u8]) -> Outcome {
    match incflat_artifact::read_envelope(input) {
        Ok(env) => black_box(env.kind.as_str()),
        Err(e) => black_box(e.to_string()),
    };
    let mut accepted = false;
    match incflat_artifact::decode::<Mesh>(input) {
        Ok(a) => {
            accepted = true;
            black_box(a.payload.summary());
            if let Err(e) = mesh_io::from_artifact(&a.payload) {
                black_box(e.to_string());
            }
        }
        Err(e) => {
            black_box(e.to_string());
        }
    }
    accepted |= decode_kind::<Geometry>(input);
    accepted |= decode_kind::<Candidates>(input);
    accepted |= decode_kind::<Cones>(input);
    accepted |= decode_kind::<Field>(input);
    accepted |= decode_kind::<Param>(input);
    if accepted {
        Outcome::Accepted
    } else {
        Outcome::Rejected
    }
}

fn decode_kind<P: Payload + Summary>(input: &[u8]) -> bool {
    match incflat_artifact::decode::<P>(input) {
        Ok(a) => {
            black_box(a.payload.summary());
            true
        }
        Err(e) => {
            black_box(e.to_string());
            false
        }
    }
}

// ---------------------------------------------------------------------------
// Seeds

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn rel(p: &Path) -> String {
    p.strip_prefix(root()).unwrap_or(p).display().to_string()
}

/// Files of a folder (sorted; hidden files and Markdown skipped), filtered by extension.
fn files_in(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy();
            !name.starts_with('.') && !name.ends_with(".md")
        })
        .filter(|p| ext.is_empty() || p.extension().is_some_and(|e| e == ext))
        .collect();
    v.sort();
    v
}

fn is_pending(p: &Path) -> bool {
    p.extension().is_some_and(|e| e == "pending")
}

fn crash_files(t: Target) -> Vec<PathBuf> {
    files_in(&root().join("fixtures/fuzz/crashes").join(t.name()), "")
}

fn seed_files(t: Target) -> Vec<PathBuf> {
    let mut v = Vec::new();
    for (dir, ext) in t.fixture_seeds() {
        v.extend(files_in(&root().join(dir), ext));
    }
    v.extend(files_in(&root().join("fixtures/fuzz/seeds").join(t.name()), ""));
    v.extend(crash_files(t).into_iter().filter(|p| !is_pending(p)));
    v
}

struct Corpus {
    target: Target,
    names: Vec<String>,
    seeds: Vec<Vec<u8>>,
}

impl Corpus {
    fn load(target: Target) -> Corpus {
        let files = seed_files(target);
        assert!(!files.is_empty(), "no seeds for target {}", target.name());
        let seeds = files
            .iter()
            .map(|p| {
                let mut b = std::fs::read(p).unwrap();
                b.truncate(MAX_INPUT);
                b
            })
            .collect();
        Corpus {
            target,
            names: files.iter().map(|p| rel(p)).collect(),
            seeds,
        }
    }
}

// ---------------------------------------------------------------------------
// PRNG and input generation

/// splitmix64: small, fast, and good enough to drive mutations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `0..n` (0 when `n` is 0).
    fn below(&mut self, n: usize) -> usize {
        if n <= 1 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
    fn chance(&mut self, percent: u64) -> bool {
        self.next() % 100 < percent
    }
    fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
}

fn fnv(s: &[u8]) -> u64 {
    s.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    })
}

fn mix(a: u64, b: u64) -> u64 {
    let mut r = Rng(a ^ b.rotate_left(29) ^ 0x243F_6A88_85A3_08D3);
    r.next() ^ r.next()
}

/// Input `iter` of a corpus: the seeds unchanged first, then mutated seeds.
/// Returns the input and the index of the seed it was made from.
fn generate(c: &Corpus, base: u64, iter: u64) -> (Vec<u8>, usize) {
    let n = c.seeds.len() as u64;
    if iter < n {
        return (c.seeds[iter as usize].clone(), iter as usize);
    }
    let mut rng = Rng(mix(mix(base, fnv(c.target.name().as_bytes())), iter));
    let si = rng.below(c.seeds.len());
    let mut d = c.seeds[si].clone();
    let spread = 1 << rng.below(4);
    let rounds = 1 + rng.below(spread); // 1..=8, mostly few
    for _ in 0..rounds {
        mutate(c, &mut rng, &mut d);
        d.truncate(MAX_INPUT);
    }
    (d, si)
}

fn mutate(c: &Corpus, rng: &mut Rng, d: &mut Vec<u8>) {
    let t = c.target;
    match t {
        Target::Artifact => mutate_artifact(c, rng, d),
        Target::Gltf if d.starts_with(b"glTF") => mutate_glb(c, rng, d),
        Target::Gltf | Target::ConesJson => {
            let done = match rng.below(10) {
                0..=3 => mutate_json(rng, d),
                4..=6 if t == Target::Gltf => mutate_data_uri(rng, d),
                _ => false,
            };
            if !done {
                text_or_byte_op(t, rng, d, &c.seeds);
            }
        }
        Target::Ply if rng.chance(40) => {
            // Binary bodies: mutate the data after the header only.
            match find(d, b"end_header\n") {
                Some(p) if find(&d[..p], b"format ascii").is_none() => {
                    let mut body = d.split_off(p + 11);
                    byte_op(Target::Artifact, rng, &mut body, &[]);
                    d.extend_from_slice(&body);
                }
                _ => text_or_byte_op(t, rng, d, &c.seeds),
            }
        }
        _ => text_or_byte_op(t, rng, d, &c.seeds),
    }
}

fn text_or_byte_op(t: Target, rng: &mut Rng, d: &mut Vec<u8>, others: &[Vec<u8>]) {
    if t.is_text() && rng.chance(55) {
        text_op(t, rng, d, others);
    } else {
        byte_op(t, rng, d, others);
    }
}

const INTERESTING_BYTES: &[u8] = &[
    0, 0xff, b'\n', b'\r', b'-', b'+', b'.', b'e', b'E', b'0', b'1', b'2', b'3', b'4', b'9', b' ', b'\t', b'#', b'/',
    b'\\', b'"', b'{', b'}', b'[', b']', b',', b':', 0x7f, 0x80, 0xc3, 0x0b, 0x0c,
];

const INTERESTING_INTS: &[u64] = &[
    0,
    1,
    2,
    3,
    4,
    7,
    8,
    16,
    0x7f,
    0x80,
    0xff,
    0x100,
    0x7fff,
    0x8000,
    0xffff,
    0x1_0000,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_ffff,
    0x1_0000_0000,
    0x0800_0000,
    0x7fff_ffff_ffff_ffff,
    0x8000_0000_0000_0000,
    u64::MAX,
    u64::MAX - 1,
];

const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "2",
    "3",
    "4",
    "-4",
    "7",
    "8",
    "64",
    "65",
    "255",
    "256",
    "-129",
    "65535",
    "65536",
    "2147483647",
    "-2147483648",
    "2147483648",
    "4294967295",
    "4294967296",
    "134217727",
    "134217728",
    "100000000",
    "1000000000000",
    "9007199254740993",
    "9223372036854775807",
    "-9223372036854775808",
    "9223372036854775808",
    "18446744073709551615",
    "18446744073709551616",
    "99999999999999999999999999",
    "1e308",
    "1e309",
    "-1e309",
    "1e-320",
    "4.9e-324",
    "nan",
    "NaN",
    "-nan",
    "inf",
    "-inf",
    "infinity",
    "+inf",
    "",
    "-",
    ".",
    "e",
    "1e",
    "0x10",
    "1.5",
    "-0.5",
    "+1",
    "--1",
    "1..2",
    "00000000000000000001",
    "3.141592653589793",
    "6.283185307179586",
    "4.71238898038469",
    "1.5707963267948966",
    "7.853981633974483",
    "6.2831863",
    "1e-7",
];

const WHITESPACE: &[&str] = &[
    " ", "\t", "\r", "\r\n", "\n", "\u{b}", "\u{c}", "  ", "\u{a0}", "\u{2028}", "\u{3000}", "\u{feff}", "",
];

const BAD_UTF8: &[&[u8]] = &[
    &[0xff],
    &[0xc3],
    &[0xe2, 0x82],
    &[0xed, 0xa0, 0x80],
    &[0xef, 0xbb, 0xbf],
];

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

fn insert(d: &mut Vec<u8>, at: usize, bytes: &[u8]) {
    let at = at.min(d.len());
    let tail = d.split_off(at);
    d.extend_from_slice(bytes);
    d.extend_from_slice(&tail);
}

fn replace(d: &mut Vec<u8>, a: usize, b: usize, bytes: &[u8]) {
    let tail = d.split_off(b);
    d.truncate(a);
    d.extend_from_slice(bytes);
    d.extend_from_slice(&tail);
}

/// A random non-empty range of `0..len` (mostly short).
fn range(rng: &mut Rng, len: usize) -> (usize, usize) {
    let a = rng.below(len);
    let max = (len - a).min(if rng.chance(80) { 16 } else { 4096 });
    (a, a + 1 + rng.below(max))
}

fn byte_op(t: Target, rng: &mut Rng, d: &mut Vec<u8>, others: &[Vec<u8>]) {
    let len = d.len();
    if len == 0 {
        let tok = rng.pick(t.dictionary());
        d.extend_from_slice(tok.as_bytes());
        return;
    }
    match rng.below(13) {
        0 => {
            let i = rng.below(len);
            d[i] ^= 1 << rng.below(8);
        }
        1 => {
            let i = rng.below(len);
            d[i] = *rng.pick(INTERESTING_BYTES);
        }
        2 => {
            let i = rng.below(len);
            d[i] = rng.next() as u8;
        }
        3 => {
            let n = 1 + rng.below(4);
            let bytes: Vec<u8> = (0..n)
                .map(|_| {
                    if rng.chance(50) {
                        *rng.pick(INTERESTING_BYTES)
                    } else {
                        rng.next() as u8
                    }
                })
                .collect();
            let at = rng.below(len + 1);
            insert(d, at, &bytes);
        }
        4 => {
            let (a, b) = range(rng, len);
            d.drain(a..b);
        }
        5 => {
            let (a, b) = range(rng, len);
            let copy = d[a..b].to_vec();
            let at = rng.below(len + 1);
            let times = if rng.chance(15) { 1 + rng.below(32) } else { 1 };
            for _ in 0..times {
                insert(d, at, &copy);
            }
        }
        6 => d.truncate(rng.below(len)),
        7 => overwrite_int(rng, d),
        8 => add_int(rng, d),
        9 if !others.is_empty() => {
            let o = rng.pick(others);
            if !o.is_empty() {
                let (a, b) = range(rng, o.len());
                let at = rng.below(len + 1);
                if rng.chance(50) {
                    insert(d, at, &o[a..b]);
                } else {
                    let end = (at + b - a).min(len);
                    replace(d, at, end, &o[a..b]);
                }
            }
        }
        10 => {
            let at = rng.below(len + 1);
            let bad = *rng.pick(BAD_UTF8);
            insert(d, at, bad);
        }
        11 => {
            let at = rng.below(len + 1);
            insert(d, at, rng.pick(t.dictionary()).as_bytes());
        }
        _ => {
            let tok = rng.pick(t.dictionary()).as_bytes();
            let at = rng.below(len);
            let end = (at + tok.len()).min(len);
            replace(d, at, end, tok);
        }
    }
}

fn interesting_int(rng: &mut Rng, len: usize) -> u64 {
    match rng.below(4) {
        0 => (len as u64).wrapping_add(rng.below(17) as u64).wrapping_sub(8),
        1 => rng.next(),
        _ => *rng.pick(INTERESTING_INTS),
    }
}

fn overwrite_int(rng: &mut Rng, d: &mut [u8]) {
    let width = *rng.pick(&[1usize, 2, 4, 8]);
    if d.len() < width {
        return;
    }
    let at = rng.below(d.len() - width + 1);
    let v = interesting_int(rng, d.len());
    let bytes = if rng.chance(75) {
        v.to_le_bytes()
    } else {
        v.to_be_bytes()
    };
    if rng.chance(75) {
        d[at..at + width].copy_from_slice(&bytes[..width]);
    } else {
        d[at..at + width].copy_from_slice(&bytes[8 - width..]);
    }
}

fn add_int(rng: &mut Rng, d: &mut [u8]) {
    let width = *rng.pick(&[1usize, 2, 4, 8]);
    if d.len() < width {
        return;
    }
    let at = rng.below(d.len() - width + 1);
    let mut b = [0u8; 8];
    b[..width].copy_from_slice(&d[at..at + width]);
    let delta = rng.below(33) as i64 - 16;
    let v = u64::from_le_bytes(b).wrapping_add(delta as u64);
    d[at..at + width].copy_from_slice(&v.to_le_bytes()[..width]);
}

/// The line containing byte `pos`: (start, end including its `\n`).
fn line_at(d: &[u8], pos: usize) -> (usize, usize) {
    let pos = pos.min(d.len().saturating_sub(1));
    let s = d[..pos].iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
    let e = d[pos..]
        .iter()
        .position(|&b| b == b'\n')
        .map_or(d.len(), |p| pos + p + 1);
    (s, e)
}

fn is_num(b: u8) -> bool {
    b.is_ascii_digit() || matches!(b, b'.' | b'-' | b'+' | b'e' | b'E')
}

/// A number token at or after `from` (wrapping around).
fn number_at(d: &[u8], from: usize) -> Option<(usize, usize)> {
    let p = d[from..]
        .iter()
        .position(u8::is_ascii_digit)
        .map(|p| p + from)
        .or_else(|| d.iter().position(u8::is_ascii_digit))?;
    let mut a = p;
    while a > 0 && is_num(d[a - 1]) {
        a -= 1;
    }
    let mut b = p;
    while b < d.len() && is_num(d[b]) {
        b += 1;
    }
    Some((a, b))
}

fn tweak_number(rng: &mut Rng, tok: &str) -> String {
    if let Ok(v) = tok.parse::<i64>() {
        let w = match rng.below(7) {
            0 => v.wrapping_add(1),
            1 => v.wrapping_sub(1),
            2 => v.wrapping_neg(),
            3 => v.wrapping_mul(2),
            4 => v / 2,
            5 => v.wrapping_add(1000),
            _ => v.wrapping_mul(1_000_000_007),
        };
        return w.to_string();
    }
    if let Ok(v) = tok.parse::<f64>() {
        let w = match rng.below(5) {
            0 => v * (1.0 + 1e-7),
            1 => -v,
            2 => v * 2.0,
            3 => v + std::f64::consts::FRAC_PI_2,
            _ => v * 1e300,
        };
        return format!("{w:?}");
    }
    rng.pick(NUMBERS).to_string()
}

fn text_op(t: Target, rng: &mut Rng, d: &mut Vec<u8>, others: &[Vec<u8>]) {
    let len = d.len();
    if len == 0 {
        d.extend_from_slice(rng.pick(t.dictionary()).as_bytes());
        return;
    }
    match rng.below(11) {
        0 => {
            let (a, b) = line_at(d, rng.below(len));
            let line = d[a..b].to_vec();
            let times = if rng.chance(10) { 1 + rng.below(64) } else { 1 };
            for _ in 0..times {
                insert(d, b, &line);
            }
        }
        1 => {
            let (a, b) = line_at(d, rng.below(len));
            d.drain(a..b);
        }
        2 => {
            let (a1, b1) = line_at(d, rng.below(len));
            let (a2, b2) = line_at(d, rng.below(len));
            if b1 <= a2 {
                let (l1, l2) = (d[a1..b1].to_vec(), d[a2..b2].to_vec());
                replace(d, a2, b2, &l1);
                replace(d, a1, b1, &l2);
            } else if b2 <= a1 {
                let (l1, l2) = (d[a1..b1].to_vec(), d[a2..b2].to_vec());
                replace(d, a1, b1, &l2);
                replace(d, a2, b2, &l1);
            }
        }
        3..=5 => {
            if let Some((a, b)) = number_at(d, rng.below(len)) {
                let new = if rng.chance(65) {
                    rng.pick(NUMBERS).to_string()
                } else {
                    tweak_number(rng, &String::from_utf8_lossy(&d[a..b]))
                };
                replace(d, a, b, new.as_bytes());
            }
        }
        6 => {
            let o = rng.pick(others);
            if !o.is_empty() {
                let (a, b) = line_at(o, rng.below(o.len()));
                let (_, at) = line_at(d, rng.below(len));
                insert(d, at, &o[a..b]);
            }
        }
        7 => {
            let from = rng.below(len);
            let ws = d[from..]
                .iter()
                .position(u8::is_ascii_whitespace)
                .map(|p| p + from)
                .or_else(|| d.iter().position(u8::is_ascii_whitespace));
            let new = rng.pick(WHITESPACE).as_bytes();
            match ws {
                Some(p) => replace(d, p, p + 1, new),
                None => insert(d, 0, new),
            }
        }
        8 => {
            let (a, _) = line_at(d, rng.below(len));
            insert(d, a, rng.pick(t.dictionary()).as_bytes());
        }
        9 => {
            // Replace one whitespace-separated token by another of the file.
            let tok = |d: &[u8], p: usize| -> (usize, usize) {
                let mut a = p;
                while a > 0 && !d[a - 1].is_ascii_whitespace() {
                    a -= 1;
                }
                let mut b = p;
                while b < d.len() && !d[b].is_ascii_whitespace() {
                    b += 1;
                }
                (a, b)
            };
            let (a1, b1) = tok(d, rng.below(len));
            let (a2, b2) = tok(d, rng.below(len));
            let src = d[a2..b2].to_vec();
            replace(d, a1, b1, &src);
        }
        _ => {
            // Drop the final newline, or add blank lines at the end.
            if d.last() == Some(&b'\n') && rng.chance(50) {
                d.pop();
            } else {
                let n = 1 + rng.below(3);
                d.extend(std::iter::repeat_n(b'\n', n));
            }
        }
    }
}

// --- JSON (glTF, cones)

const JSON_KEYS: &[&str] = &[
    "bufferView",
    "byteOffset",
    "byteStride",
    "byteLength",
    "count",
    "mode",
    "indices",
    "sparse",
    "normalized",
    "componentType",
    "type",
    "children",
    "mesh",
    "matrix",
    "translation",
    "rotation",
    "scale",
    "scene",
    "nodes",
    "uri",
    "buffer",
    "min",
    "max",
    "POSITION",
    "format",
    "version",
    "cones",
    "mesh",
    "n_vertices",
    "n_faces",
    "index_base",
    "convention",
    "comment",
    "extra",
];

fn json_number(rng: &mut Rng) -> Value {
    match rng.below(4) {
        0 => Value::from(rng.below(8) as u64),
        1 => Value::from(*rng.pick(&[
            -1i64,
            -2,
            255,
            256,
            65535,
            65536,
            5120,
            5121,
            5122,
            5123,
            5125,
            5126,
            34962,
            34963,
            i64::from(i32::MAX),
            i64::from(u32::MAX),
            1 << 32,
            (1 << 27) - 1,
            1 << 27,
            100_000_000,
            i64::MAX,
            i64::MIN,
        ])),
        2 => Value::from(*rng.pick(INTERESTING_INTS)),
        _ => serde_json::Number::from_f64(*rng.pick(&[0.5, -0.0, 1e300, -1e-300, 3.5, 1e19, std::f64::consts::TAU]))
            .map_or(Value::Null, Value::Number),
    }
}

fn interesting_json(rng: &mut Rng, cur: &Value) -> Value {
    match (rng.below(4), cur) {
        (0, Value::Number(n)) => match n.as_i64() {
            Some(x) => Value::from(x.wrapping_add(rng.below(5) as i64 - 2)),
            None => json_number(rng),
        },
        (0, Value::String(s)) => {
            let cut = rng.below(s.len() + 1);
            Value::String(s.get(..cut).unwrap_or("").to_string())
        }
        (0, Value::Array(_)) => Value::Array(Vec::new()),
        (0, Value::Object(_)) => Value::Object(serde_json::Map::new()),
        (1, _) => json_number(rng),
        _ => match rng.below(12) {
            0 => Value::Null,
            1 => Value::Bool(true),
            2 => Value::String(String::new()),
            3 => Value::Array(Vec::new()),
            4 => Value::Object(serde_json::Map::new()),
            5 => serde_json::json!([0]),
            6 => serde_json::json!([0, 1, 2]),
            7 => Value::String((*rng.pick(&["POSITION", "VEC3", "SCALAR", "MAT4", "incflat-cones", "input"])).into()),
            8 => Value::String("data:application/octet-stream;base64,AAAA".into()),
            _ => json_number(rng),
        },
    }
}

fn json_pointers(v: &Value, at: String, out: &mut Vec<String>) {
    if out.len() >= 4096 {
        return;
    }
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                json_pointers(x, format!("{at}/{}", k.replace('~', "~0").replace('/', "~1")), out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                json_pointers(x, format!("{at}/{i}"), out);
            }
        }
        _ => {}
    }
    out.push(at);
}

/// Edits the parsed JSON tree; false when `d` is not JSON.
fn mutate_json(rng: &mut Rng, d: &mut Vec<u8>) -> bool {
    let Ok(mut v) = serde_json::from_slice::<Value>(d) else {
        return false;
    };
    let mut ptrs = Vec::new();
    json_pointers(&v, String::new(), &mut ptrs);
    let p = rng.pick(&ptrs).clone();
    let parent_key = p
        .rsplit_once('/')
        .map(|(a, k)| (a.to_string(), k.replace("~1", "/").replace("~0", "~")));
    match rng.below(6) {
        0 => {
            if let Some((parent, key)) = &parent_key {
                match v.pointer_mut(parent) {
                    Some(Value::Object(m)) => {
                        m.remove(key);
                    }
                    Some(Value::Array(a)) => {
                        if let Some(i) = key.parse::<usize>().ok().filter(|&i| i < a.len()) {
                            a.remove(i);
                        }
                    }
                    _ => {}
                }
            }
        }
        1 => {
            if let Some((parent, key)) = &parent_key {
                if let Some(Value::Array(a)) = v.pointer_mut(parent) {
                    if let Some(i) = key.parse::<usize>().ok().filter(|&i| i < a.len()) {
                        let x = a[i].clone();
                        a.insert(i, x);
                    }
                }
            }
        }
        2 | 3 => {
            if let Some(slot) = v.pointer_mut(&p) {
                *slot = interesting_json(rng, slot);
            }
        }
        4 => {
            if let Some(slot) = v.pointer_mut(&p) {
                match slot {
                    Value::Object(m) => {
                        let key = rng.pick(JSON_KEYS).to_string();
                        let val = interesting_json(rng, &Value::Null);
                        m.insert(key, val);
                    }
                    Value::Array(a) => {
                        let x = a.first().cloned().unwrap_or(Value::Null);
                        a.push(x);
                    }
                    other => *other = interesting_json(rng, other),
                }
            }
        }
        _ => {
            let q = rng.pick(&ptrs).clone();
            if let Some(src) = v.pointer(&q).cloned() {
                if let Some(slot) = v.pointer_mut(&p) {
                    *slot = src;
                }
            }
        }
    }
    *d = if rng.chance(50) {
        serde_json::to_vec(&v)
    } else {
        serde_json::to_vec_pretty(&v)
    }
    .unwrap_or_default();
    true
}

// --- base64 buffers and GLB chunks

const B64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

fn b64_encode(b: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(b.len().div_ceil(3) * 4);
    for c in b.chunks(3) {
        let n =
            (u32::from(c[0]) << 16) | (u32::from(*c.get(1).unwrap_or(&0)) << 8) | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            if k <= c.len() {
                out.push(B64[((n >> (18 - 6 * k)) & 63) as usize]);
            } else {
                out.push(b'=');
            }
        }
    }
    out
}

fn b64_decode(s: &[u8]) -> Option<Vec<u8>> {
    let mut out = Vec::new();
    let (mut acc, mut bits) = (0u32, 0u32);
    for &c in s {
        if c == b'=' {
            break;
        }
        let v = B64.iter().position(|&x| x == c)? as u32;
        acc = (acc << 6) | v;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Some(out)
}

/// Mutates the bytes of one embedded base64 buffer and encodes them again.
fn mutate_data_uri(rng: &mut Rng, d: &mut Vec<u8>) -> bool {
    let mut starts = Vec::new();
    let mut from = 0;
    while let Some(p) = find(&d[from..], b"base64,") {
        starts.push(from + p + 7);
        from += p + 7;
    }
    if starts.is_empty() {
        return false;
    }
    let start = *rng.pick(&starts);
    let Some(len) = d[start..].iter().position(|&b| b == b'"') else {
        return false;
    };
    let Some(mut bytes) = b64_decode(&d[start..start + len]) else {
        return false;
    };
    for _ in 0..1 + rng.below(3) {
        byte_op(Target::Artifact, rng, &mut bytes, &[]);
    }
    replace(d, start, start + len, &b64_encode(&bytes));
    true
}

fn u32_at(d: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(d.get(at..at.checked_add(4)?)?.try_into().ok()?))
}

fn u64_at(d: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(d.get(at..at.checked_add(8)?)?.try_into().ok()?))
}

/// (JSON chunk, BIN chunk) of a well-framed GLB.
fn parse_glb(d: &[u8]) -> Option<(Vec<u8>, Option<Vec<u8>>)> {
    let jl = u32_at(d, 12)? as usize;
    let json = d.get(20..20 + jl)?.to_vec();
    let bin = match u32_at(d, 20 + jl) {
        Some(bl) => Some(d.get(28 + jl..28 + jl + bl as usize)?.to_vec()),
        None => None,
    };
    Some((json, bin))
}

fn build_glb(json: &[u8], bin: Option<&[u8]>) -> Vec<u8> {
    let mut j = json.to_vec();
    while j.len() % 4 != 0 {
        j.push(b' ');
    }
    let mut body = Vec::new();
    body.extend_from_slice(&(j.len() as u32).to_le_bytes());
    body.extend_from_slice(b"JSON");
    body.extend_from_slice(&j);
    if let Some(b) = bin {
        let mut b = b.to_vec();
        while b.len() % 4 != 0 {
            b.push(0);
        }
        body.extend_from_slice(&(b.len() as u32).to_le_bytes());
        body.extend_from_slice(b"BIN\0");
        body.extend_from_slice(&b);
    }
    let mut out = b"glTF".to_vec();
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&((12 + body.len()) as u32).to_le_bytes());
    out.extend_from_slice(&body);
    out
}

fn mutate_glb(c: &Corpus, rng: &mut Rng, d: &mut Vec<u8>) {
    let parsed = parse_glb(d);
    match (rng.below(10), parsed) {
        (0..=3, Some((mut json, bin))) => {
            if !(rng.chance(50) && mutate_json(rng, &mut json)) {
                text_or_byte_op(Target::Gltf, rng, &mut json, &c.seeds);
            }
            *d = build_glb(&json, bin.as_deref());
        }
        (4..=6, Some((json, Some(mut bin)))) => {
            for _ in 0..1 + rng.below(3) {
                byte_op(Target::Artifact, rng, &mut bin, &[]);
            }
            *d = build_glb(&json, Some(&bin));
        }
        (7 | 8, Some((json, _))) => {
            // A header or chunk field: version, length, chunk lengths and types.
            let fields = [4usize, 8, 12, 16, 20 + json.len(), 24 + json.len()];
            let at = *rng.pick(&fields);
            if at + 4 <= d.len() {
                let old = u32_at(d, at).unwrap_or(0);
                let v = if rng.chance(50) {
                    old.wrapping_add(rng.below(17) as u32).wrapping_sub(8)
                } else {
                    interesting_int(rng, d.len()) as u32
                };
                d[at..at + 4].copy_from_slice(&v.to_le_bytes());
            }
        }
        _ => byte_op(Target::Gltf, rng, d, &c.seeds),
    }
}

// --- artifacts

/// The three framed parts of an artifact: fixed header, provenance, payload.
struct ArtParts {
    head: Vec<u8>,
    prov: Vec<u8>,
    body: Vec<u8>,
}

fn parse_art(d: &[u8]) -> Option<ArtParts> {
    let pl = usize::try_from(u64_at(d, 16)?).ok()?;
    let prov = d.get(24..24usize.checked_add(pl)?)?.to_vec();
    let bl = usize::try_from(u64_at(d, 24 + pl)?).ok()?;
    let body = d.get(32 + pl..(32 + pl).checked_add(bl)?)?.to_vec();
    Some(ArtParts {
        head: d[..16].to_vec(),
        prov,
        body,
    })
}

fn build_art(p: &ArtParts) -> Vec<u8> {
    let mut out = p.head.clone();
    out.extend_from_slice(&(p.prov.len() as u64).to_le_bytes());
    out.extend_from_slice(&p.prov);
    out.extend_from_slice(&(p.body.len() as u64).to_le_bytes());
    out.extend_from_slice(&p.body);
    let sum = incflat_artifact::sha256(&out);
    out.extend_from_slice(&sum);
    out
}

/// Writes a valid checksum where the (possibly mutated) length fields put it.
fn fix_checksum(d: &mut [u8]) {
    let Some(pl) = u64_at(d, 16).and_then(|x| usize::try_from(x).ok()) else {
        return;
    };
    let Some(bl) = 24usize
        .checked_add(pl)
        .and_then(|at| u64_at(d, at))
        .and_then(|x| usize::try_from(x).ok())
    else {
        return;
    };
    let Some(at) = pl.checked_add(bl).and_then(|x| x.checked_add(32)) else {
        return;
    };
    if at.checked_add(32).is_some_and(|end| end <= d.len()) {
        let sum = incflat_artifact::sha256(&d[..at]);
        d[at..at + 32].copy_from_slice(&sum);
    }
}

/// Sets a u64 that looks like a bincode length (1..=len) to an interesting value.
fn tweak_length_field(rng: &mut Rng, d: &mut [u8]) {
    if d.len() < 8 {
        return;
    }
    let mut cands = Vec::new();
    for _ in 0..64 {
        let at = rng.below(d.len() - 7);
        let v = u64_at(d, at).unwrap();
        if (1..=d.len() as u64).contains(&v) {
            cands.push((at, v));
        }
    }
    let (at, v) = if cands.is_empty() {
        (rng.below(d.len() - 7), 0)
    } else {
        *rng.pick(&cands)
    };
    let new = match rng.below(8) {
        0 => 0,
        1 => v.wrapping_sub(1),
        2 => v + 1,
        3 => v.wrapping_mul(2),
        4 => v + 1000,
        5 => u64::MAX,
        6 => 1 << 32,
        _ => *rng.pick(INTERESTING_INTS),
    };
    d[at..at + 8].copy_from_slice(&new.to_le_bytes());
}

const KINDS: &[&[u8; 4]] = &[b"MESH", b"GEOM", b"CAND", b"CONE", b"XFLD", b"PARM", b"\0\0\0\0"];

fn mutate_artifact(c: &Corpus, rng: &mut Rng, d: &mut Vec<u8>) {
    let Some(mut p) = parse_art(d) else {
        byte_op(Target::Artifact, rng, d, &c.seeds);
        return;
    };
    match rng.below(20) {
        0..=8 => {
            if rng.chance(40) {
                tweak_length_field(rng, &mut p.body);
            } else {
                byte_op(Target::Artifact, rng, &mut p.body, &[]);
            }
            *d = build_art(&p);
        }
        9 | 10 => {
            if rng.chance(40) {
                tweak_length_field(rng, &mut p.prov);
            } else {
                byte_op(Target::Artifact, rng, &mut p.prov, &[]);
            }
            *d = build_art(&p);
        }
        11 | 12 => {
            match rng.below(5) {
                0 | 1 => p.head[6..10].copy_from_slice(*rng.pick(KINDS)),
                2 => {
                    let s = *rng.pick(&[0u16, 1, 2, 0xffff]);
                    p.head[10..12].copy_from_slice(&s.to_le_bytes());
                }
                3 => p.head[12] = *rng.pick(&[0u8, 1, 2, 0xff]),
                _ => {
                    let i = *rng.pick(&[4usize, 5, 13, 14, 15]);
                    p.head[i] = *rng.pick(&[0u8, 1, 2, 0xff]);
                }
            }
            *d = build_art(&p);
        }
        13 => {
            // Another artifact's payload (often of another kind) under this header.
            let other: &Vec<u8> = rng.pick(&c.seeds);
            if let Some(q) = parse_art(other) {
                if rng.chance(50) {
                    p.body = q.body;
                } else {
                    p.prov = q.prov;
                }
            }
            *d = build_art(&p);
        }
        14 | 15 => {
            let mut out = build_art(&p);
            let at = if rng.chance(50) { 16 } else { 24 + p.prov.len() };
            let old = u64_at(&out, at).unwrap();
            let v = if rng.chance(50) {
                old.wrapping_add(rng.below(17) as u64).wrapping_sub(8)
            } else {
                interesting_int(rng, out.len())
            };
            out[at..at + 8].copy_from_slice(&v.to_le_bytes());
            fix_checksum(&mut out);
            *d = out;
        }
        16 | 17 => {
            byte_op(Target::Artifact, rng, d, &c.seeds);
            fix_checksum(d);
        }
        _ => byte_op(Target::Artifact, rng, d, &c.seeds),
    }
}

// ---------------------------------------------------------------------------
// Catching panics

struct PanicRecord {
    message: String,
    location: String,
    backtrace: Backtrace,
}

thread_local! {
    static LAST_PANIC: RefCell<Option<PanicRecord>> = const { RefCell::new(None) };
}

/// Records panics silently (the worker reports them itself).
fn install_quiet_hook() {
    panic::set_hook(Box::new(|info| {
        let payload = info.payload();
        let message = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "<non-string panic payload>".into());
        let location = info
            .location()
            .map(|l| format!("{}:{}:{}", l.file(), l.line(), l.column()))
            .unwrap_or_default();
        let backtrace = Backtrace::force_capture();
        LAST_PANIC.with(|p| {
            *p.borrow_mut() = Some(PanicRecord {
                message,
                location,
                backtrace,
            })
        });
    }));
}

/// Runs one input. `Err` is a panic that escaped; the second value is the
/// location of a panic that the code under test caught itself.
fn run_caught(t: Target, input: &[u8], cones: &[ConeMesh]) -> (Result<Outcome, PanicRecord>, Option<String>) {
    LAST_PANIC.with(|p| p.borrow_mut().take());
    let r = panic::catch_unwind(AssertUnwindSafe(|| exec(t, input, cones)));
    let rec = LAST_PANIC.with(|p| p.borrow_mut().take());
    match r {
        Ok(o) => (Ok(o), rec.map(|r| short_path(&r.location))),
        Err(payload) => {
            drop(payload);
            let rec = rec.unwrap_or(PanicRecord {
                message: "<panic without hook record>".into(),
                location: String::new(),
                backtrace: Backtrace::disabled(),
            });
            (Err(rec), None)
        }
    }
}

/// `crates/...` or `tools/...` for a path inside this workspace.
fn workspace_path(p: &str) -> Option<String> {
    if p.contains("/.cargo/") || p.contains("/rustc/") || p.contains("/registry/") {
        return None;
    }
    for pre in ["crates/", "tools/"] {
        let mut from = 0;
        while let Some(i) = p[from..].find(pre).map(|i| i + from) {
            if i == 0 || p[..i].ends_with('/') {
                return Some(p[i..].to_string());
            }
            from = i + 1;
        }
    }
    None
}

/// A workspace frame `file:line:col` worth naming: not a line of derived code
/// (`#[derive(Deserialize)]` frames say nothing about the caller).
fn useful_frame(p: &str) -> Option<String> {
    let w = workspace_path(p)?;
    let mut it = w.rsplitn(3, ':');
    let (_col, line, file) = (it.next(), it.next(), it.next());
    let line: usize = line.and_then(|l| l.parse().ok()).unwrap_or(0);
    if let (Some(file), true) = (file, line > 0) {
        if let Ok(src) = std::fs::read_to_string(root().join(file)) {
            if src.lines().nth(line - 1).is_some_and(|l| l.contains("#[derive(")) {
                return None;
            }
        }
    }
    Some(w)
}

/// A path shortened for messages (registry and toolchain prefixes dropped).
fn short_path(p: &str) -> String {
    if let Some(w) = workspace_path(p) {
        return w;
    }
    if let Some(i) = p.find("/registry/src/") {
        let rest = &p[i + 14..];
        return rest.split_once('/').map_or(rest, |(_, r)| r).to_string();
    }
    if let Some(i) = p.find("/library/") {
        return p[i + 1..].to_string();
    }
    p.to_string()
}

/// Where a panic comes from: its location if in this workspace, else the
/// innermost workspace frame of its backtrace (plus the library location).
fn panic_signature(rec: &PanicRecord) -> String {
    if let Some(loc) = useful_frame(&rec.location) {
        return format!("panic at {loc}");
    }
    let bt = rec.backtrace.to_string();
    for line in bt.lines() {
        if let Some(at) = line.trim().strip_prefix("at ") {
            if let Some(p) = useful_frame(at) {
                return format!("panic at {p} (in {})", short_path(&rec.location));
            }
        }
    }
    format!("panic at {}", short_path(&rec.location))
}

// ---------------------------------------------------------------------------
// Minimization

/// Delta debugging: removes chunks of lines, then of bytes, while `fails` holds.
fn minimize(input: &[u8], fails: &mut dyn FnMut(&[u8]) -> bool, max_tests: usize, max_time: Duration) -> Vec<u8> {
    let t0 = Instant::now();
    let mut tests = 0usize;
    let mut cur = input.to_vec();
    for by_lines in [true, false] {
        let mut units: Vec<Vec<u8>> = if by_lines {
            cur.split_inclusive(|&b| b == b'\n').map(<[u8]>::to_vec).collect()
        } else {
            cur.iter().map(|&b| vec![b]).collect()
        };
        let mut n = 2usize;
        while units.len() >= 2 && tests < max_tests && t0.elapsed() < max_time {
            let chunk = units.len().div_ceil(n);
            let mut reduced = false;
            let mut start = 0;
            while start < units.len() && tests < max_tests && t0.elapsed() < max_time {
                let end = (start + chunk).min(units.len());
                let cand: Vec<u8> = units[..start].iter().chain(&units[end..]).flatten().copied().collect();
                tests += 1;
                if fails(&cand) {
                    units.drain(start..end);
                    reduced = true;
                    n = (n - 1).max(2);
                    break;
                }
                start = end;
            }
            if !reduced {
                if n >= units.len() {
                    break;
                }
                n = (n * 2).min(units.len());
            }
        }
        cur = units.concat();
    }
    // Simplify what is left: bytes to '0' or ' ' where that keeps the failure.
    let mut i = 0;
    while i < cur.len() && tests < max_tests && t0.elapsed() < max_time {
        for b in [b'0', b' '] {
            if cur[i] != b && cur[i] != b'\n' && cur[i].is_ascii_graphic() && !cur[i].is_ascii_digit() {
                let mut cand = cur.clone();
                cand[i] = b;
                tests += 1;
                if fails(&cand) {
                    cur = cand;
                    break;
                }
            }
        }
        i += 1;
    }
    cur
}

/// [`minimize`], part by part for framed formats (artifacts, GLB), so that the
/// checksum and lengths stay valid while the parts shrink.
fn minimize_input(
    t: Target,
    input: &[u8],
    fails: &mut dyn FnMut(&[u8]) -> bool,
    max_tests: usize,
    max_time: Duration,
) -> Vec<u8> {
    let t0 = Instant::now();
    let half = max_tests / 2;
    if t == Target::Artifact {
        if let Some(mut p) = parse_art(input) {
            let (head, body) = (p.head.clone(), p.body.clone());
            p.prov = minimize(
                &p.prov,
                &mut |c: &[u8]| {
                    fails(&build_art(&ArtParts {
                        head: head.clone(),
                        prov: c.to_vec(),
                        body: body.clone(),
                    }))
                },
                half / 2,
                max_time / 4,
            );
            let prov = p.prov.clone();
            p.body = minimize(
                &p.body,
                &mut |c: &[u8]| {
                    fails(&build_art(&ArtParts {
                        head: head.clone(),
                        prov: prov.clone(),
                        body: c.to_vec(),
                    }))
                },
                half / 2,
                max_time / 4,
            );
            let framed = build_art(&p);
            if fails(&framed) {
                return framed;
            }
        }
    }
    if t == Target::Gltf && input.starts_with(b"glTF") {
        if let Some((json, bin)) = parse_glb(input) {
            let json = minimize(
                &json,
                &mut |c: &[u8]| fails(&build_glb(c, bin.as_deref())),
                half / 2,
                max_time / 4,
            );
            let bin = bin.map(|b| {
                minimize(
                    &b,
                    &mut |c: &[u8]| fails(&build_glb(&json, Some(c))),
                    half / 2,
                    max_time / 4,
                )
            });
            let framed = build_glb(&json, bin.as_deref());
            if fails(&framed) {
                return framed;
            }
        }
    }
    minimize(input, fails, max_tests / 2, max_time.saturating_sub(t0.elapsed()))
}

// ---------------------------------------------------------------------------
// The worker process

fn emit(line: &str) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{PREFIX}{line}");
    let _ = out.flush();
}

fn esc(s: &str) -> String {
    s.replace('\\', "\\\\")
        .replace('\t', "\\t")
        .replace('\n', "\\n")
        .replace('\r', "\\r")
}

/// Printable text as is (escaped), anything else as hex.
fn preview(b: &[u8], max: usize) -> String {
    let text = b
        .iter()
        .all(|&c| c.is_ascii_graphic() || c == b' ' || c == b'\n' || c == b'\r' || c == b'\t');
    if text {
        let s = String::from_utf8_lossy(&b[..b.len().min(max)]).into_owned();
        let more = if b.len() > max { " ..." } else { "" };
        format!("text {:?}{more} ({} bytes)", s, b.len())
    } else {
        let mut s = String::new();
        for c in &b[..b.len().min(max)] {
            let _ = write!(s, "{c:02x}");
        }
        let more = if b.len() > max { " ..." } else { "" };
        format!("hex {s}{more} ({} bytes)", b.len())
    }
}

fn out_dir() -> PathBuf {
    std::env::var_os("INCFLAT_FUZZ_OUT")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("incflat-fuzz"))
}

/// Writes a failing input (and its minimized form) with a description; returns their paths.
fn save_finding(
    t: Target,
    kind: &str,
    sig: &str,
    message: &str,
    origin: &str,
    input: &[u8],
    min: Option<&[u8]>,
) -> (String, String) {
    let dir = out_dir().join(t.name());
    let _ = std::fs::create_dir_all(&dir);
    let stem = format!("{kind}-{:016x}", fnv(sig.as_bytes()));
    let ipath = dir.join(format!("{stem}.input"));
    let _ = std::fs::write(&ipath, input);
    let mpath = min.map(|m| {
        let p = dir.join(format!("{stem}.min"));
        let _ = std::fs::write(&p, m);
        p
    });
    let mut txt = format!(
        "target: {}\nkind: {kind}\nsignature: {sig}\nmessage: {message}\norigin: {origin}\n",
        t.name()
    );
    let _ = writeln!(txt, "input: {}", preview(input, 2048));
    if let Some(m) = min {
        let _ = writeln!(txt, "minimized: {}", preview(m, 2048));
    }
    let _ = writeln!(
        txt,
        "reproduce: INCFLAT_FUZZ_REPLAY={} INCFLAT_FUZZ_ONLY={} cargo test --release -p incflat-e2e --test fuzz -- --nocapture fuzz_readers",
        mpath.as_ref().unwrap_or(&ipath).display(),
        t.name()
    );
    let _ = std::fs::write(dir.join(format!("{stem}.txt")), txt);
    (
        ipath.display().to_string(),
        mpath.map(|p| p.display().to_string()).unwrap_or_default(),
    )
}

struct Worker {
    target: Target,
    cones: Vec<ConeMesh>,
    /// Signatures not to save or minimize again (pending, or saved by an earlier worker).
    known: BTreeSet<String>,
    /// Signatures this worker has reported.
    seen: BTreeSet<String>,
    ok: u64,
    err: u64,
    max_us: u64,
    max_iter: u64,
    internal: BTreeMap<String, u64>,
}

impl Worker {
    fn run(&mut self, i: u64, input: &[u8], origin: &str, minimize_new: bool) {
        let t0 = Instant::now();
        let (res, internal) = run_caught(self.target, input, &self.cones);
        let dt = t0.elapsed();
        let us = dt.as_micros() as u64;
        if us > self.max_us {
            self.max_us = us;
            self.max_iter = i;
        }
        if let Some(loc) = internal {
            *self.internal.entry(loc).or_default() += 1;
        }
        match res {
            Ok(Outcome::Accepted) => self.ok += 1,
            Ok(Outcome::Rejected) => self.err += 1,
            Ok(Outcome::Violation(msg)) => {
                let sig = format!("violation: {}", msg.split(':').next().unwrap_or(""));
                self.finding("violation", i, &sig, &msg, origin, input, minimize_new);
            }
            Err(rec) => {
                let sig = panic_signature(&rec);
                self.finding("panic", i, &sig, &rec.message, origin, input, minimize_new);
            }
        }
        if dt >= SLOW {
            let msg = format!("one input took {} ms", dt.as_millis());
            self.finding(
                "slow",
                i,
                "slow: an input took more than 2 s",
                &msg,
                origin,
                input,
                false,
            );
        }
    }

    fn finding(
        &mut self,
        kind: &str,
        i: u64,
        sig: &str,
        message: &str,
        origin: &str,
        input: &[u8],
        minimize_new: bool,
    ) {
        let first = self.seen.insert(sig.to_string()) && !self.known.contains(sig);
        let ipath = if first {
            save_finding(self.target, kind, sig, message, origin, input, None).0
        } else {
            String::new()
        };
        // Reported before minimizing: a candidate may abort the worker.
        emit(&format!(
            "find {kind}\t{i}\t{}\t{}\t{}\t{}\t",
            esc(sig),
            esc(message),
            esc(origin),
            esc(&ipath)
        ));
        if first && minimize_new {
            emit("min");
            let (t, cones) = (self.target, &self.cones);
            let mut fails = |cand: &[u8]| match run_caught(t, cand, cones).0 {
                Err(r) => kind == "panic" && panic_signature(&r) == sig,
                Ok(Outcome::Violation(m)) => {
                    kind == "violation" && format!("violation: {}", m.split(':').next().unwrap_or("")) == sig
                }
                Ok(_) => false,
            };
            let m = minimize_input(t, input, &mut fails, 20_000, Duration::from_secs(20));
            let mpath = save_finding(self.target, kind, sig, message, origin, input, Some(&m)).1;
            emit(&format!("minimized {}\t{}", esc(sig), esc(&mpath)));
        }
    }

    fn emit_stats(&self) {
        emit(&format!(
            "stat {} {} {} {}",
            self.ok, self.err, self.max_us, self.max_iter
        ));
    }
}

fn worker_main(mode: &str) {
    let var = |k: &str| std::env::var(k).unwrap_or_default();
    let target = Target::from_name(&var("INCFLAT_FUZZ_W_TARGET")).expect("INCFLAT_FUZZ_W_TARGET");
    install_quiet_hook();
    let mut w = Worker {
        target,
        cones: if target.cone_source().is_some() {
            cone_meshes()
        } else {
            Vec::new()
        },
        known: var("INCFLAT_FUZZ_W_KNOWN").lines().map(String::from).collect(),
        seen: BTreeSet::new(),
        ok: 0,
        err: 0,
        max_us: 0,
        max_iter: 0,
        internal: BTreeMap::new(),
    };
    match mode {
        "fuzz" => {
            let corpus = Corpus::load(target);
            let start: u64 = var("INCFLAT_FUZZ_W_START").parse().unwrap();
            let end: u64 = var("INCFLAT_FUZZ_W_END").parse().unwrap();
            let secs: f64 = var("INCFLAT_FUZZ_W_SECS").parse().unwrap();
            let seed: u64 = var("INCFLAT_FUZZ_W_SEED").parse().unwrap();
            let t0 = Instant::now();
            let mut i = start;
            while i < end && t0.elapsed().as_secs_f64() < secs {
                emit(&format!("s {i}"));
                let (input, si) = generate(&corpus, seed, i);
                let origin = if i < corpus.seeds.len() as u64 {
                    format!("seed {}", corpus.names[si])
                } else {
                    format!("input {i} of seed {seed} (from {})", corpus.names[si])
                };
                w.run(i, &input, &origin, true);
                if (i - start) % 256 == 255 {
                    w.emit_stats();
                }
                i += 1;
            }
            emit(&format!("end {i}"));
        }
        "replay" => {
            for (k, f) in var("INCFLAT_FUZZ_W_FILES").lines().enumerate() {
                emit(&format!("s {k}"));
                let input = std::fs::read(f).unwrap();
                w.run(k as u64, &input, &format!("file {f}"), false);
            }
        }
        "one" => {
            let input = std::fs::read(var("INCFLAT_FUZZ_W_FILES")).unwrap();
            let code = match run_caught(target, &input, &w.cones).0 {
                Err(_) => 3,
                Ok(Outcome::Violation(_)) => 4,
                Ok(_) => 0,
            };
            std::process::exit(code);
        }
        other => panic!("unknown worker mode {other}"),
    }
    w.emit_stats();
    for (loc, n) in &w.internal {
        emit(&format!("ipanic {n}\t{}", esc(loc)));
    }
    emit("done");
}

// ---------------------------------------------------------------------------
// The parent: workers, crashes and hangs

fn mem_limit_mb() -> u64 {
    std::env::var("INCFLAT_FUZZ_MEM_MB")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(DEFAULT_MEM_MB)
}

fn worker_command(vars: &[(&str, String)], backtrace: bool) -> Command {
    let exe = std::env::current_exe().unwrap();
    let args = [WORKER_TEST, "--exact", "--nocapture", "--test-threads=1"];
    let limit = mem_limit_mb();
    let mut cmd = if cfg!(unix) && limit > 0 && Path::new("/bin/sh").exists() {
        // `ulimit -v` makes a huge allocation fail (an abort we can see) instead
        // of succeeding lazily on one machine and not on another.
        let mut c = Command::new("/bin/sh");
        c.arg("-c")
            .arg("ulimit -v \"$INCFLAT_FUZZ_W_KB\" 2>/dev/null; exec \"$0\" \"$@\"")
            .arg(&exe)
            .args(args)
            .env("INCFLAT_FUZZ_W_KB", (limit * 1024).to_string());
        c
    } else {
        let mut c = Command::new(&exe);
        c.args(args);
        c
    };
    for (k, v) in vars {
        cmd.env(k, v);
    }
    // Panics are recorded by the worker's own hook; with backtraces on, the
    // allocation-failure handler prints where an abort comes from (slowly).
    cmd.env("RUST_BACKTRACE", if backtrace { "1" } else { "0" });
    cmd
}

/// Reads a pipe to the end in a thread, keeping the last 16 KiB.
fn tail_reader(mut r: impl Read + Send + 'static) -> std::thread::JoinHandle<String> {
    std::thread::spawn(move || {
        let mut keep: Vec<u8> = Vec::new();
        let mut buf = [0u8; 8192];
        while let Ok(n) = r.read(&mut buf) {
            if n == 0 {
                break;
            }
            keep.extend_from_slice(&buf[..n]);
            if keep.len() > 32768 {
                keep.drain(..keep.len() - 16384);
            }
        }
        String::from_utf8_lossy(&keep).into_owned()
    })
}

fn describe_exit(st: &ExitStatus) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(sig) = st.signal() {
            let name = match sig {
                6 => "SIGABRT",
                9 => "SIGKILL",
                11 => "SIGSEGV",
                4 => "SIGILL",
                7 => "SIGBUS",
                _ => "signal",
            };
            return format!("killed by {name} ({sig})");
        }
    }
    match st.code() {
        Some(c) => format!("exit code {c}"),
        None => "unknown exit".into(),
    }
}

/// What the parent knows about a failing input.
#[derive(Clone, Debug)]
struct Found {
    kind: String,
    signature: String,
    message: String,
    origin: String,
    input: String,
    minimized: String,
    count: u64,
    known: bool,
}

#[derive(Default)]
struct Segment {
    execs: u64,
    ok: u64,
    err: u64,
    max_us: u64,
    max_iter: u64,
    last_started: Option<u64>,
    end: Option<u64>,
    done: bool,
    hung: bool,
    minimizing: bool,
    exit: String,
    stderr: String,
    finds: Vec<(u64, Found)>,
    internal: BTreeMap<String, u64>,
}

fn unesc(s: &str) -> String {
    let mut out = String::new();
    let mut it = s.chars();
    while let Some(c) = it.next() {
        if c == '\\' {
            match it.next() {
                Some('t') => out.push('\t'),
                Some('n') => out.push('\n'),
                Some('r') => out.push('\r'),
                Some(o) => out.push(o),
                None => {}
            }
        } else {
            out.push(c);
        }
    }
    out
}

fn run_segment(mode: &str, t: Target, vars: &[(&str, String)]) -> Segment {
    let mut all = vec![
        ("INCFLAT_FUZZ_WORKER", mode.to_string()),
        ("INCFLAT_FUZZ_W_TARGET", t.name().to_string()),
    ];
    all.extend(vars.iter().map(|(k, v)| (*k, v.clone())));
    let mut child: Child = worker_command(&all, mode != "fuzz")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let stderr = tail_reader(child.stderr.take().unwrap());
    let (tx, rx) = mpsc::channel::<String>();
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { break };
            // libtest may print `test worker_process_entry ... ` before the first line.
            if let Some(p) = line.find(PREFIX) {
                if tx.send(line[p + PREFIX.len()..].to_string()).is_err() {
                    break;
                }
            }
        }
    });
    let mut seg = Segment::default();
    let mut last = Instant::now();
    let hang = Duration::from_secs_f64(
        std::env::var("INCFLAT_FUZZ_HANG_SECS")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(HANG_SECS),
    );
    let mut limit = hang;
    loop {
        match rx.recv_timeout(Duration::from_millis(200)) {
            Ok(msg) => {
                last = Instant::now();
                let (head, rest) = msg.split_once(' ').unwrap_or((&msg, ""));
                match head {
                    "s" => {
                        seg.last_started = rest.parse().ok();
                        seg.execs += 1;
                    }
                    "min" => {
                        limit = Duration::from_secs(90);
                        seg.minimizing = true;
                    }
                    "minimized" => {
                        limit = hang;
                        seg.minimizing = false;
                        if let Some((sig, path)) = rest.split_once('\t') {
                            let sig = unesc(sig);
                            for (_, f) in seg.finds.iter_mut().filter(|(_, f)| f.signature == sig) {
                                f.minimized = unesc(path);
                            }
                        }
                    }
                    "stat" => {
                        let v: Vec<u64> = rest.split(' ').filter_map(|x| x.parse().ok()).collect();
                        if let [ok, err, max_us, max_iter] = v[..] {
                            (seg.ok, seg.err, seg.max_us, seg.max_iter) = (ok, err, max_us, max_iter);
                        }
                    }
                    "end" => seg.end = rest.parse().ok(),
                    "ipanic" => {
                        if let Some((n, loc)) = rest.split_once('\t') {
                            *seg.internal.entry(unesc(loc)).or_default() += n.parse::<u64>().unwrap_or(0);
                        }
                    }
                    "find" => {
                        let f: Vec<String> = rest.split('\t').map(unesc).collect();
                        if f.len() == 7 {
                            seg.finds.push((
                                f[1].parse().unwrap_or(0),
                                Found {
                                    kind: f[0].clone(),
                                    signature: f[2].clone(),
                                    message: f[3].clone(),
                                    origin: f[4].clone(),
                                    input: f[5].clone(),
                                    minimized: f[6].clone(),
                                    count: 1,
                                    known: false,
                                },
                            ));
                        }
                    }
                    "done" => seg.done = true,
                    _ => {}
                }
            }
            Err(RecvTimeoutError::Timeout) => {
                if last.elapsed() > limit {
                    let _ = child.kill();
                    seg.hung = true;
                    break;
                }
            }
            Err(RecvTimeoutError::Disconnected) => break,
        }
    }
    let status = child.wait().unwrap();
    let _ = reader.join();
    seg.exit = describe_exit(&status);
    seg.stderr = stderr.join().unwrap_or_default();
    if !status.success() {
        seg.done = false;
    }
    seg
}

fn abort_signature(seg: &Segment) -> (String, String) {
    let err = seg.stderr.trim();
    let what = if err.contains("memory allocation of") {
        "memory allocation failed".to_string()
    } else if err.contains("has overflowed its stack") {
        "stack overflow".to_string()
    } else {
        seg.exit.clone()
    };
    // The innermost frame in this workspace of the backtrace printed on abort.
    let frame = err
        .lines()
        .filter_map(|l| l.trim().strip_prefix("at ").and_then(useful_frame))
        .next();
    let sig = match frame {
        Some(f) => format!("abort: {what} at {f}"),
        None => format!("abort: {what}"),
    };
    let tail: String = err
        .lines()
        .filter(|l| {
            !l.trim_start().starts_with("at ") && !l.trim_start().chars().next().is_some_and(|c| c.is_ascii_digit())
        })
        .filter(|l| !l.contains("stack backtrace:") && !l.trim_start().starts_with("note:"))
        .collect::<Vec<_>>()
        .join(" | ");
    let tail: String = tail.chars().take(400).collect();
    (sig, format!("{} ({})", tail, seg.exit))
}

/// Runs one input file in a fresh worker: the abort signature, or None if it passes or only panics.
fn run_one(t: Target, file: &Path) -> Option<String> {
    let vars = [
        ("INCFLAT_FUZZ_WORKER", "one".to_string()),
        ("INCFLAT_FUZZ_W_TARGET", t.name().into()),
        ("INCFLAT_FUZZ_W_FILES", file.display().to_string()),
    ];
    let mut child = worker_command(&vars, true)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .ok()?;
    let err = tail_reader(child.stderr.take().unwrap());
    let t0 = Instant::now();
    let status = loop {
        if let Ok(Some(st)) = child.try_wait() {
            break st;
        }
        if t0.elapsed() > Duration::from_secs(10) {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let seg = Segment {
        exit: describe_exit(&status),
        stderr: err.join().unwrap_or_default(),
        ..Segment::default()
    };
    if status.success() || matches!(status.code(), Some(3 | 4 | 101)) {
        return None;
    }
    Some(abort_signature(&seg).0)
}

struct Plan {
    iters: u64,
    secs: f64,
    seed: u64,
}

#[derive(Default)]
struct TargetReport {
    execs: u64,
    ok: u64,
    err: u64,
    max_us: u64,
    max_iter: u64,
    wall: f64,
    capped: bool,
    finds: BTreeMap<String, Found>,
    internal: BTreeMap<String, u64>,
    notes: Vec<String>,
    replayed: usize,
    restarts: u64,
}

impl TargetReport {
    fn absorb(&mut self, seg: &Segment, known: &BTreeSet<String>) {
        self.execs += seg.execs;
        self.ok += seg.ok;
        self.err += seg.err;
        if seg.max_us > self.max_us {
            self.max_us = seg.max_us;
            self.max_iter = seg.max_iter;
        }
        for (k, v) in &seg.internal {
            *self.internal.entry(k.clone()).or_default() += v;
        }
        for (_, f) in &seg.finds {
            self.add(f.clone(), known);
        }
    }

    fn add(&mut self, mut f: Found, known: &BTreeSet<String>) {
        f.known = known.contains(&f.signature);
        match self.finds.get_mut(&f.signature) {
            Some(old) => {
                old.count += f.count;
                if old.input.is_empty() {
                    old.input = f.input;
                    old.minimized = f.minimized;
                }
            }
            None => {
                self.finds.insert(f.signature.clone(), f);
            }
        }
    }
}

/// Kind, signature and message of a worker that died or hung.
fn crash_signature(seg: &Segment) -> (&'static str, String, String) {
    if seg.hung {
        (
            "hang",
            "hang: no progress within the hang limit (INCFLAT_FUZZ_HANG_SECS, default 20 s)".to_string(),
            "the worker was killed".to_string(),
        )
    } else {
        let (s, m) = abort_signature(seg);
        ("abort", s, m)
    }
}

/// A worker that died or hung on `input`: saved (and an abort minimized) when
/// `new`, recorded either way.
fn crash_finding(
    t: Target,
    (kind, sig, message): (&str, String, String),
    input: &[u8],
    origin: &str,
    new: bool,
) -> Found {
    if !new {
        return Found {
            kind: kind.into(),
            signature: sig,
            message,
            origin: origin.into(),
            input: String::new(),
            minimized: String::new(),
            count: 1,
            known: false,
        };
    }
    let min = if kind == "abort" {
        let tmp = out_dir()
            .join(t.name())
            .join(format!("minimize-{}.tmp", std::process::id()));
        let _ = std::fs::create_dir_all(tmp.parent().unwrap());
        let mut fails = |cand: &[u8]| {
            std::fs::write(&tmp, cand).is_ok() && run_one(t, &tmp).is_some_and(|s| s.starts_with(sig.as_str()))
        };
        let m = minimize_input(t, input, &mut fails, 1500, Duration::from_secs(45));
        let _ = std::fs::remove_file(&tmp);
        Some(m)
    } else {
        None
    };
    let (ipath, mpath) = save_finding(t, kind, &sig, &message, origin, input, min.as_deref());
    Found {
        kind: kind.into(),
        signature: sig,
        message,
        origin: origin.into(),
        input: ipath,
        minimized: mpath,
        count: 1,
        known: false,
    }
}

/// Replays `fixtures/fuzz/crashes/<target>/`: findings of committed files, and the
/// signatures of the `.pending` ones.
fn replay(t: Target, rep: &mut TargetReport) -> BTreeSet<String> {
    let files = crash_files(t);
    let mut known = BTreeSet::new();
    let mut failed: BTreeMap<usize, Found> = BTreeMap::new();
    let mut k = 0;
    while k < files.len() {
        let list: Vec<String> = files[k..].iter().map(|p| p.display().to_string()).collect();
        let seg = run_segment("replay", t, &[("INCFLAT_FUZZ_W_FILES", list.join("\n"))]);
        for (j, f) in &seg.finds {
            failed.entry(k + *j as usize).or_insert_with(|| f.clone());
        }
        if seg.done {
            break;
        }
        let Some(j) = seg.last_started else {
            rep.add(harness_error("replay", &seg), &known);
            break;
        };
        let idx = k + j as usize;
        let input = std::fs::read(&files[idx]).unwrap_or_default();
        let f = crash_finding(
            t,
            crash_signature(&seg),
            &input,
            &format!("file {}", rel(&files[idx])),
            true,
        );
        failed.insert(idx, f);
        k = idx + 1;
    }
    rep.replayed = files.len();
    for (i, p) in files.iter().enumerate() {
        match (is_pending(p), failed.remove(&i)) {
            (true, Some(f)) => {
                rep.notes.push(format!("{} fails as expected: {}", rel(p), f.signature));
                known.insert(f.signature.clone());
            }
            (true, None) => rep.notes.push(format!(
                "{} passes now: rename it without `.pending` to keep it as a regression input",
                rel(p)
            )),
            (false, Some(mut f)) => {
                f.origin = format!("regression file {}", rel(p));
                f.known = false;
                rep.finds.insert(format!("regression {}", rel(p)), f);
            }
            (false, None) => {}
        }
    }
    known
}

fn harness_error(mode: &str, seg: &Segment) -> Found {
    Found {
        kind: "harness".into(),
        signature: format!("harness: the {mode} worker failed before its first input"),
        message: format!("{}: {}", seg.exit, seg.stderr.trim()),
        origin: String::new(),
        input: String::new(),
        minimized: String::new(),
        count: 1,
        known: false,
    }
}

fn fuzz_target(t: Target, plan: &Plan) -> TargetReport {
    let t0 = Instant::now();
    let mut rep = TargetReport::default();
    let known = replay(t, &mut rep);
    let corpus = Corpus::load(t);
    let mut next = 0u64;
    let mut restarts = 0u64;
    let (mut rechecks, mut unchecked) = (0u64, 0u64);
    let fuzz_t0 = Instant::now();
    while next < plan.iters {
        let remaining = plan.secs - fuzz_t0.elapsed().as_secs_f64();
        if remaining <= 0.0 {
            rep.capped = true;
            break;
        }
        let seg = run_segment(
            "fuzz",
            t,
            &[
                ("INCFLAT_FUZZ_W_START", next.to_string()),
                ("INCFLAT_FUZZ_W_END", plan.iters.to_string()),
                ("INCFLAT_FUZZ_W_SECS", format!("{remaining}")),
                ("INCFLAT_FUZZ_W_SEED", plan.seed.to_string()),
                (
                    "INCFLAT_FUZZ_W_KNOWN",
                    // Pending signatures, and findings an earlier worker already saved.
                    known
                        .iter()
                        .chain(rep.finds.keys())
                        .cloned()
                        .collect::<Vec<_>>()
                        .join("\n"),
                ),
            ],
        );
        rep.absorb(&seg, &known);
        if seg.done {
            rep.capped = seg.end.is_some_and(|e| e < plan.iters);
            break;
        }
        let Some(i) = seg.last_started else {
            rep.add(harness_error("fuzz", &seg), &known);
            break;
        };
        restarts += 1;
        rep.restarts = restarts;
        next = i + 1;
        if seg.minimizing {
            rep.notes.push(format!(
                "the worker died ({}) while minimizing the finding of input {i}; the minimization is incomplete",
                seg.exit
            ));
            continue;
        }
        let (input, si) = generate(&corpus, plan.seed, i);
        let origin = format!("input {i} of seed {} (from {})", plan.seed, corpus.names[si]);
        let (kind, mut sig, message) = crash_signature(&seg);
        if kind == "abort" {
            // Fuzz workers run without backtraces (printing one takes long);
            // rerun with one to learn where the abort comes from, except for
            // most aborts of a kind that a pending file already explains.
            let explained = known.iter().find(|k| k.starts_with(&sig)).cloned();
            if explained.is_none() || rechecks < 3 || restarts % 50 == 0 {
                rechecks += 1;
                let tmp = out_dir()
                    .join(t.name())
                    .join(format!("recheck-{}.tmp", std::process::id()));
                let _ = std::fs::create_dir_all(tmp.parent().unwrap());
                if std::fs::write(&tmp, &input).is_ok() {
                    if let Some(precise) = run_one(t, &tmp) {
                        sig = precise;
                    }
                }
                let _ = std::fs::remove_file(&tmp);
            } else if let Some(k) = explained {
                sig = k;
                unchecked += 1;
            }
        }
        let new = !known.contains(&sig) && !rep.finds.contains_key(&sig);
        let f = crash_finding(t, (kind, sig, message), &input, &origin, new);
        rep.add(f, &known);
        let unknown = rep
            .finds
            .values()
            .filter(|f| !f.known && (f.kind == "abort" || f.kind == "hang"))
            .map(|f| f.count)
            .sum::<u64>();
        if unknown >= 30 || restarts >= 20_000 {
            rep.notes.push(format!("stopped after {restarts} worker crashes"));
            break;
        }
    }
    if unchecked > 0 {
        rep.notes.push(format!(
            "{unchecked} aborts were attributed to a pending file's signature without a backtrace"
        ));
    }
    rep.wall = t0.elapsed().as_secs_f64();
    rep
}

fn env_u64(k: &str) -> Option<u64> {
    std::env::var(k).ok().and_then(|s| s.trim().parse().ok())
}

fn selected_targets() -> Vec<Target> {
    match std::env::var("INCFLAT_FUZZ_ONLY") {
        Ok(s) if !s.trim().is_empty() => s
            .split(',')
            .map(|n| Target::from_name(n).unwrap_or_else(|| panic!("INCFLAT_FUZZ_ONLY: unknown target `{n}`")))
            .collect(),
        _ => TARGETS.to_vec(),
    }
}

fn format_report(reports: &[(Target, TargetReport)], plan_desc: &str) -> String {
    let mut s = format!("incflat fuzz: {plan_desc}\n");
    let _ = writeln!(
        s,
        "{:<15} {:>9} {:>8} {:>8} {:>9} {:>7} {:>10} {:>9} {:>8} {:>8}",
        "target", "execs", "ok", "err", "execs/s", "wall s", "slowest ms", "(input)", "replayed", "findings"
    );
    for (t, r) in reports {
        let _ = writeln!(
            s,
            "{:<15} {:>9} {:>8} {:>8} {:>9.0} {:>7.1} {:>10.1} {:>9} {:>8} {:>8}{}",
            t.name(),
            r.execs,
            r.ok,
            r.err,
            r.execs as f64 / r.wall.max(1e-9),
            r.wall,
            r.max_us as f64 / 1000.0,
            r.max_iter,
            r.replayed,
            r.finds.len(),
            if r.capped { "  (time cap reached)" } else { "" }
        );
    }
    for (t, r) in reports {
        for f in r.finds.values() {
            let _ = writeln!(
                s,
                "\n[{}] {}{} x{}: {}\n  message: {}\n  first: {}",
                t.name(),
                if f.known { "KNOWN (pending) " } else { "" },
                f.kind,
                f.count,
                f.signature,
                f.message,
                f.origin,
            );
            for (what, path) in [("input", &f.input), ("minimized", &f.minimized)] {
                if !path.is_empty() {
                    let _ = writeln!(s, "  {what}: {path}");
                }
            }
            let shown = if f.minimized.is_empty() { &f.input } else { &f.minimized };
            if let Ok(b) = std::fs::read(shown) {
                let _ = writeln!(s, "  bytes: {}", preview(&b, 400));
            }
        }
        for (loc, n) in &r.internal {
            let _ = writeln!(
                s,
                "[{}] note: {n} panics caught inside the code under test at {loc}",
                t.name()
            );
        }
        if r.restarts > 0 {
            let _ = writeln!(
                s,
                "[{}] note: the worker was restarted {} times (after aborts or hangs)",
                t.name(),
                r.restarts
            );
        }
        for n in &r.notes {
            let _ = writeln!(s, "[{}] note: {n}", t.name());
        }
    }
    s
}

// ---------------------------------------------------------------------------
// Tests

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
