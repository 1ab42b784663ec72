//! Line and number mutations of the text formats.

use crate::*;

pub(crate) fn text_op(t: Target, rng: &mut Rng, d: &mut Vec<u8>, others: &[Vec<u8>]) {
    let len = d.len();
    if len == 0 {
        d.extend_from_slice(rng.pick(t.dictionary()).as_bytes());
        return;
    }
    match rng.below(11) {
        0 => {
            let (a, b) = line_at(d, rng.below(len));
            let line = d[a..b].to_vec();
            let times = if rng.chance(10) { 1 + rng.below(64) } else { 1 };
            for _ in 0..times {
                insert(d, b, &line);
            }
        }
        1 => {
            let (a, b) = line_at(d, rng.below(len));
            d.drain(a..b);
        }
        2 => {
            let (a1, b1) = line_at(d, rng.below(len));
            let (a2, b2) = line_at(d, rng.below(len));
            if b1 <= a2 {
                let (l1, l2) = (d[a1..b1].to_vec(), d[a2..b2].to_vec());
                replace(d, a2, b2, &l1);
                replace(d, a1, b1, &l2);
            } else if b2 <= a1 {
                let (l1, l2) = (d[a1..b1].to_vec(), d[a2..b2].to_vec());
                replace(d, a1, b1, &l2);
                replace(d, a2, b2, &l1);
            }
        }
        3..=5 => {
            if let Some((a, b)) = number_at(d, rng.below(len)) {
                let new = if rng.chance(65) {
                    rng.pick(NUMBERS).to_string()
                } else {
                    tweak_number(rng, &String::from_utf8_lossy(&d[a..b]))
                };
                replace(d, a, b, new.as_bytes());
            }
        }
        6 => {
            let o = rng.pick(others);
            if !o.is_empty() {
                let (a, b) = line_at(o, rng.below(o.len()));
                let (_, at) = line_at(d, rng.below(len));
                insert(d, at, &o[a..b]);
            }
        }
        7 => {
            let from = rng.below(len);
            let ws = d[from..]
                .iter()
                .position(u8::is_ascii_whitespace)
                .map(|p| p + from)
                .or_else(|| d.iter().position(u8::is_ascii_whitespace));
            let new = rng.pick(WHITESPACE).as_bytes();
            match ws {
                Some(p) => replace(d, p, p + 1, new),
                None => insert(d, 0, new),
            }
        }
        8 => {
            let (a, _) = line_at(d, rng.below(len));
            insert(d, a, rng.pick(t.dictionary()).as_bytes());
        }
        9 => {
            // Replace one whitespace-separated token by another of the file.
            let tok = |d: &[u8], p: usize| -> (usize, usize) {
                let mut a = p;
                while a > 0 && !d[a - 1].is_ascii_whitespace() {
                    a -= 1;
                }
                let mut b = p;
                while b < d.len() && !d[b].is_ascii_whitespace() {
                    b += 1;
                }
                (a, b)
            };
            let (a1, b1) = tok(d, rng.below(len));
            let (a2, b2) = tok(d, rng.below(len));
            let src = d[a2..b2].to_vec();
            replace(d, a1, b1, &src);
        }
        _ => {
            // Drop the final newline, or add blank lines at the end.
            if d.last() == Some(&b'\n') && rng.chance(50) {
                d.pop();
            } else {
                let n = 1 + rng.below(3);
                d.extend(std::iter::repeat_n(b'\n', n));
            }
        }
    }
}
