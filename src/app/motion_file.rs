//! A user's own motion file (BVH, ASF + AMC, DeepMimic JSON), given as bytes as both file dialogs
//! deliver it (the browser has no paths), made into a clip on the canonical body. No egui here.

use std::path::PathBuf;

use crate::body::BodyModel;
use crate::motion::clip::{Clip, ClipMeta};
use crate::motion::label::{self, Content};
use crate::motion::{SourceClip, amc, bvh, deepmimic, retarget};

/// One picked file: its name, its path where the platform has one (natively), its bytes.
pub struct PickedFile {
    pub name: String,
    /// Natively, to find an AMC's ASF beside it; the web has no paths.
    #[cfg_attr(target_arch = "wasm32", allow(dead_code))]
    pub path: Option<PathBuf>,
    pub bytes: Vec<u8>,
}

/// Not UTF-8 bytes (Latin-1 comments) become U+FFFD, as `motion::load` reads files.
fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn extension(name: &str) -> String {
    name.rsplit_once('.').map(|(_, e)| e.to_ascii_lowercase()).unwrap_or_default()
}

fn stem(name: &str) -> &str {
    name.rsplit_once('.').map_or(name, |(s, _)| s)
}

/// What the labeller may find in a clip of unknown content, guessed from its name (walk otherwise:
/// stand, walk and the transitions between them).
pub fn guess_content(name: &str) -> Content {
    let n = name.to_ascii_lowercase();
    if n.contains("squat") {
        Content::Squat
    } else if n.contains("getup") || n.contains("get_up") || n.contains("get-up") {
        Content::GetUp
    } else if n.contains("lie") || n.contains("lying") {
        Content::LieDown
    } else if n.contains("reach") || n.contains("raise") {
        Content::Reach
    } else {
        Content::Walk
    }
}

/// Reads the motion among `files` (an `.amc` takes the `.asf` picked with it, or natively the one
/// beside it) in the file's own skeleton.
pub fn read_source(files: &[PickedFile]) -> Result<SourceClip, String> {
    let motion = files
        .iter()
        .find(|f| matches!(extension(&f.name).as_str(), "bvh" | "amc" | "txt" | "json"))
        .ok_or_else(|| {
            let names: Vec<&str> = files.iter().map(|f| f.name.as_str()).collect();
            format!(
                "{}: not a motion file; pick a .bvh, a DeepMimic .txt/.json, or an .amc together with its .asf",
                names.join(", ")
            )
        })?;
    let name = stem(&motion.name);
    let body = text(&motion.bytes);
    match extension(&motion.name).as_str() {
        "bvh" => {
            // Parse in file units first to detect centimetres, as motion::bvh::load_bvh does.
            let raw = bvh::parse_bvh(&body, name, 1.0).map_err(|e| e.to_string())?;
            let scale = bvh::detect_unit_scale(&raw);
            if scale == 1.0 { Ok(raw) } else { bvh::parse_bvh(&body, name, scale).map_err(|e| e.to_string()) }
        }
        "amc" => {
            let asf_text = match files.iter().find(|f| extension(&f.name) == "asf") {
                Some(asf) => text(&asf.bytes),
                None => asf_beside(motion)?,
            };
            let asf = amc::parse_asf(&asf_text, &motion.name).map_err(|e| e.to_string())?;
            let fps = amc::fps_from_name(name).unwrap_or(amc::DEFAULT_FPS);
            amc::parse_amc(&body, name, &asf, fps).map_err(|e| e.to_string())
        }
        _ => deepmimic::parse_deepmimic(&body, name).map_err(|e| e.to_string()),
    }
}

#[cfg(not(target_arch = "wasm32"))]
fn asf_beside(amc: &PickedFile) -> Result<String, String> {
    let found = amc.path.as_deref().and_then(crate::motion::load::find_asf);
    let asf = found.ok_or_else(|| no_asf(&amc.name))?;
    std::fs::read(&asf).map(|b| text(&b)).map_err(|e| format!("could not read {}: {e}", asf.display()))
}

#[cfg(target_arch = "wasm32")]
fn asf_beside(amc: &PickedFile) -> Result<String, String> {
    Err(no_asf(&amc.name))
}

fn no_asf(amc: &str) -> String {
    format!("{amc}: an AMC clip needs its ASF skeleton; pick the .asf together with the .amc")
}

/// The picked motion retargeted onto `model` and labelled; every failure is a message naming the file.
pub fn import(model: &BodyModel, files: &[PickedFile]) -> Result<Clip, String> {
    let source = read_source(files)?;
    let done = retarget::retarget(&source, &model.skeleton).map_err(|e| e.to_string())?;
    let content = guess_content(&source.name);
    let labels = label::label(&model.skeleton, &done.poses, content);
    let meta = ClipMeta {
        dataset: "your file".into(),
        files: files.iter().map(|f| f.name.clone()).collect(),
        performer: String::new(),
        style: None,
        content: format!("{content:?} (guessed from the name, for the labels)").to_lowercase(),
        licence: "yours".into(),
        derived: None,
    };
    Ok(Clip { name: source.name.clone(), meta, poses: done.poses, labels, contacts: done.contacts })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(name: &str, body: &str) -> PickedFile {
        PickedFile { name: name.into(), path: None, bytes: body.as_bytes().to_vec() }
    }

    #[test]
    fn bad_files_are_messages_naming_the_file() {
        let model = BodyModel::canonical();
        let e = import(model, &[file("notes.pdf", "x")]).unwrap_err();
        assert!(e.contains("notes.pdf") && e.contains("not a motion file"), "{e}");
        let e = import(model, &[file("broken.bvh", "HIERARCHY\nROOT")]).unwrap_err();
        assert!(e.contains("broken"), "{e}");
        let e = import(model, &[file("HDM_bd_walk_001_120.amc", "1\nroot 0 0 0 0 0 0\n")]).unwrap_err();
        assert!(e.contains(".asf"), "{e}");
        let e = import(model, &[file("walk.json", "{\"Frames\": []}")]).unwrap_err();
        assert!(e.contains("walk"), "{e}");
    }

    #[test]
    fn an_unknown_skeleton_is_reported_not_panicked() {
        // A valid BVH of two joints that no retarget family knows.
        let bvh = "HIERARCHY\nROOT Base\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n JOINT Tip\n {\n  OFFSET 0 1 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 1 0\n  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.0333333\n0 0 0 0 0 0 0 0 0\n0 0 0 0 0 0 0 0 0\n";
        let e = import(BodyModel::canonical(), &[file("stick.bvh", bvh)]).unwrap_err();
        assert!(e.contains("no joint correspondence"), "{e}");
    }

    #[test]
    fn content_is_guessed_from_the_name() {
        assert_eq!(guess_content("HDM_bd_squat1Reps_001_120"), Content::Squat);
        assert_eq!(guess_content("humanoid3d_getup_faceup"), Content::GetUp);
        assert_eq!(guess_content("lieDownFloor"), Content::LieDown);
        assert_eq!(guess_content("my_dance"), Content::Walk);
    }
}
