//! The parent: workers, crashes, hangs, regressions and the report.

use crate::*;

pub(crate) fn mem_limit_mb() -> u64 {
    std::env::var("INCFLAT_FUZZ_MEM_MB")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(DEFAULT_MEM_MB)
}

pub(crate) fn worker_command(vars: &[(&str, String)], backtrace: bool) -> Command {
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
pub(crate) fn tail_reader(mut r: impl Read + Send + 'static) -> std::thread::JoinHandle<String> {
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

pub(crate) fn describe_exit(st: &ExitStatus) -> String {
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
pub(crate) struct Found {
    pub(crate) kind: String,
    pub(crate) signature: String,
    pub(crate) message: String,
    pub(crate) origin: String,
    pub(crate) input: String,
    pub(crate) minimized: String,
    pub(crate) count: u64,
    pub(crate) known: bool,
}

#[derive(Default)]
pub(crate) struct Segment {
    pub(crate) execs: u64,
    pub(crate) ok: u64,
    pub(crate) err: u64,
    pub(crate) max_us: u64,
    pub(crate) max_iter: u64,
    pub(crate) last_started: Option<u64>,
    pub(crate) end: Option<u64>,
    pub(crate) done: bool,
    pub(crate) hung: bool,
    pub(crate) minimizing: bool,
    pub(crate) exit: String,
    pub(crate) stderr: String,
    pub(crate) finds: Vec<(u64, Found)>,
    pub(crate) internal: BTreeMap<String, u64>,
}

pub(crate) fn unesc(s: &str) -> String {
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

pub(crate) fn run_segment(mode: &str, t: Target, vars: &[(&str, String)]) -> Segment {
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

pub(crate) fn abort_signature(seg: &Segment) -> (String, String) {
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
pub(crate) fn run_one(t: Target, file: &Path) -> Option<String> {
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

pub(crate) struct Plan {
    pub(crate) iters: u64,
    pub(crate) secs: f64,
    pub(crate) seed: u64,
}

#[derive(Default)]
pub(crate) struct TargetReport {
    pub(crate) execs: u64,
    pub(crate) ok: u64,
    pub(crate) err: u64,
    pub(crate) max_us: u64,
    pub(crate) max_iter: u64,
    pub(crate) wall: f64,
    pub(crate) capped: bool,
    pub(crate) finds: BTreeMap<String, Found>,
    pub(crate) internal: BTreeMap<String, u64>,
    pub(crate) notes: Vec<String>,
    pub(crate) replayed: usize,
    pub(crate) restarts: u64,
}

impl TargetReport {
    pub(crate) fn absorb(&mut self, seg: &Segment, known: &BTreeSet<String>) {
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

    pub(crate) fn add(&mut self, mut f: Found, known: &BTreeSet<String>) {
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
pub(crate) fn crash_signature(seg: &Segment) -> (&'static str, String, String) {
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
pub(crate) fn crash_finding(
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
pub(crate) fn replay(t: Target, rep: &mut TargetReport) -> BTreeSet<String> {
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

pub(crate) fn harness_error(mode: &str, seg: &Segment) -> Found {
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

pub(crate) fn fuzz_target(t: Target, plan: &Plan) -> TargetReport {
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

pub(crate) fn env_u64(k: &str) -> Option<u64> {
    std::env::var(k).ok().and_then(|s| s.trim().parse().ok())
}

pub(crate) fn selected_targets() -> Vec<Target> {
    match std::env::var("INCFLAT_FUZZ_ONLY") {
        Ok(s) if !s.trim().is_empty() => s
            .split(',')
            .map(|n| Target::from_name(n).unwrap_or_else(|| panic!("INCFLAT_FUZZ_ONLY: unknown target `{n}`")))
            .collect(),
        _ => TARGETS.to_vec(),
    }
}

pub(crate) fn format_report(reports: &[(Target, TargetReport)], plan_desc: &str) -> String {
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
