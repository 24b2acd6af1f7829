//! Linear blend skinning on the CPU: the twin of the GPU kernel in `gpu::kernels::skinning`, which
//! computes the same sums in the same order.

use glam::{Mat4, Vec3};

use super::model::BodyModel;

/// Skinned positions and normals of every vertex of `model` under `skin` (one matrix per joint, as
/// [`super::Skeleton::skin_matrices`] gives). Influences naming a joint beyond `skin` are skipped.
/// Normals use the matrices' linear part, exact for the rigid matrices FK produces.
pub fn skin_cpu(model: &BodyModel, skin: &[Mat4]) -> (Vec<Vec3>, Vec<Vec3>) {
    crate::par::map_range(model.positions.len(), |v| skin_vertex(model, v, skin)).into_iter().unzip()
}

/// One skinned vertex, the skinning kernel's output element (24 bytes, no padding).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SkinnedVertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
}

/// CPU twin of the skinning kernel: `skins` holds `model.skeleton.len()` matrices per character; the
/// result is character-major like the GPU output. A trailing partial set of matrices is ignored.
pub fn skin_characters(model: &BodyModel, skins: &[Mat4]) -> Vec<SkinnedVertex> {
    let joints = model.skeleton.len().max(1);
    skins
        .chunks_exact(joints)
        .flat_map(|skin| {
            let (positions, normals) = skin_cpu(model, skin);
            positions
                .into_iter()
                .zip(normals)
                .map(|(p, n): (Vec3, Vec3)| SkinnedVertex { position: p.to_array(), normal: n.to_array() })
        })
        .collect()
}

/// Vertex `v` of `model` under `skin`; `(0, 0, 0)` for a vertex index beyond the mesh.
pub(crate) fn skin_vertex(model: &BodyModel, v: usize, skin: &[Mat4]) -> (Vec3, Vec3) {
    let (Some(p), Some(n), Some(joints), Some(weights)) =
        (model.positions.get(v), model.normals.get(v), model.joints.get(v), model.weights.get(v))
    else {
        return (Vec3::ZERO, Vec3::ZERO);
    };
    let (p, n) = (Vec3::from(*p), Vec3::from(*n));
    let (mut sp, mut sn) = (Vec3::ZERO, Vec3::ZERO);
    for (&j, &w) in joints.iter().zip(weights) {
        if let Some(m) = skin.get(j as usize) {
            sp += w * m.transform_point3(p);
            sn += w * m.transform_vector3(n);
        }
    }
    (sp, sn.normalize_or_zero())
}

#[cfg(test)]
mod tests {
    use glam::Quat;

    use super::*;
    use crate::body::{Joint, Pose};

    #[test]
    fn rest_pose_gives_the_rest_mesh() {
        let model = BodyModel::canonical();
        let (positions, normals) = skin_cpu(model, &model.skeleton.skin_matrices(&Pose::rest(&model.skeleton)));
        for (v, (p, n)) in positions.iter().zip(&normals).enumerate() {
            assert!(p.abs_diff_eq(Vec3::from(model.positions[v]), 1e-6), "vertex {v}: {p}");
            assert!(n.abs_diff_eq(Vec3::from(model.normals[v]), 1e-5), "normal {v}: {n}");
        }
    }

    #[test]
    fn a_rigid_turn_turns_every_vertex() {
        let model = BodyModel::canonical();
        let mut pose = Pose::rest(&model.skeleton);
        let q = Quat::from_rotation_y(0.7);
        pose.rotations[Joint::Hips.index()] = q;
        let (positions, normals) = skin_cpu(model, &model.skeleton.skin_matrices(&pose));
        for v in (0..model.vertex_count()).step_by(97) {
            let expected = pose.root + q * (Vec3::from(model.positions[v]) - pose.root);
            assert!(positions[v].abs_diff_eq(expected, 1e-5), "vertex {v}");
            assert!(normals[v].abs_diff_eq(q * Vec3::from(model.normals[v]), 1e-5), "normal {v}");
        }
    }

    #[test]
    fn too_few_matrices_do_not_panic() {
        let model = BodyModel::canonical();
        let (positions, _) = skin_cpu(model, &[Mat4::IDENTITY; 3]);
        assert_eq!(positions.len(), model.vertex_count());
        assert_eq!(skin_vertex(model, usize::MAX, &[]), (Vec3::ZERO, Vec3::ZERO));
    }
}
