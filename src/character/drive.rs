//! A pose of the fitted body on the user's rig. Each rig joint turns with the canonical joint that
//! drives it, from where the canonical rest pose put it: world rotation `W(driver) * posed_rotation`.
//! The rig's own bone offsets place the joints (its proportions are the fitted skeleton's), and the
//! whole rig is shifted so that its pelvis is the pose's.

use glam::{Quat, Vec3};

use super::Character;
use crate::body::{Joint, Pose, Skeleton};

impl Character {
    /// World rotation and position of every rig joint (scene frame) for `pose` on [`Character::body`].
    pub fn rig_world(&self, pose: &Pose) -> Vec<(Quat, Vec3)> {
        let f = &self.fitted;
        let world = self.body.skeleton.world_transforms(pose);
        let n = self.rig.joints.len();
        let mut out: Vec<(Quat, Vec3)> = Vec::with_capacity(n);
        for j in 0..n {
            let (_, w, _) = world[f.driver[j]].to_scale_rotation_translation();
            let rotation = (w * f.posed_rotation[j]).normalize();
            let position = match self.rig.joints[j].parent {
                Some(p) => {
                    let (pr, pp) = out[p];
                    pp + pr * (f.posed_rotation[p].inverse() * (f.posed_position[j] - f.posed_position[p]))
                }
                None => f.posed_position[j],
            };
            out.push((rotation, position));
        }
        let hips = self.map.get(Joint::Hips).expect("checked mapping");
        let shift = Vec3::from(world[Joint::Hips as usize].translation) - out[hips].1;
        out.iter_mut().for_each(|(_, p)| *p += shift);
        out
    }

    /// `pose` on [`Character::rig_skeleton`]: the rig's world-aligned skeleton (its file rest pose,
    /// rest rotations taken out), root position and local rotations.
    pub fn rig_pose(&self, pose: &Pose) -> Pose {
        let f = &self.fitted;
        let world = self.rig_world(pose);
        // A joint's turn from its file rest: what a world-aligned rest frame carries.
        let delta: Vec<Quat> =
            world.iter().zip(&f.rest_rotation).map(|((w, _), r)| (*w * r.inverse()).normalize()).collect();
        let rotations = (0..world.len())
            .map(|j| match self.rig.joints[j].parent {
                Some(p) => (delta[p].inverse() * delta[j]).normalize(),
                None => delta[j],
            })
            .collect();
        Pose { root: world[0].1, rotations }
    }

    /// The rig as a world-aligned [`Skeleton`] in the canonical frame: its joints' names and
    /// hierarchy, offsets from the file's rest pose.
    pub fn rig_skeleton(&self) -> Skeleton {
        let f = &self.fitted;
        let joints = &self.rig.joints;
        Skeleton {
            names: joints.iter().map(|j| j.name.clone()).collect(),
            parents: joints.iter().map(|j| j.parent).collect(),
            offsets: (0..joints.len())
                .map(|j| joints[j].parent.map_or(f.rest_position[j], |p| f.rest_position[j] - f.rest_position[p]))
                .collect(),
            end_sites: vec![None; joints.len()],
        }
    }
}
