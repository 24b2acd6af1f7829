//! Opening a glTF / GLB safely: the document is checked before any crate indexes into it or walks it.
//!
//! `gltf` 1.4's own validation indexes a primitive's POSITION accessor before checking that it exists
//! (a panic on a bad index), and its node tree is walked recursively by whoever reads it (a node that is
//! its own child overflows the stack, which aborts the process). So the order here is: parse without
//! validation; check the indices that validation itself trusts; run the validation (behind a panic
//! guard, in case another such spot exists); then check that the nodes form a tree of bounded depth with
//! finite transforms. After `open` succeeds, walking `children()` from any root terminates within
//! `MAX_DEPTH` levels.

use gltf::json::{
    self,
    accessor::{ComponentType as C, Type as T},
    animation::Property,
    mesh::Semantic,
    validation::{Checked, Validate},
};

/// Deeper node trees are refused: real rigs and scenes nest a few dozen levels, and every reader of the
/// tree recurses once per level.
pub const MAX_DEPTH: usize = 256;

/// Parse and check a glTF or GLB file. The error says what is wrong and where (accessor, node), not
/// which file: the caller names it.
pub fn open(bytes: &[u8]) -> Result<gltf::Gltf, String> {
    check_container(bytes)?;
    let gltf = guarded("parsing", || gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| e.to_string()))?;
    let root = gltf.document.as_json();
    check_primitives(root)?;
    guarded("validating", || validate(root))?;
    check_accessor_types(root)?;
    check_accessor_bounds(root)?;
    check_animations(root)?;
    check_nodes(root)?;
    Ok(gltf)
}

/// Runs `f`, turning a panic inside the glTF crates into an error.
fn guarded<T>(stage: &str, f: impl FnOnce() -> Result<T, String>) -> Result<T, String> {
    crate::guard::catch(f).unwrap_or_else(|panic| Err(format!("the glTF reader failed while {stage}: {panic}")))
}

/// A GLB's header and chunk lengths lie within the file (the `gltf` crate subtracts before it checks).
fn check_container(bytes: &[u8]) -> Result<(), String> {
    if !bytes.starts_with(b"glTF") {
        return Ok(());
    }
    let word = |at: usize| bytes.get(at..at + 4).map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]) as usize);
    let (Some(length), Some(json)) = (word(8), word(12)) else {
        return Err(format!("the GLB is cut short: {} bytes, not even a header and a chunk header", bytes.len()));
    };
    if length < 20 || length > bytes.len() {
        return Err(format!("the GLB header says {length} bytes, but the file has {}", bytes.len()));
    }
    if bytes.get(16..20) != Some(b"JSON") || 20 + json > length {
        return Err(format!("the GLB's first chunk is not a JSON chunk of {json} bytes within the file"));
    }
    let bin = 20 + json.next_multiple_of(4);
    if bin < length {
        match word(bin) {
            Some(n) if bin + 8 + n <= length => {}
            _ => return Err(format!("the GLB's second chunk (at byte {bin}) runs past the end of the file")),
        }
    }
    Ok(())
}

/// The accessor indices of mesh primitives, which gltf-json's validation hook indexes unchecked.
fn check_primitives(root: &json::Root) -> Result<(), String> {
    let count = root.accessors.len();
    for (m, mesh) in root.meshes.iter().enumerate() {
        let mesh_name = mesh.name.as_deref().map_or_else(|| format!("mesh {m}"), |n| format!("mesh {m} '{n}'"));
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let targets = prim.targets.iter().flatten().flat_map(|t| [&t.positions, &t.normals, &t.tangents]);
            let named = prim
                .attributes
                .iter()
                .map(|(semantic, index)| (attribute_name(semantic), index.value()))
                .chain(prim.indices.iter().map(|i| ("indices".to_string(), i.value())))
                .chain(targets.flatten().map(|i| ("a morph target".to_string(), i.value())));
            for (what, index) in named {
                if index >= count {
                    return Err(format!(
                        "{mesh_name} primitive {p}: {what} names accessor {index}, but the file has {count} accessor{}",
                        if count == 1 { "" } else { "s" }
                    ));
                }
            }
        }
    }
    Ok(())
}

fn attribute_name(semantic: &Checked<Semantic>) -> String {
    match semantic {
        Checked::Valid(s) => s.to_string(),
        Checked::Invalid => "an unknown attribute".to_string(),
    }
}

/// The element types the spec allows for each use of an accessor, which the readers assume (a wrong
/// one reads the wrong number of bytes per element).
fn allowed(semantic: &Semantic) -> (&'static [T], &'static [(C, bool)]) {
    const FLOAT: &[(C, bool)] = &[(C::F32, false)];
    const UNIT: &[(C, bool)] = &[(C::F32, false), (C::U8, true), (C::U16, true)];
    match semantic {
        Semantic::Positions | Semantic::Normals => (&[T::Vec3], FLOAT),
        Semantic::Tangents => (&[T::Vec4], FLOAT),
        Semantic::TexCoords(_) => (&[T::Vec2], UNIT),
        Semantic::Colors(_) => (&[T::Vec3, T::Vec4], UNIT),
        Semantic::Joints(_) => (&[T::Vec4], &[(C::U8, false), (C::U16, false)]),
        Semantic::Weights(_) => (&[T::Vec4], UNIT),
    }
}

fn check_accessor(
    root: &json::Root,
    index: usize,
    what: &str,
    types: &[T],
    components: &[(C, bool)],
) -> Result<(), String> {
    let a = &root.accessors[index];
    let (Checked::Valid(t), Checked::Valid(c)) = (&a.type_, &a.component_type) else {
        return Err(format!("{what}: accessor {index} has an unknown type"));
    };
    if !types.contains(t) || !components.contains(&(c.0, a.normalized && c.0 != C::F32)) {
        return Err(format!("{what}: accessor {index} holds {t:?} of {:?}, which this use does not allow", c.0));
    }
    Ok(())
}

/// Every accessor a reader will decode has the element type its use requires.
fn check_accessor_types(root: &json::Root) -> Result<(), String> {
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let what = |x: &str| format!("mesh {m} primitive {p} {x}");
            for (semantic, index) in &prim.attributes {
                if let Checked::Valid(s) = semantic {
                    let (types, components) = allowed(s);
                    check_accessor(root, index.value(), &what(&s.to_string()), types, components)?;
                }
            }
            if let Some(i) = prim.indices {
                let ints = &[(C::U8, false), (C::U16, false), (C::U32, false)];
                check_accessor(root, i.value(), &what("indices"), &[T::Scalar], ints)?;
            }
            for t in prim.targets.iter().flatten() {
                for i in [t.positions, t.normals, t.tangents].into_iter().flatten() {
                    check_accessor(root, i.value(), &what("morph target"), &[T::Vec3], &[(C::F32, false)])?;
                }
            }
        }
    }
    for (s, skin) in root.skins.iter().enumerate() {
        if let Some(i) = skin.inverse_bind_matrices {
            check_accessor(
                root,
                i.value(),
                &format!("skin {s} inverse bind matrices"),
                &[T::Mat4],
                &[(C::F32, false)],
            )?;
        }
    }
    Ok(())
}

/// Every accessor's elements lie inside its buffer view, and every view inside its buffer: the readers
/// compute `offset + stride * (count - 1)` without checking.
fn check_accessor_bounds(root: &json::Root) -> Result<(), String> {
    let view_end = |v: usize| -> Result<u64, String> {
        let view = &root.buffer_views[v];
        let (offset, length) = (view.byte_offset.map_or(0, |o| o.0), view.byte_length.0);
        let buffer = root.buffers[view.buffer.value()].byte_length.0;
        match offset.checked_add(length) {
            Some(end) if end <= buffer && length > 0 => Ok(length),
            _ => Err(format!("buffer view {v} ({length} bytes at {offset}) lies outside its buffer of {buffer} bytes")),
        }
    };
    for (i, a) in root.accessors.iter().enumerate() {
        let what = format!("accessor {i}{}", a.name.as_deref().map(|n| format!(" '{n}'")).unwrap_or_default());
        let (Checked::Valid(t), Checked::Valid(c)) = (&a.type_, &a.component_type) else {
            return Err(format!("{what} has an unknown type"));
        };
        let element = (t.multiplicity() * c.0.size()) as u64;
        let count = a.count.0;
        if count == 0 {
            return Err(format!("{what} has no elements (count 0)"));
        }
        if let Some(v) = a.buffer_view {
            let length = view_end(v.value())?;
            let stride = root.buffer_views[v.value()].byte_stride.map_or(element, |s| s.0 as u64);
            let end = (count - 1)
                .checked_mul(stride.max(element))
                .and_then(|x| x.checked_add(a.byte_offset.map_or(0, |o| o.0) + element));
            if stride < element || end.is_none_or(|e| e > length) {
                return Err(format!(
                    "{what}: {count} elements of {element} bytes (stride {stride}) do not fit its buffer view of {length} bytes"
                ));
            }
        }
        if let Some(sparse) = &a.sparse {
            let n = sparse.count.0;
            let index_size = match sparse.indices.component_type {
                Checked::Valid(ic) => ic.0.size() as u64,
                Checked::Invalid => return Err(format!("{what}: sparse indices of an unknown type")),
            };
            for (part, view, offset, size) in [
                ("indices", sparse.indices.buffer_view.value(), sparse.indices.byte_offset.0, index_size),
                ("values", sparse.values.buffer_view.value(), sparse.values.byte_offset.0, element),
            ] {
                let length = view_end(view)?;
                if n == 0
                    || n > count
                    || n.checked_mul(size).and_then(|x| x.checked_add(offset)).is_none_or(|e| e > length)
                {
                    return Err(format!("{what}: {n} sparse {part} do not fit their buffer view of {length} bytes"));
                }
            }
        }
    }
    Ok(())
}

/// gltf-json checks a channel's sampler index but not its target node; and the sampler's accessors
/// must hold what the channel's property reads.
fn check_animations(root: &json::Root) -> Result<(), String> {
    const ROTATION: &[(C, bool)] = &[(C::F32, false), (C::I8, true), (C::U8, true), (C::I16, true), (C::U16, true)];
    for (a, anim) in root.animations.iter().enumerate() {
        for (c, channel) in anim.channels.iter().enumerate() {
            let what = format!("animation {a} channel {c}");
            let node = channel.target.node.value();
            if node >= root.nodes.len() {
                return Err(format!("{what} targets node {node}, but the file has {} nodes", root.nodes.len()));
            }
            let sampler = &anim.samplers[channel.sampler.value()];
            check_accessor(root, sampler.input.value(), &format!("{what} times"), &[T::Scalar], &[(C::F32, false)])?;
            let (types, components): (&[T], &[(C, bool)]) = match channel.target.path {
                Checked::Valid(Property::Translation | Property::Scale) => (&[T::Vec3], &[(C::F32, false)]),
                Checked::Valid(Property::Rotation) => (&[T::Vec4], ROTATION),
                Checked::Valid(Property::MorphTargetWeights) => (&[T::Scalar], ROTATION),
                Checked::Invalid => return Err(format!("{what} animates an unknown property")),
            };
            check_accessor(root, sampler.output.value(), &format!("{what} values"), types, components)?;
        }
    }
    Ok(())
}

/// gltf-json's full validation: every index in range, every enum known.
fn validate(root: &json::Root) -> Result<(), String> {
    let mut errors = Vec::new();
    root.validate(root, json::Path::new, &mut |path, error| errors.push(format!("{}: {error}", path())));
    match errors.len() {
        0 => Ok(()),
        n => {
            let more = if n > 3 { format!(" (and {} more)", n - 3) } else { String::new() };
            Err(format!("invalid glTF: {}{more}", errors[..n.min(3)].join("; ")))
        }
    }
}

/// The nodes form trees (one parent each, no cycle) no deeper than `MAX_DEPTH`, with finite transforms.
fn check_nodes(root: &json::Root) -> Result<(), String> {
    let nodes = &root.nodes;
    let name = |i: usize| nodes[i].name.as_deref().map_or_else(|| format!("node {i}"), |n| format!("node {i} '{n}'"));
    let mut parent: Vec<Option<usize>> = vec![None; nodes.len()];
    for (i, node) in nodes.iter().enumerate() {
        for child in node.children.iter().flatten().map(|c| c.value()) {
            if let Some(other) = parent[child] {
                return Err(format!("{} has two parents, {} and {}", name(child), name(other), name(i)));
            }
            parent[child] = Some(i);
        }
        let finite = node.matrix.iter().flatten().all(|v| v.is_finite())
            && node.translation.iter().flatten().all(|v| v.is_finite())
            && node.scale.iter().flatten().all(|v| v.is_finite())
            && node.rotation.iter().flat_map(|r| r.0).all(|v| v.is_finite());
        if !finite {
            return Err(format!("{} has a NaN or infinite transform", name(i)));
        }
    }
    // With one parent each, a cycle is a chain of parents that comes back to itself.
    let (mut depth, mut on_chain) = (vec![0usize; nodes.len()], vec![usize::MAX; nodes.len()]);
    for start in 0..nodes.len() {
        let mut chain = Vec::new();
        let mut at = start;
        let base = loop {
            if depth[at] > 0 {
                break depth[at];
            }
            if on_chain[at] == start {
                return Err(format!("{} is its own ancestor (the node tree has a cycle)", name(at)));
            }
            on_chain[at] = start;
            chain.push(at);
            match parent[at] {
                Some(p) => at = p,
                None => break 0,
            }
        };
        for (k, &n) in chain.iter().rev().enumerate() {
            depth[n] = base + k + 1;
            if depth[n] > MAX_DEPTH {
                return Err(format!("{} is nested deeper than {MAX_DEPTH} levels", name(n)));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    /// A one-triangle glTF (buffer in a data URI) with `nodes`.
    fn doc(nodes: serde_json::Value) -> Vec<u8> {
        let data = "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA";
        json!({
            "asset": {"version": "2.0"},
            "buffers": [{"byteLength": 36, "uri": data}],
            "bufferViews": [{"buffer": 0, "byteLength": 36}],
            "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                           "min": [0, 0, 0], "max": [1, 1, 0]}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
            "nodes": nodes,
            "scenes": [{"nodes": [0]}],
        })
        .to_string()
        .into_bytes()
    }

    #[test]
    fn a_sound_file_opens() {
        assert!(open(&doc(json!([{"mesh": 0, "children": [1]}, {"mesh": 0}]))).is_ok());
    }

    #[test]
    fn broken_trees_are_named() {
        let e = open(&doc(json!([{"children": [1]}, {"children": [0]}]))).unwrap_err();
        assert!(e.contains("cycle"), "{e}");
        let e = open(&doc(json!([{"children": [2]}, {"children": [2]}, {"name": "leg"}]))).unwrap_err();
        assert_eq!(e, "node 2 'leg' has two parents, node 0 and node 1");
        let chain: Vec<_> = (1..=MAX_DEPTH + 1).map(|k| json!({"children": [k]})).chain([json!({})]).collect();
        assert!(open(&doc(json!(chain))).unwrap_err().contains("deeper than 256"));
        let e = open(&doc(json!([{"mesh": 0, "translation": [0, 1e39, 0]}]))).unwrap_err();
        assert!(e.contains("node 0 has a NaN or infinite transform"), "{e}");
    }

    #[test]
    fn bad_accessors_are_named() {
        let mut v: serde_json::Value = serde_json::from_slice(&doc(json!([{"mesh": 0}]))).unwrap();
        v["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(4);
        let e = open(v.to_string().as_bytes()).unwrap_err();
        assert_eq!(e, "mesh 0 primitive 0: POSITION names accessor 4, but the file has 1 accessor");
        v["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(0);
        v["accessors"][0]["count"] = json!(4);
        assert!(open(v.to_string().as_bytes()).unwrap_err().contains("do not fit its buffer view of 36 bytes"));
        v["accessors"][0]["count"] = json!(3);
        v["accessors"][0]["type"] = json!("VEC2");
        assert!(open(v.to_string().as_bytes()).unwrap_err().contains("which this use does not allow"));
    }

    #[test]
    fn a_glb_header_past_the_end_is_refused() {
        let mut glb = b"glTF".to_vec();
        glb.extend_from_slice(&2u32.to_le_bytes());
        glb.extend_from_slice(&0u32.to_le_bytes());
        glb.extend_from_slice(&[0; 8]);
        assert!(open(&glb).unwrap_err().contains("the GLB header says 0 bytes"));
        assert!(open(b"glTF\x02\x00").unwrap_err().contains("cut short"));
    }
}
