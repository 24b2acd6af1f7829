//! Seeded mutations: of bytes (bit flips, spans, truncation, the u32 values that break headers), of
//! text lines and numbers, and of JSON structure (indices out of range, wrong types, deleted keys,
//! node cycles, huge and non-finite transforms). Each returns what it did, so a failing case says.

use rand::{Rng, seq::IndexedRandom};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

const WEIRD_U32: [u32; 7] = [0, 1, 0x7fff_ffff, 0xffff_ffff, 0x8000_0000, 12, 0x4654_6c67];
const WEIRD_NUMBERS: [&str; 12] =
    ["nan", "inf", "-inf", "1e30", "-1e30", "0", "-1", "99999999999", "", "x", "1e-40", "2147483648"];

pub fn bytes(rng: &mut ChaCha8Rng, data: &[u8]) -> (Vec<u8>, String) {
    let mut out = data.to_vec();
    if out.is_empty() {
        return (vec![rng.random()], "one random byte".into());
    }
    let at = rng.random_range(0..out.len());
    let span = rng.random_range(1..=64.min(out.len() - at));
    let what = match rng.random_range(0..7) {
        0 => {
            let flips = rng.random_range(1..=8);
            for _ in 0..flips {
                let i = rng.random_range(0..out.len());
                out[i] ^= 1 << rng.random_range(0..8);
            }
            format!("{flips} bit flips")
        }
        1 => {
            let fill = *[0u8, 0xff, rng.random()].choose(rng).expect("non-empty");
            out[at..at + span].fill(fill);
            format!("{span} bytes at {at} set to {fill:#x}")
        }
        2 => {
            out.truncate(at);
            format!("truncated to {at} bytes")
        }
        3 => {
            out.drain(at..at + span);
            format!("{span} bytes at {at} deleted")
        }
        4 => {
            let copy = out[at..at + span].to_vec();
            let to = rng.random_range(0..=out.len());
            out.splice(to..to, copy);
            format!("{span} bytes at {at} copied to {to}")
        }
        5 => {
            let noise: Vec<u8> = (0..span).map(|_| rng.random()).collect();
            out.splice(at..at, noise);
            format!("{span} random bytes inserted at {at}")
        }
        _ => {
            let at = (at / 4 * 4).min(out.len().saturating_sub(4));
            let v = *WEIRD_U32.choose(rng).expect("non-empty");
            let end = (at + 4).min(out.len());
            out[at..end].copy_from_slice(&v.to_le_bytes()[..end - at]);
            format!("u32 at {at} set to {v:#x}")
        }
    };
    (out, what)
}

pub fn text(rng: &mut ChaCha8Rng, text: &str) -> (String, String) {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    if lines.is_empty() {
        return ("x".into(), "one character".into());
    }
    let i = rng.random_range(0..lines.len());
    let what = match rng.random_range(0..6) {
        0 => {
            lines.remove(i);
            format!("line {i} deleted")
        }
        1 => {
            let l = lines[i].clone();
            let to = rng.random_range(0..=lines.len());
            lines.insert(to, l);
            format!("line {i} copied to {to}")
        }
        2 => {
            let j = rng.random_range(0..lines.len());
            lines.swap(i, j);
            format!("lines {i} and {j} swapped")
        }
        3 => {
            let cut = rng.random_range(0..=lines[i].len());
            let cut = (0..=cut).rev().find(|&c| lines[i].is_char_boundary(c)).unwrap_or(0);
            lines[i].truncate(cut);
            lines.truncate(i + 1);
            format!("text cut in line {i} at {cut}")
        }
        _ => {
            let mut words: Vec<String> = lines[i].split(' ').map(str::to_string).collect();
            let w = rng.random_range(0..words.len());
            let weird = *WEIRD_NUMBERS.choose(rng).expect("non-empty");
            words[w] = weird.to_string();
            lines[i] = words.join(" ");
            format!("word {w} of line {i} set to '{weird}'")
        }
    };
    (lines.join("\n"), what)
}

/// Every path in `v`, as a list of keys and indices.
fn paths(v: &Value, at: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    out.push(at.clone());
    match v {
        Value::Object(m) => m.iter().for_each(|(k, c)| {
            at.push(Step::Key(k.clone()));
            paths(c, at, out);
            at.pop();
        }),
        Value::Array(a) => a.iter().enumerate().for_each(|(i, c)| {
            at.push(Step::Index(i));
            paths(c, at, out);
            at.pop();
        }),
        _ => {}
    }
}

#[derive(Clone, Debug)]
enum Step {
    Key(String),
    Index(usize),
}

fn get_mut<'a>(v: &'a mut Value, path: &[Step]) -> &'a mut Value {
    path.iter().fold(v, |v, s| match s {
        Step::Key(k) => &mut v[k.as_str()],
        Step::Index(i) => &mut v[*i],
    })
}

pub fn json(rng: &mut ChaCha8Rng, value: &Value) -> (Value, String) {
    let mut out = value.clone();
    let mut all = Vec::new();
    paths(&out, &mut Vec::new(), &mut all);
    let path = all.choose(rng).expect("the root is a path").clone();
    let other = get_mut(&mut out, all.choose(rng).expect("non-empty")).clone();
    let target = get_mut(&mut out, &path);
    let what = match rng.random_range(0..5) {
        0 | 1 => {
            let weird = [
                json!(-1),
                json!(0),
                json!(1),
                json!(7),
                json!(4_294_967_295u64),
                json!(1e39),
                json!(-1e39),
                json!(0.5),
                json!(1e9),
                Value::Null,
                json!("x"),
                json!([]),
                json!({}),
                json!(true),
            ];
            *target = weird.choose(rng).expect("non-empty").clone();
            format!("{path:?} set to {target}")
        }
        2 => {
            *target = other;
            format!("{path:?} replaced by another value")
        }
        3 => match target {
            Value::Array(a) if !a.is_empty() => {
                let i = rng.random_range(0..a.len());
                if rng.random_bool(0.5) {
                    a.remove(i);
                    format!("{path:?}[{i}] deleted")
                } else {
                    let c = a[i].clone();
                    a.push(c);
                    format!("{path:?}[{i}] duplicated")
                }
            }
            Value::Object(m) if !m.is_empty() => {
                let k = m.keys().nth(rng.random_range(0..m.len())).expect("in range").clone();
                m.remove(&k);
                format!("{path:?}.{k} deleted")
            }
            _ => {
                *target = Value::Null;
                format!("{path:?} set to null")
            }
        },
        _ => {
            if let Some(n) = target.as_f64() {
                let v = [n + 1.0, n - 1.0, n * 1e6, -n, n * 1.5];
                *target = json!(*v.choose(rng).expect("non-empty"));
            } else {
                *target = json!(rng.random_range(-2..10));
            }
            format!("{path:?} nudged to {target}")
        }
    };
    (out, what)
}

/// glTF-specific damage a generic mutation rarely makes: a child that is an ancestor, a node under two
/// parents, a huge or non-finite transform, an accessor index past the end.
pub fn gltf(rng: &mut ChaCha8Rng, doc: &Value) -> (Value, String) {
    let mut out = doc.clone();
    let nodes = out["nodes"].as_array().map_or(0, Vec::len);
    let accessors = out["accessors"].as_array().map_or(0, Vec::len);
    if nodes == 0 {
        return json(rng, doc);
    }
    let i = rng.random_range(0..nodes);
    let node = &mut out["nodes"][i];
    let what = match rng.random_range(0..6) {
        0 => {
            let j = rng.random_range(0..nodes);
            push_child(node, j);
            format!("node {i} gets node {j} as a child")
        }
        1 => {
            let chain = rng.random_range(2..6).min(nodes);
            for k in 0..chain {
                push_child(&mut out["nodes"][(i + k) % nodes], (i + k + 1) % nodes);
            }
            format!("a cycle of {chain} nodes from node {i}")
        }
        2 => {
            let s = *[1e30, 1e39, -1e39, 0.0, 1e-30].choose(rng).expect("non-empty");
            node["scale"] = json!([s, s, s]);
            format!("node {i} scaled by {s}")
        }
        3 => {
            let v = *[1e39, -1e39, 1e20].choose(rng).expect("non-empty");
            let mut m = vec![json!(0.0); 16];
            m[0] = json!(v);
            m[5] = json!(1.0);
            m[10] = json!(1.0);
            m[15] = json!(1.0);
            node["matrix"] = Value::Array(m);
            format!("node {i} gets a matrix with {v}")
        }
        4 => {
            let bad = accessors + rng.random_range(0..3);
            let meshes = out["meshes"].as_array().map_or(0, Vec::len);
            if meshes == 0 {
                return json(rng, doc);
            }
            let m = rng.random_range(0..meshes);
            let attr = *["POSITION", "NORMAL", "TEXCOORD_0"].choose(rng).expect("non-empty");
            out["meshes"][m]["primitives"][0]["attributes"][attr] = json!(bad);
            format!("mesh {m} primitive 0 {attr} -> accessor {bad}")
        }
        _ => {
            let scenes = out["scenes"].as_array().map_or(0, Vec::len);
            if scenes == 0 {
                return json(rng, doc);
            }
            out["scenes"][0]["nodes"] = json!([nodes + 3]);
            format!("scene 0 names node {}", nodes + 3)
        }
    };
    (out, what)
}

fn push_child(node: &mut Value, child: usize) {
    match node["children"].as_array_mut() {
        Some(c) => c.push(json!(child)),
        None => node["children"] = json!([child]),
    }
}

/// A GLB's JSON and binary chunks, and back.
pub fn split_glb(glb: &[u8]) -> (Value, Vec<u8>) {
    let len = u32::from_le_bytes(glb[12..16].try_into().expect("4 bytes")) as usize;
    let doc = serde_json::from_slice(&glb[20..20 + len]).expect("the seed's JSON chunk");
    let bin = glb.get(20 + len + 8..).map(<[u8]>::to_vec).unwrap_or_default();
    (doc, bin)
}

pub fn join_glb(doc: &Value, bin: &[u8]) -> Vec<u8> {
    let mut json = serde_json::to_vec(doc).expect("serialise");
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    out
}
