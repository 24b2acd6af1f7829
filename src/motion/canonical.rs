//! A canonical [`Clip`] as a [`SourceClip`] of its own skeleton, so that every source-clip tool works
//! on it: `write_bvh(&to_source(..))` exports it as BVH, and the `cmu_mb` rig family reads it back.

use glam::Quat;

use super::clip::{Clip, FPS};
use super::source::{SourceClip, SourceFormat, SourceJoint, SourceSkeleton};
use crate::body::Skeleton;

/// The clip on `skel` (normally [`Skeleton::canonical`]): joints named, parented and offset as the
/// skeleton's, end sites from `skel.end_sites`; per frame the root joint translates to `pose.root`,
/// every other joint sits at its offset, and rotations are the pose's. Rotations that are missing,
/// zero or non-finite become the identity, as [`Skeleton::world_transforms`] reads them, so both give
/// the same joint positions. The format is `Bvh`: what the clip becomes when written.
pub fn to_source(clip: &Clip, skel: &Skeleton) -> SourceClip {
    let joints = (0..skel.len())
        .map(|j| SourceJoint {
            name: skel.names[j].clone(),
            parent: skel.parent(j),
            offset: skel.offsets[j],
            end_site: skel.end_sites.get(j).copied().flatten(),
        })
        .collect();
    let translations = clip
        .poses
        .iter()
        .map(|pose| {
            let mut t = skel.offsets.clone();
            if let Some(root) = t.first_mut() {
                *root = pose.root;
            }
            t
        })
        .collect();
    let rotations =
        clip.poses.iter().map(|pose| (0..skel.len()).map(|j| unit(pose.rotations.get(j).copied())).collect()).collect();
    SourceClip {
        name: clip.name.clone(),
        format: SourceFormat::Bvh,
        skeleton: SourceSkeleton { joints },
        fps: FPS,
        translations,
        rotations,
    }
}

/// A unit quaternion, or the identity for missing, zero or non-finite input.
fn unit(q: Option<Quat>) -> Quat {
    match q {
        Some(q) if q.is_finite() && q.length_squared() > 1e-12 => q.normalize(),
        _ => Quat::IDENTITY,
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::body::Pose;
    use crate::motion::clip::ClipMeta;

    #[test]
    fn joint_positions_match_the_canonical_fk() {
        let skel = Skeleton::canonical();
        let mut pose = Pose::rest(skel);
        pose.root = Vec3::new(0.3, 0.9, -1.0);
        pose.rotations[0] = Quat::from_rotation_y(0.7);
        pose.rotations[3] = Quat::from_rotation_x(-0.4);
        pose.rotations[5] = Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0);
        let mut short = pose.clone();
        short.rotations.truncate(10);
        let meta = ClipMeta {
            dataset: String::new(),
            files: Vec::new(),
            performer: String::new(),
            style: None,
            content: String::new(),
            licence: String::new(),
            derived: None,
        };
        let clip = Clip { name: "c".into(), meta, poses: vec![pose, short], labels: vec![], contacts: vec![] };
        let src = to_source(&clip, skel);
        src.validate().unwrap();
        assert_eq!(src.skeleton.index("Head"), skel.index("Head"));
        for (f, pose) in clip.poses.iter().enumerate() {
            let (a, b) = (skel.joint_positions(pose), src.joint_positions(f));
            for j in 0..skel.len() {
                assert!(a[j].distance(b[j]) < 1e-6, "frame {f} joint {}: {} vs {}", skel.names[j], a[j], b[j]);
            }
        }
        assert_eq!(src.end_site_positions(0).len(), skel.end_sites.iter().flatten().count());
    }
}
