//! Joint correspondences of the source skeletons: which source joint (or end site) is the pelvis, a
//! hip, a knee, ... for each skeleton family we import. Retargeting works on these landmarks only, so a
//! new family is one more table here.

use super::source::SourceSkeleton;

/// A point of the source skeleton: a joint's origin or the end site hanging off a joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    Joint(&'static str),
    EndSite(&'static str),
}

/// Landmarks per side are `[left, right]`.
#[derive(Clone, Debug)]
pub struct RigSpec {
    pub family: &'static str,
    pub pelvis: Mark,
    /// Spine joints strictly between the pelvis and the neck base, bottom up.
    pub spine: Vec<Mark>,
    pub neck_base: Mark,
    pub head: Mark,
    /// Top of the head, where the skeleton has one that is not at the head joint itself.
    pub head_top: Option<Mark>,
    pub hip: [Mark; 2],
    pub knee: [Mark; 2],
    pub ankle: [Mark; 2],
    /// Ball of the foot (the toe joint).
    pub toe: [Option<Mark>; 2],
    pub toe_tip: [Option<Mark>; 2],
    /// Head of the upper arm.
    pub shoulder: [Mark; 2],
    pub elbow: [Mark; 2],
    pub wrist: [Mark; 2],
    pub hand_end: [Option<Mark>; 2],
}

use Mark::{EndSite as E, Joint as J};

/// Bandai-Namco Research Motiondataset (22 joints, `_L` / `_R`).
fn bandai() -> RigSpec {
    RigSpec {
        family: "bandai-namco",
        pelvis: J("Hips"),
        spine: vec![J("Spine"), J("Chest")],
        neck_base: J("Neck"),
        head: J("Head"),
        head_top: None,
        hip: [J("UpperLeg_L"), J("UpperLeg_R")],
        knee: [J("LowerLeg_L"), J("LowerLeg_R")],
        ankle: [J("Foot_L"), J("Foot_R")],
        toe: [Some(J("Toes_L")), Some(J("Toes_R"))],
        toe_tip: [None, None],
        shoulder: [J("UpperArm_L"), J("UpperArm_R")],
        elbow: [J("LowerArm_L"), J("LowerArm_R")],
        wrist: [J("Hand_L"), J("Hand_R")],
        hand_end: [None, None],
    }
}

/// Acclaim ASF of the CMU / HDM05 kind: one joint per bone at the bone's start.
fn acclaim() -> RigSpec {
    RigSpec {
        family: "acclaim",
        pelvis: J("root"),
        spine: vec![J("upperback"), J("thorax")],
        neck_base: J("lowerneck"),
        head: J("head"),
        head_top: Some(E("head")),
        hip: [J("lfemur"), J("rfemur")],
        knee: [J("ltibia"), J("rtibia")],
        ankle: [J("lfoot"), J("rfoot")],
        toe: [Some(J("ltoes")), Some(J("rtoes"))],
        toe_tip: [Some(E("ltoes")), Some(E("rtoes"))],
        shoulder: [J("lhumerus"), J("rhumerus")],
        elbow: [J("lradius"), J("rradius")],
        wrist: [J("lwrist"), J("rwrist")],
        hand_end: [Some(J("lfingers")), Some(J("rfingers"))],
    }
}

/// DeepMimic's humanoid3d (15 links, no toes, no clavicles).
fn deepmimic() -> RigSpec {
    RigSpec {
        family: "deepmimic",
        pelvis: J("root"),
        spine: vec![],
        neck_base: J("neck"),
        head: J("neck"),
        head_top: Some(E("neck")),
        hip: [J("left_hip"), J("right_hip")],
        knee: [J("left_knee"), J("right_knee")],
        ankle: [J("left_ankle"), J("right_ankle")],
        toe: [None, None],
        toe_tip: [Some(E("left_ankle")), Some(E("right_ankle"))],
        shoulder: [J("left_shoulder"), J("right_shoulder")],
        elbow: [J("left_elbow"), J("right_elbow")],
        wrist: [E("left_elbow"), E("right_elbow")],
        hand_end: [None, None],
    }
}

/// The canonical CMU MotionBuilder names (our own BVH exports, MakeHuman-rigged files).
fn cmu_mb() -> RigSpec {
    RigSpec {
        family: "cmu_mb",
        pelvis: J("Hips"),
        spine: vec![J("LowerBack"), J("Spine"), J("Spine1")],
        neck_base: J("Neck"),
        head: J("Head"),
        head_top: Some(E("Head")),
        hip: [J("LeftUpLeg"), J("RightUpLeg")],
        knee: [J("LeftLeg"), J("RightLeg")],
        ankle: [J("LeftFoot"), J("RightFoot")],
        toe: [Some(J("LeftToeBase")), Some(J("RightToeBase"))],
        toe_tip: [Some(E("LeftToeBase")), Some(E("RightToeBase"))],
        shoulder: [J("LeftArm"), J("RightArm")],
        elbow: [J("LeftForeArm"), J("RightForeArm")],
        wrist: [J("LeftHand"), J("RightHand")],
        hand_end: [Some(J("LeftHandFinger1")), Some(J("RightHandFinger1"))],
    }
}

/// The family whose required joints all exist in `skeleton`, if any.
pub fn detect(skeleton: &SourceSkeleton) -> Option<RigSpec> {
    [cmu_mb(), bandai(), acclaim(), deepmimic()]
        .into_iter()
        .find(|rig| rig.required().all(|name| skeleton.index(name).is_some()))
}

impl RigSpec {
    /// Names of every joint the spec refers to (end sites refer to their joint).
    pub fn required(&self) -> impl Iterator<Item = &'static str> + '_ {
        let sides = [self.hip, self.knee, self.ankle, self.shoulder, self.elbow, self.wrist];
        let optional = [self.toe, self.toe_tip, self.hand_end];
        [self.pelvis, self.neck_base, self.head]
            .into_iter()
            .chain(self.spine.iter().copied())
            .chain(self.head_top)
            .chain(sides.into_iter().flatten())
            .chain(optional.into_iter().flatten().flatten())
            .map(|m| match m {
                Mark::Joint(n) | Mark::EndSite(n) => n,
            })
    }
}
