//! The committed fixtures in `fixtures/meshes/` must be exactly what `gen-fixtures` writes.

use std::collections::BTreeSet;
use std::path::Path;

const REGEN: &str = "regenerate with `cargo run -p incflat-testkit --bin gen-fixtures -- fixtures/meshes`";

fn walk(dir: &Path, rel: &str, out: &mut BTreeSet<String>) {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()));
    for entry in entries {
        let entry = entry.expect("dir entry");
        let name = entry.file_name().to_string_lossy().into_owned();
        let r = if rel.is_empty() { name } else { format!("{rel}/{name}") };
        if entry.file_type().expect("file type").is_dir() {
            walk(&entry.path(), &r, out);
        } else {
            out.insert(r);
        }
    }
}

#[test]
fn committed_fixtures_match_generator() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/meshes");
    assert_eq!(
        dir.canonicalize().ok(),
        incflat_testkit::fixtures_dir().canonicalize().ok()
    );
    let files = incflat_testkit::fixture_files();
    for (rel, expected) in &files {
        let path = dir.join(rel);
        let actual = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}; {REGEN}", path.display()));
        assert!(
            actual == expected.as_bytes(),
            "{} differs from the generator; {REGEN}",
            path.display()
        );
    }
    let expected: BTreeSet<String> = files.iter().map(|(r, _)| r.clone()).collect();
    let mut present = BTreeSet::new();
    walk(&dir, "", &mut present);
    let stray: Vec<&String> = present.difference(&expected).collect();
    assert!(
        stray.is_empty(),
        "files in fixtures/meshes not produced by gen-fixtures: {stray:?}"
    );
    let total: u64 = files.iter().map(|(_, c)| c.len() as u64).sum();
    assert!(total < 1_000_000, "fixtures are {total} bytes");
}

#[test]
fn clean_fixture_paths_exist() {
    for f in incflat_testkit::clean_fixtures() {
        assert!(f.path().is_file(), "{}", f.path().display());
    }
}
