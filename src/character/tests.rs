//! The canonical body written as a user's GLB (CMU names) is the simplest rig there is: it must map
//! onto itself, fit to itself, and drive its own mesh exactly; turned round or with its sides' names
//! swapped, the geometry must still find its front and its left.

use glam::{Quat, Vec3};

use super::*;
use crate::body::{JOINT_NAMES, Joint, Pose};
use crate::motion::clip::{Clip, ClipMeta};

fn as_glb(model: &BodyModel) -> Vec<u8> {
    let clip = Clip {
        name: "rest".into(),
        meta: ClipMeta::made_up("rest"),
        poses: vec![Pose::rest(&model.skeleton)],
        labels: Vec::new(),
        contacts: Vec::new(),
    };
    crate::motion::clip_to_glb(&clip, model, None).unwrap()
}

fn turned(model: &BodyModel, angle: f32) -> BodyModel {
    let q = Quat::from_rotation_y(angle);
    let mut m = model.clone();
    m.skeleton.offsets.iter_mut().for_each(|o| *o = q * *o);
    m.positions.iter_mut().for_each(|p| *p = (q * Vec3::from(*p)).to_array());
    m.normals.iter_mut().for_each(|p| *p = (q * Vec3::from(*p)).to_array());
    m
}

fn a_pose() -> Pose {
    let skel = &BodyModel::canonical().skeleton;
    let mut p = Pose::rest(skel);
    p.root += Vec3::new(0.4, -0.05, 1.0);
    p.rotations[0] = Quat::from_rotation_y(0.7) * Quat::from_rotation_x(0.1);
    p.rotations[Joint::LeftUpLeg as usize] = Quat::from_rotation_x(-0.9);
    p.rotations[Joint::LeftLeg as usize] = Quat::from_rotation_x(1.1);
    p.rotations[Joint::Spine as usize] = Quat::from_rotation_z(0.2);
    p.rotations[Joint::RightArm as usize] = Quat::from_rotation_z(-0.6) * Quat::from_rotation_y(0.3);
    p.rotations[Joint::Head as usize] = Quat::from_rotation_y(0.4);
    p
}

#[test]
fn the_canonical_body_as_a_rig_maps_fits_and_drives_itself() {
    let canon = BodyModel::canonical();
    let c = Character::from_glb("canonical", &as_glb(canon)).unwrap();
    for (j, name) in JOINT_NAMES.iter().enumerate() {
        assert_eq!(c.map.rig_of[j].map(|r| c.rig.joints[r].name.as_str()), Some(*name), "{name}");
    }
    assert!(c.map.notes.is_empty(), "{:?}", c.map.notes);
    // The pelvis is put over the origin; everything else is the canonical skeleton.
    assert!((c.body.skeleton.offsets[0].y - canon.skeleton.offsets[0].y).abs() < 1e-4);
    for (j, (a, b)) in c.body.skeleton.offsets.iter().zip(&canon.skeleton.offsets).enumerate().skip(1) {
        assert!(a.distance(*b) < 1e-4, "joint {}: {a} against {b}", JOINT_NAMES[j]);
    }
    let shift = Vec3::new(0.0, 0.0, canon.skeleton.offsets[0].z);
    let worst =
        c.body.positions.iter().zip(&canon.positions).map(|(a, b)| (Vec3::from(*a) + shift).distance(Vec3::from(*b)));
    assert!(worst.fold(0.0, f32::max) < 1e-4);
    assert!((c.height() - 1.6).abs() < 0.2, "height {}", c.height());
}

/// Skinning the rig with `rig_pose` must give the mesh skinning the fitted body gives.
fn assert_drives_alike(c: &Character, pose: &Pose) {
    let (body, _) = crate::body::skin_cpu(&c.body, &c.body.skeleton.skin_matrices(pose));
    let rig_body = c.rig_body();
    let (rig, _) = crate::body::skin_cpu(&rig_body, &rig_body.skeleton.skin_matrices(&c.rig_pose(pose)));
    let worst = body.iter().zip(&rig).map(|(a, b)| a.distance(*b)).fold(0.0, f32::max);
    assert!(worst < 2e-3, "the rig's mesh is {worst} m from the fitted body's");
}

#[test]
fn a_rig_facing_away_is_turned_to_face_forward_and_driven_alike() {
    let canon = BodyModel::canonical();
    let c = Character::from_glb("turned", &as_glb(&turned(canon, std::f32::consts::PI))).unwrap();
    assert!(c.map.notes.is_empty(), "{:?}", c.map.notes);
    for (a, b) in c.body.skeleton.offsets.iter().zip(&canon.skeleton.offsets).skip(1) {
        assert!(a.distance(*b) < 1e-3, "{a} against {b}");
    }
    assert_drives_alike(&c, &a_pose());
    let rig_world = c.rig_world(&a_pose());
    let fitted = c.body.skeleton.joint_positions(&a_pose());
    for (j, r) in c.map.rig_of.iter().enumerate() {
        let r = r.unwrap();
        assert!(rig_world[r].1.distance(fitted[j]) < 1e-3, "{}", JOINT_NAMES[j]);
    }
}

#[test]
fn sides_named_the_wrong_way_round_are_swapped_by_position() {
    let mut model = BodyModel::canonical().clone();
    for name in &mut model.skeleton.names {
        let joint = Joint::ALL.into_iter().find(|j| j.name() == name).unwrap();
        *name = joint.mirrored().name().to_string();
    }
    let c = Character::from_glb("mirrored", &as_glb(&model)).unwrap();
    assert_eq!(c.map.notes.len(), 2, "{:?}", c.map.notes);
    let left_knee = c.map.get(Joint::LeftLeg).unwrap();
    assert_eq!(c.rig.joints[left_knee].name, "RightLeg");
    assert!(c.body.skeleton.rest_positions()[Joint::LeftLeg as usize].x > 0.0);
}

#[test]
fn a_skeleton_without_legs_is_refused_with_what_is_missing() {
    let c = Character::from_glb("canonical", &as_glb(BodyModel::canonical())).unwrap();
    let mut map = c.map.clone();
    map.set(Joint::LeftLeg, None);
    let e = c.remapped(map).unwrap_err().to_string();
    assert!(e.contains("LeftLeg"), "{e}");
}

#[test]
fn a_file_without_a_skin_is_no_character() {
    let bytes = crate::scene::export::to_glb(&crate::scene::procedural::default_scene()).unwrap();
    assert!(matches!(Character::from_glb("room", &bytes), Err(CharacterError::NoSkinnedMesh)));
    assert!(matches!(Character::from_glb("junk", b"not a glb"), Err(CharacterError::Parse(_))));
}

#[test]
fn body_points_cover_every_part_on_the_fitted_mesh() {
    let c = Character::from_glb("canonical", &as_glb(BodyModel::canonical())).unwrap();
    for part in crate::body::BodyPart::ALL {
        assert!(c.body.points.count(part) >= 20, "{part:?}: {}", c.body.points.count(part));
    }
}
