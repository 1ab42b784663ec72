//! The seed corpus: committed fixtures, hand-made seeds and regression inputs.

use crate::*;

pub(crate) fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

pub(crate) fn rel(p: &Path) -> String {
    p.strip_prefix(root()).unwrap_or(p).display().to_string()
}

/// Files of a folder (sorted; hidden files and Markdown skipped), filtered by extension.
pub(crate) fn files_in(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy();
            !name.starts_with('.') && !name.ends_with(".md")
        })
        .filter(|p| ext.is_empty() || p.extension().is_some_and(|e| e == ext))
        .collect();
    v.sort();
    v
}

pub(crate) fn is_pending(p: &Path) -> bool {
    p.extension().is_some_and(|e| e == "pending")
}

pub(crate) fn crash_files(t: Target) -> Vec<PathBuf> {
    files_in(&root().join("fixtures/fuzz/crashes").join(t.name()), "")
}

pub(crate) fn seed_files(t: Target) -> Vec<PathBuf> {
    let mut v = Vec::new();
    for (dir, ext) in t.fixture_seeds() {
        v.extend(files_in(&root().join(dir), ext));
    }
    v.extend(files_in(&root().join("fixtures/fuzz/seeds").join(t.name()), ""));
    v.extend(crash_files(t).into_iter().filter(|p| !is_pending(p)));
    v
}

pub(crate) struct Corpus {
    pub(crate) target: Target,
    pub(crate) names: Vec<String>,
    pub(crate) seeds: Vec<Vec<u8>>,
}

impl Corpus {
    pub(crate) fn load(target: Target) -> Corpus {
        let files = seed_files(target);
        assert!(!files.is_empty(), "no seeds for target {}", target.name());
        let seeds = files
            .iter()
            .map(|p| {
                let mut b = std::fs::read(p).unwrap();
                b.truncate(MAX_INPUT);
                b
            })
            .collect();
        Corpus {
            target,
            names: files.iter().map(|p| rel(p)).collect(),
            seeds,
        }
    }
}
