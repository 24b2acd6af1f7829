//! Inertialised transitions (Bollo, "Inertialization", GDC 2018; Holden's offset form): when playback
//! jumps from one clip frame to another, the difference between the pose shown and the new frame is
//! kept as an offset that decays to zero with a critically damped spring, so the pose and its velocity
//! stay continuous and the new clip takes over within a few tenths of a second.

use glam::{Quat, Vec3};

use crate::body::{ARM_JOINTS, Pose};

/// Half-life of the offsets (seconds): half the difference is gone after this long.
pub const HALF_LIFE: f32 = 0.12;

/// The fastest an arm's rotation offset may decay in a [`Inertializer::gentle_arms`] transition (rad/s, at
/// the spring's peak speed): a larger offset takes longer than [`HALF_LIFE`]. At a fixed half-life a
/// 1.5 rad shoulder difference into a squat entry swung the hand 0.25 m a frame, faster than any real
/// clip's arm.
pub const MAX_OFFSET_SPEED: f32 = 4.0;

/// Per joint a rotation offset (scaled angle-axis), its angular velocity and its spring's rate, and
/// the root height's offset and velocity.
#[derive(Clone, Debug, Default)]
pub struct Inertializer {
    rot: Vec<(Vec3, Vec3, f32)>,
    height: (f32, f32),
    /// Whether each joint's offset decays no faster than [`MAX_OFFSET_SPEED`] (none: all at [`HALF_LIFE`]).
    gentle: Vec<bool>,
}

/// The spring rate of [`HALF_LIFE`].
fn rate() -> f32 {
    2.0 * std::f32::consts::LN_2 / HALF_LIFE
}

/// `(x, v)` after `dt` of a critically damped spring of rate `y` pulling `x` to zero (exact step).
fn decay(x: f32, v: f32, y: f32, dt: f32) -> (f32, f32) {
    let j1 = v + x * y;
    let e = (-y * dt).exp();
    (e * (x + j1 * dt), e * (v - j1 * y * dt))
}

fn decay3(x: Vec3, v: Vec3, y: f32, dt: f32) -> (Vec3, Vec3) {
    let (ax, av) = decay(x.x, v.x, y, dt);
    let (bx, bv) = decay(x.y, v.y, y, dt);
    let (cx, cv) = decay(x.z, v.z, y, dt);
    (Vec3::new(ax, bx, cx), Vec3::new(av, bv, cv))
}

/// The shortest rotation `q` as a scaled angle-axis vector.
pub fn log(q: Quat) -> Vec3 {
    let q = if q.w < 0.0 { -q } else { q };
    let (axis, angle) = q.to_axis_angle();
    if angle.is_finite() && axis.is_finite() { axis * angle } else { Vec3::ZERO }
}

pub fn exp(v: Vec3) -> Quat {
    let angle = v.length();
    if angle < 1e-8 { Quat::IDENTITY } else { Quat::from_axis_angle(v / angle, angle) }
}

/// Angular velocity (rad/s, scaled angle-axis) from `a` to `b` over `dt`.
pub fn angular_velocity(a: Quat, b: Quat, dt: f32) -> Vec3 {
    log(b * a.inverse()) / dt
}

impl Inertializer {
    /// Transitions whose large arm offsets decay no faster than [`MAX_OFFSET_SPEED`]: into and out of
    /// an entry or exit clip, whose first frame can be far from the pose shown. Only the arms: the legs
    /// are held by the foot IK, and a lingering leg offset fought it (0.28-0.35 m knee pops); not the
    /// walker's jumps either, between frames matched to the pose.
    pub fn gentle_arms() -> Inertializer {
        let mut gentle = vec![false; crate::body::JOINT_COUNT];
        for j in ARM_JOINTS {
            gentle[j as usize] = true;
        }
        Inertializer { gentle, ..Default::default() }
    }

    /// Starts (or restarts) a transition: `shown` (with its per-frame velocities `shown_vel`, rad/s
    /// per joint and m/s of the root height) is what is on screen now, `next` and `next_vel` the frame
    /// playback jumps to. Any offset still decaying is folded in, since `shown` already includes it.
    pub fn start(&mut self, shown: &Pose, shown_vel: &[Vec3], next: &Pose, next_vel: &[Vec3], height_vel: [f32; 2]) {
        let n = shown.rotations.len().min(next.rotations.len());
        self.rot = (0..n)
            .map(|j| {
                let off = log(shown.rotations[j] * next.rotations[j].inverse());
                let vel = shown_vel.get(j).copied().unwrap_or_default() - next_vel.get(j).copied().unwrap_or_default();
                // From rest the spring's peak speed is offset * rate / e.
                let y = if self.gentle.get(j).copied().unwrap_or(false) {
                    rate().min(std::f32::consts::E * MAX_OFFSET_SPEED / off.length().max(1e-6))
                } else {
                    rate()
                };
                (off, vel, y)
            })
            .collect();
        self.height = (shown.root.y - next.root.y, height_vel[0] - height_vel[1]);
    }

    /// The offsets added to `pose` (a frame of the clip now playing).
    pub fn apply(&self, pose: &mut Pose) {
        for (q, (off, ..)) in pose.rotations.iter_mut().zip(&self.rot) {
            *q = (exp(*off) * *q).normalize();
        }
        pose.root.y += self.height.0;
    }

    /// Advances the decay by `dt` seconds.
    pub fn step(&mut self, dt: f32) {
        for r in &mut self.rot {
            (r.0, r.1) = decay3(r.0, r.1, r.2, dt);
        }
        self.height = decay(self.height.0, self.height.1, rate(), dt);
    }

    /// The largest rotation offset left (radians).
    #[cfg(test)]
    fn remaining(&self) -> f32 {
        self.rot.iter().map(|(o, ..)| o.length()).fold(self.height.0.abs(), f32::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::Skeleton;

    #[test]
    fn the_offset_starts_at_the_shown_pose_and_decays_to_the_new_clip() {
        let skel = Skeleton::canonical();
        let shown = Pose::rest(skel);
        let mut next = Pose::rest(skel);
        next.rotations[3] = Quat::from_rotation_x(1.0);
        next.root.y -= 0.2;
        let zero = vec![Vec3::ZERO; skel.len()];
        let mut inert = Inertializer::default();
        inert.start(&shown, &zero, &next, &zero, [0.0, 0.0]);
        let mut first = next.clone();
        inert.apply(&mut first);
        assert!(first.rotations[3].angle_between(shown.rotations[3]) < 1e-4);
        assert!((first.root.y - shown.root.y).abs() < 1e-5);
        let mut last = f32::INFINITY;
        for _ in 0..30 {
            inert.step(1.0 / 30.0);
            let left = inert.remaining();
            assert!(left <= last + 1e-6, "the offset never grows back without velocity");
            last = left;
        }
        assert!(last < 0.02, "after a second the new clip plays: {last}");
    }

    #[test]
    fn a_large_arm_offset_takes_longer_to_decay_than_a_small_one() {
        let skel = Skeleton::canonical();
        let zero = vec![Vec3::ZERO; skel.len()];
        let (arm, knee) = (crate::body::Joint::LeftArm as usize, crate::body::Joint::LeftLeg as usize);
        let moving = |joint: usize, angle: f32| {
            let shown = Pose::rest(skel);
            let mut next = Pose::rest(skel);
            next.rotations[joint] = Quat::from_rotation_x(angle);
            let mut inert = Inertializer::gentle_arms();
            inert.start(&shown, &zero, &next, &zero, [0.0, 0.0]);
            let (mut last, mut speed) = (angle, 0.0f32);
            for _ in 0..60 {
                inert.step(1.0 / 30.0);
                speed = speed.max((last - inert.remaining()) * 30.0);
                last = inert.remaining();
            }
            speed
        };
        let fastest = |angle: f32| moving(arm, angle);
        // A small offset decays at the half-life's pace; a large one no faster than the cap; the legs
        // (held by the foot IK) always at the half-life's.
        assert!(moving(knee, 2.0) > 2.0 * MAX_OFFSET_SPEED);
        assert!(fastest(0.2) < fastest(0.6) && fastest(0.6) < MAX_OFFSET_SPEED);
        assert!(fastest(2.0) <= MAX_OFFSET_SPEED * 1.02, "{}", fastest(2.0));
        assert!(fastest(2.0) > MAX_OFFSET_SPEED * 0.9);
    }

    #[test]
    fn log_and_exp_invert_each_other() {
        for v in [Vec3::new(0.3, -1.2, 0.5), Vec3::new(0.0, 3.0, 0.0), Vec3::ZERO] {
            assert!(log(exp(v)).distance(v) < 1e-4, "{v}");
        }
    }
}
