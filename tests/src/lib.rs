//! End-to-end tests of the incflat pipeline live in `tests/`; this library is
//! empty. The corpus test runs over `../shared/meshes` when it exists
//! (override the location with `INCFLAT_SHARED`).
