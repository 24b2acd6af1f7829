//! A user's own motion file (BVH, ASF + AMC, DeepMimic JSON), given as bytes as both file dialogs
//! deliver it (the browser has no paths), made into a clip on the canonical body. No egui here.

use std::path::PathBuf;

use crate::body::BodyModel;
use crate::motion::clip::{Clip, ClipMeta};
use crate::motion::label::{self, Content};
use crate::motion::load::{MOTION_EXTENSIONS, extension};
use crate::motion::{self, FileBytes, LoadOptions, SourceClip, retarget};

/// One picked file: its name, its path where the platform has one (natively), its bytes.
pub struct PickedFile {
    pub name: String,
    /// Natively, to find an AMC's ASF beside it; the web has no paths.
    #[cfg_attr(target_arch = "wasm32", allow(dead_code))]
    pub path: Option<PathBuf>,
    pub bytes: Vec<u8>,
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
/// beside it) in the file's own skeleton, through [`motion::load_bytes`].
pub fn read_source(files: &[PickedFile]) -> Result<SourceClip, String> {
    let motion = files.iter().find(|f| MOTION_EXTENSIONS.contains(&extension(&f.name).as_str())).ok_or_else(|| {
        let names: Vec<&str> = files.iter().map(|f| f.name.as_str()).collect();
        format!(
            "{}: not a motion file; pick a .bvh, a DeepMimic .txt/.json, or an .amc together with its .asf",
            names.join(", ")
        )
    })?;
    let picked_asf = files.iter().find(|f| extension(&f.name) == "asf");
    let beside = if picked_asf.is_none() && extension(&motion.name) == "amc" { asf_beside(motion)? } else { None };
    let asf = picked_asf
        .map(|f| FileBytes { name: &f.name, bytes: &f.bytes })
        .or(beside.as_ref().map(|(name, bytes)| FileBytes { name, bytes }));
    let file = FileBytes { name: &motion.name, bytes: &motion.bytes };
    motion::load_bytes(file, asf, &LoadOptions::default()).map_err(|e| e.to_string())
}

/// Natively, the ASF found beside a picked AMC (its name and bytes), if there is one.
#[cfg(not(target_arch = "wasm32"))]
fn asf_beside(amc: &PickedFile) -> Result<Option<(String, Vec<u8>)>, String> {
    let Some(asf) = amc.path.as_deref().and_then(motion::load::find_asf) else { return Ok(None) };
    let bytes = std::fs::read(&asf).map_err(|e| format!("could not read {}: {e}", asf.display()))?;
    Ok(Some((asf.display().to_string(), bytes)))
}

#[cfg(target_arch = "wasm32")]
fn asf_beside(_amc: &PickedFile) -> Result<Option<(String, Vec<u8>)>, String> {
    Ok(None)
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
