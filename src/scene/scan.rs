//! A scan-like copy of a scene: the level set of its distance field, a little outside the surfaces,
//! remeshed as one surface (naive surface nets). As a depth scanner's fused mesh arrives (the
//! paper's PROX rooms): no objects, the floor a single sheet (nothing under it), furniture fused to
//! it and to any wall it touches, thin parts thickened and rounded, no cavities inside the furniture. The analysis corpus uses it to check that such rooms
//! are split and read.

use fast_surface_nets::ndshape::RuntimeShape;
use fast_surface_nets::{SurfaceNetsBuffer, surface_nets};
use glam::{UVec3, Vec3};

use super::accel::SceneBvh;
use super::{Mesh, Scene, SceneObject, analysis, sdf_bake};

/// How far outside the surfaces a scan lies, in voxels: a part of no thickness comes out 1.2 voxels
/// thick, so that no sample falls through it (the pack's 1-2 cm table tops and chair legs).
const OFFSET_VOXELS: f32 = 0.6;

/// `scene` as a scanner delivers it: one object, "scan", of [`scan_mesh`].
pub fn scanned(scene: &Scene, voxel: f32) -> Scene {
    let object = SceneObject { name: "scan".into(), name_category: None, meshes: vec![scan_mesh(scene, voxel)] };
    Scene { name: scene.name.clone(), objects: vec![object], frame: scene.frame.clone() }
}

/// The surface a little outside every triangle of `scene`, sampled every `voxel` metres.
pub fn scan_mesh(scene: &Scene, voxel: f32) -> Mesh {
    let offset = OFFSET_VOXELS * voxel;
    let tris: Vec<[Vec3; 3]> = scene.triangles().map(|(t, _)| t).collect();
    let b = scene.bounds();
    // Two voxels beyond the offset surface on every side, so that it closes inside the grid.
    let pad = Vec3::splat(offset + 2.0 * voxel);
    let mut grid = sdf_bake::empty_grid(b.min - pad, b.max + pad, voxel);
    let bvh = SceneBvh::from_triangles(&tris, &vec![0; tris.len()]);
    let votes = sdf_bake::inside_votes(&grid, &tris);
    let distance = sdf_bake::distance_slab(&grid, &bvh, 0, grid.dims.z);
    grid.values =
        (0..distance.len()).map(|i| sdf_bake::signed(&grid, i, distance[i], votes[i], None) - offset).collect();
    // Air no side of the grid reaches is a cavity inside a model (overlapping parts leave them).
    let dims = grid.dims;
    let open = flood(&grid.values, dims);
    for (v, reached) in grid.values.iter_mut().zip(&open) {
        if *v > 0.0 && !reached {
            *v = -*v;
        }
    }
    let shape = RuntimeShape::<u32, 3>::new(dims.to_array());
    let mut out = SurfaceNetsBuffer::default();
    surface_nets(&grid.values, &shape, [0; 3], (dims - 1).to_array(), &mut out);
    // Grid coordinates are voxel indices; voxel (0, 0, 0) is centred on the grid's origin.
    let positions: Vec<Vec3> = out.positions.iter().map(|p| grid.origin + Vec3::from(*p) * voxel).collect();
    // A scanner in the room sees nothing under the floor.
    let floor = analysis::detect_floor(scene).height + offset - 0.5 * voxel;
    let above_floor = |t: &[u32]| t.iter().map(|&i| positions[i as usize].y).sum::<f32>() / 3.0 >= floor;
    let kept: Vec<u32> = out.indices.chunks_exact(3).filter(|t| above_floor(t)).flatten().copied().collect();
    compacted(&positions, &kept)
}

/// Outside voxels (positive) reached 6-connected from the grid's faces.
fn flood(values: &[f32], dims: UVec3) -> Vec<bool> {
    let (nx, ny, nz) = (dims.x as usize, dims.y as usize, dims.z as usize);
    let mut reached = vec![false; values.len()];
    let mut queue: Vec<usize> = Vec::new();
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let i = x + nx * (y + ny * z);
                let face = x == 0 || y == 0 || z == 0 || x == nx - 1 || y == ny - 1 || z == nz - 1;
                if face && values[i] > 0.0 {
                    reached[i] = true;
                    queue.push(i);
                }
            }
        }
    }
    while let Some(i) = queue.pop() {
        let (x, y, z) = (i % nx, i / nx % ny, i / (nx * ny));
        let steps = [(x > 0, i.wrapping_sub(1)), (x + 1 < nx, i + 1), (y > 0, i.wrapping_sub(nx))];
        let more = [(y + 1 < ny, i + nx), (z > 0, i.wrapping_sub(nx * ny)), (z + 1 < nz, i + nx * ny)];
        for (inside_grid, j) in steps.into_iter().chain(more) {
            if inside_grid && !reached[j] && values[j] > 0.0 {
                reached[j] = true;
                queue.push(j);
            }
        }
    }
    reached
}

/// A mesh of the `indices` triangles of `positions`, without the vertices they leave unused.
fn compacted(positions: &[Vec3], indices: &[u32]) -> Mesh {
    let mut remap = vec![u32::MAX; positions.len()];
    let mut mesh = Mesh { color: [0.6, 0.6, 0.6, 1.0], ..Default::default() };
    for &i in indices {
        if remap[i as usize] == u32::MAX {
            remap[i as usize] = mesh.positions.len() as u32;
            mesh.positions.push(positions[i as usize]);
        }
        mesh.indices.push(remap[i as usize]);
    }
    mesh.compute_normals();
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Aabb;
    use crate::scene::test_meshes::{boxed, closed_room, scene_of};

    #[test]
    fn overlapping_parts_leave_no_cavity() {
        // Two boxes overlapping: the overlap is even-parity "outside" to the sign votes.
        let scene = scene_of(vec![
            boxed(Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.5, 1.0)),
            boxed(Vec3::new(0.5, 0.0, 0.0), Vec3::new(1.5, 0.5, 1.0)),
        ]);
        let m = scan_mesh(&scene, 0.025);
        // Within both boxes: no outer face of the pair comes closer than the offset.
        let within = |p: Vec3| p.x > 0.51 && p.x < 0.99 && p.y > 0.01 && p.y < 0.49 && p.z > 0.01 && p.z < 0.99;
        let inner = m.triangles().filter(|t| within((t[0] + t[1] + t[2]) / 3.0)).count();
        assert_eq!(inner, 0, "a surface inside the overlap");
    }

    #[test]
    fn a_box_in_a_room_comes_back_larger_and_wound_outwards_with_nothing_under_the_floor() {
        let (lo, hi) = (Vec3::new(-0.5, 0.0, -0.3), Vec3::new(0.5, 0.4, 0.3));
        let mut parts = closed_room([1.0, 1.0], 1.0);
        parts.push(boxed(lo, hi));
        let scene = scene_of(parts);
        let m = scan_mesh(&scene, 0.025);
        let centre = |t: &[Vec3; 3]| (t[0] + t[1] + t[2]) / 3.0;
        let on_box = |c: Vec3| c.x.abs() < 0.6 && c.z.abs() < 0.4 && c.y > 0.1;
        let b = Aabb::from_points(m.triangles().filter(|t| on_box(centre(t))).flatten());
        assert!((b.max - hi - Vec3::splat(0.015)).abs().max_element() < 0.01, "{b:?}");
        // The box's top looks up: wound counter-clockwise seen from outside.
        assert!(
            m.triangles()
                .filter(|t| on_box(centre(t)) && centre(t).y > hi.y)
                .all(|t| (t[1] - t[0]).cross(t[2] - t[0]).y > 0.0)
        );
        assert!(m.triangles().all(|t| centre(&t).y > -0.02), "under the floor");
        let used: std::collections::HashSet<u32> = m.indices.iter().copied().collect();
        assert_eq!(used.len(), m.positions.len(), "unused vertices");
    }
}
