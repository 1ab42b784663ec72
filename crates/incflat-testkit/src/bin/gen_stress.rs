//! Writes the stress meshes: `gen-stress OUT_DIR [--ci] [--bunny PATH]`.
//!
//! Writes `OUT_DIR/<name>.obj` for every case of
//! `incflat_testkit::stress_cases` (only the CI subset with `--ci`) and
//! `OUT_DIR/cases.tsv` (name, family, ci) for `tools/stress/stress.py`.
//! `--bunny` gives the base of the punched-bunny family (the shared
//! `paper/bunny_closed.obj`, triangles only).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use incflat_testkit::Mesh;

fn read_obj(path: &PathBuf) -> Result<Mesh, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut m = Mesh::default();
    for (k, line) in text.lines().enumerate() {
        let mut t = line.split_whitespace();
        let bad = || format!("{} line {}: cannot read `{line}`", path.display(), k + 1);
        match t.next() {
            Some("v") => {
                let p: Vec<f64> = t
                    .take(3)
                    .map(|x| x.parse().map_err(|_| bad()))
                    .collect::<Result<_, _>>()?;
                m.positions.push([p[0], p[1], p[2]]);
            }
            Some("f") => {
                let f: Vec<u32> = t
                    .map(|x| x.split('/').next().unwrap_or("").parse::<u32>().map_err(|_| bad()))
                    .collect::<Result<_, _>>()?;
                if f.len() != 3 || f.contains(&0) {
                    return Err(bad());
                }
                m.faces.push([f[0] - 1, f[1] - 1, f[2] - 1]);
            }
            _ => {}
        }
    }
    Ok(m)
}

fn main() -> ExitCode {
    let mut dir = None;
    let mut ci = false;
    let mut bunny = None;
    let mut args = std::env::args_os().skip(1);
    let mut bad = false;
    while let Some(a) = args.next() {
        match a.to_str() {
            Some("--ci") => ci = true,
            Some("--bunny") => bunny = args.next().map(PathBuf::from),
            // Any other option (`--help` included) is no output directory.
            Some(o) if o.starts_with('-') => bad = true,
            _ if dir.is_none() => dir = Some(PathBuf::from(a)),
            _ => bad = true,
        }
    }
    let (Some(dir), false) = (dir, bad) else {
        eprintln!("usage: gen-stress OUT_DIR [--ci] [--bunny PATH]");
        return ExitCode::from(2);
    };
    let bunny = match bunny.as_ref().map(read_obj).transpose() {
        Ok(b) => b,
        Err(e) => {
            eprintln!("gen-stress: {e}");
            return ExitCode::from(2);
        }
    };
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("gen-stress: cannot create {}: {e}", dir.display());
        return ExitCode::FAILURE;
    }
    let mut tsv = String::from("name\tfamily\tci\n");
    for case in incflat_testkit::stress_cases(bunny.as_ref()) {
        if ci && !case.ci {
            continue;
        }
        let header = format!("incflat stress mesh: {}", case.family);
        let path = dir.join(&case.name);
        if let Err(e) = std::fs::write(&path, incflat_testkit::to_obj(&case.mesh, &header)) {
            eprintln!("gen-stress: cannot write {}: {e}", path.display());
            return ExitCode::FAILURE;
        }
        let _ = writeln!(tsv, "{}\t{}\t{}", case.name, case.family, case.ci);
    }
    if let Err(e) = std::fs::write(dir.join("cases.tsv"), tsv) {
        eprintln!("gen-stress: cannot write cases.tsv: {e}");
        return ExitCode::FAILURE;
    }
    ExitCode::SUCCESS
}
