//! The 31 joints of the canonical body (the MakeHuman `cmu_mb` rig, CMU MotionBuilder naming) in the
//! order every array indexed by joint uses: parents before children.

/// Joints in the canonical skeleton.
pub const JOINT_COUNT: usize = 31;

/// Joint names, index = joint.
pub const JOINT_NAMES: [&str; JOINT_COUNT] = [
    "Hips",
    "LHipJoint",
    "LeftUpLeg",
    "LeftLeg",
    "LeftFoot",
    "LeftToeBase",
    "RHipJoint",
    "RightUpLeg",
    "RightLeg",
    "RightFoot",
    "RightToeBase",
    "LowerBack",
    "Spine",
    "Spine1",
    "Neck",
    "Neck1",
    "Head",
    "LeftShoulder",
    "LeftArm",
    "LeftForeArm",
    "LeftHand",
    "LeftFingerBase",
    "LeftHandFinger1",
    "LThumb",
    "RightShoulder",
    "RightArm",
    "RightForeArm",
    "RightHand",
    "RightFingerBase",
    "RightHandFinger1",
    "RThumb",
];

/// Parent of each joint (`None` for the root), as the rig defines them; a body GLB must match.
pub const JOINT_PARENTS: [Option<usize>; JOINT_COUNT] = {
    use Joint as J;
    const fn p(j: Joint) -> Option<usize> {
        Some(j as usize)
    }
    [
        None,
        p(J::Hips),
        p(J::LHipJoint),
        p(J::LeftUpLeg),
        p(J::LeftLeg),
        p(J::LeftFoot),
        p(J::Hips),
        p(J::RHipJoint),
        p(J::RightUpLeg),
        p(J::RightLeg),
        p(J::RightFoot),
        p(J::Hips),
        p(J::LowerBack),
        p(J::Spine),
        p(J::Spine1),
        p(J::Neck),
        p(J::Neck1),
        p(J::Spine1),
        p(J::LeftShoulder),
        p(J::LeftArm),
        p(J::LeftForeArm),
        p(J::LeftHand),
        p(J::LeftFingerBase),
        p(J::LeftHand),
        p(J::Spine1),
        p(J::RightShoulder),
        p(J::RightArm),
        p(J::RightForeArm),
        p(J::RightHand),
        p(J::RightFingerBase),
        p(J::RightHand),
    ]
};

/// The arm joints (shoulders to hands; the fingers keep their rest pose).
pub const ARM_JOINTS: [Joint; 8] = [
    Joint::LeftShoulder,
    Joint::LeftArm,
    Joint::LeftForeArm,
    Joint::LeftHand,
    Joint::RightShoulder,
    Joint::RightArm,
    Joint::RightForeArm,
    Joint::RightHand,
];

/// The joints the networks see: all but the fingers and thumbs, which keep their rest pose.
pub const NET_JOINTS: [usize; 25] =
    [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 24, 25, 26, 27];

/// A canonical joint; `as usize` (or [`Joint::index`]) is its index into every per-joint array.
#[repr(usize)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Joint {
    Hips = 0,
    LHipJoint,
    LeftUpLeg,
    LeftLeg,
    LeftFoot,
    LeftToeBase,
    RHipJoint,
    RightUpLeg,
    RightLeg,
    RightFoot,
    RightToeBase,
    LowerBack,
    Spine,
    Spine1,
    Neck,
    Neck1,
    Head,
    LeftShoulder,
    LeftArm,
    LeftForeArm,
    LeftHand,
    LeftFingerBase,
    LeftHandFinger1,
    LThumb,
    RightShoulder,
    RightArm,
    RightForeArm,
    RightHand,
    RightFingerBase,
    RightHandFinger1,
    RThumb,
}

impl Joint {
    /// Every joint, index order.
    pub const ALL: [Joint; JOINT_COUNT] = [
        Joint::Hips,
        Joint::LHipJoint,
        Joint::LeftUpLeg,
        Joint::LeftLeg,
        Joint::LeftFoot,
        Joint::LeftToeBase,
        Joint::RHipJoint,
        Joint::RightUpLeg,
        Joint::RightLeg,
        Joint::RightFoot,
        Joint::RightToeBase,
        Joint::LowerBack,
        Joint::Spine,
        Joint::Spine1,
        Joint::Neck,
        Joint::Neck1,
        Joint::Head,
        Joint::LeftShoulder,
        Joint::LeftArm,
        Joint::LeftForeArm,
        Joint::LeftHand,
        Joint::LeftFingerBase,
        Joint::LeftHandFinger1,
        Joint::LThumb,
        Joint::RightShoulder,
        Joint::RightArm,
        Joint::RightForeArm,
        Joint::RightHand,
        Joint::RightFingerBase,
        Joint::RightHandFinger1,
        Joint::RThumb,
    ];

    /// The same joint on the other side (itself on the midline).
    pub fn mirrored(self) -> Joint {
        let name = self.name();
        let other = if let Some(rest) = name.strip_prefix("Left") {
            format!("Right{rest}")
        } else if let Some(rest) = name.strip_prefix("Right") {
            format!("Left{rest}")
        } else if let Some(rest) = name.strip_prefix('L').filter(|r| r.starts_with(char::is_uppercase)) {
            format!("R{rest}")
        } else if let Some(rest) = name.strip_prefix('R').filter(|r| r.starts_with(char::is_uppercase)) {
            format!("L{rest}")
        } else {
            return self;
        };
        Joint::ALL.into_iter().find(|j| j.name() == other).unwrap_or(self)
    }

    pub const fn index(self) -> usize {
        self as usize
    }

    pub const fn name(self) -> &'static str {
        JOINT_NAMES[self as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirroring_swaps_the_sides_and_keeps_the_midline() {
        assert_eq!(Joint::LeftUpLeg.mirrored(), Joint::RightUpLeg);
        assert_eq!(Joint::RHipJoint.mirrored(), Joint::LHipJoint);
        assert_eq!(Joint::LThumb.mirrored(), Joint::RThumb);
        assert_eq!(Joint::Spine1.mirrored(), Joint::Spine1);
        for j in Joint::ALL {
            assert_eq!(j.mirrored().mirrored(), j, "{j:?}");
        }
    }

    #[test]
    fn tables_agree() {
        assert_eq!(Joint::RThumb.index(), JOINT_COUNT - 1);
        assert_eq!(Joint::LeftHandFinger1.name(), "LeftHandFinger1");
        assert_eq!(Joint::RightHand.name(), "RightHand");
        for (j, p) in JOINT_PARENTS.iter().enumerate() {
            assert!(p.is_none_or(|p| p < j), "joint {j} comes before its parent");
        }
        let fingers = ["LeftFingerBase", "LeftHandFinger1", "LThumb", "RightFingerBase", "RightHandFinger1", "RThumb"];
        let net: Vec<&str> = NET_JOINTS.iter().map(|&j| JOINT_NAMES[j]).collect();
        assert!(NET_JOINTS.windows(2).all(|w| w[0] < w[1]));
        assert!(fingers.iter().all(|f| !net.contains(f)) && net.len() + fingers.len() == JOINT_COUNT);
    }
}
