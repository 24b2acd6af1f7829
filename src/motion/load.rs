//! Reading motion files, from a path or from bytes (the browser has no paths): text with any
//! encoding, the format from the extension, the ASF beside an AMC.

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

/// A motion file in memory: the name it is known by (its extension gives the format; errors name
/// it) and its bytes.
#[derive(Clone, Copy, Debug)]
pub struct FileBytes<'a> {
    pub name: &'a str,
    pub bytes: &'a [u8],
}

/// The extensions [`load_bytes`] reads as motion (an `.asf` only goes with an `.amc`).
pub const MOTION_EXTENSIONS: [&str; 4] = ["bvh", "amc", "txt", "json"];

/// Load a `.bvh`, an `.amc` (with its ASF) or a DeepMimic `.txt` / `.json` clip.
pub fn load_source(path: impl AsRef<Path>, opts: &LoadOptions) -> Result<SourceClip, MotionError> {
    let path = path.as_ref();
    let label = file_label(path);
    if !MOTION_EXTENSIONS.contains(&extension(&label).as_str()) {
        return Err(unknown_format(&label));
    }
    let bytes = std::fs::read(path).map_err(|e| MotionError::io(&label, e))?;
    let asf = if extension(&label) == "amc" {
        let asf = match &opts.asf {
            Some(a) => a.clone(),
            None => find_asf(path).ok_or_else(|| MotionError::invalid(&label, NO_ASF_BESIDE))?,
        };
        let asf_label = file_label(&asf);
        Some((std::fs::read(&asf).map_err(|e| MotionError::io(&asf_label, e))?, asf_label))
    } else {
        None
    };
    let asf = asf.as_ref().map(|(bytes, name)| FileBytes { name, bytes });
    load_bytes(FileBytes { name: &label, bytes: &bytes }, asf, opts)
}

/// [`load_source`] on bytes: `asf` is the skeleton an `.amc` needs (`opts.asf` is not read here).
pub fn load_bytes(
    file: FileBytes<'_>,
    asf: Option<FileBytes<'_>>,
    opts: &LoadOptions,
) -> Result<SourceClip, MotionError> {
    let text = decode_text(file.bytes);
    let stem = file_stem(Path::new(file.name));
    match extension(file.name).as_str() {
        "bvh" => bvh::from_text(&text, &stem, file.name, opts.bvh_scale),
        "amc" => {
            let asf = asf.ok_or_else(|| MotionError::invalid(file.name, NO_ASF_GIVEN))?;
            let skeleton = amc::parse_asf(&decode_text(asf.bytes), asf.name)?;
            let fps = opts.amc_fps.or_else(|| amc::fps_from_name(&stem)).unwrap_or(amc::DEFAULT_FPS);
            amc::parse_amc_labelled(&text, &stem, file.name, &skeleton, fps)
        }
        "txt" | "json" => deepmimic::parse_labelled(&text, &stem, file.name),
        _ => Err(unknown_format(file.name)),
    }
}

fn unknown_format(file: &str) -> MotionError {
    MotionError::invalid(file, "unknown motion format: expected .bvh, .amc (with an .asf) or a DeepMimic .txt/.json")
}

const NO_ASF_BESIDE: &str =
    "no ASF skeleton found beside it (looked for <actor>.asf, e.g. HDM_bd.asf for HDM_bd_*.amc); pass --asf";
const NO_ASF_GIVEN: &str = "an AMC clip needs its ASF skeleton; pick the .asf together with the .amc";

/// The lower-case extension of a file name ("" without one).
pub fn extension(name: &str) -> String {
    Path::new(name).extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase()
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

/// Bytes as text; what is not UTF-8 (HDM05's comments are Latin-1) becomes U+FFFD.
fn decode_text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The file's text, decoded as [`load_bytes`] decodes.
pub(crate) fn read_text(path: &Path) -> Result<String, MotionError> {
    let bytes = std::fs::read(path).map_err(|e| MotionError::io(&file_label(path), e))?;
    Ok(decode_text(&bytes))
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

    #[test]
    fn bytes_load_like_files_and_an_amc_without_asf_says_so() {
        let bvh = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n End Site\n {\n  OFFSET 0 10 0\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.0333333\n0 90 0 0 0 0\n";
        let clip =
            load_bytes(FileBytes { name: "mine.BVH", bytes: bvh.as_bytes() }, None, &LoadOptions::default()).unwrap();
        assert_eq!(clip.name, "mine");
        let e = load_bytes(FileBytes { name: "x_01.amc", bytes: b"1\n" }, None, &LoadOptions::default()).unwrap_err();
        assert!(e.to_string().contains("x_01.amc") && e.to_string().contains(".asf"), "{e}");
    }
}
