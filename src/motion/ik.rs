//! Analytic two-bone IK on the canonical legs, and the foot lock that pins planted feet.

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
    let (up, leg, foot) = if left {
        (Joint::LeftUpLeg, Joint::LeftLeg, Joint::LeftFoot)
    } else {
        (Joint::RightUpLeg, Joint::RightLeg, Joint::RightFoot)
    };
    let (up, leg, foot) = (up as usize, leg as usize, foot as usize);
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

/// A pole for [`reach_ankle_towards`]: the knee's own bend while it is forward of
/// the hip-ankle line by [`KNEE_FORWARD`] or more, the way the body faces when it is not forward at
/// all, blended between. A nearly straight or overstretched knee's own bend plane is noise: lifting
/// such a foot by its own plane flipped the knee backwards (a 0.3 m jump in one frame).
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
    let own = (bend.dot(facing) / KNEE_FORWARD).clamp(0.0, 1.0);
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

/// Most the foot lock's correction of an ankle changes in a frame (m).
const LOCK_STEP: f32 = 0.015;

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

/// Pins planted feet: within every run of frames where a foot point (ankle, else ball of the foot)
/// is planted, it stays at the run's mean floor position while the lower of ankle and ball touches the floor; the ankle goal follows it (moved by the ankle-ball
/// offset of the frame when the ball is the pinned point), easing in and out over `blend` frames; the
/// ankle's correction changes by at most [`LOCK_STEP`] a frame.
pub fn lock_feet(skel: &Skeleton, poses: &mut [Pose], tracks: &FootTracks, blend: usize) {
    lock_feet_until(skel, poses, tracks, blend, false);
}

/// [`lock_feet`]; with `released`, every correction has eased back to nothing by the last frame, for
/// a span that hands over to frames the lock does not touch (a correction left in force there
/// popped the foot by up to 0.25 m on the next frame).
pub fn lock_feet_until(skel: &Skeleton, poses: &mut [Pose], tracks: &FootTracks, blend: usize, released: bool) {
    let n = poses.len();
    for (side, left) in [(0usize, true), (1, false)] {
        let (ankle_k, ball_k) = (2 * side, 2 * side + 1);
        // Per frame: the ankle goal and its weight.
        let mut goals: Vec<Option<(Vec3, f32)>> = vec![None; n];
        for k in [ball_k, ankle_k] {
            for run in runs((0..n).map(|t| tracks.planted(t, k))) {
                let pin = tracks.points[run.clone()].iter().map(|p| p[k]).sum::<Vec3>() / run.len() as f32;
                let (from, to) = (run.start.saturating_sub(blend), (run.end + blend).min(n));
                for t in from..to {
                    let w = if t < run.start {
                        (t + 1 - from) as f32 / (blend + 1) as f32
                    } else if t >= run.end {
                        (to - t) as f32 / (blend + 1) as f32
                    } else {
                        1.0
                    };
                    let ankle = tracks.points[t][ankle_k];
                    // Horizontally the pinned point stays put; vertically the lower of ankle and ball
                    // touches the floor (the foot's orientation is kept, so a rolling foot rolls).
                    let height = |q: usize| tracks.points[t][q].y - tracks.planted_height[q];
                    let mut shift = pin - tracks.points[t][k];
                    shift.y = -height(ankle_k).min(height(ball_k));
                    let goal = ankle + shift * w;
                    // The ankle's own pin (written last) wins where both are planted.
                    if goals[t].is_none_or(|(_, old)| k == ankle_k && w >= old || w > old) {
                        goals[t] = Some((goal, w));
                    }
                }
            }
        }
        // The correction of the ankle may change by at most LOCK_STEP a frame: a pin taken over by the
        // next (or released) moves the foot over a few frames instead of in one.
        let mut correction = Vec3::ZERO;
        for (t, goal) in goals.into_iter().enumerate() {
            let ankle = tracks.points[t][ankle_k];
            let wanted = goal.map_or(Vec3::ZERO, |(g, _)| g - ankle);
            correction += (wanted - correction).clamp_length_max(LOCK_STEP);
            if released {
                correction = correction.clamp_length_max((n - 1 - t) as f32 * LOCK_STEP);
            }
            if correction.length_squared() > 1e-10 {
                reach_ankle(skel, &mut poses[t], left, ankle + correction);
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

    #[test]
    fn a_released_lock_hands_the_last_frame_over_untouched_and_eases_there() {
        let (skel, input) = creeping();
        let tracks = feet::on_floor(&skel, &input, 0.0);
        let ankle = |p: &Pose| skel.joint_positions(p)[Joint::LeftFoot as usize];
        let mut held = input.clone();
        lock_feet(&skel, &mut held, &tracks, 3);
        let last = input.len() - 1;
        assert!(ankle(&held[last]).distance(ankle(&input[last])) > 0.03, "the plain lock still pins the last frame");
        let mut released = input.clone();
        lock_feet_until(&skel, &mut released, &tracks, 3, true);
        assert!(ankle(&released[last]).distance(ankle(&input[last])) < 1e-4, "the released lock leaves the last frame");
        assert!(ankle(&released[5]).distance(ankle(&input[5])) > 0.03, "and pins the frames before");
        for w in released.windows(2) {
            let step = ankle(&w[1]).distance(ankle(&w[0]));
            assert!(step < 0.004 + 2.0 * LOCK_STEP, "the ankle moves {step} m in a frame");
        }
    }
}
