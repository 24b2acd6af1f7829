//! Reading a body GLB: the skin's joints must be the canonical 31 in canonical order, with the rig's
//! hierarchy and world-aligned rest frames (translation only, inverse bind = translate(-rest)); the mesh
//! one indexed triangle primitive with POSITION, NORMAL, JOINTS_0 and WEIGHTS_0. End sites come from
//! the joint nodes' `extras.end_site` (the gltf crate drops extras, so they are read from the JSON).

use glam::{Mat4, Quat, Vec3};
use gltf::mesh::Mode;
use serde::Deserialize;

use super::error::BodyError;
use super::joints::{JOINT_COUNT, JOINT_NAMES, JOINT_PARENTS};
use super::skeleton::Skeleton;

/// Rotation and scale this close to the identity count as world-aligned.
const REST_TOL: f32 = 1e-5;
/// Metres an inverse bind matrix may differ from translate(-rest position).
const BIND_TOL: f32 = 1e-4;
/// How far a vertex's weights may sum from 1.
const WEIGHT_TOL: f32 = 1e-3;

pub(crate) struct RestMesh {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub joints: Vec<[u32; 4]>,
    pub weights: Vec<[f32; 4]>,
    pub indices: Vec<u32>,
}

#[derive(Deserialize)]
struct DocJson {
    #[serde(default)]
    nodes: Vec<NodeJson>,
}

#[derive(Deserialize)]
struct NodeJson {
    #[serde(default)]
    extras: Option<serde_json::Value>,
}

pub(crate) fn read_glb(bytes: &[u8]) -> Result<(Skeleton, RestMesh), BodyError> {
    let glb = gltf::binary::Glb::from_slice(bytes).map_err(|e| BodyError::Parse(e.to_string()))?;
    let doc: DocJson = serde_json::from_slice(&glb.json).map_err(|e| BodyError::Parse(e.to_string()))?;
    let gltf = crate::gltf_check::open(bytes).map_err(BodyError::Parse)?;
    let blob = gltf.blob.as_deref();
    let (mesh, skin) = gltf.nodes().find_map(|n| Some((n.mesh()?, n.skin()?))).ok_or(BodyError::NoSkinnedMesh)?;

    let joints: Vec<gltf::Node<'_>> = skin.joints().collect();
    if joints.len() != JOINT_COUNT {
        return Err(BodyError::JointCount { found: joints.len(), expected: JOINT_COUNT });
    }
    for (index, (node, expected)) in joints.iter().zip(JOINT_NAMES).enumerate() {
        let found = node.name().unwrap_or("");
        if found != expected {
            return Err(BodyError::JointName { index, found: found.to_string(), expected });
        }
    }
    check_parents(&gltf, &joints)?;

    let mut offsets = Vec::with_capacity(JOINT_COUNT);
    let mut end_sites = Vec::with_capacity(JOINT_COUNT);
    for (node, name) in joints.iter().zip(JOINT_NAMES) {
        let (t, r, s) = node.transform().decomposed();
        let r = Quat::from_array(r);
        if !(r.abs_diff_eq(Quat::IDENTITY, REST_TOL) || r.abs_diff_eq(-Quat::IDENTITY, REST_TOL)) {
            return Err(BodyError::RestFrame { joint: name, reason: format!("has rest rotation {r}") });
        }
        if !Vec3::from(s).abs_diff_eq(Vec3::ONE, REST_TOL) {
            return Err(BodyError::RestFrame { joint: name, reason: format!("has rest scale {s:?}") });
        }
        offsets.push(Vec3::from(t));
        end_sites.push(end_site(doc.nodes.get(node.index()), name)?);
    }
    let skeleton = Skeleton {
        names: JOINT_NAMES.iter().map(|n| n.to_string()).collect(),
        parents: JOINT_PARENTS.to_vec(),
        offsets,
        end_sites,
    };

    let ibms: Vec<[[f32; 4]; 4]> = skin
        .reader(|b| bin_only(b, blob))
        .read_inverse_bind_matrices()
        .ok_or(BodyError::RestFrame { joint: JOINT_NAMES[0], reason: "has no inverse bind matrices".into() })?
        .collect();
    if ibms.len() != JOINT_COUNT {
        return Err(BodyError::AttributeCount {
            attribute: "inverse bind matrix",
            found: ibms.len(),
            expected: JOINT_COUNT,
        });
    }
    for ((ibm, rest), name) in ibms.iter().zip(skeleton.rest_positions()).zip(JOINT_NAMES) {
        let ibm = Mat4::from_cols_array_2d(ibm);
        if !ibm.abs_diff_eq(Mat4::from_translation(-rest), BIND_TOL) {
            let reason = format!("has inverse bind matrix {ibm}, expected translate({})", -rest);
            return Err(BodyError::RestFrame { joint: name, reason });
        }
    }

    Ok((skeleton, read_mesh(&mesh, blob)?))
}

/// The GLB's own binary chunk; a body does not reference external buffers.
fn bin_only<'s>(buffer: gltf::Buffer<'_>, blob: Option<&'s [u8]>) -> Option<&'s [u8]> {
    match buffer.source() {
        gltf::buffer::Source::Bin => blob,
        gltf::buffer::Source::Uri(_) => None,
    }
}

/// Each joint's parent node must be the canonical parent joint (the root: no parent at all).
fn check_parents(gltf: &gltf::Gltf, joints: &[gltf::Node<'_>]) -> Result<(), BodyError> {
    let mut parent_of = vec![None; gltf.nodes().len()];
    for node in gltf.nodes() {
        for child in node.children() {
            parent_of[child.index()] = Some(node.index());
        }
    }
    let describe = |node: Option<usize>| -> String {
        match node {
            None => "none (a root)".to_string(),
            Some(n) => match joints.iter().position(|j| j.index() == n) {
                Some(j) => JOINT_NAMES[j].to_string(),
                None => format!("node {n} (not a skin joint)"),
            },
        }
    };
    for (j, node) in joints.iter().enumerate() {
        let found = parent_of[node.index()];
        let expected = JOINT_PARENTS[j].map(|p| joints[p].index());
        if found != expected {
            let expected = JOINT_PARENTS[j].map_or_else(|| "none (a root)".to_string(), |p| JOINT_NAMES[p].to_string());
            return Err(BodyError::JointParent { joint: JOINT_NAMES[j], found: describe(found), expected });
        }
    }
    Ok(())
}

fn end_site(node: Option<&NodeJson>, joint: &'static str) -> Result<Option<Vec3>, BodyError> {
    let Some(site) = node.and_then(|n| n.extras.as_ref()).and_then(|e| e.get("end_site")) else {
        return Ok(None);
    };
    let xyz: Option<Vec<f32>> =
        site.as_array().map(|a| a.iter().filter_map(|v| v.as_f64()).map(|v| v as f32).collect());
    match xyz.as_deref() {
        Some(&[x, y, z]) => Ok(Some(Vec3::new(x, y, z))),
        _ => Err(BodyError::RestFrame { joint, reason: format!("has a malformed extras.end_site {site}") }),
    }
}

fn read_mesh(mesh: &gltf::Mesh<'_>, blob: Option<&[u8]>) -> Result<RestMesh, BodyError> {
    let count = mesh.primitives().len();
    let (Some(primitive), 1) = (mesh.primitives().next(), count) else {
        return Err(BodyError::Topology(format!("{count} primitives, expected one")));
    };
    if primitive.mode() != Mode::Triangles {
        return Err(BodyError::Topology(format!("mode {:?}", primitive.mode())));
    }
    let reader = primitive.reader(|b| bin_only(b, blob));
    let positions: Vec<[f32; 3]> = reader.read_positions().ok_or(BodyError::MissingAttribute("POSITION"))?.collect();
    let normals: Vec<[f32; 3]> = reader.read_normals().ok_or(BodyError::MissingAttribute("NORMAL"))?.collect();
    let joints: Vec<[u16; 4]> =
        reader.read_joints(0).ok_or(BodyError::MissingAttribute("JOINTS_0"))?.into_u16().collect();
    let weights: Vec<[f32; 4]> =
        reader.read_weights(0).ok_or(BodyError::MissingAttribute("WEIGHTS_0"))?.into_f32().collect();
    let indices: Vec<u32> = reader.read_indices().ok_or(BodyError::MissingAttribute("indices"))?.into_u32().collect();

    let n = positions.len();
    for (attribute, found) in [("NORMAL", normals.len()), ("JOINTS_0", joints.len()), ("WEIGHTS_0", weights.len())] {
        if found != n {
            return Err(BodyError::AttributeCount { attribute, found, expected: n });
        }
    }
    if !indices.len().is_multiple_of(3) {
        return Err(BodyError::Topology(format!("{} indices is not a whole number of triangles", indices.len())));
    }
    if let Some(i) = indices.iter().find(|&&i| i as usize >= n) {
        return Err(BodyError::Topology(format!("index {i} is beyond the {n} vertices")));
    }

    let mut joints32 = Vec::with_capacity(n);
    for (vertex, (js, ws)) in joints.iter().zip(&weights).enumerate() {
        let sum: f32 = ws.iter().sum();
        if !sum.is_finite() || (sum - 1.0).abs() > WEIGHT_TOL || ws.iter().any(|w| !w.is_finite() || *w < 0.0) {
            return Err(BodyError::Weights { vertex, sum });
        }
        let mut out = [0u32; 4];
        for k in 0..4 {
            let joint = u32::from(js[k]);
            if joint as usize >= JOINT_COUNT {
                if ws[k] > 0.0 {
                    return Err(BodyError::JointIndex { vertex, joint, count: JOINT_COUNT });
                }
                continue; // an unused slot; keep joint 0
            }
            out[k] = joint;
        }
        joints32.push(out);
    }
    Ok(RestMesh { positions, normals, joints: joints32, weights, indices })
}
