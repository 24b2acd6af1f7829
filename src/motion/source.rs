//! The common imported clip: a source skeleton (whatever joints the file has) and its per-frame local
//! transforms, in metres, Y up, right-handed, whatever the file's own units were.

use glam::{Affine3A, Quat, Vec3};
use serde::{Deserialize, Serialize};

use super::error::MotionError;

/// The file format a clip came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum SourceFormat {
    Bvh,
    Amc,
    DeepMimic,
}

#[derive(Clone, Debug, PartialEq)]
pub struct SourceJoint {
    pub name: String,
    /// Parents come before children.
    pub parent: Option<usize>,
    /// Metres, in the parent's joint frame, at rest.
    pub offset: Vec3,
    /// Metres, in this joint's frame: BVH "End Site", ASF bone end of a leaf, DeepMimic wrist/toe/head tip.
    pub end_site: Option<Vec3>,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct SourceSkeleton {
    pub joints: Vec<SourceJoint>,
}

impl SourceSkeleton {
    pub fn index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }
}

/// Frame rates a motion file may have (frames per second): outside them it is no capture, and
/// resampling it would ask for absurd numbers of frames.
pub const FPS_RANGE: std::ops::RangeInclusive<f32> = 1.0..=1000.0;

#[derive(Clone, Debug)]
pub struct SourceClip {
    /// The file stem.
    pub name: String,
    pub format: SourceFormat,
    pub skeleton: SourceSkeleton,
    pub fps: f32,
    /// Per frame, per joint: local translation (the offset unless the format animates it; metres).
    pub translations: Vec<Vec<Vec3>>,
    /// Per frame, per joint: local rotation.
    pub rotations: Vec<Vec<Quat>>,
}

impl SourceClip {
    pub fn frame_count(&self) -> usize {
        self.rotations.len()
    }

    /// World transform of every joint: world_j = world_parent * T(translation_j) * R(rotation_j), the root's
    /// parent being the identity. Panics if `frame >= frame_count()` (an index, like slice indexing).
    pub fn world_transforms(&self, frame: usize) -> Vec<Affine3A> {
        let (t, r) = (&self.translations[frame], &self.rotations[frame]);
        let mut world: Vec<Affine3A> = Vec::with_capacity(self.skeleton.joints.len());
        for (j, joint) in self.skeleton.joints.iter().enumerate() {
            let local = Affine3A::from_rotation_translation(r[j], t[j]);
            // Parents come before children, so world[p] is already there.
            world.push(match joint.parent {
                Some(p) => world[p] * local,
                None => local,
            });
        }
        world
    }

    pub fn joint_positions(&self, frame: usize) -> Vec<Vec3> {
        self.world_transforms(frame).iter().map(|w| Vec3::from(w.translation)).collect()
    }

    /// World positions of end sites, as (joint index, position).
    pub fn end_site_positions(&self, frame: usize) -> Vec<(usize, Vec3)> {
        let world = self.world_transforms(frame);
        self.skeleton
            .joints
            .iter()
            .enumerate()
            .filter_map(|(j, joint)| joint.end_site.map(|e| (j, world[j].transform_point3(e))))
            .collect()
    }

    pub fn duration_s(&self) -> f32 {
        self.frame_count() as f32 / self.fps
    }

    /// Multiply every length (offsets, end sites, translations) by `s`: how importers convert to metres.
    pub fn scale_lengths(&mut self, s: f32) {
        for j in &mut self.skeleton.joints {
            j.offset *= s;
            j.end_site = j.end_site.map(|e| e * s);
        }
        for frame in &mut self.translations {
            for t in frame {
                *t *= s;
            }
        }
    }

    /// The invariants every importer guarantees: joints and frames present, parents before children,
    /// one translation and rotation per joint per frame, finite values, a positive fps.
    pub fn validate(&self) -> Result<(), MotionError> {
        let file = &self.name;
        let n = self.skeleton.joints.len();
        if n == 0 {
            return Err(MotionError::Empty { file: file.clone(), what: "joints".into() });
        }
        if self.frame_count() == 0 {
            return Err(MotionError::Empty { file: file.clone(), what: "frames".into() });
        }
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(MotionError::invalid(file, format!("frame rate {} is not a positive number", self.fps)));
        }
        for (j, joint) in self.skeleton.joints.iter().enumerate() {
            if joint.parent.is_some_and(|p| p >= j) {
                return Err(MotionError::invalid(file, format!("joint '{}' comes before its parent", joint.name)));
            }
            if !joint.offset.is_finite() || !joint.end_site.is_none_or(|e| e.is_finite()) {
                return Err(MotionError::invalid(file, format!("joint '{}' has a non-finite offset", joint.name)));
            }
        }
        if self.translations.len() != self.rotations.len() {
            return Err(MotionError::invalid(file, "translation and rotation frame counts differ"));
        }
        for (f, (t, r)) in self.translations.iter().zip(&self.rotations).enumerate() {
            if t.len() != n || r.len() != n {
                let found = if t.len() != n { t.len() } else { r.len() };
                return Err(MotionError::ChannelCount { file: file.clone(), frame: f, line: None, expected: n, found });
            }
            if let Some(j) = (0..n).find(|&j| !t[j].is_finite() || !r[j].is_finite()) {
                let what = format!("the transform of joint '{}'", self.skeleton.joints[j].name);
                return Err(MotionError::NonFinite { file: file.clone(), frame: f, line: None, what });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_joint_clip() -> SourceClip {
        let joints = vec![
            SourceJoint { name: "a".into(), parent: None, offset: Vec3::ZERO, end_site: None },
            SourceJoint { name: "b".into(), parent: Some(0), offset: Vec3::X, end_site: Some(Vec3::Y) },
        ];
        SourceClip {
            name: "t".into(),
            format: SourceFormat::Bvh,
            skeleton: SourceSkeleton { joints },
            fps: 10.0,
            translations: vec![vec![Vec3::new(0.0, 1.0, 0.0), Vec3::X]],
            rotations: vec![vec![Quat::from_rotation_z(std::f32::consts::FRAC_PI_2), Quat::IDENTITY]],
        }
    }

    #[test]
    fn forward_kinematics_composes_parent_first() {
        let clip = two_joint_clip();
        let p = clip.joint_positions(0);
        // The root turns +X into +Y, so b sits one unit above the root.
        assert!(p[1].abs_diff_eq(Vec3::new(0.0, 2.0, 0.0), 1e-6), "{p:?}");
        let e = clip.end_site_positions(0);
        assert_eq!(e[0].0, 1);
        assert!(e[0].1.abs_diff_eq(Vec3::new(-1.0, 2.0, 0.0), 1e-6), "{e:?}");
        assert_eq!(clip.skeleton.index("b"), Some(1));
        assert!((clip.duration_s() - 0.1).abs() < 1e-6);
        clip.validate().unwrap();
    }

    #[test]
    fn validate_rejects_bad_clips() {
        let mut c = two_joint_clip();
        c.rotations[0][1] = Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0);
        assert!(matches!(c.validate(), Err(MotionError::NonFinite { .. })));
        let mut c = two_joint_clip();
        c.translations[0].pop();
        assert!(matches!(c.validate(), Err(MotionError::ChannelCount { .. })));
        let mut c = two_joint_clip();
        c.skeleton.joints[0].parent = Some(1);
        assert!(matches!(c.validate(), Err(MotionError::Invalid { .. })));
    }
}
