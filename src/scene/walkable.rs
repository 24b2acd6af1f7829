//! The 2D walkable grid: floor cells where a standing body fits.
//!
//! A cell is walkable when the floor is under it (a ray down from knee height lands on the floor
//! height, or the floor is the assumed ground plane) and the SDF along its vertical axis, from
//! [`STEP_HEIGHT`] to the head height, stays at least the body radius: nothing within that radius of
//! the body's axis between the ankles and the top of the head.

use glam::{Vec2, Vec3};
use serde::Serialize;

use super::{bvh::SceneBvh, SdfGrid};

/// Obstacles lower than this (rugs, thresholds) do not block walking.
pub const STEP_HEIGHT: f32 = 0.25;

#[derive(Clone, Copy, Debug, Serialize)]
pub struct WalkableOptions {
    pub cell: f32,
    pub body_radius: f32,
    pub head_height: f32,
}

impl Default for WalkableOptions {
    fn default() -> Self {
        WalkableOptions { cell: 0.1, body_radius: 0.2, head_height: 1.8 }
    }
}

#[derive(Clone, Debug)]
pub struct WalkableGrid {
    /// Centre of cell (0, 0) on the floor plane (x, z).
    pub origin: Vec2,
    pub cell: f32,
    pub width: usize,
    pub depth: usize,
    pub floor_height: f32,
    /// Floor exists under the cell.
    pub supported: Vec<bool>,
    pub walkable: Vec<bool>,
}

impl WalkableGrid {
    pub fn index(&self, i: usize, j: usize) -> usize {
        i + self.width * j
    }

    pub fn cell_center(&self, i: usize, j: usize) -> Vec3 {
        Vec3::new(self.origin.x + i as f32 * self.cell, self.floor_height, self.origin.y + j as f32 * self.cell)
    }

    /// Cell containing (x, z), if inside the grid.
    pub fn cell_of(&self, p: Vec3) -> Option<(usize, usize)> {
        let f = (Vec2::new(p.x, p.z) - self.origin) / self.cell + Vec2::splat(0.5);
        let (i, j) = (f.x.floor(), f.y.floor());
        (i >= 0.0 && j >= 0.0 && (i as usize) < self.width && (j as usize) < self.depth).then(|| (i as usize, j as usize))
    }

    pub fn is_walkable(&self, p: Vec3) -> bool {
        self.cell_of(p).is_some_and(|(i, j)| self.walkable[self.index(i, j)])
    }

    /// Walkable cells over cells with floor under them.
    pub fn walkable_fraction(&self) -> f32 {
        let floor = self.supported.iter().filter(|&&s| s).count();
        let walk = self.walkable.iter().filter(|&&w| w).count();
        if floor == 0 { 0.0 } else { walk as f32 / floor as f32 }
    }
}

/// Build the grid over `(min, max)` in x/z. `real_floor` says whether a floor surface exists to ray-cast
/// against; otherwise the floor is the assumed ground plane everywhere.
pub fn build(
    sdf: &SdfGrid,
    bvh: &SceneBvh,
    floor_height: f32,
    real_floor: bool,
    min: Vec2,
    max: Vec2,
    opts: &WalkableOptions,
) -> WalkableGrid {
    let width = (((max.x - min.x) / opts.cell).floor() as usize).max(1);
    let depth = (((max.y - min.y) / opts.cell).floor() as usize).max(1);
    let origin = min + Vec2::splat(opts.cell * 0.5);
    let mut grid = WalkableGrid {
        origin,
        cell: opts.cell,
        width,
        depth,
        floor_height,
        supported: vec![false; width * depth],
        walkable: vec![false; width * depth],
    };
    let cells: Vec<(bool, bool)> = crate::par::map_range(width * depth, |k| {
        let c = grid.cell_center(k % width, k / width);
        let supported = !real_floor
            || bvh
                .ray_cast(c + Vec3::Y * STEP_HEIGHT, -Vec3::Y, STEP_HEIGHT + 0.1)
                .is_some_and(|h| (h.point.y - floor_height).abs() < 0.05 && h.normal.y > 0.9);
        let steps = ((opts.head_height - STEP_HEIGHT) / (sdf.voxel * 0.5)).ceil() as usize;
        let clear = supported
            && (0..=steps).all(|s| {
                let y = floor_height + STEP_HEIGHT + (opts.head_height - STEP_HEIGHT) * s as f32 / steps as f32;
                sdf.sample(Vec3::new(c.x, y, c.z)) >= opts.body_radius
            });
        (supported, clear)
    });
    for (k, (s, w)) in cells.into_iter().enumerate() {
        grid.supported[k] = s;
        grid.walkable[k] = w;
    }
    grid
}
