//! Mutations of glTF base64 buffers and GLB chunks, re-framed.

use crate::*;

pub(crate) const B64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

pub(crate) fn b64_encode(b: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(b.len().div_ceil(3) * 4);
    for c in b.chunks(3) {
        let n =
            (u32::from(c[0]) << 16) | (u32::from(*c.get(1).unwrap_or(&0)) << 8) | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            if k <= c.len() {
                out.push(B64[((n >> (18 - 6 * k)) & 63) as usize]);
            } else {
                out.push(b'=');
            }
        }
    }
    out
}

pub(crate) fn b64_decode(s: &[u8]) -> Option<Vec<u8>> {
    let mut out = Vec::new();
    let (mut acc, mut bits) = (0u32, 0u32);
    for &c in s {
        if c == b'=' {
            break;
        }
        let v = B64.iter().position(|&x| x == c)? as u32;
        acc = (acc << 6) | v;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Some(out)
}

/// Mutates the bytes of one embedded base64 buffer and encodes them again.
pub(crate) fn mutate_data_uri(rng: &mut Rng, d: &mut Vec<u8>) -> bool {
    let mut starts = Vec::new();
    let mut from = 0;
    while let Some(p) = find(&d[from..], b"base64,") {
        starts.push(from + p + 7);
        from += p + 7;
    }
    if starts.is_empty() {
        return false;
    }
    let start = *rng.pick(&starts);
    let Some(len) = d[start..].iter().position(|&b| b == b'"') else {
        return false;
    };
    let Some(mut bytes) = b64_decode(&d[start..start + len]) else {
        return false;
    };
    for _ in 0..1 + rng.below(3) {
        byte_op(Target::Artifact, rng, &mut bytes, &[]);
    }
    replace(d, start, start + len, &b64_encode(&bytes));
    true
}

pub(crate) fn u32_at(d: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(d.get(at..at.checked_add(4)?)?.try_into().ok()?))
}

pub(crate) fn u64_at(d: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(d.get(at..at.checked_add(8)?)?.try_into().ok()?))
}

/// (JSON chunk, BIN chunk) of a well-framed GLB.
pub(crate) fn parse_glb(d: &[u8]) -> Option<(Vec<u8>, Option<Vec<u8>>)> {
    let jl = u32_at(d, 12)? as usize;
    let json = d.get(20..20 + jl)?.to_vec();
    let bin = match u32_at(d, 20 + jl) {
        Some(bl) => Some(d.get(28 + jl..28 + jl + bl as usize)?.to_vec()),
        None => None,
    };
    Some((json, bin))
}

pub(crate) fn build_glb(json: &[u8], bin: Option<&[u8]>) -> Vec<u8> {
    let mut j = json.to_vec();
    while j.len() % 4 != 0 {
        j.push(b' ');
    }
    let mut body = Vec::new();
    body.extend_from_slice(&(j.len() as u32).to_le_bytes());
    body.extend_from_slice(b"JSON");
    body.extend_from_slice(&j);
    if let Some(b) = bin {
        let mut b = b.to_vec();
        while b.len() % 4 != 0 {
            b.push(0);
        }
        body.extend_from_slice(&(b.len() as u32).to_le_bytes());
        body.extend_from_slice(b"BIN\0");
        body.extend_from_slice(&b);
    }
    let mut out = b"glTF".to_vec();
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&((12 + body.len()) as u32).to_le_bytes());
    out.extend_from_slice(&body);
    out
}

pub(crate) fn mutate_glb(c: &Corpus, rng: &mut Rng, d: &mut Vec<u8>) {
    let parsed = parse_glb(d);
    match (rng.below(10), parsed) {
        (0..=3, Some((mut json, bin))) => {
            if !(rng.chance(50) && mutate_json(rng, &mut json)) {
                text_or_byte_op(Target::Gltf, rng, &mut json, &c.seeds);
            }
            *d = build_glb(&json, bin.as_deref());
        }
        (4..=6, Some((json, Some(mut bin)))) => {
            for _ in 0..1 + rng.below(3) {
                byte_op(Target::Artifact, rng, &mut bin, &[]);
            }
            *d = build_glb(&json, Some(&bin));
        }
        (7 | 8, Some((json, _))) => {
            // A header or chunk field: version, length, chunk lengths and types.
            let fields = [4usize, 8, 12, 16, 20 + json.len(), 24 + json.len()];
            let at = *rng.pick(&fields);
            if at + 4 <= d.len() {
                let old = u32_at(d, at).unwrap_or(0);
                let v = if rng.chance(50) {
                    old.wrapping_add(rng.below(17) as u32).wrapping_sub(8)
                } else {
                    interesting_int(rng, d.len()) as u32
                };
                d[at..at + 4].copy_from_slice(&v.to_le_bytes());
            }
        }
        _ => byte_op(Target::Gltf, rng, d, &c.seeds),
    }
}
