//! glTF 2.0 binary (GLB) export of a [`Scene`]: what the Khronos validator accepts with zero errors.
//!
//! One node per object (named after it, with `extras: {"category": ...}` when it has one), one glTF mesh
//! per object with one triangle primitive per [`Mesh`] (POSITION with min/max, NORMAL, u32 indices), one
//! material per distinct base colour (metallic 0, roughness 0.8), a single buffer in the GLB BIN chunk.
//! Scene coordinates are already Y up and metres, as glTF expects, so nodes carry no transform.

use std::borrow::Cow;
use std::collections::BTreeMap;

use glam::Vec3;
use gltf_json as json;
use json::validation::{Checked::Valid, USize64};

use super::{Mesh, Scene, SceneError};

/// Encode `scene` as a GLB file.
pub fn to_glb(scene: &Scene) -> Result<Vec<u8>, SceneError> {
    let mut root = json::Root {
        asset: json::Asset { generator: Some("scenewalk".into()), ..Default::default() },
        ..Default::default()
    };
    let mut bin: Vec<u8> = Vec::new();
    // Material per colour, keyed by the colour's bits.
    let mut materials: BTreeMap<[u32; 4], json::Index<json::Material>> = BTreeMap::new();
    let mut nodes = Vec::with_capacity(scene.objects.len());

    for object in &scene.objects {
        let mut primitives = Vec::new();
        for (k, mesh) in object.meshes.iter().enumerate() {
            if mesh.indices.is_empty() {
                continue;
            }
            let invalid =
                |reason: String| SceneError::Export { reason: format!("object '{}', mesh {k}: {reason}", object.name) };
            check_mesh(mesh).map_err(invalid)?;
            let normals = unit_normals(mesh);

            let (min, max) =
                mesh.positions.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| (lo.min(p), hi.max(p)));
            let positions = push_accessor(
                &mut root,
                &mut bin,
                le_vec3(&mesh.positions),
                mesh.positions.len(),
                json::accessor::Type::Vec3,
                json::accessor::ComponentType::F32,
                json::buffer::Target::ArrayBuffer,
                Some((min, max)),
            );
            let normals = push_accessor(
                &mut root,
                &mut bin,
                le_vec3(&normals),
                normals.len(),
                json::accessor::Type::Vec3,
                json::accessor::ComponentType::F32,
                json::buffer::Target::ArrayBuffer,
                None,
            );
            let indices = push_accessor(
                &mut root,
                &mut bin,
                mesh.indices.iter().flat_map(|i| i.to_le_bytes()).collect(),
                mesh.indices.len(),
                json::accessor::Type::Scalar,
                json::accessor::ComponentType::U32,
                json::buffer::Target::ElementArrayBuffer,
                None,
            );

            let color = mesh.color.map(unit);
            let material = *materials.entry(color.map(f32::to_bits)).or_insert_with(|| {
                let index = root.materials.len();
                root.push(json::Material {
                    name: Some(format!("color_{index}")),
                    alpha_mode: Valid(if color[3] < 1.0 {
                        json::material::AlphaMode::Blend
                    } else {
                        json::material::AlphaMode::Opaque
                    }),
                    pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                        base_color_factor: json::material::PbrBaseColorFactor(color),
                        metallic_factor: json::material::StrengthFactor(0.0),
                        roughness_factor: json::material::StrengthFactor(0.8),
                        ..Default::default()
                    },
                    ..Default::default()
                })
            });

            primitives.push(json::mesh::Primitive {
                attributes: BTreeMap::from([
                    (Valid(json::mesh::Semantic::Positions), positions),
                    (Valid(json::mesh::Semantic::Normals), normals),
                ]),
                extensions: None,
                extras: Default::default(),
                indices: Some(indices),
                material: Some(material),
                mode: Valid(json::mesh::Mode::Triangles),
                targets: None,
            });
        }
        let mesh = (!primitives.is_empty()).then(|| {
            root.push(json::Mesh {
                extensions: None,
                extras: Default::default(),
                name: Some(object.name.clone()),
                primitives,
                weights: None,
            })
        });
        nodes.push(root.push(json::Node { name: Some(object.name.clone()), mesh, ..Default::default() }));
    }

    // glTF forbids empty arrays and zero-length buffers: an empty scene gets neither.
    if !nodes.is_empty() {
        let scene_index = root.push(json::Scene {
            extensions: None,
            extras: Default::default(),
            name: Some(scene.name.clone()),
            nodes,
        });
        root.scene = Some(scene_index);
    }
    if !bin.is_empty() {
        root.push(json::Buffer {
            byte_length: USize64::from(bin.len()),
            extensions: None,
            extras: Default::default(),
            name: None,
            uri: None,
        });
    }

    let failed = |e: &dyn std::fmt::Display| SceneError::Export { reason: e.to_string() };
    let mut value = root.to_value().map_err(|e| failed(&e))?;
    // Object categories as node extras, added to the JSON because gltf-json only writes extras with
    // its "extras" feature.
    if let Some(nodes) = value.get_mut("nodes").and_then(|n| n.as_array_mut()) {
        for (node, object) in nodes.iter_mut().zip(&scene.objects) {
            if let (Some(category), Some(node)) = (object.name_category, node.as_object_mut()) {
                let category = serde_json::to_value(category).map_err(|e| failed(&e))?;
                node.insert("extras".into(), serde_json::json!({ "category": category }));
            }
        }
    }
    let json = serde_json::to_vec(&value).map_err(|e| failed(&e))?;
    if json.len() + bin.len() > (u32::MAX - 64) as usize {
        return Err(SceneError::Export { reason: "the scene is too large for a GLB file (4 GiB)".into() });
    }
    let glb = gltf::binary::Glb {
        // The writer computes the total length itself.
        header: gltf::binary::Header { magic: *b"glTF", version: 2, length: 0 },
        json: Cow::Owned(json),
        bin: (!bin.is_empty()).then_some(Cow::Owned(bin)),
    };
    glb.to_vec().map_err(|e| failed(&e))
}

/// Indices in range, a whole number of triangles, finite positions.
fn check_mesh(mesh: &Mesh) -> Result<(), String> {
    if !mesh.indices.len().is_multiple_of(3) {
        return Err(format!("{} indices is not a whole number of triangles", mesh.indices.len()));
    }
    if let Some(&i) = mesh.indices.iter().find(|&&i| i as usize >= mesh.positions.len()) {
        return Err(format!("index {i} out of range ({} vertices)", mesh.positions.len()));
    }
    if mesh.positions.iter().any(|p| !p.is_finite()) {
        return Err("non-finite vertex position".into());
    }
    Ok(())
}

/// Normals of unit length, as glTF requires: the mesh's own, or computed when it has none that fit.
fn unit_normals(mesh: &Mesh) -> Vec<Vec3> {
    if mesh.normals.len() == mesh.positions.len() {
        mesh.normals.iter().map(|n| n.normalize_or(Vec3::Y)).collect()
    } else {
        let mut computed = mesh.clone();
        computed.compute_normals();
        computed.normals
    }
}

/// A colour channel in glTF's [0, 1].
fn unit(c: f32) -> f32 {
    if c.is_nan() { 1.0 } else { c.clamp(0.0, 1.0) }
}

/// glTF buffers are little-endian whatever the host.
fn le_vec3(v: &[Vec3]) -> Vec<u8> {
    v.iter().flat_map(|p| p.to_array()).flat_map(f32::to_le_bytes).collect()
}

/// Append `bytes` (4-byte aligned) as a buffer view with its own accessor.
#[allow(clippy::too_many_arguments)]
fn push_accessor(
    root: &mut json::Root,
    bin: &mut Vec<u8>,
    bytes: Vec<u8>,
    count: usize,
    type_: json::accessor::Type,
    component: json::accessor::ComponentType,
    target: json::buffer::Target,
    bounds: Option<(Vec3, Vec3)>,
) -> json::Index<json::Accessor> {
    let offset = bin.len();
    bin.extend_from_slice(&bytes);
    bin.resize(bin.len().next_multiple_of(4), 0);
    let view = root.push(json::buffer::View {
        buffer: json::Index::new(0),
        byte_length: USize64::from(bytes.len()),
        byte_offset: Some(USize64::from(offset)),
        byte_stride: None,
        extensions: None,
        extras: Default::default(),
        name: None,
        target: Some(Valid(target)),
    });
    // min/max as the exact doubles of the f32 data, so that they match what a validator reads back.
    let vec3 = |v: Vec3| serde_json::json!([v.x as f64, v.y as f64, v.z as f64]);
    root.push(json::Accessor {
        buffer_view: Some(view),
        byte_offset: None,
        count: USize64::from(count),
        component_type: Valid(json::accessor::GenericComponentType(component)),
        extensions: None,
        extras: Default::default(),
        type_: Valid(type_),
        min: bounds.map(|(lo, _)| vec3(lo)),
        max: bounds.map(|(_, hi)| vec3(hi)),
        name: None,
        normalized: false,
        sparse: None,
    })
}
