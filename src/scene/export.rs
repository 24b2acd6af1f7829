//! glTF 2.0 binary (GLB) export of a [`Scene`]: what the Khronos validator accepts with zero errors.
//!
//! One node per object (named after it, with `extras: {"category": ...}` when it has one), one glTF mesh
//! per object with one triangle primitive per [`Mesh`] (POSITION with min/max, NORMAL, u32 indices), one
//! material per distinct base colour (metallic 0, roughness 0.8), a single buffer in the GLB BIN chunk.
//! Scene coordinates are already Y up and metres, as glTF expects, so nodes carry no transform.

use std::collections::BTreeMap;

use glam::Vec3;
use gltf_json as json;
use json::validation::Checked::Valid;

use super::glb_write::{AccessorSpec, ExtrasOf, GlbWriter, bounds, le_f32s, triangles};
use super::{Mesh, Scene, SceneError};

/// Encode `scene` as a GLB file.
pub fn to_glb(scene: &Scene) -> Result<Vec<u8>, SceneError> {
    let mut writer = GlbWriter::new();
    let nodes = push_scene(&mut writer, scene)?;
    writer.finish(&scene.name, nodes).map_err(|reason| SceneError::Export { reason })
}

/// Adds the scene's objects as static root nodes (meshes, materials, category extras); the nodes to
/// list in the glTF scene.
pub(crate) fn push_scene(writer: &mut GlbWriter, scene: &Scene) -> Result<Vec<json::Index<json::Node>>, SceneError> {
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

            let vec3 = |bounds| AccessorSpec {
                type_: json::accessor::Type::Vec3,
                component: json::accessor::ComponentType::F32,
                target: Some(json::buffer::Target::ArrayBuffer),
                bounds,
            };
            let positions = writer.push_accessor(
                &le_vec3(&mesh.positions),
                mesh.positions.len(),
                vec3(Some(bounds(mesh.positions.iter().map(|p| p.to_array())))),
            );
            let normals = writer.push_accessor(&le_vec3(&normals), normals.len(), vec3(None));
            let indices = writer.push_accessor(
                &mesh.indices.iter().flat_map(|i| i.to_le_bytes()).collect::<Vec<u8>>(),
                mesh.indices.len(),
                AccessorSpec {
                    type_: json::accessor::Type::Scalar,
                    component: json::accessor::ComponentType::U32,
                    target: Some(json::buffer::Target::ElementArrayBuffer),
                    bounds: None,
                },
            );

            let color = mesh.color.map(unit);
            let root = &mut writer.root;
            let material = *materials.entry(color.map(f32::to_bits)).or_insert_with(|| {
                let index = root.materials.len();
                let blend =
                    if color[3] < 1.0 { json::material::AlphaMode::Blend } else { json::material::AlphaMode::Opaque };
                root.push(json::Material {
                    alpha_mode: Valid(blend),
                    ..super::glb_write::matte_material(format!("color_{index}"), color, 0.8)
                })
            });

            primitives.push(triangles(
                [(json::mesh::Semantic::Positions, positions), (json::mesh::Semantic::Normals, normals)],
                indices,
                material,
            ));
        }
        let mesh = (!primitives.is_empty()).then(|| {
            writer.root.push(json::Mesh {
                extensions: None,
                extras: Default::default(),
                name: Some(object.name.clone()),
                primitives,
                weights: None,
            })
        });
        let node = writer.root.push(json::Node { name: Some(object.name.clone()), mesh, ..Default::default() });
        if let Some(category) = object.name_category {
            let category = serde_json::to_value(category).map_err(|e| SceneError::Export { reason: e.to_string() })?;
            writer.set_extras(ExtrasOf::Node(node), serde_json::json!({ "category": category }));
        }
        nodes.push(node);
    }
    Ok(nodes)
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

fn le_vec3(v: &[Vec3]) -> Vec<u8> {
    le_f32s(v.iter().flat_map(|p| p.to_array()))
}
