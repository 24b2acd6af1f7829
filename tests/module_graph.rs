//! The layering of `src/` (DESIGN.md, "Who may call whom"), checked on the source text:
//! - no cycle between top-level modules in non-test code;
//! - egui, eframe, egui_wgpu and winit only in `app/`, `render/viewport.rs` and the entry points.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The code of a file without comments and without its `#[cfg(test)]` modules.
fn code(text: &str) -> String {
    let text = match text.find("#[cfg(test)]\nmod tests") {
        Some(i) => &text[..i],
        None => text,
    };
    text.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n")
}

/// The top-level modules `code` names: `crate::x` paths, also inside `use crate::{x::.., y}`.
fn crate_refs(code: &str, tops: &BTreeSet<String>) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let ident = |s: &str| s.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect::<String>();
    for (i, _) in code.match_indices("crate::") {
        let rest = &code[i + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            // A use group: the first identifier after `{` and after every top-level comma.
            let (mut depth, mut start) = (0usize, true);
            for (k, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => start = true,
                    c if start && !c.is_whitespace() => {
                        out.insert(ident(&group[k..]));
                        start = false;
                    }
                    _ => {}
                }
            }
        } else {
            out.insert(ident(rest));
        }
    }
    out.retain(|m| tops.contains(m));
    out
}

fn top_of(file: &Path) -> String {
    let rel = file.strip_prefix(src()).unwrap();
    let first = rel.components().next().unwrap().as_os_str().to_string_lossy().into_owned();
    first.trim_end_matches(".rs").to_string()
}

fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let lib = std::fs::read_to_string(src().join("lib.rs")).unwrap();
    let tops: BTreeSet<String> = lib
        .lines()
        .filter_map(|l| l.trim().trim_start_matches("pub ").strip_prefix("mod "))
        .map(|m| m.trim_end_matches(';').to_string())
        .collect();
    assert!(tops.contains("synth") && tops.contains("app"), "modules of lib.rs: {tops:?}");
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let mut g: BTreeMap<String, BTreeSet<String>> = tops.iter().map(|t| (t.clone(), BTreeSet::new())).collect();
    for f in files {
        let top = top_of(&f);
        if !tops.contains(&top) {
            continue;
        }
        let refs = crate_refs(&code(&std::fs::read_to_string(&f).unwrap()), &tops);
        g.get_mut(&top).unwrap().extend(refs.into_iter().filter(|r| *r != top));
    }
    g
}

/// A cycle through `from`, if there is one (depth-first search of the paths back to it).
fn cycle(g: &BTreeMap<String, BTreeSet<String>>, from: &str) -> Option<Vec<String>> {
    let mut stack = vec![(from.to_string(), vec![from.to_string()])];
    let mut seen = BTreeSet::new();
    while let Some((node, path)) = stack.pop() {
        for next in &g[&node] {
            if next == from {
                return Some([path.clone(), vec![from.to_string()]].concat());
            }
            if seen.insert(next.clone()) {
                stack.push((next.clone(), [path.clone(), vec![next.clone()]].concat()));
            }
        }
    }
    None
}

#[test]
fn no_cycle_between_top_level_modules() {
    let g = graph();
    let cycles: Vec<String> = g.keys().filter_map(|m| cycle(&g, m)).map(|c| c.join(" -> ")).collect();
    assert!(cycles.is_empty(), "cycles between top-level modules of src/:\n{}", cycles.join("\n"));
}

#[test]
fn the_reader_finds_the_known_references() {
    let tops: BTreeSet<String> = ["body", "scene", "gpu"].map(String::from).into();
    let refs = crate_refs(
        "use crate::{body::{Pose, rot6d}, scene::SdfGrid};\nlet x = crate::gpu::Compute::cpu_only();",
        &tops,
    );
    assert_eq!(refs, tops);
    assert!(code("fn a() {} // crate::gpu\n#[cfg(test)]\nmod tests { use crate::body; }").find("crate::").is_none());
}

#[test]
fn ui_crates_stay_in_the_ui_layer() {
    let allowed = |rel: &str| rel.starts_with("app/") || matches!(rel, "render/viewport.rs" | "main.rs" | "web.rs");
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let mut offenders = Vec::new();
    for f in files {
        let rel = f.strip_prefix(src()).unwrap().to_string_lossy().replace('\\', "/");
        let code = code(&std::fs::read_to_string(&f).unwrap());
        for krate in ["egui::", "eframe::", "egui_wgpu::", "winit::"] {
            if !allowed(&rel) && code.contains(krate) {
                offenders.push(format!("{rel} uses {krate}"));
            }
        }
    }
    assert!(offenders.is_empty(), "{}", offenders.join("\n"));
}
