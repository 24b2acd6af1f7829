//! A seated body bent forward under what is over its seat: a bunk's top bed over the lower one, a
//! shelf over a bench. People sitting there duck; a body sat upright had its head in the bed above.

use glam::{Quat, Vec3};

use crate::body::{Joint, Pose, Skeleton};
use crate::eval::judge;
use crate::scene::SceneAnalysis;
use crate::synth::limbs;

/// The spine's joints the bend is spread over, base first, with their shares of it: the back
/// curves and the head bows, as people duck, where one hinge at the lower back looked folded.
const SPINE: [(Joint, f32); 5] =
    [(Joint::LowerBack, 0.35), (Joint::Spine, 0.25), (Joint::Spine1, 0.2), (Joint::Neck, 0.1), (Joint::Neck1, 0.1)];

/// Most a sitting body ducks (rad, 60 degrees).
const MAX_DUCK: f32 = 1.05;

/// Step of the search for the least duck (rad, 5 degrees).
const DUCK_STEP: f32 = 0.087;

/// Room kept between the top of the head and what is over the seat (m).
const HEAD_CLEARANCE: f32 = 0.04;

/// Least free height over a seat to duck under (m). Under less, a bent body does not fit either (a
/// chair pushed in under a table's top), and ducking only folds it into the table.
const MIN_DUCK_ROOM: f32 = 0.5;

/// How high (world y) the top of a head may be on a seat at `height` with `free_above` over it
/// ([`crate::scene::affordance::SupportSurface::free_above`]), with [`HEAD_CLEARANCE`]; `None` where too little room is left
/// to duck.
pub fn ceiling(height: f32, free_above: f32) -> Option<f32> {
    (free_above >= MIN_DUCK_ROOM).then_some(height + free_above - HEAD_CLEARANCE)
}

/// `pose` bent forward by `angle` (rad) about the horizontal axis across the way it faces, spread
/// over the spine ([`SPINE`]).
pub fn bend_forward(skel: &Skeleton, pose: &mut Pose, angle: f32) {
    let axis = Vec3::Y.cross(limbs::forward(pose.facing())).normalize_or_zero();
    for (joint, share) in SPINE {
        let world = skel.world_transforms(pose);
        let rot = |j: usize| Quat::from_mat3a(&world[j].matrix3);
        let j = joint as usize;
        let parent = skel.parents[j].map(rot).unwrap_or(Quat::IDENTITY);
        pose.rotations[j] = (parent.inverse() * Quat::from_axis_angle(axis, share * angle) * rot(j)).normalize();
    }
}

/// Bends `pose` forward by the least duck (in [`DUCK_STEP`]s, up to [`MAX_DUCK`]) after which `clear`
/// holds, and returns it: 0 with `pose` as it was where it holds already, [`MAX_DUCK`] where it
/// never does.
fn least_duck(skel: &Skeleton, pose: &mut Pose, clear: impl Fn(&Pose) -> bool) -> f32 {
    if clear(pose) {
        return 0.0;
    }
    let upright = pose.clone();
    let steps = (MAX_DUCK / DUCK_STEP).round() as usize;
    let mut angle = 0.0;
    for k in 1..=steps {
        angle = k as f32 * DUCK_STEP;
        *pose = upright.clone();
        bend_forward(skel, pose, angle);
        if clear(pose) {
            break;
        }
    }
    angle
}

/// `pose` ducked the least that brings the top of its head ([`judge::head_bone`]) down to `ceiling`
/// (world y); unchanged where it is already under it.
pub fn duck_under(skel: &Skeleton, pose: &mut Pose, ceiling: f32) {
    least_duck(skel, pose, |p| judge::head_bone(skel, p).1.y <= ceiling);
}

/// Whether the head of `pose` keeps [`HEAD_CLEARANCE`] under anything over it: its bone
/// ([`judge::head_bone`]), lengthened by the clearance, meets no underside of the scene.
fn head_clear(analysis: &SceneAnalysis, skel: &Skeleton, pose: &Pose) -> bool {
    let (neck, top) = judge::head_bone(skel, pose);
    let d = top - neck;
    let reach = d.length() + HEAD_CLEARANCE;
    // The hit's normal faces the neck: down, for the underside of what is over the head.
    analysis.bvh.ray_cast(neck, d, reach).is_none_or(|hit| hit.normal.y > -0.5)
}

/// Least torso tilt from horizontal (rad, 45 degrees) of a body that ducks: a lying body's head on
/// a pillow is not under anything.
const UPRIGHT: f32 = std::f32::consts::FRAC_PI_4;

/// Frames a duck is eased in and out over (0.4 s at 30 fps): a head bowed in one frame jerks.
const EASE_FRAMES: usize = 12;

/// `pose` ducked the least that keeps its head clear of what is over it ([`head_clear`]), where it
/// is upright enough to duck ([`UPRIGHT`]); returns the duck (rad).
pub fn duck_clear(analysis: &SceneAnalysis, skel: &Skeleton, pose: &mut Pose) -> f32 {
    if judge::torso_tilt(skel, pose) < UPRIGHT {
        return 0.0;
    }
    least_duck(skel, pose, |q| head_clear(analysis, skel, q))
}

/// `poses[from..]` ducked where their heads would meet what is over them ([`duck_clear`]): the sit
/// down onto a bunk's lower bed, the getting up from it. Each frame's least duck is eased in and out
/// over [`EASE_FRAMES`] either side, within `poses[from..]`, so that frames already shown stay as
/// they were.
pub fn duck_frames(analysis: &SceneAnalysis, skel: &Skeleton, poses: &mut [Pose], from: usize) {
    let from = from.min(poses.len());
    let need: Vec<f32> = poses[from..].iter().map(|p| duck_clear(analysis, skel, &mut p.clone())).collect();
    if need.iter().all(|&n| n == 0.0) {
        return;
    }
    let slope = MAX_DUCK / EASE_FRAMES as f32;
    for (t, pose) in poses[from..].iter_mut().enumerate() {
        // Only frames within the ease can reach this one.
        let near = t.saturating_sub(EASE_FRAMES)..(t + EASE_FRAMES + 1).min(need.len());
        let eased = near.map(|k| need[k] - slope * k.abs_diff(t) as f32).fold(0.0, f32::max);
        if eased > 0.0 {
            bend_forward(skel, pose, eased);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::limbs::tests::seated;

    #[test]
    fn a_body_seated_under_a_low_bed_ducks_only_as_far_as_it_must() {
        let skel = Skeleton::canonical();
        let upright = seated(skel, 0.5);
        let head = |p: &Pose| judge::head_bone(skel, p).1;
        let standing_top = head(&upright);
        let ceiling = standing_top.y - 0.2;
        let mut ducked = upright.clone();
        duck_under(skel, &mut ducked, ceiling);
        let top = head(&ducked);
        assert!(top.y <= ceiling, "the head {top} under {ceiling}");
        assert!(top.y > ceiling - 0.06, "no deeper than a step of the search: {top} under {ceiling}");
        // Forward, the way the body faces, and the hips and legs where they were.
        let ahead = limbs::forward(upright.facing());
        assert!((top - standing_top).dot(ahead) > 0.1, "the head moved forward: {standing_top} -> {top}");
        let (a, b) = (skel.joint_positions(&upright), skel.joint_positions(&ducked));
        for j in [Joint::Hips, Joint::LeftLeg, Joint::RightFoot] {
            assert!(a[j as usize].distance(b[j as usize]) < 1e-5, "{j:?} stays");
        }
        let mut clear = upright.clone();
        duck_under(skel, &mut clear, standing_top.y + 0.01);
        assert_eq!(clear, upright, "nothing low overhead: upright");
    }

    #[test]
    fn a_body_rising_under_a_table_edge_ducks_out_from_under_it_smoothly() {
        let skel = Skeleton::canonical();
        let a = limbs::tests::default_analysis();
        let table = a.objects.iter().find(|o| o.name == "table_1").unwrap();
        let (b, c) = (table.bounds, table.bounds.center());
        // Facing out of the table's +x side, the neck 15 cm in under its top, rising 0.5 m in 30 frames.
        let mut rest = Pose::rest(skel);
        rest = rest.with_heading(rest.heading() + std::f32::consts::FRAC_PI_2 - rest.facing());
        let neck = judge::head_bone(skel, &rest).0;
        let mut poses: Vec<Pose> = (0..30)
            .map(|f| {
                let mut p = rest.clone();
                p.root += Vec3::new(b.max.x - 0.15, b.max.y - 0.6 + f as f32 * 0.5 / 29.0, c.z) - neck;
                p
            })
            .collect();
        assert!(poses.iter().any(|p| !head_clear(&a, skel, p)), "the head rises into the table");
        let shown = poses[0].clone();
        duck_frames(&a, skel, &mut poses, 1);
        assert_eq!(poses[0], shown, "a frame before `from` stays");
        for (f, p) in poses.iter().enumerate() {
            assert!(head_clear(&a, skel, p), "frame {f}: the head under the table");
        }
        let heads: Vec<Vec3> = poses.iter().map(|p| judge::head_bone(skel, p).1).collect();
        for w in heads.windows(2).skip(1) {
            // The rise alone moves the head 1.7 cm a frame; the duck eased in adds at most a step's bow.
            assert!(w[0].distance(w[1]) < 0.1, "the head jumps {} m: {} -> {}", w[0].distance(w[1]), w[0], w[1]);
        }
    }

    #[test]
    fn a_seat_with_little_room_over_it_is_not_ducked_under() {
        assert_eq!(ceiling(0.4, 0.7), Some(0.4 + 0.7 - HEAD_CLEARANCE), "a bunk's lower bed");
        assert_eq!(ceiling(0.45, 0.2), None, "a chair pushed in under a table");
    }
}
