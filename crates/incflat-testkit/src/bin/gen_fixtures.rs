//! Writes the committed mesh fixtures: `cargo run -p incflat-testkit --bin gen-fixtures -- fixtures/meshes`.

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut args = std::env::args_os().skip(1);
    let (Some(dir), None) = (args.next(), args.next()) else {
        eprintln!("usage: gen-fixtures <output dir, normally fixtures/meshes>");
        return ExitCode::from(2);
    };
    let dir = PathBuf::from(dir);
    for (rel, contents) in incflat_testkit::fixture_files() {
        let path = dir.join(&rel);
        if let Some(parent) = path.parent() {
            if let Err(e) = std::fs::create_dir_all(parent) {
                eprintln!("gen-fixtures: cannot create {}: {e}", parent.display());
                return ExitCode::FAILURE;
            }
        }
        if let Err(e) = std::fs::write(&path, contents.as_bytes()) {
            eprintln!("gen-fixtures: cannot write {}: {e}", path.display());
            return ExitCode::FAILURE;
        }
        println!("wrote {} ({} bytes)", path.display(), contents.len());
    }
    ExitCode::SUCCESS
}
