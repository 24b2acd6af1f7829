//! WGSL composition: a line `#import <path>` in a shader is replaced by that file of `shaders/`,
//! so code several shaders share (the SDF sampler, the lit passes' shading) lives in one place.

/// Importable shader files, embedded at build time.
const MODULES: &[(&str, &str)] = &[
    ("common/sdf.wgsl", include_str!("../../shaders/common/sdf.wgsl")),
    ("common/lighting.wgsl", include_str!("../../shaders/common/lighting.wgsl")),
];

/// `source` with its imports expanded. An unknown import is left in place, so the WGSL parser
/// reports it at its line rather than this function failing silently.
pub fn resolve(source: &str) -> String {
    source
        .lines()
        .map(|line| {
            let import = line.trim().strip_prefix("#import ").map(str::trim);
            match import.and_then(|path| MODULES.iter().find(|(p, _)| *p == path)) {
                Some((_, module)) => (*module).to_string(),
                None => format!("{line}\n"),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn imports_expand_and_unknown_ones_stay() {
        let out = resolve("a\n#import common/sdf.wgsl\nb\n#import nope.wgsl\n");
        assert!(out.contains("fn sdf_sample(") && out.starts_with("a\n") && out.contains("\nb\n"));
        assert!(out.contains("#import nope.wgsl"));
    }
}
