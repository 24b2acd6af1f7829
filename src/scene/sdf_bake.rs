//! Baking the scene's signed distance field.
//!
//! **Distance**: exact unsigned distance to the nearest triangle through the BVH ([`SceneBvh::closest`]),
//! truncated at [`TRUNCATION`]. Voxels are done row by row along x, each query bounded by the previous
//! voxel's distance plus one voxel (the field is 1-Lipschitz), which prunes the search hard.
//!
//! **Sign**, robust to meshes that are not watertight: six votes per voxel, the ray-parity of the axis
//! lines through it in both directions (-x, +x, -y, +y, -z, +z), counted by scan-converting every
//! triangle onto the three families of grid lines. A voxel is inside when at least 4 of 6 votes say
//! odd: a closed mesh gives 6/6, a box with a missing face still gives 5/6 inside, a lone open sheet
//! gives at most 1/6 and so stays outside. Lines are nudged off the voxel lattice by an irrational
//! fraction of a voxel so they never run exactly through the shared edges of axis-aligned geometry.
//!
//! **Floor**: when the scene has a floor, the half-space below it is solid (`min` with `y - floor`), so a
//! foot under the floor counts as penetration even where the floor mesh is a single open plane.

use glam::{UVec3, Vec3};

use super::{SdfGrid, accel::SceneBvh};

/// Distances beyond this are stored as this (BPS and scoring never need farther).
pub const TRUNCATION: f32 = 2.0;
/// Fraction of a voxel the scan lines are moved off the lattice.
const NUDGE: [f32; 2] = [0.013_579_1, 0.024_681_3];

/// Grid covering `min..max` at `voxel` spacing, all values unset.
pub fn empty_grid(min: Vec3, max: Vec3, voxel: f32) -> SdfGrid {
    let dims = (((max - min) / voxel).ceil().as_uvec3() + UVec3::ONE).max(UVec3::splat(2));
    SdfGrid { origin: min, voxel, dims, values: vec![TRUNCATION; (dims.x * dims.y * dims.z) as usize] }
}

/// Per voxel: how many of the six axis rays see an odd number of crossings.
pub fn inside_votes(grid: &SdfGrid, triangles: &[[Vec3; 3]]) -> Vec<u8> {
    let d = grid.dims;
    let mut votes = vec![0u8; grid.values.len()];
    // Axis a is the line direction; (u, v) the other two axes, in that order.
    for a in 0..3 {
        let (u, v) = ((a + 1) % 3, (a + 2) % 3);
        let (nu, nv, na) = (d[u] as usize, d[v] as usize, d[a] as usize);
        let mut hits: Vec<Vec<f32>> = vec![Vec::new(); nu * nv];
        let line_pos = |axis: usize, i: usize, nudge: f32| grid.origin[axis] + (i as f32 + nudge) * grid.voxel;
        for t in triangles {
            let (pu, pv) = ([t[0][u], t[1][u], t[2][u]], [t[0][v], t[1][v], t[2][v]]);
            let area = (pu[1] - pu[0]) * (pv[2] - pv[0]) - (pu[2] - pu[0]) * (pv[1] - pv[0]);
            if area.abs() < 1e-12 {
                continue; // parallel to the lines
            }
            let range = |p: [f32; 3], axis: usize, nudge: f32, n: usize| {
                let lo = ((p.iter().copied().fold(f32::MAX, f32::min) - grid.origin[axis]) / grid.voxel - nudge).ceil();
                let hi =
                    ((p.iter().copied().fold(f32::MIN, f32::max) - grid.origin[axis]) / grid.voxel - nudge).floor();
                (lo.max(0.0) as usize, (hi.min(n as f32 - 1.0)).max(-1.0) as i64)
            };
            let (iu0, iu1) = range(pu, u, NUDGE[0], nu);
            let (iv0, iv1) = range(pv, v, NUDGE[1], nv);
            for iu in iu0 as i64..=iu1 {
                let x = line_pos(u, iu as usize, NUDGE[0]);
                for iv in iv0 as i64..=iv1 {
                    let y = line_pos(v, iv as usize, NUDGE[1]);
                    // Barycentric coordinates of the line's foot in the projected triangle.
                    let w0 = ((pu[1] - x) * (pv[2] - y) - (pu[2] - x) * (pv[1] - y)) / area;
                    let w1 = ((pu[2] - x) * (pv[0] - y) - (pu[0] - x) * (pv[2] - y)) / area;
                    let w2 = 1.0 - w0 - w1;
                    if w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0 {
                        let s = w0 * t[0][a] + w1 * t[1][a] + w2 * t[2][a];
                        hits[iu as usize + nu * iv as usize].push(s);
                    }
                }
            }
        }
        for iv in 0..nv {
            for iu in 0..nu {
                let line = &mut hits[iu + nu * iv];
                if line.is_empty() {
                    continue;
                }
                line.sort_by(f32::total_cmp);
                let mut below = 0usize;
                for ia in 0..na {
                    let s = grid.origin[a] + ia as f32 * grid.voxel;
                    while below < line.len() && line[below] < s {
                        below += 1;
                    }
                    let mut idx = [0u32; 3];
                    idx[a] = ia as u32;
                    idx[u] = iu as u32;
                    idx[v] = iv as u32;
                    let k = grid.index(idx[0], idx[1], idx[2]);
                    votes[k] += (below % 2) as u8 + ((line.len() - below) % 2) as u8;
                }
            }
        }
    }
    votes
}

/// Unsigned distances of one z-slab `z0..z1` (values for those slices, x fastest).
pub fn distance_slab(grid: &SdfGrid, bvh: &SceneBvh, z0: u32, z1: u32) -> Vec<f32> {
    let d = grid.dims;
    let rows: Vec<(u32, u32)> = (z0..z1).flat_map(|z| (0..d.y).map(move |y| (y, z))).collect();
    crate::par::map(&rows, |&(y, z)| {
        let mut row = Vec::with_capacity(d.x as usize);
        let mut bound = TRUNCATION;
        for x in 0..d.x {
            let p = grid.voxel_center(x, y, z);
            let limit = (bound + grid.voxel * 1.01).min(TRUNCATION);
            let dist = bvh.closest(p, limit).map_or(TRUNCATION, |c| c.distance);
            row.push(dist);
            bound = dist;
        }
        row
    })
    .into_iter()
    .flatten()
    .collect()
}

/// Signed value from an unsigned distance, the inside votes and the optional solid floor.
pub fn signed(grid: &SdfGrid, index: usize, distance: f32, votes: u8, floor: Option<f32>) -> f32 {
    let mesh = if votes >= 4 { -distance } else { distance };
    match floor {
        Some(h) => {
            let y = grid.origin.y + (index as u32 / grid.dims.x % grid.dims.y) as f32 * grid.voxel;
            mesh.min(y - h)
        }
        None => mesh,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn box_tris(lo: Vec3, hi: Vec3, skip_top: bool) -> Vec<[Vec3; 3]> {
        let c = |i: u32| {
            Vec3::new(
                if i & 1 == 0 { lo.x } else { hi.x },
                if i & 2 == 0 { lo.y } else { hi.y },
                if i & 4 == 0 { lo.z } else { hi.z },
            )
        };
        // Faces as corner quads (any winding: the sign method ignores orientation).
        let faces: [[u32; 4]; 6] = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]];
        faces
            .iter()
            .filter(|f| !(skip_top && f == &&[2, 3, 7, 6]))
            .flat_map(|f| [[c(f[0]), c(f[1]), c(f[2])], [c(f[0]), c(f[2]), c(f[3])]])
            .collect()
    }

    fn bake(tris: &[[Vec3; 3]], floor: Option<f32>) -> SdfGrid {
        let mut g = empty_grid(Vec3::splat(-1.0), Vec3::splat(1.0), 0.05);
        let bvh = SceneBvh::from_triangles(tris, &vec![0; tris.len()]);
        let votes = inside_votes(&g, tris);
        let dist = distance_slab(&g, &bvh, 0, g.dims.z);
        g.values = (0..dist.len()).map(|i| signed(&g, i, dist[i], votes[i], floor)).collect();
        g
    }

    #[test]
    fn closed_box_is_negative_inside_and_exact_outside() {
        let g = bake(&box_tris(Vec3::splat(-0.5), Vec3::splat(0.5), false), None);
        assert!((g.sample(Vec3::ZERO) + 0.5).abs() < 1e-4);
        assert!((g.sample(Vec3::new(0.8, 0.0, 0.0)) - 0.3).abs() < 1e-4);
        assert!((g.sample(Vec3::new(0.0, -0.7, 0.0)) - 0.2).abs() < 1e-4);
    }

    #[test]
    fn open_box_still_has_an_inside() {
        let g = bake(&box_tris(Vec3::splat(-0.5), Vec3::splat(0.5), true), None);
        for p in [Vec3::ZERO, Vec3::new(0.3, -0.3, 0.2), Vec3::new(-0.2, 0.3, -0.3)] {
            assert!(g.sample(p) < 0.0, "{p} should be inside the open box");
        }
        assert!(g.sample(Vec3::new(0.0, 0.8, 0.0)) > 0.0);
    }

    #[test]
    fn open_sheet_stays_outside_but_solid_floor_is_inside() {
        let sheet = vec![
            [Vec3::new(-0.9, 0.0, -0.9), Vec3::new(0.9, 0.0, -0.9), Vec3::new(0.9, 0.0, 0.9)],
            [Vec3::new(-0.9, 0.0, -0.9), Vec3::new(0.9, 0.0, 0.9), Vec3::new(-0.9, 0.0, 0.9)],
        ];
        let g = bake(&sheet, None);
        assert!((g.sample(Vec3::new(0.1, -0.3, 0.1)) - 0.3).abs() < 1e-3);
        let g = bake(&sheet, Some(0.0));
        assert!((g.sample(Vec3::new(0.1, -0.3, 0.1)) + 0.3).abs() < 1e-3);
        assert!((g.sample(Vec3::new(0.1, 0.4, 0.1)) - 0.4).abs() < 1e-3);
    }
}
