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

    /// Centre of the walkable cell nearest to `p` (in x, z) whose neighbours up to `margin` cells away
    /// are walkable too, so a body placed there has room to move; failing that the nearest walkable
    /// cell; `None` when no cell is walkable.
    pub fn nearest_walkable(&self, p: Vec3, margin: usize) -> Option<Vec3> {
        let open = |i: usize, j: usize, m: usize| {
            let (i0, j0) = (i.checked_sub(m), j.checked_sub(m));
            let (Some(i0), Some(j0)) = (i0, j0) else { return false };
            if i + m >= self.width || j + m >= self.depth {
                return false;
            }
            (j0..=j + m).all(|b| (i0..=i + m).all(|a| self.walkable.get(self.index(a, b)).copied().unwrap_or(false)))
        };
        let target = Vec2::new(p.x, p.z);
        let nearest = |m: usize| {
            (0..self.depth)
                .flat_map(|j| (0..self.width).map(move |i| (i, j)))
                .filter(|&(i, j)| open(i, j, m))
                .map(|(i, j)| self.cell_center(i, j))
                .min_by(|a, b| {
                    let d = |c: &Vec3| Vec2::new(c.x, c.z).distance_squared(target);
                    d(a).total_cmp(&d(b))
                })
        };
        nearest(margin).or_else(|| nearest(0))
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

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(walkable: &[&str]) -> WalkableGrid {
        let (width, depth) = (walkable[0].len(), walkable.len());
        let cells: Vec<bool> = walkable.iter().flat_map(|row| row.chars().map(|c| c == '.')).collect();
        WalkableGrid {
            origin: Vec2::ZERO,
            cell: 1.0,
            width,
            depth,
            floor_height: 0.5,
            supported: vec![true; cells.len()],
            walkable: cells,
        }
    }

    #[test]
    fn nearest_walkable_prefers_cells_with_room_around_them() {
        let g = grid(&["#####", "#...#", "#...#", "#...#", "##.##"]);
        // (2, 4) is walkable and nearest, but only (2, 2) has a walkable ring around it.
        assert_eq!(g.nearest_walkable(Vec3::new(2.0, 0.0, 5.0), 1), Some(Vec3::new(2.0, 0.5, 2.0)));
        assert_eq!(g.nearest_walkable(Vec3::new(2.0, 0.0, 5.0), 0), Some(Vec3::new(2.0, 0.5, 4.0)));
        // No cell has a two-cell margin: fall back to the nearest walkable one.
        assert_eq!(g.nearest_walkable(Vec3::new(0.0, 0.0, 0.0), 2), Some(Vec3::new(1.0, 0.5, 1.0)));
        assert_eq!(grid(&["##", "##"]).nearest_walkable(Vec3::ZERO, 0), None);
    }
}
