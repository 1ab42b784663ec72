//! Helpers of the end-to-end tests in `tests/` (the corpus test runs over
//! `../shared/meshes` when it exists; override the location with `INCFLAT_SHARED`).

use std::path::PathBuf;

/// The shared data folder (`$INCFLAT_SHARED`, or `shared/` beside the checkout),
/// if it holds `meshes/index.json`.
pub fn shared_dir() -> Option<PathBuf> {
    let p = std::env::var_os("INCFLAT_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("..")
                .join("..")
                .join("shared")
        });
    p.join("meshes").join("index.json").is_file().then_some(p)
}
