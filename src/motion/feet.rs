//! Feet: contact detection and foot skating, the same measure for a source clip and a canonical one.
//!
//! A foot point (ankle or ball of the foot) is "near the floor" when its height above its own planted
//! height is under [`NEAR_FLOOR`] (the DIMOS / TRUMANS foot-skating convention: foot speed while
//! within 5 cm of the floor). Skating is its horizontal travel per frame at 30 fps over those frames.

use glam::Vec3;

use crate::body::{Joint, Pose, Skeleton};

/// Height above the planted height under which a foot point counts as on the floor (metres).
pub const NEAR_FLOOR: f32 = 0.05;
/// Horizontal speed under which a near-floor foot point is planted (m/s); above it the foot is
/// swinging low (shuffling), which is not contact.
pub const PLANTED_SPEED: f32 = 0.35;

/// Height above the planted height under which the ball of a foot that the source clip has down
/// counts as on the floor ([`FootTracks::with_clip_contacts`]).
pub const CLIP_DOWN_NEAR: f32 = 0.10;

/// Per-frame positions of the four foot points: left ankle, left ball, right ankle, right ball, and
/// the height of each when planted.
#[derive(Clone, Debug)]
pub struct FootTracks {
    pub points: Vec<[Vec3; 4]>,
    pub planted_height: [f32; 4],
    pub fps: f32,
    /// Per frame, whether the clip the motion was played from has the left and right foot down
    /// ([`FootTracks::with_clip_contacts`]); empty when there is no such clip.
    clip_contacts: Vec<[bool; 2]>,
}

impl FootTracks {
    pub fn new(planted_height: [f32; 4], points: Vec<[Vec3; 4]>, fps: f32) -> FootTracks {
        FootTracks { points, planted_height, fps, clip_contacts: Vec::new() }
    }

    fn height(&self, t: usize, k: usize) -> f32 {
        self.points[t][k].y - self.planted_height[k]
    }

    fn horizontal_step(&self, t: usize, k: usize) -> f32 {
        let d = self.points[t + 1][k] - self.points[t][k];
        (d.x * d.x + d.z * d.z).sqrt()
    }

    /// Mean horizontal travel (cm per 30 fps frame) of foot points while within [`NEAR_FLOOR`] of the
    /// floor in two consecutive frames, and the number of point-frames it averages.
    pub fn skating_cm_per_frame(&self) -> (f32, usize) {
        let mut sum = 0.0;
        let mut count = 0;
        for t in 0..self.points.len().saturating_sub(1) {
            for k in 0..4 {
                if self.height(t, k) < NEAR_FLOOR && self.height(t + 1, k) < NEAR_FLOOR {
                    sum += self.horizontal_step(t, k) * self.fps / 30.0;
                    count += 1;
                }
            }
        }
        (if count > 0 { 100.0 * sum / count as f32 } else { 0.0 }, count)
    }

    /// These tracks, with the foot contacts of the clip each frame was played from: a foot the clip
    /// has down is planted while near the floor (its ball within [`CLIP_DOWN_NEAR`]) however fast it
    /// moves. For the foot lock only (the metrics judge the motion as it is): the blend after a jump
    /// between clips, or the pull that keeps a walk on its route, slides a stance foot at 0.6-1 m/s,
    /// or lifts it up to 9 cm, where the speed and height tests locked none of it and let the slide
    /// show (and break one step into two of the same foot).
    pub fn with_clip_contacts(mut self, contacts: Vec<[bool; 2]>) -> FootTracks {
        self.clip_contacts = contacts;
        self
    }

    /// Whether foot point `k` is planted at frame `t`: near the floor and slow (or down in the clip).
    pub fn planted(&self, t: usize, k: usize) -> bool {
        let n = self.points.len();
        let (a, b) = if t + 1 < n { (t, t + 1) } else { (t.saturating_sub(1), t) };
        let speed = if a == b { 0.0 } else { self.horizontal_step(a, k) * self.fps };
        if self.clip_contacts.get(t).is_some_and(|c| c[k / 2]) {
            // The ankle rises in every push-off: only the ball is held down from higher up.
            return self.height(t, k) < if k % 2 == 1 { CLIP_DOWN_NEAR } else { NEAR_FLOOR };
        }
        self.height(t, k) < NEAR_FLOOR && speed < PLANTED_SPEED
    }

    /// Per frame, whether the left and right foot is planted (its ankle or its ball).
    pub fn contacts(&self) -> Vec<[bool; 2]> {
        (0..self.points.len())
            .map(|t| [self.planted(t, 0) || self.planted(t, 1), self.planted(t, 2) || self.planted(t, 3)])
            .collect()
    }
}

/// The lowest height each track reaches: the planted height of a foot point that touches the floor
/// somewhere in the clip (used for source clips, whose sole geometry we do not know).
pub fn lowest_heights(points: &[[Vec3; 4]]) -> [f32; 4] {
    let mut low = [f32::INFINITY; 4];
    for frame in points {
        for (l, p) in low.iter_mut().zip(frame) {
            *l = l.min(p.y);
        }
    }
    low.map(|l| if l.is_finite() { l } else { 0.0 })
}

const FOOT_JOINTS: [Joint; 4] = [Joint::LeftFoot, Joint::LeftToeBase, Joint::RightFoot, Joint::RightToeBase];

/// The four foot points of a canonical pose, in [`FootTracks`] order.
pub fn foot_points(skel: &Skeleton, pose: &Pose) -> [Vec3; 4] {
    let p = skel.joint_positions(pose);
    FOOT_JOINTS.map(|j| p[j as usize])
}

/// Foot tracks of canonical poses at 30 fps; planted heights are the rest heights (feet on y = 0).
pub fn canonical(skel: &Skeleton, poses: &[Pose]) -> FootTracks {
    on_floor(skel, poses, 0.0)
}

/// Foot tracks of canonical poses standing on a floor at height `floor` (a scene's).
pub fn on_floor(skel: &Skeleton, poses: &[Pose], floor: f32) -> FootTracks {
    let rest = skel.rest_positions();
    FootTracks::new(
        FOOT_JOINTS.map(|j| rest[j as usize].y + floor),
        poses.iter().map(|p| foot_points(skel, p)).collect(),
        crate::motion::clip::FPS,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tracks(xs: &[f32], y: f32) -> FootTracks {
        let points = xs.iter().map(|&x| [Vec3::new(x, y, 0.0); 4]).collect();
        FootTracks::new([0.0; 4], points, 30.0)
    }

    #[test]
    fn sliding_foot_on_the_floor_skates_and_a_lifted_one_does_not() {
        let sliding = tracks(&[0.0, 0.01, 0.02, 0.03], 0.01);
        let (cm, n) = sliding.skating_cm_per_frame();
        assert!((cm - 1.0).abs() < 1e-4, "{cm}");
        assert_eq!(n, 12);
        let lifted = tracks(&[0.0, 0.01, 0.02, 0.03], 0.2);
        assert_eq!(lifted.skating_cm_per_frame(), (0.0, 0));
        assert!(lifted.contacts().iter().all(|c| !c[0] && !c[1]));
    }

    #[test]
    fn planted_foot_is_in_contact_and_a_fast_low_one_is_not() {
        let planted = tracks(&[0.0, 0.001, 0.002], 0.0);
        assert!(planted.contacts().iter().all(|c| c[0] && c[1]));
        let shuffling = tracks(&[0.0, 0.05, 0.10], 0.0);
        assert!(shuffling.contacts().iter().all(|c| !c[0]));
    }
}
