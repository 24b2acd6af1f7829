//! glTF / GLB import: the whole node tree with transforms, indexed and non-indexed triangle meshes,
//! base colours; then the unit / up-axis fix (detected, or the caller's).
//!
//! Objects are the children of the scene roots, descending through lone wrapper nodes ("Scene",
//! "RootNode") so that a file exported from a DCC tool still yields one object per piece of furniture.

use std::collections::HashMap;

use base64::Engine;
use glam::{Mat4, Vec3};
use gltf::{
    Semantic,
    accessor::{DataType, Dimensions},
    mesh::Mode,
};

use super::{
    Category, Mesh, Scene, SceneError, SceneObject,
    units::{self, FrameFix, RawObject},
};

/// Files above this many triangles are refused rather than freezing the analysis.
pub const MAX_TRIANGLES: usize = 4_000_000;

/// Scenes wider than this (metres, after the unit fix) are refused: the analysis rasters the floor at
/// 5-10 cm, and a huge scale in a node would otherwise ask for gigabytes.
pub const MAX_SPAN: f32 = 250.0;

fn bad_span(file: &str, span: f32) -> SceneError {
    SceneError::InvalidGeometry {
        file: file.to_string(),
        reason: format!(
            "the scene is {span:.0} m across after the unit fix (at most {MAX_SPAN:.0} m): check its node scales, or give its units by hand"
        ),
    }
}

/// Parse a glTF (JSON with embedded or external buffers) or GLB file from disk.
#[cfg(not(target_arch = "wasm32"))]
pub fn from_path(path: &std::path::Path, fix: Option<FrameFix>) -> Result<Scene, SceneError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| SceneError::Io { file: file.clone(), reason: e.to_string() })?;
    let dir = path.parent().map(std::path::Path::to_path_buf);
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| file.clone());
    import(&bytes, &name, &file, fix, &|uri| {
        let dir = dir.as_ref().ok_or_else(|| format!("external buffer '{uri}' without a folder"))?;
        std::fs::read(dir.join(uri)).map_err(|e| format!("external buffer '{uri}': {e}"))
    })
}

/// Parse a GLB, or a glTF whose buffers are embedded as data URIs (the web has no file system).
pub fn from_bytes(bytes: &[u8], name: &str, fix: Option<FrameFix>) -> Result<Scene, SceneError> {
    import(bytes, name, name, fix, &|uri| {
        Err(format!("external buffer '{uri}' cannot be loaded here: use a .glb or embed the buffers"))
    })
}

pub(super) type ExternalLoader<'a> = dyn Fn(&str) -> Result<Vec<u8>, String> + 'a;

/// Every import runs behind a panic guard: a dependency's panic on a file becomes that file's error.
fn import(
    bytes: &[u8],
    name: &str,
    file: &str,
    fix: Option<FrameFix>,
    external: &ExternalLoader<'_>,
) -> Result<Scene, SceneError> {
    crate::guard::catch(|| import_checked(bytes, name, file, fix, external)).unwrap_or_else(|panic| {
        Err(SceneError::Parse { file: file.to_string(), reason: format!("the importer failed: {panic}") })
    })
}

fn import_checked(
    bytes: &[u8],
    name: &str,
    file: &str,
    fix: Option<FrameFix>,
    external: &ExternalLoader<'_>,
) -> Result<Scene, SceneError> {
    let parse = |reason: String| SceneError::Parse { file: file.to_string(), reason };
    let gltf = crate::gltf_check::open(bytes).map_err(parse)?;
    let buffers = load_buffers(&gltf, external).map_err(parse)?;
    let image_means = super::texture::image_means(&gltf, &buffers, external);

    let declared: usize = gltf
        .meshes()
        .flat_map(|m| m.primitives())
        .map(|p| p.indices().or_else(|| p.get(&Semantic::Positions)).map_or(0, |a| a.count() / 3))
        .sum();
    if declared > MAX_TRIANGLES {
        return Err(SceneError::TooLarge { file: file.to_string(), triangles: declared, limit: MAX_TRIANGLES });
    }

    let scene = gltf
        .default_scene()
        .or_else(|| gltf.scenes().next())
        .ok_or_else(|| SceneError::NoMeshes { file: file.to_string() })?;
    let mut roots: Vec<(gltf::Node<'_>, Mat4)> = scene.nodes().map(|n| (n, Mat4::IDENTITY)).collect();
    // Descend through lone wrapper nodes without meshes.
    while roots.len() == 1 && roots[0].0.mesh().is_none() && roots[0].0.children().len() > 0 {
        let (node, parent) = roots.pop().expect("one root");
        let m = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        roots = node.children().map(|c| (c, m)).collect();
    }

    let mut raw: Vec<(String, Vec<Mesh>)> = Vec::new();
    for (i, (node, parent)) in roots.iter().enumerate() {
        let mut meshes = Vec::new();
        collect_meshes(node, *parent, (&buffers, &image_means), file, &mut meshes)?;
        if meshes.iter().any(|m| !m.indices.is_empty()) {
            let label = node.name().or_else(|| node.mesh().and_then(|m| m.name())).map(str::to_string);
            raw.push((label.unwrap_or_else(|| format!("object_{i}")), meshes));
        }
    }
    if raw.is_empty() {
        return Err(SceneError::NoMeshes { file: file.to_string() });
    }

    let fix = fix.unwrap_or_else(|| {
        let tris: Vec<Vec<[Vec3; 3]>> =
            raw.iter().map(|(_, ms)| ms.iter().flat_map(Mesh::triangles).collect()).collect();
        let objs: Vec<RawObject<'_>> =
            raw.iter().zip(&tris).map(|((n, _), t)| RawObject { name: n, triangles: t }).collect();
        units::detect(&objs)
    });
    let m = fix.matrix();
    let mut used: HashMap<String, usize> = HashMap::new();
    let objects = raw
        .into_iter()
        .map(|(label, mut meshes)| {
            for mesh in &mut meshes {
                mesh.positions.iter_mut().for_each(|p| *p = m.transform_point3(*p));
                // Uniform scale and a rotation: normals only rotate.
                mesh.normals.iter_mut().for_each(|n| *n = m.transform_vector3(*n).normalize_or(Vec3::Y));
            }
            SceneObject { name: unique_name(&label, &mut used), name_category: Category::from_name(&label), meshes }
        })
        .collect();
    let scene = Scene { name: name.to_string(), objects, frame: fix };
    let bounds = scene.bounds();
    let span = (bounds.max - bounds.min).max_element();
    if span.is_nan() || span > MAX_SPAN {
        return Err(bad_span(file, span));
    }
    let mut scene = scene;
    super::segment::split_rooms(&mut scene);
    Ok(scene)
}

/// `Chair` -> `chair`, a second `Chair` -> `chair_2`: names programs can type.
fn unique_name(label: &str, used: &mut HashMap<String, usize>) -> String {
    let base: String = label
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '_' })
        .collect::<String>()
        .trim_matches('_')
        .to_string();
    let base = if base.is_empty() { "object".to_string() } else { base };
    let n = used.entry(base.clone()).or_insert(0);
    *n += 1;
    if *n == 1 { base } else { format!("{base}_{n}") }
}

/// What a buffer's or an image's URI holds: a base64 data URI decoded, anything else from `external`.
pub(super) fn uri_bytes(uri: &str, external: &ExternalLoader<'_>) -> Result<Vec<u8>, String> {
    match uri.strip_prefix("data:") {
        Some(rest) => {
            let (_, b64) = rest.split_once(";base64,").ok_or("a data URI that is not base64")?;
            base64::engine::general_purpose::STANDARD.decode(b64).map_err(|e| format!("bad base64 data: {e}"))
        }
        None => external(uri),
    }
}

fn load_buffers(gltf: &gltf::Gltf, external: &ExternalLoader<'_>) -> Result<Vec<Vec<u8>>, String> {
    gltf.buffers()
        .map(|b| {
            let data = match b.source() {
                gltf::buffer::Source::Bin => gltf.blob.clone().ok_or("the GLB has no binary chunk")?,
                gltf::buffer::Source::Uri(uri) => uri_bytes(uri, external)?,
            };
            if data.len() < b.length() {
                return Err(format!("buffer {} is truncated: {} of {} bytes", b.index(), data.len(), b.length()));
            }
            Ok(data)
        })
        .collect()
}

/// `data`: the file's buffers and its images' mean colours.
fn collect_meshes(
    node: &gltf::Node<'_>,
    parent: Mat4,
    data: (&[Vec<u8>], &[Option<[f32; 3]>]),
    file: &str,
    out: &mut Vec<Mesh>,
) -> Result<(), SceneError> {
    let (buffers, image_means) = data;
    let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
    let bad = |reason: String| SceneError::InvalidGeometry { file: file.to_string(), reason };
    if let Some(mesh) = node.mesh() {
        let flips = world.determinant() < 0.0;
        let normal_matrix = world.inverse().transpose();
        for prim in mesh.primitives() {
            let what = format!("mesh '{}' primitive {}", mesh.name().unwrap_or("?"), prim.index());
            let mode = prim.mode();
            if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
                continue; // points and lines have no surface
            }
            let pos_acc = prim.get(&Semantic::Positions).ok_or_else(|| bad(format!("{what} has no POSITION")))?;
            if pos_acc.dimensions() != Dimensions::Vec3 || pos_acc.data_type() != DataType::F32 || pos_acc.count() == 0
            {
                return Err(bad(format!("{what}: POSITION must be a non-empty float VEC3 accessor")));
            }
            let reader = prim.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
            let positions: Vec<Vec3> = reader
                .read_positions()
                .ok_or_else(|| bad(format!("{what}: POSITION data lies outside its buffer")))?
                .map(|p| world.transform_point3(Vec3::from(p)))
                .collect();
            if positions.len() != pos_acc.count() {
                return Err(bad(format!("{what}: POSITION data is truncated")));
            }
            if positions.iter().any(|p| !p.is_finite()) {
                return Err(bad(format!("{what} has NaN or infinite vertex positions")));
            }
            let raw_indices: Vec<u32> = match prim.indices() {
                Some(acc) => {
                    if acc.dimensions() != Dimensions::Scalar || acc.count() == 0 {
                        return Err(bad(format!("{what}: indices must be a non-empty scalar accessor")));
                    }
                    let idx: Vec<u32> = reader
                        .read_indices()
                        .ok_or_else(|| bad(format!("{what}: index data lies outside its buffer")))?
                        .into_u32()
                        .collect();
                    if idx.len() != acc.count() {
                        return Err(bad(format!("{what}: index data is truncated")));
                    }
                    idx
                }
                None => (0..positions.len() as u32).collect(),
            };
            if let Some(&i) = raw_indices.iter().find(|&&i| i as usize >= positions.len()) {
                return Err(bad(format!("{what}: index {i} out of range ({} vertices)", positions.len())));
            }
            let mut indices = triangulate(mode, &raw_indices);
            if flips {
                indices.chunks_exact_mut(3).for_each(|t| t.swap(1, 2));
            }
            let normals: Option<Vec<Vec3>> = reader
                .read_normals()
                .map(|ns| ns.map(|n| normal_matrix.transform_vector3(Vec3::from(n)).normalize_or(Vec3::Y)).collect());
            let pbr = prim.material().pbr_metallic_roughness();
            let mut color = pbr.base_color_factor();
            // The texture's mean tints the factor: a texture-only material is not drawn white.
            if let Some(mean) = pbr.base_color_texture().and_then(|t| *image_means.get(t.texture().source().index())?) {
                (0..3).for_each(|k| color[k] *= mean[k]);
            }
            let mut m = Mesh { positions, normals: Vec::new(), indices, color };
            match normals {
                Some(n) if n.len() == m.positions.len() && n.iter().all(|v| v.is_finite()) => m.normals = n,
                _ => m.compute_normals(),
            }
            out.push(m);
        }
    }
    for child in node.children() {
        collect_meshes(&child, world, data, file, out)?;
    }
    Ok(())
}

fn triangulate(mode: Mode, idx: &[u32]) -> Vec<u32> {
    match mode {
        Mode::TriangleStrip => (2..idx.len())
            .flat_map(|i| if i % 2 == 0 { [idx[i - 2], idx[i - 1], idx[i]] } else { [idx[i - 1], idx[i - 2], idx[i]] })
            .collect(),
        Mode::TriangleFan => (2..idx.len()).flat_map(|i| [idx[0], idx[i - 1], idx[i]]).collect(),
        _ => idx[..idx.len() / 3 * 3].to_vec(),
    }
}
