//! The planner's body for a user's rig: the canonical 31-joint skeleton with the rig's bone lengths
//! and the rig's own mesh, in the canonical conventions (metres, Y up, facing +Z, feet on y = 0,
//! world-aligned rest frames at the canonical rest pose).
//!
//! The rig is first posed into the canonical rest pose: walking its joints parents first, each
//! mapped joint turns so that its bone points where the canonical bone points at rest (its twist
//! kept). The rig's joints then sit where the fitted skeleton's are, so the same pose drives both
//! alike ([`super::drive`]); its mesh, skinned into that pose, is the fitted body's rest mesh, bound
//! to the canonical joint that drives each rig joint.

use glam::{Mat4, Quat, Vec3};

use super::mapping::{JointMap, forward};
use super::rig::Rig;
use crate::body::{BodyModel, JOINT_COUNT, JOINT_PARENTS, Joint, Skeleton};

/// Where each mapped canonical joint's bone points: the next joints along its chain, the first of
/// them the rig has.
fn aim_chain(c: Joint) -> &'static [Joint] {
    use Joint as J;
    match c {
        J::Hips => &[J::LowerBack, J::Spine, J::Spine1, J::Neck, J::Head],
        J::LowerBack => &[J::Spine, J::Spine1, J::Neck, J::Head],
        J::Spine => &[J::Spine1, J::Neck, J::Head],
        J::Spine1 => &[J::Neck, J::Neck1, J::Head],
        J::Neck => &[J::Neck1, J::Head],
        J::Neck1 => &[J::Head],
        J::LHipJoint => &[J::LeftUpLeg],
        J::RHipJoint => &[J::RightUpLeg],
        J::LeftUpLeg => &[J::LeftLeg],
        J::RightUpLeg => &[J::RightLeg],
        J::LeftLeg => &[J::LeftFoot],
        J::RightLeg => &[J::RightFoot],
        J::LeftFoot => &[J::LeftToeBase],
        J::RightFoot => &[J::RightToeBase],
        J::LeftShoulder => &[J::LeftArm],
        J::RightShoulder => &[J::RightArm],
        J::LeftArm => &[J::LeftForeArm],
        J::RightArm => &[J::RightForeArm],
        J::LeftForeArm => &[J::LeftHand],
        J::RightForeArm => &[J::RightHand],
        J::LeftHand => &[J::LeftFingerBase, J::LeftHandFinger1],
        J::RightHand => &[J::RightFingerBase, J::RightHandFinger1],
        J::LeftFingerBase => &[J::LeftHandFinger1],
        J::RightFingerBase => &[J::RightHandFinger1],
        _ => &[],
    }
}

/// The rig in the canonical frame and posed into the canonical rest pose.
pub struct Fitted {
    pub body: BodyModel,
    /// Per rig joint, the canonical joint whose rotation it follows.
    pub driver: Vec<usize>,
    /// Per rig joint, its rest world rotation and position in the canonical frame (the file's rest).
    pub rest_rotation: Vec<Quat>,
    pub rest_position: Vec<Vec3>,
    /// Per rig joint, its world rotation and position in the canonical rest pose.
    pub posed_rotation: Vec<Quat>,
    pub posed_position: Vec<Vec3>,
    /// The rig's rest mesh in the canonical frame.
    pub rest_mesh: Vec<Vec3>,
    pub rest_normals: Vec<Vec3>,
}

pub fn fit(rig: &Rig, map: &JointMap) -> Fitted {
    let canon = Skeleton::canonical();
    let canon_rest = canon.rest_positions();
    let hips = map.get(Joint::Hips).expect("checked mapping");

    // The canonical frame: facing +Z, the pelvis over the origin, the lowest vertex on y = 0.
    let fwd = forward(rig, map).unwrap_or(Vec3::Z);
    let turn = Quat::from_rotation_y(-fwd.x.atan2(fwd.z));
    let floor = rig.positions.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
    let pelvis = turn * rig.rest_position(hips);
    let frame = Mat4::from_translation(Vec3::new(-pelvis.x, -floor, -pelvis.z)) * Mat4::from_quat(turn);

    let n = rig.joints.len();
    let rest_position: Vec<Vec3> = (0..n).map(|j| frame.transform_point3(rig.rest_position(j))).collect();
    let rest_rotation: Vec<Quat> = (0..n).map(|j| (turn * rig.rest_rotation(j)).normalize()).collect();
    let mapped_of = |j: usize| (0..JOINT_COUNT).find(|&c| map.rig_of[c] == Some(j));

    let mut posed_rotation = rest_rotation.clone();
    let mut posed_position = rest_position.clone();
    for j in 0..n {
        if let Some(p) = rig.joints[j].parent {
            let delta = posed_rotation[p] * rest_rotation[p].inverse();
            posed_position[j] = posed_position[p] + delta * (rest_position[j] - rest_position[p]);
            posed_rotation[j] = (delta * rest_rotation[j]).normalize();
        }
        let Some(c) = mapped_of(j) else { continue };
        let aim = aim_chain(Joint::ALL[c]).iter().find_map(|&t| Some((t, map.get(t)?)));
        if let Some((t, k)) = aim {
            let now = posed_rotation[j] * rest_rotation[j].inverse() * (rest_position[k] - rest_position[j]);
            let want = canon_rest[t as usize] - canon_rest[c];
            if now.length() > 1e-5 && want.length() > 1e-5 {
                let turn = Quat::from_rotation_arc(now.normalize(), want.normalize());
                posed_rotation[j] = (turn * posed_rotation[j]).normalize();
            }
        }
    }

    let driver: Vec<usize> = {
        let mut d = vec![Joint::Hips as usize; n];
        for j in 0..n {
            d[j] = match (mapped_of(j), rig.joints[j].parent) {
                (Some(c), _) => c,
                (None, Some(p)) => d[p],
                (None, None) => Joint::Hips as usize,
            };
        }
        d
    };

    let rest_mesh: Vec<Vec3> = rig.positions.iter().map(|&p| frame.transform_point3(p)).collect();
    let rest_normals: Vec<Vec3> = rig.normals.iter().map(|&v| turn * v).collect();
    // Rest (canonical frame) to the canonical rest pose, per rig joint.
    let to_pose: Vec<Mat4> = (0..n)
        .map(|j| {
            Mat4::from_translation(posed_position[j])
                * Mat4::from_quat(posed_rotation[j] * rest_rotation[j].inverse())
                * Mat4::from_translation(-rest_position[j])
        })
        .collect();
    let (positions, normals): (Vec<[f32; 3]>, Vec<[f32; 3]>) = (0..rest_mesh.len())
        .map(|v| {
            let (mut p, mut q) = (Vec3::ZERO, Vec3::ZERO);
            for (&j, &w) in rig.vertex_joints[v].iter().zip(&rig.weights[v]) {
                p += w * to_pose[j as usize].transform_point3(rest_mesh[v]);
                q += w * to_pose[j as usize].transform_vector3(rest_normals[v]);
            }
            (p.to_array(), q.normalize_or_zero().to_array())
        })
        .unzip();
    let (joints, weights) = rebind(rig, &driver);

    let skeleton = fitted_skeleton(map, &posed_position, &positions, &joints, &weights);
    let mut body = BodyModel {
        skeleton,
        positions,
        normals,
        joints,
        weights,
        indices: rig.indices.clone(),
        points: crate::body::BodyPoints { parts: Vec::new(), vertices: Vec::new(), labels: Vec::new() },
    };
    body.points = super::points::body_points(&body);
    Fitted { body, driver, rest_rotation, rest_position, posed_rotation, posed_position, rest_mesh, rest_normals }
}

/// Each vertex's rig joints replaced by their drivers, equal drivers merged, the heaviest four kept.
fn rebind(rig: &Rig, driver: &[usize]) -> (Vec<[u32; 4]>, Vec<[f32; 4]>) {
    rig.vertex_joints
        .iter()
        .zip(&rig.weights)
        .map(|(js, ws)| {
            let mut acc: Vec<(u32, f32)> = Vec::with_capacity(4);
            for (&j, &w) in js.iter().zip(ws).filter(|(_, w)| **w > 0.0) {
                let d = driver[j as usize] as u32;
                match acc.iter_mut().find(|(k, _)| *k == d) {
                    Some((_, sum)) => *sum += w,
                    None => acc.push((d, w)),
                }
            }
            acc.sort_by(|a, b| b.1.total_cmp(&a.1));
            let total: f32 = acc.iter().map(|(_, w)| w).sum::<f32>().max(1e-12);
            let (mut j4, mut w4) = ([0u32; 4], [0f32; 4]);
            for (k, (j, w)) in acc.into_iter().take(4).enumerate() {
                (j4[k], w4[k]) = (j, w / total);
            }
            (j4, w4)
        })
        .unzip()
}

/// The canonical skeleton at the rig's joints: a mapped joint where its rig joint is posed, an
/// unmapped one along the canonical offset scaled like the nearest mapped bone around it, the toes
/// at the ball of the rig's foot mesh, the head's end at the top of its mesh.
fn fitted_skeleton(
    map: &JointMap,
    posed: &[Vec3],
    mesh: &[[f32; 3]],
    joints: &[[u32; 4]],
    weights: &[[f32; 4]],
) -> Skeleton {
    let canon = Skeleton::canonical();
    let rest = canon.rest_positions();
    let mut pos = vec![Vec3::ZERO; JOINT_COUNT];
    let mut scale = vec![1.0f32; JOINT_COUNT];
    let overall = {
        let leg = |a: Joint, b: Joint| Some((posed[map.get(a)?] - posed[map.get(b)?]).length());
        let rig_leg =
            leg(Joint::LeftUpLeg, Joint::LeftLeg).zip(leg(Joint::LeftLeg, Joint::LeftFoot)).map(|(a, b)| a + b);
        rig_leg.map_or(1.0, |l| l / canon.leg_length().max(1e-3))
    };
    for c in 0..JOINT_COUNT {
        let parent = JOINT_PARENTS[c];
        if let Some(r) = map.rig_of[c] {
            pos[c] = posed[r];
            scale[c] = parent.map_or(overall, |p| {
                let (have, was) = ((pos[c] - pos[p]).length(), (rest[c] - rest[p]).length());
                if was > 1e-4 { have / was } else { scale[p] }
            });
            continue;
        }
        let Some(p) = parent else { continue };
        // Scaled like the segment to the next mapped joint down the chain, else like the parent.
        let next = aim_chain(Joint::ALL[c]).iter().find_map(|&t| Some((t as usize, map.get(t)?)));
        let s = match next {
            Some((t, r)) if (rest[t] - rest[p]).length() > 1e-4 => {
                (posed[r] - pos[p]).length() / (rest[t] - rest[p]).length()
            }
            _ => scale[p],
        };
        scale[c] = s;
        pos[c] = pos[p] + (rest[c] - rest[p]) * s;
    }
    for (toe, ankle) in [(Joint::LeftToeBase, Joint::LeftFoot), (Joint::RightToeBase, Joint::RightFoot)] {
        if map.get(toe).is_none()
            && let Some(ball) = ball_of_foot(pos[ankle as usize], ankle as u32, mesh, joints, weights)
        {
            pos[toe as usize] = ball;
        }
    }
    let mut end_sites: Vec<Option<Vec3>> = canon.end_sites.iter().zip(&scale).map(|(e, &s)| e.map(|e| e * s)).collect();
    let top = mesh.iter().map(|p| p[1]).fold(f32::NEG_INFINITY, f32::max);
    let head = Joint::Head as usize;
    if top > pos[head].y {
        end_sites[head] = Some(Vec3::new(0.0, top - pos[head].y, 0.0));
    }
    let offsets = (0..JOINT_COUNT).map(|c| JOINT_PARENTS[c].map_or(pos[c], |p| pos[c] - pos[p])).collect();
    Skeleton { names: canon.names.clone(), parents: canon.parents.clone(), offsets, end_sites }
}

/// The ball of a foot: forward of the ankle by 0.7 of the foot mesh's reach ahead of it, half way
/// between the ankle's height and the sole's. `None` when no vertex follows the foot.
fn ball_of_foot(ankle: Vec3, foot: u32, mesh: &[[f32; 3]], joints: &[[u32; 4]], weights: &[[f32; 4]]) -> Option<Vec3> {
    let feet: Vec<Vec3> = (0..mesh.len())
        .filter(|&v| {
            let (js, ws) = (joints[v], weights[v]);
            (0..4).max_by(|&a, &b| ws[a].total_cmp(&ws[b])).is_some_and(|k| js[k] == foot)
        })
        .map(|v| Vec3::from(mesh[v]))
        .collect();
    let reach = feet.iter().map(|p| p.z - ankle.z).fold(f32::NEG_INFINITY, f32::max);
    let sole = feet.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
    (reach.is_finite() && reach > 0.02)
        .then(|| Vec3::new(ankle.x, (0.5 * (ankle.y + sole)).max(sole + 0.02), ankle.z + 0.7 * reach))
}
