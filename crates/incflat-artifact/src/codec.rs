//! The payload codec, behind two functions so a later switch (for example to
//! postcard) is a normal schema event signalled by the envelope's codec byte.
//!
//! Codec 1: bincode 2.0.1 through serde, `config::standard()` with fixed-width
//! integers and little-endian byte order. bincode 3.0.0 on crates.io is an
//! empty release that only emits `compile_error!`, so the version is pinned
//! with `=2.0.1` in the workspace manifest.

use serde::{de::DeserializeOwned, Serialize};

fn config() -> impl bincode::config::Config {
    bincode::config::standard()
        .with_fixed_int_encoding()
        .with_little_endian()
}

/// Encodes a value with codec 1.
pub fn encode<T: Serialize>(value: &T) -> Result<Vec<u8>, String> {
    bincode::serde::encode_to_vec(value, config()).map_err(|e| e.to_string())
}

/// Decodes a value with codec 1; every byte must be consumed.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, String> {
    let (value, used): (T, usize) = bincode::serde::decode_from_slice(bytes, config()).map_err(|e| e.to_string())?;
    if used != bytes.len() {
        return Err(format!("{} trailing bytes after the value", bytes.len() - used));
    }
    Ok(value)
}
