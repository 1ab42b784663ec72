//! `incflat-inspect`: prints an artifact's header, provenance and a summary of
//! its payload, as text (default) or JSON (`--json`). Works on every kind; the
//! payload summary needs a kind this build knows.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use incflat_artifact::{
    candidates, cones, field, geometry, grid, hex, mesh, param, quads, read_envelope, Artifact, Kind, Payload, Summary,
};
use incflat_stage::StageError;
use serde_json::{json, Value};

/// Print an incflat artifact's header, provenance and payload summary.
///
/// Exit codes: 0 ok, 1 I/O error, 2 not a valid artifact (the message says why:
/// bad magic, wrong version, reserved bytes, checksum, truncation, ...).
#[derive(Parser)]
#[command(version, about)]
struct Args {
    /// The artifact file (`mesh.art`, `geometry.art`, ...).
    artifact: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

fn summarize<P: Payload + Summary>(bytes: &[u8]) -> Result<Vec<(String, Value)>, StageError> {
    let a: Artifact<P> = incflat_artifact::decode(bytes).map_err(StageError::from)?;
    Ok(a.payload.summary())
}

fn main() -> ExitCode {
    let args = Args::parse();
    incflat_stage::run("incflat-inspect", || {
        let bytes = incflat_stage::read_file(&args.artifact)?;
        let env =
            read_envelope(&bytes).map_err(|e| StageError::from(e).context(format!("`{}`", args.artifact.display())))?;
        let summary = match env.kind {
            Kind::MESH => summarize::<mesh::Mesh>(&bytes)?,
            Kind::GEOM => summarize::<geometry::Geometry>(&bytes)?,
            Kind::CAND => summarize::<candidates::Candidates>(&bytes)?,
            Kind::CONE => summarize::<cones::Cones>(&bytes)?,
            Kind::XFLD => summarize::<field::Field>(&bytes)?,
            Kind::PARM => summarize::<param::Param>(&bytes)?,
            Kind::GRID => summarize::<grid::Grid>(&bytes)?,
            Kind::QUAD => summarize::<quads::Quads>(&bytes)?,
            _ => vec![("note".into(), json!("payload kind unknown to this build; header only"))],
        };
        let p = &env.provenance;
        let config: Value = serde_json::from_str(&p.config_json).unwrap_or(Value::String(p.config_json.clone()));
        let inputs: Vec<Value> = p
            .inputs
            .iter()
            .map(|i| json!({"role": i.role, "kind": i.kind, "name": i.name, "digest": hex(&i.digest)}))
            .collect();
        let doc = json!({
            "file": incflat_stage::base_name(&args.artifact),
            "header": {
                "kind": env.kind.as_str(),
                "envelope_version": env.envelope_version,
                "schema_version": env.schema_version,
                "codec": env.codec,
                "payload_bytes": env.payload.len(),
                "checksum": hex(&env.checksum),
            },
            "provenance": {
                "producer": p.producer,
                "producer_version": p.producer_version,
                "config": config,
                "inputs": inputs,
                "mesh_digest": hex(&p.mesh_digest),
                "diagnostics": p.diagnostics,
            },
            "summary": Value::Object(summary.iter().cloned().collect()),
        });
        let text = if args.json {
            serde_json::to_string_pretty(&doc).map_err(StageError::internal)?
        } else {
            render_text(&doc, &summary)
        };
        print_out(&text);
        Ok(())
    })
}

#[allow(clippy::print_stdout)]
fn print_out(text: &str) {
    println!("{text}");
}

fn render_text(doc: &Value, summary: &[(String, Value)]) -> String {
    let mut s = String::new();
    let h = &doc["header"];
    let p = &doc["provenance"];
    s += &format!(
        "{}: {} artifact, schema v{}, envelope v{}, codec {}, payload {} bytes\n",
        doc["file"].as_str().unwrap_or(""),
        h["kind"].as_str().unwrap_or(""),
        h["schema_version"],
        h["envelope_version"],
        h["codec"],
        h["payload_bytes"]
    );
    s += &format!("checksum    {}\n", h["checksum"].as_str().unwrap_or(""));
    s += &format!(
        "producer    {} {}\n",
        p["producer"].as_str().unwrap_or(""),
        p["producer_version"].as_str().unwrap_or("")
    );
    s += &format!("config      {}\n", p["config"]);
    s += &format!("mesh digest {}\n", p["mesh_digest"].as_str().unwrap_or(""));
    if let Some(inputs) = p["inputs"].as_array() {
        for i in inputs {
            s += &format!(
                "input       {} {} {} {}\n",
                i["role"].as_str().unwrap_or(""),
                i["kind"].as_str().unwrap_or(""),
                i["name"].as_str().unwrap_or(""),
                i["digest"].as_str().unwrap_or("")
            );
        }
    }
    if let Some(d) = p["diagnostics"].as_array() {
        for line in d {
            s += &format!("diagnostic  {}\n", line.as_str().unwrap_or(""));
        }
    }
    for (k, v) in summary {
        s += &format!("{k:<11} {v}\n");
    }
    s.trim_end().to_string()
}
