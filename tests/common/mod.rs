//! Helpers shared by the integration tests (each test file includes this with `mod common;`).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

const INSTALL_HINT: &str =
    "run scripts/install-deps.sh (it installs node and `npm ci`s web/, which provides gltf-validator)";

/// A folder of its own under the system temp dir, removed when dropped.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> TempDir {
        let dir = std::env::temp_dir().join(format!("scenewalk-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("create a temp dir");
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs the Khronos validator (`web/tools/validate-gltf.mjs`) on `file` and returns its JSON report,
/// asserting zero errors. Fails (never skips) when node or the validator is not installed.
pub fn validate_gltf(file: &Path) -> serde_json::Value {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let script = root.join("web/tools/validate-gltf.mjs");
    match Command::new("node").arg("--version").output() {
        Ok(out) if out.status.success() => {}
        _ => panic!("node is not installed: {INSTALL_HINT}"),
    }
    assert!(
        root.join("web/node_modules/gltf-validator").is_dir(),
        "web/node_modules/gltf-validator is missing: {INSTALL_HINT}"
    );
    assert!(script.is_file(), "{} is missing", script.display());
    let out = Command::new("node").arg(&script).arg(file).current_dir(root).output().expect("run node");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap_or_else(|e| {
        panic!(
            "validator printed no JSON report ({e}); exit {:?}\nstdout: {stdout}\nstderr: {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        )
    });
    assert_eq!(report["numErrors"], 0, "{}: validator errors:\n{report:#}", file.display());
    assert!(out.status.success(), "{}: validator exit {:?}\n{report:#}", file.display(), out.status);
    report
}
