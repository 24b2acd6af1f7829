//! The motion files of `../shared/data` the dataset uses, what each contains and its split.
//!
//! Used: Bandai-Namco walks (dataset-1 `walk`, dataset-2 `walk`, `walk-turn-left/right`) and raise-hand
//! clips (reach), HDM05 squats and floor lie-downs, DeepMimic get-ups and walk. Not used: runs, dashes,
//! walking backwards or sideways, gestures, fighting and dancing (no action of the pipeline needs them).

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::motion::label::Content;

pub const BANDAI_LICENCE: &str = "CC BY-NC 4.0 (Bandai Namco Research Inc., Bandai-Namco-Research-Motiondataset)";
pub const HDM05_LICENCE: &str = "CC BY-SA 3.0 (Mueller et al., Documentation Mocap Database HDM05, TR CG-2007-2, 2007; the data used in this project was obtained from HDM05)";
pub const DEEPMIMIC_LICENCE: &str = "zlib (pybullet 3.2.7, pybullet_data/data/motions)";

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    Train,
    Val,
    Test,
}

impl Split {
    pub const ALL: [Split; 3] = [Split::Train, Split::Val, Split::Test];

    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Val => "val",
            Split::Test => "test",
        }
    }
}

#[derive(Clone, Debug)]
pub struct SourceFile {
    /// Dataset folder relative to the data root, e.g. `hdm05`.
    pub dataset: &'static str,
    pub path: PathBuf,
    /// The skeleton file for Acclaim clips.
    pub asf: Option<PathBuf>,
    pub content: Content,
    /// The dataset's name of the content (`walk-turn-left`, `squat1Reps`, `getup_faceup`).
    pub content_name: String,
    pub style: Option<String>,
    /// Who performed it, or the take where the dataset has no performer ids; splits never share one.
    pub performer: String,
    pub licence: &'static str,
    pub split: Split,
}

impl SourceFile {
    pub fn file_name(&self) -> String {
        self.path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()
    }
}

/// Deterministic 80/10/10 split of a key (FNV-1a, so it never changes between runs or machines).
fn hashed_split(key: &str) -> Split {
    let h = key.bytes().fold(0xcbf29ce484222325u64, |h, b| (h ^ b as u64).wrapping_mul(0x100000001b3));
    match h % 10 {
        0 => Split::Val,
        1 => Split::Test,
        _ => Split::Train,
    }
}

/// HDM05 has five actors: one for validation, one for test, three for training.
fn hdm05_split(actor: &str) -> Split {
    match actor {
        "mm" => Split::Val,
        "dg" => Split::Test,
        _ => Split::Train,
    }
}

fn sorted_files(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    files.sort();
    files
}

fn bandai(root: &Path, dataset: &'static str, out: &mut Vec<SourceFile>) {
    for path in sorted_files(&root.join(dataset).join("data"), "bvh") {
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let parts: Vec<&str> = stem.split('_').collect();
        let [_, content_name, style, take] = parts[..] else { continue };
        let content = match content_name {
            "walk" | "walk-turn-left" | "walk-turn-right" => Content::Walk,
            "raise-up-left-hand" | "raise-up-right-hand" => Content::Reach,
            _ => continue,
        };
        out.push(SourceFile {
            dataset,
            path: path.clone(),
            asf: None,
            content,
            content_name: content_name.to_string(),
            style: Some(style.to_string()),
            performer: format!("{dataset}/{content_name}/{style}/{take}"),
            licence: BANDAI_LICENCE,
            split: hashed_split(&stem),
        });
    }
}

fn hdm05(root: &Path, out: &mut Vec<SourceFile>) {
    let dir = root.join("hdm05");
    for path in sorted_files(&dir, "amc") {
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let parts: Vec<&str> = stem.split('_').collect();
        let [_, actor, content_name, ..] = parts[..] else { continue };
        let content = match content_name {
            "squat1Reps" => Content::Squat,
            "lieDownFloor" => Content::LieDown,
            _ => continue,
        };
        out.push(SourceFile {
            dataset: "hdm05",
            asf: Some(dir.join(format!("HDM_{actor}.asf"))),
            path,
            content,
            content_name: content_name.to_string(),
            style: None,
            performer: format!("hdm05/{actor}"),
            licence: HDM05_LICENCE,
            split: hdm05_split(actor),
        });
    }
}

fn deepmimic(root: &Path, out: &mut Vec<SourceFile>) {
    for (name, content) in
        [("getup_faceup", Content::GetUp), ("getup_facedown", Content::GetUp), ("walk", Content::Walk)]
    {
        let path = root.join("deepmimic").join(format!("humanoid3d_{name}.txt"));
        if path.exists() {
            out.push(SourceFile {
                dataset: "deepmimic",
                path,
                asf: None,
                content,
                content_name: name.to_string(),
                style: None,
                performer: format!("deepmimic/{name}"),
                licence: DEEPMIMIC_LICENCE,
                // Three clips only: all train, so val/test stay free of DeepMimic rather than leak.
                split: Split::Train,
            });
        }
    }
}

/// Every used file under `root` (the `../shared/data` folder). `per_kind` keeps at most that many
/// files of each (dataset, content) for quick builds, taking every split into account.
pub fn catalogue(root: &Path, per_kind: Option<usize>) -> Vec<SourceFile> {
    let mut all = Vec::new();
    bandai(root, "bandai-namco/dataset-1", &mut all);
    bandai(root, "bandai-namco/dataset-2", &mut all);
    hdm05(root, &mut all);
    deepmimic(root, &mut all);
    let Some(limit) = per_kind else { return all };
    let mut kept: Vec<SourceFile> = Vec::new();
    for file in all {
        let same = kept.iter().filter(|k| k.dataset == file.dataset && k.content_name == file.content_name);
        let (count, in_split) = same.fold((0, 0), |(c, s), k| (c + 1, s + (k.split == file.split) as usize));
        // Keep a subset that still has val and test material.
        if count < limit && (in_split < limit.div_ceil(3) || file.split == Split::Train && count + 1 < limit) {
            kept.push(file);
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hashed_split_is_stable_and_roughly_80_10_10() {
        let splits: Vec<Split> = (0..1000).map(|i| hashed_split(&format!("clip_{i}"))).collect();
        let count = |s| splits.iter().filter(|&&x| x == s).count();
        assert!((700..900).contains(&count(Split::Train)), "{}", count(Split::Train));
        assert!((50..150).contains(&count(Split::Val)) && (50..150).contains(&count(Split::Test)));
        assert_eq!(hashed_split("dataset-2_walk_active_001"), hashed_split("dataset-2_walk_active_001"));
    }
}
