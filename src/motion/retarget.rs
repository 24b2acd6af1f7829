//! Retargeting any imported skeleton onto the canonical body.
//!
//! Rotations are solved from landmark POSITIONS, not copied from the source's joint frames: source
//! skeletons disagree on rest poses (Bandai's bones all lie along local +X, HDM05's frames are world
//! aligned, DeepMimic's are Y-down limbs), but the positions of hips, knees, shoulders, ... mean the same
//! everywhere. For every canonical joint a frame is built from two directions (the bone towards its
//! child, and a twist reference: hip line, shoulder line, knee or elbow hinge axis), the same way on the
//! source landmarks of a frame and on the canonical rest pose; the joint's world rotation is the one that
//! takes the second frame to the first. Bone lengths are the canonical ones by construction.
//!
//! Then: the root travels the source's pelvis path scaled by the leg-length ratio (stride and root
//! height scale with the body), the clip is shifted so planted feet stand on y = 0, contacts are detected
//! and the planted feet are pinned by two-bone IK (retargeting must not add foot skating; the report
//! measures it on the source, after the solve and after the lock).

use glam::{Mat3, Quat, Vec3};
use serde::Serialize;

use super::feet::{self, FootTracks};
use super::ik;
use super::resample::resample;
use super::rigs::{self, Mark, RigSpec};
use super::source::SourceClip;
use crate::body::{Joint, Pose, Skeleton};
use crate::motion::clip::FPS;

#[derive(Debug, thiserror::Error)]
pub enum RetargetError {
    #[error(
        "{clip}: no joint correspondence for this skeleton (joints: {joints}); known families: cmu_mb, \
         bandai-namco, acclaim (CMU/HDM05), deepmimic"
    )]
    UnknownSkeleton { clip: String, joints: String },
    #[error("{clip}: the clip has no frames")]
    Empty { clip: String },
    #[error("{clip}: a frame rate of {fps} fps is no motion capture (1 to 1000 fps)")]
    FrameRate { clip: String, fps: f32 },
}

/// How a retarget went, for the dataset summary.
#[derive(Clone, Debug, Serialize)]
pub struct RetargetReport {
    pub family: &'static str,
    /// Canonical leg length over the source's.
    pub scale: f32,
    pub frames: usize,
    /// Vertical shift that put planted feet on the floor (metres).
    pub floor_shift: f32,
    /// Foot skating, cm per frame at 30 fps: the source (scaled to the body), the solve, the final clip.
    pub skate_source: f32,
    pub skate_solved: f32,
    pub skate_final: f32,
}

pub struct Retargeted {
    pub poses: Vec<Pose>,
    pub contacts: Vec<[bool; 2]>,
    pub report: RetargetReport,
}

/// Landmark positions of one frame, on either skeleton. Sides are `[left, right]`; `spine` holds one
/// point per canonical spine joint (Hips, LowerBack, Spine, Spine1, Neck, Neck1, Head).
#[derive(Clone, Debug)]
struct Marks {
    spine: [Vec3; 7],
    head_top: Option<Vec3>,
    hip: [Vec3; 2],
    knee: [Vec3; 2],
    ankle: [Vec3; 2],
    toe: [Option<Vec3>; 2],
    toe_tip: [Option<Vec3>; 2],
    shoulder: [Vec3; 2],
    elbow: [Vec3; 2],
    wrist: [Vec3; 2],
    hand_end: [Option<Vec3>; 2],
}

const SPINE: [Joint; 7] =
    [Joint::Hips, Joint::LowerBack, Joint::Spine, Joint::Spine1, Joint::Neck, Joint::Neck1, Joint::Head];
const NECK_BASE: usize = 4;

/// Canonical joints of one side: hip-joint, up-leg, leg, foot, toe, shoulder, arm, fore-arm, hand.
struct Side {
    hip_joint: Joint,
    up_leg: Joint,
    leg: Joint,
    foot: Joint,
    toe: Joint,
    clavicle: Joint,
    arm: Joint,
    fore_arm: Joint,
    hand: Joint,
}

const SIDES: [Side; 2] = [
    Side {
        hip_joint: Joint::LHipJoint,
        up_leg: Joint::LeftUpLeg,
        leg: Joint::LeftLeg,
        foot: Joint::LeftFoot,
        toe: Joint::LeftToeBase,
        clavicle: Joint::LeftShoulder,
        arm: Joint::LeftArm,
        fore_arm: Joint::LeftForeArm,
        hand: Joint::LeftHand,
    },
    Side {
        hip_joint: Joint::RHipJoint,
        up_leg: Joint::RightUpLeg,
        leg: Joint::RightLeg,
        foot: Joint::RightFoot,
        toe: Joint::RightToeBase,
        clavicle: Joint::RightShoulder,
        arm: Joint::RightArm,
        fore_arm: Joint::RightForeArm,
        hand: Joint::RightHand,
    },
];

/// Resolved source indices of a [`RigSpec`].
struct SourceRig {
    spec: RigSpec,
    /// Target fractions of the torso (Hips..Neck) and neck (Neck..Head) spine points.
    torso_fractions: [f32; 5],
    neck_fractions: [f32; 3],
}

fn point(clip: &SourceClip, joints: &[Vec3], ends: &[(usize, Vec3)], mark: Mark) -> Option<Vec3> {
    match mark {
        Mark::Joint(name) => clip.skeleton.index(name).map(|j| joints[j]),
        // Zero-length end sites (Bandai's) carry no direction: treat them as absent.
        Mark::EndSite(name) => {
            let j = clip.skeleton.index(name)?;
            ends.iter().find(|(k, _)| *k == j).map(|(_, p)| *p).filter(|p| p.distance(joints[j]) > 1e-3)
        }
    }
}

/// Arc-length fractions of consecutive points along their polyline.
fn fractions<const N: usize>(points: [Vec3; N]) -> [f32; N] {
    let mut acc = [0.0; N];
    for i in 1..N {
        acc[i] = acc[i - 1] + points[i].distance(points[i - 1]);
    }
    let total = acc[N - 1].max(1e-6);
    acc.map(|a| a / total)
}

/// The point at arc-length fraction `f` of a polyline.
fn along(polyline: &[Vec3], f: f32) -> Vec3 {
    let lengths: Vec<f32> = polyline.windows(2).map(|w| w[1].distance(w[0])).collect();
    let total: f32 = lengths.iter().sum();
    let mut left = f.clamp(0.0, 1.0) * total;
    for (w, len) in polyline.windows(2).zip(&lengths) {
        if left <= *len || *len == total {
            return w[0].lerp(w[1], if *len > 1e-9 { left / len } else { 0.0 });
        }
        left -= len;
    }
    *polyline.last().unwrap_or(&Vec3::ZERO)
}

impl SourceRig {
    fn source_marks(&self, clip: &SourceClip, frame: usize) -> Option<Marks> {
        let joints = clip.joint_positions(frame);
        let ends = clip.end_site_positions(frame);
        let p = |m: Mark| point(clip, &joints, &ends, m);
        let s = &self.spec;
        let torso: Vec<Vec3> = std::iter::once(s.pelvis)
            .chain(s.spine.iter().copied())
            .chain(std::iter::once(s.neck_base))
            .map(p)
            .collect::<Option<_>>()?;
        let neck = [p(s.neck_base)?, p(s.head)?];
        let mut spine = [Vec3::ZERO; 7];
        for (k, f) in self.torso_fractions.iter().enumerate() {
            spine[k] = along(&torso, *f);
        }
        for (k, f) in self.neck_fractions.iter().enumerate().skip(1) {
            spine[NECK_BASE + k] = along(&neck, *f);
        }
        let side = |m: [Mark; 2]| Some([p(m[0])?, p(m[1])?]);
        let opt = |m: [Option<Mark>; 2]| [m[0].and_then(p), m[1].and_then(p)];
        Some(Marks {
            spine,
            head_top: s.head_top.and_then(p),
            hip: side(s.hip)?,
            knee: side(s.knee)?,
            ankle: side(s.ankle)?,
            toe: opt(s.toe),
            toe_tip: opt(s.toe_tip),
            shoulder: side(s.shoulder)?,
            elbow: side(s.elbow)?,
            wrist: side(s.wrist)?,
            hand_end: opt(s.hand_end),
        })
    }
}

/// The canonical rest landmarks, with exactly the optional marks `like` has (so a joint's frame is
/// built from the same definition on both skeletons).
fn target_marks(skel: &Skeleton, like: &Marks) -> Marks {
    let rest = skel.rest_positions();
    let at = |j: Joint| rest[j as usize];
    let end = |j: Joint| rest[j as usize] + skel.end_sites[j as usize].unwrap_or(Vec3::ZERO);
    let mask = |have: [Option<Vec3>; 2], v: [Vec3; 2]| [have[0].map(|_| v[0]), have[1].map(|_| v[1])];
    let pair = |f: &dyn Fn(&Side) -> Vec3| [f(&SIDES[0]), f(&SIDES[1])];
    Marks {
        spine: SPINE.map(at),
        head_top: like.head_top.map(|_| end(Joint::Head)),
        hip: pair(&|s| at(s.up_leg)),
        knee: pair(&|s| at(s.leg)),
        ankle: pair(&|s| at(s.foot)),
        toe: mask(like.toe, pair(&|s| at(s.toe))),
        toe_tip: mask(like.toe_tip, pair(&|s| end(s.toe))),
        shoulder: pair(&|s| at(s.arm)),
        elbow: pair(&|s| at(s.fore_arm)),
        wrist: pair(&|s| at(s.hand)),
        hand_end: mask(like.hand_end, [at(Joint::LeftHandFinger1), at(Joint::RightHandFinger1)]),
    }
}

/// Orthonormal frame from a primary direction and a twist reference; `None` when degenerate.
fn frame(primary: Vec3, secondary: Vec3) -> Option<Mat3> {
    let a = primary.try_normalize()?;
    let b = (secondary - a * secondary.dot(a)).try_normalize()?;
    Some(Mat3::from_cols(a, b, a.cross(b)))
}

/// World-space frame of every solved joint for one set of marks (`None`: keep the rest relation to
/// the parent, e.g. fingers, or toes the source does not have).
fn joint_frames(m: &Marks) -> [Option<Mat3>; crate::body::JOINT_COUNT] {
    let mut out = [None; crate::body::JOINT_COUNT];
    let lateral_hips = (m.hip[0] - m.hip[1]).normalize_or_zero();
    let lateral_shoulders = (m.shoulder[0] - m.shoulder[1]).normalize_or_zero();
    let up = (m.spine[NECK_BASE] - m.spine[0]).normalize_or_zero();
    let forward = lateral_shoulders.cross(up);
    let torso_len = m.spine[NECK_BASE].distance(m.spine[0]).max(1e-6);
    let lateral_at = |p: Vec3| {
        let f = ((p - m.spine[0]).dot(up) / torso_len).clamp(0.0, 1.0);
        lateral_hips.lerp(lateral_shoulders, f)
    };

    out[Joint::Hips as usize] = frame(lateral_hips, m.spine[2] - m.spine[0]);
    for k in 1..6 {
        out[SPINE[k] as usize] = frame(m.spine[k + 1] - m.spine[k], lateral_at(m.spine[k]));
    }
    let head_dir = match m.head_top {
        Some(top) => top - m.spine[6],
        None => m.spine[6] - m.spine[NECK_BASE],
    };
    out[Joint::Head as usize] = frame(head_dir, lateral_shoulders);

    let mid_shoulders = (m.shoulder[0] + m.shoulder[1]) * 0.5;
    for (i, side) in SIDES.iter().enumerate() {
        out[side.hip_joint as usize] = frame(m.hip[i] - m.spine[0], up);

        let thigh = (m.knee[i] - m.hip[i]).normalize_or_zero();
        let shin = (m.ankle[i] - m.knee[i]).normalize_or_zero();
        let foot_end = m.toe_tip[i].or(m.toe[i]);
        let foot_term = match foot_end {
            Some(e) => (m.hip[i] - m.ankle[i]).normalize_or_zero().cross((e - m.ankle[i]).normalize_or_zero()),
            None => lateral_hips * 0.5,
        };
        let knee_axis = 4.0 * thigh.cross(shin) + foot_term;
        out[side.up_leg as usize] = frame(thigh, knee_axis);
        out[side.leg as usize] = frame(shin, knee_axis);
        if let Some(e) = m.toe[i].or(m.toe_tip[i]) {
            out[side.foot as usize] = frame(e - m.ankle[i], knee_axis);
        }
        if let (Some(ball), Some(tip)) = (m.toe[i], m.toe_tip[i]) {
            out[side.toe as usize] = frame(tip - ball, knee_axis);
        }

        out[side.clavicle as usize] = frame(m.shoulder[i] - mid_shoulders, up);
        let upper = (m.elbow[i] - m.shoulder[i]).normalize_or_zero();
        let fore = (m.wrist[i] - m.elbow[i]).normalize_or_zero();
        let elbow_axis = 4.0 * upper.cross(fore) + upper.cross(forward) + 0.1 * upper.cross(up);
        out[side.arm as usize] = frame(upper, elbow_axis);
        out[side.fore_arm as usize] = frame(fore, elbow_axis);
        if let Some(end) = m.hand_end[i] {
            out[side.hand as usize] = frame(end - m.wrist[i], elbow_axis);
        }
    }
    out
}

fn leg_length(hip: Vec3, knee: Vec3, ankle: Vec3) -> f32 {
    hip.distance(knee) + knee.distance(ankle)
}

/// Retargets `clip` onto `skel` (normally [`Skeleton::canonical`]) at 30 fps.
pub fn retarget(clip: &SourceClip, skel: &Skeleton) -> Result<Retargeted, RetargetError> {
    let spec = rigs::detect(&clip.skeleton).ok_or_else(|| RetargetError::UnknownSkeleton {
        clip: clip.name.clone(),
        joints: clip.skeleton.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>().join(", "),
    })?;
    if !super::source::FPS_RANGE.contains(&clip.fps) {
        return Err(RetargetError::FrameRate { clip: clip.name.clone(), fps: clip.fps });
    }
    let clip = resample(clip, FPS);
    if clip.frame_count() == 0 {
        return Err(RetargetError::Empty { clip: clip.name.clone() });
    }
    let rest = skel.rest_positions();
    let torso_fractions = fractions([0, 1, 2, 3, 4].map(|k| rest[SPINE[k] as usize]));
    let neck_fractions = fractions([4, 5, 6].map(|k| rest[SPINE[k] as usize]));
    let rig = SourceRig { spec, torso_fractions, neck_fractions };

    let source: Vec<Marks> = (0..clip.frame_count())
        .map(|t| rig.source_marks(&clip, t))
        .collect::<Option<_>>()
        .ok_or_else(|| RetargetError::UnknownSkeleton { clip: clip.name.clone(), joints: "landmark missing".into() })?;
    let target = target_marks(skel, &source[0]);
    let target_frames = joint_frames(&target);

    let m0 = &source[0];
    let scale =
        (leg_length(rest[Joint::LeftUpLeg as usize], rest[Joint::LeftLeg as usize], rest[Joint::LeftFoot as usize])
            + leg_length(
                rest[Joint::RightUpLeg as usize],
                rest[Joint::RightLeg as usize],
                rest[Joint::RightFoot as usize],
            ))
            / (leg_length(m0.hip[0], m0.knee[0], m0.ankle[0]) + leg_length(m0.hip[1], m0.knee[1], m0.ankle[1]))
                .max(1e-6);

    let mut poses = Vec::with_capacity(source.len());
    let mut previous: Option<Vec<Quat>> = None;
    for m in &source {
        let frames = joint_frames(m);
        let mut world = vec![Quat::IDENTITY; crate::body::JOINT_COUNT];
        let mut local = vec![Quat::IDENTITY; crate::body::JOINT_COUNT];
        for j in 0..crate::body::JOINT_COUNT {
            let parent_world = skel.parents[j].map(|p| world[p]).unwrap_or(Quat::IDENTITY);
            let solved = match (frames[j], target_frames[j]) {
                (Some(src), Some(rest)) => Some(Quat::from_mat3(&(src * rest.transpose())).normalize()),
                _ => None,
            };
            world[j] = match solved {
                Some(q) => q,
                // Degenerate in this frame: keep the previous frame's local rotation (or the rest).
                None => parent_world * previous.as_ref().map(|p| p[j]).unwrap_or(Quat::IDENTITY),
            };
            // Keep consecutive quaternions in one hemisphere so interpolation and 6D stay smooth.
            local[j] = (parent_world.inverse() * world[j]).normalize();
            if let Some(prev) = &previous
                && prev[j].dot(local[j]) < 0.0
            {
                local[j] = -local[j];
            }
        }
        previous = Some(local.clone());
        poses.push(Pose { root: m.spine[0] * scale, rotations: local });
    }

    // Planted feet on y = 0: the median lowest foot point over upright frames.
    let upright_height = rest[Joint::Hips as usize].y * 0.8;
    let planted = feet::canonical(skel, &[]).planted_height;
    let mut lows: Vec<f32> = poses
        .iter()
        .filter(|p| p.root.y > upright_height)
        .map(|p| {
            let f = feet::foot_points(skel, p);
            (0..4).map(|k| f[k].y - planted[k]).fold(f32::INFINITY, f32::min)
        })
        .collect();
    if lows.is_empty() {
        lows = poses
            .iter()
            .map(|p| feet::foot_points(skel, p).iter().map(|q| q.y).fold(f32::INFINITY, f32::min))
            .collect();
    }
    lows.sort_by(f32::total_cmp);
    let floor_shift = -lows[lows.len() / 10];
    for p in &mut poses {
        p.root.y += floor_shift;
    }

    let source_tracks = {
        let points: Vec<[Vec3; 4]> = source
            .iter()
            .map(|m| {
                let ball = |i: usize| m.toe[i].or(m.toe_tip[i]).unwrap_or(m.ankle[i]) * scale;
                [m.ankle[0] * scale, ball(0), m.ankle[1] * scale, ball(1)]
            })
            .collect();
        FootTracks::new(feet::lowest_heights(&points), points, FPS)
    };
    let solved_tracks = feet::canonical(skel, &poses);
    let contacts = solved_tracks.contacts();
    ik::lock_feet(skel, &mut poses, &solved_tracks, 3, ik::Knees::Own);
    let final_tracks = feet::canonical(skel, &poses);

    let report = RetargetReport {
        family: rig.spec.family,
        scale,
        frames: poses.len(),
        floor_shift,
        skate_source: source_tracks.skating_cm_per_frame().0,
        skate_solved: solved_tracks.skating_cm_per_frame().0,
        skate_final: final_tracks.skating_cm_per_frame().0,
    };
    Ok(Retargeted { poses, contacts, report })
}
