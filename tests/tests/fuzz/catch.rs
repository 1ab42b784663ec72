//! Catching panics with their location and backtrace.

use crate::*;

pub(crate) struct PanicRecord {
    pub(crate) message: String,
    pub(crate) location: String,
    pub(crate) backtrace: Backtrace,
}

thread_local! {
    static LAST_PANIC: RefCell<Option<PanicRecord>> = const { RefCell::new(None) };
}

/// Records panics silently (the worker reports them itself).
pub(crate) fn install_quiet_hook() {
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
pub(crate) fn run_caught(
    t: Target,
    input: &[u8],
    cones: &[ConeMesh],
) -> (Result<Outcome, PanicRecord>, Option<String>) {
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
pub(crate) fn workspace_path(p: &str) -> Option<String> {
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
pub(crate) fn useful_frame(p: &str) -> Option<String> {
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
pub(crate) fn short_path(p: &str) -> String {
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
pub(crate) fn panic_signature(rec: &PanicRecord) -> String {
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
