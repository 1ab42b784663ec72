//! The payload codec, behind two functions so a later switch (for example to
//! postcard) is a normal schema event signalled by the envelope's codec byte.
//!
//! Codec 1: bincode 2.0.1 through serde, `config::standard()` with fixed-width
//! integers and little-endian byte order. bincode 3.0.0 on crates.io is an
//! empty release that only emits `compile_error!`, so the version is pinned
//! with `=2.0.1` in the workspace manifest.

use serde::{de::DeserializeOwned, Serialize};

fn config() -> bincode::config::Configuration<bincode::config::LittleEndian, bincode::config::Fixint> {
    bincode::config::standard()
        .with_fixed_int_encoding()
        .with_little_endian()
}

/// Encodes a value with codec 1.
pub fn encode<T: Serialize>(value: &T) -> Result<Vec<u8>, String> {
    bincode::serde::encode_to_vec(value, config()).map_err(|e| e.to_string())
}

fn decode_with<T: DeserializeOwned, C: bincode::config::Config>(bytes: &[u8], config: C) -> Result<T, String> {
    let (value, used): (T, usize) = bincode::serde::decode_from_slice(bytes, config).map_err(|e| e.to_string())?;
    if used != bytes.len() {
        return Err(format!("{} trailing bytes after the value", bytes.len() - used));
    }
    Ok(value)
}

/// Decodes a value with codec 1; every byte must be consumed.
///
/// Lengths inside the bytes are untrusted, and bincode allocates a string's or
/// container's claimed size before reading it. The decoder therefore runs with
/// a limit on the bytes it may claim: the smallest power of two at least
/// `8 * len + 1 MiB` (in-memory sizes of the DTOs are at most a few times their
/// encoded sizes), so a small file can never make it allocate much.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, String> {
    let need = bytes.len().saturating_mul(8).saturating_add(1 << 20);
    macro_rules! with_limit {
        ($($bits:literal),*) => {
            $(
                if need <= (1usize << $bits) {
                    return decode_with(bytes, config().with_limit::<{ 1usize << $bits }>());
                }
            )*
        };
    }
    with_limit!(21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40);
    decode_with(bytes, config().with_limit::<{ 1usize << 44 }>())
}
