//! Target `artifact`: the envelope and every payload decoder; and re-framing mutated artifacts with a valid checksum.

use crate::*;

pub(crate) fn artifact_target(input: &[u8]) -> Outcome {
    match incflat_artifact::read_envelope(input) {
        Ok(env) => black_box(env.kind.as_str()),
        Err(e) => black_box(e.to_string()),
    };
    let mut accepted = false;
    match incflat_artifact::decode::<Mesh>(input) {
        Ok(a) => {
            accepted = true;
            black_box(a.payload.summary());
            if let Err(e) = mesh_io::from_artifact(&a.payload) {
                black_box(e.to_string());
            }
        }
        Err(e) => {
            black_box(e.to_string());
        }
    }
    accepted |= decode_kind::<Geometry>(input);
    accepted |= decode_kind::<Candidates>(input);
    accepted |= decode_kind::<Cones>(input);
    accepted |= decode_kind::<Field>(input);
    accepted |= decode_kind::<Param>(input);
    if accepted {
        Outcome::Accepted
    } else {
        Outcome::Rejected
    }
}

pub(crate) fn decode_kind<P: Payload + Summary>(input: &[u8]) -> bool {
    match incflat_artifact::decode::<P>(input) {
        Ok(a) => {
            black_box(a.payload.summary());
            true
        }
        Err(e) => {
            black_box(e.to_string());
            false
        }
    }
}

/// The three framed parts of an artifact: fixed header, provenance, payload.
pub(crate) struct ArtParts {
    pub(crate) head: Vec<u8>,
    pub(crate) prov: Vec<u8>,
    pub(crate) body: Vec<u8>,
}

pub(crate) fn parse_art(d: &[u8]) -> Option<ArtParts> {
    let pl = usize::try_from(u64_at(d, 16)?).ok()?;
    let prov = d.get(24..24usize.checked_add(pl)?)?.to_vec();
    let bl = usize::try_from(u64_at(d, 24 + pl)?).ok()?;
    let body = d.get(32 + pl..(32 + pl).checked_add(bl)?)?.to_vec();
    Some(ArtParts {
        head: d[..16].to_vec(),
        prov,
        body,
    })
}

pub(crate) fn build_art(p: &ArtParts) -> Vec<u8> {
    let mut out = p.head.clone();
    out.extend_from_slice(&(p.prov.len() as u64).to_le_bytes());
    out.extend_from_slice(&p.prov);
    out.extend_from_slice(&(p.body.len() as u64).to_le_bytes());
    out.extend_from_slice(&p.body);
    let sum = incflat_artifact::sha256(&out);
    out.extend_from_slice(&sum);
    out
}

/// Writes a valid checksum where the (possibly mutated) length fields put it.
pub(crate) fn fix_checksum(d: &mut [u8]) {
    let Some(pl) = u64_at(d, 16).and_then(|x| usize::try_from(x).ok()) else {
        return;
    };
    let Some(bl) = 24usize
        .checked_add(pl)
        .and_then(|at| u64_at(d, at))
        .and_then(|x| usize::try_from(x).ok())
    else {
        return;
    };
    let Some(at) = pl.checked_add(bl).and_then(|x| x.checked_add(32)) else {
        return;
    };
    if at.checked_add(32).is_some_and(|end| end <= d.len()) {
        let sum = incflat_artifact::sha256(&d[..at]);
        d[at..at + 32].copy_from_slice(&sum);
    }
}

/// Sets a u64 that looks like a bincode length (1..=len) to an interesting value.
pub(crate) fn tweak_length_field(rng: &mut Rng, d: &mut [u8]) {
    if d.len() < 8 {
        return;
    }
    let mut cands = Vec::new();
    for _ in 0..64 {
        let at = rng.below(d.len() - 7);
        let v = u64_at(d, at).unwrap();
        if (1..=d.len() as u64).contains(&v) {
            cands.push((at, v));
        }
    }
    let (at, v) = if cands.is_empty() {
        (rng.below(d.len() - 7), 0)
    } else {
        *rng.pick(&cands)
    };
    let new = match rng.below(8) {
        0 => 0,
        1 => v.wrapping_sub(1),
        2 => v + 1,
        3 => v.wrapping_mul(2),
        4 => v + 1000,
        5 => u64::MAX,
        6 => 1 << 32,
        _ => *rng.pick(INTERESTING_INTS),
    };
    d[at..at + 8].copy_from_slice(&new.to_le_bytes());
}

pub(crate) const KINDS: &[&[u8; 4]] = &[b"MESH", b"GEOM", b"CAND", b"CONE", b"XFLD", b"PARM", b"\0\0\0\0"];

pub(crate) fn mutate_artifact(c: &Corpus, rng: &mut Rng, d: &mut Vec<u8>) {
    let Some(mut p) = parse_art(d) else {
        byte_op(Target::Artifact, rng, d, &c.seeds);
        return;
    };
    match rng.below(20) {
        0..=8 => {
            if rng.chance(40) {
                tweak_length_field(rng, &mut p.body);
            } else {
                byte_op(Target::Artifact, rng, &mut p.body, &[]);
            }
            *d = build_art(&p);
        }
        9 | 10 => {
            if rng.chance(40) {
                tweak_length_field(rng, &mut p.prov);
            } else {
                byte_op(Target::Artifact, rng, &mut p.prov, &[]);
            }
            *d = build_art(&p);
        }
        11 | 12 => {
            match rng.below(5) {
                0 | 1 => p.head[6..10].copy_from_slice(*rng.pick(KINDS)),
                2 => {
                    let s = *rng.pick(&[0u16, 1, 2, 0xffff]);
                    p.head[10..12].copy_from_slice(&s.to_le_bytes());
                }
                3 => p.head[12] = *rng.pick(&[0u8, 1, 2, 0xff]),
                _ => {
                    let i = *rng.pick(&[4usize, 5, 13, 14, 15]);
                    p.head[i] = *rng.pick(&[0u8, 1, 2, 0xff]);
                }
            }
            *d = build_art(&p);
        }
        13 => {
            // Another artifact's payload (often of another kind) under this header.
            let other: &Vec<u8> = rng.pick(&c.seeds);
            if let Some(q) = parse_art(other) {
                if rng.chance(50) {
                    p.body = q.body;
                } else {
                    p.prov = q.prov;
                }
            }
            *d = build_art(&p);
        }
        14 | 15 => {
            let mut out = build_art(&p);
            let at = if rng.chance(50) { 16 } else { 24 + p.prov.len() };
            let old = u64_at(&out, at).unwrap();
            let v = if rng.chance(50) {
                old.wrapping_add(rng.below(17) as u64).wrapping_sub(8)
            } else {
                interesting_int(rng, out.len())
            };
            out[at..at + 8].copy_from_slice(&v.to_le_bytes());
            fix_checksum(&mut out);
            *d = out;
        }
        16 | 17 => {
            byte_op(Target::Artifact, rng, d, &c.seeds);
            fix_checksum(d);
        }
        _ => byte_op(Target::Artifact, rng, d, &c.seeds),
    }
}
