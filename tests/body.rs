//! The canonical body asset (`assets/body/`, made by `tools/convert_body.py`) and `scenewalk::body`:
//! the GLB loads as the 31-joint canonical skeleton, passes the Khronos validator, has a human size in
//! the canonical frame, skins and poses as hand computations say, and broken files are refused clearly.
//!
//! The validator test needs node and `web/node_modules/gltf-validator` (scripts/install-deps.sh).

mod common;

use std::f32::consts::{FRAC_1_SQRT_2, FRAC_PI_2, PI};
use std::path::Path;

use glam::{Quat, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use scenewalk::body::{
    BodyError, BodyModel, BodyPart, JOINT_COUNT, JOINT_NAMES, JOINT_PARENTS, Joint, Pose, Skeleton, rot6d, skin_cpu,
};

const GLB: &str = "assets/body/body.glb";
const POINTS: &str = "assets/body/body_points.json";

fn asset(path: &str) -> Vec<u8> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    std::fs::read(&path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()))
}

fn points_json() -> String {
    String::from_utf8(asset(POINTS)).expect("UTF-8")
}

#[test]
fn glb_loads_as_the_canonical_skeleton() {
    let model = BodyModel::from_glb(&asset(GLB), &points_json()).expect("the body GLB loads");
    assert_eq!(&model, BodyModel::canonical(), "the embedded copy is the file on disk");
    let skel = &model.skeleton;
    assert_eq!(skel.len(), JOINT_COUNT);
    assert_eq!(skel.names, JOINT_NAMES);
    assert_eq!(skel.parents, JOINT_PARENTS);
    assert_eq!(skel.index("Head"), Some(Joint::Head.index()));
    assert_eq!(skel.parent(Joint::LThumb.index()), Some(Joint::LeftHand.index()));
    assert_eq!((skel.index("Nope"), skel.parent(0), skel.parent(99)), (None, None, None));
    // End sites exactly on the leaves: head top, toe tips, finger and thumb tips.
    for j in 0..JOINT_COUNT {
        let leaf = !skel.parents.contains(&Some(j));
        assert_eq!(skel.end_sites[j].is_some(), leaf, "{}", skel.names[j]);
    }
    let rest = skel.rest_positions();
    let head_top = rest[Joint::Head.index()] + skel.end_sites[Joint::Head.index()].expect("head end site");
    let top = model.positions.iter().map(|p| p[1]).fold(f32::MIN, f32::max);
    assert!((head_top.y - top).abs() < 0.02, "head end site {head_top} vs mesh top {top}");
    assert_eq!((model.vertex_count(), model.triangle_count()), (13_380, 26_756));
    assert_eq!(model.normals.len(), model.vertex_count());
}

#[test]
fn body_is_human_sized_in_the_canonical_frame() {
    let model = BodyModel::canonical();
    let y = |p: &[f32; 3]| p[1];
    let top = model.positions.iter().map(y).fold(f32::MIN, f32::max);
    let bottom = model.positions.iter().map(y).fold(f32::MAX, f32::min);
    assert!((1.6..1.9).contains(&top), "height {top} m");
    assert!(bottom.abs() < 1e-6, "feet at y = {bottom}");
    let rest = model.skeleton.rest_positions();
    let at = |j: Joint| rest[j.index()];
    // Facing +Z: toes ahead of ankles. The character's left on +X.
    assert!(at(Joint::LeftToeBase).z > at(Joint::LeftFoot).z + 0.08);
    assert!(at(Joint::LeftUpLeg).x > 0.05 && at(Joint::RightUpLeg).x < -0.05);
    assert!(at(Joint::LeftHand).x > 0.3 && at(Joint::Head).y > 1.4);
    assert!((0.8..1.0).contains(&at(Joint::Hips).y), "hips at {}", at(Joint::Hips));
    // Normals point outwards: at the crown up, at the soles down.
    let highest = model.positions.iter().position(|p| p[1] == top).expect("a top vertex");
    assert!(model.normals[highest][1] > 0.9);
}

#[test]
fn rest_pose_skinning_reproduces_the_rest_mesh() {
    let model = BodyModel::canonical();
    let (positions, normals) = skin_cpu(model, &model.skeleton.skin_matrices(&Pose::rest(&model.skeleton)));
    let worst = positions.iter().zip(&model.positions).map(|(p, r)| (*p - Vec3::from(*r)).length()).fold(0.0, f32::max);
    assert!(worst < 1e-6, "rest skinning moved a vertex by {worst} m");
    let worst = normals.iter().zip(&model.normals).map(|(n, r)| (*n - Vec3::from(*r)).length()).fold(0.0, f32::max);
    assert!(worst < 1e-5, "rest skinning turned a normal by {worst}");
}

#[test]
fn raising_the_thigh_puts_the_knee_in_front_of_the_hip() {
    let skel = Skeleton::canonical();
    let (hip, knee) = (Joint::LeftUpLeg.index(), Joint::LeftLeg.index());
    let mut pose = Pose::rest(skel);
    // -90 degrees about X: the thigh, pointing down (-Y), turns to point forwards (+Z).
    pose.rotations[hip] = Quat::from_rotation_x(-FRAC_PI_2);
    let rest = skel.rest_positions();
    let d = rest[knee] - rest[hip];
    let expected = rest[hip] + Vec3::new(d.x, d.z, -d.y);
    let got = skel.joint_positions(&pose)[knee];
    assert!((got - expected).length() < 1e-6, "knee {got}, by hand {expected}");
    assert!(got.z - rest[hip].z > 0.35 && (got.y - rest[hip].y).abs() < 0.05);
    // The skin follows: the knee's vertices move forward too.
    let model = BodyModel::canonical();
    let (posed, _) = skin_cpu(model, &skel.skin_matrices(&pose));
    let near_knee = (0..model.vertex_count())
        .min_by(|&a, &b| {
            let da = Vec3::from(model.positions[a]).distance(rest[knee]);
            da.total_cmp(&Vec3::from(model.positions[b]).distance(rest[knee]))
        })
        .expect("vertices");
    assert!(posed[near_knee].distance(got) < 0.1, "the knee's skin stays at the knee");
}

#[test]
fn rot6d_round_trips_random_rotations() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    for _ in 0..2000 {
        let q = Quat::from_xyzw(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        );
        if q.length() < 0.1 {
            continue;
        }
        let q = q.normalize();
        let r = rot6d::to_quat(&rot6d::from_quat(q));
        assert!(r.dot(q).abs() > 1.0 - 1e-6, "{q} -> {r}");
        // The columns really are the matrix columns.
        let six = rot6d::from_quat(q);
        assert!(Vec3::new(six[0], six[1], six[2]).abs_diff_eq(q * Vec3::X, 1e-6));
        assert!(Vec3::new(six[3], six[4], six[5]).abs_diff_eq(q * Vec3::Y, 1e-6));
    }
    // Gram-Schmidt projects a network's non-orthogonal output onto a rotation.
    let r = rot6d::to_quat(&[2.0, 0.0, 0.0, 0.3, 5.0, 0.0]);
    assert!(r.abs_diff_eq(Quat::IDENTITY, 1e-6), "{r}");
}

#[test]
fn heading_is_the_yaw_of_rotate_about_y() {
    let rest = Pose::rest(Skeleton::canonical());
    for k in -8..8 {
        let a = k as f32 * PI / 8.0;
        let h = rest.rotate_about_y(a).heading();
        let d = (h - a + PI).rem_euclid(2.0 * PI) - PI;
        assert!(d.abs() < 1e-5, "rotate_about_y({a}).heading() = {h}");
    }
    // Pitch and roll do not change the heading.
    let mut pose = rest.clone();
    pose.rotations[0] = Quat::from_rotation_y(1.2) * Quat::from_rotation_x(0.4) * Quat::from_rotation_z(-0.3);
    assert!((pose.heading() - 1.2).abs() < 0.05, "{}", pose.heading());
}

#[test]
fn every_part_has_points() {
    let points = &BodyModel::canonical().points;
    for part in BodyPart::ALL {
        assert!(points.count(part) >= 40, "{} has {} points", part.name(), points.count(part));
    }
    let model = BodyModel::canonical();
    let rest = model.skeleton.rest_positions();
    let set = model.point_set(&Pose::rest(&model.skeleton));
    let base = Vec3::new(rest[0].x, 0.0, rest[0].z);
    // Parts sit where their names say (rest pose, body frame).
    let mean = |part: BodyPart| {
        let ps: Vec<Vec3> = set.iter().filter(|(_, l)| *l == part.label()).map(|(p, _)| *p + base).collect();
        ps.iter().sum::<Vec3>() / ps.len() as f32
    };
    assert!(mean(BodyPart::LeftFoot).y < 0.1 && mean(BodyPart::LeftFoot).x > 0.05);
    assert!(mean(BodyPart::RightFoot).x < -0.05);
    assert!(mean(BodyPart::Head).y > 1.45);
    assert!(mean(BodyPart::Back).z < rest[Joint::Spine.index()].z, "the back points are behind the spine");
    assert!(mean(BodyPart::Pelvis).z < rest[0].z, "the pelvis points are mostly buttocks");
    assert!(mean(BodyPart::LeftHand).distance(rest[Joint::LeftHand.index()]) < 0.1);
}

// ---- broken files ----

/// `bytes` (a GLB) with its JSON chunk and binary chunk edited.
fn edit_glb(bytes: &[u8], edit: impl FnOnce(&mut serde_json::Value, &mut Vec<u8>)) -> Vec<u8> {
    let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().expect("4 bytes")) as usize;
    let json_len = u32_at(12);
    let mut json: serde_json::Value = serde_json::from_slice(&bytes[20..20 + json_len]).expect("JSON chunk");
    let bin_at = 20 + json_len;
    let mut bin = bytes[bin_at + 8..bin_at + 8 + u32_at(bin_at)].to_vec();
    edit(&mut json, &mut bin);
    let mut text = serde_json::to_vec(&json).expect("JSON");
    text.resize(text.len().next_multiple_of(4), b' ');
    bin.resize(bin.len().next_multiple_of(4), 0);
    let mut out = Vec::new();
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend(((12 + 8 + text.len() + 8 + bin.len()) as u32).to_le_bytes());
    out.extend((text.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(text);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(b"BIN\0");
    out.extend(bin);
    out
}

fn load_edited(edit: impl FnOnce(&mut serde_json::Value, &mut Vec<u8>)) -> Result<BodyModel, BodyError> {
    BodyModel::from_glb(&edit_glb(&asset(GLB), edit), &points_json())
}

#[test]
fn an_unchanged_rewrite_still_loads() {
    assert!(load_edited(|_, _| {}).is_ok());
}

#[test]
fn broken_glbs_are_refused_with_the_reason() {
    let bytes = asset(GLB);
    assert!(matches!(BodyModel::from_glb(&bytes[..100], &points_json()), Err(BodyError::Parse(_))));
    assert!(matches!(BodyModel::from_glb(b"not a glb", &points_json()), Err(BodyError::Parse(_))));

    let no_skin = load_edited(|j, _| {
        j["nodes"][31].as_object_mut().expect("mesh node").remove("skin");
        j.as_object_mut().expect("root").remove("skins");
    });
    assert!(matches!(no_skin, Err(BodyError::NoSkinnedMesh)), "{no_skin:?}");

    let short = load_edited(|j, _| {
        j["skins"][0]["joints"].as_array_mut().expect("joints").pop();
        j["accessors"][5]["count"] = 30.into();
    });
    assert!(matches!(short, Err(BodyError::JointCount { found: 30, expected: 31 })), "{short:?}");

    let renamed = load_edited(|j, _| j["nodes"][16]["name"] = "Skull".into());
    let e = renamed.expect_err("a renamed joint");
    assert!(matches!(e, BodyError::JointName { index: 16, .. }) && e.to_string().contains("Skull"), "{e}");

    // The thumb moved under the forearm.
    let reparented = load_edited(|j, _| {
        let children = j["nodes"][20]["children"].as_array_mut().expect("hand children");
        children.retain(|c| c != 23);
        j["nodes"][19]["children"].as_array_mut().expect("forearm children").push(23.into());
    });
    let e = reparented.expect_err("a moved thumb");
    assert!(matches!(e, BodyError::JointParent { joint: "LThumb", .. }), "{e}");
    assert!(e.to_string().contains("LeftForeArm") && e.to_string().contains("LeftHand"), "{e}");

    let quarter_turn = serde_json::json!([0.0, 0.0, FRAC_1_SQRT_2, FRAC_1_SQRT_2]);
    let rotated = load_edited(|j, _| j["nodes"][3]["rotation"] = quarter_turn);
    assert!(matches!(rotated, Err(BodyError::RestFrame { joint: "LeftLeg", .. })), "{rotated:?}");

    let no_normals = load_edited(|j, _| {
        j["meshes"][0]["primitives"][0]["attributes"].as_object_mut().expect("attributes").remove("NORMAL");
    });
    assert!(matches!(no_normals, Err(BodyError::MissingAttribute("NORMAL"))), "{no_normals:?}");

    let heavy = load_edited(|j, bin| {
        // WEIGHTS_0 of vertex 0, first weight, set to 1.5.
        let view = j["accessors"][3]["bufferView"].as_u64().expect("view") as usize;
        let at = j["bufferViews"][view]["byteOffset"].as_u64().expect("offset") as usize;
        bin[at..at + 4].copy_from_slice(&1.5f32.to_le_bytes());
    });
    assert!(matches!(heavy, Err(BodyError::Weights { vertex: 0, .. })), "{heavy:?}");

    let moved_bind = load_edited(|j, bin| {
        // Joint 4's inverse bind matrix, translation x.
        let view = j["accessors"][5]["bufferView"].as_u64().expect("view") as usize;
        let at = j["bufferViews"][view]["byteOffset"].as_u64().expect("offset") as usize + 4 * 64 + 48;
        bin[at..at + 4].copy_from_slice(&0.5f32.to_le_bytes());
    });
    assert!(matches!(moved_bind, Err(BodyError::RestFrame { joint: "LeftFoot", .. })), "{moved_bind:?}");
}

#[test]
fn points_that_do_not_fit_the_mesh_are_refused() {
    let bytes = asset(GLB);
    let mut json: serde_json::Value = serde_json::from_str(&points_json()).expect("points JSON");
    json["vertices"][0] = 13_380.into();
    let e = BodyModel::from_glb(&bytes, &json.to_string()).expect_err("a vertex beyond the mesh");
    assert!(matches!(e, BodyError::Points(_)) && e.to_string().contains("13380"), "{e}");
    json["vertices"][0] = 0.into();
    json["labels"].as_array_mut().expect("labels").pop();
    assert!(matches!(BodyModel::from_glb(&bytes, &json.to_string()), Err(BodyError::Points(_))));
}

#[test]
fn the_khronos_validator_accepts_body_glb() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let report = common::validate_gltf(&root.join(GLB));
    assert_eq!(report["numWarnings"], 0, "validator warnings:\n{report:#}");
    assert_eq!(report["info"]["hasSkins"], true);
    assert_eq!(report["info"]["totalVertexCount"], 13_380);
    let size = std::fs::metadata(root.join(GLB)).expect("body.glb").len();
    assert!(size < 2 << 20, "body.glb is {size} bytes, over 2 MiB");
}
