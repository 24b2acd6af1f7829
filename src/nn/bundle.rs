//! Models compiled into the wasm32 build, so the web app gets them without a fetch.
//!
//! `build.rs` lists the `models/<name>.onnx` + `models/<name>.json` pairs that exist at build time
//! (none when `models/` is empty, so a checkout without models still builds; none with
//! `SCENEWALK_BUNDLE_MODELS=0`). Native builds bundle nothing: they read `models/` at run time
//! (`Model::from_dir`).

use super::NnError;

// (name, ONNX bytes, card JSON)
include!(concat!(env!("OUT_DIR"), "/bundled_models.rs"));

/// The names of the bundled models.
pub fn bundled_names() -> Vec<&'static str> {
    BUNDLED.iter().map(|(name, _, _)| *name).collect()
}

/// A bundled model's ONNX bytes and card JSON.
pub fn bundled(name: &str) -> Result<(&'static [u8], &'static str), NnError> {
    BUNDLED
        .iter()
        .find(|(n, _, _)| *n == name)
        .map(|(_, onnx, card)| (*onnx, *card))
        .ok_or_else(|| NnError::NotBundled { name: name.to_owned(), available: bundled_names().join(", ") })
}
