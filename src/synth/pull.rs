//! Pulling a chair out from the table it is pushed in at, before sitting on it. A chair pushed in
//! leaves no room in front of its seat: every placement of a sit's entry stood under the table's edge
//! or in the chair (the default scene's `chair_1`, 9 cm from its table: 133 of the 196 frames through
//! furniture of its 20 programs, seed 0). A person stands beside the chair, takes its backrest in the
//! near hand, pulls it back and steps in front of it. From the pull on, the take plays in the scene
//! with the chair where it was pulled to ([`SceneAnalysis::with_object_moved`]).

use std::ops::Range;
use std::sync::Arc;

use glam::{Vec2, Vec3};

use super::anchor::Anchor;
use crate::body::{Joint, Pose, Skeleton};
use crate::motion::{ik, smoothstep};
use crate::scene::moved::Timeline;
use crate::scene::{Scene, SceneAnalysis, WalkableGrid};

/// How far a chair is pulled back (m), the least that frees its entry first.
const PULLS: [f32; 4] = [0.2, 0.3, 0.4, 0.5];
/// Widest and highest a chair one hand pulls out is (m): not a sofa, an armchair or a bench.
const MOST_ACROSS: f32 = 0.8;
const MOST_HIGH: f32 = 1.3;
/// Lowest a backrest's top is over the floor for a standing hand to hold it (m).
const LEAST_BACK: f32 = 0.65;
/// Closest any point of the pulled chair, off the floor, comes to other furniture (m).
const CHAIR_CLEARANCE: f32 = 0.01;
/// Where the body stands beside the backrest's near top corner: this far out to the side (m).
const BESIDE: [f32; 2] = [0.3, 0.4];
/// The hand's reach for the backrest, the pull and letting go (frames at 30 fps).
const REACH_FRAMES: usize = 12;
const PULL_FRAMES: usize = 30;
const LET_GO_FRAMES: usize = 12;
/// The wrist's height over the backrest's top (m): the palm on it.
const WRIST_OVER: f32 = 0.035;

/// A chair pulled out during a character's program.
#[derive(Clone)]
pub struct Pull {
    /// Index into the scene's objects.
    pub object: usize,
    /// Where it moves (m, along the floor).
    pub offset: Vec3,
    /// Frames of the motion over which it moves, eased ([`Pull::share`]).
    pub frames: Range<usize>,
    /// The floor point the body pulls it from (walkable after the pull).
    pub stood: Vec3,
    /// The scene and its analysis from the middle of the pull on.
    pub scene: Arc<Scene>,
    pub analysis: Arc<SceneAnalysis>,
}

impl Pull {
    /// How much of its offset the chair has at `frame`.
    pub fn share(&self, frame: usize) -> f32 {
        let n = self.frames.len().max(1) as f32;
        smoothstep((frame.saturating_sub(self.frames.start) as f32 / n).clamp(0.0, 1.0))
    }

    /// The frame from which the scene counts as pulled ([`Timeline`]).
    pub fn from_frame(&self) -> usize {
        self.frames.start + self.frames.len() / 2
    }

    /// Moved later by `frames` (a character waiting at its start).
    pub fn delayed(mut self, frames: usize) -> Pull {
        self.frames = self.frames.start + frames..self.frames.end + frames;
        self
    }
}

/// Per object that `pulls` move, its offset at `frame` (what the renderer draws).
pub fn offsets_at<'a>(pulls: impl IntoIterator<Item = &'a Pull>, frame: usize) -> Vec<(usize, Vec3)> {
    let mut out: Vec<(usize, Vec3)> = Vec::new();
    for p in pulls.into_iter().filter(|p| frame >= p.frames.start) {
        let by = p.offset * p.share(frame);
        match out.iter_mut().find(|(o, _)| *o == p.object) {
            Some((_, v)) => *v += by,
            None => out.push((p.object, by)),
        }
    }
    out
}

/// The scenes a motion with `pulls` plays in, frame by frame.
pub fn timeline<'a>(first: &'a SceneAnalysis, pulls: &'a [Pull]) -> Timeline<'a> {
    Timeline::new(first, changes(pulls))
}

/// Per pull, the frame from which the scene is the one it left, and that scene.
pub fn changes(pulls: &[Pull]) -> Vec<(usize, &SceneAnalysis)> {
    pulls.iter().map(|p| (p.from_frame(), &*p.analysis)).collect()
}

/// `pose` moved by `offset`.
pub fn moved(pose: &Pose, offset: Vec3) -> Pose {
    let mut p = pose.clone();
    p.root += offset;
    p
}

/// `anchor` moved with the chair under it where `pulls` moved that chair (placed in the scene as it
/// was analysed, `first`). A chair already pulled out is not pulled again for it.
pub fn moved_with(anchor: &Anchor, pulls: &[Pull], first: &SceneAnalysis, skel: &Skeleton) -> Anchor {
    let Some((object, _)) = chair_under(first, skel, &anchor.pose, &[]) else { return anchor.clone() };
    let moves: Vec<Vec3> = pulls.iter().filter(|p| p.object == object).map(|p| p.offset).collect();
    if moves.is_empty() {
        return anchor.clone();
    }
    Anchor { pose: moved(&anchor.pose, moves.iter().sum()), pull_first: None, ..anchor.clone() }
}

/// A sit placed on its chair pulled back ([`pressed`]): which chair, how far back, and the anchor placed
/// with the chair where it stands, sat where the pull cannot be made.
#[derive(Clone, Debug)]
pub struct PullFirst {
    pub object: usize,
    pub offset: Vec3,
    pub unpulled: Box<Anchor>,
}

/// Most a sit turns from its chair's front (radians) before the chair counts as pushed in too far
/// to sit at: the heldout dining room's chairs, 3-10 cm from a 0.56 m table too low for the thighs
/// to go under, sat turned 20-50 degrees (5 of 48 judged wrong) and their shins in the table.
const FRONT_TURN: f32 = 0.35;

/// Whether the sit `pose` on a chair facing `front` is pressed by what stands before the seat: turned
/// more than [`FRONT_TURN`] from the front, or a limb through furniture.
pub fn pressed(analysis: &SceneAnalysis, skel: &Skeleton, pose: &Pose, front: Vec2) -> bool {
    crate::body::turn_from(pose.facing(), front).abs() > FRONT_TURN
        || crate::eval::judge::bone_through_by(analysis, skel, pose, crate::eval::judge::PLAN_DEPTH).is_some()
}

/// The chair `object` (sat on facing `front`) pulled back along the floor by each of [`PULLS`], at
/// least `least` (m), whose path keeps clear of other furniture, least first: the offset, the moved
/// scene and its analysis.
pub fn pulled_back<'a>(
    scene: &'a Scene,
    analysis: &'a SceneAnalysis,
    (object, front): (usize, Vec2),
    least: f32,
) -> impl Iterator<Item = (Vec3, Scene, SceneAnalysis)> + 'a {
    let back = -Vec3::new(front.x, 0.0, front.y).normalize_or_zero();
    let points: Vec<Vec3> = scene.objects[object].meshes.iter().flat_map(|m| m.positions.iter().copied()).collect();
    let pulls = PULLS.into_iter().filter(move |&d| d >= least - 1e-3).map(move |d| back * d);
    pulls.filter(move |&o| path_clear(analysis, object, &points, o)).map(move |offset| {
        let moved = scene.with_object_moved(object, offset);
        let after = analysis.with_object_moved(&moved, object, offset);
        (offset, moved, after)
    })
}

/// The chair the seated `pose` sits on when one hand can pull it: a seat with a backrest (its front
/// known) of an object at most [`MOST_ACROSS`] wide and [`MOST_HIGH`] high; its index and the way its
/// sitter faces.
pub fn chair_under(analysis: &SceneAnalysis, skel: &Skeleton, pose: &Pose, targets: &[usize]) -> Option<(usize, Vec2)> {
    let pelvis = skel.joint_positions(pose)[Joint::Hips as usize];
    let (info, seat) = crate::eval::judge::seat_under(analysis, targets, pelvis)?;
    let front = seat.front?;
    let size = info.bounds.size();
    let pullable = size.x.max(size.z) <= MOST_ACROSS
        && size.y <= MOST_HIGH
        && info.bounds.max.y - analysis.floor.height >= LEAST_BACK;
    let object = analysis.objects.iter().position(|o| std::ptr::eq(o, info))?;
    pullable.then_some((object, front))
}

/// Where the pull goes: the chair moved back and the scene with it, where the body stands beside it
/// and faces, and the point of the backrest its hand holds.
pub struct Plan {
    pub offset: Vec3,
    pub scene: Scene,
    pub analysis: SceneAnalysis,
    /// Floor point and yaw of the standing body.
    pub spot: Vec3,
    pub yaw: f32,
    /// The backrest's near top corner before the pull (the wrist goes just over it).
    pub hold: Vec3,
    /// 0: the left arm holds it, 1: the right.
    pub arm: usize,
}

/// The least pull of the chair `object` (sat on facing `front`, as [`chair_under`] gives them) back
/// along the floor whose path keeps clear of other furniture and after which `entry_clear` gives, in
/// the moved scene (the chair's offset given), a clear entry's standing start; with a standing spot
/// beside the chair walkable before and after (`grid`: the floor the character walks before the
/// pull) from which the way to that start is clear (`way_clear`, in the moved scene); the side nearer
/// `from`; at least `least` back (m: the pull a [`PullFirst`] anchor was placed for). `None` when no
/// pull does.
#[allow(clippy::too_many_arguments)]
pub fn plan(
    scene: &Scene,
    analysis: &SceneAnalysis,
    grid: &WalkableGrid,
    (object, front): (usize, Vec2),
    from: Vec3,
    least: f32,
    entry_clear: impl Fn(&SceneAnalysis, Vec3) -> Option<Vec3>,
    way_clear: impl Fn(&SceneAnalysis, Vec3, Vec3) -> bool,
) -> Option<Plan> {
    let front3 = Vec3::new(front.x, 0.0, front.y).normalize_or_zero();
    let points: Vec<Vec3> = scene.objects[object].meshes.iter().flat_map(|m| m.positions.iter().copied()).collect();
    let top = points.iter().map(|p| p.y).fold(f32::MIN, f32::max);
    for (offset, moved, after) in pulled_back(scene, analysis, (object, front), least) {
        let d = offset.length();
        let Some(start) = entry_clear(&after, offset) else { continue };
        let beside = stand_beside(&points, (top, analysis.floor.height), front3, d, from, |p| {
            grid.is_walkable(p) && after.walkable.is_walkable(p) && way_clear(&after, p, start)
        });
        if let Some((spot, hold, arm)) = beside {
            let yaw = front3.x.atan2(front3.z);
            return Some(Plan { offset, scene: moved, analysis: after, spot, yaw, hold, arm });
        }
    }
    None
}

/// Heights over the floor the legs are checked at as they step (m: above the clearance, which the
/// solid floor would take), how close to furniture there (m), and the spacing of the checks along
/// the way (m).
const SHINS: [f32; 2] = [0.25, 0.4];
const STEP_CLEARANCE: f32 = 0.18;
const STEP_EVERY: f32 = 0.05;

/// Whether the legs walk along `route` (floor points) without meeting furniture: its line at shin
/// heights keeps [`STEP_CLEARANCE`] from it (a leg swings that far from the body's line). Stepping
/// round the pulled chair's front corner 0.16 m from its side put a shin through it for 40 frames.
pub fn steps_clear(analysis: &SceneAnalysis, route: &[Vec3]) -> bool {
    let floor = analysis.floor.height;
    route.windows(2).all(|w| {
        let way = Vec3::new(w[1].x - w[0].x, 0.0, w[1].z - w[0].z);
        let n = (way.length() / STEP_EVERY).ceil() as usize;
        (0..=n).all(|k| {
            let p = w[0] + way * (k as f32 / n.max(1) as f32);
            SHINS.iter().all(|&h| analysis.sdf.sample(Vec3::new(p.x, floor + h, p.z)) >= STEP_CLEARANCE)
        })
    })
}

/// Whether the chair's points (`points`, off the floor) keep [`CHAIR_CLEARANCE`] from every other
/// object along the way to `offset` (checked at each tenth of it).
fn path_clear(analysis: &SceneAnalysis, object: usize, points: &[Vec3], offset: Vec3) -> bool {
    let floor = analysis.floor.height;
    let others = |p: Vec3| {
        analysis.bvh.closest(p, CHAIR_CLEARANCE).is_some_and(|c| c.object != object)
            || (analysis.sdf.sample(p) < 0.0 && !analysis.objects[object].bounds.contains(p))
    };
    let step = points.len().div_ceil(400).max(1);
    (1..=10).all(|k| {
        let by = offset * (k as f32 / 10.0);
        points.iter().step_by(step).filter(|p| p.y > floor + 0.05).all(|&p| !others(p + by))
    })
}

/// Of the chair's two top back corners (`top`: its highest point), the one a body beside it, on
/// walkable floor, holds: the floor point [`BESIDE`] out from it and half the pull ahead of it (the
/// hand goes from ahead of the shoulder to behind it), the corner, and the arm (0 left, 1 right).
/// The side nearer `from` first.
fn stand_beside(
    points: &[Vec3],
    (top, floor): (f32, f32),
    front: Vec3,
    pull: f32,
    from: Vec3,
    walkable: impl Fn(Vec3) -> bool,
) -> Option<(Vec3, Vec3, usize)> {
    // The body faces `front`; its right is `front` turned a quarter clockwise seen from above.
    let right = Vec3::new(-front.z, 0.0, front.x);
    let high: Vec<Vec3> = points.iter().copied().filter(|p| p.y >= top - 0.03).collect();
    let corner =
        |side: f32| high.iter().copied().max_by(|a, b| (a.dot(right) * side).total_cmp(&(b.dot(right) * side)));
    let mut sides = [1.0f32, -1.0];
    sides.sort_by(|a, b| {
        let d = |s: f32| corner(s).map_or(f32::MAX, |c| (c + right * s * BESIDE[0] - from).length());
        d(*a).total_cmp(&d(*b))
    });
    for out in BESIDE {
        for side in sides {
            let Some(c) = corner(side) else { continue };
            let spot = c + right * side * out - front * (0.5 * pull);
            let spot = Vec3::new(spot.x, floor, spot.z);
            if walkable(spot) {
                // The chair on the body's right (side -1: the spot is to its left) is held by the right hand.
                let arm = if side < 0.0 { 1 } else { 0 };
                return Some((spot, c, arm));
            }
        }
    }
    None
}

/// The frames of the pull from `arrived` (the body on its spot as its walk left it) into `standing`
/// (a standing pose there, settled as the hand reaches: a walk can end mid-stride): the hand reaches
/// for the backrest at `hold`, holds it while the chair moves by `offset` (frames [`REACH_FRAMES`] on,
/// [`PULL_FRAMES`] long), and lets go; the range of the chair's move within them.
pub fn frames(
    skel: &Skeleton,
    arrived: &Pose,
    standing: &Pose,
    hold: Vec3,
    offset: Vec3,
    arm: usize,
) -> (Vec<Pose>, Range<usize>) {
    let chain = match arm {
        0 => [Joint::LeftArm, Joint::LeftForeArm, Joint::LeftHand],
        _ => [Joint::RightArm, Joint::RightForeArm, Joint::RightHand],
    };
    let grip = hold + Vec3::Y * WRIST_OVER;
    let total = REACH_FRAMES + PULL_FRAMES + LET_GO_FRAMES;
    let moving = REACH_FRAMES..REACH_FRAMES + PULL_FRAMES;
    let poses = (0..total)
        .map(|t| {
            let held = if t < REACH_FRAMES {
                smoothstep(t as f32 / REACH_FRAMES as f32)
            } else if t < moving.end {
                1.0
            } else {
                1.0 - smoothstep((t - moving.end) as f32 / LET_GO_FRAMES as f32)
            };
            let moved = smoothstep(((t as f32 - moving.start as f32) / PULL_FRAMES as f32).clamp(0.0, 1.0));
            let settle = smoothstep((t as f32 / REACH_FRAMES as f32).min(1.0));
            let mut p = arrived.blend(standing, settle);
            // From where the settling body has its hand: from the standing pose's, the first frame's
            // wrist jumped 0.44 m (the desk chair's pull, the default scene).
            let own = skel.joint_positions(&p)[chain[2] as usize];
            let target = own.lerp(grip + offset * moved, held);
            lean_towards(skel, &mut p, chain, target);
            ik::reach_towards(skel, &mut p, chain, target, None);
            p
        })
        .collect();
    (poses, moving)
}

/// The joint the back leans at towards a hold beyond the arm's reach, the most it leans (rad, 20
/// degrees) and the search's step.
const LEAN_AT: Joint = Joint::LowerBack;
const MOST_LEAN: f32 = 0.35;
const LEAN_STEP: f32 = 0.035;
/// Share of the arm's length (shoulder to elbow to wrist) a reach takes without leaning.
const EASY_ARM: f32 = 0.97;

/// `pose` leant at [`LEAN_AT`] towards `target` (the way to it seen from above) as little as brings
/// the shoulder of `chain` within [`EASY_ARM`] of the arm's length of it, at most [`MOST_LEAN`]: with
/// the chair pulled 0.4 m past a body standing 0.4 m beside it, the straight arm's wrist stayed 11 cm
/// short of the backrest.
fn lean_towards(skel: &Skeleton, pose: &mut Pose, chain: [Joint; 3], target: Vec3) {
    let j = skel.joint_positions(pose);
    let [shoulder, elbow, wrist] = chain.map(|k| j[k as usize]);
    let reach = EASY_ARM * (shoulder.distance(elbow) + elbow.distance(wrist));
    let pivot = j[LEAN_AT as usize];
    let way = Vec3::new(target.x - pivot.x, 0.0, target.z - pivot.z);
    let Some(axis) = Vec3::Y.cross(way).try_normalize() else { return };
    let steps = (MOST_LEAN / LEAN_STEP).round() as usize;
    let lean = (0..=steps)
        .map(|k| k as f32 * LEAN_STEP)
        .find(|&a| (pivot + glam::Quat::from_axis_angle(axis, a) * (shoulder - pivot)).distance(target) <= reach)
        .unwrap_or(MOST_LEAN);
    if lean > 0.0 {
        let world = skel.world_transforms(pose);
        let rot = |k: usize| glam::Quat::from_mat3a(&world[k].matrix3);
        let k = LEAN_AT as usize;
        let parent = skel.parents[k].map(rot).unwrap_or(glam::Quat::IDENTITY);
        pose.rotations[k] = (parent.inverse() * glam::Quat::from_axis_angle(axis, lean) * rot(k)).normalize();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::BodyModel;

    /// The default scene's `chair_1`, pushed in at its table: a seated pose over its seat finds the
    /// chair, a pull back clears its path, and the hand holds the backrest while it moves.
    #[test]
    fn a_chair_pushed_in_at_its_table_is_pulled_back_by_a_hand_on_its_backrest() {
        let scene = crate::scene::procedural::default_scene();
        let analysis = crate::synth::limbs::tests::default_analysis();
        let skel = &BodyModel::canonical().skeleton;
        let chair = scene.objects.iter().position(|o| o.name == "chair_1").unwrap();
        let info = &analysis.objects[chair];
        let seat = info.surfaces.iter().find(|s| s.front.is_some()).expect("a seat with a backrest");
        let front = seat.front.unwrap();
        let mut sitting = crate::synth::limbs::tests::seated(skel, seat.height + 0.12);
        sitting = sitting.with_heading(front.x.atan2(front.y));
        (sitting.root.x, sitting.root.z) = (seat.center.x, seat.center.z);
        assert_eq!(chair_under(&analysis, skel, &sitting, &[]).map(|c| c.0), Some(chair));
        // Clear once pulled at least 0.3 m.
        let start = seat.center + Vec3::new(front.x, 0.0, front.y) * 0.3;
        let cleared = |_: &SceneAnalysis, off: Vec3| (off.length() > 0.25).then_some(start + off);
        let plan =
            plan(&scene, &analysis, &analysis.walkable, (chair, front), Vec3::ZERO, 0.0, cleared, |_, _, _| true)
                .expect("a pull");
        assert!((plan.offset.length() - 0.3).abs() < 1e-4, "the least pull that frees the entry");
        let back = -Vec3::new(front.x, 0.0, front.y);
        assert!(plan.offset.normalize().dot(back) > 0.99, "pulled back, away from the table");
        assert!(analysis.walkable.is_walkable(plan.spot) && plan.analysis.walkable.is_walkable(plan.spot));
        let moved_seat = plan.analysis.objects[chair].surfaces.iter().find(|s| s.front.is_some()).unwrap();
        assert!((moved_seat.center - seat.center - plan.offset).length() < 1e-4);
        let mut standing = Pose::rest(skel).with_heading(plan.yaw);
        standing.root = Vec3::new(plan.spot.x, standing.root.y, plan.spot.z);
        let (poses, moving) = frames(skel, &standing, &standing, plan.hold, plan.offset, plan.arm);
        let wrist = if plan.arm == 0 { Joint::LeftHand } else { Joint::RightHand };
        for t in [moving.start, moving.start + moving.len() / 2, moving.end - 1] {
            let share = smoothstep((t - moving.start) as f32 / moving.len() as f32);
            let at = skel.joint_positions(&poses[t])[wrist as usize];
            let want = plan.hold + Vec3::Y * WRIST_OVER + plan.offset * share;
            assert!(at.distance(want) < 0.03, "frame {t}: the wrist is {:.3} m from the backrest", at.distance(want));
        }
        assert!(poses.iter().all(|p| p.root.distance(standing.root) < 1e-5), "the feet stay where they stand");
        // From a body that arrived with its arms elsewhere (the walk's swing), the hand sets off from
        // where that body has it and moves as a hand does.
        let mut arrived = standing.clone();
        let (shoulder, elbow) =
            if plan.arm == 0 { (Joint::LeftArm, Joint::LeftForeArm) } else { (Joint::RightArm, Joint::RightForeArm) };
        arrived.rotations[shoulder as usize] = glam::Quat::from_rotation_x(0.6);
        arrived.rotations[elbow as usize] = glam::Quat::from_rotation_x(-0.8);
        let (poses, _) = frames(skel, &arrived, &standing, plan.hold, plan.offset, plan.arm);
        let wrists: Vec<Vec3> =
            std::iter::once(&arrived).chain(&poses).map(|p| skel.joint_positions(p)[wrist as usize]).collect();
        let fastest = wrists.windows(2).map(|w| w[0].distance(w[1])).fold(0.0, f32::max);
        assert!(fastest < 0.06, "the wrist moved {fastest:.3} m in a frame");
    }
}
