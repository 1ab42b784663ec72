//! What every stage binary shares: exit codes, error reporting, config
//! loading, reading inputs and writing outputs with their provenance, stats
//! files and the progress spinner.
//!
//! Stage libraries never touch the file system; their thin `main.rs` does so
//! through this crate, so every binary behaves the same way.
//!
//! # Exit codes
//!
//! | code | [`Failure`] | meaning |
//! |---|---|---|
//! | 0 | | success |
//! | 1 | [`Failure::Io`] | a file could not be read or written |
//! | 1 | [`Failure::Internal`] | a bug of ours: an inconsistency between our own stages or inside one; the input was fine |
//! | 2 | [`Failure::InvalidInput`] | the input cannot be used: a malformed or non-manifold mesh, a corrupted or mismatched artifact, a bad config or option; the message names the element |
//! | 3 | [`Failure::Numerical`] | the input was valid but a numerical step failed (a factorization, a solve that missed its accuracy) |
//!
//! Valid input never gets code 2. Every library error type implements
//! [`Failing`] with an exhaustive match, so a new variant has to be classified
//! on purpose; each stage crate tests that its internal variants are not 2.
//! Messages of codes 1 (internal) and 3 say that the input was fine and what
//! to report.
//!
//! Outputs are written atomically (temporary file, fsync, rename), so a failed
//! run leaves no partial artifact.

mod density;
pub mod par;
mod progress;
mod run;

use std::path::Path;
use std::process::ExitCode;

use incflat_artifact::ArtifactError;
use serde::{de::DeserializeOwned, Serialize};

pub use density::{Density, DEFAULT_MIN_QUADS, DEFAULT_QUADS_PER_CONE};
pub use progress::Spinner;
pub use run::{base_name, config_json, Run};

/// Why a stage failed: the exit-code class (see the [crate docs](crate)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    /// A file could not be read or written: exit code 1.
    Io,
    /// A bug of ours (the input was fine): exit code 1.
    Internal,
    /// Invalid input or usage: exit code 2.
    InvalidInput,
    /// Numerical failure on valid input: exit code 3.
    Numerical,
}

impl Failure {
    /// The process exit code.
    pub fn code(self) -> u8 {
        match self {
            Failure::Io | Failure::Internal => 1,
            Failure::InvalidInput => 2,
            Failure::Numerical => 3,
        }
    }
}

/// An error type that knows its exit-code class. Implement it with an
/// exhaustive `match` on the variants, so that a new variant must be
/// classified; `?` then turns the error into a [`StageError`].
pub trait Failing: std::error::Error + Send + Sync + 'static {
    /// The class of this error.
    fn failure(&self) -> Failure;
}

/// An error with its exit-code class.
#[derive(Debug)]
pub struct StageError {
    /// Exit-code class.
    pub failure: Failure,
    /// The error and its context chain.
    pub error: anyhow::Error,
}

impl StageError {
    /// Invalid user input.
    pub fn input(error: impl Into<anyhow::Error>) -> Self {
        Self::new(Failure::InvalidInput, error)
    }
    /// Numerical failure on valid input.
    pub fn numerical(error: impl Into<anyhow::Error>) -> Self {
        Self::new(Failure::Numerical, error)
    }
    /// A file that could not be read or written.
    pub fn io(error: impl Into<anyhow::Error>) -> Self {
        Self::new(Failure::Io, error)
    }
    /// A bug of ours.
    pub fn internal(error: impl Into<anyhow::Error>) -> Self {
        Self::new(Failure::Internal, error)
    }
    /// An error of the given class.
    pub fn new(failure: Failure, error: impl Into<anyhow::Error>) -> Self {
        Self {
            failure,
            error: error.into(),
        }
    }
    /// A classified library error with context.
    pub fn of(error: impl Failing, context: impl std::fmt::Display + Send + Sync + 'static) -> Self {
        StageError::from(error).context(context)
    }
    /// Adds context, keeping the class.
    pub fn context(self, c: impl std::fmt::Display + Send + Sync + 'static) -> Self {
        Self {
            failure: self.failure,
            error: self.error.context(c),
        }
    }
    /// The message printed on stderr (without the `error: ` prefix): the cause
    /// chain, and for internal and numerical failures what they mean and what
    /// to report.
    pub fn message(&self, producer: &str) -> String {
        let mut s = chain_message(&self.error);
        match self.failure {
            Failure::Internal => {
                s += &format!(
                    "\n  this is an internal error of incflat ({producer}), not a problem with your input; \
                 please report it with the input mesh, the command line and `{producer} --version`"
                )
            }
            Failure::Numerical => {
                s += &format!(
                    "\n  your input is valid, but a numerical step of {producer} failed; please report it with \
                 the input mesh, the command line and `{producer} --version`"
                )
            }
            Failure::Io | Failure::InvalidInput => {}
        }
        s
    }
}

/// The cause chain joined by `: `, like anyhow's `{:#}`, but without a cause
/// whose text its parent's message already ends with (an error that shows
/// its source in its own message and also returns it from `source()` would
/// otherwise print it twice).
fn chain_message(e: &anyhow::Error) -> String {
    let mut out = String::new();
    let mut last = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if !last.is_empty() && last.ends_with(&text) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&text);
        last = text;
    }
    out
}

/// An internal failure that an input artifact caused is ours when one of our
/// stages (`ours`) wrote that artifact, and the input's fault (invalid input)
/// when another program did (a swapped-in stage); other failures pass through.
pub fn blame_producer(e: StageError, role: &str, producer: &str, ours: &[&str]) -> StageError {
    if e.failure == Failure::Internal && !ours.contains(&producer) {
        StageError::new(Failure::InvalidInput, e.error).context(format!(
            "the {role} artifact, written by `{producer}` (not by incflat), is inconsistent"
        ))
    } else {
        e
    }
}

impl<E: Failing> From<E> for StageError {
    fn from(e: E) -> Self {
        StageError::new(e.failure(), e)
    }
}

impl Failing for ArtifactError {
    fn failure(&self) -> Failure {
        match self {
            ArtifactError::Io { .. } => Failure::Io,
            // Encoding a payload we built cannot fail on valid input.
            ArtifactError::Encode { .. } => Failure::Internal,
            ArtifactError::Truncated { .. }
            | ArtifactError::BadMagic { .. }
            | ArtifactError::UnsupportedEnvelope { .. }
            | ArtifactError::WrongKind { .. }
            | ArtifactError::UnsupportedSchema { .. }
            | ArtifactError::UnknownCodec { .. }
            | ArtifactError::ReservedNonZero { .. }
            | ArtifactError::ChecksumMismatch { .. }
            | ArtifactError::TrailingBytes { .. }
            | ArtifactError::Decode { .. }
            | ArtifactError::MeshMismatch { .. } => Failure::InvalidInput,
        }
    }
}

/// Runs a stage's main function, reports its error once on stderr, and maps it
/// to the documented exit code. `producer` names the binary in messages.
pub fn run(producer: &str, main: impl FnOnce() -> Result<(), StageError>) -> ExitCode {
    match main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            report_error(&e.message(producer));
            ExitCode::from(e.failure.code())
        }
    }
}

#[allow(clippy::print_stderr)]
fn report_error(message: &str) {
    eprintln!("error: {message}");
}

/// Prints a progress or summary line on stderr (stdout is kept for machine
/// output), unless the calling thread is inside [`quietly`].
#[allow(clippy::print_stderr)]
pub fn note(line: &str) {
    if !QUIET.with(std::cell::Cell::get) {
        eprintln!("{line}");
    }
}

thread_local! {
    static QUIET: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs `f` with [`note`] and the [`Spinner`] silenced on this thread when
/// `quiet` is true (a library call, such as the `incflat` facade's, prints
/// nothing unless asked); the previous state is restored afterwards.
pub fn quietly<T>(quiet: bool, f: impl FnOnce() -> T) -> T {
    struct Restore(bool);
    impl Drop for Restore {
        fn drop(&mut self) {
            QUIET.with(|q| q.set(self.0));
        }
    }
    let _restore = Restore(QUIET.with(|q| q.replace(quiet)));
    f()
}

/// Whether this thread is inside [`quietly`]`(true, ..)`.
pub fn is_quiet() -> bool {
    QUIET.with(std::cell::Cell::get)
}

/// Loads a TOML config file, or the defaults when no path is given. Unknown keys
/// are rejected if the config type says `#[serde(deny_unknown_fields)]`.
pub fn load_config<C: DeserializeOwned + Default>(path: Option<&Path>) -> Result<C, StageError> {
    let Some(path) = path else { return Ok(C::default()) };
    let text = std::fs::read_to_string(path)
        .map_err(|e| StageError::io(e).context(format!("cannot read config `{}`", path.display())))?;
    parse_config(&text).map_err(|e| e.context(format!("invalid config `{}`", path.display())))
}

/// Parses a TOML config text (what [`load_config`] does after reading the file).
pub fn parse_config<C: DeserializeOwned>(text: &str) -> Result<C, StageError> {
    toml::from_str(text).map_err(StageError::input)
}

/// The configuration of a stage that has no options (recorded as `{}`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct NoConfig {}

/// Writes a JSON stats file atomically (pretty-printed, keys in the value's order).
pub fn write_json(path: &Path, value: &serde_json::Value) -> Result<(), StageError> {
    let text = serde_json::to_string_pretty(value).map_err(StageError::internal)?;
    incflat_artifact::write_atomic(path, text.as_bytes())
        .map_err(|e| StageError::from(e).context(format!("writing `{}`", path.display())))
}

/// Writes a file of ours (OBJ, GLB, JSON, PNG) atomically.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), StageError> {
    incflat_artifact::write_atomic(path, bytes)
        .map_err(|e| StageError::from(e).context(format!("writing `{}`", path.display())))
}

/// Reads a user file (a cone file, a mesh file) as bytes; failure is [`Failure::Io`].
pub fn read_file(path: &Path) -> Result<Vec<u8>, StageError> {
    std::fs::read(path).map_err(|e| StageError::io(e).context(format!("cannot read `{}`", path.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("boom")]
    struct Boom(Failure);
    impl Failing for Boom {
        fn failure(&self) -> Failure {
            self.0
        }
    }

    /// The exit-code table, and the messages of the classes that are not the
    /// user's fault.
    #[test]
    fn exit_codes_and_messages() {
        let codes: Vec<u8> = [
            Failure::Io,
            Failure::Internal,
            Failure::InvalidInput,
            Failure::Numerical,
        ]
        .iter()
        .map(|f| f.code())
        .collect();
        assert_eq!(codes, [1, 1, 2, 3]);
        let e = StageError::from(Boom(Failure::Internal)).context("doing x");
        assert_eq!(e.failure, Failure::Internal);
        let m = e.message("cross-field");
        assert!(m.starts_with("doing x: boom"), "{m}");
        assert!(
            m.contains("not a problem with your input") && m.contains("please report"),
            "{m}"
        );
        let m = StageError::from(Boom(Failure::Numerical)).message("cone-flatten");
        assert!(m.contains("your input is valid") && m.contains("please report"), "{m}");
        let m = StageError::from(Boom(Failure::InvalidInput)).message("mesh-io");
        assert_eq!(m, "boom");
    }

    /// An error that shows its source in its own message and also returns it
    /// from `source()` prints it once; an unrelated cause still prints.
    #[test]
    fn a_cause_already_in_its_parents_message_prints_once() {
        #[derive(Debug, thiserror::Error)]
        #[error("component 0: {source}")]
        struct Wrap {
            source: std::io::Error,
        }
        let e = StageError::new(
            Failure::Internal,
            Wrap {
                source: std::io::Error::other("residual too large"),
            },
        )
        .context("solving");
        let m = e.message("cone-flatten");
        assert!(m.starts_with("solving: component 0: residual too large\n"), "{m}");
        assert_eq!(m.matches("residual too large").count(), 1, "{m}");
        let e = StageError::new(Failure::Io, std::io::Error::other("gone")).context("reading x");
        assert_eq!(e.message("mesh-io"), "reading x: gone");
    }

    /// Artifact errors: I/O is 1, encoding our own payload is internal, every
    /// defect of a file we read is invalid input.
    #[test]
    fn artifact_errors_are_classified() {
        let io = ArtifactError::Io {
            action: "read",
            path: "x".into(),
            source: std::io::Error::other("disk"),
        };
        assert_eq!(io.failure(), Failure::Io);
        let enc = ArtifactError::Encode {
            part: "payload",
            message: "x".into(),
        };
        assert_eq!(enc.failure(), Failure::Internal);
        assert_eq!(
            ArtifactError::BadMagic { found: [0; 4] }.failure(),
            Failure::InvalidInput
        );
        let bad = ArtifactError::ChecksumMismatch {
            stored: "a".into(),
            computed: "b".into(),
        };
        assert_eq!(bad.failure(), Failure::InvalidInput);
    }

    /// An inconsistency is ours when our stage wrote the artifact, the input's otherwise.
    #[test]
    fn foreign_artifacts_take_the_blame() {
        let e = || StageError::from(Boom(Failure::Internal));
        assert_eq!(
            blame_producer(e(), "field", "cross-field", &["cross-field"]).failure,
            Failure::Internal
        );
        let f = blame_producer(e(), "field", "my-tool", &["cross-field"]);
        assert_eq!(f.failure, Failure::InvalidInput);
        assert!(f.message("arap-global").contains("written by `my-tool`"));
        let n = blame_producer(
            StageError::from(Boom(Failure::Numerical)),
            "field",
            "my-tool",
            &["cross-field"],
        );
        assert_eq!(n.failure, Failure::Numerical);
    }

    /// A config text that does not parse is invalid input.
    #[test]
    fn bad_config_is_invalid_input() {
        #[derive(serde::Deserialize, Debug)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct C {
            a: u32,
        }
        let e = parse_config::<C>("a = 1\nb = 2").unwrap_err();
        assert_eq!(e.failure, Failure::InvalidInput);
        assert!(parse_config::<C>("a = 1").is_ok());
    }
}
