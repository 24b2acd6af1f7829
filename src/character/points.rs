//! Body points of a fitted character, by the rules `tools/convert_body.py` applies to the canonical
//! body: label each vertex by its heaviest joint (the buttocks, back-facing thigh vertices high up,
//! count as pelvis; only the back-facing torso is back), then farthest-point sample the rest mesh and
//! top every part up to a minimum, so contact and collision are scored on this character's own mesh.

use glam::Vec3;

use crate::body::{BodyModel, BodyPart, BodyPoints, Joint, PART_NAMES};

/// As `tools/convert_body.py`: points sampled, and the fewest a part keeps (where its mesh has them).
const POINT_COUNT: usize = 1500;
const MIN_PER_PART: usize = 48;

pub fn body_points(body: &BodyModel) -> BodyPoints {
    let rest = body.skeleton.rest_positions();
    let labels: Vec<u32> = (0..body.positions.len()).map(|v| label(body, &rest, v).label()).collect();
    let positions: Vec<Vec3> = body.positions.iter().map(|&p| Vec3::from(p)).collect();
    let all = distinct(&positions, &labels);
    let mut chosen = farthest_points(&positions, &all, &[], POINT_COUNT);
    for part in BodyPart::ALL {
        let members: Vec<usize> = all.iter().copied().filter(|&v| labels[v] == part.label()).collect();
        let have: Vec<usize> = chosen.iter().copied().filter(|&v| labels[v] == part.label()).collect();
        if have.len() < MIN_PER_PART && members.len() > have.len() {
            let more = farthest_points(&positions, &members, &have, MIN_PER_PART);
            chosen.extend_from_slice(&more[have.len()..]);
        }
    }
    chosen.sort_unstable();
    chosen.dedup();
    BodyPoints {
        parts: PART_NAMES.iter().map(|p| p.to_string()).collect(),
        labels: chosen.iter().map(|&v| labels[v]).collect(),
        vertices: chosen.into_iter().map(|v| v as u32).collect(),
    }
}

fn label(body: &BodyModel, rest: &[Vec3], v: usize) -> BodyPart {
    use Joint as J;
    let (js, ws) = (body.joints[v], body.weights[v]);
    let heaviest = (0..4).max_by(|&a, &b| ws[a].total_cmp(&ws[b])).map_or(0, |k| js[k] as usize);
    let back_facing = body.normals[v][2] < 0.0;
    let joint = Joint::ALL.get(heaviest).copied().unwrap_or(J::Hips);
    match joint {
        J::LeftFoot | J::LeftToeBase => BodyPart::LeftFoot,
        J::RightFoot | J::RightToeBase => BodyPart::RightFoot,
        J::Hips | J::LHipJoint | J::RHipJoint => BodyPart::Pelvis,
        J::LeftUpLeg | J::RightUpLeg => {
            let (hip, knee) = (rest[heaviest].y, rest[heaviest + 1].y);
            let high = (body.positions[v][1] - knee) / (hip - knee).max(1e-4) > 0.75;
            match (high && back_facing, joint == J::LeftUpLeg) {
                (true, _) => BodyPart::Pelvis,
                (false, true) => BodyPart::LeftThigh,
                (false, false) => BodyPart::RightThigh,
            }
        }
        J::LowerBack | J::Spine | J::Spine1 if back_facing => BodyPart::Back,
        J::LeftHand | J::LeftFingerBase | J::LeftHandFinger1 | J::LThumb => BodyPart::LeftHand,
        J::RightHand | J::RightFingerBase | J::RightHandFinger1 | J::RThumb => BodyPart::RightHand,
        J::Head | J::Neck1 => BodyPart::Head,
        _ => BodyPart::Other,
    }
}

/// One vertex per position and part (to the millimetre): files split vertices along every seam of
/// normals and materials, and a copy adds nothing to a sampling but its cost.
fn distinct(positions: &[Vec3], labels: &[u32]) -> Vec<usize> {
    let mut seen = std::collections::HashSet::with_capacity(positions.len());
    (0..positions.len())
        .filter(|&v| {
            let q = (positions[v] * 1000.0).round().as_ivec3();
            seen.insert((q.x, q.y, q.z, labels[v]))
        })
        .collect()
}

/// Farthest-point sampling over `candidates` until `chosen` holds `count` (deterministic: an empty
/// start takes the first candidate).
fn farthest_points(positions: &[Vec3], candidates: &[usize], chosen: &[usize], count: usize) -> Vec<usize> {
    let mut out = chosen.to_vec();
    if candidates.is_empty() {
        return out;
    }
    let mut dist = vec![f32::INFINITY; candidates.len()];
    let relax = |dist: &mut [f32], p: Vec3| {
        for (d, &c) in dist.iter_mut().zip(candidates) {
            *d = d.min(positions[c].distance_squared(p));
        }
    };
    if out.is_empty() {
        out.push(candidates[0]);
    }
    for &c in &out {
        relax(&mut dist, positions[c]);
    }
    while out.len() < count.min(candidates.len()) {
        let (k, _) = dist.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).expect("candidates is not empty");
        if dist[k] <= 0.0 {
            break; // only duplicates of chosen points are left
        }
        out.push(candidates[k]);
        relax(&mut dist, positions[candidates[k]]);
    }
    out
}
