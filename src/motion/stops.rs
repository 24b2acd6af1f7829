//! Derived stops and starts: the Bandai-Namco walking clips are cut from steady walking (no clip starts
//! or ends standing; measured by labelling every one), so a walker built on them alone cannot come to
//! rest. A stop is made from a real walk and a real standing pose of the same style:
//!
//! - the walk plays on with its playback rate easing from 1 to 0 over [`EASE_FRAMES`] frames (time
//!   warping keeps each foot where the clip put it, so nothing slides), timed so that it comes to rest
//!   at mid-stance, where the feet pass each other;
//! - then the body blends into the standing pose over [`SETTLE_FRAMES`] frames (the swing foot comes down
//!   beside the stance foot), and holds it.
//!
//! A start is the same in the other order: the standing pose held, blended into a mid-stance frame, and
//! the walk's rate easing from 0 to 1. Both say in their metadata that they are derived and from what.

use glam::Vec3;

use super::clip::{Action, Clip, ClipMeta};
use super::{feet, smoothstep};
use crate::body::{Joint, Pose, Skeleton};

/// Frames over which the playback rate eases to rest (or from rest).
pub const EASE_FRAMES: usize = 30;
/// Frames of the blend between mid-stance and the standing pose.
pub const SETTLE_FRAMES: usize = 12;
/// Frames the standing pose is held.
const HOLD_FRAMES: usize = 24;

/// The clip's pose at fractional frame `t` (root lerped, rotations slerped).
fn sample(poses: &[Pose], t: f32) -> Pose {
    let i = (t.floor() as usize).min(poses.len() - 1);
    let j = (i + 1).min(poses.len() - 1);
    let w = t - i as f32;
    poses[i].blend(&poses[j], w)
}

/// Frames of `walk` at mid-stance (the ankles closest on the floor, a local minimum), at least
/// `margin` frames from either end.
pub fn mid_stances(skel: &Skeleton, walk: &[Pose], margin: usize) -> Vec<usize> {
    let gap: Vec<f32> = walk
        .iter()
        .map(|p| {
            let j = skel.joint_positions(p);
            let d = j[Joint::LeftFoot as usize] - j[Joint::RightFoot as usize];
            Vec3::new(d.x, 0.0, d.z).length()
        })
        .collect();
    (margin.max(1)..walk.len().saturating_sub(margin.max(1)))
        .filter(|&t| gap[t] <= gap[t - 1] && gap[t] < gap[t + 1])
        .collect()
}

/// `stand` placed where `at` is, facing as it faces, on the same floor.
fn standing_at(stand: &Pose, at: &Pose) -> Pose {
    let mut p = stand.with_heading(at.facing() + (stand.heading() - stand.facing()));
    p.root = Vec3::new(at.root.x, stand.root.y, at.root.z);
    p
}

/// Played from `start` with a rate easing 1 -> 0 (`slowing`) or 0 -> 1: the poses and where it ends.
fn eased(poses: &[Pose], start: f32, slowing: bool) -> (Vec<Pose>, f32) {
    let mut t = start;
    let mut out = Vec::with_capacity(EASE_FRAMES);
    for k in 0..EASE_FRAMES {
        let u = (k as f32 + 0.5) / EASE_FRAMES as f32;
        let rate = if slowing { 1.0 - smoothstep(u) } else { smoothstep(u) };
        t += rate;
        out.push(sample(poses, t));
    }
    (out, t)
}

/// Source frames the eased playback covers (the integral of the rate: half the frames).
const EASED_SPAN: f32 = EASE_FRAMES as f32 * 0.5;

fn derived_clip(
    walk: &Clip,
    name: String,
    how: String,
    poses: Vec<Pose>,
    labels: Vec<Action>,
    skel: &Skeleton,
) -> Clip {
    let contacts = feet::canonical(skel, &poses).contacts();
    let meta = ClipMeta { derived: Some(how), ..walk.meta.clone() };
    Clip { name, meta, poses, labels, contacts }
}

/// A stop coming to rest at mid-stance frame `rest` of `walk`, then standing as `stand` (a real
/// standing frame; `stand_from` names its clip). `None` when `rest` is too near the clip's start.
pub fn stop(skel: &Skeleton, walk: &Clip, rest: usize, stand: &Pose, stand_from: &str) -> Option<Clip> {
    let start = (rest as f32 - EASED_SPAN).floor();
    if start < 1.0 {
        return None;
    }
    let lead = (start as usize).saturating_sub(10);
    let mut poses: Vec<Pose> = walk.poses[lead..=start as usize].to_vec();
    let mut labels = vec![Action::Walk; poses.len()];
    let (slowing, _) = eased(&walk.poses, start, true);
    labels.extend(std::iter::repeat_n(Action::WalkToStand, slowing.len()));
    poses.extend(slowing);
    let last = poses.last()?.clone();
    let standing = standing_at(stand, &last);
    for k in 1..=SETTLE_FRAMES {
        poses.push(last.blend(&standing, smoothstep(k as f32 / SETTLE_FRAMES as f32)));
        labels.push(Action::WalkToStand);
    }
    poses.extend(std::iter::repeat_n(standing, HOLD_FRAMES));
    labels.extend(std::iter::repeat_n(Action::Stand, HOLD_FRAMES));
    let how = format!(
        "derived: a stop from the real walk {} (playback eased from full speed to rest over {EASE_FRAMES} frames, at rest at \
         its mid-stance frame {rest}), then blended over {SETTLE_FRAMES} frames into the real standing pose of {stand_from}; \
         not a performed stop",
        walk.name
    );
    Some(derived_clip(walk, format!("{}_stop{rest:03}", walk.name), how, poses, labels, skel))
}

/// A start from `stand` into `walk` at its mid-stance frame `from`, easing up to full speed.
/// `None` when the walk does not go on long enough after `from`.
pub fn start(skel: &Skeleton, walk: &Clip, from: usize, stand: &Pose, stand_from: &str) -> Option<Clip> {
    let (rising, end) = eased(&walk.poses, from as f32, false);
    let tail = end.ceil() as usize + 20;
    if tail >= walk.poses.len() {
        return None;
    }
    let first = &walk.poses[from];
    let standing = standing_at(stand, first);
    let mut poses = vec![standing.clone(); HOLD_FRAMES];
    let mut labels = vec![Action::Stand; HOLD_FRAMES];
    for k in 1..=SETTLE_FRAMES {
        poses.push(standing.blend(first, smoothstep(k as f32 / SETTLE_FRAMES as f32)));
        labels.push(Action::StandToWalk);
    }
    labels.extend(std::iter::repeat_n(Action::StandToWalk, rising.len()));
    poses.extend(rising);
    // The walk then plays on at full speed, so a walker can search its way out of the start.
    for k in 1..=tail - end.ceil() as usize {
        poses.push(sample(&walk.poses, end + k as f32));
        labels.push(Action::Walk);
    }
    let how = format!(
        "derived: a start from the real standing pose of {stand_from}, blended over {SETTLE_FRAMES} frames into the \
         mid-stance frame {from} of the real walk {}, whose playback then eases from rest to full speed over \
         {EASE_FRAMES} frames; not a performed start",
        walk.name
    );
    Some(derived_clip(walk, format!("{}_start{from:03}", walk.name), how, poses, labels, skel))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    /// A stylised walk: the legs swing in antiphase at one cycle per second, the root moves 1.2 m/s.
    fn walk() -> Clip {
        let skel = Skeleton::canonical();
        let poses: Vec<Pose> = (0..150)
            .map(|t| {
                let phase = t as f32 / 30.0 * std::f32::consts::TAU;
                let mut p = Pose::rest(skel);
                p.root.z += 1.2 * t as f32 / 30.0;
                p.rotations[Joint::LeftUpLeg as usize] = Quat::from_rotation_x(0.4 * phase.sin());
                p.rotations[Joint::RightUpLeg as usize] = Quat::from_rotation_x(-0.4 * phase.sin());
                p
            })
            .collect();
        let meta = ClipMeta::made_up("normal");
        let n = poses.len();
        Clip { name: "w".into(), meta, poses, labels: vec![Action::Walk; n], contacts: vec![[true; 2]; n] }
    }

    #[test]
    fn a_stop_slows_to_rest_and_stands_and_a_start_rises_to_walking_speed() {
        let skel = Skeleton::canonical();
        let w = walk();
        let mids = mid_stances(skel, &w.poses, 20);
        assert!(mids.len() >= 4, "{mids:?}");
        let stand = Pose::rest(skel);
        let s = stop(skel, &w, mids[2], &stand, "rest").unwrap();
        let speed = |c: &Clip, t: usize| (c.poses[t + 1].root - c.poses[t].root).length() * 30.0;
        let n = s.poses.len();
        assert!(speed(&s, 0) > 1.0, "walks in");
        assert!(speed(&s, n - 2) < 1e-4, "and stands still at the end");
        assert!((1..n - 1).all(|t| (speed(&s, t) - speed(&s, t - 1)).abs() < 0.2), "without a jolt");
        assert_eq!(s.labels.last(), Some(&Action::Stand));
        assert!(s.meta.derived.as_deref().unwrap().contains("not a performed stop"));
        let g = start(skel, &w, mids[0], &stand, "rest").unwrap();
        let m = g.poses.len();
        assert!(speed(&g, 0) < 1e-4 && speed(&g, m - 2) > 1.0);
        assert_eq!(g.labels[0], Action::Stand);
        assert_eq!(g.labels.last(), Some(&Action::Walk));
    }
}
