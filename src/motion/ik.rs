//! Analytic two-bone IK on the canonical limbs, and the foot lock that pins planted feet.

use glam::{Quat, Vec3};

use super::feet::FootTracks;
use crate::body::{Joint, Pose, Skeleton};

/// Moves `ankle` of one leg (UpLeg, Leg, Foot joints) to `target`, keeping the knee in the plane it
/// bends in and the foot's world orientation. The target is clamped to what the leg can reach.
pub fn reach_ankle(skel: &Skeleton, pose: &mut Pose, left: bool, target: Vec3) {
    reach_ankle_towards(skel, pose, left, target, None);
}

/// [`reach_ankle`], with the knee put on the side of the hip-ankle line that `pole` points to (when the
/// leg is nearly straight its current bend says nothing reliable).
pub fn reach_ankle_towards(skel: &Skeleton, pose: &mut Pose, left: bool, target: Vec3, pole: Option<Vec3>) {
    let chain = if left {
        [Joint::LeftUpLeg, Joint::LeftLeg, Joint::LeftFoot]
    } else {
        [Joint::RightUpLeg, Joint::RightLeg, Joint::RightFoot]
    };
    reach_towards(skel, pose, chain, target, pole);
}

/// Two-bone IK on any chain (upper, middle, end joint; a leg's hip, knee, ankle or an arm's shoulder,
/// elbow, wrist): the end joint to `target`, the middle joint on the side `pole` points to (its own
/// bend without one), the end keeping its world orientation.
pub fn reach_towards(skel: &Skeleton, pose: &mut Pose, chain: [Joint; 3], target: Vec3, pole: Option<Vec3>) {
    let [up, leg, foot] = chain.map(|j| j as usize);
    let world = skel.world_transforms(pose);
    let rot = |j: usize| Quat::from_mat3a(&world[j].matrix3);
    let (hip, knee, ankle) =
        (world[up].translation.into(), world[leg].translation.into(), world[foot].translation.into());
    let side = pole.map_or(knee, |d| hip + d);
    let new_knee = knee_position(hip, side, target, hip.distance(knee), knee.distance(ankle));
    let Some(new_knee) = new_knee else { return };

    let foot_world = rot(foot);
    let up_world = Quat::from_rotation_arc((knee - hip).normalize(), (new_knee - hip).normalize()) * rot(up);
    let parent_world = skel.parents[up].map(rot).unwrap_or(Quat::IDENTITY);
    pose.rotations[up] = (parent_world.inverse() * up_world).normalize();

    let leg_world_before = up_world * pose.rotations[leg];
    let shin_now = leg_world_before * skel.offsets[foot];
    let leg_world = Quat::from_rotation_arc(shin_now.normalize(), (target - new_knee).normalize()) * leg_world_before;
    pose.rotations[leg] = (up_world.inverse() * leg_world).normalize();
    pose.rotations[foot] = (leg_world.inverse() * foot_world).normalize();
}

/// How far forward of the hip-ankle line (m) a knee must be for its own bend to be followed alone.
const KNEE_FORWARD: f32 = 0.03;

/// How far off the hip-ankle line (m) a knee must be for its own bend to be followed whichever way it
/// points: a squat's or a seat's knees open sideways, and a walking knee can bend behind the hips'
/// facing while the body turns (turned to the facing, a 7 mm lift turned a seated hip 1.1 rad, and a
/// walking knee swung 0.28 m in a frame). Only a nearly straight knee's plane is noise.
const KNEE_BENT: f32 = 0.08;

/// A pole for [`reach_ankle_towards`]: the knee's own bend while it is forward of the hip-ankle line
/// by [`KNEE_FORWARD`] or more or clearly bent ([`KNEE_BENT`]), the way the body faces when it is
/// neither, blended between. A nearly straight or overstretched knee's own bend plane is noise:
/// lifting such a foot by its own plane flipped the knee backwards (a 0.3 m jump in one frame).
pub fn knee_pole(skel: &Skeleton, pose: &Pose, left: bool) -> Vec3 {
    let (up, leg, foot) = if left {
        (Joint::LeftUpLeg, Joint::LeftLeg, Joint::LeftFoot)
    } else {
        (Joint::RightUpLeg, Joint::RightLeg, Joint::RightFoot)
    };
    let j = skel.joint_positions(pose);
    let (hip, knee, ankle) = (j[up as usize], j[leg as usize], j[foot as usize]);
    let line = (ankle - hip).normalize_or_zero();
    let across = |v: Vec3| v - line * v.dot(line);
    let (s, c) = pose.facing().sin_cos();
    let (bend, facing) = (across(knee - hip), across(Vec3::new(s, 0.0, c)).normalize_or_zero());
    let forward = (bend.dot(facing) / KNEE_FORWARD).clamp(0.0, 1.0);
    let bent = (bend.length() / KNEE_BENT - 1.0).clamp(0.0, 1.0);
    let own = forward.max(bent);
    let own = own * own * (3.0 - 2.0 * own);
    (bend.normalize_or_zero() * own + facing * (1.0 - own)).normalize_or(facing)
}

/// Where the knee goes so the ankle reaches `target` (hip fixed, bone lengths kept, bend plane kept).
/// `side`: a point on the side of the hip-target line the knee goes to; `a`, `b`: thigh and shin.
fn knee_position(hip: Vec3, side: Vec3, target: Vec3, a: f32, b: f32) -> Option<Vec3> {
    // A leg with a bone of no length (a damaged file) has no bend to solve.
    if !(a.is_finite() && b.is_finite()) || a <= 1e-3 || b <= 1e-3 {
        return None;
    }
    let to_target = target - hip;
    let d = to_target.length().clamp((a - b).abs() + 1e-4, a + b - 1e-4);
    let e = to_target.try_normalize()?;
    // The knee keeps the side of the hip-target line it was on.
    let side = (side - hip) - e * (side - hip).dot(e);
    let m = side.try_normalize().or_else(|| e.any_orthonormal_vector().try_normalize())?;
    let cos = ((a * a + d * d - b * b) / (2.0 * a * d)).clamp(-1.0, 1.0);
    let sin = (1.0 - cos * cos).sqrt();
    Some(hip + a * (cos * e + sin * m))
}

/// Most the foot lock's correction of an ankle changes in a frame (m) where one pin hands over to
/// another (or to none).
const LOCK_STEP: f32 = 0.015;

/// A foot point off the floor for fewer frames than this (0.2 s; a walking swing takes 0.35-0.45 s)
/// while staying under [`LOW_LIFT`] took no step: the lock holds it through the gap.
const SHORT_LIFT: usize = 7;
/// Highest a foot point may rise over its planted height in a gap the lock holds through (m).
const LOW_LIFT: f32 = 0.08;
/// How much farther (m) than the straight leg's length (hip to ankle) a pinned ankle may be from the
/// hip: farther, the pin gives way to a new one where the foot is (a foot the clip has down while the
/// blend or an entry's warp carries the body on was held back until the straight leg hung above the
/// floor).
const REACH_SLACK: f32 = 0.002;
/// Farthest (m, on the floor) the animated foot point may move from where a pin took it before the
/// pin gives way to a new one: a derived stop blends the feet into a standing pose while its clip
/// still has them down, and holding them held a foot 40 cm back.
const PIN_DRIFT: f32 = 0.25;

/// An ankle goal of the lock: where, its weight, and which pin (foot point, run) it comes from.
type Goal = (Vec3, f32, (usize, usize));

/// Runs of consecutive `true`, as index ranges.
fn runs(flags: impl Iterator<Item = bool>) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = None;
    let mut n = 0;
    for (t, f) in flags.enumerate() {
        match (f, start) {
            (true, None) => start = Some(t),
            (false, Some(s)) => {
                out.push(s..t);
                start = None;
            }
            _ => {}
        }
        n = t + 1;
    }
    if let Some(s) = start {
        out.push(s..n);
    }
    out
}

/// The runs of frames foot point `k` is pinned: planted, joined across lifts of fewer than
/// [`SHORT_LIFT`] frames that stay under [`LOW_LIFT`] (a jump between clips whose foot is a little
/// earlier in its stride lifts a foot that has just landed and puts it down again a few centimetres
/// on: a double touch the eye sees, and two steps of the same foot in the cadence), and split where
/// the animated point has moved [`PIN_DRIFT`] from where the run took it or the leg no longer
/// reaches the pin (`reaches(t, ankle goal)`); each run with its pin (its mean position).
fn pin_runs(
    tracks: &FootTracks,
    k: usize,
    reaches: &dyn Fn(usize, Vec3) -> bool,
) -> Vec<(std::ops::Range<usize>, Vec3)> {
    let mut joined: Vec<std::ops::Range<usize>> = Vec::new();
    for run in runs((0..tracks.points.len()).map(|t| tracks.planted(t, k))) {
        if let Some(last) = joined.last_mut()
            && run.start - last.end < SHORT_LIFT
            && (last.end..run.start).all(|t| tracks.points[t][k].y - tracks.planted_height[k] < LOW_LIFT)
        {
            last.end = run.end;
        } else {
            joined.push(run);
        }
    }
    let mut out = Vec::new();
    for run in joined {
        let (mut start, mut sum) = (run.start, Vec3::ZERO);
        for t in run.clone() {
            let pin = (sum + tracks.points[t][k]) / (t + 1 - start) as f32;
            let d = tracks.points[t][k] - tracks.points[start][k];
            let drifted = (d.x * d.x + d.z * d.z).sqrt() > PIN_DRIFT;
            if t > start && (drifted || !reaches(t, tracks.points[t][k & !1] + pin_shift(tracks, t, k, pin))) {
                out.push((start..t, sum / (t - start) as f32));
                (start, sum) = (t, Vec3::ZERO);
            }
            sum += tracks.points[t][k];
        }
        out.push((start..run.end, sum / (run.end - start) as f32));
    }
    out
}

/// How far the ankle moves at frame `t` for foot point `k` to be at `pin`: horizontally the pinned
/// point stays put; vertically the lower of ankle and ball touches the floor (the foot's
/// orientation is kept, so a rolling foot rolls).
fn pin_shift(tracks: &FootTracks, t: usize, k: usize, pin: Vec3) -> Vec3 {
    let height = |q: usize| tracks.points[t][q].y - tracks.planted_height[q];
    let mut shift = pin - tracks.points[t][k];
    shift.y = -height(k & !1).min(height(k | 1));
    shift
}

/// Pins planted feet: within every run of frames where a foot point (ankle, else ball of the foot)
/// is pinned ([`pin_runs`]), it stays at the run's mean floor position while the lower of ankle and
/// ball touches the floor; the ankle goal follows it (moved by the ankle-ball offset of the frame
/// when the ball is the pinned point), easing in and out over `blend` frames; where one pin hands
/// over to another the ankle's correction moves by at most [`LOCK_STEP`] a frame.
pub fn lock_feet(skel: &Skeleton, poses: &mut [Pose], tracks: &FootTracks, blend: usize, knees: Knees) {
    lock_feet_until(skel, poses, tracks, blend, false, knees);
}

/// Which side of the hip-ankle line the foot lock puts a knee on where it moves an ankle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Knees {
    /// The leg's own bend plane: a retargeted clip's knees point where the source's do (a kneeling
    /// or lying body's do not bend the way it faces).
    Own,
    /// [`knee_pole`]: its own bend where the knee is forward, the way the body faces where it is
    /// not. For generated motion, where a held foot the body has walked past leaves the leg straight
    /// and its own bend plane is noise (it flipped a knee 0.24 m sideways).
    Facing,
}

/// [`lock_feet`]; with `released`, every correction has eased back to nothing by the last frame, for
/// a span that hands over to frames the lock does not touch (a correction left in force there
/// popped the foot by up to 0.25 m on the next frame).
pub fn lock_feet_until(
    skel: &Skeleton,
    poses: &mut [Pose],
    tracks: &FootTracks,
    blend: usize,
    released: bool,
    knees: Knees,
) {
    let n = poses.len();
    // Both hips, once: moving one leg moves neither.
    let joints: Vec<Vec<Vec3>> = poses.iter().map(|p| skel.joint_positions(p)).collect();
    for (side, left) in [(0usize, true), (1, false)] {
        let (ankle_k, ball_k) = (2 * side, 2 * side + 1);
        // Per frame: the ankle goal, its weight and which pin it is.
        let mut goals: Vec<Option<Goal>> = vec![None; n];
        let (up, leg, foot) = if left {
            (Joint::LeftUpLeg, Joint::LeftLeg, Joint::LeftFoot)
        } else {
            (Joint::RightUpLeg, Joint::RightLeg, Joint::RightFoot)
        };
        let length = skel.offsets[leg as usize].length() + skel.offsets[foot as usize].length();
        let reaches = |t: usize, goal: Vec3| goal.distance(joints[t][up as usize]) <= length + REACH_SLACK;
        for k in [ball_k, ankle_k] {
            for (r, (run, pin)) in pin_runs(tracks, k, &reaches).into_iter().enumerate() {
                let (from, to) = (run.start.saturating_sub(blend), (run.end + blend).min(n));
                for t in from..to {
                    let w = if t < run.start {
                        (t + 1 - from) as f32 / (blend + 1) as f32
                    } else if t >= run.end {
                        (to - t) as f32 / (blend + 1) as f32
                    } else {
                        1.0
                    };
                    let goal = tracks.points[t][ankle_k] + pin_shift(tracks, t, k, pin) * w;
                    // The ankle's own pin (written last) wins where both are planted.
                    if goals[t].is_none_or(|(_, old, _)| k == ankle_k && w >= old || w > old) {
                        goals[t] = Some((goal, w, (k, r)));
                    }
                }
            }
        }
        // Held fully by the same pin as the frame before, the correction follows the goal however
        // fast the animated foot moves (a stance foot a blend lifts by 3 cm a frame stays down), less
        // a lag left from before that shrinks by LOCK_STEP a frame. Elsewhere (easing in and out, a
        // pin taken over by the next, or released) it moves by at most LOCK_STEP a frame: the foot
        // changes pins over a few frames instead of in one.
        let (mut correction, mut lag, mut before) = (Vec3::ZERO, Vec3::ZERO, None);
        for (t, goal) in goals.into_iter().enumerate() {
            let ankle = tracks.points[t][ankle_k];
            let wanted = goal.map_or(Vec3::ZERO, |(g, _, _)| g - ankle);
            let held = goal.filter(|(_, w, _)| *w >= 1.0).map(|(_, _, pin)| pin);
            if held.is_some() && held == before {
                // Along the floor and up apart: a long slide left over must not hold the foot up.
                let flat = Vec3::new(lag.x, 0.0, lag.z);
                lag -= flat.clamp_length_max(LOCK_STEP) + Vec3::Y * lag.y.clamp(-LOCK_STEP, LOCK_STEP);
                correction = wanted + lag;
            } else {
                correction += (wanted - correction).clamp_length_max(LOCK_STEP);
                lag = correction - wanted;
            }
            before = held;
            if released {
                correction = correction.clamp_length_max((n - 1 - t) as f32 * LOCK_STEP);
            }
            if correction.length_squared() > 1e-10 {
                let pole = (knees == Knees::Facing).then(|| knee_pole(skel, &poses[t], left));
                reach_ankle_towards(skel, &mut poses[t], left, ankle + correction, pole);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::feet;

    /// Standing feet creeping sideways 4 mm a frame: planted, so the lock pins them.
    fn creeping() -> (Skeleton, Vec<Pose>) {
        let skel = Skeleton::canonical().clone();
        let poses = (0..40)
            .map(|t| {
                let mut p = Pose::rest(&skel);
                p.root.x += 0.004 * t as f32;
                p
            })
            .collect();
        (skel, poses)
    }

    fn ankle(skel: &Skeleton, p: &Pose) -> Vec3 {
        skel.joint_positions(p)[Joint::LeftFoot as usize]
    }

    /// Standing with the knees a little bent (the rest pose's straight legs reach no farther), the
    /// feet flat on the floor where the rest pose has them.
    fn bent_stance(skel: &Skeleton) -> Pose {
        let mut p = Pose::rest(skel);
        for (up, leg, foot) in [
            (Joint::LeftUpLeg, Joint::LeftLeg, Joint::LeftFoot),
            (Joint::RightUpLeg, Joint::RightLeg, Joint::RightFoot),
        ] {
            p.rotations[up as usize] = Quat::from_rotation_x(-0.3);
            p.rotations[leg as usize] = Quat::from_rotation_x(0.6);
            p.rotations[foot as usize] = Quat::from_rotation_x(-0.3);
        }
        p.root.y -= ankle(skel, &p).y - ankle(skel, &Pose::rest(skel)).y;
        p
    }

    #[test]
    fn a_seated_knee_opened_sideways_keeps_its_bend_when_the_foot_is_lowered() {
        let skel = Skeleton::canonical();
        let (up, leg) = (Joint::LeftUpLeg as usize, Joint::LeftLeg as usize);
        let mut p = Pose::rest(skel);
        p.rotations[up] = Quat::from_rotation_x(-1.4);
        p.rotations[leg] = Quat::from_rotation_x(1.4);
        // The leg turned about its hip-ankle line: the knee opens outwards, as on a seat.
        let j = skel.joint_positions(&p);
        let line = (j[Joint::LeftFoot as usize] - j[up]).normalize();
        let world = skel.world_transforms(&p);
        let parent = Quat::from_mat3a(&world[skel.parents[up].unwrap()].matrix3);
        let up_world = Quat::from_axis_angle(line, 1.7) * Quat::from_mat3a(&world[up].matrix3);
        p.rotations[up] = (parent.inverse() * up_world).normalize();
        let j = skel.joint_positions(&p);
        let (hip, knee, foot) = (j[up], j[leg], j[Joint::LeftFoot as usize]);
        let along = (foot - hip).normalize();
        let bend = (knee - hip) - along * (knee - hip).dot(along);
        let (s, c) = p.facing().sin_cos();
        assert!(bend.dot(Vec3::new(s, 0.0, c)).abs() < 0.2 * KNEE_FORWARD && bend.length() > 2.0 * KNEE_BENT, "{bend}");
        let before = p.clone();
        let pole = knee_pole(skel, &p, true);
        reach_ankle_towards(skel, &mut p, true, foot - Vec3::Y * 0.01, Some(pole));
        let turned = p.rotations[up].angle_between(before.rotations[up]);
        assert!(turned < 0.05, "the hip turned {turned} rad for a 1 cm lower foot");
        assert!(ankle(skel, &p).distance(foot - Vec3::Y * 0.01) < 1e-3);
    }

    #[test]
    fn a_foot_sliding_where_its_clip_has_it_down_is_held_then_let_go() {
        // The body gliding at 0.6 m/s with the feet: too fast for the speed test.
        let skel = Skeleton::canonical().clone();
        let input: Vec<Pose> = (0..40)
            .map(|t| {
                let mut p = bent_stance(&skel);
                p.root.x += 0.02 * t as f32;
                p
            })
            .collect();
        let travel = |poses: &[Pose], frames: std::ops::Range<usize>| {
            frames.map(|t| (ankle(&skel, &poses[t + 1]) - ankle(&skel, &poses[t])).length()).sum::<f32>()
        };
        let tracks = feet::on_floor(&skel, &input, 0.0);
        let mut plain = input.clone();
        lock_feet(&skel, &mut plain, &tracks, 3, Knees::Facing);
        assert!(travel(&plain, 4..10) > 0.1, "the speed test alone holds nothing");
        let mut held = input.clone();
        lock_feet(&skel, &mut held, &tracks.with_clip_contacts(vec![[true; 2]; input.len()]), 3, Knees::Facing);
        let (h, p) = (travel(&held, 4..10), travel(&plain, 4..10));
        assert!(h < 0.5 * p, "the clip's contacts hold it: {h} m against {p} m");
        // Not for ever: the straight leg cannot reach a pin far behind, so the foot is put down anew.
        let behind = (0..input.len()).map(|t| held[t].root.x - ankle(&skel, &held[t]).x).fold(0.0f32, f32::max);
        assert!(behind < PIN_DRIFT, "the ankle fell {behind} m behind the hips");
    }

    #[test]
    fn a_short_low_lift_of_a_planted_foot_is_held_through() {
        // Standing; frames 10..14 bend the left knee, lifting the ankle 5-8 cm (a jump between clips
        // catching the foot early in its stride).
        let skel = Skeleton::canonical().clone();
        let lift = 6..10;
        let input: Vec<Pose> = (0..24)
            .map(|t| {
                let mut p = bent_stance(&skel);
                if lift.contains(&t) {
                    p.rotations[Joint::LeftLeg as usize] = Quat::from_rotation_x(0.95);
                }
                p
            })
            .collect();
        let rest = ankle(&skel, &input[0]);
        let lifted = ankle(&skel, &input[lift.start]).y - rest.y;
        assert!(lifted > feet::NEAR_FLOOR && lifted < LOW_LIFT, "the test lifts the ankle {lifted} m");
        let tracks = feet::on_floor(&skel, &input, 0.0);
        let mut held = input.clone();
        lock_feet(&skel, &mut held, &tracks, 3, Knees::Own);
        // Held: the ankle where it stood along the floor, the foot's lower point on it (its pitch is
        // kept: a rolling foot rolls).
        let after = feet::on_floor(&skel, &held, 0.0);
        for t in lift {
            let d = ankle(&skel, &held[t]) - rest;
            assert!(Vec3::new(d.x, 0.0, d.z).length() < 0.03, "frame {t}: the ankle is {d} from where it stood");
            let low =
                (after.points[t][0].y - after.planted_height[0]).min(after.points[t][1].y - after.planted_height[1]);
            assert!(low.abs() < 0.01, "frame {t}: the foot is {low} m off the floor");
        }
    }

    #[test]
    fn a_released_lock_hands_the_last_frame_over_untouched_and_eases_there() {
        let (skel, input) = creeping();
        let tracks = feet::on_floor(&skel, &input, 0.0);
        let ankle = |p: &Pose| ankle(&skel, p);
        let mut held = input.clone();
        lock_feet(&skel, &mut held, &tracks, 3, Knees::Own);
        let last = input.len() - 1;
        assert!(ankle(&held[last]).distance(ankle(&input[last])) > 0.03, "the plain lock still pins the last frame");
        let mut released = input.clone();
        lock_feet_until(&skel, &mut released, &tracks, 3, true, Knees::Own);
        assert!(ankle(&released[last]).distance(ankle(&input[last])) < 1e-4, "the released lock leaves the last frame");
        assert!(ankle(&released[5]).distance(ankle(&input[5])) > 0.03, "and pins the frames before");
        for w in released.windows(2) {
            let step = ankle(&w[1]).distance(ankle(&w[0]));
            assert!(step < 0.004 + 2.0 * LOCK_STEP, "the ankle moves {step} m in a frame");
        }
    }
}
