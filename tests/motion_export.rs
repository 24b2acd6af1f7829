//! Exporting canonical clips: the animated skinned GLB reads back to the same joint positions and
//! passes the Khronos validator; the canonical BVH re-imports and retargets onto the body again as
//! (nearly) the identity; `motion retarget` writes both from a real file.
//!
//! Real clips come from `../shared/data` (skipped with a note when missing); the validator needs node
//! and `web/node_modules` (installed by scripts/install-deps.sh).

mod common;

use std::f32::consts::TAU;
use std::path::{Path, PathBuf};
use std::process::Command;

use glam::{Quat, Vec3};
use scenewalk::body::{BodyModel, JOINT_NAMES, Joint, Pose, Skeleton};
use scenewalk::motion::clip::{Action, Clip, ClipMeta};
use scenewalk::motion::label::{Content, label};
use scenewalk::motion::retarget::retarget;
use scenewalk::motion::{
    GlbExportError, GlbImportError, LoadOptions, MovedObject, clip_to_glb, clip_to_glb_moving, glb_to_poses,
    load_source, rigs, to_source, write_bvh,
};
use scenewalk::scene::procedural::default_scene;

const BANDAI_WALK: &str = "bandai-namco/dataset-2/data/dataset-2_walk-turn-left_active_001.bvh";

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn data_file(rel: &str) -> Option<PathBuf> {
    let path = root().join("../shared/data").join(rel);
    if path.is_file() {
        Some(path)
    } else {
        eprintln!("note: {} is missing; the real-clip part is skipped", path.display());
        None
    }
}

fn meta(licence: &str) -> ClipMeta {
    ClipMeta {
        dataset: "test".into(),
        files: vec!["synthetic".into()],
        performer: "nobody".into(),
        style: None,
        content: "walk".into(),
        licence: licence.into(),
        derived: Some("synthetic test motion".into()),
    }
}

/// `seconds` of a made-up walk: the root travels +Z and sways, every joint turns about its own axis.
fn synthetic_clip(seconds: f32) -> Clip {
    let skel = Skeleton::canonical();
    let frames = (seconds * 30.0) as usize;
    let poses: Vec<Pose> = (0..frames)
        .map(|f| {
            let t = f as f32 / 30.0;
            let phase = TAU * t;
            let mut pose = Pose::rest(skel);
            pose.root += Vec3::new(0.05 * phase.sin(), 0.02 * (2.0 * phase).sin(), 1.1 * t);
            pose.rotations = (0..skel.len())
                .map(|j| {
                    let axis = Vec3::new(1.0, (j as f32 * 0.7).sin(), (j as f32 * 1.3).cos()).normalize();
                    Quat::from_axis_angle(axis, 0.35 * (phase + j as f32).sin())
                })
                .collect();
            // Legs and arms swing in opposition, as in a walk.
            for (joint, sign) in [(Joint::LeftUpLeg, 1.0), (Joint::RightUpLeg, -1.0)] {
                pose.rotations[joint.index()] = Quat::from_rotation_x(sign * 0.45 * phase.sin());
            }
            for (joint, sign) in [(Joint::LeftArm, -1.0), (Joint::RightArm, 1.0)] {
                pose.rotations[joint.index()] = Quat::from_rotation_x(sign * 0.3 * phase.sin());
            }
            pose
        })
        .collect();
    let labels = vec![Action::Walk; frames];
    let contacts = (0..frames).map(|f| [f % 30 < 15, f % 30 >= 15]).collect();
    Clip { name: "synthetic walk".into(), meta: meta("CC0"), poses, labels, contacts }
}

/// A real Bandai walk, retargeted and labelled as the dataset does.
fn bandai_clip() -> Option<Clip> {
    let path = data_file(BANDAI_WALK)?;
    let source = load_source(&path, &LoadOptions::default()).expect("load the Bandai clip");
    let skel = Skeleton::canonical();
    let r = retarget(&source, skel).expect("retarget");
    let labels = label(skel, &r.poses, Content::Walk);
    Some(Clip { name: source.name, meta: meta("CC BY-NC 4.0"), poses: r.poses, labels, contacts: r.contacts })
}

/// Worst and mean distance between the joints of two pose sequences on the canonical skeleton.
fn joint_error(a: &[Pose], b: &[Pose]) -> (f32, f32) {
    assert_eq!(a.len(), b.len(), "frame counts");
    let skel = Skeleton::canonical();
    let (mut worst, mut sum, mut n) = (0.0f32, 0.0f32, 0);
    for (p, q) in a.iter().zip(b) {
        for (x, y) in skel.joint_positions(p).iter().zip(skel.joint_positions(q)) {
            let d = x.distance(y);
            worst = worst.max(d);
            sum += d;
            n += 1;
        }
    }
    (worst, sum / n.max(1) as f32)
}

/// The JSON chunk of a GLB.
fn glb_json(glb: &[u8]) -> serde_json::Value {
    let glb = gltf::binary::Glb::from_slice(glb).expect("a GLB");
    serde_json::from_slice(&glb.json).expect("its JSON")
}

fn round_trip(clip: &Clip, with_scene: bool, dir: &common::TempDir) {
    let scene = with_scene.then(default_scene);
    let glb = clip_to_glb(clip, BodyModel::canonical(), scene.as_ref()).expect("export");
    let (names, poses) = glb_to_poses(&glb).expect("import");
    assert_eq!(names, JOINT_NAMES);
    let (worst, mean) = joint_error(&clip.poses, &poses);
    eprintln!(
        "glTF round trip '{}' ({} frames, {:.1} s, scene {with_scene}): {} bytes, joints worst {:.2e} m, mean {:.2e} m",
        clip.name,
        clip.frame_count(),
        clip.duration_s(),
        glb.len(),
        worst,
        mean
    );
    assert!(worst < 1e-3, "'{}': a joint moved {worst} m through the GLB", clip.name);

    // The file is a body asset too: the loader reads the same skeleton from its rest nodes.
    let points = std::fs::read_to_string(root().join("assets/body/body_points.json")).unwrap();
    let body = BodyModel::from_glb(&glb, &points).expect("the exported GLB loads as a body");
    assert_eq!(&body.skeleton, Skeleton::canonical());

    let json = glb_json(&glb);
    assert_eq!(json["asset"]["extras"]["clip"], clip.name.as_str());
    assert_eq!(json["asset"]["extras"]["meta"]["derived"], serde_json::json!(clip.meta.derived));
    assert!(json["asset"]["copyright"].as_str().is_some_and(|c| c.contains(&clip.meta.licence)));
    let animations = json["animations"].as_array().expect("animations");
    assert_eq!(animations.len(), 1);
    assert_eq!(animations[0]["channels"].as_array().map(Vec::len), Some(JOINT_NAMES.len() + 1));
    assert_eq!(animations[0]["extras"]["labels"].as_array().map(Vec::len), Some(clip.frame_count()));
    assert_eq!(animations[0]["extras"]["contacts"].as_array().map(Vec::len), Some(clip.frame_count()));

    let file = dir.0.join(format!("{}-{with_scene}.glb", clip.name.replace(' ', "_")));
    std::fs::write(&file, &glb).unwrap();
    {
        let report = common::validate_gltf(&file);
        assert_eq!(report["numWarnings"], 0, "validator warnings:\n{report:#}");
        assert_eq!(report["info"]["animationCount"], 1);
        assert_eq!(report["info"]["hasSkins"], true);
    }
}

#[test]
fn glb_round_trip_keeps_joint_positions_and_validates() {
    let dir = common::TempDir::new("motion-export-glb");
    round_trip(&synthetic_clip(10.0), false, &dir);
    round_trip(&synthetic_clip(1.0), true, &dir);
    if let Some(clip) = bandai_clip() {
        round_trip(&clip, false, &dir);
        round_trip(&clip, true, &dir);
    }
}

/// A chair a take pulls out moves in the GLB: the animation has a translation channel on the chair's
/// node with the offset of every frame, and no other scene node moves.
#[test]
fn an_object_the_take_moves_is_animated_in_the_glb() {
    let clip = synthetic_clip(1.0);
    let scene = default_scene();
    let chair = scene.objects.iter().position(|o| o.name == "chair_1").expect("the default scene's chair_1");
    let n = clip.frame_count();
    let offsets: Vec<Vec3> = (0..n).map(|k| Vec3::new(0.0, 0.0, 0.4 * k as f32 / (n - 1) as f32)).collect();
    let moved = [MovedObject { object: chair, clip: 0, offsets: offsets.clone() }];
    let glb = clip_to_glb_moving(&clip, BodyModel::canonical(), Some(&scene), &moved).expect("export");
    let gltf = gltf::Gltf::from_slice(&glb).expect("a GLB gltf reads");
    let animation = gltf.animations().next().expect("an animation");
    let scene_nodes: Vec<String> = scene.objects.iter().map(|o| o.name.clone()).collect();
    let moving: Vec<_> = animation
        .channels()
        .filter(|c| c.target().node().name().is_some_and(|name| scene_nodes.iter().any(|s| s == name)))
        .collect();
    assert_eq!(moving.len(), 1, "one scene node moves");
    let channel = &moving[0];
    assert_eq!(channel.target().node().name(), Some("chair_1"));
    assert_eq!(channel.target().property(), gltf::animation::Property::Translation);
    let reader = channel.reader(|_| gltf.blob.as_deref());
    let Some(gltf::animation::util::ReadOutputs::Translations(out)) = reader.read_outputs() else {
        panic!("translations")
    };
    let read: Vec<Vec3> = out.map(Vec3::from).collect();
    assert_eq!(read.len(), n);
    assert!(read.iter().zip(&offsets).all(|(a, b)| a.distance(*b) < 1e-6), "the offsets of every frame");
}

#[test]
fn bvh_of_a_canonical_clip_retargets_onto_itself() {
    let dir = common::TempDir::new("motion-export-bvh");
    let skel = Skeleton::canonical();
    let bvh_of = |clip: &Clip| {
        let file = dir.0.join("canonical.bvh");
        std::fs::write(&file, write_bvh(&to_source(clip, skel))).unwrap();
        load_source(&file, &LoadOptions::default()).expect("the BVH re-imports")
    };
    // Canonical clips as retargeting makes them: the synthetic walk turns every joint, fingers and
    // all, and floats, which the landmark solve does not reproduce, so it goes through once first.
    let mut synthetic = synthetic_clip(4.0);
    synthetic.poses = retarget(&bvh_of(&synthetic), skel).expect("retarget the synthetic walk").poses;
    let clips: Vec<Clip> = bandai_clip().into_iter().chain([synthetic]).collect();
    for clip in clips {
        let source = bvh_of(&clip);
        assert_eq!(source.skeleton.joints.len(), skel.len());
        assert_eq!(rigs::detect(&source.skeleton).map(|r| r.family), Some("cmu_mb"));

        // The BVH itself: the same joints where the canonical FK puts them.
        let mut bvh_worst = 0.0f32;
        for (f, pose) in clip.poses.iter().enumerate() {
            let positions = source.joint_positions(f);
            for (j, p) in skel.joint_positions(pose).iter().enumerate() {
                let k = source.skeleton.index(&skel.names[j]).expect("joint kept");
                bvh_worst = bvh_worst.max(p.distance(positions[k]));
            }
        }
        assert!(bvh_worst < 1e-3, "'{}': the BVH moved a joint {bvh_worst} m", clip.name);

        let again = retarget(&source, skel).expect("retarget the canonical BVH");
        let r = &again.report;
        assert!((r.scale - 1.0).abs() < 1e-3, "scale {}", r.scale);
        let (worst, mean) = joint_error(&clip.poses, &again.poses);
        // Worst error of each joint, and the frame it is at.
        let mut per_joint = vec![(0.0f32, 0usize); skel.len()];
        for (f, (p, q)) in clip.poses.iter().zip(&again.poses).enumerate() {
            for (j, (x, y)) in skel.joint_positions(p).iter().zip(skel.joint_positions(q)).enumerate() {
                if x.distance(y) > per_joint[j].0 {
                    per_joint[j] = (x.distance(y), f);
                }
            }
        }
        let legs = [Joint::LeftUpLeg, Joint::RightUpLeg].map(|j| j.index()..j.index() + 4);
        let (mut legs_worst, mut body_worst) = (0.0f32, 0.0f32);
        for (j, &(e, _)) in per_joint.iter().enumerate() {
            if legs.iter().any(|l| l.contains(&j)) {
                legs_worst = legs_worst.max(e);
            } else {
                body_worst = body_worst.max(e);
            }
        }
        eprintln!(
            "canonical BVH '{}': BVH worst {bvh_worst:.2e} m; retargeted again: worst {worst:.4} m (legs), \
             {body_worst:.4} m (the rest), mean {mean:.4} m; floor shift {:+.4} m, skating {:.2}/{:.2}/{:.2} cm/frame",
            clip.name, r.floor_shift, r.skate_source, r.skate_solved, r.skate_final
        );
        let mut order: Vec<usize> = (0..skel.len()).collect();
        order.sort_by(|&a, &b| per_joint[b].0.total_cmp(&per_joint[a].0));
        for &j in &order[..4] {
            eprintln!("  {:<14} worst {:.4} m at frame {}", skel.names[j], per_joint[j].0, per_joint[j].1);
        }
        // The solve is near the identity (the Hips frame is rebuilt from hip and spine landmarks that
        // other joints place, so the torso may turn slightly) ...
        assert!(body_worst < 0.02, "'{}': retargeting the canonical clip moved a joint {body_worst} m", clip.name);
        assert!(mean < 0.015, "'{}': mean joint error {mean} m", clip.name);
        // ... but the foot lock is not idempotent: its ease in and out around planted runs pulls a
        // swinging foot towards the pin again, up to 8 cm on a Bandai walk (ik::lock_feet).
        assert!(legs_worst < 0.12, "'{}': retargeting the canonical clip moved a leg joint {legs_worst} m", clip.name);
    }
}

#[test]
fn bad_clips_and_files_are_refused_clearly() {
    let model = BodyModel::canonical();
    let mut clip = synthetic_clip(0.5);
    clip.poses.clear();
    assert!(matches!(clip_to_glb(&clip, model, None), Err(GlbExportError::Empty { .. })));

    let mut clip = synthetic_clip(0.5);
    clip.poses[3].root.y = f32::NAN;
    let e = clip_to_glb(&clip, model, None).unwrap_err();
    assert!(matches!(e, GlbExportError::Pose { frame: 3, .. }), "{e}");
    let mut clip = synthetic_clip(0.5);
    clip.poses[2].rotations.pop();
    assert!(matches!(clip_to_glb(&clip, model, None), Err(GlbExportError::Pose { frame: 2, .. })));
    let mut clip = synthetic_clip(0.5);
    clip.labels.pop();
    assert!(matches!(clip_to_glb(&clip, model, None), Err(GlbExportError::Clip { .. })));
    // Unlabelled clips are fine.
    let mut clip = synthetic_clip(0.5);
    (clip.labels, clip.contacts) = (Vec::new(), Vec::new());
    let (_, poses) = glb_to_poses(&clip_to_glb(&clip, model, None).unwrap()).unwrap();
    assert_eq!(poses.len(), clip.frame_count());

    let e = glb_to_poses(b"glTF\x02\x00\x00\x00garbage").unwrap_err();
    assert!(matches!(e, GlbImportError::Parse(_)), "{e}");
    let room = scenewalk::scene::export::to_glb(&default_scene()).unwrap();
    let e = glb_to_poses(&room).unwrap_err();
    assert!(matches!(e, GlbImportError::NoSkin) && e.to_string().contains("no skin"), "{e}");
    let body = std::fs::read(root().join("assets/body/body.glb")).unwrap();
    let e = glb_to_poses(&body).unwrap_err();
    assert!(matches!(e, GlbImportError::NoAnimation) && e.to_string().contains("no animation"), "{e}");
}

#[test]
fn single_frame_clips_export() {
    let clip = synthetic_clip(0.1).slice(0..1, "one frame".into());
    let glb = clip_to_glb(&clip, BodyModel::canonical(), None).unwrap();
    let (_, poses) = glb_to_poses(&glb).unwrap();
    assert!(joint_error(&clip.poses, &poses).0 < 1e-5);
}

fn scenewalk(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_scenewalk")).args(args).output().expect("run scenewalk")
}

#[test]
fn cli_retarget_writes_glb_bvh_and_json() {
    let Some(input) = data_file(BANDAI_WALK) else { return };
    let dir = common::TempDir::new("motion-export-cli");
    let input = input.to_str().unwrap();
    let (glb, bvh, json) = (dir.0.join("walk.glb"), dir.0.join("walk.bvh"), dir.0.join("walk.json"));

    let out = scenewalk(&["motion", "retarget", input, "--out", glb.to_str().unwrap(), "--scene-default"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for needle in ["bandai-namco", "scale", "floor shift", "skating", "source", "solved", "final", "wrote"] {
        assert!(stdout.contains(needle), "'{needle}' missing from:\n{stdout}");
    }
    let (names, poses) = glb_to_poses(&std::fs::read(&glb).unwrap()).expect("the GLB reads back");
    assert_eq!((names.len(), poses.len() > 30), (JOINT_NAMES.len(), true));
    let json_glb = glb_json(&std::fs::read(&glb).unwrap());
    assert!(json_glb["asset"]["copyright"].as_str().is_some_and(|c| c.contains("Bandai")), "{}", json_glb["asset"]);
    common::validate_gltf(&glb);

    let out = scenewalk(&["motion", "retarget", input, "--out", bvh.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let back = load_source(&bvh, &LoadOptions::default()).expect("the BVH loads");
    assert_eq!((back.skeleton.joints.len(), back.frame_count()), (JOINT_NAMES.len(), poses.len()));

    let out = scenewalk(&["motion", "retarget", input, "--out", json.to_str().unwrap(), "--content", "walk"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(v["labels"].as_array().map(Vec::len), Some(poses.len()));
    assert_eq!(v["contacts"].as_array().map(Vec::len), Some(poses.len()));
    assert_eq!(v["report"]["family"], "bandai-namco");
    assert!(v["report"]["skate_final"].is_number());

    for (args, needle) in [
        (vec!["motion", "retarget", input, "--out", "x.fbx"], "expected a .glb, .bvh or .json"),
        (vec!["motion", "retarget", input, "--out", "x.bvh", "--scene-default"], "--scene-default"),
        (vec!["motion", "retarget", "/nonexistent/a.bvh", "--out", "x.glb"], "nonexistent"),
    ] {
        let out = scenewalk(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && stderr.contains(needle), "{args:?}: {stderr}");
    }
}
