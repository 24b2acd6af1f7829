//! A pose: root position plus one local rotation per joint.

use glam::{Quat, Vec3};

use super::skeleton::Skeleton;

#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    /// World position of the root (Hips).
    pub root: Vec3,
    /// Local rotation per joint (relative to the world-aligned rest frame), `JOINT_COUNT` of them.
    pub rotations: Vec<Quat>,
}

impl Pose {
    /// `self` moved `w` of the way to `other` (0: self, 1: other): root lerped, rotations slerped.
    pub fn blend(&self, other: &Pose, w: f32) -> Pose {
        Pose {
            root: self.root.lerp(other.root, w),
            rotations: self.rotations.iter().zip(&other.rotations).map(|(x, y)| x.slerp(*y, w).normalize()).collect(),
        }
    }

    /// The rest pose: root at its rest position (hips height above feet on y = 0), identity rotations.
    pub fn rest(skel: &Skeleton) -> Pose {
        Pose { root: skel.offsets.first().copied().unwrap_or(Vec3::ZERO), rotations: vec![Quat::IDENTITY; skel.len()] }
    }

    fn root_rotation(&self) -> Quat {
        self.rotations.first().copied().unwrap_or(Quat::IDENTITY)
    }

    /// Yaw of the Hips' +Z axis projected on the floor, `atan2(x, z)`: 0 faces +Z, +pi/2 faces +X
    /// (the `pose_scoring` Candidate convention). Ill-defined (0) when the Hips' +Z is vertical.
    pub fn heading(&self) -> f32 {
        let f = self.root_rotation() * Vec3::Z;
        f.x.atan2(f.z)
    }

    /// Yaw the body faces, `atan2(x, z)` like [`Pose::heading`], from the Hips' left-right (+X) axis:
    /// it stays horizontal when the body lies on its back or bends forward, where the Hips' +Z does not.
    pub fn facing(&self) -> f32 {
        let x = self.root_rotation() * Vec3::X;
        (-x.z).atan2(x.x)
    }

    /// The whole pose turned by `angle` about the world +Y axis through the origin (root position and
    /// root rotation): apply to every frame of a clip to rotate the clip.
    pub fn rotate_about_y(&self, angle: f32) -> Pose {
        let q = Quat::from_rotation_y(angle);
        let mut pose = self.clone();
        pose.root = q * self.root;
        if let Some(r) = pose.rotations.first_mut() {
            *r = (q * *r).normalize();
        }
        pose
    }

    /// The pose turned in place (about the vertical through its root) so that `heading()` is `heading`.
    pub fn with_heading(&self, heading: f32) -> Pose {
        let mut pose = self.rotate_about_y(heading - self.heading());
        pose.root = self.root;
        pose
    }
}

/// The angle (radians, 0 to pi) between the way a body at yaw `yaw` (`atan2(x, z)`, as
/// [`Pose::heading`] and [`Pose::facing`]) faces and the direction `dir` (unit x, z).
pub fn turn_from(yaw: f32, dir: glam::Vec2) -> f32 {
    let (sin, cos) = yaw.sin_cos();
    glam::Vec2::new(sin, cos).dot(dir).clamp(-1.0, 1.0).acos()
}

#[cfg(test)]
mod tests {
    use std::f32::consts::PI;

    use super::*;

    fn wrap(a: f32) -> f32 {
        (a + PI).rem_euclid(2.0 * PI) - PI
    }

    #[test]
    fn facing_is_the_heading_upright_and_stays_defined_lying_on_the_back() {
        let rest = Pose::rest(Skeleton::canonical());
        for k in -6..=6 {
            let a = k as f32 * 0.5;
            let turned = rest.rotate_about_y(a);
            assert!(wrap(turned.facing() - a).abs() < 1e-4, "{a}: {}", turned.facing());
            assert!(wrap(turned.facing() - turned.heading()).abs() < 1e-4);
            // On its back: the Hips' +Z points up, so heading says nothing; facing still does.
            let mut lying = turned.clone();
            lying.rotations[0] = Quat::from_rotation_y(a) * Quat::from_rotation_x(-PI / 2.0);
            assert!(wrap(lying.facing() - a).abs() < 1e-4, "{a}: {}", lying.facing());
        }
    }

    #[test]
    fn heading_follows_rotate_about_y() {
        let rest = Pose::rest(Skeleton::canonical());
        assert_eq!(rest.heading(), 0.0);
        for k in -12..=12 {
            let a = k as f32 * 0.5;
            let turned = rest.rotate_about_y(a);
            let d = wrap(turned.heading() - a);
            assert!(d.abs() < 1e-5, "angle {a}: heading {}", turned.heading());
            // About the world origin: the root circles it at the same height.
            assert!((turned.root.length() - rest.root.length()).abs() < 1e-6);
            assert!((turned.root.y - rest.root.y).abs() < 1e-6);
        }
        let quarter = rest.rotate_about_y(PI / 2.0);
        let facing = quarter.rotations[0] * Vec3::Z;
        assert!(facing.abs_diff_eq(Vec3::X, 1e-6), "+pi/2 faces +X, got {facing}");
    }

    #[test]
    fn with_heading_turns_in_place() {
        let mut pose = Pose::rest(Skeleton::canonical());
        pose.root = Vec3::new(2.0, 0.9, -1.0);
        pose.rotations[0] = Quat::from_rotation_x(0.3) * Quat::from_rotation_y(1.0);
        for h in [-3.0, -1.0, 0.0, 0.5, 2.5] {
            let turned = pose.with_heading(h);
            assert_eq!(turned.root, pose.root);
            assert!(wrap(turned.heading() - h).abs() < 1e-5, "{h} -> {}", turned.heading());
            assert_eq!(turned.rotations[1..], pose.rotations[1..]);
        }
        let empty = Pose { root: Vec3::ONE, rotations: Vec::new() };
        assert_eq!((empty.heading(), empty.with_heading(1.0)), (0.0, empty.clone()));
    }
}
