//! DeepMimic motion JSON (`{"Loop": ..., "Frames": [[...], ...]}`) for its humanoid3d character.
//!
//! A frame is 44 numbers: duration, root position (3), root rotation (4, w first), then in this order
//! chest, neck, right_hip (4 each), right_knee (1), right_ankle, right_shoulder (4 each),
//! right_elbow (1), left_hip (4), left_knee (1), left_ankle, left_shoulder (4 each), left_elbow (1).
//! Quaternions are w first and local to the parent (the root's is world); knees and elbows are
//! 1-DOF revolute joints about their local Z axis, angle in radians. Metres, Y up; the character faces +X
//! and its right side is +Z. fps = 1 / the first frame's duration (DeepMimic writes 0 for the last frame).
//!
//! The skeleton is DeepMimic's `data/characters/humanoid3d.json` (checked against a copy of it in
//! mingfeisun/DeepMimic_mujoco, `src/data/characters/humanoid3d.txt`): joint offsets are its
//! `AttachX/Y/Z`; the fixed wrists become the elbows' end sites. Two end sites come from its `BodyDefs`:
//! the head tip is the top of the neck's sphere (centre 0.175 above the neck, diameter 0.205:
//! 0.175 + 0.1025 = 0.2775), the toe is the front bottom edge of the ankle's foot box (centre
//! (0.045, -0.0225, 0), size (0.177, 0.055, 0.09): x 0.045 + 0.0885 = 0.1335, y -0.0225 - 0.0275 = -0.05).

use std::path::Path;

use glam::{Quat, Vec3};

use super::{
    error::MotionError,
    load::{file_label, file_stem, read_text},
    source::{SourceClip, SourceFormat, SourceJoint, SourceSkeleton},
};

/// Numbers per frame.
pub const FRAME_LEN: usize = 44;

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Root,
    Spherical,
    Revolute,
}

struct JointDef {
    name: &'static str,
    parent: Option<usize>,
    offset: [f32; 3],
    end_site: Option<[f32; 3]>,
    kind: Kind,
}

const HEAD_TIP: [f32; 3] = [0.0, 0.2775, 0.0];
const TOE: [f32; 3] = [0.1335, -0.05, 0.0];

const fn j(name: &'static str, parent: usize, offset: [f32; 3], end: Option<[f32; 3]>, kind: Kind) -> JointDef {
    JointDef { name, parent: Some(parent), offset, end_site: end, kind }
}

/// In frame order (the wrists, fixed joints with no values, are end sites).
const JOINTS: [JointDef; 13] = [
    JointDef { name: "root", parent: None, offset: [0.0; 3], end_site: None, kind: Kind::Root },
    j("chest", 0, [0.0, 0.236151, 0.0], None, Kind::Spherical),
    j("neck", 1, [0.0, 0.223894, 0.0], Some(HEAD_TIP), Kind::Spherical),
    j("right_hip", 0, [0.0, 0.0, 0.084887], None, Kind::Spherical),
    j("right_knee", 3, [0.0, -0.421546, 0.0], None, Kind::Revolute),
    j("right_ankle", 4, [0.0, -0.40987, 0.0], Some(TOE), Kind::Spherical),
    j("right_shoulder", 1, [-0.02405, 0.2435, 0.18311], None, Kind::Spherical),
    j("right_elbow", 6, [0.0, -0.274788, 0.0], Some([0.0, -0.258947, 0.0]), Kind::Revolute),
    j("left_hip", 0, [0.0, 0.0, -0.084887], None, Kind::Spherical),
    j("left_knee", 8, [0.0, -0.421546, 0.0], None, Kind::Revolute),
    j("left_ankle", 9, [0.0, -0.40987, 0.0], Some(TOE), Kind::Spherical),
    j("left_shoulder", 1, [-0.02405, 0.2435, -0.18311], None, Kind::Spherical),
    j("left_elbow", 11, [0.0, -0.274788, 0.0], Some([0.0, -0.258947, 0.0]), Kind::Revolute),
];

/// The humanoid3d skeleton at rest.
pub fn humanoid3d_skeleton() -> SourceSkeleton {
    SourceSkeleton {
        joints: JOINTS
            .iter()
            .map(|d| SourceJoint {
                name: d.name.into(),
                parent: d.parent,
                offset: Vec3::from(d.offset),
                end_site: d.end_site.map(Vec3::from),
            })
            .collect(),
    }
}

#[derive(serde::Deserialize)]
struct MotionFile {
    #[serde(rename = "Frames")]
    frames: Vec<Vec<serde_json::Value>>,
}

pub fn load_deepmimic(path: impl AsRef<Path>) -> Result<SourceClip, MotionError> {
    let path = path.as_ref();
    parse_labelled(&read_text(path)?, &file_stem(path), &file_label(path))
}

/// Parse DeepMimic motion JSON; `name` names the clip and the errors.
pub fn parse_deepmimic(text: &str, name: &str) -> Result<SourceClip, MotionError> {
    parse_labelled(text, name, name)
}

pub(crate) fn parse_labelled(text: &str, name: &str, file: &str) -> Result<SourceClip, MotionError> {
    // NaN is not JSON, so a NaN is a syntax error with its line here.
    let motion: MotionFile = serde_json::from_str(text).map_err(|e| {
        MotionError::parse(file, e.line(), format!("not DeepMimic motion JSON ({{\"Frames\": [[...]]}}): {e}"))
    })?;
    if motion.frames.is_empty() {
        return Err(MotionError::Empty { file: file.to_owned(), what: "frames".into() });
    }
    let skeleton = humanoid3d_skeleton();
    let mut translations = Vec::with_capacity(motion.frames.len());
    let mut rotations = Vec::with_capacity(motion.frames.len());
    let mut fps = 0.0;
    for (f, raw) in motion.frames.iter().enumerate() {
        if raw.len() != FRAME_LEN {
            let (expected, found) = (FRAME_LEN, raw.len());
            return Err(MotionError::ChannelCount { file: file.to_owned(), frame: f, line: None, expected, found });
        }
        let mut v = [0f32; FRAME_LEN];
        for (k, x) in raw.iter().enumerate() {
            v[k] = x.as_f64().map(|x| x as f32).filter(|x| x.is_finite()).ok_or_else(|| {
                MotionError::invalid(file, format!("frame {f}, value {k}: {x} is not a finite number"))
            })?;
        }
        if f == 0 {
            if !super::source::FPS_RANGE.contains(&(1.0 / v[0])) {
                let why = format!("the first frame's duration {} s is not 0.001 to 1 s (1 to 1000 fps)", v[0]);
                return Err(MotionError::invalid(file, why));
            }
            fps = 1.0 / v[0];
        }
        let mut t = Vec::with_capacity(JOINTS.len());
        let mut r = Vec::with_capacity(JOINTS.len());
        let mut at = 1;
        for (k, d) in JOINTS.iter().enumerate() {
            let translation = if d.kind == Kind::Root {
                at += 3;
                Vec3::new(v[1], v[2], v[3])
            } else {
                skeleton.joints[k].offset
            };
            let rotation = if d.kind == Kind::Revolute {
                at += 1;
                Quat::from_rotation_z(v[at - 1])
            } else {
                at += 4;
                let q = Quat::from_xyzw(v[at - 3], v[at - 2], v[at - 1], v[at - 4]);
                // DeepMimic writes rounded unit quaternions; a zero one has no rotation to recover.
                if q.length_squared() < 1e-6 {
                    return Err(MotionError::invalid(file, format!("frame {f}: {} has a zero quaternion", d.name)));
                }
                q.normalize()
            };
            t.push(translation);
            r.push(rotation);
        }
        debug_assert_eq!(at, FRAME_LEN);
        translations.push(t);
        rotations.push(r);
    }
    let clip =
        SourceClip { name: name.to_owned(), format: SourceFormat::DeepMimic, skeleton, fps, translations, rotations };
    clip.validate()?;
    Ok(clip)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rest_frame(duration: f32) -> Vec<f32> {
        let mut v = vec![duration, 0.0, 0.88, 0.0, 1.0, 0.0, 0.0, 0.0];
        for d in &JOINTS[1..] {
            match d.kind {
                Kind::Revolute => v.push(0.0),
                _ => v.extend([1.0, 0.0, 0.0, 0.0]),
            }
        }
        v
    }

    fn file(frames: &[Vec<f32>]) -> String {
        serde_json::json!({ "Loop": "wrap", "Frames": frames }).to_string()
    }

    #[test]
    fn rest_pose_is_an_upright_human() {
        let mut bent = rest_frame(0.0);
        bent[20] = -std::f32::consts::FRAC_PI_2; // right_knee
        let clip = parse_deepmimic(&file(&[rest_frame(1.0 / 30.0), bent]), "t").unwrap();
        assert_eq!(rest_frame(0.0).len(), FRAME_LEN);
        assert!((clip.fps - 30.0).abs() < 1e-3);
        let p = clip.joint_positions(0);
        let ankle = p[skeleton_index("right_ankle")];
        assert!((ankle.y - (0.88 - 0.421546 - 0.40987)).abs() < 1e-5 && (ankle.z - 0.084887).abs() < 1e-6);
        let ends = clip.end_site_positions(0);
        let head = ends.iter().find(|(j, _)| *j == skeleton_index("neck")).unwrap().1;
        assert!((head.y - (0.88 + 0.236151 + 0.223894 + 0.2775)).abs() < 1e-5);
        // The knee bent -90 degrees about Z folds the shin backwards, along -X.
        let p = clip.joint_positions(1);
        let (knee, ankle) = (p[skeleton_index("right_knee")], p[skeleton_index("right_ankle")]);
        assert!((ankle - knee).abs_diff_eq(Vec3::new(-0.40987, 0.0, 0.0), 1e-5), "{:?}", ankle - knee);
    }

    fn skeleton_index(name: &str) -> usize {
        JOINTS.iter().position(|d| d.name == name).unwrap()
    }

    #[test]
    fn malformed_frames_are_errors() {
        let mut short = rest_frame(0.03);
        short.pop();
        let e = parse_deepmimic(&file(&[rest_frame(0.03), short]), "t").unwrap_err();
        assert!(matches!(e, MotionError::ChannelCount { frame: 1, expected: 44, found: 43, .. }), "{e}");
        let mut frame = serde_json::json!(rest_frame(0.03));
        frame[2] = serde_json::json!("high");
        let text = serde_json::json!({ "Frames": [frame] }).to_string();
        let e = parse_deepmimic(&text, "t").unwrap_err();
        assert!(e.to_string().contains("not a finite number"), "{e}");
        let text = "{\"Loop\": \"wrap\",\n\"Frames\": [\n[0.03, NaN]]}";
        let e = parse_deepmimic(text, "t").unwrap_err();
        assert!(matches!(e, MotionError::Parse { line: 3, .. }), "{e}");
        let e = parse_deepmimic(&file(&[]), "t").unwrap_err();
        assert!(matches!(e, MotionError::Empty { .. }), "{e}");
        let e = parse_deepmimic("{\"Frames\": [[1, 2", "t").unwrap_err();
        assert!(matches!(e, MotionError::Parse { .. }), "{e}");
        let mut zero = rest_frame(0.03);
        zero[8..12].copy_from_slice(&[0.0; 4]);
        assert!(parse_deepmimic(&file(&[zero]), "t").unwrap_err().to_string().contains("chest"));
    }
}
