//! The PRNG and the byte-level mutations shared by every target.

use crate::*;

/// splitmix64: small, fast, and good enough to drive mutations.
pub(crate) struct Rng(u64);

impl Rng {
    pub(crate) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `0..n` (0 when `n` is 0).
    pub(crate) fn below(&mut self, n: usize) -> usize {
        if n <= 1 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
    pub(crate) fn chance(&mut self, percent: u64) -> bool {
        self.next() % 100 < percent
    }
    pub(crate) fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
}

pub(crate) fn fnv(s: &[u8]) -> u64 {
    s.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    })
}

pub(crate) fn mix(a: u64, b: u64) -> u64 {
    let mut r = Rng(a ^ b.rotate_left(29) ^ 0x243F_6A88_85A3_08D3);
    r.next() ^ r.next()
}

/// Input `iter` of a corpus: the seeds unchanged first, then mutated seeds.
/// Returns the input and the index of the seed it was made from.
pub(crate) fn generate(c: &Corpus, base: u64, iter: u64) -> (Vec<u8>, usize) {
    let n = c.seeds.len() as u64;
    if iter < n {
        return (c.seeds[iter as usize].clone(), iter as usize);
    }
    let mut rng = Rng(mix(mix(base, fnv(c.target.name().as_bytes())), iter));
    let si = rng.below(c.seeds.len());
    let mut d = c.seeds[si].clone();
    let spread = 1 << rng.below(4);
    let rounds = 1 + rng.below(spread); // 1..=8, mostly few
    for _ in 0..rounds {
        mutate(c, &mut rng, &mut d);
        d.truncate(MAX_INPUT);
    }
    (d, si)
}

pub(crate) fn mutate(c: &Corpus, rng: &mut Rng, d: &mut Vec<u8>) {
    let t = c.target;
    match t {
        Target::Artifact => mutate_artifact(c, rng, d),
        Target::Gltf if d.starts_with(b"glTF") => mutate_glb(c, rng, d),
        Target::Gltf | Target::ConesJson => {
            let done = match rng.below(10) {
                0..=3 => mutate_json(rng, d),
                4..=6 if t == Target::Gltf => mutate_data_uri(rng, d),
                _ => false,
            };
            if !done {
                text_or_byte_op(t, rng, d, &c.seeds);
            }
        }
        Target::Ply if rng.chance(40) => {
            // Binary bodies: mutate the data after the header only.
            match find(d, b"end_header\n") {
                Some(p) if find(&d[..p], b"format ascii").is_none() => {
                    let mut body = d.split_off(p + 11);
                    byte_op(Target::Artifact, rng, &mut body, &[]);
                    d.extend_from_slice(&body);
                }
                _ => text_or_byte_op(t, rng, d, &c.seeds),
            }
        }
        _ => text_or_byte_op(t, rng, d, &c.seeds),
    }
}

pub(crate) fn text_or_byte_op(t: Target, rng: &mut Rng, d: &mut Vec<u8>, others: &[Vec<u8>]) {
    if t.is_text() && rng.chance(55) {
        text_op(t, rng, d, others);
    } else {
        byte_op(t, rng, d, others);
    }
}

pub(crate) const INTERESTING_BYTES: &[u8] = &[
    0, 0xff, b'\n', b'\r', b'-', b'+', b'.', b'e', b'E', b'0', b'1', b'2', b'3', b'4', b'9', b' ', b'\t', b'#', b'/',
    b'\\', b'"', b'{', b'}', b'[', b']', b',', b':', 0x7f, 0x80, 0xc3, 0x0b, 0x0c,
];

pub(crate) const INTERESTING_INTS: &[u64] = &[
    0,
    1,
    2,
    3,
    4,
    7,
    8,
    16,
    0x7f,
    0x80,
    0xff,
    0x100,
    0x7fff,
    0x8000,
    0xffff,
    0x1_0000,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_ffff,
    0x1_0000_0000,
    0x0800_0000,
    0x7fff_ffff_ffff_ffff,
    0x8000_0000_0000_0000,
    u64::MAX,
    u64::MAX - 1,
];

pub(crate) const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "2",
    "3",
    "4",
    "-4",
    "7",
    "8",
    "64",
    "65",
    "255",
    "256",
    "-129",
    "65535",
    "65536",
    "2147483647",
    "-2147483648",
    "2147483648",
    "4294967295",
    "4294967296",
    "134217727",
    "134217728",
    "100000000",
    "1000000000000",
    "9007199254740993",
    "9223372036854775807",
    "-9223372036854775808",
    "9223372036854775808",
    "18446744073709551615",
    "18446744073709551616",
    "99999999999999999999999999",
    "1e308",
    "1e309",
    "-1e309",
    "1e-320",
    "4.9e-324",
    "nan",
    "NaN",
    "-nan",
    "inf",
    "-inf",
    "infinity",
    "+inf",
    "",
    "-",
    ".",
    "e",
    "1e",
    "0x10",
    "1.5",
    "-0.5",
    "+1",
    "--1",
    "1..2",
    "00000000000000000001",
    "3.141592653589793",
    "6.283185307179586",
    "4.71238898038469",
    "1.5707963267948966",
    "7.853981633974483",
    "6.2831863",
    "1e-7",
];

pub(crate) const WHITESPACE: &[&str] = &[
    " ", "\t", "\r", "\r\n", "\n", "\u{b}", "\u{c}", "  ", "\u{a0}", "\u{2028}", "\u{3000}", "\u{feff}", "",
];

pub(crate) const BAD_UTF8: &[&[u8]] = &[
    &[0xff],
    &[0xc3],
    &[0xe2, 0x82],
    &[0xed, 0xa0, 0x80],
    &[0xef, 0xbb, 0xbf],
];

pub(crate) fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

pub(crate) fn insert(d: &mut Vec<u8>, at: usize, bytes: &[u8]) {
    let at = at.min(d.len());
    let tail = d.split_off(at);
    d.extend_from_slice(bytes);
    d.extend_from_slice(&tail);
}

pub(crate) fn replace(d: &mut Vec<u8>, a: usize, b: usize, bytes: &[u8]) {
    let tail = d.split_off(b);
    d.truncate(a);
    d.extend_from_slice(bytes);
    d.extend_from_slice(&tail);
}

/// A random non-empty range of `0..len` (mostly short).
pub(crate) fn range(rng: &mut Rng, len: usize) -> (usize, usize) {
    let a = rng.below(len);
    let max = (len - a).min(if rng.chance(80) { 16 } else { 4096 });
    (a, a + 1 + rng.below(max))
}

pub(crate) fn byte_op(t: Target, rng: &mut Rng, d: &mut Vec<u8>, others: &[Vec<u8>]) {
    let len = d.len();
    if len == 0 {
        let tok = rng.pick(t.dictionary());
        d.extend_from_slice(tok.as_bytes());
        return;
    }
    match rng.below(13) {
        0 => {
            let i = rng.below(len);
            d[i] ^= 1 << rng.below(8);
        }
        1 => {
            let i = rng.below(len);
            d[i] = *rng.pick(INTERESTING_BYTES);
        }
        2 => {
            let i = rng.below(len);
            d[i] = rng.next() as u8;
        }
        3 => {
            let n = 1 + rng.below(4);
            let bytes: Vec<u8> = (0..n)
                .map(|_| {
                    if rng.chance(50) {
                        *rng.pick(INTERESTING_BYTES)
                    } else {
                        rng.next() as u8
                    }
                })
                .collect();
            let at = rng.below(len + 1);
            insert(d, at, &bytes);
        }
        4 => {
            let (a, b) = range(rng, len);
            d.drain(a..b);
        }
        5 => {
            let (a, b) = range(rng, len);
            let copy = d[a..b].to_vec();
            let at = rng.below(len + 1);
            let times = if rng.chance(15) { 1 + rng.below(32) } else { 1 };
            for _ in 0..times {
                insert(d, at, &copy);
            }
        }
        6 => d.truncate(rng.below(len)),
        7 => overwrite_int(rng, d),
        8 => add_int(rng, d),
        9 if !others.is_empty() => {
            let o = rng.pick(others);
            if !o.is_empty() {
                let (a, b) = range(rng, o.len());
                let at = rng.below(len + 1);
                if rng.chance(50) {
                    insert(d, at, &o[a..b]);
                } else {
                    let end = (at + b - a).min(len);
                    replace(d, at, end, &o[a..b]);
                }
            }
        }
        10 => {
            let at = rng.below(len + 1);
            let bad = *rng.pick(BAD_UTF8);
            insert(d, at, bad);
        }
        11 => {
            let at = rng.below(len + 1);
            insert(d, at, rng.pick(t.dictionary()).as_bytes());
        }
        _ => {
            let tok = rng.pick(t.dictionary()).as_bytes();
            let at = rng.below(len);
            let end = (at + tok.len()).min(len);
            replace(d, at, end, tok);
        }
    }
}

pub(crate) fn interesting_int(rng: &mut Rng, len: usize) -> u64 {
    match rng.below(4) {
        0 => (len as u64).wrapping_add(rng.below(17) as u64).wrapping_sub(8),
        1 => rng.next(),
        _ => *rng.pick(INTERESTING_INTS),
    }
}

pub(crate) fn overwrite_int(rng: &mut Rng, d: &mut [u8]) {
    let width = *rng.pick(&[1usize, 2, 4, 8]);
    if d.len() < width {
        return;
    }
    let at = rng.below(d.len() - width + 1);
    let v = interesting_int(rng, d.len());
    let bytes = if rng.chance(75) {
        v.to_le_bytes()
    } else {
        v.to_be_bytes()
    };
    if rng.chance(75) {
        d[at..at + width].copy_from_slice(&bytes[..width]);
    } else {
        d[at..at + width].copy_from_slice(&bytes[8 - width..]);
    }
}

pub(crate) fn add_int(rng: &mut Rng, d: &mut [u8]) {
    let width = *rng.pick(&[1usize, 2, 4, 8]);
    if d.len() < width {
        return;
    }
    let at = rng.below(d.len() - width + 1);
    let mut b = [0u8; 8];
    b[..width].copy_from_slice(&d[at..at + width]);
    let delta = rng.below(33) as i64 - 16;
    let v = u64::from_le_bytes(b).wrapping_add(delta as u64);
    d[at..at + width].copy_from_slice(&v.to_le_bytes()[..width]);
}

/// The line containing byte `pos`: (start, end including its `\n`).
pub(crate) fn line_at(d: &[u8], pos: usize) -> (usize, usize) {
    let pos = pos.min(d.len().saturating_sub(1));
    let s = d[..pos].iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
    let e = d[pos..]
        .iter()
        .position(|&b| b == b'\n')
        .map_or(d.len(), |p| pos + p + 1);
    (s, e)
}

pub(crate) fn is_num(b: u8) -> bool {
    b.is_ascii_digit() || matches!(b, b'.' | b'-' | b'+' | b'e' | b'E')
}

/// A number token at or after `from` (wrapping around).
pub(crate) fn number_at(d: &[u8], from: usize) -> Option<(usize, usize)> {
    let p = d[from..]
        .iter()
        .position(u8::is_ascii_digit)
        .map(|p| p + from)
        .or_else(|| d.iter().position(u8::is_ascii_digit))?;
    let mut a = p;
    while a > 0 && is_num(d[a - 1]) {
        a -= 1;
    }
    let mut b = p;
    while b < d.len() && is_num(d[b]) {
        b += 1;
    }
    Some((a, b))
}

pub(crate) fn tweak_number(rng: &mut Rng, tok: &str) -> String {
    if let Ok(v) = tok.parse::<i64>() {
        let w = match rng.below(7) {
            0 => v.wrapping_add(1),
            1 => v.wrapping_sub(1),
            2 => v.wrapping_neg(),
            3 => v.wrapping_mul(2),
            4 => v / 2,
            5 => v.wrapping_add(1000),
            _ => v.wrapping_mul(1_000_000_007),
        };
        return w.to_string();
    }
    if let Ok(v) = tok.parse::<f64>() {
        let w = match rng.below(5) {
            0 => v * (1.0 + 1e-7),
            1 => -v,
            2 => v * 2.0,
            3 => v + std::f64::consts::FRAC_PI_2,
            _ => v * 1e300,
        };
        return format!("{w:?}");
    }
    rng.pick(NUMBERS).to_string()
}
