//! Derived clips: motion the data does not have, made from real clips and labelled as derived.
//!
//! - **Sit on a seat** from an HDM05 squat: the feet stay planted, the pelvis is moved back until the
//!   thighs are level and down onto a seat of the given height (the lowest buttock point touches the seat
//!   top), the torso settles from the squat's forward lean to a slight backward lean, the arms from the
//!   squat's balancing reach to how they hung at the start with the hands on the thighs, the bottom is held
//!   2-4 s with breathing, then the squat's own ascent stands the body up. Every change is weighted by how
//!   far down the squat is, so standing frames stay real.
//! - **Lie on a bed or sofa** from an HDM05 floor lie-down: the descent is lifted onto a surface of the
//!   given height with a sit-on-the-edge entry (the pelvis lands 0.4 m behind the edge, which is behind
//!   the heels, the lower legs hanging over it); as the torso leans back the body turns a quarter about
//!   its pelvis, the feet rise and swing onto the surface, and it lies along the edge.
//! - **Get up from a bed or sofa**: a lie-down above played backwards (said so in the metadata).
//!
//! Each derivation also builds the support it assumes (a box of the seat or bed) so the result can be
//! measured: penetration of the body points into it, by the `pose_scoring` CPU twin.

use glam::{Quat, UVec3, Vec3};

use super::clip::{Action, Clip, ClipMeta};
use super::{ik, smoothstep};
use crate::body::pose_scoring::{self, BodyPointSets, Candidate};
use crate::body::{ARM_JOINTS, BodyModel, BodyPart, Joint, Pose, Skeleton};
use crate::scene::SdfGrid;

/// An axis-aligned box the derived motion rests on (seat or lying surface), in the clip's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Support {
    pub min: Vec3,
    pub max: Vec3,
}

impl Support {
    fn distance(&self, p: Vec3) -> f32 {
        let c = (self.min + self.max) * 0.5;
        let h = (self.max - self.min) * 0.5;
        let q = (p - c).abs() - h;
        q.max(Vec3::ZERO).length() + q.max_element().min(0.0)
    }

    /// The box as an exact SDF on a 2 cm grid around it, for `pose_scoring`.
    pub fn sdf(&self) -> SdfGrid {
        let voxel = 0.02;
        let origin = self.min - Vec3::splat(0.4);
        let dims = (((self.max + Vec3::splat(0.4)) - origin) / voxel).ceil().as_uvec3() + UVec3::ONE;
        let mut values = Vec::with_capacity((dims.x * dims.y * dims.z) as usize);
        for z in 0..dims.z {
            for y in 0..dims.y {
                for x in 0..dims.x {
                    values.push(self.distance(origin + Vec3::new(x as f32, y as f32, z as f32) * voxel));
                }
            }
        }
        SdfGrid { origin, voxel, dims, values }
    }
}

/// What a derivation made, with its support and how well the body rests on it.
pub struct Derived {
    pub clip: Clip,
    pub support: Support,
    /// Over the frames on the support: mean fraction of body points inside it and the deepest one (m).
    pub penetration_fraction: f32,
    pub max_penetration: f32,
}

fn forward(pose: &Pose) -> Vec3 {
    let h = pose.heading();
    Vec3::new(h.sin(), 0.0, h.cos())
}

/// Pre-multiplies joint `j`'s world rotation by `r` (its children follow).
fn rotate_world(skel: &Skeleton, pose: &mut Pose, j: usize, r: Quat) {
    let world = skel.world_transforms(pose);
    let parent = skel.parents[j].map(|p| Quat::from_mat3a(&world[p].matrix3)).unwrap_or(Quat::IDENTITY);
    let own = Quat::from_mat3a(&world[j].matrix3);
    pose.rotations[j] = (parent.inverse() * r * own).normalize();
}

/// Lowest point of the body's pelvis and thigh points (the buttocks on a seat).
fn lowest_seat_point(model: &BodyModel, pose: &Pose) -> f32 {
    model.lowest_point(pose, &[BodyPart::Pelvis, BodyPart::LeftThigh, BodyPart::RightThigh])
}

fn ankles(skel: &Skeleton, pose: &Pose) -> [Vec3; 2] {
    let p = skel.joint_positions(pose);
    [p[Joint::LeftFoot as usize], p[Joint::RightFoot as usize]]
}

/// Body points inside `support` per frame of `range`: mean fraction and deepest point.
fn penetration(model: &BodyModel, support: &Support, poses: &[Pose]) -> (f32, f32) {
    if poses.is_empty() {
        return (0.0, 0.0);
    }
    let grid = support.sdf();
    let mut sets = BodyPointSets::default();
    let mut candidates = Vec::with_capacity(poses.len());
    for pose in poses {
        let set = sets.push_set(model.point_set(pose));
        candidates.push(Candidate { set, heading: pose.heading(), translation: [pose.root.x, 0.0, pose.root.z] });
    }
    let scores = pose_scoring::cpu(&grid, &sets, &candidates);
    let n = model.points.len().max(1) as f32;
    let fraction = scores.iter().map(|s| s.penetration_count as f32 / n).sum::<f32>() / scores.len() as f32;
    let deepest = scores.iter().map(|s| s.max_depth).fold(0.0, f32::max);
    (fraction, deepest)
}

/// Lifts frames whose body points go below the floor (y = 0): a real floor lie-down retargeted onto a
/// thicker body sinks into the floor by the difference. The lift is the deepest point over a window of
/// +-5 frames, so it never jerks.
pub fn keep_above_floor(model: &BodyModel, poses: &mut [Pose]) {
    let depth: Vec<f32> = poses
        .iter()
        .map(|p| (-model.point_set(p).iter().map(|(q, _)| q.y).fold(f32::INFINITY, f32::min)).max(0.0))
        .collect();
    for (t, pose) in poses.iter_mut().enumerate() {
        let window = &depth[t.saturating_sub(5)..(t + 6).min(depth.len())];
        pose.root.y += window.iter().copied().fold(0.0, f32::max);
    }
}

fn breathing(skel: &Skeleton, pose: &mut Pose, t: usize, amplitude_deg: f32) {
    let phase = t as f32 / crate::motion::clip::FPS * std::f32::consts::TAU * 0.25;
    let lateral = Quat::from_rotation_y(pose.heading()) * Vec3::X;
    rotate_world(
        skel,
        pose,
        Joint::Spine1 as usize,
        Quat::from_axis_angle(lateral, (amplitude_deg * phase.sin()).to_radians()),
    );
}

/// `poses` turned by `turn` about the vertical and moved so the first frame's root is over the origin.
fn turned(poses: &[Pose], turn: f32) -> Vec<Pose> {
    let Some(first) = poses.first() else { return Vec::new() };
    let start = Quat::from_rotation_y(turn) * first.root;
    poses
        .iter()
        .map(|p| {
            let mut q = p.rotate_about_y(turn);
            q.root -= Vec3::new(start.x, 0.0, start.z);
            q
        })
        .collect()
}

/// The clip's poses turned and moved so its first frame stands at the origin facing +Z: supports are
/// then axis-aligned boxes in the body's own frame.
fn normalised(clip: &Clip) -> Vec<Pose> {
    turned(&clip.poses, -clip.poses.first().map_or(0.0, |p| p.heading()))
}

fn derived_meta(source: &Clip, how: String) -> ClipMeta {
    ClipMeta { derived: Some(how), ..source.meta.clone() }
}

/// Where along the thigh, from the hip, a seated hand's wrist rests, and how far over the thigh's
/// axis (its radius and the hand's thickness).
const WRIST_ALONG_THIGH: f32 = 0.55;
const WRIST_OVER_THIGH: f32 = 0.10;

/// Fewest frames the hands take to come onto the thighs or leave them.
const HANDS_FRAMES: f32 = 15.0;

/// `values` changed by at most `step` a frame, never lowered: a rise that is too fast starts earlier,
/// a fall that is too fast ends later (the hands are on the thighs when the body lands on the seat;
/// arriving later, a sit-down's held frame still had them in the air).
fn rate_limited(values: &[f32], step: f32) -> Vec<f32> {
    let mut out = values.to_vec();
    for t in 1..out.len() {
        out[t] = out[t].max(out[t - 1] - step);
    }
    for t in (0..out.len().saturating_sub(1)).rev() {
        out[t] = out[t].max(out[t + 1] - step);
    }
    out
}

/// Turns each arm `share` of the way (in joint rotations, so nothing flips on the way) from where it
/// is to its wrist resting on top of its thigh, the elbow back and down, the wrist straight.
fn hands_on_thighs(skel: &Skeleton, pose: &mut Pose, share: f32) {
    if share <= 0.0 {
        return;
    }
    let elbow_pole = -forward(pose) - Vec3::Y * 0.3;
    for (arm, thigh) in [
        ([Joint::LeftArm, Joint::LeftForeArm, Joint::LeftHand], [Joint::LeftUpLeg, Joint::LeftLeg]),
        ([Joint::RightArm, Joint::RightForeArm, Joint::RightHand], [Joint::RightUpLeg, Joint::RightLeg]),
    ] {
        let j = skel.joint_positions(pose);
        let on_thigh = j[thigh[0] as usize].lerp(j[thigh[1] as usize], WRIST_ALONG_THIGH) + Vec3::Y * WRIST_OVER_THIGH;
        let mut resting = pose.clone();
        ik::reach_towards(skel, &mut resting, arm, on_thigh, Some(elbow_pole));
        for joint in [arm[0], arm[1]] {
            let k = joint as usize;
            pose.rotations[k] = pose.rotations[k].slerp(resting.rotations[k], share).normalize();
        }
    }
}

/// How far apart (sideways per unit forward) seated knees point.
const KNEE_OUT: f32 = 0.25;

/// A sit-down onto a seat of `seat_height` (m), held `hold_frames`, from a squat clip.
pub fn sit_from_squat(model: &BodyModel, squat: &Clip, seat_height: f32, hold_frames: usize) -> Option<Derived> {
    let skel = &model.skeleton;
    let poses = &normalised(squat);
    let bottom = (0..poses.len()).min_by(|&a, &b| poses[a].root.y.total_cmp(&poses[b].root.y))?;
    let upright = poses[..=bottom].iter().map(|p| p.root.y).fold(0.0, f32::max);
    let low = poses[bottom].root.y;
    if upright - low < 0.25 {
        return None;
    }
    let depth = |p: &Pose| smoothstep((upright - p.root.y) / (upright - low));

    // The seated target at the bottom: thighs level (pelvis a thigh length behind the knees, knees above
    // the ankles), torso from its squat lean to 10 degrees back.
    let fwd = forward(&poses[bottom]);
    let base = ankles(skel, &poses[bottom]);
    let feet_mid = (base[0] + base[1]) * 0.5;
    let thigh = skel.offsets[Joint::LeftLeg as usize].length();
    let joints = skel.joint_positions(&poses[bottom]);
    let spine = joints[Joint::Neck as usize] - joints[Joint::Hips as usize];
    let lateral = fwd.cross(Vec3::Y).normalize();
    let lean = spine.dot(fwd).atan2(spine.y) + 10f32.to_radians();
    let back = Vec3::new(feet_mid.x, 0.0, feet_mid.z)
        - fwd * thigh * 0.95
        - Vec3::new(poses[bottom].root.x, 0.0, poses[bottom].root.z);

    // The standing start's feet, flat on the floor: a seated foot goes back to that.
    let start_world = skel.world_transforms(&poses[0]);
    let start_feet = [Joint::LeftFoot, Joint::RightFoot].map(|f| Quat::from_mat3a(&start_world[f as usize].matrix3));
    let rest = skel.rest_positions();
    // `lift` raises the body, not the feet: they stay where the squat has them on the floor (pinned
    // after the lift they went up with it, 25 cm off the floor while seated on a 0.40 m seat).
    let shape = |pose: &Pose, lift: f32, w: f32| -> Pose {
        let mut p = pose.clone();
        let pins = ankles(skel, pose);
        p.root += back * w + Vec3::Y * lift;
        // Distributed over pelvis and spine so the back curves rather than bends at one joint.
        for (joint, share) in [(Joint::Hips, 0.5), (Joint::LowerBack, 0.3), (Joint::Spine, 0.2)] {
            rotate_world(skel, &mut p, joint as usize, Quat::from_axis_angle(lateral, lean * share * w));
        }
        // The head keeps looking where the squat looks: a squat leans forward with the neck raised to
        // look ahead, and leaned back with the torso that neck looked at the ceiling.
        rotate_world(skel, &mut p, Joint::Neck as usize, Quat::from_axis_angle(lateral, -lean * w));
        let turn = Quat::from_rotation_y(pose.heading() - poses[0].heading());
        for (side, pin) in pins.into_iter().enumerate() {
            let (up, knee, foot) = if side == 0 {
                (Joint::LeftUpLeg, Joint::LeftLeg, Joint::LeftFoot)
            } else {
                (Joint::RightUpLeg, Joint::RightLeg, Joint::RightFoot)
            };
            // A squat's knees open wide over raised heels; seated, they point forward, a little
            // apart, over flat feet (kept in the squat's plane the knees of a raised pelvis splayed
            // sideways and down, the toes 13 cm off the floor).
            let out = Vec3::Y.cross(fwd) * if side == 0 { 1.0 } else { -1.0 };
            let seated = (fwd + out * KNEE_OUT).normalize();
            let j = skel.joint_positions(&p);
            let own = (j[knee as usize] - j[up as usize]).normalize_or(seated);
            let pole = own.lerp(seated, w).normalize_or(seated);
            let floor = rest[foot as usize].y;
            ik::reach_ankle_towards(
                skel,
                &mut p,
                side == 0,
                Vec3::new(pin.x, pin.y + (floor - pin.y) * w, pin.z),
                Some(pole),
            );
            let world = skel.world_transforms(&p);
            let rot = |j: Joint| Quat::from_mat3a(&world[j as usize].matrix3);
            let flat = rot(foot).slerp(turn * start_feet[side], w);
            p.rotations[foot as usize] = (rot(knee).inverse() * flat).normalize();
        }
        // A squat reaches forward or up with the arms for balance; a person sitting down on a seat
        // does not: the arms go back to how they hung while standing at the clip's start, and the
        // hands come to rest on the thighs (hanging straight, they went into the seat or the bed).
        for joint in ARM_JOINTS {
            let j = joint as usize;
            p.rotations[j] = p.rotations[j].slerp(poses[0].rotations[j], w).normalize();
        }
        p
    };
    // Height: the buttocks touch the seat top at the bottom; other frames move in proportion.
    // Twice: with the feet pinned, lifting the pelvis tilts the thighs and moves their lowest point.
    let lift =
        (0..2).fold(0.0, |lift, _| seat_height - lowest_seat_point(model, &shape(&poses[bottom], lift, 1.0)) + lift);
    let place = |pose: &Pose, w: f32| shape(pose, lift * w, w);

    let mut out = Vec::new();
    let mut labels = Vec::new();
    let descent_start = (0..bottom).rev().find(|&t| depth(&poses[t]) < 0.02).unwrap_or(0);
    let ascent_end = (bottom..poses.len()).find(|&t| depth(&poses[t]) < 0.02).unwrap_or(poses.len() - 1);
    for (t, pose) in poses.iter().enumerate().take(bottom + 1) {
        out.push(place(pose, depth(pose)));
        labels.push(if t <= descent_start {
            Action::Stand
        } else if t == bottom {
            Action::Sit
        } else {
            Action::StandToSit
        });
    }
    let held = out.last()?.clone();
    for k in 0..hold_frames {
        let mut p = held.clone();
        breathing(skel, &mut p, k, 1.5);
        out.push(p);
        labels.push(Action::Sit);
    }
    for (t, pose) in poses.iter().enumerate().skip(bottom + 1) {
        out.push(place(pose, depth(pose)));
        labels.push(if t >= ascent_end { Action::Stand } else { Action::SitToStand });
    }
    // The hands come onto the thighs in the lower half of the descent and leave them in the upper
    // half of the ascent, at least HANDS_FRAMES each way (the squat's ascent rises fast).
    let down: Vec<f32> = poses[..=bottom]
        .iter()
        .map(depth)
        .chain(std::iter::repeat_n(1.0, hold_frames))
        .chain(poses[bottom + 1..].iter().map(depth))
        .map(|w| smoothstep((w - 0.5) / 0.5))
        .collect();
    for (p, share) in out.iter_mut().zip(rate_limited(&down, 1.0 / HANDS_FRAMES)) {
        hands_on_thighs(skel, p, share);
    }

    let half_width = 0.25;
    let support = {
        let root = held.root;
        let centre = Vec3::new(root.x, 0.0, root.z) - fwd * 0.05;
        let ext = lateral.abs() * half_width + fwd.abs() * 0.22;
        Support {
            min: Vec3::new(centre.x - ext.x, 0.0, centre.z - ext.z),
            max: Vec3::new(centre.x + ext.x, seat_height, centre.z + ext.z),
        }
    };
    let on_seat: Vec<Pose> =
        out.iter().zip(&labels).filter(|(_, l)| **l == Action::Sit).map(|(p, _)| p.clone()).collect();
    let (penetration_fraction, max_penetration) = penetration(model, &support, &on_seat);
    let contacts = super::feet::canonical(skel, &out).contacts();
    let how = format!(
        "derived: sit-down onto a {seat_height:.2} m seat from the real squat {} (feet kept planted and set flat, knees forward, pelvis moved back \
         {:.2} m and lifted {lift:+.2} m at the bottom onto the seat, torso leaned back {:.0} deg, arms back to the standing start's with the hands on the thighs, bottom held {:.1} s \
         with breathing); not a performed sit-down",
        squat.name,
        back.length(),
        lean.to_degrees(),
        hold_frames as f32 / crate::motion::clip::FPS
    );
    let clip = Clip {
        name: format!("{}_sit{:02}", squat.name, (seat_height * 100.0).round() as u32),
        meta: derived_meta(squat, how),
        poses: out,
        labels,
        contacts,
    };
    Some(Derived { clip, support, penetration_fraction, max_penetration })
}

/// Depth behind the surface's edge (m) of the line a derived lie-down lies along: a body's half
/// width and a few centimetres, so a sofa's backrest behind a 0.55 m seat stays clear.
const LYING_LINE: f32 = 0.28;

/// Least number of frames the turn onto the surface takes (the floor clip may lean back faster).
const TURN_FRAMES: f32 = 24.0;

/// Backward lean of the torso (radians) from the vertical, towards -Z: the floor clip, turned so the
/// seated legs point along +Z, lies back along -Z.
fn lean_back(skel: &Skeleton, pose: &Pose) -> f32 {
    let p = skel.joint_positions(pose);
    let torso = p[Joint::Neck as usize] - p[Joint::Hips as usize];
    (-torso.z).atan2(torso.y)
}

/// A lie-down onto a surface `height` high (bed or sofa), from a floor lie-down clip; the body turns
/// onto its `left` (seen from above, counter-clockwise) or right as it lies back.
pub fn lie_from_floor(model: &BodyModel, lie: &Clip, height: f32, left: bool) -> Option<Derived> {
    let skel = &model.skeleton;
    let upright = lie.poses.iter().take(15).map(|p| p.root.y).fold(0.0, f32::max);
    let low = lie.poses.iter().map(|p| p.root.y).fold(f32::INFINITY, f32::min);
    if upright - low < 0.4 {
        return None;
    }
    // "Seated" when the floor pelvis is within 12 cm of its lowest height.
    let down = |p: &Pose| smoothstep((upright - p.root.y) / (upright - low - 0.12));
    let sit_moment = lie.poses.iter().position(|p| down(p) >= 1.0)?;
    // The clip is turned so the legs, stretched out on the floor when seated, point along +Z: the
    // surface's edge then runs along x, whichever way the performer turned while sitting down.
    let legs = {
        let a = ankles(skel, &lie.poses[sit_moment]);
        let d = (a[0] + a[1]) * 0.5 - lie.poses[sit_moment].root;
        Vec3::new(d.x, 0.0, d.z).try_normalize().unwrap_or(forward(&lie.poses[0]))
    };
    let poses = &turned(&lie.poses, -legs.x.atan2(legs.z));
    let fwd = Vec3::Z;
    let lateral = fwd.cross(Vec3::Y).normalize();
    let start_ankles = ankles(skel, &poses[0]);
    let heel_line = start_ankles[0].dot(fwd).min(start_ankles[1].dot(fwd)) - 0.05;
    // The seated thighs lie on the surface with the knees at its edge, so the edge is a thigh length in
    // front of the seated pelvis; it must stay behind the standing heels, so the pelvis lands further
    // back where needed.
    let thigh = skel.offsets[Joint::LeftLeg as usize].length();
    let seated = poses[sit_moment].root.dot(fwd);
    let shift = (heel_line - (seated + 0.95 * thigh)).min(0.0);
    let edge = seated + shift + 0.95 * thigh;
    let shin = skel.offsets[Joint::LeftFoot as usize].length();
    let knee_height = height + 0.06;
    let sit_root = poses[sit_moment].root + fwd * shift;

    // Seated on the edge, the body turns a quarter about its pelvis as it leans back, so it lies along
    // the edge as people lie on a sofa or get into bed from its side (a floor lie-down lies straight
    // back, which on furniture would put the head through a sofa's back or hang the legs off a bed).
    // The turn follows the lean, runs ahead of it, never goes back, and takes at least TURN_FRAMES.
    let sign = if left { 1.0 } else { -1.0 };
    let mut turn = vec![0.0f32; poses.len()];
    for t in sit_moment..poses.len() {
        let wanted = smoothstep((lean_back(skel, &poses[t]) - 5f32.to_radians()) / 30f32.to_radians());
        let before = if t > 0 { turn[t - 1] } else { 0.0 };
        turn[t] = wanted.max(before).min(before + 1.0 / TURN_FRAMES);
    }

    let mut out: Vec<Pose> = poses
        .iter()
        .enumerate()
        .map(|(t, pose)| {
            let (w, s) = (down(pose), turn[t]);
            let mut p = pose.clone();
            p.root += Vec3::Y * (height * w) + fwd * (shift * w);
            if t >= sit_moment {
                // The floor clip's own shuffles after sitting turn with the body; the pelvis settles
                // onto the lying line.
                let q = Quat::from_rotation_y(sign * std::f32::consts::FRAC_PI_2 * s);
                let root = sit_root + q * flat(p.root - sit_root);
                let depth = root.dot(fwd) + (edge - LYING_LINE - root.dot(fwd)) * s;
                p = p.rotate_about_y(sign * std::f32::consts::FRAC_PI_2 * s);
                p.root = Vec3::new(root.x, p.root.y, root.z) + fwd * (depth - root.dot(fwd));
            }
            p
        })
        .collect();
    // Once it turns it is seated: the floor clip's descent stays as it was.
    rest_on_surface(model, &mut out, height, |t| smoothstep(turn[t] / 0.3));

    let mut labels = Vec::with_capacity(poses.len());
    for (t, (pose, p)) in poses.iter().zip(&mut out).enumerate() {
        let (w, s) = (down(pose), turn[t]);
        let natural_joints = skel.joint_positions(p);
        // Standing, the feet stay where they stood; as the pelvis comes over the surface the shins
        // move to hang from the edge, so the knees never sink into it. Turning, the feet rise first,
        // then swing onto the surface with the body.
        let hang = smoothstep((w - 0.4) / 0.5);
        let (rise, swing) = (smoothstep(s / 0.6), smoothstep((s - 0.25) / 0.75));
        let floor_pins = ankles(skel, pose);
        for (side, pin) in floor_pins.into_iter().enumerate() {
            let (hip, knee, ankle) = if side == 0 {
                (Joint::LeftUpLeg, Joint::LeftLeg, Joint::LeftFoot)
            } else {
                (Joint::RightUpLeg, Joint::RightLeg, Joint::RightFoot)
            };
            let natural = natural_joints[ankle as usize];
            let own_bend = natural_joints[knee as usize] - natural_joints[hip as usize];
            let across = pin.dot(lateral);
            let knee = fwd * (edge + 0.03) + lateral * across + Vec3::Y * knee_height;
            let hanging = knee + (Vec3::NEG_Y + fwd * 0.15).normalize() * shin;
            let hanging = Vec3::new(hanging.x, hanging.y.max(pin.y), hanging.z);
            let held = pin.lerp(hanging, hang);
            let off = natural - held;
            let target = held + Vec3::new(off.x * swing, off.y * rise, off.z * swing);
            // Hanging or raised, the knee bends forward and up over the edge, never down into the
            // surface (square to the thigh-to-foot line, which a fixed pole would lie along as the
            // foot rises); swung onto it, the knee bends as the floor clip's did.
            let e = (target - natural_joints[hip as usize]).normalize_or_zero();
            let over = (fwd * -e.y + Vec3::Y * e.dot(fwd)).try_normalize().unwrap_or(Vec3::Y);
            let pole = (hang > 0.0).then(|| over.lerp(own_bend.normalize_or_zero(), swing));
            ik::reach_ankle_towards(skel, p, side == 0, target, pole);
        }
        // Lying once turned and reclined: the floor clip says so from the moment it sits.
        let reclined = s >= 1.0 && lean_back(skel, pose) >= 60f32.to_radians();
        labels.push(match lie.labels[t] {
            Action::Lie if !reclined => Action::StandToLie,
            label => label,
        });
    }

    let length = 2.4;
    let depth = 0.8;
    let support = {
        let mid = fwd * (edge - depth * 0.5) + lateral * sit_root.dot(lateral);
        let ext = lateral.abs() * length * 0.5 + fwd.abs() * depth * 0.5;
        Support {
            min: Vec3::new(mid.x - ext.x, 0.0, mid.z - ext.z),
            max: Vec3::new(mid.x + ext.x, height, mid.z + ext.z),
        }
    };
    let lying: Vec<Pose> =
        out.iter().zip(&labels).filter(|(_, l)| **l == Action::Lie).map(|(p, _)| p.clone()).collect();
    let (penetration_fraction, max_penetration) = penetration(model, &support, &lying);
    let contacts = super::feet::canonical(skel, &out).contacts();
    let how = format!(
        "derived: lie-down onto a {height:.2} m surface (bed or sofa) from the real floor lie-down {} (descent lifted \
         onto the surface with a sit-on-the-edge entry, pelvis moved {:.2} m back; seated, the body turns a quarter to \
         its {} about the pelvis as it leans back, the feet rising off the floor and swinging onto the surface, so it \
         lies along the edge {LYING_LINE:.2} m behind it); not a performed lie-down on furniture",
        lie.name,
        -shift,
        if left { "left" } else { "right" }
    );
    let clip = Clip {
        name: format!("{}_onto{:02}{}", lie.name, (height * 100.0).round() as u32, if left { "l" } else { "r" }),
        meta: derived_meta(lie, how),
        poses: out,
        labels,
        contacts,
    };
    Some(Derived { clip, support, penetration_fraction, max_penetration })
}

/// Frames away over which [`rest_on_surface`] averages a gap, so the body settles without a jerk.
const REST_WINDOW: usize = 5;

/// Puts the body's lowest resting point (pelvis, back, thighs, head) on the surface `height` high,
/// as far as `on` says (1 on the surface, 0 not): a floor lie-down retargeted onto our
/// body does not keep its back on the floor (the pelvis of one HDM05 clip rises 5 cm as it lies there),
/// and on furniture that reads as hovering.
fn rest_on_surface(model: &BodyModel, poses: &mut [Pose], height: f32, on: impl Fn(usize) -> f32) {
    let parts =
        [BodyPart::Pelvis, BodyPart::Back, BodyPart::LeftThigh, BodyPart::RightThigh, BodyPart::Head].map(|p| p as u32);
    let gap: Vec<f32> = poses
        .iter()
        .enumerate()
        .map(|(t, p)| {
            let lowest = model
                .point_set(p)
                .into_iter()
                .filter(|(_, part)| parts.contains(part))
                .map(|(q, _)| q.y)
                .fold(f32::INFINITY, f32::min);
            on(t) * (lowest - height)
        })
        .collect();
    for (t, pose) in poses.iter_mut().enumerate() {
        let window = &gap[t.saturating_sub(REST_WINDOW)..(t + REST_WINDOW + 1).min(gap.len())];
        pose.root.y -= window.iter().sum::<f32>() / window.len() as f32;
    }
}

fn flat(v: Vec3) -> Vec3 {
    Vec3::new(v.x, 0.0, v.z)
}

/// `derived` played backwards: getting up from the surface it lay down on.
pub fn reversed(derived: &Derived) -> Derived {
    let c = &derived.clip;
    let labels = c
        .labels
        .iter()
        .rev()
        .map(|l| match l {
            Action::StandToLie => Action::LieToStand,
            Action::StandToSit => Action::SitToStand,
            Action::SitToStand => Action::StandToSit,
            Action::LieToStand => Action::StandToLie,
            other => *other,
        })
        .collect();
    let how = format!("{}; then time-reversed into a get-up", c.meta.derived.as_deref().unwrap_or("derived"));
    let clip = Clip {
        name: format!("{}_reversed", c.name),
        meta: ClipMeta { derived: Some(how), ..c.meta.clone() },
        poses: c.poses.iter().rev().cloned().collect(),
        labels,
        contacts: c.contacts.iter().rev().copied().collect(),
    };
    Derived { clip, ..*derived }
}
