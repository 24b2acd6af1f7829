//! A placed anchor's limbs fitted to the scene by two-bone IK, as game engines fit a matched pose:
//! a seated body's feet on the floor, a standing body's two feet down, a reaching hand on what it
//! reaches. The pose CVAE's samples carry the limbs of the clip they came from, which rarely fit the
//! seat, floor or object in front of them.

use glam::{Quat, Vec3};

use crate::body::pose_scoring::Candidate;
use crate::body::{ARM_JOINTS, BodyModel, BodyPart, Joint, Pose, Skeleton};
use crate::eval::judge;
use crate::motion::ik;
use crate::scene::{Aabb, SceneAnalysis};

/// A seated pose's feet put down on the floor in front of the seat: each ankle goes to its standing
/// height below its knee (shins upright, as people sit), as far as the leg reaches. A sampled sit pose
/// carries its own leg angles, which rarely match the seat's height.
pub fn plant_feet(skel: &Skeleton, analysis: &SceneAnalysis, pose: &mut Pose) {
    let rest = skel.rest_positions();
    let forward = Quat::from_rotation_y(pose.heading()) * Vec3::Z;
    for (left, knee, ankle) in [(true, Joint::LeftLeg, Joint::LeftFoot), (false, Joint::RightLeg, Joint::RightFoot)] {
        let a = ankle as usize;
        let at = skel.joint_positions(pose)[knee as usize];
        let target = Vec3::new(at.x, analysis.floor.height + rest[a].y, at.z);
        ik::reach_ankle_towards(skel, pose, left, target, Some(forward));
    }
}

/// Highest a foot may be over the other before [`ground_feet`] puts it down (m): within it, a foot
/// resting on its toes still counts as down.
const FOOT_LIFT: f32 = 0.01;

/// A standing, squatting or reaching pose's higher foot put down to the lower one's height: its
/// ankle lowered by the gap (the knee bending on its own side, the foot keeping its orientation).
/// The pose CVAE's squats held one foot 6-7 cm up (the judge's "a foot is 7 cm off the floor" on the
/// default scene's and the bedroom's `squat@` steps), which nobody squatting at a table does.
pub fn ground_feet(model: &BodyModel, pose: &mut Pose) {
    let skel = &model.skeleton;
    let feet = [(true, BodyPart::LeftFoot, Joint::LeftFoot), (false, BodyPart::RightFoot, Joint::RightFoot)];
    let heights = feet.map(|(_, part, _)| model.lowest_point(pose, &[part]));
    let floor = heights[0].min(heights[1]);
    for ((left, _, ankle), height) in feet.into_iter().zip(heights) {
        let gap = height - floor;
        if gap.is_finite() && gap > FOOT_LIFT {
            let target = skel.joint_positions(pose)[ankle as usize] - Vec3::Y * gap;
            let pole = ik::knee_pole(skel, pose, left);
            ik::reach_ankle_towards(skel, pose, left, target, Some(pole));
        }
    }
}

/// Whether arm `arm` (0 left, 1 right, as [`ARMS`]) of `pose` passes through furniture: its upper arm
/// or forearm bone ([`judge::passes_through`]).
pub fn arm_through(analysis: &SceneAnalysis, skel: &Skeleton, pose: &Pose, arm: usize) -> bool {
    chain_through(analysis, skel, pose, ARMS[arm].1)
}

/// Whether leg `leg` (0 left, 1 right, as [`LEGS`]) of `pose` passes through furniture: its thigh or
/// shin bone ([`judge::passes_through`]).
pub fn leg_through(analysis: &SceneAnalysis, skel: &Skeleton, pose: &Pose, leg: usize) -> bool {
    chain_through(analysis, skel, pose, LEGS[leg])
}

/// Whether either bone of a two-bone chain (its three joints) passes through furniture.
fn chain_through(analysis: &SceneAnalysis, skel: &Skeleton, pose: &Pose, chain: [Joint; 3]) -> bool {
    let j = skel.joint_positions(pose);
    let [a, b, c] = chain.map(|k| j[k as usize]);
    judge::passes_through(analysis, a, b).is_some() || judge::passes_through(analysis, b, c).is_some()
}

/// `pose` with leg `leg` (hip to toes) as `from` has it.
pub fn with_leg(pose: &Pose, from: &Pose, leg: usize) -> Pose {
    with_joints(pose, from, LEGS[leg].into_iter().chain([[Joint::LeftToeBase, Joint::RightToeBase][leg]]))
}

/// `pose` with the rotations of `joints` as `from` has them.
fn with_joints(pose: &Pose, from: &Pose, joints: impl IntoIterator<Item = Joint>) -> Pose {
    let mut out = pose.clone();
    for k in joints {
        out.rotations[k as usize] = from.rotations[k as usize];
    }
    out
}

/// `pose` with arm `arm` (shoulder to hand, [`ARM_JOINTS`]) as `from` has it.
pub fn with_arm(pose: &Pose, from: &Pose, arm: usize) -> Pose {
    let per_arm = ARM_JOINTS.len() / 2;
    with_joints(pose, from, ARM_JOINTS[arm * per_arm..(arm + 1) * per_arm].iter().copied())
}

/// How far from the object's box a reaching hand's nearest point is put (m): touching, not in it.
const REACH_TOUCH: f32 = 0.01;

/// Farthest a reaching hand is moved with its orientation kept (m): a touch-up of where the sample
/// already reached. Farther, the hand turns with the forearm, as a hand reaching out does.
const TOUCH_UP: f32 = 0.12;

/// The legs' hip, knee and ankle joints, left then right.
const LEGS: [[Joint; 3]; 2] =
    [[Joint::LeftUpLeg, Joint::LeftLeg, Joint::LeftFoot], [Joint::RightUpLeg, Joint::RightLeg, Joint::RightFoot]];

const ARMS: [(BodyPart, [Joint; 3]); 2] = [
    (BodyPart::LeftHand, [Joint::LeftArm, Joint::LeftForeArm, Joint::LeftHand]),
    (BodyPart::RightHand, [Joint::RightArm, Joint::RightForeArm, Joint::RightHand]),
];

/// The arm a reaching pose reaches with: the one whose wrist is higher. The reach clips raise one
/// hand (`raise-up-left-hand` / `-right-hand`) and the pose CVAE's samples hold it up.
pub fn reaching_arm(skel: &Skeleton, pose: &Pose) -> usize {
    let j = skel.joint_positions(pose);
    let wrist = |arm: usize| j[ARMS[arm].1[2] as usize].y;
    usize::from(wrist(1) > wrist(0))
}

/// A reaching pose's reaching arm ([`reaching_arm`]) in the frame of [`BodyModel::point_set`]: its
/// shoulder, the joint its back bends at, and how far the arm reaches from the shoulder (shoulder to
/// elbow to wrist, and on to the farthest hand point). Where a candidate puts it says what it can
/// reach.
#[derive(Clone, Copy, Debug)]
pub struct Reacher {
    pub shoulder: Vec3,
    pub pivot: Vec3,
    pub reach: f32,
}

impl Reacher {
    pub fn of(model: &BodyModel, pose: &Pose) -> Reacher {
        let skel = &model.skeleton;
        let j = skel.joint_positions(pose);
        let arm = reaching_arm(skel, pose);
        let [shoulder, elbow, wrist] = ARMS[arm].1.map(|k| j[k as usize]);
        let hand = hand_points(model, pose, arm).iter().map(|p| p.distance(wrist)).fold(0.0, f32::max);
        let base = Vec3::new(pose.root.x, 0.0, pose.root.z);
        let local = |p: Vec3| Quat::from_rotation_y(-pose.heading()) * (p - base);
        Reacher {
            shoulder: local(shoulder),
            pivot: local(j[HINGE as usize]),
            reach: shoulder.distance(elbow) + elbow.distance(wrist) + hand,
        }
    }
}

/// Share of the arm's reach (to the fingertips) the shoulder may be from its object for an easy
/// reach, the arm not quite straight. At 0.85 a body crouched to touch a desk's top, 0.75 m up,
/// that a standing person touches with the arm down.
pub const EASY_REACH: f32 = 0.95;

/// Most the back bends forward to reach (rad, 60 degrees).
pub const MAX_BEND: f32 = 1.05;

/// Most the knees lower the hips to reach (m). A nightstand's top, 0.4-0.55 m up, is out of a
/// standing arm's reach (the shoulder 1.4 m up, the arm 0.62 m long), and bent 80 degrees at the back
/// alone still was (0.64 m off).
pub const MAX_CROUCH: f32 = 0.35;

/// Steps of the search for a [`Posture`]: 5 degrees of bend, 5 cm of crouch.
const BEND_STEP: f32 = 0.087;
const CROUCH_STEP: f32 = 0.05;

/// The joint the back bends at, low in the back: a hinge, as people bend to reach low, and one
/// joint so that [`Posture::reaching`]'s turn about it is the bend's.
const HINGE: Joint = Joint::LowerBack;

/// How a reaching body lowers its shoulder towards what it reaches: the back bent forward at
/// [`HINGE`] (rad) and the hips lowered by bending the knees (m), the feet where they were.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Posture {
    pub bend: f32,
    pub crouch: f32,
    /// The shoulder's distance to the nearest box then.
    pub distance: f32,
}

impl Posture {
    /// The least change of posture (by `bend / MAX_BEND + 3 crouch / MAX_CROUCH`: a body bends before
    /// it crouches, and crouched to touch a desk's top it looked to lunge) that brings the world
    /// `shoulder` within [`EASY_REACH`] of `reach` of one of `boxes`, bending the way the body faces
    /// (`forward`, horizontal) about the world `pivot`; the most where none does. People bend forward
    /// and crouch to reach low, not sideways: bent towards a chest beside it, a body leant over on
    /// one hip.
    pub fn reaching(shoulder: Vec3, pivot: Vec3, forward: Vec3, reach: f32, boxes: &[Aabb]) -> Posture {
        let distance = |p: Vec3| boxes.iter().map(|b| p.distance(p.clamp(b.min, b.max))).fold(f32::INFINITY, f32::min);
        let axis = Vec3::Y.cross(forward).normalize_or_zero();
        let (bends, crouches) = ((MAX_BEND / BEND_STEP).round() as usize, (MAX_CROUCH / CROUCH_STEP).round() as usize);
        let at = |k: usize, c: usize| {
            let (bend, crouch) = (k as f32 * BEND_STEP, c as f32 * CROUCH_STEP);
            let turned = pivot + Quat::from_axis_angle(axis, bend) * (shoulder - pivot);
            Posture { bend, crouch, distance: distance(turned - Vec3::Y * crouch) }
        };
        let cost = |p: &Posture| p.bend / MAX_BEND + 3.0 * p.crouch / MAX_CROUCH;
        let all = || (0..=bends).flat_map(|k| (0..=crouches).map(move |c| (k, c))).map(|(k, c)| at(k, c));
        let least = all().filter(|p| p.distance <= EASY_REACH * reach).min_by(|a, b| cost(a).total_cmp(&cost(b)));
        least.or_else(|| all().min_by(|a, b| a.distance.total_cmp(&b.distance))).unwrap_or_default()
    }

    /// The posture applied to `pose`: the hips lowered with the ankles kept, then the back bent
    /// forward about the world `axis`.
    fn apply(&self, skel: &Skeleton, pose: &mut Pose, axis: Vec3) {
        if self.crouch > 0.0 {
            let j = skel.joint_positions(pose);
            pose.root.y -= self.crouch;
            for (left, ankle) in [(true, Joint::LeftFoot), (false, Joint::RightFoot)] {
                let pole = ik::knee_pole(skel, pose, left);
                ik::reach_ankle_towards(skel, pose, left, j[ankle as usize], Some(pole));
            }
        }
        if self.bend > 0.0 {
            let world = skel.world_transforms(pose);
            let rot = |j: usize| Quat::from_mat3a(&world[j].matrix3);
            let j = HINGE as usize;
            let parent = skel.parents[j].map(rot).unwrap_or(Quat::IDENTITY);
            pose.rotations[j] = (parent.inverse() * Quat::from_axis_angle(axis, self.bend) * rot(j)).normalize();
        }
    }
}

/// The horizontal way a body facing `yaw` ([`Pose::facing`]) faces.
pub fn forward(yaw: f32) -> Vec3 {
    Vec3::new(yaw.sin(), 0.0, yaw.cos())
}

/// A reaching pose's hand ([`reaching_arm`]) put on the nearest of `objects`' boxes, touching it
/// ([`REACH_TOUCH`]). The reach clips raise a hand overhead; a desk's top or a chest's front is
/// rarely there: the drawn placements' hands were 11-22 cm from their objects, and the judge (10 cm)
/// called them wrong.
/// - A hand within [`TOUCH_UP`] of the box moves its nearest point onto it by two-bone IK, the elbow
///   keeping its bend plane and the hand its orientation: the least change to the sample.
/// - Farther, the body bends forward and crouches as far as it must ([`Posture::reaching`]), and the
///   arm reaches for the box point nearest its shoulder, the hand turning with the forearm.
pub fn reach_object(model: &BodyModel, analysis: &SceneAnalysis, objects: &[usize], pose: &mut Pose) {
    let skel = &model.skeleton;
    let boxes: Vec<Aabb> = objects.iter().filter_map(|&i| analysis.objects.get(i)).map(|o| o.bounds).collect();
    let on_box = |p: Vec3| {
        let on = boxes.iter().map(|b| p.clamp(b.min, b.max));
        on.min_by(|a, b| a.distance(p).total_cmp(&b.distance(p)))
    };
    let arm = reaching_arm(skel, pose);
    let chain = ARMS[arm].1;
    // The hand point nearest the boxes, its distance and the box point nearest it.
    let nearest = |hands: &[Vec3]| {
        let on = hands.iter().filter_map(|&h| on_box(h).map(|q| (h.distance(q), h, q)));
        on.min_by(|a, b| a.0.total_cmp(&b.0))
    };
    let Some((d, ..)) = nearest(&hand_points(model, pose, arm)) else { return };
    let keep_hand = d <= TOUCH_UP;
    if !keep_hand {
        let j = skel.joint_positions(pose);
        let reach = Reacher::of(model, pose).reach;
        let ahead = forward(pose.facing());
        let posture = Posture::reaching(j[chain[0] as usize], j[HINGE as usize], ahead, reach, &boxes);
        posture.apply(skel, pose, Vec3::Y.cross(ahead).normalize_or_zero());
    }
    for _ in 0..REACH_PASSES {
        let joints = skel.joint_positions(pose);
        let hands = hand_points(model, pose, arm);
        let Some((d, hand, q)) = nearest(&hands) else { return };
        if d <= REACH_TOUCH + 0.005 {
            return;
        }
        let (hand, q) = if keep_hand {
            (hand, q)
        } else {
            let Some(q) = on_box(joints[chain[0] as usize]) else { return };
            let Some(&hand) = hands.iter().min_by(|a, b| a.distance(q).total_cmp(&b.distance(q))) else { return };
            (hand, q)
        };
        let gap = hand.distance(q).max(REACH_TOUCH);
        let target = joints[chain[2] as usize] + (q - hand) * (1.0 - REACH_TOUCH / gap);
        let hand_local = pose.rotations[chain[2] as usize];
        ik::reach_towards(skel, pose, chain, target, None);
        if !keep_hand {
            pose.rotations[chain[2] as usize] = hand_local;
        }
    }
}

/// Moves of the wrist towards the object: a hand's skin follows its wrist only in part (its
/// vertices near the wrist are weighted to the forearm too), so one move can leave it short.
const REACH_PASSES: usize = 3;

/// The world hand points of `arm` ([`ARMS`]) of `pose`.
fn hand_points(model: &BodyModel, pose: &Pose, arm: usize) -> Vec<Vec3> {
    let placement = Candidate { set: 0, heading: pose.heading(), translation: [pose.root.x, 0.0, pose.root.z] };
    let label = ARMS[arm].0.label();
    model.point_set(pose).into_iter().filter(|(_, l)| *l == label).map(|(p, _)| placement.world_point(p)).collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use std::f32::consts::FRAC_PI_2;
    use std::sync::Arc;

    use super::*;
    use crate::scene::{AnalysisOptions, procedural};

    /// The default scene's analysis.
    pub(crate) fn default_analysis() -> SceneAnalysis {
        crate::scene::analyse(Arc::new(procedural::default_scene()), AnalysisOptions::default(), |_| {}, || false)
            .unwrap()
    }

    /// A seated shape: thighs forward, shins straight on from them, so the feet stick out in the air.
    pub(crate) fn seated(skel: &Skeleton, pelvis_height: f32) -> Pose {
        let mut p = Pose::rest(skel);
        for j in [Joint::LeftUpLeg, Joint::RightUpLeg] {
            p.rotations[j as usize] = Quat::from_rotation_x(-FRAC_PI_2);
        }
        p.root.y = pelvis_height;
        p
    }

    #[test]
    fn an_arm_hanging_down_through_the_bed_passes_through_it_and_is_swapped_alone() {
        let skel = Skeleton::canonical();
        let a = default_analysis();
        let bed = a.objects.iter().find(|o| o.name == "bed_1").unwrap();
        let top = bed.surfaces.iter().find(|s| s.kind == crate::scene::affordance::SurfaceKind::Lying).unwrap();
        // Standing with the left shoulder 15 cm over the mattress's middle: the hanging arm goes into it.
        let mut p = Pose::rest(skel);
        let shoulder = skel.joint_positions(&p)[Joint::LeftArm as usize];
        ik::reach_towards(skel, &mut p, ARMS[0].1, shoulder - Vec3::Y * 0.5, None);
        p.root += Vec3::new(top.center.x, top.height + 0.15, top.center.z) - shoulder;
        assert!(arm_through(&a, skel, &p, 0), "the left arm down through the mattress");
        let mut high = p.clone();
        high.root.y += 1.0;
        assert!(!arm_through(&a, skel, &high, 0), "a metre higher it is clear");
        // With the left arm of another pose: only the left arm's joints change.
        let mut other = Pose::rest(skel);
        for q in other.rotations.iter_mut() {
            *q = Quat::from_rotation_x(0.3);
        }
        let swapped = with_arm(&p, &other, 0);
        for k in 0..p.rotations.len() {
            let left = ARM_JOINTS[..ARM_JOINTS.len() / 2].iter().any(|&j| j as usize == k);
            let expected = if left { other.rotations[k] } else { p.rotations[k] };
            assert_eq!(swapped.rotations[k], expected, "joint {k}");
        }
    }

    #[test]
    fn a_seated_pose_gets_its_feet_on_the_floor() {
        let skel = Skeleton::canonical();
        let a = default_analysis();
        let c = a.walkable.cell_center(a.walkable.width / 2, a.walkable.depth / 2);
        let mut p = seated(skel, a.floor.height + 0.5);
        p.root.x = c.x;
        p.root.z = c.z;
        let before = skel.joint_positions(&p);
        plant_feet(skel, &a, &mut p);
        let after = skel.joint_positions(&p);
        let rest = skel.rest_positions();
        for ankle in [Joint::LeftFoot, Joint::RightFoot] {
            let k = ankle as usize;
            assert!(before[k].y - a.floor.height > 0.3, "the test pose's feet start in the air");
            assert!((after[k].y - (a.floor.height + rest[k].y)).abs() < 0.02, "{ankle:?} at {}", after[k].y);
        }
        // The hips did not move: only the legs bent.
        assert!(after[Joint::Hips as usize].abs_diff_eq(before[Joint::Hips as usize], 1e-5));
    }

    #[test]
    fn a_lifted_foot_is_put_down_beside_the_other() {
        let model = BodyModel::canonical();
        let skel = &model.skeleton;
        let mut p = Pose::rest(skel);
        // The left knee bent forward lifts its foot.
        p.rotations[Joint::LeftUpLeg as usize] = Quat::from_rotation_x(-0.5);
        p.rotations[Joint::LeftLeg as usize] = Quat::from_rotation_x(0.6);
        let foot = |p: &Pose, part| model.lowest_point(p, &[part]);
        let lifted = foot(&p, BodyPart::LeftFoot) - foot(&p, BodyPart::RightFoot);
        assert!(lifted > 0.03, "the test pose lifts its left foot ({lifted:.3} m)");
        let hips = skel.joint_positions(&p)[Joint::Hips as usize];
        ground_feet(model, &mut p);
        let gap = foot(&p, BodyPart::LeftFoot) - foot(&p, BodyPart::RightFoot);
        assert!(gap.abs() < 0.005, "the left foot is {gap:.3} m above the right");
        assert!(skel.joint_positions(&p)[Joint::Hips as usize].abs_diff_eq(hips, 1e-5), "the hips stay");
    }

    #[test]
    fn a_reaching_hand_is_put_on_the_object() {
        let model = BodyModel::canonical();
        let a = default_analysis();
        let desk = a.objects.iter().position(|o| o.name == "desk_1").expect("the default scene's desk");
        let b = a.objects[desk].bounds;
        let hands = [BodyPart::LeftHand.label(), BodyPart::RightHand.label()];
        let hand_points = |p: &Pose| {
            let placement = Candidate { set: 0, heading: p.heading(), translation: [p.root.x, 0.0, p.root.z] };
            let local = model.point_set(p).into_iter().filter(|(_, l)| hands.contains(l));
            local.map(move |(q, _)| placement.world_point(q))
        };
        let hand_gap = |p: &Pose| hand_points(p).map(|q| a.objects[desk].box_distance(q)).fold(f32::INFINITY, f32::min);
        // The rest pose, its elbows bent (the wrists raised 25 cm) or not, moved so that its lowest
        // hand point hangs `gap` over the middle of the desk's top (its feet under it: the limbs are
        // fitted wherever the body is put).
        let at = |gap: f32, bent: bool| {
            let skel = &model.skeleton;
            let mut p = Pose::rest(skel);
            for (_, chain) in ARMS.iter().filter(|_| bent) {
                let wrist = skel.joint_positions(&p)[chain[2] as usize];
                ik::reach_towards(skel, &mut p, *chain, wrist + Vec3::new(0.0, 0.25, 0.05), Some(-Vec3::Z));
            }
            let hand = hand_points(&p).min_by(|x, y| x.y.total_cmp(&y.y)).expect("hand points");
            let centre = (b.min + b.max) * 0.5;
            p.root += Vec3::new(centre.x, b.max.y + gap, centre.z) - hand;
            p
        };
        for (gap, bent) in [(0.08, true), (0.2, true), (0.05, false)] {
            let mut p = at(gap, bent);
            let before = hand_gap(&p);
            assert!((before - gap).abs() < 0.01, "the hands start {before:.3} m off");
            let other = ARMS[1 - reaching_arm(&model.skeleton, &p)].1;
            let kept = other.map(|j| p.rotations[j as usize]);
            reach_object(model, &a, &[desk], &mut p);
            let after = hand_gap(&p);
            assert!(after < REACH_TOUCH + 0.02, "from {gap} m ({bent}), the hand is {after:.3} m from the desk");
            assert_eq!(other.map(|j| p.rotations[j as usize]), kept, "the other arm stays");
        }
    }

    #[test]
    fn a_low_box_is_reached_bent_then_crouched_and_a_high_one_standing() {
        let (shoulder, pivot, ahead, reach) = (Vec3::new(0.17, 1.4, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::Z, 0.62);
        let ahead_box = |top: f32| Aabb { min: Vec3::new(-0.5, 0.0, 0.3), max: Vec3::new(0.5, top, 0.8) };
        let shelf = Posture::reaching(shoulder, pivot, ahead, reach, &[ahead_box(1.8)]);
        assert_eq!((shelf.bend, shelf.crouch), (0.0, 0.0), "a shelf at shoulder height: {shelf:?}");
        let desk = Posture::reaching(shoulder, pivot, ahead, reach, &[ahead_box(0.75)]);
        assert!(desk.bend > 0.0 && desk.crouch == 0.0, "a desk's top is reached bending: {desk:?}");
        let nightstand = Posture::reaching(shoulder, pivot, ahead, reach, &[ahead_box(0.4)]);
        assert!(nightstand.crouch > 0.0, "a nightstand's top needs the knees too: {nightstand:?}");
        for p in [desk, nightstand] {
            assert!(p.distance <= EASY_REACH * reach, "{p:?}");
        }
        // Behind the body, bending forward does not help: the least distance is taken, unbent.
        let behind = Aabb { min: Vec3::new(-0.5, 0.0, -0.8), max: Vec3::new(0.5, 0.4, -0.3) };
        let p = Posture::reaching(shoulder, pivot, ahead, reach, &[behind]);
        assert!(p.distance > reach && p.bend == 0.0, "{p:?}");
    }
}
