//! Writes `$OUT_DIR/bundled_models.rs`: the `models/<name>.onnx` + `<name>.json` pairs that exist,
//! compiled into wasm32 builds (`nn::bundled`). Native builds get an empty list, and so does a wasm
//! build with `SCENEWALK_BUNDLE_MODELS=0` (the four trained models add about 49 MB to the wasm).

use std::path::{Path, PathBuf};
use std::{env, fs};

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=SCENEWALK_BUNDLE_MODELS");
    let root = PathBuf::from(env::var("CARGO_MANIFEST_DIR").unwrap_or_default());
    let models = root.join("models");
    // Watching a missing path would rerun this script (and rebuild the crate) on every build, and
    // not watching it would miss models exported later: make sure the (empty) folder exists.
    if fs::create_dir_all(&models).is_ok() {
        println!("cargo:rerun-if-changed=models");
    }
    let wasm = env::var("CARGO_CFG_TARGET_ARCH").is_ok_and(|a| a == "wasm32");
    let wanted = env::var("SCENEWALK_BUNDLE_MODELS").map_or(true, |v| v != "0");
    let pairs = if wasm && wanted { model_pairs(&models) } else { Vec::new() };
    let mut src = String::from("pub(crate) static BUNDLED: &[(&str, &[u8], &str)] = &[\n");
    for (name, onnx, card) in pairs {
        src +=
            &format!("    ({name:?}, include_bytes!({:?}), include_str!({:?})),\n", path_str(&onnx), path_str(&card));
    }
    src += "];\n";
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("bundled_models.rs");
    fs::write(&out, src).expect("write bundled_models.rs");
}

fn model_pairs(dir: &Path) -> Vec<(String, PathBuf, PathBuf)> {
    let Ok(entries) = fs::read_dir(dir) else { return Vec::new() };
    let mut pairs: Vec<_> = entries
        .flatten()
        .filter_map(|e| {
            let path = e.path();
            let name = path.file_name()?.to_str()?.strip_suffix(".onnx")?.to_owned();
            let card = dir.join(format!("{name}.json"));
            card.is_file().then_some((name, path, card))
        })
        .collect();
    pairs.sort();
    pairs
}

fn path_str(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}
