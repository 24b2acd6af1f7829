//! Per-frame action labels of real clips, from the body's geometry within what the clip's content can
//! be (a squat clip is standing or squatting, never walking).
//!
//! Each frame first gets a settled state where it clearly is one (upright and still, walking, low,
//! lying); frames between two settled runs are the transition between them (stand -> walk is
//! `StandToWalk`, stand -> lie is `StandToLie`, ...). Thresholds are relative to the clip's own upright
//! pelvis height, so they hold for any body.

use glam::Vec3;

use super::clip::{Action, FPS};
use crate::body::{Joint, Pose, Skeleton};

/// What the content of a source clip can contain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Content {
    /// Locomotion: stand, walk and the transitions.
    Walk,
    /// Standing with a hand raised to reach or touch.
    Reach,
    Squat,
    /// Lying down from standing.
    LieDown,
    /// Getting up from lying.
    GetUp,
}

/// Speeds (m/s, root over the ground, smoothed over half a second) under which a frame is still and
/// over which it is walking.
const STILL: f32 = 0.15;
const WALKING: f32 = 0.45;

#[derive(Clone, Copy, Debug, PartialEq)]
struct Features {
    /// Pelvis height over the clip's upright pelvis height.
    height: f32,
    /// Angle of the pelvis-to-neck line from vertical, degrees.
    tilt: f32,
    speed: f32,
    /// Highest wrist over the shoulders' height (metres; > 0 is a raised hand).
    wrist_over_shoulder: f32,
}

fn features(skel: &Skeleton, poses: &[Pose]) -> Vec<Features> {
    let positions: Vec<Vec<Vec3>> = poses.iter().map(|p| skel.joint_positions(p)).collect();
    let mut heights: Vec<f32> = poses.iter().map(|p| p.root.y).collect();
    heights.sort_by(f32::total_cmp);
    let upright = heights[(heights.len() * 9 / 10).min(heights.len() - 1)].max(0.3);
    let half = (FPS * 0.25) as usize;
    (0..poses.len())
        .map(|t| {
            let p = &positions[t];
            let spine = p[Joint::Neck as usize] - p[Joint::Hips as usize];
            let tilt = spine.angle_between(Vec3::Y).to_degrees();
            let (a, b) = (t.saturating_sub(half), (t + half).min(poses.len() - 1));
            let d = poses[b].root - poses[a].root;
            let speed = if b > a { (d.x * d.x + d.z * d.z).sqrt() * FPS / (b - a) as f32 } else { 0.0 };
            let shoulders = (p[Joint::LeftArm as usize].y + p[Joint::RightArm as usize].y) * 0.5;
            let wrist = p[Joint::LeftHand as usize].y.max(p[Joint::RightHand as usize].y);
            Features { height: poses[t].root.y / upright, tilt, speed, wrist_over_shoulder: wrist - shoulders }
        })
        .collect()
}

fn settled(content: Content, f: &Features) -> Option<Action> {
    let upright = f.height > 0.9 && f.tilt < 30.0;
    let lying = f.tilt > 55.0 && f.height < 0.45;
    match content {
        Content::Walk if upright && f.speed > WALKING => Some(Action::Walk),
        Content::Walk | Content::Reach if upright && f.speed < STILL => Some(Action::Stand),
        Content::Walk | Content::Reach => None,
        Content::Squat if f.height < 0.85 => Some(Action::Squat),
        Content::Squat => Some(Action::Stand),
        Content::LieDown | Content::GetUp if lying => Some(Action::Lie),
        Content::LieDown | Content::GetUp if upright && f.speed < WALKING => Some(Action::Stand),
        Content::LieDown | Content::GetUp => None,
    }
}

/// The transition between two settled actions (or the settled action itself when they agree).
fn between(before: Option<Action>, after: Option<Action>) -> Action {
    use Action::*;
    match (before, after) {
        (Some(Stand), Some(Walk)) => StandToWalk,
        (Some(Walk), Some(Stand)) => WalkToStand,
        (Some(Stand), Some(Lie)) => StandToLie,
        (Some(Lie), Some(Stand)) => LieToStand,
        (Some(Stand), Some(Sit)) => StandToSit,
        (Some(Sit), Some(Stand)) => SitToStand,
        (Some(a), _) | (None, Some(a)) => a,
        (None, None) => Stand,
    }
}

/// One label per frame of `poses`.
pub fn label(skel: &Skeleton, poses: &[Pose], content: Content) -> Vec<Action> {
    if poses.is_empty() {
        return Vec::new();
    }
    let feats = features(skel, poses);
    let states: Vec<Option<Action>> = feats.iter().map(|f| settled(content, f)).collect();
    let mut labels = Vec::with_capacity(poses.len());
    for (t, state) in states.iter().enumerate() {
        let action = match state {
            Some(a) => *a,
            None => {
                let before = states[..t].iter().rev().find_map(|s| *s);
                let after = states[t + 1..].iter().find_map(|s| *s);
                between(before, after)
            }
        };
        // A raised hand while standing is the reach action.
        let reaching = content == Content::Reach && feats[t].wrist_over_shoulder > -0.1;
        labels.push(if reaching && matches!(action, Action::Stand) { Action::Reach } else { action });
    }
    labels
}

#[cfg(test)]
mod tests {
    use super::*;
    use Action::*;

    #[test]
    fn transitions_fill_the_frames_between_settled_states() {
        assert_eq!(between(Some(Stand), Some(Walk)), StandToWalk);
        assert_eq!(between(Some(Walk), Some(Stand)), WalkToStand);
        assert_eq!(between(Some(Stand), Some(Lie)), StandToLie);
        assert_eq!(between(Some(Lie), Some(Stand)), LieToStand);
        assert_eq!(between(Some(Walk), Some(Walk)), Walk);
        assert_eq!(between(None, Some(Lie)), Lie);
    }

    #[test]
    fn a_still_upright_body_stands_and_a_low_flat_one_lies() {
        let stand = Features { height: 1.0, tilt: 5.0, speed: 0.0, wrist_over_shoulder: -0.5 };
        assert_eq!(settled(Content::Walk, &stand), Some(Stand));
        let walk = Features { speed: 1.2, ..stand };
        assert_eq!(settled(Content::Walk, &walk), Some(Walk));
        let lying = Features { height: 0.15, tilt: 85.0, ..stand };
        assert_eq!(settled(Content::LieDown, &lying), Some(Lie));
        assert_eq!(settled(Content::Squat, &Features { height: 0.5, tilt: 45.0, ..stand }), Some(Squat));
    }
}
