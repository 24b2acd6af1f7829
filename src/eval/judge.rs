//! What a person watching sees (DESIGN.md, "Metrics"): each step judged at the frame its pose is
//! reached, from the skinned body points against the scene, and each motion judged as walking.
//!
//! Per step, the rules (tolerances in metres):
//! - **sit** is right when the buttocks (the middle of the pelvis points) are over a *seat* ([`is_seat`]: not a bed's or a table's) of an object
//!   that affords sitting (or over the object the step named: `sit@bed` may sit on the bed's edge), the lowest buttock point is within [`TOUCH`] above it (and not more than
//!   [`SUNK`] below), a foot point is within [`FOOT_DOWN`] of the floor, and, on a seat with a backrest,
//!   the body faces the seat's front within [`SIT_TURN`] (not sideways along a sofa);
//! - **lie** is right when the torso (hips to neck) is within [`LIE_TILT`] of horizontal, at least half
//!   of the body points are over a lying surface of one object that affords lying, the back or
//!   pelvis touches it (within [`TOUCH`]), and the body lies along the surface's length within
//!   [`LIE_TURN`] (not across a bed);
//! - **stand** / **walk** are right when both feet are within [`FOOT_DOWN`] of the floor and the torso
//!   is within [`UPRIGHT_TILT`] of vertical; **squat** when the feet are down and the pelvis is under
//!   [`SQUAT_PELVIS`] above the floor; **reach** when the feet are down and a hand is within [`REACH`]
//!   of the target object's box. A stand, squat or reach at an object also must not turn its back on
//!   it (faces within [`STAND_TURN`] of the way to it; at a window, within [`WINDOW_TURN`]).
//! - **every step** is wrong where a limb or the head passes through a piece of furniture
//!   ([`passes_through`]): a shin down through a mattress to the floor, a forearm through a table
//!   top, a head up in a bunk's top bed.
//!
//! Every step reports the object it used: the one whose surface the buttocks are over, else the nearest.
//!
//! Per motion: stepping cadence over the walking frames (root faster than [`WALKING_SPEED`]) and the
//! left/right alternation of the foot strikes; the median slide of near-floor feet (the median: the
//! mean is dominated by swing frames); the largest per-frame jump of a joint relative to the root; the
//! largest change of root speed between frames; the frames in the bind pose; and the frames with a
//! limb or the head through furniture (the step rule, on every frame).

use glam::{Quat, Vec2, Vec3};
use serde::Serialize;

use crate::body::pose_scoring::Candidate;
use crate::body::{BodyModel, BodyPart, Joint, NET_JOINTS, Pose, Skeleton, turn_from};
use crate::motion::feet::{self, NEAR_FLOOR};
use crate::scene::affordance::{Affordance, ObjectInfo, SupportSurface, SurfaceKind, is_seat};
use crate::scene::moved::Timeline;
use crate::scene::{Category, SceneAnalysis};

/// A body part touches a surface when its lowest point is at most this far above it.
pub const TOUCH: f32 = 0.03;
/// ... and at most this far below it (deeper is sitting in the cushion, then through it).
pub const SUNK: f32 = 0.05;
/// A foot is down when its lowest point is within this of the floor.
pub const FOOT_DOWN: f32 = 0.05;
/// Largest torso tilt from horizontal of a lying body (radians, 30 degrees).
pub const LIE_TILT: f32 = std::f32::consts::PI / 6.0;
/// Largest turn of a seated body from its seat's front (radians, 45 degrees: nearer the front than
/// the side).
pub const SIT_TURN: f32 = std::f32::consts::FRAC_PI_4;
/// Largest angle between a lying body (feet to head) and its surface's length (radians, 45 degrees:
/// nearer along than across).
pub const LIE_TURN: f32 = std::f32::consts::FRAC_PI_4;
/// Largest turn of a body standing or squatting at an object from the way to it (radians, 90
/// degrees: beside it is at it, with the back to it is not).
pub const STAND_TURN: f32 = std::f32::consts::FRAC_PI_2;
/// ... and at a window, which one stands at to look out (radians, 45 degrees: nearer facing it than
/// beside it).
pub const WINDOW_TURN: f32 = std::f32::consts::FRAC_PI_4;

/// Largest turn from the way to `o` of a body standing, squatting or reaching at it:
/// [`WINDOW_TURN`] at a window, [`STAND_TURN`] at anything else.
pub fn facing_limit(o: &ObjectInfo) -> f32 {
    if o.category == Category::Window { WINDOW_TURN } else { STAND_TURN }
}
/// Largest torso tilt from vertical of a standing body (radians, 20 degrees).
pub const UPRIGHT_TILT: f32 = std::f32::consts::PI / 9.0;
/// Highest pelvis above the floor of a squat.
pub const SQUAT_PELVIS: f32 = 0.65;
/// Farthest a reaching hand may be from the target's box.
pub const REACH: f32 = 0.10;
/// Surfaces count as under a point this far beyond their rectangle.
const OVER_MARGIN: f32 = 0.05;
/// The limbs' bones, hip to knee to ankle and shoulder to elbow to wrist, with their names.
pub const LIMB_BONES: [(Joint, Joint, &str); 8] = [
    (Joint::LeftUpLeg, Joint::LeftLeg, "left thigh"),
    (Joint::LeftLeg, Joint::LeftFoot, "left shin"),
    (Joint::RightUpLeg, Joint::RightLeg, "right thigh"),
    (Joint::RightLeg, Joint::RightFoot, "right shin"),
    (Joint::LeftArm, Joint::LeftForeArm, "left upper arm"),
    (Joint::LeftForeArm, Joint::LeftHand, "left forearm"),
    (Joint::RightArm, Joint::RightForeArm, "right upper arm"),
    (Joint::RightForeArm, Joint::RightHand, "right forearm"),
];
/// Frames a foot must be off the floor before its landing counts as a step (0.13 s; a swing lasts
/// about 0.4 s).
const MIN_SWING: usize = 4;
/// Root speed (m/s) above which a frame is walking.
pub const WALKING_SPEED: f32 = 0.3;

/// What a step asks of the body (the program's action, without the pipeline's types).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Expect {
    Sit,
    Lie,
    Stand,
    Walk,
    Squat,
    Reach,
}

#[derive(Clone, Debug, Serialize)]
pub struct StepJudgement {
    pub expect: Expect,
    pub right: bool,
    /// The object the step used (the pelvis is over one of its surfaces, else the nearest), and its
    /// category.
    pub object: Option<String>,
    pub category: Option<String>,
    /// Why it is wrong, in words; empty when right.
    pub why: Vec<String>,
    /// Torso tilt from horizontal, degrees.
    pub torso_tilt_deg: f32,
    /// Lowest foot point above the floor.
    pub foot_gap: f32,
    /// Lowest buttock (sit) or back (lie) point above the surface used.
    pub surface_gap: Option<f32>,
    /// How far the body is turned from the way its surface is used, degrees: a sit from its seat's
    /// front (seats with a backrest), a lie from its surface's length, a stand or squat at an object
    /// from the way to it.
    pub turned_deg: Option<f32>,
}

/// The body points of `pose` in the world, with their parts.
fn world_points(model: &BodyModel, pose: &Pose) -> Vec<(Vec3, BodyPart)> {
    let placement = Candidate { set: 0, heading: pose.heading(), translation: [pose.root.x, 0.0, pose.root.z] };
    model
        .point_set(pose)
        .into_iter()
        .map(|(p, label)| (placement.world_point(p), BodyPart::ALL[label as usize]))
        .collect()
}

/// Where the body sits: the middle of its pelvis points, at their lowest (what a person looks at,
/// whatever height a rig puts its pelvis joint at).
fn buttocks(points: &[(Vec3, BodyPart)]) -> Option<Vec3> {
    let pelvis: Vec<Vec3> = points.iter().filter(|(_, part)| *part == BodyPart::Pelvis).map(|(p, _)| *p).collect();
    let n = pelvis.len() as f32;
    let mid = pelvis.iter().copied().sum::<Vec3>() / n.max(1.0);
    (!pelvis.is_empty()).then(|| Vec3::new(mid.x, lowest(points, &[BodyPart::Pelvis]), mid.z))
}

fn lowest(points: &[(Vec3, BodyPart)], parts: &[BodyPart]) -> f32 {
    points.iter().filter(|(_, part)| parts.contains(part)).map(|(p, _)| p.y).fold(f32::INFINITY, f32::min)
}

fn over(s: &SupportSurface, p: Vec3) -> bool {
    s.covers(p, OVER_MARGIN)
}

/// The highest seat under `p`, not above it: a seat ([`is_seat`]) of a sit-affording object, or any
/// seat or lying surface of an object the step named (a bed's edge, when asked to sit on the bed).
pub fn seat_under<'a>(
    analysis: &'a SceneAnalysis,
    targets: &[usize],
    p: Vec3,
) -> Option<(&'a ObjectInfo, &'a SupportSurface)> {
    let named = |o: &ObjectInfo| targets.iter().any(|&i| std::ptr::eq(&analysis.objects[i], o));
    let sittable = |o: &ObjectInfo, s: &SupportSurface| {
        is_seat(o, s) || (named(o) && matches!(s.kind, SurfaceKind::Seat | SurfaceKind::Lying))
    };
    analysis
        .objects
        .iter()
        .filter(|o| o.affordances.contains(&Affordance::Sit))
        .flat_map(|o| o.surfaces.iter().map(move |s| (o, s)))
        .filter(|(o, s)| sittable(o, s) && over(s, p) && s.height <= p.y + OVER_MARGIN)
        .max_by(|a, b| a.1.height.total_cmp(&b.1.height))
}

/// A bone passes through a face when both its ends are at least this far from the face's plane, one
/// each side: a limb resting on a cushion, or a knee grazing a side, is not through it.
const THROUGH_DEPTH: f32 = 0.05;

/// The furniture (any object but the floor) that the bone `a`-`b` passes through: its centre line
/// crosses the object's mesh with both ends [`THROUGH_DEPTH`] or more from the face it crosses, a
/// shin down through a mattress, a forearm through a table top. Hollow models (a mattress over an
/// empty bed frame) are no obstacle in the distance field, so the scoring let a body sit in the
/// middle of a bed with its shins down through it.
pub fn passes_through(analysis: &SceneAnalysis, a: Vec3, b: Vec3) -> Option<&ObjectInfo> {
    passes_through_by(analysis, a, b, THROUGH_DEPTH)
}

/// [`passes_through`] with both ends `depth` or more from the face.
fn passes_through_by(analysis: &SceneAnalysis, a: Vec3, b: Vec3, depth: f32) -> Option<&ObjectInfo> {
    let d = b - a;
    let len = d.length();
    let mut from = a;
    let mut left = len;
    while left > 1e-4 {
        let hit = analysis.bvh.ray_cast(from, d, left)?;
        let o = analysis.objects.get(hit.object)?;
        // The normal faces `a`: how far each end lies from the face's plane, on its own side.
        let (ahead, behind) = ((a - hit.point).dot(hit.normal), (hit.point - b).dot(hit.normal));
        if o.category != Category::Floor && ahead.min(behind) >= depth {
            return Some(o);
        }
        from = hit.point + d / len * 1e-3;
        left -= hit.t + 1e-3;
    }
    None
}

/// The name [`bone_through`] gives the head.
pub const HEAD: &str = "head";

/// The head's bone of `pose` in the world: from the neck to the top of the head (the Head joint's
/// end site; without one, as far again as from the upper neck).
pub fn head_bone(skel: &Skeleton, pose: &Pose) -> (Vec3, Vec3) {
    head_bone_in(skel, &skel.world_transforms(pose))
}

/// [`head_bone`] from the pose's joint transforms in the world.
fn head_bone_in(skel: &Skeleton, world: &[glam::Affine3A]) -> (Vec3, Vec3) {
    let at = |j: Joint| Vec3::from(world[j as usize].translation);
    let head = Joint::Head as usize;
    let top = match skel.end_sites.get(head).copied().flatten() {
        Some(end) => world[head].transform_point3(end),
        None => at(Joint::Head) * 2.0 - at(Joint::Neck1),
    };
    (at(Joint::Neck), top)
}

/// The first bone of `pose` that passes through furniture, a limb's ([`LIMB_BONES`]) or the head's
/// ([`HEAD`]: a body sat upright on a bunk's lower bed, its head in the top one), with the object.
pub fn bone_through<'a>(
    analysis: &'a SceneAnalysis,
    skel: &Skeleton,
    pose: &Pose,
) -> Option<(&'static str, &'a ObjectInfo)> {
    bone_through_by(analysis, skel, pose, THROUGH_DEPTH)
}

/// How far into furniture (m) a planner keeps a bone short of, under the judge's [`THROUGH_DEPTH`]:
/// an anchor whose shin was 4.5 cm into a shelf was clear, and the entry and refinement after it
/// moved it 1 cm further, through (the living room's `squat@shelf_1`).
pub const PLAN_DEPTH: f32 = 0.025;

/// [`bone_through`] with both ends of a bone `depth` or more from the face it crosses.
pub fn bone_through_by<'a>(
    analysis: &'a SceneAnalysis,
    skel: &Skeleton,
    pose: &Pose,
    depth: f32,
) -> Option<(&'static str, &'a ObjectInfo)> {
    // One pass of forward kinematics for the limbs and the head: this runs on every frame of a take.
    let world = skel.world_transforms(pose);
    let j: Vec<Vec3> = world.iter().map(|w| Vec3::from(w.translation)).collect();
    let limbs = LIMB_BONES.iter().map(|&(a, b, name)| (j[a as usize], j[b as usize], name));
    let (neck, top) = head_bone_in(skel, &world);
    limbs
        .chain([(neck, top, HEAD)])
        .find_map(|(a, b, name)| passes_through_by(analysis, a, b, depth).map(|o| (name, o)))
}

/// Horizontal distance from `p` to an object's box.
fn box_distance(o: &ObjectInfo, p: Vec3) -> f32 {
    let dx = (o.bounds.min.x - p.x).max(p.x - o.bounds.max.x).max(0.0);
    let dz = (o.bounds.min.z - p.z).max(p.z - o.bounds.max.z).max(0.0);
    (dx * dx + dz * dz).sqrt()
}

/// The object whose non-floor surface is under `p`, else the nearest non-floor object.
fn object_at(analysis: &SceneAnalysis, p: Vec3) -> Option<&ObjectInfo> {
    let furniture = || analysis.objects.iter().filter(|o| !o.affordances.contains(&Affordance::StandOn));
    furniture()
        .filter(|o| o.surfaces.iter().any(|s| s.kind != SurfaceKind::Floor && over(s, p) && s.height <= p.y))
        .max_by(|a, b| a.bounds.max.y.total_cmp(&b.bounds.max.y))
        .or_else(|| furniture().min_by(|a, b| box_distance(a, p).total_cmp(&box_distance(b, p))))
}

/// Tilt of the torso (hips to neck) from the horizontal plane, radians.
pub fn torso_tilt(skel: &Skeleton, pose: &Pose) -> f32 {
    let j = skel.joint_positions(pose);
    let d = j[Joint::Neck as usize] - j[Joint::Hips as usize];
    (d.y.abs() / d.length().max(1e-6)).asin()
}

/// Judges the pose of a step that asks for `expect`; `targets` are the objects the step named (the
/// reach target's box).
pub fn judge_step(
    model: &BodyModel,
    analysis: &SceneAnalysis,
    expect: Expect,
    targets: &[usize],
    pose: &Pose,
) -> StepJudgement {
    let floor = analysis.floor.height;
    let points = world_points(model, pose);
    let hips = model.skeleton.joint_positions(pose)[Joint::Hips as usize];
    let pelvis = buttocks(&points).unwrap_or(hips);
    let feet = [BodyPart::LeftFoot, BodyPart::RightFoot];
    let foot_gap = lowest(&points, &feet) - floor;
    let both_feet = lowest(&points, &feet[..1]).max(lowest(&points, &feet[1..])) - floor;
    let tilt = torso_tilt(&model.skeleton, pose);
    let mut why = Vec::new();
    let mut surface_gap = None;
    let mut turned = None;
    let mut used = object_at(analysis, pelvis);
    match expect {
        Expect::Sit => {
            match seat_under(analysis, targets, pelvis) {
                Some((o, s)) => {
                    used = Some(o);
                    let gap = lowest(&points, &[BodyPart::Pelvis]) - s.height;
                    surface_gap = Some(gap);
                    if gap > TOUCH {
                        why.push(format!("the buttocks hover {:.0} cm above the seat", gap * 100.0));
                    } else if gap < -SUNK {
                        why.push(format!("the buttocks sink {:.0} cm into the seat", -gap * 100.0));
                    }
                    if let Some(front) = s.front {
                        let t = turn_from(pose.facing(), front);
                        turned = Some(t.to_degrees());
                        if t > SIT_TURN {
                            why.push(format!("sits turned {:.0} degrees from the seat's front", t.to_degrees()));
                        }
                    }
                }
                None => why.push("the pelvis is over no seat".into()),
            }
            if foot_gap > FOOT_DOWN {
                why.push(format!("no foot on the floor (lowest {:.0} cm up)", foot_gap * 100.0));
            }
        }
        Expect::Lie => {
            if tilt > LIE_TILT {
                why.push(format!("the torso is {:.0} degrees from horizontal", tilt.to_degrees()));
            }
            let beds = analysis.objects.iter().filter(|o| o.affordances.contains(&Affordance::Lie));
            let share = |o: &ObjectInfo| {
                let on = |p: Vec3| o.surfaces.iter().any(|s| s.kind == SurfaceKind::Lying && over(s, p));
                points.iter().filter(|(p, _)| on(*p)).count() as f32 / points.len().max(1) as f32
            };
            match beds.map(|o| (o, share(o))).max_by(|a, b| a.1.total_cmp(&b.1)) {
                Some((o, f)) if f >= 0.5 => {
                    used = Some(o);
                    let top = o.surfaces.iter().filter(|s| s.kind == SurfaceKind::Lying).map(|s| s.height);
                    let top = top.fold(f32::NEG_INFINITY, f32::max);
                    let gap = lowest(&points, &[BodyPart::Back, BodyPart::Pelvis]) - top;
                    surface_gap = Some(gap);
                    if gap > TOUCH {
                        why.push(format!("the back hovers {:.0} cm above the bed", gap * 100.0));
                    }
                    let length = o
                        .surfaces
                        .iter()
                        .filter(|s| s.kind == SurfaceKind::Lying)
                        .max_by(|a, b| a.area.total_cmp(&b.area))
                        .map(|s| s.rect.axis);
                    if let Some(t) = length.and_then(|l| across(&model.skeleton, pose, l)) {
                        turned = Some(t.to_degrees());
                        if t > LIE_TURN {
                            why.push(format!("lies {:.0} degrees across the bed's length", t.to_degrees()));
                        }
                    }
                }
                Some((_, f)) => why.push(format!("only {:.0}% of the body is over a lying surface", f * 100.0)),
                None => why.push("nothing in the scene affords lying".into()),
            }
        }
        Expect::Stand | Expect::Walk | Expect::Squat | Expect::Reach => {
            if both_feet > FOOT_DOWN {
                why.push(format!("a foot is {:.0} cm off the floor", both_feet * 100.0));
            }
            let from_vertical = std::f32::consts::FRAC_PI_2 - tilt;
            if matches!(expect, Expect::Stand | Expect::Walk) && from_vertical > UPRIGHT_TILT {
                why.push(format!("the torso leans {:.0} degrees", from_vertical.to_degrees()));
            }
            if expect == Expect::Squat && hips.y - floor > SQUAT_PELVIS {
                why.push(format!("the pelvis is {:.2} m up: not a squat", hips.y - floor));
            }
            // Of the step's objects, the one the hands are nearest (a bare reach may touch any).
            let hand_to = |o: &ObjectInfo| {
                let hands = points.iter().filter(|(_, p)| matches!(p, BodyPart::LeftHand | BodyPart::RightHand));
                hands.map(|(p, _)| o.box_distance(*p)).fold(f32::INFINITY, f32::min)
            };
            let nearest = targets
                .iter()
                .filter_map(|&i| analysis.objects.get(i))
                .map(|o| (o, hand_to(o)))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((o, d)) = nearest {
                used = Some(o);
                if expect == Expect::Reach && d > REACH {
                    why.push(format!("no hand within {:.0} cm of {} ({:.0} cm)", REACH * 100.0, o.name, d * 100.0));
                }
                if let (Expect::Stand | Expect::Squat | Expect::Reach, Some(to)) = (expect, o.toward(hips)) {
                    let t = turn_from(pose.facing(), to);
                    turned = Some(t.to_degrees());
                    if t > STAND_TURN {
                        why.push(format!(
                            "stands with its back to {} ({:.0} degrees from facing it)",
                            o.name,
                            t.to_degrees()
                        ));
                    } else if t > facing_limit(o) {
                        why.push(format!("stands turned {:.0} degrees from {}", t.to_degrees(), o.name));
                    }
                }
            }
        }
    }
    if let Some((bone, o)) = bone_through(analysis, &model.skeleton, pose) {
        why.push(format!("the {bone} passes through {}", o.name));
    }
    StepJudgement {
        expect,
        right: why.is_empty(),
        object: used.map(|o| o.name.clone()),
        category: used.map(|o| format!("{:?}", o.category).to_lowercase()),
        why,
        torso_tilt_deg: tilt.to_degrees(),
        foot_gap,
        surface_gap,
        turned_deg: turned,
    }
}

/// The angle (radians, 0 to pi/2) between a body's length seen from above (the ankles' midpoint to
/// the head) and the direction `length` (x, z); `None` when the head is right above the feet.
fn across(skel: &Skeleton, pose: &Pose, length: Vec2) -> Option<f32> {
    let j = skel.joint_positions(pose);
    let feet = (j[Joint::LeftFoot as usize] + j[Joint::RightFoot as usize]) * 0.5;
    let body = j[Joint::Head as usize] - feet;
    let body = Vec2::new(body.x, body.z).try_normalize()?;
    Some(body.dot(length).abs().clamp(0.0, 1.0).acos())
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct MotionFigures {
    pub frames: usize,
    /// Seconds with the root faster than [`WALKING_SPEED`].
    pub walking_s: f32,
    /// Foot strikes per second while walking.
    pub cadence: f32,
    /// Share of consecutive strikes made by the other foot (1: left, right, left, ...).
    pub alternation: f32,
    /// Median horizontal travel of near-floor foot points, cm per 30 fps frame.
    pub median_slide_cm: f32,
    /// Largest per-frame move of a joint relative to the root, metres.
    pub max_joint_jump: f32,
    /// Largest change of horizontal root speed between frames, m/s.
    pub max_root_speed_jump: f32,
    /// Frames whose network joints are all at their bind rotations.
    pub bind_pose_frames: usize,
    /// Frames with a limb or the head through furniture ([`bone_through`]), the walk, the sit-down
    /// and the getting up as well as the steps' frames; `None` for motions without a scene (real clips).
    pub through_frames: Option<usize>,
}

/// The per-motion figures of `poses` (30 fps) in the scene as it stands at each frame (`scenes`):
/// [`motion_figures`] on its floor, and the frames with a bone through its furniture.
pub fn motion_figures_in(scenes: &Timeline<'_>, skel: &Skeleton, poses: &[Pose]) -> MotionFigures {
    let through = crate::par::map_range(poses.len(), |t| bone_through(scenes.at(t), skel, &poses[t]).is_some());
    MotionFigures {
        through_frames: Some(through.iter().filter(|&&t| t).count()),
        ..motion_figures(skel, poses, scenes.at(0).floor.height)
    }
}

/// Per frame after the first of `joints` (each frame's joint positions, the root first), the joint
/// that moved most relative to the root since the frame before, and how far (m).
pub fn joint_jumps(joints: &[Vec<Vec3>]) -> Vec<(usize, f32)> {
    joints
        .windows(2)
        .map(|w| {
            let (a, b) = (&w[0], &w[1]);
            (1..b.len())
                .map(|j| (j, ((b[j] - b[0]) - (a[j] - a[0])).length()))
                .fold((0, 0.0), |m, x| if x.1 > m.1 { x } else { m })
        })
        .collect()
}

/// The per-motion figures of `poses` (30 fps) on a floor at height `floor`, without a scene's
/// furniture ([`MotionFigures::through_frames`] `None`).
pub fn motion_figures(skel: &Skeleton, poses: &[Pose], floor: f32) -> MotionFigures {
    let fps = crate::motion::clip::FPS;
    let n = poses.len();
    if n < 2 {
        return MotionFigures { frames: n, ..Default::default() };
    }
    let joints: Vec<Vec<Vec3>> = poses.iter().map(|p| skel.joint_positions(p)).collect();
    let speed: Vec<f32> = (0..n)
        .map(|t| {
            let (a, b) = if t + 1 < n { (t, t + 1) } else { (t - 1, t) };
            let d = poses[b].root - poses[a].root;
            (d.x * d.x + d.z * d.z).sqrt() * fps
        })
        .collect();
    // A frame walks when the root speed, smoothed over a third of a second, is a walk's.
    let walking: Vec<bool> = (0..n)
        .map(|t| {
            let w = &speed[t.saturating_sub(5)..(t + 6).min(n)];
            w.iter().sum::<f32>() / w.len() as f32 > WALKING_SPEED
        })
        .collect();
    let tracks = feet::on_floor(skel, poses, floor);
    let contacts = tracks.contacts();
    // A strike is a foot landing after a swing of at least MIN_SWING frames (a flicker of the contact
    // test while the foot rolls is no step).
    let mut strikes: Vec<usize> = Vec::new();
    let mut airborne = [0usize; 2];
    for t in 1..n {
        for side in 0..2 {
            if contacts[t][side] {
                if walking[t] && !contacts[t - 1][side] && airborne[side] >= MIN_SWING {
                    strikes.push(side);
                }
                airborne[side] = 0;
            } else {
                airborne[side] += 1;
            }
        }
    }
    let walking_s = walking.iter().filter(|&&w| w).count() as f32 / fps;
    let alternation = if strikes.len() > 1 {
        strikes.windows(2).filter(|w| w[0] != w[1]).count() as f32 / (strikes.len() - 1) as f32
    } else {
        0.0
    };
    let mut slides: Vec<f32> = Vec::new();
    for t in 0..n - 1 {
        for k in 0..4 {
            let h = |t: usize| tracks.points[t][k].y - tracks.planted_height[k];
            if h(t) < NEAR_FLOOR && h(t + 1) < NEAR_FLOOR {
                let d = tracks.points[t + 1][k] - tracks.points[t][k];
                slides.push(100.0 * (d.x * d.x + d.z * d.z).sqrt());
            }
        }
    }
    let max_joint_jump = joint_jumps(&joints).iter().map(|&(_, d)| d).fold(0.0, f32::max);
    let max_root_speed_jump = speed.windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0, f32::max);
    let bind = |p: &Pose| NET_JOINTS.iter().skip(1).all(|&j| p.rotations[j].angle_between(Quat::IDENTITY) < 1e-3);
    MotionFigures {
        frames: n,
        walking_s,
        cadence: if walking_s > 0.0 { strikes.len() as f32 / walking_s } else { 0.0 },
        alternation,
        median_slide_cm: median(&mut slides),
        max_joint_jump,
        max_root_speed_jump,
        bind_pose_frames: poses.iter().filter(|p| bind(p)).count(),
        through_frames: None,
    }
}

fn median(v: &mut [f32]) -> f32 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f32::total_cmp);
    v[v.len() / 2]
}

/// Figures of several motions: cadence and alternation over the motions that walk, the slide's
/// median over the motions' medians, the largest jumps of any, bind frames summed.
pub fn pooled(figures: &[MotionFigures]) -> MotionFigures {
    let walkers: Vec<&MotionFigures> = figures.iter().filter(|f| f.walking_s > 1.0).collect();
    let mean = |f: &dyn Fn(&MotionFigures) -> f32| {
        if walkers.is_empty() { 0.0 } else { walkers.iter().map(|m| f(m)).sum::<f32>() / walkers.len() as f32 }
    };
    // Motions that never moved (a take whose program could not run) have no slide to speak of.
    let mut slides: Vec<f32> = figures.iter().filter(|f| f.frames > 1).map(|f| f.median_slide_cm).collect();
    MotionFigures {
        frames: figures.iter().map(|f| f.frames).sum(),
        walking_s: figures.iter().map(|f| f.walking_s).sum(),
        cadence: mean(&|f| f.cadence),
        alternation: mean(&|f| f.alternation),
        median_slide_cm: median(&mut slides),
        max_joint_jump: figures.iter().map(|f| f.max_joint_jump).fold(0.0, f32::max),
        max_root_speed_jump: figures.iter().map(|f| f.max_root_speed_jump).fold(0.0, f32::max),
        bind_pose_frames: figures.iter().map(|f| f.bind_pose_frames).sum(),
        through_frames: figures.iter().map(|f| f.through_frames).sum(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gliding_rest_pose_has_no_steps_and_every_frame_in_bind_pose() {
        let skel = Skeleton::canonical();
        let glide: Vec<Pose> = (0..90)
            .map(|t| {
                let mut p = Pose::rest(skel);
                p.root.z += 1.2 * t as f32 / 30.0;
                p
            })
            .collect();
        let f = motion_figures(skel, &glide, 0.0);
        assert_eq!(f.bind_pose_frames, 90);
        assert!(f.walking_s > 2.0, "{f:?}");
        assert_eq!(f.cadence, 0.0, "{f:?}");
        assert!((f.median_slide_cm - 4.0).abs() < 0.1, "a 1.2 m/s glide slides 4 cm a frame: {f:?}");
    }

    #[test]
    fn a_pop_is_a_joint_jump() {
        let skel = Skeleton::canonical();
        let mut poses = vec![Pose::rest(skel); 30];
        poses[15].rotations[Joint::LeftArm as usize] = Quat::from_rotation_z(2.5);
        assert!(motion_figures(skel, &poses, 0.0).max_joint_jump > 0.4);
    }
}

#[cfg(test)]
mod step_tests {
    use std::sync::{Arc, OnceLock};

    use super::*;
    use crate::scene::{AnalysisOptions, procedural};

    fn scene() -> &'static SceneAnalysis {
        static A: OnceLock<SceneAnalysis> = OnceLock::new();
        A.get_or_init(|| {
            crate::scene::analyse(Arc::new(procedural::default_scene()), AnalysisOptions::default(), |_| {}, || false)
                .unwrap()
        })
    }

    fn object<'a>(a: &'a SceneAnalysis, name: &str) -> (usize, &'a ObjectInfo) {
        a.objects.iter().enumerate().find(|(_, o)| o.name == name).unwrap()
    }

    /// `pose` moved so its lowest point of `parts` is at height `y` over (x, z).
    fn resting(model: &BodyModel, mut pose: Pose, x: f32, z: f32, parts: &[BodyPart], y: f32) -> Pose {
        pose.root.x = x;
        pose.root.z = z;
        let low = lowest(&world_points(model, &pose), parts);
        pose.root.y += y - low;
        pose
    }

    #[test]
    fn standing_on_the_floor_is_right_and_floating_is_not() {
        let (model, a) = (BodyModel::canonical(), scene());
        let feet = [BodyPart::LeftFoot, BodyPart::RightFoot];
        let c = a.walkable.cell_center(a.walkable.width / 2, a.walkable.depth / 2);
        let stand = resting(model, Pose::rest(&model.skeleton), c.x, c.z, &feet, a.floor.height);
        assert!(judge_step(model, a, Expect::Stand, &[], &stand).right);
        let mut up = stand.clone();
        up.root.y += 0.3;
        let j = judge_step(model, a, Expect::Stand, &[], &up);
        assert!(!j.right && j.why[0].contains("off the floor"), "{j:?}");
    }

    #[test]
    fn a_stand_at_an_object_faces_it() {
        let (model, a) = (BodyModel::canonical(), scene());
        let (i, table) = object(a, "table_1");
        let feet = [BodyPart::LeftFoot, BodyPart::RightFoot];
        // 40 cm beyond the table's +x side, facing -x (towards it), then turned round.
        let (x, z) = (table.bounds.max.x + 0.4, table.bounds.center().z);
        let standing = |heading: f32| {
            let p = Pose::rest(&model.skeleton).with_heading(heading);
            resting(model, p, x, z, &feet, a.floor.height)
        };
        let j = judge_step(model, a, Expect::Stand, &[i], &standing(-std::f32::consts::FRAC_PI_2));
        assert!(j.right && j.turned_deg.is_some_and(|t| t < 1.0), "{j:?}");
        let j = judge_step(model, a, Expect::Stand, &[i], &standing(std::f32::consts::FRAC_PI_2));
        assert!(!j.right && j.why.iter().any(|w| w.contains("back to table_1")), "{j:?}");
        let j = judge_step(model, a, Expect::Squat, &[i], &standing(std::f32::consts::FRAC_PI_2));
        assert!(j.why.iter().any(|w| w.contains("back to table_1")), "a squat too: {j:?}");
        // Beside it (nearly a quarter turn away) is still standing at it.
        assert!(judge_step(model, a, Expect::Stand, &[i], &standing(-0.2)).right);
    }

    #[test]
    fn a_stand_at_a_window_looks_out_of_it() {
        let (model, a) = (BodyModel::canonical(), scene());
        let (i, window) = object(a, "window_1");
        let feet = [BodyPart::LeftFoot, BodyPart::RightFoot];
        // Before the window on its wall (the window is thin across it): facing it, then 60 degrees off.
        let b = window.bounds;
        let along_x = b.size().x > b.size().z;
        let c = b.center();
        let into_room = if along_x { Vec2::new(0.0, 1.0) } else { Vec2::new(1.0, 0.0) };
        let into_room = if a.walkable.is_walkable(c + Vec3::new(into_room.x, 0.0, into_room.y) * 0.6) {
            into_room
        } else {
            -into_room
        };
        let at = Vec2::new(c.x, c.z) + into_room * 0.45;
        let facing = (-into_room.x).atan2(-into_room.y);
        let standing = |heading: f32| {
            let p = Pose::rest(&model.skeleton).with_heading(heading);
            resting(model, p, at.x, at.y, &feet, a.floor.height)
        };
        let j = judge_step(model, a, Expect::Stand, &[i], &standing(facing));
        assert!(j.right && j.turned_deg.is_some_and(|t| t < 1.0), "{j:?}");
        let j = judge_step(model, a, Expect::Stand, &[i], &standing(facing + 60f32.to_radians()));
        assert!(!j.right && j.why.iter().any(|w| w.contains("turned 60 degrees from window_1")), "{j:?}");
    }

    #[test]
    fn a_sit_needs_the_seat_under_the_buttocks_and_a_foot_down() {
        let (model, a) = (BodyModel::canonical(), scene());
        let (_, chair) = object(a, "chair_2");
        let seat = chair.surfaces.iter().find(|s| s.kind == SurfaceKind::Seat).unwrap();
        // Standing upright over the chair: buttocks far above the seat, feet on it, not the floor.
        let stand = resting(
            model,
            Pose::rest(&model.skeleton),
            seat.center.x,
            seat.center.z,
            &[BodyPart::Pelvis],
            seat.height + 0.4,
        );
        let j = judge_step(model, a, Expect::Sit, &[], &stand);
        assert!(!j.right && j.object.as_deref() == Some("chair_2"), "{j:?}");
        assert!(j.why.iter().any(|w| w.contains("hover")) && j.why.iter().any(|w| w.contains("no foot")), "{j:?}");
        // Facing the chair's front, then its backrest.
        let front = seat.front.expect("a chair has a backrest");
        let facing = |turn: f32| {
            let p = Pose::rest(&model.skeleton).with_heading(front.x.atan2(front.y) + turn);
            resting(model, p, seat.center.x, seat.center.z, &[BodyPart::Pelvis], seat.height)
        };
        let j = judge_step(model, a, Expect::Sit, &[], &facing(0.0));
        assert!(j.turned_deg.is_some_and(|t| t < 1.0) && !j.why.iter().any(|w| w.contains("turned")), "{j:?}");
        let j = judge_step(model, a, Expect::Sit, &[], &facing(std::f32::consts::PI));
        assert!(j.why.iter().any(|w| w.contains("sits turned 180 degrees")), "{j:?}");
        // In mid-air beside the table: over no seat at all.
        let (_, table) = object(a, "table_1");
        let c = table.bounds.center();
        let air = resting(model, Pose::rest(&model.skeleton), c.x, c.z, &[BodyPart::Pelvis], 0.45);
        let j = judge_step(model, a, Expect::Sit, &[], &air);
        assert!(!j.right && j.why.iter().any(|w| w.contains("no seat")), "{j:?}");
    }

    #[test]
    fn a_bone_down_through_a_bed_passes_through_it_and_one_beside_it_does_not() {
        let a = scene();
        let (_, bed) = object(a, "bed_1");
        let top = bed.surfaces.iter().find(|s| s.kind == SurfaceKind::Lying).unwrap();
        let floor = a.floor.height;
        // A shin from a knee over the mattress's middle down to an ankle on the floor.
        let knee = top.center + Vec3::Y * 0.1;
        let ankle = Vec3::new(knee.x, floor + 0.08, knee.z);
        assert_eq!(passes_through(a, knee, ankle).map(|o| o.name.as_str()), Some("bed_1"));
        assert!(passes_through(a, ankle, knee).is_some(), "either way up");
        // The same shin down past the mattress's edge, and a thigh lying along its top.
        let out = top.rect.point(0.0, 0.5) + top.rect.across() * 0.15;
        let (knee_out, ankle_out) = (Vec3::new(out.x, knee.y, out.y), Vec3::new(out.x, ankle.y, out.y));
        assert!(passes_through(a, knee_out, ankle_out).is_none());
        let resting = top.center + Vec3::Y * 0.06;
        assert!(passes_through(a, resting, resting + Vec3::new(0.4, 0.0, 0.0)).is_none(), "on it is not through it");
    }

    /// The rest pose, upright, with its neck at `neck`.
    fn neck_at(skel: &Skeleton, neck: Vec3) -> Pose {
        let mut p = Pose::rest(skel);
        p.root += neck - head_bone(skel, &p).0;
        p
    }

    #[test]
    fn a_head_up_through_a_table_top_is_named_and_one_under_it_is_not() {
        let (model, a) = (BodyModel::canonical(), scene());
        let skel = &model.skeleton;
        let (i, table) = object(a, "table_1");
        let c = table.bounds.center();
        let (neck, top) = head_bone(skel, &Pose::rest(skel));
        assert!(top.y - neck.y > 0.15, "the head's bone reaches the top of the head: {neck} -> {top}");
        // Upright at the table's middle, the neck 10 cm under its top: the head in the table.
        let at = |neck_y: f32| neck_at(skel, Vec3::new(c.x, neck_y, c.z));
        let j = judge_step(model, a, Expect::Stand, &[i], &at(table.bounds.max.y - 0.1));
        assert!(j.why.iter().any(|w| w == "the head passes through table_1"), "{j:?}");
        let under = at(table.bounds.max.y - 0.5);
        assert_eq!(bone_through(a, skel, &under).map(|(bone, _)| bone), None, "a crouch under the table is clear");
        // Per motion, every frame counts: one of three frames up through the table.
        let frames = [under.clone(), at(table.bounds.max.y - 0.1), under];
        assert_eq!(motion_figures_in(&Timeline::still(a), skel, &frames).through_frames, Some(1));
        assert_eq!(motion_figures(skel, &frames, a.floor.height).through_frames, None, "no scene, not measured");
    }

    #[test]
    fn a_planner_keeps_short_of_what_the_judge_calls_through() {
        let (model, a) = (BodyModel::canonical(), scene());
        let skel = &model.skeleton;
        let (_, table) = object(a, "table_1");
        let c = table.bounds.center();
        // Off the table's middle (clear of a pedestal), the underside of its top.
        let x = c.x + 0.6 * (table.bounds.max.x - c.x);
        let up = a.bvh.ray_cast(Vec3::new(x, table.bounds.max.y - 0.3, c.z), Vec3::Y, 1.0).expect("the top");
        assert!(table.bounds.max.y - up.point.y > 0.035, "the top is thicker than the test's 3.5 cm");
        let (neck, top) = head_bone(skel, &Pose::rest(skel));
        // Upright under the top, the head's top 3.5 cm up into it.
        let p = neck_at(skel, Vec3::new(x, up.point.y + 0.035 - (top.y - neck.y), c.z));
        assert_eq!(bone_through(a, skel, &p).map(|(bone, _)| bone), None, "within the judge's depth");
        let planned = bone_through_by(a, skel, &p, PLAN_DEPTH).map(|(bone, _)| bone);
        assert_eq!(planned, Some(HEAD), "past the planner's");
    }

    #[test]
    fn a_lie_is_flat_on_the_bed_and_touching_it() {
        let (model, a) = (BodyModel::canonical(), scene());
        let (_, bed) = object(a, "bed_1");
        let top = bed.surfaces.iter().find(|s| s.kind == SurfaceKind::Lying).unwrap();
        // On the back, then turned about the vertical so that the head points along the bed's length.
        let mut flat = Pose::rest(&model.skeleton);
        flat.rotations[0] =
            Quat::from_rotation_z(std::f32::consts::FRAC_PI_2) * Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2);
        let j = model.skeleton.joint_positions(&flat);
        let body = j[Joint::Head as usize] - j[Joint::Hips as usize];
        let flat = flat.rotate_about_y(top.rect.axis.x.atan2(top.rect.axis.y) - body.x.atan2(body.z));
        let back = [BodyPart::Back, BodyPart::Pelvis];
        let mut on = resting(model, flat, top.center.x, top.center.z, &back, top.height);
        // Centre the body over the surface.
        let pts = world_points(model, &on);
        let mid = pts.iter().map(|(p, _)| *p).sum::<Vec3>() / pts.len() as f32;
        on.root += Vec3::new(top.center.x - mid.x, 0.0, top.center.z - mid.z);
        let j = judge_step(model, a, Expect::Lie, &[], &on);
        assert!(j.right && j.object.as_deref() == Some("bed_1"), "{j:?}");
        assert!(j.turned_deg.is_some_and(|t| t < 10.0), "{j:?}");
        // The same body turned a quarter about the vertical: across the bed.
        let mut across = on.rotate_about_y(std::f32::consts::FRAC_PI_2);
        across.root = on.root;
        let j = judge_step(model, a, Expect::Lie, &[], &across);
        assert!(j.why.iter().any(|w| w.contains("across the bed")), "{j:?}");
        let mut hovering = on.clone();
        hovering.root.y += 0.15;
        assert!(!judge_step(model, a, Expect::Lie, &[], &hovering).right);
        let upright = resting(model, Pose::rest(&model.skeleton), top.center.x, top.center.z, &back, top.height);
        let j = judge_step(model, a, Expect::Lie, &[], &upright);
        assert!(!j.right && j.why[0].contains("from horizontal"), "{j:?}");
    }
}
