//! A canonical [`Clip`] as an animated, skinned GLB that glTF viewers play (and the Khronos validator
//! accepts with zero errors).
//!
//! - One node per joint, named after it, translated by its rest offset (rest frames are world aligned,
//!   so nodes carry no rest rotation), with `extras.end_site` like `assets/body/body.glb`; the root
//!   joint and the body mesh node are the scene's roots (a skinned mesh node has no transform).
//! - The skinned body: POSITION, NORMAL, JOINTS_0 (u8), WEIGHTS_0, indices, the skin's inverse bind
//!   matrices `translate(-rest position)`, one material.
//! - One animation named after the clip: a LINEAR rotation channel per joint and a translation channel
//!   for the root, keys at `k / 30` s; quaternion signs are kept continuous so that any interpolation
//!   takes the short way. Labels and contacts go in the animation's extras, the clip's provenance
//!   (name, [`ClipMeta`](super::clip::ClipMeta), frame rate) in `asset.extras`, its licence in
//!   `asset.copyright`.
//! - Optionally a scene's objects as static nodes ([`crate::scene::export`]).

use glam::{Mat4, Quat, Vec3};
use gltf_json as json;
use json::validation::Checked::Valid;
use serde_json::json as value;

use super::clip::{Clip, FPS};
use crate::body::BodyModel;
use crate::scene::glb_write::{AccessorSpec, ExtrasOf, GlbWriter, bounds, le_f32s, triangles};
use crate::scene::{Scene, SceneError, export::push_scene};

/// The body's colour (as in `assets/body/body.glb`; the model does not carry its material).
const SKIN_COLOR: [f32; 4] = [0.62, 0.55, 0.52, 1.0];

#[derive(Debug, thiserror::Error)]
pub enum GlbExportError {
    #[error("clip '{clip}' has no frames")]
    Empty { clip: String },
    #[error("clip '{clip}', frame {frame}: {reason}")]
    Pose { clip: String, frame: usize, reason: String },
    #[error("clip '{clip}': {reason}")]
    Clip { clip: String, reason: String },
    #[error("the body model is inconsistent: {0}")]
    Model(String),
    #[error("the scene: {0}")]
    Scene(#[from] SceneError),
    #[error("encoding the GLB: {0}")]
    Encode(String),
}

/// Encode `clip` (poses on `model.skeleton`) as a GLB with the skinned body playing it, in `scene`
/// when one is given.
pub fn clip_to_glb(clip: &Clip, model: &BodyModel, scene: Option<&Scene>) -> Result<Vec<u8>, GlbExportError> {
    clip_to_glb_moving(clip, model, scene, &[])
}

/// [`clip_to_glb`] with objects of `scene` moving as `moved` says (clip 0: `clip`).
pub fn clip_to_glb_moving(
    clip: &Clip,
    model: &BodyModel,
    scene: Option<&Scene>,
    moved: &[MovedObject],
) -> Result<Vec<u8>, GlbExportError> {
    let skin = SkinMaterial { name: "skin".into(), color: SKIN_COLOR, indices: 0..model.indices.len() };
    clips_to_glb(std::slice::from_ref(clip), model, &[skin], scene, moved)
}

/// An object of the scene that moves in one of the clips (a chair a character pulls out): its
/// offset from where the scene has it, per frame of that clip (the node's translation).
#[derive(Clone, Debug)]
pub struct MovedObject {
    /// Index into the scene's objects.
    pub object: usize,
    /// Index into the clips.
    pub clip: usize,
    pub offsets: Vec<Vec3>,
}

/// One material of a skinned body: its base colour over a range of the body's index list.
#[derive(Clone, Debug)]
pub struct SkinMaterial {
    pub name: String,
    /// Linear RGBA.
    pub color: [f32; 4],
    pub indices: std::ops::Range<usize>,
}

/// Encode `clips` (poses on `model.skeleton`, one animation each, named after the clip) as one GLB of
/// the skinned body with `materials`, in `scene` when one is given, its `moved` objects moving in
/// their clips' animations. Provenance is the first clip's.
pub fn clips_to_glb(
    clips: &[Clip],
    model: &BodyModel,
    materials: &[SkinMaterial],
    scene: Option<&Scene>,
    moved: &[MovedObject],
) -> Result<Vec<u8>, GlbExportError> {
    let first = clips.first().ok_or_else(|| GlbExportError::Empty { clip: "(no clip)".into() })?;
    for clip in clips {
        check_clip(clip, model.skeleton.len())?;
    }
    check_model(model)?;
    if let Some(m) = materials.iter().find(|m| m.indices.end > model.indices.len() || m.indices.len() % 3 != 0) {
        return Err(GlbExportError::Model(format!("material {} covers no whole triangles of the body", m.name)));
    }
    let mut w = GlbWriter::new();
    let joints = push_joints(&mut w, model);
    let body = push_body(&mut w, model, materials, &joints);
    let animations: Vec<_> = clips.iter().map(|clip| push_animation(&mut w, clip, &joints)).collect();

    let skel = &model.skeleton;
    let mut roots: Vec<_> = (0..skel.len()).filter(|&j| skel.parent(j).is_none()).map(|j| joints[j]).collect();
    roots.push(body);
    if let Some(scene) = scene {
        let nodes = push_scene(&mut w, scene)?;
        for m in moved {
            let (Some(&node), Some(&animation)) = (nodes.get(m.object), animations.get(m.clip)) else { continue };
            push_translation(&mut w, animation, node, &m.offsets);
        }
        roots.extend(nodes);
    }
    w.root.asset.copyright = (!first.meta.licence.is_empty()).then(|| format!("motion: {}", first.meta.licence));
    let meta = serde_json::to_value(&first.meta).map_err(|e| GlbExportError::Encode(e.to_string()))?;
    let names: Vec<&str> = clips.iter().map(|c| c.name.as_str()).collect();
    let extras = value!({
        "clip": first.name,
        "clips": names,
        "meta": meta,
        "fps": FPS,
        "frames": first.frame_count(),
        "units": "metres",
        "up": "+Y",
        "facing": "+Z",
    });
    w.set_extras(ExtrasOf::Asset, extras);
    w.finish(&first.name, roots).map_err(GlbExportError::Encode)
}

fn check_clip(clip: &Clip, joints: usize) -> Result<(), GlbExportError> {
    let name = || clip.name.clone();
    if clip.poses.is_empty() {
        return Err(GlbExportError::Empty { clip: name() });
    }
    for (frame, pose) in clip.poses.iter().enumerate() {
        let bad = |reason: String| GlbExportError::Pose { clip: name(), frame, reason };
        if pose.rotations.len() != joints {
            return Err(bad(format!("{} rotations for a body of {joints} joints", pose.rotations.len())));
        }
        if !pose.root.is_finite() {
            return Err(bad(format!("non-finite root position {}", pose.root)));
        }
        if let Some(j) = pose.rotations.iter().position(|q| !q.is_finite() || q.length_squared() < 1e-12) {
            return Err(bad(format!("joint {j} has a degenerate rotation {}", pose.rotations[j])));
        }
    }
    // Labels and contacts may be absent (an unlabelled clip), never partial.
    for (what, len) in [("labels", clip.labels.len()), ("contacts", clip.contacts.len())] {
        if len != 0 && len != clip.poses.len() {
            let reason = format!("{len} {what} for {} frames", clip.poses.len());
            return Err(GlbExportError::Clip { clip: name(), reason });
        }
    }
    Ok(())
}

/// What a skin needs and the loader checks for the canonical body, checked for any model.
fn check_model(model: &BodyModel) -> Result<(), GlbExportError> {
    let skel = &model.skeleton;
    let (n, joints) = (model.positions.len(), skel.len());
    if joints == 0 || joints > 256 {
        return Err(GlbExportError::Model(format!("{joints} joints (1 to 256 fit u8 JOINTS_0)")));
    }
    if skel.parents.len() != joints || skel.offsets.len() != joints {
        return Err(GlbExportError::Model("the skeleton's names, parents and offsets differ in length".into()));
    }
    if let Some(j) = (0..joints).find(|&j| skel.parent(j).is_some_and(|p| p >= j)) {
        return Err(GlbExportError::Model(format!("joint {j} comes before its parent")));
    }
    if n == 0 || model.normals.len() != n || model.joints.len() != n || model.weights.len() != n {
        return Err(GlbExportError::Model("vertex attributes are missing or differ in length".into()));
    }
    if model.indices.is_empty() || !model.indices.len().is_multiple_of(3) {
        return Err(GlbExportError::Model(format!("{} indices are no triangle list", model.indices.len())));
    }
    if let Some(i) = model.indices.iter().find(|&&i| i as usize >= n) {
        return Err(GlbExportError::Model(format!("index {i} is beyond the {n} vertices")));
    }
    if let Some(v) = model.joints.iter().position(|js| js.iter().any(|&j| j as usize >= joints)) {
        return Err(GlbExportError::Model(format!("vertex {v} refers to a joint beyond the {joints}")));
    }
    let finite = |a: &[[f32; 3]]| a.iter().flatten().all(|c| c.is_finite());
    if !finite(&model.positions) || !finite(&model.normals) || !skel.offsets.iter().all(|o| o.is_finite()) {
        return Err(GlbExportError::Model("non-finite positions, normals or offsets".into()));
    }
    Ok(())
}

/// The joint nodes, children listed, end sites as extras.
fn push_joints(w: &mut GlbWriter, model: &BodyModel) -> Vec<json::Index<json::Node>> {
    let skel = &model.skeleton;
    // Joint j becomes node `first + j`.
    let first = w.root.nodes.len() as u32;
    let mut children: Vec<Vec<json::Index<json::Node>>> = vec![Vec::new(); skel.len()];
    for j in 0..skel.len() {
        if let Some(p) = skel.parent(j) {
            children[p].push(json::Index::new(first + j as u32));
        }
    }
    let mut nodes = Vec::with_capacity(skel.len());
    for (j, children) in children.into_iter().enumerate() {
        let node = w.root.push(json::Node {
            name: Some(skel.names[j].clone()),
            translation: Some(skel.offsets[j].to_array()),
            children: (!children.is_empty()).then_some(children),
            ..Default::default()
        });
        if let Some(end) = skel.end_sites.get(j).copied().flatten() {
            w.set_extras(ExtrasOf::Node(node), value!({ "end_site": end.to_array() }));
        }
        nodes.push(node);
    }
    nodes
}

/// The skinned mesh node (mesh, skin, material).
fn push_body(
    w: &mut GlbWriter,
    model: &BodyModel,
    materials: &[SkinMaterial],
    joints: &[json::Index<json::Node>],
) -> json::Index<json::Node> {
    use json::accessor::{ComponentType as C, Type as T};
    use json::buffer::Target::{ArrayBuffer, ElementArrayBuffer};
    let spec = |type_, component, target, bounds| AccessorSpec { type_, component, target: Some(target), bounds };
    let n = model.positions.len();

    let positions = w.push_accessor(
        &le_f32s(model.positions.iter().flatten().copied()),
        n,
        spec(T::Vec3, C::F32, ArrayBuffer, Some(bounds(model.positions.iter().copied()))),
    );
    // Unit normals, as glTF requires.
    let normals: Vec<f32> =
        model.normals.iter().flat_map(|v| Vec3::from(*v).normalize_or(Vec3::Y).to_array()).collect();
    let normals = w.push_accessor(&le_f32s(normals), n, spec(T::Vec3, C::F32, ArrayBuffer, None));
    // check_model keeps joint indices under 256.
    let vertex_joints: Vec<u8> = model.joints.iter().flatten().map(|&j| j as u8).collect();
    let vertex_joints = w.push_accessor(&vertex_joints, n, spec(T::Vec4, C::U8, ArrayBuffer, None));
    let weights =
        w.push_accessor(&le_f32s(model.weights.iter().flatten().copied()), n, spec(T::Vec4, C::F32, ArrayBuffer, None));
    let wide = n > usize::from(u16::MAX);
    let mut index_accessor = |range: std::ops::Range<usize>| {
        let slice = &model.indices[range];
        if wide {
            let bytes: Vec<u8> = slice.iter().flat_map(|i| i.to_le_bytes()).collect();
            w.push_accessor(&bytes, slice.len(), spec(T::Scalar, C::U32, ElementArrayBuffer, None))
        } else {
            let bytes: Vec<u8> = slice.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect();
            w.push_accessor(&bytes, slice.len(), spec(T::Scalar, C::U16, ElementArrayBuffer, None))
        }
    };
    let parts: Vec<_> =
        materials.iter().filter(|m| !m.indices.is_empty()).map(|m| (m, index_accessor(m.indices.clone()))).collect();

    // World-aligned rest frames: the inverse of a joint's rest world transform is a translation.
    let ibms: Vec<f32> = model
        .skeleton
        .rest_positions()
        .iter()
        .flat_map(|&rest| Mat4::from_translation(-rest).to_cols_array())
        .collect();
    let ibms = w.push_accessor(
        &le_f32s(ibms),
        joints.len(),
        AccessorSpec { type_: T::Mat4, component: C::F32, target: None, bounds: None },
    );

    let attributes = [
        (json::mesh::Semantic::Positions, positions),
        (json::mesh::Semantic::Normals, normals),
        (json::mesh::Semantic::Joints(0), vertex_joints),
        (json::mesh::Semantic::Weights(0), weights),
    ];
    let primitives = parts
        .into_iter()
        .map(|(m, indices)| {
            let material = w.root.push(crate::scene::glb_write::matte_material(m.name.clone(), m.color, 0.7));
            triangles(attributes.clone(), indices, material)
        })
        .collect();
    let mesh = w.root.push(json::Mesh {
        extensions: None,
        extras: Default::default(),
        name: Some("body".into()),
        primitives,
        weights: None,
    });
    let skin = w.root.push(json::Skin {
        extensions: None,
        extras: Default::default(),
        inverse_bind_matrices: Some(ibms),
        joints: joints.to_vec(),
        name: Some("body".into()),
        skeleton: joints.first().copied(),
    });
    w.root.push(json::Node { name: Some("body".into()), mesh: Some(mesh), skin: Some(skin), ..Default::default() })
}

/// The clip's one animation: per-joint rotations, the root's translation, labels and contacts.
/// A channel of `animation` moving `node` by `offsets` (one per frame, on the animation's own times).
fn push_translation(
    w: &mut GlbWriter,
    animation: json::Index<json::Animation>,
    node: json::Index<json::Node>,
    offsets: &[Vec3],
) {
    use json::accessor::{ComponentType as C, Type as T};
    let spec = AccessorSpec { type_: T::Vec3, component: C::F32, target: None, bounds: None };
    let output = w.push_accessor(&le_f32s(offsets.iter().flat_map(|v| v.to_array())), offsets.len(), spec);
    let a = &mut w.root.animations[animation.value()];
    let Some(input) = a.samplers.first().map(|s| s.input) else { return };
    let sampler = json::Index::new(a.samplers.len() as u32);
    a.samplers.push(json::animation::Sampler {
        extensions: None,
        extras: Default::default(),
        input,
        interpolation: Valid(json::animation::Interpolation::Linear),
        output,
    });
    a.channels.push(json::animation::Channel {
        sampler,
        target: json::animation::Target {
            extensions: None,
            extras: Default::default(),
            node,
            path: Valid(json::animation::Property::Translation),
        },
        extensions: None,
        extras: Default::default(),
    });
}

fn push_animation(w: &mut GlbWriter, clip: &Clip, joints: &[json::Index<json::Node>]) -> json::Index<json::Animation> {
    use json::accessor::{ComponentType as C, Type as T};
    let frames = clip.poses.len();
    let times: Vec<f32> = (0..frames).map(|k| k as f32 / FPS).collect();
    let spec = |type_, bounds| AccessorSpec { type_, component: C::F32, target: None, bounds };
    let input = w.push_accessor(
        &le_f32s(times.iter().copied()),
        frames,
        spec(T::Scalar, Some(bounds(times.iter().map(|&t| [t])))),
    );

    let mut samplers = Vec::with_capacity(joints.len() + 1);
    let mut channels = Vec::with_capacity(joints.len() + 1);
    let mut channel = |output, node, path| {
        let sampler = json::Index::new(samplers.len() as u32);
        samplers.push(json::animation::Sampler {
            extensions: None,
            extras: Default::default(),
            input,
            interpolation: Valid(json::animation::Interpolation::Linear),
            output,
        });
        channels.push(json::animation::Channel {
            sampler,
            target: json::animation::Target { extensions: None, extras: Default::default(), node, path: Valid(path) },
            extensions: None,
            extras: Default::default(),
        });
    };
    for (j, &node) in joints.iter().enumerate() {
        let mut previous = Quat::IDENTITY;
        let rotations: Vec<f32> = clip
            .poses
            .iter()
            .flat_map(|pose| {
                let q = pose.rotations[j].normalize();
                // q and -q are the same rotation; the one nearer the previous key interpolates the short way.
                previous = if q.dot(previous) < 0.0 { -q } else { q };
                previous.to_array()
            })
            .collect();
        let output = w.push_accessor(&le_f32s(rotations), frames, spec(T::Vec4, None));
        channel(output, node, json::animation::Property::Rotation);
    }
    let roots: Vec<f32> = clip.poses.iter().flat_map(|p| p.root.to_array()).collect();
    let output = w.push_accessor(&le_f32s(roots), frames, spec(T::Vec3, None));
    channel(output, joints[0], json::animation::Property::Translation);

    let animation = w.root.push(json::Animation {
        extensions: None,
        extras: Default::default(),
        channels,
        name: Some(clip.name.clone()),
        samplers,
    });
    let labels: Vec<&str> = clip.labels.iter().map(|a| a.name()).collect();
    w.set_extras(ExtrasOf::Animation(animation), value!({ "fps": FPS, "labels": labels, "contacts": clip.contacts }));
    animation
}
