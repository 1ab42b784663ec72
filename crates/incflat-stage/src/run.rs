//! One run of a stage binary: the inputs it read (for the provenance), the
//! mesh they must all refer to, diagnostics, and the atomic write of its
//! output artifact.

use std::path::Path;

use incflat_artifact::{Artifact, Digest, Payload, Provenance, ProvenanceInput};
use serde::Serialize;

use crate::StageError;

/// A stage run. Read the MESH artifact first with [`Run::mesh`]; every later
/// [`Run::input`] must refer to the same mesh (its digest is checked), and
/// [`Run::write`] records all of them in the output's provenance.
#[derive(Debug)]
pub struct Run {
    producer: &'static str,
    version: &'static str,
    inputs: Vec<ProvenanceInput>,
    mesh_digest: Option<Digest>,
    diagnostics: Vec<String>,
}

impl Run {
    /// A run of `producer` (the binary's name) at `version` (its crate version).
    pub fn new(producer: &'static str, version: &'static str) -> Self {
        Self {
            producer,
            version,
            inputs: Vec::new(),
            mesh_digest: None,
            diagnostics: Vec::new(),
        }
    }

    /// The binary's name.
    pub fn producer(&self) -> &'static str {
        self.producer
    }

    /// Reads the MESH artifact (role `mesh`); later inputs must refer to it.
    pub fn mesh(&mut self, path: &Path) -> Result<Artifact<incflat_artifact::mesh::Mesh>, StageError> {
        let a = self.read::<incflat_artifact::mesh::Mesh>(path, "mesh")?;
        self.mesh_digest = Some(a.payload_digest);
        Ok(a)
    }

    /// Reads an input artifact of kind `P`; after [`Run::mesh`], it must refer
    /// to that mesh (a mismatch is invalid input).
    pub fn input<P: Payload>(&mut self, path: &Path, role: &str) -> Result<Artifact<P>, StageError> {
        let a = self.read::<P>(path, role)?;
        if let Some(d) = &self.mesh_digest {
            a.check_mesh(d)
                .map_err(|e| StageError::from(e).context(format!("checking {role} artifact `{}`", path.display())))?;
        }
        Ok(a)
    }

    fn read<P: Payload>(&mut self, path: &Path, role: &str) -> Result<Artifact<P>, StageError> {
        let a = incflat_artifact::read_artifact::<P>(path)
            .map_err(|e| StageError::from(e).context(format!("reading {role} artifact `{}`", path.display())))?;
        self.inputs.push(ProvenanceInput {
            role: role.into(),
            kind: P::KIND.as_str(),
            name: String::new(),
            digest: a.file_digest,
        });
        Ok(a)
    }

    /// Records a non-artifact input (a mesh file, a cone file) by its base name
    /// and the digest of its bytes.
    pub fn file_input(&mut self, role: &str, path: &Path, digest: Digest) {
        self.inputs.push(ProvenanceInput {
            role: role.into(),
            kind: "FILE".into(),
            name: base_name(path),
            digest,
        });
    }

    /// Sets the mesh digest of the output when the stage makes the mesh itself
    /// (`mesh-io import`).
    pub fn set_mesh_digest(&mut self, digest: Digest) {
        self.mesh_digest = Some(digest);
    }

    /// Adds a diagnostic line to the output's provenance.
    pub fn diagnose(&mut self, line: impl Into<String>) {
        self.diagnostics.push(line.into());
    }

    /// The diagnostics so far.
    pub fn diagnostics(&self) -> &[String] {
        &self.diagnostics
    }

    /// The provenance block of the output: producer, version, the config as
    /// canonical JSON, the inputs in the order they were read, the mesh digest
    /// and the diagnostics.
    pub fn provenance<C: Serialize>(&self, config: &C) -> Result<Provenance, StageError> {
        let mesh_digest = self.mesh_digest.ok_or_else(|| {
            StageError::internal(anyhow::anyhow!(
                "{}: no mesh digest for the output's provenance",
                self.producer
            ))
        })?;
        Ok(Provenance {
            producer: self.producer.into(),
            producer_version: self.version.into(),
            config_json: config_json(config),
            inputs: self.inputs.clone(),
            mesh_digest,
            diagnostics: self.diagnostics.clone(),
        })
    }

    /// Encodes and atomically writes the output artifact.
    pub fn write<P: Payload, C: Serialize>(&self, path: &Path, config: &C, payload: &P) -> Result<(), StageError> {
        let prov = self.provenance(config)?;
        incflat_artifact::write_artifact(path, &prov, payload)
            .map_err(|e| StageError::from(e).context(format!("writing `{}`", path.display())))
    }
}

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
