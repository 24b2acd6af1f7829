//! A scan-like copy of a scene: the level set of its distance field, a little outside the surfaces,
//! remeshed as one surface (naive surface nets), without what lies under the floor. As a depth
//! scanner's fused mesh arrives (the paper's PROX rooms): no objects, the floor a single sheet,
//! furniture fused to it and to any wall it touches, thin parts thickened and rounded. The analysis
//! corpus uses it to check that such rooms are split and read.

use fast_surface_nets::ndshape::RuntimeShape;
use fast_surface_nets::{SurfaceNetsBuffer, surface_nets};
use glam::{UVec3, Vec3};

use super::accel::SceneBvh;
use super::{Mesh, Scene, analysis, sdf_bake};

/// The surface `offset` metres outside every triangle of `scene`, sampled every `voxel` metres.
pub fn scan_mesh(scene: &Scene, voxel: f32, offset: f32) -> Mesh {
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
    fill_cavities(&mut grid.values, grid.dims);
    let shape = RuntimeShape::<u32, 3>::new(grid.dims.to_array());
    let mut out = SurfaceNetsBuffer::default();
    surface_nets(&grid.values, &shape, [0; 3], (grid.dims - 1).to_array(), &mut out);
    // Grid coordinates are voxel indices; voxel (0, 0, 0) is centred on the grid's origin.
    let positions: Vec<Vec3> = out.positions.iter().map(|p| grid.origin + Vec3::from(*p) * voxel).collect();
    // A scanner in the room sees nothing under the floor.
    let floor = analysis::detect_floor(scene).height + offset - 0.5 * voxel;
    let indices = out
        .indices
        .chunks_exact(3)
        .filter(|t| t.iter().any(|&i| positions[i as usize].y >= floor))
        .flatten()
        .copied()
        .collect();
    let mut mesh = Mesh { positions, indices, color: [0.6, 0.6, 0.6, 1.0], ..Default::default() };
    mesh.compute_normals();
    mesh
}

/// Makes solid every outside voxel that the open air around the grid cannot reach (6-connected): a
/// scanner sees no cavity inside a piece of furniture (overlapping parts of a model leave them).
fn fill_cavities(values: &mut [f32], dims: UVec3) {
    let (nx, ny, nz) = (dims.x as usize, dims.y as usize, dims.z as usize);
    let mut reached = vec![false; values.len()];
    let mut queue: Vec<usize> = Vec::new();
    let on_boundary =
        |x: usize, y: usize, z: usize| x == 0 || y == 0 || z == 0 || x == nx - 1 || y == ny - 1 || z == nz - 1;
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let i = x + nx * (y + ny * z);
                if on_boundary(x, y, z) && values[i] > 0.0 {
                    reached[i] = true;
                    queue.push(i);
                }
            }
        }
    }
    while let Some(i) = queue.pop() {
        let (x, y, z) = (i % nx, i / nx % ny, i / (nx * ny));
        let steps =
            [(x > 0, i.wrapping_sub(1)), (x + 1 < nx, i + 1), (y > 0, i.wrapping_sub(nx)), (y + 1 < ny, i + nx)];
        let layers = [(z > 0, i.wrapping_sub(nx * ny)), (z + 1 < nz, i + nx * ny)];
        for (inside_grid, j) in steps.into_iter().chain(layers) {
            if inside_grid && !reached[j] && values[j] > 0.0 {
                reached[j] = true;
                queue.push(j);
            }
        }
    }
    for (v, r) in values.iter_mut().zip(reached) {
        if *v > 0.0 && !r {
            *v = -*v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::SceneObject;
    use crate::scene::test_meshes::boxed;
    use crate::scene::units::FrameFix;

    #[test]
    fn overlapping_parts_leave_no_cavity() {
        // Two boxes overlapping: the overlap is even-parity "outside" to the sign votes.
        let parts = [
            boxed(Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.5, 1.0)),
            boxed(Vec3::new(0.5, 0.0, 0.0), Vec3::new(1.5, 0.5, 1.0)),
        ];
        let objects = parts.map(|m| SceneObject { name: "p".into(), name_category: None, meshes: vec![m] });
        let scene = Scene { name: "two".into(), objects: objects.into(), frame: FrameFix::identity() };
        let m = scan_mesh(&scene, 0.025, 0.015);
        // Within both boxes: no outer face of the pair comes closer than the offset.
        let within = |p: Vec3| p.x > 0.51 && p.x < 0.99 && p.y > 0.01 && p.y < 0.49 && p.z > 0.01 && p.z < 0.99;
        let inner = m.triangles().filter(|t| within((t[0] + t[1] + t[2]) / 3.0)).count();
        assert_eq!(inner, 0, "a surface inside the overlap");
    }

    #[test]
    fn a_box_comes_back_a_little_larger_with_its_faces_wound_outwards() {
        let lo = Vec3::new(-0.5, 0.0, -0.3);
        let hi = Vec3::new(0.5, 0.4, 0.3);
        let scene = Scene {
            name: "box".into(),
            objects: vec![SceneObject { name: "box".into(), name_category: None, meshes: vec![boxed(lo, hi)] }],
            frame: FrameFix::identity(),
        };
        let m = scan_mesh(&scene, 0.025, 0.015);
        let b = m.bounds();
        assert!((b.max - hi - Vec3::splat(0.015)).abs().max_element() < 0.01, "{b:?}");
        assert!((lo - b.min - Vec3::splat(0.015)).abs().max_element() < 0.01, "{b:?}");
        // The top's faces look up: triangles wound counter-clockwise seen from outside.
        let top_up =
            m.triangles().filter(|t| t.iter().all(|p| p.y > hi.y)).all(|t| (t[1] - t[0]).cross(t[2] - t[0]).y > 0.0);
        assert!(top_up);
    }
}
