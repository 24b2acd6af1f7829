//! Human-centric anchor placing (main paper 3.2, supplement 1.3): a pose is sampled first, then the
//! scene is searched for where that pose fits. A lie also places one lying pose of the matching
//! database's lie-downs beside the sample ([`lie_down`]).
//!
//! 1. Candidates: positions near the step's target (cells of the target's support surfaces for sit
//!    and lie, walkable floor beside it for stand / squat / reach, around a floor point, or anywhere
//!    walkable) x 8 headings (two of them along a lying surface, for a lie), all scored in ONE
//!    `pose_scoring` batch: penetration of the body points and, per part, the distance of the
//!    action's contact parts to the nearest surface.
//! 2. Sampling strategy S: each candidate is weighted by how well the pose's contact geometry matches
//!    the scene there, `exp(-contact / 3 cm) * exp(-penetration / 1 cm)` (zero when deeper than 10 cm
//!    or no contact part within 15 cm), by the share of a lying body over its bed, and for a
//!    lie-down's pose by whether the spot its lie-down stood on is walkable; one is drawn by weight
//!    among those weighing at least half the best: plausible and diverse.
//! 3. The Place Refiner's offsets (delta translation, delta heading), when a refiner is given.
//! 4. Optimisation of supplement 1.3 over (x, y, z, heading): contact of the action's parts (for a sit
//!    also the feet's floor contact) + SDF
//!    penetration + staying near the initial placement; L-BFGS, 10 iterations, learning rate 1e-3.
//! 5. The limbs fitted by IK ([`super::limbs`]): a sit's feet on the floor, a stand's, squat's or
//!    reach's feet both down (on the sample, before it is placed), a reaching hand on its object.

use std::collections::HashMap;

use glam::{Quat, Vec2, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::context::Context;
use super::limbs::{
    EASY_REACH, MAX_BEND, MAX_CROUCH, Posture, Reacher, forward, ground_feet, plant_feet, reach_object,
};
use super::networks::{self, PlaceQuery};
use super::steps::{Step, StepAction};
use super::{duck, lbfgs, matching};
use crate::body::pose_scoring::{self, BodyPointSets, Candidate, PoseScore};
use crate::body::{BodyModel, BodyPart, Joint, Pose, Skeleton, turn_from};
use crate::eval::judge;
use crate::motion::matching::MatchingDb;
use crate::scene::affordance::{ObjectInfo, SupportSurface, SurfaceKind, is_seat};
use crate::scene::{Aabb, SceneAnalysis, WalkableGrid};

pub use crate::contract::HEADINGS;
/// Cap on candidate positions (x 8 headings) so one dispatch stays small.
const MAX_POSITIONS: usize = 400;

#[derive(Clone, Debug, Serialize)]
pub struct Scored {
    pub translation: [f32; 3],
    pub heading: f32,
    pub penetration_count: u32,
    pub penetration_depth: f32,
    pub contact: f32,
    pub weight: f32,
}

#[derive(Clone, Debug)]
pub struct Anchor {
    /// The placed pose (world).
    pub pose: Pose,
    pub candidates: Vec<Scored>,
    pub chosen: usize,
    /// Refiner offset applied (dx, dz, dheading).
    pub refined: [f32; 3],
    /// Objective before and after each L-BFGS iteration.
    pub optimisation: Vec<f32>,
    /// A sit placed on its chair pulled back first ([`super::pull::PullFirst`]); `pose` is then where
    /// it sits on the chair as it stands before the pull, and the pull moves it with the chair.
    pub pull_first: Option<super::pull::PullFirst>,
    /// How many chairs the character had pulled out when it was placed (in the scene they left): it
    /// moves with a chair only by the pulls after those ([`super::pull::moved_with`]).
    pub after_pulls: usize,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnchorError {
    #[error("no free floor near the target that the character can walk to")]
    NoCandidates,
    #[error("the pose fits nowhere near the target: every candidate collides or misses contact (best: {best})")]
    NothingFits { best: String },
    #[error("{last} ({tries} sampled poses tried)")]
    NoPoseFits { last: Box<AnchorError>, tries: usize },
    #[error("the pose network failed: {0}")]
    Network(String),
}

/// Whether a sampled pose is one of its action at all (the pose CVAE's samples are often half of
/// it): a lying torso within 30 degrees of horizontal, a squatting pelvis low enough. Other actions
/// take any sample.
pub fn suits(skel: &Skeleton, action: StepAction, pose: &Pose) -> bool {
    use crate::eval::judge::{LIE_TILT, SQUAT_PELVIS, torso_tilt};
    match action {
        StepAction::Lie => torso_tilt(skel, pose) <= LIE_TILT,
        // Sampled poses stand on y = 0 with the root at the pelvis.
        StepAction::Squat => pose.root.y <= SQUAT_PELVIS,
        _ => true,
    }
}

/// Which of the paper's anchor-placing parts run (Table 2's rows): the sampling strategy S (drawn by
/// the pose-relationship weight; without it, the candidate of best contact and collision, as a
/// scene-centric placer picks) and the Place Refiner R.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct AnchorMethod {
    pub sampling: bool,
    pub refiner: bool,
}

impl Default for AnchorMethod {
    fn default() -> Self {
        AnchorMethod { sampling: true, refiner: true }
    }
}

/// Poses tried per step: when a sampled pose fits nowhere near the target, another is sampled.
pub const POSE_TRIES: usize = 8;

/// Stage: the anchor of `step`, for a pose sampled from the pose CVAE (another pose when one fits
/// nowhere, up to [`POSE_TRIES`]): candidates scored in one batch, strategy S, the Place Refiner's
/// offset, L-BFGS. Every random choice comes from `seed`.
pub async fn place(ctx: &Context<'_>, step: &Step, seed: u64) -> Result<Anchor, AnchorError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let floor = ctx.analysis.floor.height;
    let mut last = AnchorError::NoCandidates;
    for attempt in 0..POSE_TRIES {
        let z = networks::latent(&mut rng);
        let mut pose = ctx
            .networks
            .sample_poses(step.spec.action.pose_action(), &[z])
            .map_err(|e| AnchorError::Network(e.to_string()))?
            .remove(0);
        if matches!(step.spec.action, StepAction::Stand | StepAction::Squat | StepAction::Reach) {
            ground_feet(ctx.model, &mut pose);
        }
        // An unsuitable sample is drawn again; the last try takes what it gets rather than fail.
        if attempt + 1 < POSE_TRIES && !suits(&ctx.model.skeleton, step.spec.action, &pose) {
            continue;
        }
        let fits = if step.spec.action == StepAction::Sit {
            seat_fits(ctx.model, ctx.analysis, step, &pose)
        } else {
            Vec::new()
        };
        let placing = if !fits.is_empty() {
            let (poses, seats) = fits.into_iter().unzip();
            Placing::on_seats(ctx.model, poses, seats)
        } else {
            let mut poses = vec![pose];
            let mut stood = vec![None];
            for l in lie_downs(ctx.model, &ctx.networks.matching_for(&ctx.model.skeleton), step, &mut rng) {
                poses.push(l.pose);
                stood.push(Some(l.stood));
            }
            Placing::new(ctx.model, poses, stood)
        };
        let (sets, candidates) = candidates(ctx.analysis, ctx.reach(), step, &placing, &mut rng);
        let scores = ctx.compute.pose_scores(&ctx.sdf, &sets, &candidates).await;
        let refine_z = networks::latent(&mut rng);
        let context_seed = rng.random::<u64>();
        let refine = |c: &Candidate| {
            let at = Vec3::from(c.translation);
            // The refiner's frame turns with the way the candidate faces ([`PlaceQuery`]).
            let facing = c.heading + placing.facings[c.set as usize];
            let mut points_rng = ChaCha8Rng::seed_from_u64(context_seed);
            let points = crate::scene::points::context(&ctx.cloud, at, floor, facing, &mut points_rng);
            let pose = &placing.poses[c.set as usize];
            match ctx.networks.place_offsets(&[PlaceQuery { pose, points: &points }], &[refine_z]) {
                // Candidate-frame offsets to world: rotate (dx, dz) by the candidate facing.
                Ok(o) => {
                    let (s, co) = facing.sin_cos();
                    let (dx, dz) = (o[0][0], o[0][1]);
                    [dx * co + dz * s, -dx * s + dz * co, o[0][2]]
                }
                Err(e) => {
                    log::warn!("place refiner: {e}");
                    [0.0; 3]
                }
            }
        };
        let refine = ctx.anchors.refiner.then_some(&refine as &Refiner<'_>);
        let sampling = ctx.anchors.sampling;
        let placed = choose(
            ctx.model,
            ctx.analysis,
            ctx.reach(),
            step,
            &placing,
            &candidates,
            &scores,
            refine,
            sampling,
            &mut rng,
        );
        match placed {
            Ok(a) => return Ok(a),
            Err(e) => last = e,
        }
    }
    Err(AnchorError::NoPoseFits { last: Box::new(last), tries: POSE_TRIES })
}

/// A lying pose of the matching database and where, in its [`BodyModel::point_set`] frame, its
/// lie-down stood (x, z).
struct LieDown {
    pose: Pose,
    stood: Vec2,
}

/// For a lie, lie-downs of the matching database ([`matching::lie_downs`]) whose lying poses are
/// placed beside the pose CVAE's sample: one drawn by `rng`, and one drawn among those that stood on
/// the other side of the lying body (a bed against a wall has room on one side only). Every lie the
/// pose CVAE samples hangs its feet 0.2-0.55 m below its back (60 samples): it fits a bed only across
/// its edge, legs in the air, and along a chaise it put its heels into the cushion, so the anchors lay
/// across chaises, the lie-down's standing start inside them. The database's lies (real lie-downs
/// lifted onto a surface) rest flat, heels within 6 cm of the back.
fn lie_downs(model: &BodyModel, db: &MatchingDb, step: &Step, rng: &mut impl Rng) -> Vec<LieDown> {
    if step.spec.action != StepAction::Lie {
        return Vec::new();
    }
    let skel = &model.skeleton;
    let all: Vec<(LieDown, f32)> = matching::lie_downs(db, skel)
        .into_iter()
        .map(|(end, start)| {
            let pose = db.pose(end);
            let unturn = Quat::from_rotation_y(-pose.heading());
            let stood = unturn * (db.root[start] - db.root[end]);
            let j = skel.joint_positions(&pose);
            let head = unturn * (j[Joint::Head as usize] - j[Joint::Hips as usize]);
            // Which side of the body, seen from above, it stood on: the sign of head x stood.
            let side = head.x * stood.z - head.z * stood.x;
            (LieDown { pose, stood: Vec2::new(stood.x, stood.z) }, side)
        })
        .collect();
    if all.is_empty() {
        return Vec::new();
    }
    let first = rng.random_range(0..all.len());
    let other: Vec<usize> = (0..all.len()).filter(|&k| all[k].1 * all[first].1 < 0.0).collect();
    let second = (!other.is_empty()).then(|| other[rng.random_range(0..other.len())]);
    let mut picked: Vec<LieDown> = Vec::new();
    for (k, (l, _)) in all.into_iter().enumerate() {
        if k == first {
            picked.insert(0, l);
        } else if Some(k) == second {
            picked.push(l);
        }
    }
    picked
}

/// Strategy S for a lie-down's lying pose: 1 when the spot it stood on, placed with the candidate and
/// backed off up to [`matching::MAX_EDGE`] (as its entry is), is walkable floor, else 0. A lie along a
/// bed whose lie-down starts on the wall's side, or inside a chaise's armrest, has no way in.
fn standing_room(reach: &WalkableGrid, c: &Candidate, stood: Vec2) -> f32 {
    let at = c.world_point(Vec3::new(stood.x, 0.0, stood.y));
    let centre = Vec3::from(c.translation);
    let away = Vec3::new(at.x - centre.x, 0.0, at.z - centre.z).normalize_or_zero();
    let steps = (matching::MAX_EDGE / matching::BACK_STEP).round() as usize;
    let reachable = (0..=steps).any(|k| reach.is_walkable(at + away * (k as f32 * matching::BACK_STEP)));
    f32::from(u8::from(reachable))
}

/// Whether the route to a seat's candidate can end where [`path::route`] ends it: the floor point
/// nearest its root must be floor the start can walk to (a seat across a closed wall is no seat).
fn approachable(analysis: &SceneAnalysis, reach: &WalkableGrid, c: &Candidate) -> bool {
    super::path::floor_point(analysis, Vec3::from(c.translation)).is_some_and(|p| reach.is_walkable(p))
}

/// The parts that must touch for an action, as it is scored and optimised. A reach stands on its
/// feet: its hand is put on the object afterwards ([`reach_object`]). Scored by the sample's own
/// hand, a candidate needed that hand within 15 cm of some surface, and the reach clips hold it
/// overhead: the bedroom's reaches at a chest and a nightstand found no candidate at all.
pub fn contact_parts(action: StepAction) -> &'static [BodyPart] {
    match action {
        StepAction::Sit => &[BodyPart::Pelvis],
        StepAction::Lie => &[BodyPart::Back],
        StepAction::Stand | StepAction::Squat | StepAction::Reach | StepAction::WalkTo => {
            &[BodyPart::LeftFoot, BodyPart::RightFoot]
        }
    }
}

/// Contact distance of a score for an action: its worst part (a standing body's two feet must both
/// touch).
fn contact_of(action: StepAction, score: &PoseScore) -> f32 {
    contact_parts(action).iter().map(|p| score.contact[*p as usize]).fold(0.0, f32::max)
}

/// Where the contact parts' lowest points are in the pose's own frame (its support height).
fn support_height(action: StepAction, local: &[(Vec3, u32)]) -> f32 {
    let parts: Vec<u32> = match action {
        // A lying body rests on its back and buttocks (a lower head or thigh then presses into the
        // mattress, which the scoring weighs; resting on those would leave the back in the air).
        StepAction::Lie => [BodyPart::Back, BodyPart::Pelvis].iter().map(|p| *p as u32).collect(),
        a => contact_parts(a).iter().map(|p| *p as u32).collect(),
    };
    local.iter().filter(|(_, l)| parts.contains(l)).map(|(p, _)| p.y).fold(f32::INFINITY, f32::min)
}

/// The surfaces of `o` a sit or a lie is placed on: its cushions where it has some (not again the
/// sofa's run over them), else its seats, else a bed's edge (its lying surface).
fn surfaces_for(o: &ObjectInfo, action: StepAction) -> impl Iterator<Item = &SupportSurface> {
    let cushions = o.surfaces.iter().any(|s| s.kind == SurfaceKind::Seat);
    let has_seat = o.surfaces.iter().any(|s| is_seat(o, s));
    o.surfaces.iter().filter(move |s| match action {
        StepAction::Sit if cushions => s.kind == SurfaceKind::Seat,
        StepAction::Sit if has_seat => is_seat(o, s),
        _ => s.kind == SurfaceKind::Lying,
    })
}

/// For a sit, `pose` with its legs refitted to each height of the seats `step` can use (two-bone IK,
/// [`plant_feet`], with the buttocks on the seat), and that height. A sample's own legs fit one seat
/// height: on a lower seat its feet went through the floor and every candidate collided, on a higher
/// one they hung in the air.
fn seat_fits(model: &BodyModel, analysis: &SceneAnalysis, step: &Step, pose: &Pose) -> Vec<(Pose, f32)> {
    let support = support_height(StepAction::Sit, &model.point_set(pose));
    seat_heights(analysis, step)
        .into_iter()
        .map(|(h, room)| {
            // Lifted so the buttocks rest at `h` (the pose's floor is at 0, the scene's at its height).
            let lift = Vec3::Y * (h - support);
            let mut fitted = pose.clone();
            fitted.root += lift;
            plant_feet(&model.skeleton, analysis, &mut fitted);
            // Ducked under what is low over the seat (a bunk's top bed), or every candidate's head is in it.
            if let Some(top) = duck::ceiling(h, room) {
                duck::duck_under(&model.skeleton, &mut fitted, top);
            }
            fitted.root -= lift;
            (fitted, h)
        })
        .collect()
}

/// The distinct heights of the seats a sit `step` can use, lowest first, each with the least free
/// room over a seat of that height ([`SupportSurface::free_above`]).
fn seat_heights(analysis: &SceneAnalysis, step: &Step) -> Vec<(f32, f32)> {
    let mut heights: Vec<(f32, f32)> = step
        .objects
        .iter()
        .flat_map(|&i| surfaces_for(&analysis.objects[i], StepAction::Sit).map(|s| (s.height, s.free_above)))
        .collect();
    heights.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    heights.dedup_by(|later, kept| later.0 == kept.0);
    heights
}

/// Candidate floor points (x, floor, z) on `grid` (the floor the character can reach) and support
/// heights for a step, each with the long axis (x, z) of the lying surface it is on, for a lie.
fn positions(
    analysis: &SceneAnalysis,
    grid: &WalkableGrid,
    step: &Step,
    rng: &mut impl Rng,
) -> Vec<(Vec3, Option<Vec2>)> {
    let floor = analysis.floor.height;
    let mut out = Vec::new();
    let on_surfaces = matches!(step.spec.action, StepAction::Sit | StepAction::Lie);
    for &i in &step.objects {
        let o = &analysis.objects[i];
        if on_surfaces {
            for s in surfaces_for(o, step.spec.action) {
                let (nu, nv) = ((s.rect.size.x / 0.1).ceil() as usize, (s.rect.size.y / 0.1).ceil() as usize);
                let along =
                    (s.kind == SurfaceKind::Lying && step.spec.action == StepAction::Lie).then_some(s.rect.axis);
                for a in 0..=nu {
                    for b in 0..=nv {
                        let p = s.rect.point(a as f32 / nu.max(1) as f32 - 0.5, b as f32 / nv.max(1) as f32 - 0.5);
                        out.push((Vec3::new(p.x, s.height, p.y), along));
                    }
                }
            }
        } else {
            // Floor beside the object, within arm's reach of its bounds.
            let (min, max) = (o.bounds.min, o.bounds.max);
            for j in 0..grid.depth {
                for k in 0..grid.width {
                    let c = grid.cell_center(k, j);
                    let dx = (min.x - c.x).max(c.x - max.x).max(0.0);
                    let dz = (min.z - c.z).max(c.z - max.z).max(0.0);
                    let d = (dx * dx + dz * dz).sqrt();
                    if grid.walkable[grid.index(k, j)] && (0.15..0.7).contains(&d) {
                        out.push((Vec3::new(c.x, floor, c.z), None));
                    }
                }
            }
        }
    }
    if let Some(p) = step.point {
        for j in 0..grid.depth {
            for k in 0..grid.width {
                let c = grid.cell_center(k, j);
                if grid.walkable[grid.index(k, j)] && Vec3::new(c.x - p.x, 0.0, c.z - p.z).length() < 0.35 {
                    out.push((Vec3::new(c.x, floor, c.z), None));
                }
            }
        }
    }
    if step.objects.is_empty() && step.point.is_none() {
        let cells: Vec<usize> = (0..grid.walkable.len()).filter(|&k| grid.walkable[k]).collect();
        for _ in 0..MAX_POSITIONS.min(cells.len()) {
            let k = cells[rng.random_range(0..cells.len())];
            let c = grid.cell_center(k % grid.width, k / grid.width);
            out.push((Vec3::new(c.x, floor, c.z), None));
        }
    }
    // Keep a random subset when there are too many (large beds, big rooms).
    while out.len() > MAX_POSITIONS {
        let k = rng.random_range(0..out.len());
        out.swap_remove(k);
    }
    out
}

/// The candidates of `placing`'s poses for `step` (one point set each, in order): positions x 8
/// headings (a lie-down's lying pose on a lying surface: the 2 along it), the translation's y set so
/// the pose's support height rests on the position's height.
pub fn candidates(
    analysis: &SceneAnalysis,
    reach: &WalkableGrid,
    step: &Step,
    placing: &Placing,
    rng: &mut impl Rng,
) -> (BodyPointSets, Vec<Candidate>) {
    let mut sets = BodyPointSets::default();
    let mut shapes = Vec::new();
    for (k, local) in placing.locals.iter().enumerate() {
        let support = support_height(step.spec.action, local);
        let set = sets.push_set(local.iter().copied());
        shapes.push((set, support, placing.axes[k], placing.stood[k].is_some(), placing.seats[k]));
    }
    let mut out = Vec::new();
    for (p, along) in positions(analysis, reach, step, rng) {
        for &(set, support, lengthwise, lie_down, seat) in &shapes {
            // A pose whose legs are fitted to one seat height sits on seats of that height only.
            if seat.is_some_and(|h| h != p.y) {
                continue;
            }
            let base = rng.random_range(0.0..std::f32::consts::TAU / HEADINGS as f32);
            // On a lying surface the headings include the two that lay the body along it: the derived
            // lie-downs sit on an edge and lie along it, and a body drawn at 20-40 degrees to a chaise
            // lay across its corner.
            let base = match (along, lengthwise) {
                (Some(axis), Some(body)) => axis.x.atan2(axis.y) - body,
                _ => base,
            };
            // Off the two along it, a lie-down's pose weighs a quarter or less ([`lying_along`]):
            // scoring them was half the anchors' time of a program with a lie.
            let headings: Vec<usize> =
                if lie_down && along.is_some() { vec![0, HEADINGS / 2] } else { (0..HEADINGS).collect() };
            for h in headings {
                let heading = base + h as f32 * std::f32::consts::TAU / HEADINGS as f32;
                out.push(Candidate { set, heading, translation: [p.x, p.y - support, p.z] });
            }
        }
    }
    (sets, out)
}

/// Angle (`atan2(x, z)`, like [`Pose::heading`], modulo pi) of a lying body's long axis in its
/// [`BodyModel::point_set`] frame: the main axis of its points seen from above (a lie-down's legs need
/// not be in line with its torso); `None` for a body whose points spread no further one way than the
/// other (standing, curled up).
fn body_axis(local: &[(Vec3, u32)]) -> Option<f32> {
    let n = local.len().max(1) as f32;
    let mean = local.iter().map(|(p, _)| Vec2::new(p.x, p.z)).sum::<Vec2>() / n;
    let (mut xx, mut zz, mut xz) = (0.0, 0.0, 0.0);
    for (p, _) in local {
        let d = Vec2::new(p.x, p.z) - mean;
        (xx, zz, xz) = (xx + d.x * d.x, zz + d.y * d.y, xz + d.x * d.y);
    }
    // The main axis of [[xx, xz], [xz, zz]] is at 0.5 * atan2(2 xz, xx - zz) from +x; its spread
    // over the other axis's says how elongated the body is.
    let (half_diff, root) = ((xx - zz) / 2.0, (((xx - zz) / 2.0).powi(2) + xz * xz).sqrt());
    let (major, minor) = ((xx + zz) / 2.0 + root, (xx + zz) / 2.0 - root);
    let from_x = 0.5 * (2.0 * xz).atan2(2.0 * half_diff);
    // atan2(x, z) of the direction (cos, sin) at `from_x` from +x.
    (major > ELONGATED * minor.max(1e-9)).then(|| from_x.cos().atan2(from_x.sin()))
}

/// How many times a body's spread along its main axis must exceed its spread across it to count as
/// lying out long (a standing body's points spread about as much either way seen from above).
const ELONGATED: f32 = 4.0;

/// Strategy S for lying, beyond contact: the share of the body over the step's lying surfaces (a
/// person lies on the bed, not across its edge with the legs in the air), as a weight that is 0 under
/// half and 1 when all of the body is over it, cubed: at 80 % over (the shins over the foot end) it
/// weighs a fifth of a body wholly on the bed, which the draw then rarely passes over.
fn lying_cover(analysis: &SceneAnalysis, beds: &[usize], local: &[(Vec3, u32)], c: &Candidate) -> f32 {
    let surfaces: Vec<&SupportSurface> = beds
        .iter()
        .flat_map(|&i| analysis.objects[i].surfaces.iter())
        .filter(|s| s.kind == SurfaceKind::Lying)
        .collect();
    // Every 8th point is plenty for a share.
    let sample: Vec<Vec3> = local.iter().step_by(8).map(|(p, _)| c.world_point(*p)).collect();
    let over = |p: &Vec3| surfaces.iter().any(|s| s.covers(*p, 0.0));
    let share = sample.iter().filter(|p| over(p)).count() as f32 / sample.len().max(1) as f32;
    ((share - 0.5) * 2.0).clamp(0.0, 1.0).powi(3)
}

/// Strategy S for sitting, beyond contact: the share of the buttocks (the pelvis points) over a seat
/// of the step's objects, cubed like [`lying_cover`]. Contact alone let a body sit on a chair's side
/// rail, half its buttocks beside the seat (2 of 21 rigged characters on the default scene).
fn seat_cover(analysis: &SceneAnalysis, seats: &[usize], local: &[(Vec3, u32)], c: &Candidate) -> f32 {
    let surfaces: Vec<&SupportSurface> = seats
        .iter()
        .map(|&i| &analysis.objects[i])
        .flat_map(|o| o.surfaces.iter().filter(move |s| is_seat(o, s) || s.kind == SurfaceKind::Lying))
        .collect();
    let buttocks: Vec<Vec3> =
        local.iter().filter(|(_, l)| *l == BodyPart::Pelvis as u32).map(|(p, _)| c.world_point(*p)).collect();
    if buttocks.is_empty() || surfaces.is_empty() {
        return 1.0;
    }
    let over = buttocks.iter().filter(|p| surfaces.iter().any(|s| s.covers(**p, 0.0))).count();
    (over as f32 / buttocks.len() as f32).powi(3)
}

/// Strategy S for lying, beyond cover: how nearly the body lies along the lying surface under it,
/// `cos^4` of the angle between their long axes (1 along, 1/4 at 45 degrees, 0 across). Across a
/// 1.47 m double bed 84 % of a body was over it, as much as along it, and a third of the lies went
/// across it, head and feet over the edges.
fn lying_along(analysis: &SceneAnalysis, beds: &[usize], body: Option<f32>, c: &Candidate) -> f32 {
    let Some(body) = body else { return 1.0 };
    let at = Vec3::from(c.translation);
    let under = beds
        .iter()
        .flat_map(|&i| analysis.objects[i].surfaces.iter())
        .find(|s| s.kind == SurfaceKind::Lying && s.covers(at, 0.0));
    under.map_or(1.0, |s| (body + c.heading - s.rect.axis.x.atan2(s.rect.axis.y)).cos().powi(4))
}

/// Strategy S for sitting, beyond cover: how nearly the body faces the front of the backed seat
/// under its buttocks ([`SupportSurface::front`]), `((1 + cos)/2)^6` of the angle between them (1
/// facing it, 0.39 at 45 degrees, 1/64 sideways, 0 facing the backrest); 1 on a seat without a front
/// (a stool, a bed's edge). Contact and collision alone sat a third of the bodies on dining chairs
/// sideways or facing the backrest (the studio's, 1 seed). The 8 headings of a place leave one
/// within 22.5 degrees of the front (0.79 or more), so one turned past the judge's 45 degrees (0.37)
/// weighs under [`DRAW_FLOOR`] of it, all else equal; at the power 4 (0.53 at 45 degrees) 2 of 426
/// sits were drawn 46 degrees turned. The sideways weight is not 0: where the front is blocked (a
/// chair pushed in under a low table) a body still sits, the judge says how.
fn seat_facing(analysis: &SceneAnalysis, seats: &[usize], facing: f32, local: &[(Vec3, u32)], c: &Candidate) -> f32 {
    let buttocks: Vec<Vec3> =
        local.iter().filter(|(_, l)| *l == BodyPart::Pelvis as u32).map(|(p, _)| c.world_point(*p)).collect();
    if buttocks.is_empty() {
        return 1.0;
    }
    let at = buttocks.iter().sum::<Vec3>() / buttocks.len() as f32;
    let front = seats
        .iter()
        .map(|&i| &analysis.objects[i])
        .flat_map(|o| o.surfaces.iter().filter(move |s| is_seat(o, s) || s.kind == SurfaceKind::Lying))
        .filter(|s| s.covers(at, 0.0))
        .find_map(|s| s.front);
    let Some(front) = front else { return 1.0 };
    facing_weight(c.heading + facing, front, facing_power(judge::SIT_TURN))
}

/// Strategy S for standing, squatting or reaching at an object, beyond contact: how nearly the body faces the way to the
/// nearest of the step's objects ([`ObjectInfo::toward`]), `((1 + cos)/2)^2` of the angle (1 facing it,
/// 1/4 beside it, 0 with the back to it); 1 over an object (a carpet). Contact and collision alone
/// stood 31 of 106 bodies at a table, a bed or a sofa with their backs to it, and squatted 8 of 18
/// with their backs to a fridge, a shelf or a table; a reach bends forward to reach low. The power
/// follows what the judge allows there ([`judge::facing_limit`]): a window, faced within 45 degrees,
/// gets a seat's 6, so beside it weighs 1/64.
fn stand_facing(analysis: &SceneAnalysis, objects: &[usize], facing: f32, c: &Candidate) -> f32 {
    let at = Vec3::from(c.translation);
    let nearest =
        objects.iter().map(|&i| &analysis.objects[i]).min_by(|a, b| a.box_distance(at).total_cmp(&b.box_distance(at)));
    let Some((o, to)) = nearest.and_then(|o| Some((o, o.toward(at)?))) else { return 1.0 };
    facing_weight(c.heading + facing, to, facing_power(judge::facing_limit(o)))
}

/// The power of [`facing_weight`] for a use the judge allows up to `limit` (radians) off: 6 where it
/// is 45 degrees (a seat's front, a window: past it the weight is under [`DRAW_FLOOR`] of the best
/// heading's), 2 where it is 90 (at a table: beside it is still at it).
fn facing_power(limit: f32) -> i32 {
    if limit <= judge::SIT_TURN { 6 } else { 2 }
}

/// `((1 + cos)/2)^k` of the angle between the way a body at `yaw` faces and `dir`: 1 facing it, 0
/// facing away.
fn facing_weight(yaw: f32, dir: Vec2, k: i32) -> f32 {
    ((1.0 + turn_from(yaw, dir).cos()) / 2.0).powi(k)
}

/// How much nearer the scene is over one end of a bed than over the other (m) before that end counts
/// as the head end: a headboard, pillows or a wall there.
const HEAD_END_MARGIN: f32 = 0.04;
/// Strategy S of a lie with the head at the foot end of a bed.
const FEET_TO_PILLOWS: f32 = 0.2;

/// Strategy S for lying, beyond alignment: the head at the bed's head end, the end where something
/// rises over the mattress (the scene 25 cm above it, 20 cm in from each end, is nearer there by
/// [`HEAD_END_MARGIN`]). 1 without such an end (a chaise, a bare mattress), [`FEET_TO_PILLOWS`]
/// with the head at the other end: along the bed, half the lies had their head at its foot.
fn head_end(analysis: &SceneAnalysis, beds: &[usize], local: &[(Vec3, u32)], c: &Candidate) -> f32 {
    let at = Vec3::from(c.translation);
    let Some(s) = beds
        .iter()
        .flat_map(|&i| analysis.objects[i].surfaces.iter())
        .find(|s| s.kind == SurfaceKind::Lying && s.covers(at, 0.0))
    else {
        return 1.0;
    };
    let centroid = |part: BodyPart| {
        let ps: Vec<Vec3> = local.iter().filter(|(_, l)| *l == part as u32).map(|(p, _)| c.world_point(*p)).collect();
        (!ps.is_empty()).then(|| ps.iter().copied().sum::<Vec3>() / ps.len() as f32)
    };
    let (Some(head), Some(pelvis)) = (centroid(BodyPart::Head), centroid(BodyPart::Pelvis)) else { return 1.0 };
    let axis = s.rect.axis;
    let reach = (s.rect.size.x * 0.5 - 0.2).max(0.0);
    let over_end = |sign: f32| {
        let p = s.rect.center + axis * (sign * reach);
        analysis.sdf.sample(Vec3::new(p.x, s.height + 0.25, p.y))
    };
    let (plus, minus) = (over_end(1.0), over_end(-1.0));
    if (plus - minus).abs() < HEAD_END_MARGIN {
        return 1.0;
    }
    let head_way = if plus < minus { 1.0 } else { -1.0 };
    let toward = (head - pelvis).x * axis.x + (head - pelvis).z * axis.y;
    if toward * head_way > 0.0 { 1.0 } else { FEET_TO_PILLOWS }
}

/// Strategy S for reaching: the hand should get to the step's object ([`reach_object`] puts it
/// there), so the reaching arm's shoulder must get within its reach of one of the object's `boxes`,
/// bent forward and crouched if it must ([`Posture::reaching`]; the candidate at heading h faces
/// h + `facing`). 1 within [`EASY_REACH`] of the reach standing, half that bent and crouched as far
/// as it goes, falling off over 3 cm beyond. Where nothing is within reach (a chest behind a bed),
/// a millionth of it falling off over 30 cm still draws the nearest, and the judge says it missed.
fn reach_closeness(boxes: &[Aabb], reacher: Reacher, facing: f32, c: &Candidate) -> f32 {
    let (shoulder, pivot) = (c.world_point(reacher.shoulder), c.world_point(reacher.pivot));
    let p = Posture::reaching(shoulder, pivot, forward(c.heading + facing), reacher.reach, boxes);
    let beyond = (p.distance - EASY_REACH * reacher.reach).max(0.0);
    let effort = 0.5 * (p.bend / MAX_BEND + p.crouch / MAX_CROUCH);
    ((-beyond / 0.03).exp() + 1e-6 * (-beyond / 0.3).exp()) * (1.0 - 0.5 * effort)
}

/// Share of a pose's points inside the scene that costs a candidate a factor e of its weight. At
/// 2 % a body lying 5 % into a sofa's armrest still weighed a tenth of a clean one, and so many such
/// candidates were drawn; at 0.5 % (measured on the composed living room, seed 0, `scenewalk eval`)
/// sits right went from 18 of 22 to 22 of 22 and non-collision w/ opt from 0.9927 to 0.9962.
const INSIDE_SHARE: f32 = 0.005;

/// Strategy S's weight of a scored candidate.
pub fn weight(action: StepAction, score: &PoseScore, points: usize) -> f32 {
    let contact = contact_of(action, score);
    let mean_pen = score.penetration_depth / points.max(1) as f32;
    if score.max_depth > 0.10 || contact > 0.15 {
        return 0.0;
    }
    (-contact / 0.03).exp()
        * (-mean_pen / 0.01).exp()
        * (-(score.penetration_count as f32) / (INSIDE_SHARE * points as f32)).exp()
}

/// Share of the best weight a candidate needs to be drawn at all. Drawn by weight alone, the many
/// middling candidates outdrew the few good ones: a lie on a chaise was drawn at 0.09 where the best
/// weighed 0.30, across it with the legs over its edge.
const DRAW_FLOOR: f32 = 0.5;

/// Draws one candidate by weight among those weighing at least [`DRAW_FLOOR`] of the best.
pub fn draw(weights: &[f32], rng: &mut impl Rng) -> Option<usize> {
    let best = weights.iter().copied().fold(0.0, f32::max);
    if best <= 0.0 {
        return None;
    }
    let eligible = |w: f32| if w >= DRAW_FLOOR * best { w } else { 0.0 };
    let total: f32 = weights.iter().map(|&w| eligible(w)).sum();
    let mut r = rng.random::<f32>() * total;
    weights
        .iter()
        .position(|&w| {
            r -= eligible(w);
            r <= 0.0 && eligible(w) > 0.0
        })
        .or_else(|| weights.iter().rposition(|&w| eligible(w) > 0.0))
}

/// Share of the drawn candidate's strategy-S weight the Place Refiner's offset must keep.
const REFINER_KEEP: f32 = 0.8;

/// Weight of the feet's floor contact in a sit's objective (against 1 for the buttocks on the seat).
const FEET_ON_FLOOR: f32 = 0.5;

/// The objective of supplement 1.3 at placement `x` = (tx, ty, tz, heading) and its gradient, with
/// the floor contact of the `feet` parts (a sit's: buttocks on the seat and feet on the floor).
fn objective(
    analysis: &SceneAnalysis,
    local: &[(Vec3, u32)],
    parts: &[u32],
    feet: &[u32],
    x0: &[f32; 4],
    x: &[f32],
) -> (f32, Vec<f32>) {
    let (t, h) = (Vec3::new(x[0], x[1], x[2]), x[3]);
    let r = Quat::from_rotation_y(h);
    let (s, c) = h.sin_cos();
    let mut value = 0.0;
    let mut grad = [0.0f32; 4];
    // Penetration: mean squared depth over all points.
    let n = local.len().max(1) as f32;
    let mut best: Vec<(f32, Vec3, Vec3)> = vec![(f32::INFINITY, Vec3::ZERO, Vec3::ZERO); parts.len()];
    let mut lowest_foot = f32::INFINITY;
    for (q, label) in local {
        let p = r * *q + t;
        let d = analysis.sdf.sample(p);
        // d p / d heading for R_y(h) q = (q.x c + q.z s, q.y, -q.x s + q.z c).
        let dp_dh = Vec3::new(-q.x * s + q.z * c, 0.0, -q.x * c - q.z * s);
        if d < 0.0 {
            let g = analysis.sdf.gradient(p);
            value += 10.0 * d * d / n;
            let k = 10.0 * 2.0 * d / n;
            grad[0] += k * g.x;
            grad[1] += k * g.y;
            grad[2] += k * g.z;
            grad[3] += k * g.dot(dp_dh);
        }
        if let Some(i) = parts.iter().position(|l| l == label)
            && d.abs() < best[i].0.abs()
        {
            best[i] = (d, p, dp_dh);
        }
        if feet.contains(label) {
            lowest_foot = lowest_foot.min(p.y - analysis.floor.height);
        }
    }
    // Feet on the floor: the lowest foot point's height (its gradient is along ty only).
    if lowest_foot.is_finite() {
        value += FEET_ON_FLOOR * lowest_foot * lowest_foot;
        grad[1] += FEET_ON_FLOOR * 2.0 * lowest_foot;
    }
    // Contact: each part's closest point onto the surface.
    for (d, p, dp_dh) in best.into_iter().filter(|b| b.0.is_finite()) {
        let g = analysis.sdf.gradient(p);
        value += d * d;
        grad[0] += 2.0 * d * g.x;
        grad[1] += 2.0 * d * g.y;
        grad[2] += 2.0 * d * g.z;
        grad[3] += 2.0 * d * g.dot(dp_dh);
    }
    // Stay near the initial placement.
    for k in 0..4 {
        let w = if k == 3 { 0.01 } else { 0.1 };
        value += w * (x[k] - x0[k]).powi(2);
        grad[k] += 2.0 * w * (x[k] - x0[k]);
    }
    (value, grad.to_vec())
}

/// The Place Refiner's offset (dx, dz, dheading in the world) for a drawn candidate.
pub type Refiner<'a> = dyn Fn(&Candidate) -> [f32; 3] + 'a;

/// The poses a step's candidates place (one point set each) with their body points and long axes
/// ([`body_axis`]), and for a lie-down's lying pose where it stood ([`LieDown::stood`]).
pub struct Placing {
    poses: Vec<Pose>,
    stood: Vec<Option<Vec2>>,
    /// The seat height a sitting pose's legs are fitted to ([`seat_fits`]): it is placed on seats of
    /// that height only.
    seats: Vec<Option<f32>>,
    locals: Vec<Vec<(Vec3, u32)>>,
    axes: Vec<Option<f32>>,
    /// How far each pose faces ([`Pose::facing`]) from its heading: a candidate at heading h faces
    /// h plus this.
    facings: Vec<f32>,
    /// Each pose's reaching arm ([`Reacher`]), for a reach.
    reachers: Vec<Reacher>,
}

impl Placing {
    /// `poses` with `stood` per pose (as long, `None` but for a lie-down's).
    pub fn new(model: &BodyModel, poses: Vec<Pose>, stood: Vec<Option<Vec2>>) -> Placing {
        let seats = vec![None; poses.len()];
        Placing::with(model, poses, stood, seats)
    }

    /// Sitting `poses`, each with the seat height its legs are fitted to.
    pub fn on_seats(model: &BodyModel, poses: Vec<Pose>, seats: Vec<f32>) -> Placing {
        let stood = vec![None; poses.len()];
        Placing::with(model, poses, stood, seats.into_iter().map(Some).collect())
    }

    fn with(model: &BodyModel, poses: Vec<Pose>, stood: Vec<Option<Vec2>>, seats: Vec<Option<f32>>) -> Placing {
        let locals: Vec<Vec<(Vec3, u32)>> = poses.iter().map(|p| model.point_set(p)).collect();
        let axes = locals.iter().map(|l| body_axis(l)).collect();
        let facings = poses.iter().map(|p| matching::wrap(p.facing() - p.heading())).collect();
        let reachers = poses.iter().map(|p| Reacher::of(model, p)).collect();
        Placing { poses, stood, seats, locals, axes, facings, reachers }
    }
}

/// `pose` where candidate-frame placement (`heading`, `translation`) puts it: the body frame of
/// [`BodyModel::point_set`] has the root over its origin, so the root lands on the translation,
/// raised by its own height.
fn placed_at(pose: &Pose, heading: f32, translation: [f32; 3]) -> Pose {
    let mut placed = pose.with_heading(heading);
    placed.root = Vec3::new(translation[0], translation[1] + pose.root.y, translation[2]);
    placed
}

/// Whether `pose` placed at candidate `c` keeps its limbs and head out of the furniture
/// ([`judge::bone_through_by`], [`judge::PLAN_DEPTH`] short of it),
/// beyond the collision score: the distance field misses hollow models, and bodies sat in the middle
/// of a bed whose mattress is a sheet over an empty frame, their shins down through it.
fn limbs_clear(analysis: &SceneAnalysis, skel: &Skeleton, pose: &Pose, c: &Candidate) -> bool {
    judge::bone_through_by(analysis, skel, &placed_at(pose, c.heading, c.translation), judge::PLAN_DEPTH).is_none()
}

/// Anchors placed with a limb through furniture before the last is kept anyway (the judge then says
/// which limb): each takes its candidate out and draws again.
const THROUGH_REDRAWS: usize = 32;

/// Places one of `placing`'s poses for `step`: scores candidates (`scores` from one pose_scoring
/// dispatch of [`candidates`]), draws one by strategy S (`sampling`; else takes the one of best
/// contact and collision), applies `refine`'s offset, optimises its pose.
#[allow(clippy::too_many_arguments)]
pub fn choose(
    model: &BodyModel,
    analysis: &SceneAnalysis,
    reach: &WalkableGrid,
    step: &Step,
    placing: &Placing,
    candidates: &[Candidate],
    scores: &[PoseScore],
    refine: Option<&Refiner<'_>>,
    sampling: bool,
    rng: &mut impl Rng,
) -> Result<Anchor, AnchorError> {
    if candidates.is_empty() {
        return Err(AnchorError::NoCandidates);
    }
    let action = step.spec.action;
    let n = model.points.len();
    let (poses, locals, axes) = (&placing.poses, &placing.locals, &placing.axes);
    // A seat's candidates are over the seat, not on the floor the start reaches ([`candidates`]).
    let on_seat = |c: &Candidate| action == StepAction::Sit && placing.stood[c.set as usize].is_none();
    let is_open = |c: &Candidate| !on_seat(c) || approachable(analysis, reach, c);
    // Once per place: a seat's candidates repeat each one over headings and poses (a sit's 3184
    // candidates took 9 ms of its anchor's 100 ms when each searched for its floor point).
    let mut at_place: HashMap<[u32; 3], bool> = HashMap::new();
    let open: Vec<bool> = candidates
        .iter()
        .map(|c| {
            let place = c.translation.map(f32::to_bits);
            !on_seat(c) || *at_place.entry(place).or_insert_with(|| approachable(analysis, reach, c))
        })
        .collect();
    if !open.contains(&true) {
        return Err(AnchorError::NoCandidates);
    }
    let fits = |open: bool, s: &PoseScore| if open { weight(action, s, n) } else { 0.0 };
    let boxes: Vec<Aabb> = step.objects.iter().map(|&i| analysis.objects[i].bounds).collect();
    let strategy = |c: &Candidate, s: &PoseScore, open: bool| {
        let w = fits(open, s);
        let local = &locals[c.set as usize];
        let w = match placing.stood[c.set as usize] {
            Some(stood) => w * standing_room(reach, c, stood),
            None => w,
        };
        match action {
            _ if step.objects.is_empty() => w,
            StepAction::Lie => {
                let beds = &step.objects;
                w * lying_cover(analysis, beds, local, c)
                    * lying_along(analysis, beds, axes[c.set as usize], c)
                    * head_end(analysis, beds, local, c)
            }
            StepAction::Sit => {
                let facing = placing.facings[c.set as usize];
                w * seat_cover(analysis, &step.objects, local, c)
                    * seat_facing(analysis, &step.objects, facing, local, c)
            }
            StepAction::Stand | StepAction::Squat | StepAction::Reach => {
                let facing = placing.facings[c.set as usize];
                let w = w * stand_facing(analysis, &step.objects, facing, c);
                if action == StepAction::Reach {
                    w * reach_closeness(&boxes, placing.reachers[c.set as usize], facing, c)
                } else {
                    w
                }
            }
            _ => w,
        }
    };
    let weights: Vec<f32> = candidates.iter().zip(scores).zip(&open).map(|((c, s), o)| strategy(c, s, *o)).collect();
    let scored: Vec<Scored> = candidates
        .iter()
        .zip(scores)
        .zip(&weights)
        .map(|((c, s), w)| Scored {
            translation: c.translation,
            heading: c.heading,
            penetration_count: s.penetration_count,
            penetration_depth: s.penetration_depth,
            contact: contact_of(action, s),
            weight: *w,
        })
        .collect();
    let parts: Vec<u32> = contact_parts(action).iter().map(|p| *p as u32).collect();
    let feet: Vec<u32> = if action == StepAction::Sit {
        [BodyPart::LeftFoot, BodyPart::RightFoot].iter().map(|p| *p as u32).collect()
    } else {
        Vec::new()
    };
    // The anchor at candidate `chosen`: refined, optimised, its limbs fitted.
    let place_at = |chosen: usize| {
        let c = candidates[chosen];
        let (pose, local) = (&poses[c.set as usize], &locals[c.set as usize]);
        let proposed = refine.map(|f| f(&c)).unwrap_or([0.0; 3]);
        // The Place Refiner's offset is a proposal: the share of it taken is the largest of 1, 1/2,
        // 1/4 that strategy S weighs at least REFINER_KEEP of the drawn candidate, its limbs clear
        // (its heading offsets of 20-30 degrees turned a body lying on a sofa into the armrest: 35 %
        // of its vertices inside).
        let mut one = BodyPointSets::default();
        one.push_set(local.iter().copied());
        let shifted = |k: f32| Candidate {
            set: c.set,
            heading: c.heading + k * proposed[2],
            translation: [c.translation[0] + k * proposed[0], c.translation[1], c.translation[2] + k * proposed[1]],
        };
        let taken = [1.0, 0.5, 0.25].into_iter().find(|&k| {
            let t = shifted(k);
            let score = pose_scoring::cpu(&analysis.sdf, &one, &[Candidate { set: 0, ..t }])[0];
            strategy(&t, &score, is_open(&t)) >= REFINER_KEEP * weights[chosen]
                && limbs_clear(analysis, &model.skeleton, pose, &t)
        });
        let refined = proposed.map(|v| v * taken.unwrap_or(0.0));
        let x0 =
            [c.translation[0] + refined[0], c.translation[1], c.translation[2] + refined[1], c.heading + refined[2]];
        let mut x = x0.to_vec();
        let optimisation = lbfgs::minimise(&mut x, 10, 1e-3, |x| objective(analysis, local, &parts, &feet, &x0, x));
        let mut placed = placed_at(pose, x[3], [x[0], x[1], x[2]]);
        match action {
            StepAction::Sit => plant_feet(&model.skeleton, analysis, &mut placed),
            StepAction::Reach => reach_object(model, analysis, &step.objects, &mut placed),
            _ => {}
        }
        (placed, refined, optimisation)
    };
    // Strategy S draws by weight; without it the best fit is taken. An anchor whose limbs pass
    // through furniture ([`judge::bone_through_by`]: the distance field misses hollow models, and the
    // IK bends and crouches after scoring) is taken out and the pick made again.
    let mut pool: Vec<f32> =
        if sampling { weights.clone() } else { scores.iter().zip(&open).map(|(s, o)| fits(*o, s)).collect() };
    let mut placed = None;
    for _ in 0..THROUGH_REDRAWS {
        let drawn = if sampling {
            draw(&pool, rng)
        } else {
            pool.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).filter(|(_, w)| **w > 0.0).map(|(i, _)| i)
        };
        let Some(chosen) = drawn else { break };
        let (pose, refined, optimisation) = place_at(chosen);
        let through = judge::bone_through_by(analysis, &model.skeleton, &pose, judge::PLAN_DEPTH).is_some();
        placed = Some((chosen, pose, refined, optimisation));
        if !through {
            break;
        }
        pool[chosen] = 0.0;
    }
    let Some((chosen, pose, refined, optimisation)) = placed else {
        let best = scores
            .iter()
            .zip(&scored)
            .min_by(|a, b| (a.1.penetration_depth + a.1.contact).total_cmp(&(b.1.penetration_depth + b.1.contact)))
            .map(|(s, c)| {
                format!("{} points inside, {:.2} m deep, contact {:.2} m", c.penetration_count, s.max_depth, c.contact)
            })
            .unwrap_or_default();
        return Err(AnchorError::NothingFits { best });
    };
    Ok(Anchor { pose, candidates: scored, chosen, refined, optimisation, pull_first: None, after_pulls: 0 })
}

#[cfg(test)]
mod tests {
    use std::f32::consts::FRAC_PI_2;

    use super::*;
    use crate::scene::procedural;
    use crate::synth::limbs::tests::{default_analysis, seated};

    /// The first step of `program`, resolved in `a`.
    fn step_in(a: &SceneAnalysis, program: &str) -> Step {
        crate::synth::steps::resolve(&crate::synth::steps::parse(program).unwrap(), a).unwrap().remove(0)
    }

    #[test]
    fn a_sit_sample_gets_its_legs_fitted_to_each_height_of_seat_the_step_can_use() {
        let model = BodyModel::canonical();
        let skel = &model.skeleton;
        let a = default_analysis();
        let step = step_in(&a, "sit");
        let fits = seat_fits(model, &a, &step, &seated(skel, 0.5));
        let heights = seat_heights(&a, &step);
        assert!(heights.len() > 1, "the default scene has seats of several heights: {heights:?}");
        assert_eq!(fits.iter().map(|f| f.1).collect::<Vec<_>>(), heights.iter().map(|h| h.0).collect::<Vec<_>>());
        let rest = skel.rest_positions();
        for (pose, h) in &fits {
            // Placed as a candidate places it: the buttocks on the seat.
            let support = support_height(StepAction::Sit, &model.point_set(pose));
            let mut placed = pose.clone();
            placed.root.y += h - support;
            let j = skel.joint_positions(&placed);
            for ankle in [Joint::LeftFoot, Joint::RightFoot] {
                let k = ankle as usize;
                let gap = j[k].y - (a.floor.height + rest[k].y);
                assert!(gap.abs() < 0.03, "on a {h:.2} m seat the {ankle:?} is {gap:.3} m off the floor");
            }
        }
    }

    #[test]
    fn a_sit_on_a_bed_keeps_its_shins_out_of_the_mattress() {
        let model = BodyModel::canonical();
        let a = default_analysis();
        let step = step_in(&a, "sit@bed_1");
        let bed = &a.objects[step.objects[0]];
        let top = bed.surfaces.iter().find(|s| s.kind == SurfaceKind::Lying).expect("a mattress");
        // The sample's legs fitted to the mattress's height: feet down on the floor, 0.45 m below.
        let (pose, _) = seat_fits(model, &a, &step, &seated(&model.skeleton, 0.5))
            .into_iter()
            .find(|(_, h)| *h == top.height)
            .expect("a fit for the mattress");
        let placing = Placing::on_seats(model, vec![pose.clone()], vec![top.height]);
        let support = support_height(StepAction::Sit, &placing.locals[0]);
        let clear = |c: &Candidate| limbs_clear(&a, &model.skeleton, &pose, c);
        // The pelvis at `at`, the body facing the way `yaw` (`atan2(x, z)`).
        let facing = |at: Vec2, yaw: f32| Candidate {
            set: 0,
            heading: yaw - placing.facings[0],
            translation: [at.x, top.height - support, at.y],
        };
        let middle = facing(top.rect.center, 0.0);
        assert!(!clear(&middle), "shins down through the mattress");
        // 10 cm in from an edge, facing out of the bed, the shins go down beside it.
        let (half, r) = (top.rect.size * 0.5, top.rect);
        let beside = (0..8).any(|k| {
            let yaw = k as f32 * std::f32::consts::FRAC_PI_4;
            let out = Vec2::new(yaw.sin(), yaw.cos());
            let to_edge = (half.x / out.dot(r.axis).abs()).min(half.y / out.dot(r.across()).abs());
            clear(&facing(r.center + out * (to_edge - 0.1), yaw))
        });
        assert!(beside, "some edge of the bed lets the legs hang beside it");
    }

    #[test]
    fn the_buttocks_must_be_over_the_seat() {
        let model = BodyModel::canonical();
        let a = default_analysis();
        let step = step_in(&a, "sit@chair_1");
        let chair = &a.objects[step.objects[0]];
        let seat = chair.surfaces.iter().find(|s| is_seat(chair, s)).expect("a seat");
        let local = model.point_set(&seated(&model.skeleton, 0.5));
        let at = |dx: f32| Candidate {
            set: 0,
            heading: 0.0,
            translation: [seat.center.x + dx, seat.height - 0.45, seat.center.z],
        };
        // The buttocks sit behind the pelvis joint; over the seat's middle all of them are on it.
        let centred = (0..20).map(|k| seat_cover(&a, &step.objects, &local, &at(k as f32 * 0.01 - 0.1)));
        assert!(centred.fold(0.0, f32::max) > 0.9);
        assert!(seat_cover(&a, &step.objects, &local, &at(0.45)) < 0.05, "beside the seat");
    }

    #[test]
    fn only_a_flat_torso_suits_lying() {
        let skel = Skeleton::canonical();
        let upright = Pose::rest(skel);
        assert!(!suits(skel, StepAction::Lie, &upright));
        assert!(suits(skel, StepAction::Sit, &upright));
        let mut flat = upright.clone();
        flat.rotations[0] = Quat::from_rotation_x(-FRAC_PI_2);
        assert!(suits(skel, StepAction::Lie, &flat));
    }

    #[test]
    fn a_candidate_under_half_the_best_weight_is_never_drawn() {
        let weights = [1.0, 0.45, 0.6, 0.0];
        let drawn: Vec<usize> =
            (0..200).filter_map(|seed| draw(&weights, &mut ChaCha8Rng::seed_from_u64(seed))).collect();
        assert_eq!(drawn.len(), 200);
        assert!(drawn.iter().all(|&k| k == 0 || k == 2), "{drawn:?}");
        assert!(drawn.contains(&0) && drawn.contains(&2), "both eligible ones are drawn");
        assert_eq!(draw(&[0.0, 0.0], &mut ChaCha8Rng::seed_from_u64(0)), None);
    }

    #[test]
    fn a_lie_down_on_the_default_bed_lies_along_it_and_stood_on_walkable_floor() {
        let model = BodyModel::canonical();
        let a = default_analysis();
        // The headboard: the bed's parts that rise over 0.8 m (the mattress is at about 0.55 m).
        let scene = procedural::default_scene();
        let high: Vec<Vec3> = scene
            .objects
            .iter()
            .find(|o| o.name == "bed_1")
            .expect("the default bed")
            .meshes
            .iter()
            .flat_map(|m| m.positions.iter().copied())
            .filter(|p| p.y > a.floor.height + 0.8)
            .collect();
        let headboard = high.iter().copied().sum::<Vec3>() / high.len() as f32;
        let path = crate::nn::models_dir().join(networks::MATCHING_FILE);
        let db = MatchingDb::load(&model.skeleton, &path).expect("models/ holds the matching database");
        let step = step_in(&a, "lie@bed_1");
        let bed = &a.objects[step.objects[0]];
        let axis = bed.surfaces.iter().find(|s| s.kind == SurfaceKind::Lying).expect("a mattress").rect.axis;
        for seed in 0..6 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let downs = lie_downs(model, &db, &step, &mut rng);
            assert_eq!(downs.len(), 2, "one standing on either side");
            let stood: Vec<Option<Vec2>> = downs.iter().map(|l| Some(l.stood)).collect();
            let poses: Vec<Pose> = downs.into_iter().map(|l| l.pose).collect();
            let placing = Placing::new(model, poses, stood.clone());
            let (sets, cands) = candidates(&a, &a.walkable, &step, &placing, &mut rng);
            let scores = pose_scoring::cpu(&a.sdf, &sets, &cands);
            let anchor = choose(model, &a, &a.walkable, &step, &placing, &cands, &scores, None, true, &mut rng)
                .expect("an anchor");
            let j = model.skeleton.joint_positions(&anchor.pose);
            let along = (j[Joint::Head as usize] - j[Joint::Hips as usize]).normalize();
            let cos = (along.x * axis.x + along.z * axis.y).abs() / Vec2::new(along.x, along.z).length();
            assert!(
                cos > 0.95,
                "seed {seed}: the body lies {:.0} degrees off the bed's length",
                cos.acos().to_degrees()
            );
            let to_headboard = headboard - j[Joint::Hips as usize];
            assert!(
                along.x * to_headboard.x + along.z * to_headboard.z > 0.0,
                "seed {seed}: the head is at the bed's foot"
            );
            let c = &cands[anchor.chosen];
            let stood = stood[c.set as usize].expect("a lie-down's pose");
            assert_eq!(standing_room(&a.walkable, c, stood), 1.0, "seed {seed}");
        }
    }

    /// A stand by a window faces it (one stands there to look out), in each of the default scene's
    /// two windows and over several draws; judged as the judge judges it.
    #[test]
    fn a_stand_by_the_window_faces_it() {
        let model = BodyModel::canonical();
        let a = default_analysis();
        let step = step_in(&a, "stand by the window");
        assert_eq!(step.objects.len(), 2, "the living room's window and the bedroom's");
        let placing = Placing::new(model, vec![Pose::rest(&model.skeleton)], vec![None]);
        for seed in 0..6 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let (sets, cands) = candidates(&a, &a.walkable, &step, &placing, &mut rng);
            let scores = pose_scoring::cpu(&a.sdf, &sets, &cands);
            let anchor = choose(model, &a, &a.walkable, &step, &placing, &cands, &scores, None, true, &mut rng)
                .expect("an anchor");
            let j = judge::judge_step(model, &a, judge::Expect::Stand, &step.objects, &anchor.pose);
            assert!(j.right, "seed {seed}: {j:?}");
            let turned = j.turned_deg.expect("turned from the window");
            assert!(turned <= 45.0, "seed {seed}: turned {turned:.0} degrees from {:?}", j.object);
        }
    }

    #[test]
    fn a_floor_anchor_is_placed_only_where_the_start_can_walk_to() {
        let model = BodyModel::canonical();
        let mut a = default_analysis();
        // A wall across the room's middle: floor on its far side, and no way there.
        let g = &mut a.walkable;
        let mid = g.width / 2;
        for j in 0..g.depth {
            let k = g.index(mid, j);
            g.walkable[k] = false;
        }
        let near = (0..g.walkable.len()).find(|&k| g.walkable[k] && k % g.width < mid).expect("floor this side");
        let start = g.cell_center(near % g.width, near / g.width);
        let reach = crate::synth::path::reachable_from(&a.walkable, start);
        let beyond = |c: &Candidate| c.translation[0] > a.walkable.cell_center(mid, 0).x;
        let step = step_in(&a, "stand");
        let placing = Placing::new(model, vec![Pose::rest(&model.skeleton)], vec![None]);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (_, anywhere) = candidates(&a, &a.walkable, &step, &placing, &mut rng);
        assert!(anywhere.iter().any(beyond), "the whole floor has candidates beyond the wall");
        let (_, reached) = candidates(&a, &reach, &step, &placing, &mut rng);
        assert!(!reached.is_empty() && !reached.iter().any(beyond), "none beyond the wall");
        assert!(reached.iter().all(|c| reach.is_walkable(Vec3::from(c.translation))));
    }

    /// `sit@sofa_1` on the default scene with a 0.45 m seated pose: its step, placing, candidates
    /// over the whole floor and their scores.
    fn sofa_sit(model: &BodyModel, a: &SceneAnalysis) -> (Step, Placing, Vec<Candidate>, Vec<PoseScore>) {
        let step = step_in(a, "sit@sofa_1");
        let placing = Placing::new(model, vec![seated(&model.skeleton, 0.45)], vec![None]);
        let (sets, cands) = candidates(a, &a.walkable, &step, &placing, &mut ChaCha8Rng::seed_from_u64(0));
        let scores = pose_scoring::cpu(&a.sdf, &sets, &cands);
        (step, placing, cands, scores)
    }

    #[test]
    fn a_seat_is_taken_only_when_the_start_can_walk_to_it() {
        let model = BodyModel::canonical();
        let a = default_analysis();
        let (step, placing, cands, scores) = sofa_sit(model, &a);
        let choose_with = |reach: &WalkableGrid, sampling: bool| {
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            choose(model, &a, reach, &step, &placing, &cands, &scores, None, sampling, &mut rng)
        };
        // The start's floor ends 2.5 m from the sofa's middle: no route reaches its front.
        let sofa = a.objects[step.objects[0]].bounds;
        let centre = (sofa.min + sofa.max) * 0.5;
        let mut cut_off = a.walkable.clone();
        for j in 0..cut_off.depth {
            for i in 0..cut_off.width {
                let p = cut_off.cell_center(i, j);
                if Vec2::new(p.x - centre.x, p.z - centre.z).length() < 2.5 {
                    let k = cut_off.index(i, j);
                    cut_off.walkable[k] = false;
                }
            }
        }
        assert!(cut_off.walkable.contains(&true), "floor is left elsewhere");
        for sampling in [true, false] {
            let anchor = choose_with(&a.walkable, sampling).expect("the sofa with the whole floor reachable");
            assert!(approachable(&a, &a.walkable, &cands[anchor.chosen]));
            assert!(
                matches!(choose_with(&cut_off, sampling), Err(AnchorError::NoCandidates)),
                "no seat of a sofa the start cannot walk to (sampling {sampling})"
            );
        }
    }

    #[test]
    fn without_strategy_s_the_best_fitting_candidate_is_taken_whatever_the_draw() {
        let model = BodyModel::canonical();
        let a = default_analysis();
        let (step, placing, cands, scores) = sofa_sit(model, &a);
        let fit: Vec<f32> = scores.iter().map(|s| weight(StepAction::Sit, s, model.points.len())).collect();
        let mut by_fit: Vec<usize> = (0..fit.len()).collect();
        by_fit.sort_by(|&i, &j| fit[j].total_cmp(&fit[i]));
        let chosen = |sampling: bool, seed: u64| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            choose(model, &a, &a.walkable, &step, &placing, &cands, &scores, None, sampling, &mut rng)
                .expect("an anchor")
                .chosen
        };
        // The best fit, or the next best where a better one's limbs pass through furniture.
        let best = chosen(false, 0);
        assert!(by_fit[..THROUGH_REDRAWS].contains(&best), "the baseline takes one of the best fits");
        assert!((1..6).all(|seed| chosen(false, seed) == best), "the same whatever the draw");
        let drawn: std::collections::HashSet<usize> = (0..6).map(|seed| chosen(true, seed)).collect();
        assert!(drawn.len() > 1, "strategy S draws among the plausible candidates: {drawn:?}");
    }
}
