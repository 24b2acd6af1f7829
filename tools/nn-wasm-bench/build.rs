//! src/nn/bundle.rs includes `$OUT_DIR/bundled_models.rs`; this runner loads models from files, so
//! the list is empty.

fn main() {
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    std::fs::write(out.join("bundled_models.rs"), "pub(crate) static BUNDLED: &[(&str, &[u8], &str)] = &[];\n")
        .expect("write bundled_models.rs");
}
