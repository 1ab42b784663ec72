//! What every stage binary shares: exit codes, error reporting, config
//! loading, and reading and writing artifacts with their provenance.
//!
//! Stage libraries never touch the file system; their thin `main.rs` does so
//! through this crate, so every binary behaves the same way:
//! - exit code 0 on success, 1 on I/O or internal errors, 2 on invalid input
//!   (a malformed or non-manifold mesh, a corrupted or mismatched artifact, a bad
//!   config, and command-line usage errors), 3 on numerical failure;
//! - one error message on stderr, `error: ` followed by the cause chain;
//! - outputs written atomically, so a failed run leaves no partial artifact.

use std::path::Path;
use std::process::ExitCode;

use incflat_artifact::{Artifact, ArtifactError, Digest, Payload, Provenance, ProvenanceInput};
use serde::{de::DeserializeOwned, Serialize};

/// Exit code classes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Failure {
    /// I/O or internal error: exit code 1.
    Other = 1,
    /// Invalid input or usage: exit code 2.
    InvalidInput = 2,
    /// Numerical failure (a factorization or solve that failed): exit code 3.
    Numerical = 3,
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
        Self {
            failure: Failure::InvalidInput,
            error: error.into(),
        }
    }
    /// Numerical failure.
    pub fn numerical(error: impl Into<anyhow::Error>) -> Self {
        Self {
            failure: Failure::Numerical,
            error: error.into(),
        }
    }
    /// I/O or internal error.
    pub fn other(error: impl Into<anyhow::Error>) -> Self {
        Self {
            failure: Failure::Other,
            error: error.into(),
        }
    }
    /// Adds context, keeping the class.
    pub fn context(self, c: impl std::fmt::Display + Send + Sync + 'static) -> Self {
        Self {
            failure: self.failure,
            error: self.error.context(c),
        }
    }
}

impl From<ArtifactError> for StageError {
    fn from(e: ArtifactError) -> Self {
        match e {
            ArtifactError::Io { .. } | ArtifactError::Encode { .. } => StageError::other(e),
            _ => StageError::input(e),
        }
    }
}

/// Runs a stage's main function, reports its error once on stderr, and maps it
/// to the documented exit code.
pub fn run(main: impl FnOnce() -> Result<(), StageError>) -> ExitCode {
    match main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            report_error(&e.error);
            ExitCode::from(e.failure as u8)
        }
    }
}

#[allow(clippy::print_stderr)]
fn report_error(e: &anyhow::Error) {
    eprintln!("error: {e:#}");
}

/// Prints a progress or summary line on stderr (stdout is kept for machine output).
#[allow(clippy::print_stderr)]
pub fn note(line: &str) {
    eprintln!("{line}");
}

/// Loads a TOML config file, or the defaults when no path is given. Unknown keys
/// are rejected if the config type says `#[serde(deny_unknown_fields)]`.
pub fn load_config<C: DeserializeOwned + Default>(path: Option<&Path>) -> Result<C, StageError> {
    let Some(path) = path else { return Ok(C::default()) };
    let text = std::fs::read_to_string(path)
        .map_err(|e| StageError::other(e).context(format!("cannot read config `{}`", path.display())))?;
    toml::from_str(&text).map_err(|e| StageError::input(e).context(format!("invalid config `{}`", path.display())))
}

/// The configuration of a stage that has no options (recorded as `{}`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct NoConfig {}

/// The config as canonical JSON (field order of the struct), for provenance.
pub fn config_json<C: Serialize>(config: &C) -> String {
    serde_json::to_string(config).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
}

/// The base name of a path, never the path itself (provenance holds no paths).
pub fn base_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Reads an input artifact and describes it for the provenance block.
pub fn read_input<P: Payload>(path: &Path, role: &str) -> Result<(Artifact<P>, ProvenanceInput), StageError> {
    let a = incflat_artifact::read_artifact::<P>(path)
        .map_err(|e| StageError::from(e).context(format!("reading {role} artifact `{}`", path.display())))?;
    let input = ProvenanceInput {
        role: role.into(),
        kind: P::KIND.as_str(),
        name: String::new(),
        digest: a.file_digest,
    };
    Ok((a, input))
}

/// Reads an input artifact that must refer to the mesh with payload digest `mesh_digest`.
pub fn read_input_for_mesh<P: Payload>(
    path: &Path,
    role: &str,
    mesh_digest: &Digest,
) -> Result<(Artifact<P>, ProvenanceInput), StageError> {
    let (a, input) = read_input::<P>(path, role)?;
    a.check_mesh(mesh_digest)
        .map_err(|e| StageError::from(e).context(format!("checking {role} artifact `{}`", path.display())))?;
    Ok((a, input))
}

/// Encodes and atomically writes the output artifact.
pub fn write_output<P: Payload>(path: &Path, provenance: &Provenance, payload: &P) -> Result<(), StageError> {
    incflat_artifact::write_artifact(path, provenance, payload)
        .map_err(|e| StageError::from(e).context(format!("writing `{}`", path.display())))
}

/// A provenance block for a stage output.
pub fn provenance<C: Serialize>(
    producer: &str,
    version: &str,
    config: &C,
    inputs: Vec<ProvenanceInput>,
    mesh_digest: Digest,
    diagnostics: Vec<String>,
) -> Provenance {
    Provenance {
        producer: producer.into(),
        producer_version: version.into(),
        config_json: config_json(config),
        inputs,
        mesh_digest,
        diagnostics,
    }
}
