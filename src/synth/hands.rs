//! Hands out of the furniture. The post-optimisation moves the body rigidly, so a hand that swings
//! into a bed's side or a sofa's arm while the body stands beside it stays there: measured on the
//! stripped bedroom's programs, hands were two thirds of the penetration left after it, standing,
//! arriving and lying down (median 1.9 cm deep). This pass measures the skinned hand against the
//! scene's SDF and moves the wrist out along the SDF's gradient by what is missing (two-bone IK on the
//! arm, the elbow keeping its bend, the hand its orientation); like the soles, the move changes by at
//! most [`MOVE_STEP`] a frame, so a hand that touches for a frame or two is eased out, not popped.

use glam::Vec3;

use crate::body::{BodyModel, Joint, Pose, Skeleton, skin_vertex};
use crate::motion::ik;
use crate::scene::SdfGrid;

/// Distance the deepest hand vertex keeps from the scene's surface (m).
pub const HAND_CLEARANCE: f32 = 0.004;

/// Most a hand's move changes in a frame (m).
const MOVE_STEP: f32 = 0.015;

const ARMS: [[Joint; 3]; 2] =
    [[Joint::LeftArm, Joint::LeftForeArm, Joint::LeftHand], [Joint::RightArm, Joint::RightForeArm, Joint::RightHand]];

/// The vertices of the left and the right hand: those whose heaviest joint is the wrist or one of
/// its descendants (the fingers and the thumb).
pub fn hand_vertices(model: &BodyModel) -> [Vec<usize>; 2] {
    let skel = &model.skeleton;
    let under = |mut j: usize, wrist: Joint| loop {
        if j == wrist as usize {
            return true;
        }
        match skel.parents[j] {
            Some(p) => j = p,
            None => return false,
        }
    };
    ARMS.map(|arm| {
        (0..model.positions.len())
            .filter(|&v| {
                let (j, w) = (model.joints[v], model.weights[v]);
                let heaviest = (0..4).max_by(|&a, &b| w[a].total_cmp(&w[b])).map_or(0, |k| j[k] as usize);
                under(heaviest, arm[2])
            })
            .collect()
    })
}

/// Per side, the move that takes the hand's deepest vertex [`HAND_CLEARANCE`] out of the scene (zero
/// when it is clear), along the mean SDF gradient of the vertices inside: deep in a wall the field is
/// flat (it is kept to a band around the surfaces), so the deepest vertex's own gradient is zero
/// there and only those near the surface say which way is out. Where that way points away from the
/// shoulder ([`BEYOND`]), the hand is past the middle of a slab it came into from the body's side
/// ([`out_towards_shoulder`]).
fn needed(model: &BodyModel, sdf: &SdfGrid, hands: &[Vec<usize>; 2], pose: &Pose) -> [Vec3; 2] {
    let skel = &model.skeleton;
    let skin = skel.skin_matrices(pose);
    let joints = skel.joint_positions(pose);
    [0, 1].map(|side| {
        let (mut deepest, mut at, mut out) = (f32::INFINITY, Vec3::ZERO, Vec3::ZERO);
        for &v in &hands[side] {
            let p = skin_vertex(model, v, &skin).0;
            let d = sdf.sample(p);
            if d < HAND_CLEARANCE {
                if d < deepest {
                    (deepest, at) = (d, p);
                }
                out += sdf.gradient(p);
            }
        }
        if deepest >= HAND_CLEARANCE {
            return Vec3::ZERO;
        }
        let out = out.normalize_or_zero();
        let arm = ARMS[side];
        let to_shoulder = (joints[arm[0] as usize] - joints[arm[2] as usize]).normalize_or_zero();
        if out.dot(to_shoulder) < -BEYOND
            && let Some(back) = out_towards_shoulder(sdf, at, -out)
        {
            return back;
        }
        out * (HAND_CLEARANCE - deepest)
    })
}

/// Cosine between the way out and the wrist-to-shoulder direction under which the hand is taken to
/// be past a slab's middle. A hand pushing on a mattress to get up from lying sank 11 cm into it,
/// under its middle for a frame or two: the gradient there pointed down, the next frame up, and the
/// hand jumped 0.2 m between the two ways out.
const BEYOND: f32 = 0.5;

/// Farthest the hand is taken back through a slab (m).
const MAX_THROUGH: f32 = 0.4;

/// The move along `way` (towards the shoulder) that takes `deepest` [`HAND_CLEARANCE`] out, marched
/// in centimetres; `None` when the slab is thicker than [`MAX_THROUGH`].
fn out_towards_shoulder(sdf: &SdfGrid, deepest: Vec3, way: Vec3) -> Option<Vec3> {
    (1..=(MAX_THROUGH * 100.0) as usize)
        .map(|cm| way * (cm as f32 * 0.01))
        .find(|m| sdf.sample(deepest + *m) >= HAND_CLEARANCE)
}

/// The envelope of `need` (per frame a move): at least each frame's own move, its length falling by
/// [`MOVE_STEP`] a frame away from it, in the direction of the frame it comes from.
fn envelope(need: &[[Vec3; 2]]) -> Vec<[Vec3; 2]> {
    let mut out = need.to_vec();
    let pass = |out: &mut Vec<[Vec3; 2]>, order: &mut dyn Iterator<Item = (usize, usize)>| {
        for (from, to) in order {
            for side in 0..2 {
                let carried = out[from][side];
                let length = carried.length() - MOVE_STEP;
                if length > out[to][side].length() {
                    out[to][side] = carried.normalize_or_zero() * length;
                }
            }
        }
    };
    let n = out.len();
    pass(&mut out, &mut (1..n).map(|t| (t - 1, t)));
    pass(&mut out, &mut (0..n.saturating_sub(1)).rev().map(|t| (t + 1, t)));
    out
}

/// Frames either side over which the moves are averaged: the mean gradient can turn from one frame
/// to the next at a corner, and unsmoothed a hand jumped 0.29 m in a frame.
const SMOOTH: usize = 3;

/// `moves` averaged over [`SMOOTH`] frames either side in direction, each as long as before or longer.
fn smoothed(moves: &[[Vec3; 2]]) -> Vec<[Vec3; 2]> {
    (0..moves.len())
        .map(|t| {
            let w = &moves[t.saturating_sub(SMOOTH)..(t + SMOOTH + 1).min(moves.len())];
            [0, 1].map(|side| {
                let mean = w.iter().map(|m| m[side]).sum::<Vec3>() / w.len() as f32;
                mean.normalize_or_zero() * mean.length().max(moves[t][side].length())
            })
        })
        .collect()
}

/// How far off the shoulder-wrist line (m) an elbow must be for its own bend to be kept.
const ELBOW_BENT: f32 = 0.05;

/// The side the elbow goes to: its own bend where the arm is bent, back and down where it hangs
/// nearly straight (its own bend plane is noise there, and followed it flipped the elbow).
fn elbow_pole(skel: &Skeleton, pose: &Pose, arm: [Joint; 3]) -> Vec3 {
    let j = skel.joint_positions(pose);
    let (shoulder, elbow, wrist) = (j[arm[0] as usize], j[arm[1] as usize], j[arm[2] as usize]);
    let line = (wrist - shoulder).normalize_or_zero();
    let bend = (elbow - shoulder) - line * (elbow - shoulder).dot(line);
    let h = pose.heading();
    let hanging = -Vec3::new(h.sin(), 0.0, h.cos()) - Vec3::Y * 0.3;
    let own = (bend.length() / ELBOW_BENT).clamp(0.0, 1.0);
    (bend.normalize_or_zero() * own + hanging.normalize() * (1.0 - own)).normalize_or(hanging.normalize())
}

fn move_wrists(skel: &Skeleton, pose: &mut Pose, by: [Vec3; 2]) {
    for (arm, by) in ARMS.iter().zip(by) {
        if by.length_squared() > 1e-8 {
            let wrist = skel.joint_positions(pose)[arm[2] as usize];
            let pole = elbow_pole(skel, pose, *arm);
            ik::reach_towards(skel, pose, *arm, wrist + by, Some(pole));
        }
    }
}

/// Rounds of [`hands_out`]: the SDF is not flat at a corner and the fingers turn with the arm, so one
/// move along the gradient leaves some of a hand inside.
const ROUNDS: usize = 3;

/// Moves each hand of every pose out of the scene ([`needed`], eased by [`envelope`] and
/// [`smoothed`]), in [`ROUNDS`].
pub fn hands_out(model: &BodyModel, sdf: &SdfGrid, poses: &mut [Pose]) {
    let hands = hand_vertices(model);
    for _ in 0..ROUNDS {
        let need = crate::par::map(poses, |p| needed(model, sdf, &hands, p));
        if need.iter().all(|n| n.iter().all(|v| *v == Vec3::ZERO)) {
            return;
        }
        let moves = smoothed(&envelope(&need));
        let moved = crate::par::map_range(poses.len(), |t| {
            let mut pose = poses[t].clone();
            move_wrists(&model.skeleton, &mut pose, moves[t]);
            pose
        });
        poses.clone_from_slice(&moved);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::derive::Support;

    #[test]
    fn each_hand_is_its_own_wrist_and_fingers() {
        let model = BodyModel::canonical();
        let rest = model.skeleton.rest_positions();
        for (side, arm) in ARMS.iter().enumerate() {
            let hand = &hand_vertices(model)[side];
            assert!(hand.len() >= 30, "side {side}: {} hand vertices", hand.len());
            let wrist = rest[arm[2] as usize];
            for &v in hand {
                let p = Vec3::from(model.positions[v]);
                assert!(p.distance(wrist) < 0.25, "side {side}: vertex {v} at {p} is far from the wrist {wrist}");
            }
        }
    }

    /// The body, its hand vertices, the rest pose (arms hanging) and its left wrist.
    fn hanging() -> (&'static BodyModel, [Vec<usize>; 2], Pose, Vec3) {
        let model = BodyModel::canonical();
        let rest = Pose::rest(&model.skeleton);
        let wrist = model.skeleton.joint_positions(&rest)[Joint::LeftHand as usize];
        (model, hand_vertices(model), rest, wrist)
    }

    #[test]
    fn a_hand_in_a_block_is_eased_out_and_a_free_one_is_left() {
        let (model, hands, rest, wrist) = hanging();
        let skel = &model.skeleton;
        // A block whose top face is 3 cm over the left wrist: the hanging hand is inside it.
        let block = Support { min: wrist - Vec3::new(0.3, 0.5, 0.3), max: wrist + Vec3::new(0.3, 0.03, 0.3) }.sdf();
        let depth = |p: &Pose, side: usize| {
            let skin = skel.skin_matrices(p);
            hands[side].iter().map(|&v| block.sample(skin_vertex(model, v, &skin).0)).fold(f32::INFINITY, f32::min)
        };
        assert!(depth(&rest, 0) < -0.02, "the hand starts inside: {}", depth(&rest, 0));
        let free = depth(&rest, 1);
        assert!(free > 0.05, "the right hand is clear of it: {free}");
        let mut poses = vec![rest.clone(); 20];
        hands_out(model, &block, &mut poses);
        for p in &poses {
            assert!(depth(p, 0) > 0.0, "the left hand is out: {}", depth(p, 0));
            let right = skel.joint_positions(p)[Joint::RightHand as usize];
            assert!(right.distance(skel.joint_positions(&rest)[Joint::RightHand as usize]) < 1e-5);
        }
        // Inside for one frame only: the frames around it move less the farther they are.
        let mut poses = vec![rest.clone(); 21];
        poses.iter_mut().enumerate().filter(|(t, _)| *t != 10).for_each(|(_, p)| p.root.y += 0.3);
        hands_out(model, &block, &mut poses);
        let moved: Vec<f32> = poses
            .iter()
            .map(|p| {
                let mut lifted = rest.clone();
                lifted.root = p.root;
                skel.joint_positions(p)[Joint::LeftHand as usize]
                    .distance(skel.joint_positions(&lifted)[Joint::LeftHand as usize])
            })
            .collect();
        assert!(depth(&poses[10], 0) > 0.0);
        assert!(moved.windows(2).all(|w| (w[1] - w[0]).abs() <= MOVE_STEP + 1e-3), "{moved:?}");
    }

    #[test]
    fn a_hand_past_the_middle_of_a_slab_goes_back_out_on_its_shoulders_side() {
        let (model, hands, rest, wrist) = hanging();
        let skel = &model.skeleton;
        // A 22 cm slab with the hanging hand mostly under its middle: the gradient points down.
        let (top, bottom) = (wrist.y + 0.12, wrist.y - 0.10);
        let slab = Support {
            min: Vec3::new(wrist.x - 0.3, bottom, wrist.z - 0.3),
            max: Vec3::new(wrist.x + 0.3, top, wrist.z + 0.3),
        }
        .sdf();
        let out = needed(model, &slab, &hands, &rest)[0];
        assert!(out.y > 0.1, "taken up, towards the shoulder: {out}");
        let mut poses = vec![rest.clone(); 10];
        hands_out(model, &slab, &mut poses);
        for p in &poses {
            let skin = skel.skin_matrices(p);
            let lowest = hands[0].iter().map(|&v| skin_vertex(model, v, &skin).0.y).fold(f32::INFINITY, f32::min);
            assert!(lowest > top, "the left hand is on the slab, not under it: lowest {lowest}, top {top}");
        }
    }
}
