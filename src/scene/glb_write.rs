//! Writing GLB files with gltf-json, shared by the scene and the clip exporters: one buffer (the GLB
//! BIN chunk) that accessors append to, extras patched into the JSON, and the GLB container.

use std::borrow::Cow;

use gltf_json as json;
use json::validation::{Checked::Valid, USize64};
use serde_json::Value;

/// Where extras go. gltf-json only writes extras with its "extras" feature, so they are added to the
/// JSON after serialisation.
#[derive(Clone, Copy, Debug)]
pub(crate) enum ExtrasOf {
    Asset,
    Node(json::Index<json::Node>),
    Animation(json::Index<json::Animation>),
}

/// What an accessor holds: its elements' shape and component type, the buffer view's target (`None`
/// for animation samplers and inverse bind matrices, which must have none) and optional min/max.
pub(crate) struct AccessorSpec {
    pub type_: json::accessor::Type,
    pub component: json::accessor::ComponentType,
    pub target: Option<json::buffer::Target>,
    pub bounds: Option<(Vec<f32>, Vec<f32>)>,
}

pub(crate) struct GlbWriter {
    pub root: json::Root,
    bin: Vec<u8>,
    extras: Vec<(ExtrasOf, Value)>,
}

impl GlbWriter {
    pub fn new() -> GlbWriter {
        let root = json::Root {
            asset: json::Asset { generator: Some("scenewalk".into()), ..Default::default() },
            ..Default::default()
        };
        GlbWriter { root, bin: Vec::new(), extras: Vec::new() }
    }

    /// Append `bytes` (little-endian, `count` elements; 4-byte aligned) as a buffer view with its own
    /// accessor.
    pub fn push_accessor(&mut self, bytes: &[u8], count: usize, spec: AccessorSpec) -> json::Index<json::Accessor> {
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.bin.resize(self.bin.len().next_multiple_of(4), 0);
        let view = self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            extensions: None,
            extras: Default::default(),
            name: None,
            target: spec.target.map(Valid),
        });
        // min/max as the exact doubles of the f32 data, so that they match what a validator reads back.
        let array = |v: Vec<f32>| Value::from(v.into_iter().map(f64::from).collect::<Vec<f64>>());
        let (min, max) = match spec.bounds {
            Some((lo, hi)) => (Some(array(lo)), Some(array(hi))),
            None => (None, None),
        };
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Valid(json::accessor::GenericComponentType(spec.component)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(spec.type_),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    pub fn set_extras(&mut self, of: ExtrasOf, value: Value) {
        self.extras.push((of, value));
    }

    /// The GLB file with one scene of `nodes` named `name`. glTF forbids empty arrays and zero-length
    /// buffers: without nodes there is no scene, without data no buffer.
    pub fn finish(mut self, name: &str, nodes: Vec<json::Index<json::Node>>) -> Result<Vec<u8>, String> {
        if !nodes.is_empty() {
            let scene = self.root.push(json::Scene {
                extensions: None,
                extras: Default::default(),
                name: Some(name.to_owned()),
                nodes,
            });
            self.root.scene = Some(scene);
        }
        if !self.bin.is_empty() {
            self.root.push(json::Buffer {
                byte_length: USize64::from(self.bin.len()),
                extensions: None,
                extras: Default::default(),
                name: None,
                uri: None,
            });
        }
        let mut value = self.root.to_value().map_err(|e| e.to_string())?;
        for (of, extras) in self.extras {
            let target = match of {
                ExtrasOf::Asset => value.get_mut("asset"),
                ExtrasOf::Node(i) => value.get_mut("nodes").and_then(|n| n.get_mut(i.value())),
                ExtrasOf::Animation(i) => value.get_mut("animations").and_then(|a| a.get_mut(i.value())),
            };
            let target = target.and_then(Value::as_object_mut).ok_or_else(|| format!("no {of:?} for its extras"))?;
            target.insert("extras".into(), extras);
        }
        let json = serde_json::to_vec(&value).map_err(|e| e.to_string())?;
        if json.len() + self.bin.len() > (u32::MAX - 64) as usize {
            return Err("too large for a GLB file (4 GiB)".into());
        }
        let glb = gltf::binary::Glb {
            // The writer computes the total length itself.
            header: gltf::binary::Header { magic: *b"glTF", version: 2, length: 0 },
            json: Cow::Owned(json),
            bin: (!self.bin.is_empty()).then_some(Cow::Owned(self.bin)),
        };
        glb.to_vec().map_err(|e| e.to_string())
    }
}

/// A non-metallic PBR material of one base colour: what every material we write is.
pub(crate) fn matte_material(name: String, color: [f32; 4], roughness: f32) -> json::Material {
    json::Material {
        name: Some(name),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor(color),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(roughness),
            ..Default::default()
        },
        ..Default::default()
    }
}

/// An indexed triangle-list primitive of `attributes` with `material`: every mesh we write is one.
pub(crate) fn triangles(
    attributes: impl IntoIterator<Item = (json::mesh::Semantic, json::Index<json::Accessor>)>,
    indices: json::Index<json::Accessor>,
    material: json::Index<json::Material>,
) -> json::mesh::Primitive {
    use json::validation::Checked::Valid;
    json::mesh::Primitive {
        attributes: attributes.into_iter().map(|(s, a)| (Valid(s), a)).collect(),
        extensions: None,
        extras: Default::default(),
        indices: Some(indices),
        material: Some(material),
        mode: Valid(json::mesh::Mode::Triangles),
        targets: None,
    }
}

/// glTF buffers are little-endian whatever the host.
pub(crate) fn le_f32s(values: impl IntoIterator<Item = f32>) -> Vec<u8> {
    values.into_iter().flat_map(f32::to_le_bytes).collect()
}

/// Per-component min and max of `N`-vectors (for POSITION and animation inputs, which need them).
pub(crate) fn bounds<const N: usize>(items: impl IntoIterator<Item = [f32; N]>) -> (Vec<f32>, Vec<f32>) {
    let (lo, hi) = items.into_iter().fold(([f32::INFINITY; N], [f32::NEG_INFINITY; N]), |(mut lo, mut hi), v| {
        for k in 0..N {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
        (lo, hi)
    });
    (lo.to_vec(), hi.to_vec())
}
