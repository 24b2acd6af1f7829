//! Reading motion files: text with any encoding, the format from the extension, the ASF beside an AMC.

use std::path::{Path, PathBuf};

use super::{amc, bvh, deepmimic, error::MotionError, source::SourceClip};

/// What a caller may override when loading any supported file.
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// The ASF skeleton for an `.amc` clip; found with [`find_asf`] when absent.
    pub asf: Option<PathBuf>,
    /// Metres per BVH file unit; detected when absent (see [`bvh::detect_unit_scale`]).
    pub bvh_scale: Option<f32>,
    /// Frame rate of an AMC clip, which does not store one (see [`amc::fps_from_name`]).
    pub amc_fps: Option<f32>,
}

/// Load a `.bvh`, an `.amc` (with its ASF) or a DeepMimic `.txt` / `.json` clip.
pub fn load_source(path: impl AsRef<Path>, opts: &LoadOptions) -> Result<SourceClip, MotionError> {
    let path = path.as_ref();
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    match ext.as_str() {
        "bvh" => bvh::load_bvh_with_scale(path, opts.bvh_scale),
        "amc" => {
            let asf = match &opts.asf {
                Some(a) => a.clone(),
                None => find_asf(path).ok_or_else(|| {
                    MotionError::invalid(
                        &file_label(path),
                        "no ASF skeleton found beside it (looked for <actor>.asf, e.g. HDM_bd.asf for HDM_bd_*.amc); pass --asf",
                    )
                })?,
            };
            amc::load_amc_with_fps(&asf, path, opts.amc_fps)
        }
        "txt" | "json" => deepmimic::load_deepmimic(path),
        _ => Err(MotionError::invalid(
            &file_label(path),
            "unknown motion format: expected .bvh, .amc (with an .asf) or a DeepMimic .txt/.json",
        )),
    }
}

/// The ASF beside an AMC: the stem cut at each '_' from the right until `<prefix>.asf` exists, so
/// HDM_bd_squat1Reps_001_120.amc finds HDM_bd.asf and CMU's 01_01.amc finds 01.asf.
pub fn find_asf(amc: &Path) -> Option<PathBuf> {
    let dir = amc.parent().unwrap_or(Path::new(""));
    let stem = amc.file_stem()?.to_str()?;
    let mut prefix = stem;
    loop {
        let candidate = dir.join(format!("{prefix}.asf"));
        if candidate.is_file() {
            return Some(candidate);
        }
        prefix = &prefix[..prefix.rfind('_')?];
    }
}

/// The file's text; bytes that are not UTF-8 (HDM05's comments are Latin-1) become U+FFFD.
pub(crate) fn read_text(path: &Path) -> Result<String, MotionError> {
    let bytes = std::fs::read(path).map_err(|e| MotionError::io(&file_label(path), e))?;
    Ok(match String::from_utf8(bytes) {
        Ok(s) => s,
        Err(e) => String::from_utf8_lossy(e.as_bytes()).into_owned(),
    })
}

pub(crate) fn file_label(path: &Path) -> String {
    path.display().to_string()
}

pub(crate) fn file_stem(path: &Path) -> String {
    path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_actor_asf_and_rejects_unknown_formats() {
        let dir = std::env::temp_dir().join(format!("scenewalk-find-asf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("HDM_xy.asf"), "").unwrap();
        assert_eq!(find_asf(&dir.join("HDM_xy_squat1Reps_001_120.amc")), Some(dir.join("HDM_xy.asf")));
        assert_eq!(find_asf(&dir.join("other_01.amc")), None);
        let e = load_source(dir.join("a.fbx"), &LoadOptions::default()).unwrap_err();
        assert!(e.to_string().contains("unknown motion format"), "{e}");
        let e = load_source(dir.join("missing.bvh"), &LoadOptions::default()).unwrap_err();
        assert!(matches!(e, MotionError::Io { .. }), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
