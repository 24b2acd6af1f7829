//! Which joint of a user's rig is which canonical joint. The names are read first (Mixamo
//! `mixamorig:LeftUpLeg`, Unreal `thigh_l`, Blender / Quaternius `UpperLeg.L`, VRM `J_Bip_L_UpperLeg`,
//! CMU `LeftUpLeg`, Acclaim `lfemur`), then the geometry decides what names cannot: which way the body
//! faces (the feet point forward), which side is left (by position, whatever the names say), and the
//! spine joints between the pelvis and the neck (spread over the canonical three by order).

use glam::Vec3;

use super::rig::Rig;
use crate::body::{JOINT_COUNT, JOINT_NAMES, Joint};

/// The joints a body cannot move without: pelvis, legs to the ankles, head, arms to the wrists.
pub const REQUIRED: [Joint; 15] = [
    Joint::Hips,
    Joint::LeftUpLeg,
    Joint::LeftLeg,
    Joint::LeftFoot,
    Joint::RightUpLeg,
    Joint::RightLeg,
    Joint::RightFoot,
    Joint::Head,
    Joint::LeftArm,
    Joint::LeftForeArm,
    Joint::LeftHand,
    Joint::RightArm,
    Joint::RightForeArm,
    Joint::RightHand,
    Joint::Spine1,
];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Side {
    Left,
    Right,
}

/// Per canonical joint the rig joint playing it (`None`: the rig has none; the canonical joint is
/// placed between its neighbours).
#[derive(Clone, Debug, PartialEq)]
pub struct JointMap {
    pub rig_of: [Option<usize>; JOINT_COUNT],
    /// What the geometry check found and changed, for the character panel.
    pub notes: Vec<String>,
}

impl JointMap {
    /// The mapping the names and the geometry suggest.
    pub fn guess(rig: &Rig) -> JointMap {
        let parsed: Vec<(Option<Side>, String)> = rig.joints.iter().map(|j| parse(&j.name)).collect();
        let mut rig_of = [None; JOINT_COUNT];
        for (c, slot) in rig_of.iter_mut().enumerate() {
            let (side, words) = rule(c);
            // The shallowest joint of the right side whose name is one of the words.
            *slot = (0..rig.joints.len()).find(|&j| parsed[j].0 == side && words.contains(&parsed[j].1.as_str()));
        }
        // Prefix forms such as `lfemur` / `LThumb`: a side letter glued to a known word.
        for (c, slot) in rig_of.iter_mut().enumerate().filter(|(_, s)| s.is_none()) {
            let (side, words) = rule(c);
            let Some(side) = side else { continue };
            let letter = if side == Side::Left { 'l' } else { 'r' };
            *slot = (0..rig.joints.len()).find(|&j| {
                parsed[j].0.is_none() && parsed[j].1.strip_prefix(letter).is_some_and(|rest| words.contains(&rest))
            });
        }
        let mut map = JointMap { rig_of, notes: Vec::new() };
        map.spread_spine(rig, &parsed);
        map.check_sides(rig);
        map
    }

    pub fn get(&self, c: Joint) -> Option<usize> {
        self.rig_of[c as usize]
    }

    /// Sets (or clears) the rig joint of canonical joint `c`: the user's correction.
    pub fn set(&mut self, c: Joint, rig_joint: Option<usize>) {
        self.rig_of[c as usize] = rig_joint;
    }

    /// Whether the mapping can drive the rig: every [`REQUIRED`] joint present, each chain in
    /// hierarchy order, and no rig joint used twice.
    pub fn check(&self, rig: &Rig) -> Result<(), String> {
        let missing: Vec<&str> = REQUIRED.iter().filter(|&&j| self.get(j).is_none()).map(|j| j.name()).collect();
        if !missing.is_empty() {
            return Err(format!("no rig joint for {}", missing.join(", ")));
        }
        for a in 0..JOINT_COUNT {
            let Some(r) = self.rig_of[a] else { continue };
            if let Some(b) = (a + 1..JOINT_COUNT).find(|&b| self.rig_of[b] == Some(r)) {
                let rig_name = &rig.joints[r].name;
                return Err(format!("rig joint {rig_name} plays both {} and {}", JOINT_NAMES[a], JOINT_NAMES[b]));
            }
        }
        // A canonical parent's joint must be an ancestor of its child's, or hang from the same unmapped
        // joint (legs under a `Root` beside the `Hips`): what moves the child then moves with the parent.
        let mapped = |j: usize| self.rig_of.contains(&Some(j));
        for c in 0..JOINT_COUNT {
            let Some(r) = self.rig_of[c] else { continue };
            let mut up = crate::body::JOINT_PARENTS[c];
            while let Some(p) = up {
                if let Some(rp) = self.rig_of[p] {
                    let mut holder = Some(rp);
                    while let Some(h) = holder.filter(|&h| !rig.is_ancestor(h, r)) {
                        holder = rig.joints[h].parent.filter(|&a| !mapped(a));
                    }
                    if holder.is_none() || rp == r {
                        let (child, parent) = (&rig.joints[r].name, &rig.joints[rp].name);
                        return Err(format!(
                            "{child} ({}) is not below {parent} ({}) in the rig",
                            JOINT_NAMES[c], JOINT_NAMES[p]
                        ));
                    }
                    break;
                }
                up = crate::body::JOINT_PARENTS[p];
            }
        }
        Ok(())
    }

    /// The rig joints from the pelvis up to the neck (or the head) that the names left unassigned
    /// share LowerBack, Spine and Spine1 by order: the lowest, the middle, the top one (where the
    /// arms branch off).
    fn spread_spine(&mut self, rig: &Rig, parsed: &[(Option<Side>, String)]) {
        let spine = [Joint::LowerBack, Joint::Spine, Joint::Spine1];
        let (Some(hips), Some(top)) = (self.get(Joint::Hips), self.get(Joint::Neck).or(self.get(Joint::Head))) else {
            return;
        };
        let mut chain = Vec::new();
        let mut at = rig.joints[top].parent;
        while let Some(j) = at.filter(|&j| j != hips) {
            chain.push(j);
            at = rig.joints[j].parent;
        }
        if at != Some(hips) {
            return; // the neck is not above the pelvis: check() says so
        }
        chain.reverse();
        // A neck chain of two: the lower one is the Neck when the names made the upper one the Neck.
        if self.get(Joint::Neck).is_none() && chain.last().is_some_and(|&j| parsed[j].1.contains("neck")) {
            self.set(Joint::Neck, chain.pop());
        }
        let picks: Vec<Option<usize>> = match chain.len() {
            0 => vec![None, None, None],
            1 => vec![None, None, Some(chain[0])],
            2 => vec![Some(chain[0]), None, Some(chain[1])],
            n => vec![Some(chain[0]), Some(chain[n / 2]), Some(chain[n - 1])],
        };
        for (c, pick) in spine.into_iter().zip(picks) {
            self.set(c, pick);
        }
    }

    /// Left is where the left hand is when the body faces where its feet point: a rig whose names
    /// say the other (a mirrored convention) has its sides swapped, and said so.
    fn check_sides(&mut self, rig: &Rig) {
        let Some(forward) = forward(rig, self) else { return };
        let left = Vec3::Y.cross(forward);
        use Joint as J;
        let chains: [(&str, &[Joint]); 2] = [
            ("legs", &[J::LeftUpLeg, J::LeftLeg, J::LeftFoot, J::LeftToeBase, J::LHipJoint]),
            (
                "arms",
                &[
                    J::LeftArm,
                    J::LeftShoulder,
                    J::LeftForeArm,
                    J::LeftHand,
                    J::LeftFingerBase,
                    J::LeftHandFinger1,
                    J::LThumb,
                ],
            ),
        ];
        for (what, chain) in chains {
            // The chain's first joint decides for the whole chain.
            let (Some(a), Some(b)) = (self.get(chain[0]), self.get(chain[0].mirrored())) else { continue };
            if (rig.rest_position(a) - rig.rest_position(b)).dot(left) < 0.0 {
                for &x in chain {
                    self.rig_of.swap(x as usize, x.mirrored() as usize);
                }
                self.notes.push(format!("the {what}' names say left for the character's right: swapped"));
            }
        }
    }
}

/// Which way the rig faces at rest (horizontal, unit): from the ankles to the mean of the mesh
/// vertices they carry most, i.e. where the feet point. `None` without mapped ankles.
pub fn forward(rig: &Rig, map: &JointMap) -> Option<Vec3> {
    let ankles = [map.get(Joint::LeftFoot)?, map.get(Joint::RightFoot)?];
    let mut sum = Vec3::ZERO;
    for (v, (js, ws)) in rig.vertex_joints.iter().zip(&rig.weights).enumerate() {
        let heaviest = (0..4).max_by(|&a, &b| ws[a].total_cmp(&ws[b])).map_or(0, |k| js[k] as usize);
        // The foot and whatever hangs below it (toes).
        if let Some(&ankle) = ankles.iter().find(|&&a| rig.is_ancestor(a, heaviest)) {
            let d = rig.positions[v] - rig.rest_position(ankle);
            sum += Vec3::new(d.x, 0.0, d.z);
        }
    }
    (sum.length() > 1e-6).then(|| sum.normalize())
}

/// A joint name as (side, base word): lower case, namespace (`mixamorig:`) and rig prefixes
/// dropped, the side word or letter taken out, separators removed.
fn parse(name: &str) -> (Option<Side>, String) {
    let name = name.rsplit(':').next().unwrap_or(name).to_ascii_lowercase();
    let mut name = name.as_str();
    for prefix in ["mixamorig", "j_bip_", "bip01", "bip001", "def-", "def_", "cc_base_", "b_", "bone_"] {
        name = name.strip_prefix(prefix).unwrap_or(name);
    }
    let mut side = None;
    let mut rest = name.to_string();
    for (word, s) in [("left", Side::Left), ("right", Side::Right)] {
        if rest.contains(word) {
            rest = rest.replacen(word, "", 1);
            side = Some(s);
            break;
        }
    }
    let tokens: Vec<&str> = rest.split(['.', '_', '-', ' ']).filter(|t| !t.is_empty()).collect();
    let mut words = Vec::new();
    for t in tokens {
        match t {
            "l" if side.is_none() => side = Some(Side::Left),
            "r" if side.is_none() => side = Some(Side::Right),
            "c" | "m" => {} // VRM's centre, Blender's middle
            t => words.push(t),
        }
    }
    (side, words.concat())
}

/// Per canonical joint the side and the base words it goes by.
fn rule(c: usize) -> (Option<Side>, &'static [&'static str]) {
    use Joint as J;
    const UP_LEG: &[&str] = &["upleg", "upperleg", "thigh", "femur", "uparmleg", "legupper"];
    const LEG: &[&str] = &["leg", "lowerleg", "calf", "shin", "knee", "tibia", "loleg", "leglower"];
    const FOOT: &[&str] = &["foot", "ankle"];
    const TOE: &[&str] = &["toebase", "toe", "toes", "ball", "toe0", "toe1", "toes01", "toe01"];
    const SHOULDER: &[&str] = &["shoulder", "clavicle", "collar", "collarbone"];
    const ARM: &[&str] = &["arm", "upperarm", "humerus", "uparm", "armupper"];
    const FORE_ARM: &[&str] = &["forearm", "lowerarm", "elbow", "radius", "loarm", "armlower"];
    const HAND: &[&str] = &["hand", "wrist"];
    const FINGER_BASE: &[&str] =
        &["fingerbase", "middle1", "middle01", "middlefinger1", "handmiddle1", "fingermiddle1", "middleproximal"];
    const FINGER: &[&str] =
        &["handfinger1", "middle2", "middle02", "middlefinger2", "handmiddle2", "fingermiddle2", "middleintermediate"];
    const THUMB: &[&str] =
        &["thumb1", "thumb01", "thumbfinger1", "handthumb1", "thumb", "thumbproximal", "thumbmetacarpal"];
    let (l, r) = (Some(Side::Left), Some(Side::Right));
    let joint = Joint::ALL[c];
    match joint {
        J::Hips => (None, &["hips", "hip", "pelvis"]),
        J::LHipJoint | J::RHipJoint => (if joint == J::LHipJoint { l } else { r }, &["hipjoint"]),
        J::LeftUpLeg => (l, UP_LEG),
        J::RightUpLeg => (r, UP_LEG),
        J::LeftLeg => (l, LEG),
        J::RightLeg => (r, LEG),
        J::LeftFoot => (l, FOOT),
        J::RightFoot => (r, FOOT),
        J::LeftToeBase => (l, TOE),
        J::RightToeBase => (r, TOE),
        // The spine is spread by order (spread_spine); only exact CMU names are taken here.
        J::LowerBack => (None, &["lowerback"]),
        J::Spine => (None, &[]),
        J::Spine1 => (None, &[]),
        J::Neck => (None, &["neck", "neck01", "neck1"]),
        J::Neck1 => (None, &["neck1", "neck2", "neck02"]),
        J::Head => (None, &["head"]),
        J::LeftShoulder => (l, SHOULDER),
        J::RightShoulder => (r, SHOULDER),
        J::LeftArm => (l, ARM),
        J::RightArm => (r, ARM),
        J::LeftForeArm => (l, FORE_ARM),
        J::RightForeArm => (r, FORE_ARM),
        J::LeftHand => (l, HAND),
        J::RightHand => (r, HAND),
        J::LeftFingerBase => (l, FINGER_BASE),
        J::RightFingerBase => (r, FINGER_BASE),
        J::LeftHandFinger1 => (l, FINGER),
        J::RightHandFinger1 => (r, FINGER),
        J::LThumb => (l, THUMB),
        J::RThumb => (r, THUMB),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_of_the_common_conventions_parse_to_side_and_word() {
        let cases = [
            ("mixamorig:LeftUpLeg", Some(Side::Left), "upleg"),
            ("thigh_r", Some(Side::Right), "thigh"),
            ("UpperLeg.L", Some(Side::Left), "upperleg"),
            ("J_Bip_R_LowerArm", Some(Side::Right), "lowerarm"),
            ("J_Bip_C_Hips", None, "hips"),
            ("lfemur", None, "lfemur"),
            ("Spine1", None, "spine1"),
            ("RightHandThumb1", Some(Side::Right), "handthumb1"),
        ];
        for (name, side, word) in cases {
            assert_eq!(parse(name), (side, word.to_string()), "{name}");
        }
    }

    #[test]
    fn every_canonical_joint_has_a_rule_of_its_own_side() {
        for (c, name) in JOINT_NAMES.iter().enumerate() {
            let (side, _) = rule(c);
            let named = if name.starts_with("Left")
                || name.starts_with('L') && name.len() > 1 && name[1..2].chars().all(char::is_uppercase)
            {
                Some(Side::Left)
            } else if name.starts_with("Right") || name.starts_with('R') && name[1..2].chars().all(char::is_uppercase) {
                Some(Side::Right)
            } else {
                None
            };
            assert_eq!(side, named, "{name}");
        }
    }
}
