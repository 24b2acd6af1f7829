//! A user's rigged humanoid as its glTF file has it: the skin joints (names, hierarchy, rest world
//! transforms from the scene graph) and the skinned meshes at rest with their materials' base colours.
//! Nothing here assumes a naming convention; [`super::mapping`] reads the names.

use glam::{Mat4, Quat, Vec3};
use gltf::mesh::Mode;

use super::CharacterError;

/// Most joints a rig may have (the skinning path indexes joints as u8 in exports).
pub const MAX_RIG_JOINTS: usize = 256;
/// A human-sized character in metres: its rest mesh is this tall at least and at most.
const HEIGHT_RANGE: (f32, f32) = (0.4, 3.0);
/// Weights are renormalised (files round them); a vertex whose weights sum to less than this has none.
const MIN_WEIGHT_SUM: f32 = 1e-3;

#[derive(Clone, Debug, PartialEq)]
pub struct RigJoint {
    pub name: String,
    /// Rig joint index of the parent: the nearest ancestor node that is a joint.
    pub parent: Option<usize>,
}

/// One material's slice of the merged index list.
#[derive(Clone, Debug, PartialEq)]
pub struct RigMaterial {
    pub name: String,
    /// Linear RGBA.
    pub color: [f32; 4],
    pub indices: std::ops::Range<usize>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Rig {
    /// Parents before children.
    pub joints: Vec<RigJoint>,
    /// Each joint's world transform at rest (the file's scene graph; metres).
    pub rest_world: Vec<Mat4>,
    /// Rest mesh in the file's world frame (every skinned mesh of the file merged).
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    /// Rig joint indices.
    pub vertex_joints: Vec<[u32; 4]>,
    /// Normalised to sum to 1.
    pub weights: Vec<[f32; 4]>,
    pub indices: Vec<u32>,
    pub materials: Vec<RigMaterial>,
}

impl Rig {
    pub fn from_glb(bytes: &[u8]) -> Result<Rig, CharacterError> {
        let gltf = crate::gltf_check::open(bytes).map_err(CharacterError::Parse)?;
        let blob = gltf.blob.as_deref();
        let node_count = gltf.nodes().len();
        let mut parent_of = vec![None; node_count];
        for node in gltf.nodes() {
            for child in node.children() {
                parent_of[child.index()] = Some(node.index());
            }
        }
        // gltf_check::open made sure the nodes form a tree of bounded depth.
        let local: Vec<Mat4> = gltf.nodes().map(|n| Mat4::from_cols_array_2d(&n.transform().matrix())).collect();
        let mut world = vec![None; node_count];
        fn world_of(n: usize, parent_of: &[Option<usize>], local: &[Mat4], world: &mut [Option<Mat4>]) -> Mat4 {
            if let Some(m) = world[n] {
                return m;
            }
            let m = match parent_of[n] {
                Some(p) => world_of(p, parent_of, local, world) * local[n],
                None => local[n],
            };
            world[n] = Some(m);
            m
        }
        let world: Vec<Mat4> = (0..node_count).map(|n| world_of(n, &parent_of, &local, &mut world)).collect();

        // The joints of every skin a mesh uses, as one set in tree order (parents first).
        let skinned: Vec<(gltf::Mesh<'_>, gltf::Skin<'_>)> =
            gltf.nodes().filter_map(|n| Some((n.mesh()?, n.skin()?))).collect();
        if skinned.is_empty() {
            return Err(CharacterError::NoSkinnedMesh);
        }
        let mut is_joint = vec![false; node_count];
        for (_, skin) in &skinned {
            for j in skin.joints() {
                is_joint[j.index()] = true;
            }
        }
        let depth = |mut n: usize| {
            let mut d = 0;
            while let Some(p) = parent_of[n] {
                (n, d) = (p, d + 1);
            }
            d
        };
        let mut nodes: Vec<usize> = (0..node_count).filter(|&n| is_joint[n]).collect();
        nodes.sort_by_key(|&n| (depth(n), n));
        if nodes.len() > MAX_RIG_JOINTS {
            return Err(CharacterError::Rig(format!("{} joints; at most {MAX_RIG_JOINTS} are supported", nodes.len())));
        }
        let joint_of = |node: usize| nodes.iter().position(|&n| n == node);
        let joints: Vec<RigJoint> = nodes
            .iter()
            .map(|&n| {
                let mut up = parent_of[n];
                while let Some(p) = up.filter(|&p| !is_joint[p]) {
                    up = parent_of[p];
                }
                let name = gltf.nodes().nth(n).and_then(|node| node.name().map(str::to_owned));
                RigJoint { name: name.unwrap_or_else(|| format!("node{n}")), parent: up.and_then(joint_of) }
            })
            .collect();
        let rest_world: Vec<Mat4> = nodes.iter().map(|&n| world[n]).collect();

        let mut rig = Rig {
            joints,
            rest_world,
            positions: Vec::new(),
            normals: Vec::new(),
            vertex_joints: Vec::new(),
            weights: Vec::new(),
            indices: Vec::new(),
            materials: Vec::new(),
        };
        for (mesh, skin) in &skinned {
            let skin_joints: Vec<usize> =
                skin.joints().map(|j| joint_of(j.index()).expect("every skin joint is a rig joint")).collect();
            let ibms: Vec<Mat4> = match skin.reader(|b| bin_only(b, blob)).read_inverse_bind_matrices() {
                Some(m) => m.map(|m| Mat4::from_cols_array_2d(&m)).collect(),
                None => vec![Mat4::IDENTITY; skin_joints.len()],
            };
            if ibms.len() != skin_joints.len() {
                let (i, j) = (ibms.len(), skin_joints.len());
                return Err(CharacterError::Rig(format!(
                    "skin {}: {i} inverse bind matrices for {j} joints",
                    skin.index()
                )));
            }
            let bind: Vec<Mat4> = skin_joints.iter().zip(&ibms).map(|(&j, ibm)| rig.rest_world[j] * *ibm).collect();
            for primitive in mesh.primitives() {
                rig.push_primitive(&primitive, blob, &skin_joints, &bind)?;
            }
        }
        if rig.indices.is_empty() {
            return Err(CharacterError::Rig("the skinned meshes have no triangles".into()));
        }
        let (lo, hi) =
            rig.positions.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), p| (lo.min(p.y), hi.max(p.y)));
        let height = hi - lo;
        if !(HEIGHT_RANGE.0..=HEIGHT_RANGE.1).contains(&height) {
            return Err(CharacterError::Rig(format!(
                "the character is {height:.2} m tall at rest; a humanoid in metres (glTF's unit) is {:.1} to {:.1} m",
                HEIGHT_RANGE.0, HEIGHT_RANGE.1
            )));
        }
        Ok(rig)
    }

    /// Rest world position of joint `j`.
    pub fn rest_position(&self, j: usize) -> Vec3 {
        self.rest_world[j].w_axis.truncate()
    }

    /// Rest world rotation of joint `j`, its scale removed.
    pub fn rest_rotation(&self, j: usize) -> Quat {
        let (_, r, _) = self.rest_world[j].to_scale_rotation_translation();
        r.normalize()
    }

    /// Whether `a` is `b` or one of its ancestors.
    pub fn is_ancestor(&self, a: usize, mut b: usize) -> bool {
        loop {
            if a == b {
                return true;
            }
            match self.joints[b].parent {
                Some(p) => b = p,
                None => return false,
            }
        }
    }

    /// One triangle primitive, skinned to rest and appended.
    fn push_primitive(
        &mut self,
        primitive: &gltf::Primitive<'_>,
        blob: Option<&[u8]>,
        skin_joints: &[usize],
        bind: &[Mat4],
    ) -> Result<(), CharacterError> {
        if primitive.mode() != Mode::Triangles {
            return Ok(()); // lines and points are no body
        }
        let missing = |what: &str| CharacterError::Rig(format!("a skinned primitive has no {what}"));
        let reader = primitive.reader(|b| bin_only(b, blob));
        let positions: Vec<Vec3> =
            reader.read_positions().ok_or_else(|| missing("POSITION"))?.map(Vec3::from).collect();
        let n = positions.len();
        let normals: Vec<Vec3> = match reader.read_normals() {
            Some(r) => r.map(Vec3::from).collect(),
            None => vec![Vec3::ZERO; n],
        };
        let mut joints: Vec<[u16; 4]> = reader.read_joints(0).ok_or_else(|| missing("JOINTS_0"))?.into_u16().collect();
        let weights: Vec<[f32; 4]> = reader.read_weights(0).ok_or_else(|| missing("WEIGHTS_0"))?.into_f32().collect();
        let indices: Vec<u32> = match reader.read_indices() {
            Some(r) => r.into_u32().collect(),
            None => (0..n as u32).collect(),
        };
        if normals.len() != n || joints.len() != n || weights.len() != n {
            return Err(CharacterError::Rig("a skinned primitive's attributes differ in length".into()));
        }
        if !indices.len().is_multiple_of(3) || indices.iter().any(|&i| i as usize >= n) {
            return Err(CharacterError::Rig(
                "a skinned primitive's indices are no triangle list of its vertices".into(),
            ));
        }
        let base = self.positions.len() as u32;
        for v in 0..n {
            let (mut p, mut q) = (Vec3::ZERO, Vec3::ZERO);
            let mut js = [0u32; 4];
            let mut ws = weights[v];
            let mut sum: f32 = ws.iter().filter(|w| w.is_finite() && **w > 0.0).sum();
            if sum < MIN_WEIGHT_SUM {
                // Exporters leave a stray vertex unweighted: it follows the skin's first joint.
                (ws, sum) = ([1.0, 0.0, 0.0, 0.0], 1.0);
                joints[v] = [0; 4];
            }
            for k in 0..4 {
                let w = if ws[k].is_finite() && ws[k] > 0.0 { ws[k] / sum } else { 0.0 };
                ws[k] = w;
                if w == 0.0 {
                    continue;
                }
                let Some(&joint) = skin_joints.get(usize::from(joints[v][k])) else {
                    return Err(CharacterError::Rig(format!(
                        "vertex {v} names joint {} beyond its skin",
                        joints[v][k]
                    )));
                };
                js[k] = joint as u32;
                let m = bind[usize::from(joints[v][k])];
                p += w * m.transform_point3(positions[v]);
                q += w * m.transform_vector3(normals[v]);
            }
            self.positions.push(p);
            self.normals.push(q.normalize_or_zero());
            self.vertex_joints.push(js);
            self.weights.push(ws);
        }
        let first = self.indices.len();
        self.indices.extend(indices.iter().map(|&i| base + i));
        let material = primitive.material();
        self.materials.push(RigMaterial {
            name: material.name().unwrap_or("material").to_owned(),
            color: material.pbr_metallic_roughness().base_color_factor(),
            indices: first..self.indices.len(),
        });
        Ok(())
    }
}

/// Whether `bytes` is a character file rather than a scene: a glTF whose every mesh is skinned.
pub fn is_character(bytes: &[u8]) -> bool {
    let Ok(gltf) = crate::gltf_check::open(bytes) else { return false };
    let meshes: Vec<gltf::Node<'_>> = gltf.nodes().filter(|n| n.mesh().is_some()).collect();
    !meshes.is_empty() && meshes.iter().all(|n| n.skin().is_some())
}

/// The GLB's own binary chunk; a character does not reference external buffers.
fn bin_only<'s>(buffer: gltf::Buffer<'_>, blob: Option<&'s [u8]>) -> Option<&'s [u8]> {
    match buffer.source() {
        gltf::buffer::Source::Bin => blob,
        gltf::buffer::Source::Uri(_) => None,
    }
}
