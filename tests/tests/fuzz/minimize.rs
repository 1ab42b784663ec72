//! Delta-debugging minimization of a failing input.

use crate::*;

/// Delta debugging: removes chunks of lines, then of bytes, while `fails` holds.
pub(crate) fn minimize(
    input: &[u8],
    fails: &mut dyn FnMut(&[u8]) -> bool,
    max_tests: usize,
    max_time: Duration,
) -> Vec<u8> {
    let t0 = Instant::now();
    let mut tests = 0usize;
    let mut cur = input.to_vec();
    for by_lines in [true, false] {
        let mut units: Vec<Vec<u8>> = if by_lines {
            cur.split_inclusive(|&b| b == b'\n').map(<[u8]>::to_vec).collect()
        } else {
            cur.iter().map(|&b| vec![b]).collect()
        };
        let mut n = 2usize;
        while units.len() >= 2 && tests < max_tests && t0.elapsed() < max_time {
            let chunk = units.len().div_ceil(n);
            let mut reduced = false;
            let mut start = 0;
            while start < units.len() && tests < max_tests && t0.elapsed() < max_time {
                let end = (start + chunk).min(units.len());
                let cand: Vec<u8> = units[..start].iter().chain(&units[end..]).flatten().copied().collect();
                tests += 1;
                if fails(&cand) {
                    units.drain(start..end);
                    reduced = true;
                    n = (n - 1).max(2);
                    break;
                }
                start = end;
            }
            if !reduced {
                if n >= units.len() {
                    break;
                }
                n = (n * 2).min(units.len());
            }
        }
        cur = units.concat();
    }
    // Simplify what is left: bytes to '0' or ' ' where that keeps the failure.
    let mut i = 0;
    while i < cur.len() && tests < max_tests && t0.elapsed() < max_time {
        for b in [b'0', b' '] {
            if cur[i] != b && cur[i] != b'\n' && cur[i].is_ascii_graphic() && !cur[i].is_ascii_digit() {
                let mut cand = cur.clone();
                cand[i] = b;
                tests += 1;
                if fails(&cand) {
                    cur = cand;
                    break;
                }
            }
        }
        i += 1;
    }
    cur
}

/// [`minimize`], part by part for framed formats (artifacts, GLB), so that the
/// checksum and lengths stay valid while the parts shrink.
pub(crate) fn minimize_input(
    t: Target,
    input: &[u8],
    fails: &mut dyn FnMut(&[u8]) -> bool,
    max_tests: usize,
    max_time: Duration,
) -> Vec<u8> {
    let t0 = Instant::now();
    let half = max_tests / 2;
    if t == Target::Artifact {
        if let Some(mut p) = parse_art(input) {
            let (head, body) = (p.head.clone(), p.body.clone());
            p.prov = minimize(
                &p.prov,
                &mut |c: &[u8]| {
                    fails(&build_art(&ArtParts {
                        head: head.clone(),
                        prov: c.to_vec(),
                        body: body.clone(),
                    }))
                },
                half / 2,
                max_time / 4,
            );
            let prov = p.prov.clone();
            p.body = minimize(
                &p.body,
                &mut |c: &[u8]| {
                    fails(&build_art(&ArtParts {
                        head: head.clone(),
                        prov: prov.clone(),
                        body: c.to_vec(),
                    }))
                },
                half / 2,
                max_time / 4,
            );
            let framed = build_art(&p);
            if fails(&framed) {
                return framed;
            }
        }
    }
    if t == Target::Gltf && input.starts_with(b"glTF") {
        if let Some((json, bin)) = parse_glb(input) {
            let json = minimize(
                &json,
                &mut |c: &[u8]| fails(&build_glb(c, bin.as_deref())),
                half / 2,
                max_time / 4,
            );
            let bin = bin.map(|b| {
                minimize(
                    &b,
                    &mut |c: &[u8]| fails(&build_glb(&json, Some(c))),
                    half / 2,
                    max_time / 4,
                )
            });
            let framed = build_glb(&json, bin.as_deref());
            if fails(&framed) {
                return framed;
            }
        }
    }
    minimize(input, fails, max_tests / 2, max_time.saturating_sub(t0.elapsed()))
}
