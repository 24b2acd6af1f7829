//! Every shader in `shaders/` parses and validates with naga (imports expanded as the pipelines
//! expand them), with no GPU involved; and the kernels share the one SDF sampler by import.

use std::path::PathBuf;

fn shaders() -> Vec<(PathBuf, String)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("shaders");
    let mut found: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("reading {}: {e}", dir.display()))
        .map(|entry| entry.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "wgsl"))
        .map(|p| {
            let source = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("reading {}: {e}", p.display()));
            (p, source)
        })
        .collect();
    found.sort();
    assert!(!found.is_empty(), "no .wgsl files in {}", dir.display());
    found
}

#[test]
fn every_shader_validates() {
    let mut failures = Vec::new();
    for (path, raw) in shaders() {
        let name = path.display().to_string();
        let source = scenewalk::gpu::shader::resolve(&raw);
        let module = match naga::front::wgsl::parse_str(&source) {
            Ok(module) => module,
            Err(e) => {
                failures.push(e.emit_to_string_with_path(&source, &name));
                continue;
            }
        };
        let mut validator =
            naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all());
        if let Err(e) = validator.validate(&module) {
            failures.push(e.emit_to_string_with_path(&source, &name));
        }
        // Kernels are dispatched through `main`; render passes through `vs_main` (and `fs_main`).
        let has = |n: &str, stage| module.entry_points.iter().any(|e| e.name == n && e.stage == stage);
        assert!(
            has("main", naga::ShaderStage::Compute) || has("vs_main", naga::ShaderStage::Vertex),
            "{name} has neither a `main` compute entry point nor a `vs_main` vertex entry point"
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn kernels_share_one_sdf_sampler() {
    let users: Vec<_> = shaders().into_iter().filter(|(_, s)| s.contains("sdf_sample(")).collect();
    assert!(users.len() >= 3, "sdf_sample, bps and pose_scoring should all sample the SDF");
    for (path, source) in &users {
        assert!(source.contains("#import common/sdf.wgsl"), "{} does not import common/sdf.wgsl", path.display());
        assert!(!source.contains("fn sdf_sample("), "{} defines its own copy of sdf_sample", path.display());
    }
}
