//! The motion-matching database from the library (`matching.bin` and its card `matching.json`):
//! train-split clips only, so the val walks that the metrics compare against were never copied.
//!
//! What goes in, per kind ([`kind`]): Bandai-Namco dataset-2 walking (walk, turn left, turn right) in
//! each of its 7 styles with derived stops and starts (the walks are all cut from steady walking), the
//! derived sit-downs onto seats, the derived lie-downs onto beds and their time-reversed get-ups, the
//! real HDM05 squats, and the real Bandai raise-hand clips for reaching.

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::json;
use sha2::{Digest, Sha256};

use super::library::Entry;
use super::sources::{self, BANDAI_LICENCE, HDM05_LICENCE, Split};
use crate::body::BodyModel;
use crate::motion::clip::{Action, Clip};
use crate::motion::label::Content;
use crate::motion::matching::MatchingDb;
use crate::motion::stops;

/// Walking clips kept per (style, content): 7 styles x 3 contents x 4 = 84 clips, about 12k frames.
pub const WALKS_PER_STYLE: usize = 4;
/// Clips kept of each other kind.
pub const PER_KIND: usize = 12;

/// The kind of a library clip for the database, `None` when it does not go in.
fn kind(clip: &Clip) -> Option<String> {
    let m = &clip.meta;
    let has = |a: Action| clip.labels.contains(&a);
    if m.derived.is_some() && m.content.starts_with("walk") {
        return Some(if has(Action::WalkToStand) { "stop".into() } else { "start".into() });
    }
    if m.dataset == "bandai-namco/dataset-2"
        && matches!(m.content.as_str(), "walk" | "walk-turn-left" | "walk-turn-right")
    {
        return Some(format!("walk/{}/{}", m.style.as_deref().unwrap_or("any"), m.content));
    }
    if m.content.starts_with("raise-up") {
        return Some(format!("reach/{}", m.content));
    }
    match (m.derived.is_some(), m.content.as_str()) {
        (true, _) if has(Action::Sit) => Some("sit".into()),
        (true, _) if has(Action::StandToLie) => Some("lie_down".into()),
        (true, _) if has(Action::LieToStand) => Some("get_up".into()),
        (false, "squat1Reps") => Some("squat".into()),
        _ => None,
    }
}

/// The train clips that go in, spread evenly over each kind's entries (in catalogue order).
pub fn select(entries: &[Entry]) -> Vec<&Clip> {
    let mut by_kind: BTreeMap<String, Vec<&Clip>> = BTreeMap::new();
    for e in entries.iter().filter(|e| e.split == Split::Train) {
        if let Some(k) = kind(&e.clip) {
            by_kind.entry(k).or_default().push(&e.clip);
        }
    }
    let mut out = Vec::new();
    for (k, clips) in by_kind {
        let cap = if k.starts_with("walk/") { WALKS_PER_STYLE } else { PER_KIND };
        let stride = clips.len().div_ceil(cap).max(1);
        out.extend(clips.into_iter().step_by(stride).take(cap));
    }
    out
}

/// The source files the database can use (the rest of the catalogue is not imported).
pub fn wanted(file: &sources::SourceFile) -> bool {
    file.split == Split::Train
        && match file.content {
            Content::Walk => file.dataset == "bandai-namco/dataset-2",
            Content::Reach | Content::Squat | Content::LieDown => true,
            Content::GetUp => false,
        }
}

/// Derived stops (every walk) and starts (every other walk) of the selected walking clips, each
/// standing in the first standing frame of a raise-hand clip of the same style (`motion::stops`).
pub fn stops_and_starts(model: &BodyModel, chosen: &[&Clip]) -> Vec<Clip> {
    let skel = &model.skeleton;
    let stands: Vec<&Clip> = chosen.iter().copied().filter(|c| c.meta.content.starts_with("raise-up")).collect();
    let mut out = Vec::new();
    let walks = chosen.iter().filter(|c| c.meta.content.starts_with("walk") && !c.is_derived());
    for (k, walk) in walks.enumerate() {
        let Some(stand) = stands.iter().find(|s| s.meta.style == walk.meta.style).or(stands.first()) else { continue };
        let Some(frame) = stand.labels.iter().position(|l| *l == Action::Stand) else { continue };
        let mids = stops::mid_stances(skel, &walk.poses, stops::EASE_FRAMES);
        if let Some(&rest) = mids.get(mids.len() / 2) {
            out.extend(stops::stop(skel, walk, rest, &stand.poses[frame], &stand.name));
        }
        if k % 2 == 0
            && let Some(&from) = mids.first()
        {
            out.extend(stops::start(skel, walk, from, &stand.poses[frame], &stand.name));
        }
    }
    out
}

/// Builds the database of `entries` and writes `matching.bin` and `matching.json` into `dir`;
/// returns the database.
pub fn write(dir: &Path, model: &BodyModel, entries: &[Entry]) -> std::io::Result<MatchingDb> {
    let chosen = select(entries);
    let derived = stops_and_starts(model, &chosen);
    let clips: Vec<&Clip> = chosen.into_iter().chain(&derived).collect();
    let db = MatchingDb::from_clips(&model.skeleton, &clips);
    let bytes = db.to_bytes();
    let mut frames_by_kind: BTreeMap<String, usize> = BTreeMap::new();
    for c in &clips {
        let k = kind(c).unwrap_or_default();
        let k = k.split('/').next().unwrap_or_default().to_string();
        *frames_by_kind.entry(k).or_default() += c.poses.len();
    }
    let derived: usize = clips.iter().filter(|c| c.is_derived()).map(|c| c.poses.len()).sum();
    let mut licences: Vec<&str> = clips.iter().map(|c| c.meta.licence.as_str()).collect();
    licences.sort();
    licences.dedup();
    let card = json!({
        "name": "matching",
        "what": "motion-matching database: real and derived clips on the canonical body, searched at run time (not a network)",
        "file": "matching.bin",
        "bytes": bytes.len(),
        "sha256": format!("{:x}", Sha256::digest(&bytes)),
        "frames": db.len(),
        "clips": clips.len(),
        "frames_by_kind": frames_by_kind,
        "derived_frames": derived,
        "derived_note": "sit-downs are derived from real HDM05 squats (pelvis moved back onto a seat, feet kept planted, the squat's balancing arms brought back to how they hung standing) and lie-downs from real HDM05 floor lie-downs lifted onto a bed or sofa, turned a quarter as they lie back so they lie along its edge; get-ups are those lie-downs time-reversed; stops and starts are real Bandai walks time-warped to and from rest and blended with a real standing pose of the same style (no Bandai walk starts or ends standing); every derived clip's `derived` field in the header says how",
        "styles": db.styles(),
        "split": "train only: the val and test clips are never in the database",
        "licence": licences,
        "attribution": [
            format!("Bandai-Namco clips: {BANDAI_LICENCE}"),
            format!("HDM05 clips: {HDM05_LICENCE}"),
        ],
        "built_by": "scenewalk dataset build (writes it into the dataset folder) or scenewalk dataset matching --out models",
    });
    super::write::write_json(&dir.join("matching.json"), &card)?;
    crate::atomic::write(dir.join("matching.bin"), &bytes)?;
    Ok(db)
}

/// Only the database: imports the files it can use from `data` and writes it into `out`.
pub fn build_only(data: &Path, out: &Path) -> Result<MatchingDb, super::DatasetError> {
    let files: Vec<_> = sources::catalogue(data, None).into_iter().filter(wanted).collect();
    if files.is_empty() {
        return Err(super::DatasetError::NoData(data.to_path_buf()));
    }
    let write_err = |source| super::DatasetError::Write { path: out.to_path_buf(), source };
    std::fs::create_dir_all(out).map_err(write_err)?;
    let model = BodyModel::canonical();
    let (entries, _) = super::library::build(model, &files);
    write(out, model, &entries).map_err(write_err)
}
