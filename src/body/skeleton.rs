//! The joint hierarchy and forward kinematics.
//!
//! Rest frames are world-aligned: at rest every local rotation is the identity and a joint sits at its
//! parent plus its offset, so a local rotation means the same thing on every joint (a rotation in the
//! world axes of the rest pose) and the inverse bind matrix is only `translate(-rest position)`.

use glam::{Affine3A, Mat4, Quat, Vec3};

#[cfg(test)]
use super::joints::JOINT_COUNT;
use super::joints::Joint;
use super::model::BodyModel;
use super::pose::Pose;

/// The skeleton of a body: names, hierarchy, rest offsets (metres, Y up, facing +Z).
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    pub names: Vec<String>,
    /// `parents[j] < j`: parents come first.
    pub parents: Vec<Option<usize>>,
    /// Rest position relative to the parent; for the root, its rest world position.
    pub offsets: Vec<Vec3>,
    /// For leaf joints (head top, toe tips, finger tips), where the bone ends, relative to the joint.
    pub end_sites: Vec<Option<Vec3>>,
}

impl Skeleton {
    /// The canonical body's skeleton (from the embedded `assets/body/body.glb`).
    pub fn canonical() -> &'static Skeleton {
        &BodyModel::canonical().skeleton
    }

    pub fn len(&self) -> usize {
        self.names.len()
    }

    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    pub fn parent(&self, j: usize) -> Option<usize> {
        self.parents.get(j).copied().flatten()
    }

    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// World positions at rest.
    pub fn rest_positions(&self) -> Vec<Vec3> {
        let mut rest: Vec<Vec3> = Vec::with_capacity(self.len());
        for (j, &offset) in self.offsets.iter().enumerate() {
            let base = self.parent(j).and_then(|p| rest.get(p).copied()).unwrap_or(Vec3::ZERO);
            rest.push(base + offset);
        }
        rest
    }

    /// `world_j = world_parent * T(offset_j) * R(rot_j)`; the root is `T(pose.root) * R(rot_0)`.
    /// Missing or degenerate rotations count as the identity; rotations are normalised.
    pub fn world_transforms(&self, pose: &Pose) -> Vec<Affine3A> {
        let mut world: Vec<Affine3A> = Vec::with_capacity(self.len());
        for (j, &offset) in self.offsets.iter().enumerate() {
            let r = unit(pose.rotations.get(j).copied());
            let transform = match self.parent(j).and_then(|p| world.get(p)) {
                Some(parent) => *parent * Affine3A::from_rotation_translation(r, offset),
                None if j == 0 => Affine3A::from_rotation_translation(r, pose.root),
                // A parent listed after its child: treat the offset as a world position.
                None => Affine3A::from_rotation_translation(r, offset),
            };
            world.push(transform);
        }
        world
    }

    pub fn joint_positions(&self, pose: &Pose) -> Vec<Vec3> {
        self.world_transforms(pose).iter().map(|w| Vec3::from(w.translation)).collect()
    }

    /// Per joint `world * inverse bind`, the matrices linear blend skinning applies to rest vertices.
    pub fn skin_matrices(&self, pose: &Pose) -> Vec<Mat4> {
        self.world_transforms(pose)
            .iter()
            .zip(self.rest_positions())
            .map(|(w, rest)| Mat4::from(*w) * Mat4::from_translation(-rest))
            .collect()
    }

    /// Hip joint to ankle at rest (thigh plus shin, both legs averaged): the scale for strides.
    pub fn leg_length(&self) -> f32 {
        let leg = |hip: Joint, knee: Joint, ankle: Joint| -> Option<f32> {
            let (_, k, a) = (self.index(hip.name())?, self.index(knee.name())?, self.index(ankle.name())?);
            Some(self.offsets.get(k)?.length() + self.offsets.get(a)?.length())
        };
        let legs: Vec<f32> = [
            leg(Joint::LeftUpLeg, Joint::LeftLeg, Joint::LeftFoot),
            leg(Joint::RightUpLeg, Joint::RightLeg, Joint::RightFoot),
        ]
        .into_iter()
        .flatten()
        .collect();
        if legs.is_empty() { 0.0 } else { legs.iter().sum::<f32>() / legs.len() as f32 }
    }
}

/// A unit quaternion, or the identity for missing, zero or non-finite input.
fn unit(q: Option<Quat>) -> Quat {
    match q {
        Some(q) if q == Quat::IDENTITY => q,
        Some(q) if q.is_finite() && q.length_squared() > 1e-12 => q.normalize(),
        _ => Quat::IDENTITY,
    }
}

#[cfg(test)]
mod tests {
    use std::f32::consts::FRAC_PI_2;

    use super::*;

    #[test]
    fn rest_skin_matrices_are_the_identity() {
        let skel = Skeleton::canonical();
        for m in skel.skin_matrices(&Pose::rest(skel)) {
            assert_eq!(m, Mat4::IDENTITY);
        }
        assert_eq!(skel.joint_positions(&Pose::rest(skel)), skel.rest_positions());
    }

    #[test]
    fn thigh_turned_about_x_swings_the_knee_back() {
        let skel = Skeleton::canonical();
        let (hip, knee, ankle) = (Joint::LeftUpLeg.index(), Joint::LeftLeg.index(), Joint::LeftFoot.index());
        let mut pose = Pose::rest(skel);
        pose.rotations[hip] = Quat::from_rotation_x(FRAC_PI_2);
        let rest = skel.rest_positions();
        let posed = skel.joint_positions(&pose);
        // R_x(90 deg) maps (x, y, z) to (x, -z, y): the downward thigh points backwards (-Z).
        let o = skel.offsets[knee];
        let expected = rest[hip] + Vec3::new(o.x, -o.z, o.y);
        assert!((posed[knee] - expected).length() < 1e-6, "knee {} expected {expected}", posed[knee]);
        assert!(posed[knee].z < rest[hip].z - 0.35, "the knee went behind the hip");
        let o = skel.offsets[ankle];
        assert!((posed[ankle] - (expected + Vec3::new(o.x, -o.z, o.y))).length() < 1e-6);
        // Nothing else moved.
        for j in (0..JOINT_COUNT).filter(|&j| !(hip + 1..=hip + 3).contains(&j)) {
            assert_eq!(posed[j], rest[j], "joint {}", skel.names[j]);
        }
    }

    #[test]
    fn root_rotation_and_translation() {
        let skel = Skeleton::canonical();
        let mut pose = Pose::rest(skel);
        pose.root = Vec3::new(1.0, 0.5, -2.0);
        pose.rotations[0] = Quat::from_rotation_y(FRAC_PI_2);
        let head = skel.joint_positions(&pose)[Joint::Head.index()];
        let rest = skel.rest_positions();
        let d = rest[Joint::Head.index()] - rest[0];
        let expected = pose.root + Vec3::new(d.z, d.y, -d.x);
        assert!((head - expected).length() < 1e-5, "head {head} expected {expected}");
    }

    #[test]
    fn leg_length_is_thigh_plus_shin() {
        let skel = Skeleton::canonical();
        let rest = skel.rest_positions();
        let hip_to_ankle = rest[Joint::LeftUpLeg.index()].distance(rest[Joint::LeftFoot.index()]);
        let leg = skel.leg_length();
        assert!(leg >= hip_to_ankle && leg < hip_to_ankle + 0.01, "{leg} vs straight {hip_to_ankle}");
        assert!((0.7..0.9).contains(&leg), "{leg}");
    }

    #[test]
    fn short_or_bad_rotations_count_as_identity() {
        let skel = Skeleton::canonical();
        let rest = skel.rest_positions();
        let mut pose = Pose::rest(skel);
        pose.rotations.truncate(3);
        pose.rotations[2] = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
        assert_eq!(skel.joint_positions(&pose), rest);
        pose.rotations[2] = Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0);
        assert_eq!(skel.joint_positions(&pose), rest);
    }
}
