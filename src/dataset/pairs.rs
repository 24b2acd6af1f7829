//! The Motion Synthesizer's training pairs (`pairs/` in the dataset folder): for each real walking
//! window, the motion-matching walker walks the window's own root path on the database with the
//! window's clip (and what was derived from it) left out, as the app's walker would walk a route
//! there. The network learns the real window's upper body as a residual over that matched base.
//!
//! Layout (read by `training/`): `base_poses.npy` f32 [N, 61, 25, 6] and `base_root.npy` f32
//! [N, 61, 4] in the dataset arrays' layout (frame 0 is the real window's first frame, frames 1..60
//! the walker's), `starts.npy` i32 [N] the real window's first row in `poses.npy`, `split.npy` u8 [N].

use std::path::Path;

use glam::Vec3;

use super::library::Entry;
use super::npy;
use super::sources::Split;
use crate::body::{NET_JOINTS, Pose, Skeleton, rot6d};
use crate::motion::clip::Action;
use crate::motion::matching::MatchingDb;
use crate::synth::matching::{Locomotion, Walker};

/// The synthesised frames of a window (the first one is the real start).
const FRAMES: usize = crate::contract::PIECE_FRAMES;
/// Windows start every this many frames: train, val.
const STRIDE: [usize; 2] = [3, 10];
/// A window must get this far (m) from where it starts: the Path Refiner's walking windows.
const MIN_CHORD: f32 = 0.6;
/// Route past the window's end (m), so the walker is still walking at frame 60 (it brakes before a
/// route's end).
const RUN_ON: f32 = 2.5;

/// What a build wrote.
#[derive(Clone, Copy, Debug, Default)]
pub struct PairsSummary {
    pub train: usize,
    pub val: usize,
    pub seconds: f32,
}

/// Whether `name` is the clip `own` or derived from it (`<own>_stop...`, `<own>_start...`).
fn from_clip(name: &str, own: &str) -> bool {
    name.strip_prefix(own).is_some_and(|rest| rest.is_empty() || rest.starts_with('_'))
}

fn flat(v: Vec3) -> Vec3 {
    Vec3::new(v.x, 0.0, v.z)
}

/// The window's root path on the floor, run on straight past its end by [`RUN_ON`].
fn route_of(poses: &[Pose]) -> Vec<Vec3> {
    let mut route: Vec<Vec3> = poses.iter().map(|p| flat(p.root)).collect();
    let (a, b) = (route[route.len().saturating_sub(10)], route[route.len() - 1]);
    let dir = (b - a).normalize_or_zero();
    if dir != Vec3::ZERO {
        route.push(b + dir * RUN_ON);
    }
    route
}

/// First frames of the windows of `e` that walk throughout and get [`MIN_CHORD`] away.
fn windows(e: &Entry, stride: usize) -> Vec<usize> {
    let c = &e.clip;
    let n = c.poses.len();
    if n < FRAMES + 1 {
        return Vec::new();
    }
    (0..=n - FRAMES - 1)
        .step_by(stride)
        .filter(|&t| c.labels[t..=t + FRAMES].iter().all(|l| *l == Action::Walk))
        .filter(|&t| flat(c.poses[t + FRAMES].root - c.poses[t].root).length() >= MIN_CHORD)
        .collect()
}

/// The walker's 60 frames after window `t` of `e`, or `None` when it did not walk them.
fn base(db: &MatchingDb, skel: &Skeleton, loco: &Locomotion, e: &Entry, t: usize) -> Option<Vec<Pose>> {
    let poses = &e.clip.poses;
    let shown = &poses[t];
    let before = &poses[t.saturating_sub(1)];
    let route = route_of(&poses[t..=t + FRAMES]);
    let mut walker = Walker::new(db, skel, loco, before, shown, 0.0)?;
    walker.join_walking(&route);
    let mut walked = walker.walk(&route, None).0.poses;
    (walked.len() >= FRAMES).then(|| {
        walked.truncate(FRAMES);
        walked
    })
}

/// One window's rows: (poses, root) in the dataset arrays' layout.
fn rows(frames: impl Iterator<Item = Pose>) -> (Vec<f32>, Vec<f32>) {
    let (mut poses, mut root) = (Vec::new(), Vec::new());
    for p in frames {
        poses.extend(NET_JOINTS.iter().flat_map(|&j| rot6d::from_quat(p.rotations[j])));
        root.extend_from_slice(&[p.root.x, p.root.y, p.root.z, p.heading()]);
    }
    (poses, root)
}

/// Writes the pairs of the train and val walking windows of `entries` into `dir`, walked on `db`
/// in a style drawn per window (the app draws one per take).
pub fn write(dir: &Path, skel: &Skeleton, db: &MatchingDb, entries: &[Entry]) -> std::io::Result<PairsSummary> {
    let started = web_time::Instant::now();
    let styles = db.styles();
    let mut offsets = Vec::with_capacity(entries.len());
    let mut at = 0;
    for e in entries {
        offsets.push(at);
        at += e.clip.frame_count();
    }
    // (entry, window start, split index) for every pair.
    let mut jobs: Vec<(usize, usize, u8)> = Vec::new();
    for (i, e) in entries.iter().enumerate() {
        let k = match e.split {
            Split::Train => 0,
            Split::Val => 1,
            Split::Test => continue,
        };
        jobs.extend(windows(e, STRIDE[k]).into_iter().map(|t| (i, t, k as u8)));
    }
    // One search set per (clip, style), leaving that clip out, shared by its windows in that style.
    let style_of = |j: usize, t: usize| (!styles.is_empty()).then(|| (j * 7 + t) % styles.len());
    let mut grouped: std::collections::BTreeMap<(usize, Option<usize>), Vec<usize>> = Default::default();
    for (j, &(i, t, _)) in jobs.iter().enumerate() {
        grouped.entry((i, style_of(j, t))).or_default().push(j);
    }
    let groups: Vec<_> = grouped.into_iter().collect();
    let walked_groups = crate::par::map(&groups, |((i, style), members)| {
        let e = &entries[*i];
        let loco = Locomotion::excluding(db, style.map(|s| styles[s].as_str()), |c| from_clip(&c.name, &e.clip.name));
        members.iter().map(|&j| (j, base(db, skel, &loco, e, jobs[j].1))).collect::<Vec<_>>()
    });
    let mut walked: Vec<Option<Vec<Pose>>> = vec![None; jobs.len()];
    for (j, frames) in walked_groups.into_iter().flatten() {
        walked[j] = frames;
    }
    let (mut poses, mut root, mut starts, mut split) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut summary = PairsSummary::default();
    for (&(i, t, k), frames) in jobs.iter().zip(walked) {
        let Some(frames) = frames else { continue };
        let (p, r) = rows(std::iter::once(entries[i].clip.poses[t].clone()).chain(frames));
        poses.extend(p);
        root.extend(r);
        starts.push((offsets[i] + t) as i32);
        split.push(k);
        if k == 0 { summary.train += 1 } else { summary.val += 1 }
    }
    let n = starts.len();
    std::fs::create_dir_all(dir)?;
    npy::write(&dir.join("base_poses.npy"), &poses, &[n, FRAMES + 1, NET_JOINTS.len(), 6])?;
    npy::write(&dir.join("base_root.npy"), &root, &[n, FRAMES + 1, 4])?;
    npy::write(&dir.join("starts.npy"), &starts, &[n])?;
    npy::write(&dir.join("split.npy"), &split, &[n])?;
    summary.seconds = started.elapsed().as_secs_f32();
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clip_and_what_was_derived_from_it_are_left_out_and_nothing_else() {
        assert!(from_clip("dataset-2_walk_normal_001", "dataset-2_walk_normal_001"));
        assert!(from_clip("dataset-2_walk_normal_001_stop042", "dataset-2_walk_normal_001"));
        assert!(!from_clip("dataset-2_walk_normal_0011", "dataset-2_walk_normal_001"));
        assert!(!from_clip("dataset-2_walk_normal_002", "dataset-2_walk_normal_001"));
    }
}
