//! The configs that ship are the ones tested: every file in `config/` parses
//! as its stage's config, and equals the code's `Default` except for the
//! fields its comment `# differs from the default on purpose: a, b` names
//! (exactly those). The code's defaults are what the library tests and the
//! Rust API use; the files are what `make` passes and what every artifact's
//! provenance records.

#![allow(clippy::unwrap_used)] // a test: panics are failures

use std::collections::BTreeSet;
use std::path::PathBuf;

use serde::{de::DeserializeOwned, Serialize};

fn config_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config")
}

/// The fields in which `text` (parsed as `C`) differs from `C::default()`.
fn differences<C: DeserializeOwned + Serialize + Default>(text: &str) -> BTreeSet<String> {
    let parsed: C = toml::from_str(text).unwrap();
    let (a, b) = (
        serde_json::to_value(&parsed).unwrap(),
        serde_json::to_value(C::default()).unwrap(),
    );
    let (a, b) = (a.as_object().unwrap(), b.as_object().unwrap());
    // A field serialized only away from its default (`unfold_rounds`) is
    // missing from the default's object: it differs where it is present.
    assert!(b.keys().all(|k| a.contains_key(k)), "{a:?} lacks a field of {b:?}");
    a.iter()
        .filter(|(k, v)| b.get(*k) != Some(*v))
        .map(|(k, _)| k.clone())
        .collect()
}

/// The fields a file says it changes on purpose.
fn declared(text: &str) -> BTreeSet<String> {
    const TAG: &str = "# differs from the default on purpose:";
    text.lines()
        .filter_map(|l| l.trim().strip_prefix(TAG))
        .flat_map(|rest| rest.split(',').map(|f| f.trim().to_string()))
        .filter(|f| !f.is_empty())
        .collect()
}

fn check<C: DeserializeOwned + Serialize + Default>(file: &str) {
    let text = std::fs::read_to_string(config_dir().join(file)).unwrap();
    assert_eq!(
        differences::<C>(&text),
        declared(&text),
        "config/{file}: the fields that differ from the code's Default must be exactly those its comment names"
    );
}

#[test]
fn every_shipped_config_equals_the_default_or_says_why() {
    let mut seen = BTreeSet::new();
    for (file, check) in [
        ("cone-flatten.toml", check::<cone_flatten::FlattenConfig> as fn(&str)),
        ("cone-round.toml", check::<cone_round::RoundConfig>),
        ("arap-global.toml", check::<arap_global::ArapConfig>),
        ("arap-global-unguarded.toml", check::<arap_global::ArapConfig>),
        ("integer-grid.toml", check::<integer_grid::GridConfig>),
    ] {
        check(file);
        seen.insert(file.to_string());
    }
    // A new file in config/ must be added above.
    let files: BTreeSet<String> = std::fs::read_dir(config_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    assert_eq!(files, seen, "every file in config/ is checked");
}

/// The check can fail: a changed value is found, and only the named fields are excused.
#[test]
fn a_changed_field_is_found() {
    let text = "tolerance = 1e-3\n";
    assert_eq!(
        differences::<arap_global::ArapConfig>(text),
        BTreeSet::from(["tolerance".to_string()])
    );
    assert!(declared(text).is_empty());
    assert_eq!(
        declared("# differs from the default on purpose: a, b\n"),
        BTreeSet::from(["a".to_string(), "b".to_string()])
    );
}
