//! The worker process: runs inputs and reports on its protocol lines.

use crate::*;

pub(crate) fn emit(line: &str) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{PREFIX}{line}");
    let _ = out.flush();
}

pub(crate) fn esc(s: &str) -> String {
    s.replace('\\', "\\\\")
        .replace('\t', "\\t")
        .replace('\n', "\\n")
        .replace('\r', "\\r")
}

/// Printable text as is (escaped), anything else as hex.
pub(crate) fn preview(b: &[u8], max: usize) -> String {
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

pub(crate) fn out_dir() -> PathBuf {
    std::env::var_os("INCFLAT_FUZZ_OUT")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("incflat-fuzz"))
}

/// Writes a failing input (and its minimized form) with a description; returns their paths.
pub(crate) fn save_finding(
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

pub(crate) struct Worker {
    pub(crate) target: Target,
    pub(crate) cones: Vec<ConeMesh>,
    /// Signatures not to save or minimize again (pending, or saved by an earlier worker).
    pub(crate) known: BTreeSet<String>,
    /// Signatures this worker has reported.
    pub(crate) seen: BTreeSet<String>,
    pub(crate) ok: u64,
    pub(crate) err: u64,
    pub(crate) max_us: u64,
    pub(crate) max_iter: u64,
    pub(crate) internal: BTreeMap<String, u64>,
}

impl Worker {
    pub(crate) fn run(&mut self, i: u64, input: &[u8], origin: &str, minimize_new: bool) {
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

    pub(crate) fn finding(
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

    pub(crate) fn emit_stats(&self) {
        emit(&format!(
            "stat {} {} {} {}",
            self.ok, self.err, self.max_us, self.max_iter
        ));
    }
}

pub(crate) fn worker_main(mode: &str) {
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
