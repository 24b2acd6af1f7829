//! The action library: every used source clip retargeted and labelled, plus the derived clips.

use serde::Serialize;

use super::sources::{SourceFile, Split};
use crate::body::BodyModel;
use crate::motion::clip::{Clip, ClipMeta};
use crate::motion::derive::{self, Derived};
use crate::motion::label::{self, Content};
use crate::motion::load::{LoadOptions, load_source};
use crate::motion::retarget::{RetargetReport, retarget};

/// One clip of the library with its split and how it was made.
pub struct Entry {
    pub clip: Clip,
    pub split: Split,
    pub report: EntryReport,
}

#[derive(Clone, Debug, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EntryReport {
    Retargeted(RetargetReport),
    Derived { from: String, support_height: f32, penetration_fraction: f32, max_penetration: f32, skate: f32 },
}

/// A file that could not be used, and why.
#[derive(Clone, Debug, Serialize)]
pub struct Failure {
    pub file: String,
    pub error: String,
}

/// Seat heights of the derived sit-downs (chairs to high stools/beds), lying-surface heights of the
/// derived lie-downs (sofa to high bed). Each source clip gets every height.
pub const SEAT_HEIGHTS: [f32; 3] = [0.40, 0.46, 0.52];
pub const LIE_HEIGHTS: [f32; 3] = [0.42, 0.50, 0.58];

/// One source file as a library entry: loaded, retargeted, labelled.
pub fn import(model: &BodyModel, file: &SourceFile) -> Result<Entry, String> {
    let opts = LoadOptions { asf: file.asf.clone(), ..Default::default() };
    let source = load_source(&file.path, &opts).map_err(|e| e.to_string())?;
    let mut done = retarget(&source, &model.skeleton).map_err(|e| e.to_string())?;
    if matches!(file.content, Content::LieDown | Content::GetUp) {
        derive::keep_above_floor(model, &mut done.poses);
    }
    let labels = label::label(&model.skeleton, &done.poses, file.content);
    let meta = ClipMeta {
        dataset: file.dataset.to_string(),
        files: vec![file.file_name()],
        performer: file.performer.clone(),
        style: file.style.clone(),
        content: file.content_name.clone(),
        licence: file.licence.to_string(),
        derived: None,
    };
    let clip = Clip { name: source.name.clone(), meta, poses: done.poses, labels, contacts: done.contacts };
    Ok(Entry { clip, split: file.split, report: EntryReport::Retargeted(done.report) })
}

fn derived_entry(model: &BodyModel, from: &Entry, d: Derived, height: f32) -> Entry {
    let report = EntryReport::Derived {
        from: from.clip.name.clone(),
        support_height: height,
        penetration_fraction: d.penetration_fraction,
        max_penetration: d.max_penetration,
        skate: crate::motion::feet::canonical(&model.skeleton, &d.clip.poses).skating_cm_per_frame().0,
    };
    Entry { clip: d.clip, split: from.split, report }
}

/// Derived clips of one real entry (none for contents nothing is derived from). Hold times vary
/// with the seat so the sits are not all alike.
pub fn derive_from(model: &BodyModel, entry: &Entry, content: Content) -> Vec<Entry> {
    let mut out = Vec::new();
    match content {
        Content::Squat => {
            for (k, h) in SEAT_HEIGHTS.into_iter().enumerate() {
                let hold = 60 + 15 * k + (entry.clip.frame_count() % 16);
                if let Some(d) = derive::sit_from_squat(model, &entry.clip, h, hold) {
                    out.push(derived_entry(model, entry, d, h));
                }
            }
        }
        Content::LieDown => {
            for (k, h) in LIE_HEIGHTS.into_iter().enumerate() {
                // Both ways round over the heights and the clips: a surface may have room on one side only.
                let left = (k + entry.clip.frame_count()).is_multiple_of(2);
                if let Some(d) = derive::lie_from_floor(model, &entry.clip, h, left) {
                    let back = derive::reversed(&d);
                    out.push(derived_entry(model, entry, d, h));
                    out.push(derived_entry(model, entry, back, h));
                }
            }
        }
        _ => {}
    }
    out
}

/// Imports, retargets, labels and derives every file, in parallel; failures are collected.
pub fn build(model: &BodyModel, files: &[SourceFile]) -> (Vec<Entry>, Vec<Failure>) {
    let results = crate::par::map(files, |file| {
        import(model, file).map(|entry| {
            let derived = derive_from(model, &entry, file.content);
            (entry, derived)
        })
    });
    let mut entries = Vec::new();
    let mut failures = Vec::new();
    for (file, result) in files.iter().zip(results) {
        match result {
            Ok((entry, derived)) => {
                entries.push(entry);
                entries.extend(derived);
            }
            Err(error) => failures.push(Failure { file: file.path.display().to_string(), error }),
        }
    }
    (entries, failures)
}
