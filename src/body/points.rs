//! Body points: a decimated, part-labelled subset of the mesh vertices (`assets/body/body_points.json`)
//! for contact and collision scoring on the GPU ([`super::pose_scoring`], on the GPU `gpu::kernels::pose_scoring`).

use glam::{Quat, Vec3};
use serde::Deserialize;

use super::error::BodyError;
use super::model::BodyModel;
use super::pose::Pose;
use super::skin::skin_vertex;

/// Body parts, index = label; the order of `parts` in `body_points.json`.
pub const PART_NAMES: [&str; PART_COUNT] = [
    "left_foot",
    "right_foot",
    "pelvis",
    "back",
    "left_thigh",
    "right_thigh",
    "left_hand",
    "right_hand",
    "head",
    "other",
];

pub const PART_COUNT: usize = 10;

// Every label must fit the scoring kernel's per-part contact array.
const _: () = assert!(PART_COUNT <= super::pose_scoring::MAX_PARTS);

/// A body part label; `as u32` is the label in [`BodyPoints::labels`].
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BodyPart {
    /// Dominant joint LeftFoot or LeftToeBase.
    LeftFoot = 0,
    RightFoot,
    /// Buttocks and pelvis: what a seat touches.
    Pelvis,
    /// The back-facing torso: what a backrest or a bed touches.
    Back,
    LeftThigh,
    RightThigh,
    /// Hand, fingers and thumb.
    LeftHand,
    RightHand,
    /// Head and upper neck.
    Head,
    Other,
}

impl BodyPart {
    pub const ALL: [BodyPart; PART_COUNT] = [
        BodyPart::LeftFoot,
        BodyPart::RightFoot,
        BodyPart::Pelvis,
        BodyPart::Back,
        BodyPart::LeftThigh,
        BodyPart::RightThigh,
        BodyPart::LeftHand,
        BodyPart::RightHand,
        BodyPart::Head,
        BodyPart::Other,
    ];

    pub const fn label(self) -> u32 {
        self as u32
    }

    pub const fn name(self) -> &'static str {
        PART_NAMES[self as usize]
    }
}

/// Mesh vertex indices with a part label each.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyPoints {
    pub parts: Vec<String>,
    pub vertices: Vec<u32>,
    pub labels: Vec<u32>,
}

#[derive(Deserialize)]
struct PointsJson {
    parts: Vec<String>,
    vertices: Vec<u32>,
    labels: Vec<u32>,
}

impl BodyPoints {
    /// Parses `body_points.json` and checks it against a mesh of `vertex_count` vertices.
    pub fn from_json(text: &str, vertex_count: usize) -> Result<BodyPoints, BodyError> {
        let raw: PointsJson = serde_json::from_str(text).map_err(|e| BodyError::Points(format!("bad JSON: {e}")))?;
        if raw.parts != PART_NAMES {
            return Err(BodyError::Points(format!("parts are {:?}, expected {PART_NAMES:?}", raw.parts)));
        }
        if raw.vertices.len() != raw.labels.len() {
            let (v, l) = (raw.vertices.len(), raw.labels.len());
            return Err(BodyError::Points(format!("{v} vertices but {l} labels")));
        }
        if let Some(v) = raw.vertices.iter().find(|&&v| v as usize >= vertex_count) {
            return Err(BodyError::Points(format!("vertex {v} is beyond the mesh's {vertex_count} vertices")));
        }
        if let Some(l) = raw.labels.iter().find(|&&l| l as usize >= PART_COUNT) {
            return Err(BodyError::Points(format!("label {l} is not below {PART_COUNT}")));
        }
        Ok(BodyPoints { parts: raw.parts, vertices: raw.vertices, labels: raw.labels })
    }

    pub fn len(&self) -> usize {
        self.vertices.len()
    }

    pub fn is_empty(&self) -> bool {
        self.vertices.is_empty()
    }

    /// How many points carry `part`.
    pub fn count(&self, part: BodyPart) -> usize {
        self.labels.iter().filter(|&&l| l == part.label()).count()
    }
}

impl BodyModel {
    /// The body points of `pose`, skinned, in the body frame `pose_scoring` places by a Candidate:
    /// relative to the root's floor projection `(root.x, 0, root.z)` and with the heading removed, so
    /// `Candidate { heading: pose.heading(), translation: (root.x, 0, root.z) }` puts them back.
    pub fn point_set(&self, pose: &Pose) -> Vec<(Vec3, u32)> {
        let skin = self.skeleton.skin_matrices(pose);
        let unturn = Quat::from_rotation_y(-pose.heading());
        let base = Vec3::new(pose.root.x, 0.0, pose.root.z);
        self.points
            .vertices
            .iter()
            .zip(&self.points.labels)
            .map(|(&v, &label)| (unturn * (skin_vertex(self, v as usize, &skin).0 - base), label))
            .collect()
    }

    /// Height (world y) of the lowest body point of `pose` on any of `parts` (infinite for none).
    pub fn lowest_point(&self, pose: &Pose, parts: &[BodyPart]) -> f32 {
        let parts: Vec<u32> = parts.iter().map(|p| p.label()).collect();
        self.point_set(pose)
            .into_iter()
            .filter(|(_, l)| parts.contains(l))
            .map(|(p, _)| p.y)
            .fold(f32::INFINITY, f32::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::pose_scoring::Candidate;

    #[test]
    fn every_part_has_points() {
        let points = &BodyModel::canonical().points;
        assert!((1400..2100).contains(&points.len()), "{}", points.len());
        for part in BodyPart::ALL {
            assert!(points.count(part) >= 40, "{}: {} points", part.name(), points.count(part));
        }
    }

    #[test]
    fn point_set_is_placed_back_by_its_candidate() {
        let model = BodyModel::canonical();
        let mut pose = Pose::rest(&model.skeleton).rotate_about_y(2.0);
        pose.root += Vec3::new(1.5, 0.1, -3.0);
        pose.rotations[3] = Quat::from_rotation_x(-0.8);
        let set = model.point_set(&pose);
        let skin = model.skeleton.skin_matrices(&pose);
        let c = Candidate { set: 0, heading: pose.heading(), translation: [pose.root.x, 0.0, pose.root.z] };
        for ((p, label), (&v, &l)) in set.iter().zip(model.points.vertices.iter().zip(&model.points.labels)) {
            assert_eq!(*label, l);
            let world = skin_vertex(model, v as usize, &skin).0;
            assert!(c.world_point(*p).abs_diff_eq(world, 1e-5), "vertex {v}");
        }
        // At rest the body frame is the rest mesh about its root's floor point.
        let rest = Pose::rest(&model.skeleton);
        let lowest = model.point_set(&rest).iter().map(|(p, _)| p.y).fold(f32::MAX, f32::min);
        assert!(lowest.abs() < 0.02, "feet {lowest}");
    }

    #[test]
    fn bad_points_json_is_refused() {
        let ok = format!(r#"{{"parts": {}, "vertices": [0, 5], "labels": [0, 9]}}"#, serde_json::json!(PART_NAMES));
        let ok = ok.as_str();
        assert!(BodyPoints::from_json(ok, 10).is_ok());
        assert!(BodyPoints::from_json(ok, 5).is_err(), "vertex 5 beyond 5 vertices");
        for bad in [
            ok.replace("[0, 9]", "[0, 10]"),
            ok.replace("[0, 9]", "[0]"),
            ok.replace("\"head\",", ""),
            ok.replace("vertices", "verts"),
            "not json".to_string(),
        ] {
            assert!(matches!(BodyPoints::from_json(&bad, 10), Err(BodyError::Points(_))), "{bad}");
        }
    }
}
