//! Soles on or above the floor. The foot locks pin the ankle and ball *joints* at their rest heights,
//! but a pitched foot (heel strike, push-off) swings the heel or the toe tips of the mesh below
//! them: measured on the default scene's programs, the lowest vertex of a walking body was a median
//! 1.0 cm under the floor, and those sole vertices were 60 % of the motion's penetration. This pass
//! measures the skinned sole and lifts the ankle by what is missing (two-bone IK, the foot's
//! orientation kept, the knee bending as [`ik::knee_pole`] says); it only ever lifts, so a foot
//! already off the floor is untouched.

use glam::Vec3;

use crate::body::{BodyModel, Joint, Pose, skin_vertex};
use crate::motion::ik;

/// Height the lowest sole vertex keeps over the floor (m): a sole exactly at the floor's level is
/// inside it by rounding half the time.
pub const SOLE_CLEARANCE: f32 = 0.003;

/// Rest-pose height under which a foot vertex belongs to the sole (m; the rest sole is at 0).
const SOLE_BAND: f32 = 0.025;

/// The sole vertices of the left and the right foot: those whose heaviest joint is that side's foot
/// or toe and that lie in the rest pose's bottom [`SOLE_BAND`].
pub fn sole_vertices(model: &BodyModel) -> [Vec<usize>; 2] {
    let rest_floor = model.positions.iter().map(|p| p[1]).fold(f32::INFINITY, f32::min);
    let sides = [[Joint::LeftFoot, Joint::LeftToeBase], [Joint::RightFoot, Joint::RightToeBase]];
    sides.map(|joints| {
        (0..model.positions.len())
            .filter(|&v| {
                let (j, w) = (model.joints[v], model.weights[v]);
                let heaviest = (0..4).max_by(|&a, &b| w[a].total_cmp(&w[b])).map_or(u32::MAX, |k| j[k]);
                joints.iter().any(|&k| k as u32 == heaviest) && model.positions[v][1] < rest_floor + SOLE_BAND
            })
            .collect()
    })
}

/// Most a foot's lift changes in a frame (m): a sole found deep in the floor for a frame or two
/// (a pitched swing foot) is lifted over a few frames around them instead of popping out.
const LIFT_STEP: f32 = 0.015;

/// Lifts each foot of every pose whose lowest sole vertex is below `floor` + [`SOLE_CLEARANCE`],
/// by at least what is missing and changing by at most [`LIFT_STEP`] a frame.
pub fn lift_soles(model: &BodyModel, poses: &mut [Pose], floor: f32) {
    let soles = sole_vertices(model);
    let skel = &model.skeleton;
    let missing = |pose: &Pose| -> [f32; 2] {
        let skin = skel.skin_matrices(pose);
        [0, 1].map(|side| {
            let lowest = soles[side].iter().map(|&v| skin_vertex(model, v, &skin).0.y).fold(f32::INFINITY, f32::min);
            if lowest.is_finite() { (floor + SOLE_CLEARANCE - lowest).max(0.0) } else { 0.0 }
        })
    };
    let mut lift = crate::par::map(poses, missing);
    // The envelope: at least the lift each frame needs, sloping at LIFT_STEP away from it.
    for t in 1..lift.len() {
        for side in 0..2 {
            lift[t][side] = lift[t][side].max(lift[t - 1][side] - LIFT_STEP);
        }
    }
    for t in (0..lift.len().saturating_sub(1)).rev() {
        for side in 0..2 {
            lift[t][side] = lift[t][side].max(lift[t + 1][side] - LIFT_STEP);
        }
    }
    let lifted = crate::par::map_range(poses.len(), |t| {
        let mut pose = poses[t].clone();
        raise_ankles(skel, &mut pose, lift[t]);
        // The knee's bend moves the few sole vertices the shin also weighs: what is still missing.
        let rest = missing(&pose);
        raise_ankles(skel, &mut pose, rest);
        pose
    });
    poses.clone_from_slice(&lifted);
}

fn raise_ankles(skel: &crate::body::Skeleton, pose: &mut Pose, by: [f32; 2]) {
    for (side, ankle) in [(0usize, Joint::LeftFoot), (1, Joint::RightFoot)] {
        if by[side] > 1e-4 {
            let at = skel.joint_positions(pose)[ankle as usize];
            let pole = ik::knee_pole(skel, pose, side == 0);
            ik::reach_ankle_towards(skel, pose, side == 0, at + Vec3::Y * by[side], Some(pole));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_sole_is_a_patch_under_its_own_foot() {
        let model = BodyModel::canonical();
        let rest = model.skeleton.rest_positions();
        let ankles = [rest[Joint::LeftFoot as usize], rest[Joint::RightFoot as usize]];
        for side in 0..2 {
            let sole = &sole_vertices(model)[side];
            assert!(sole.len() >= 20, "side {side}: {} sole vertices", sole.len());
            for &v in sole {
                let p = Vec3::from(model.positions[v]);
                let (own, other) = (p.distance(ankles[side]), p.distance(ankles[1 - side]));
                assert!(own < 0.25 && own < other, "side {side}: vertex {v} at {p} is not under its ankle");
            }
        }
    }

    #[test]
    fn a_pitched_foot_is_lifted_out_of_the_floor_and_a_raised_one_is_left() {
        let model = BodyModel::canonical();
        let soles = sole_vertices(model);
        let lowest = |p: &Pose, side: usize| {
            let skin = model.skeleton.skin_matrices(p);
            soles[side].iter().map(|&v| skin_vertex(model, v, &skin).0.y).fold(f32::INFINITY, f32::min)
        };
        // Heel strike: the left foot pitched toe-up by 20 degrees about its ankle pushes the heel down.
        let mut pose = Pose::rest(&model.skeleton);
        let foot = Joint::LeftFoot as usize;
        pose.rotations[foot] = glam::Quat::from_rotation_x(-20f32.to_radians()) * pose.rotations[foot];
        let mut raised = Pose::rest(&model.skeleton);
        raised.root.y += 0.2;
        assert!(lowest(&pose, 0) < -0.005, "the pitched heel should be under the floor: {}", lowest(&pose, 0));
        let mut poses = vec![pose, raised.clone(), raised.clone(), raised.clone()];
        lift_soles(model, &mut poses, 0.0);
        for side in 0..2 {
            let low = lowest(&poses[0], side);
            assert!((SOLE_CLEARANCE - 1e-3..SOLE_CLEARANCE + 0.003).contains(&low), "side {side}: sole at {low}");
        }
        assert_eq!(poses[3], raised, "a foot off the floor is not touched");
    }

    #[test]
    fn a_foot_deep_in_the_floor_for_one_frame_is_lifted_over_several() {
        let model = BodyModel::canonical();
        let skel = &model.skeleton;
        let standing = Pose::rest(skel);
        let mut sunk = standing.clone();
        sunk.root.y -= 0.08;
        let mut poses = vec![standing.clone(); 21];
        poses[10] = sunk;
        lift_soles(model, &mut poses, 0.0);
        let ankle = |p: &Pose| skel.joint_positions(p)[Joint::LeftFoot as usize].y - p.root.y;
        let lifts: Vec<f32> = poses.iter().map(|p| ankle(p) - ankle(&standing)).collect();
        assert!(lifts[10] > 0.075, "the sunk frame's foot is lifted out: {lifts:?}");
        for w in lifts.windows(2) {
            assert!((w[1] - w[0]).abs() < LIFT_STEP + 2e-3, "the lift changes by at most a step a frame: {lifts:?}");
        }
        let knee = |p: &Pose| skel.joint_positions(p)[Joint::LeftLeg as usize] - p.root;
        assert!(knee(&poses[10]).z > knee(&standing).z + 0.05, "the straight knee bends forward: {}", knee(&poses[10]));
    }
}
