//! Edits of parsed JSON trees (glTF, JSON cones).

use crate::*;

pub(crate) const JSON_KEYS: &[&str] = &[
    "bufferView",
    "byteOffset",
    "byteStride",
    "byteLength",
    "count",
    "mode",
    "indices",
    "sparse",
    "normalized",
    "componentType",
    "type",
    "children",
    "mesh",
    "matrix",
    "translation",
    "rotation",
    "scale",
    "scene",
    "nodes",
    "uri",
    "buffer",
    "min",
    "max",
    "POSITION",
    "format",
    "version",
    "cones",
    "mesh",
    "n_vertices",
    "n_faces",
    "index_base",
    "convention",
    "comment",
    "extra",
];

pub(crate) fn json_number(rng: &mut Rng) -> Value {
    match rng.below(4) {
        0 => Value::from(rng.below(8) as u64),
        1 => Value::from(*rng.pick(&[
            -1i64,
            -2,
            255,
            256,
            65535,
            65536,
            5120,
            5121,
            5122,
            5123,
            5125,
            5126,
            34962,
            34963,
            i64::from(i32::MAX),
            i64::from(u32::MAX),
            1 << 32,
            (1 << 27) - 1,
            1 << 27,
            100_000_000,
            i64::MAX,
            i64::MIN,
        ])),
        2 => Value::from(*rng.pick(INTERESTING_INTS)),
        _ => serde_json::Number::from_f64(*rng.pick(&[0.5, -0.0, 1e300, -1e-300, 3.5, 1e19, std::f64::consts::TAU]))
            .map_or(Value::Null, Value::Number),
    }
}

pub(crate) fn interesting_json(rng: &mut Rng, cur: &Value) -> Value {
    match (rng.below(4), cur) {
        (0, Value::Number(n)) => match n.as_i64() {
            Some(x) => Value::from(x.wrapping_add(rng.below(5) as i64 - 2)),
            None => json_number(rng),
        },
        (0, Value::String(s)) => {
            let cut = rng.below(s.len() + 1);
            Value::String(s.get(..cut).unwrap_or("").to_string())
        }
        (0, Value::Array(_)) => Value::Array(Vec::new()),
        (0, Value::Object(_)) => Value::Object(serde_json::Map::new()),
        (1, _) => json_number(rng),
        _ => match rng.below(12) {
            0 => Value::Null,
            1 => Value::Bool(true),
            2 => Value::String(String::new()),
            3 => Value::Array(Vec::new()),
            4 => Value::Object(serde_json::Map::new()),
            5 => serde_json::json!([0]),
            6 => serde_json::json!([0, 1, 2]),
            7 => Value::String((*rng.pick(&["POSITION", "VEC3", "SCALAR", "MAT4", "incflat-cones", "input"])).into()),
            8 => Value::String("data:application/octet-stream;base64,AAAA".into()),
            _ => json_number(rng),
        },
    }
}

pub(crate) fn json_pointers(v: &Value, at: String, out: &mut Vec<String>) {
    if out.len() >= 4096 {
        return;
    }
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                json_pointers(x, format!("{at}/{}", k.replace('~', "~0").replace('/', "~1")), out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                json_pointers(x, format!("{at}/{i}"), out);
            }
        }
        _ => {}
    }
    out.push(at);
}

/// Edits the parsed JSON tree; false when `d` is not JSON.
pub(crate) fn mutate_json(rng: &mut Rng, d: &mut Vec<u8>) -> bool {
    let Ok(mut v) = serde_json::from_slice::<Value>(d) else {
        return false;
    };
    let mut ptrs = Vec::new();
    json_pointers(&v, String::new(), &mut ptrs);
    let p = rng.pick(&ptrs).clone();
    let parent_key = p
        .rsplit_once('/')
        .map(|(a, k)| (a.to_string(), k.replace("~1", "/").replace("~0", "~")));
    match rng.below(6) {
        0 => {
            if let Some((parent, key)) = &parent_key {
                match v.pointer_mut(parent) {
                    Some(Value::Object(m)) => {
                        m.remove(key);
                    }
                    Some(Value::Array(a)) => {
                        if let Some(i) = key.parse::<usize>().ok().filter(|&i| i < a.len()) {
                            a.remove(i);
                        }
                    }
                    _ => {}
                }
            }
        }
        1 => {
            if let Some((parent, key)) = &parent_key {
                if let Some(Value::Array(a)) = v.pointer_mut(parent) {
                    if let Some(i) = key.parse::<usize>().ok().filter(|&i| i < a.len()) {
                        let x = a[i].clone();
                        a.insert(i, x);
                    }
                }
            }
        }
        2 | 3 => {
            if let Some(slot) = v.pointer_mut(&p) {
                *slot = interesting_json(rng, slot);
            }
        }
        4 => {
            if let Some(slot) = v.pointer_mut(&p) {
                match slot {
                    Value::Object(m) => {
                        let key = rng.pick(JSON_KEYS).to_string();
                        let val = interesting_json(rng, &Value::Null);
                        m.insert(key, val);
                    }
                    Value::Array(a) => {
                        let x = a.first().cloned().unwrap_or(Value::Null);
                        a.push(x);
                    }
                    other => *other = interesting_json(rng, other),
                }
            }
        }
        _ => {
            let q = rng.pick(&ptrs).clone();
            if let Some(src) = v.pointer(&q).cloned() {
                if let Some(slot) = v.pointer_mut(&p) {
                    *slot = src;
                }
            }
        }
    }
    *d = if rng.chance(50) {
        serde_json::to_vec(&v)
    } else {
        serde_json::to_vec_pretty(&v)
    }
    .unwrap_or_default();
    true
}
