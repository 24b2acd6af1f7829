//! The 2D walkable grid: floor cells where a standing body fits.
//!
//! A cell is walkable when the floor is under it (a ray down from knee height lands on the floor
//! height, or the floor is the assumed ground plane) and the SDF along its vertical axis, from
//! [`STEP_HEIGHT`] to the head height, stays at least the body radius: nothing within that radius of
//! the body's axis between the ankles and the top of the head.

use glam::{Vec2, Vec3};
use serde::Serialize;

use super::{SdfGrid, accel::SceneBvh};

/// Obstacles lower than this (rugs, thresholds) do not block walking.
pub const STEP_HEIGHT: f32 = 0.25;

/// See [`WalkableGrid::open_spot_near`]: small, so a room's open middle is worth a few metres' walk
/// from a point that falls in a doorway or between furniture.
pub const OPEN_SPOT_DISTANCE_COST: f32 = 0.05;
/// Free floor (metres) a default start spot should have around it.
pub const SPOT_ROOM: f32 = 1.0;
/// Default start spots keep at least this far apart (two bodies plus a step).
pub const SPOT_SPACING: f32 = 1.0;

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
        (i >= 0.0 && j >= 0.0 && (i as usize) < self.width && (j as usize) < self.depth)
            .then_some((i as usize, j as usize))
    }

    pub fn is_walkable(&self, p: Vec3) -> bool {
        self.cell_of(p).is_some_and(|(i, j)| self.walkable[self.index(i, j)])
    }

    /// Per cell, how many cells it is from the nearest blocked cell (not walkable, or beyond the
    /// grid's edge), counting diagonal steps as one; 0 for blocked cells.
    pub fn clearance_cells(&self) -> Vec<u32> {
        let mut dist: Vec<u32> = self.walkable.iter().map(|&w| if w { u32::MAX } else { 0 }).collect();
        let mut queue = std::collections::VecDeque::new();
        for j in 0..self.depth {
            for i in 0..self.width {
                let k = self.index(i, j);
                let edge = i == 0 || j == 0 || i + 1 == self.width || j + 1 == self.depth;
                if dist[k] == 0 {
                    queue.push_back((i, j));
                } else if edge {
                    dist[k] = 1;
                    queue.push_back((i, j));
                }
            }
        }
        while let Some((i, j)) = queue.pop_front() {
            let d = dist[self.index(i, j)];
            for (di, dj) in [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)] {
                let (a, b) = (i as isize + di, j as isize + dj);
                if a < 0 || b < 0 || a as usize >= self.width || b as usize >= self.depth {
                    continue;
                }
                let k = self.index(a as usize, b as usize);
                if dist[k] > d + 1 {
                    dist[k] = d + 1;
                    queue.push_back((a as usize, b as usize));
                }
            }
        }
        dist
    }

    /// Per cell, the walking distance (m) from the nearest of the walkable cells `from` (indices), over
    /// walkable cells with diagonal steps; `f32::INFINITY` where none can be walked to.
    pub fn walking_distances(&self, from: &[usize]) -> Vec<f32> {
        // In tenths of a cell: 10 a side step, 14 a diagonal one.
        let mut cost = vec![u32::MAX; self.walkable.len()];
        let mut queue = std::collections::BinaryHeap::new();
        for &k in from.iter().filter(|&&k| self.walkable[k]) {
            cost[k] = 0;
            queue.push(std::cmp::Reverse((0u32, k)));
        }
        while let Some(std::cmp::Reverse((c, k))) = queue.pop() {
            if c > cost[k] {
                continue;
            }
            let (i, j) = ((k % self.width) as isize, (k / self.width) as isize);
            for (di, dj) in [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)] {
                let (a, b) = (i + di, j + dj);
                if a < 0 || b < 0 || a as usize >= self.width || b as usize >= self.depth {
                    continue;
                }
                let n = self.index(a as usize, b as usize);
                let step = if di != 0 && dj != 0 { 14 } else { 10 };
                if self.walkable[n] && c + step < cost[n] {
                    cost[n] = c + step;
                    queue.push(std::cmp::Reverse((c + step, n)));
                }
            }
        }
        cost.iter().map(|&c| if c == u32::MAX { f32::INFINITY } else { c as f32 * 0.1 * self.cell }).collect()
    }

    /// A walkable cell centre near `p` (x, z) with room around it: the best trade of clearance
    /// (capped at `enough` metres, more does not matter) against distance from `p` (each metre away
    /// costs `OPEN_SPOT_DISTANCE_COST` metres of clearance). `None` when no cell is walkable.
    pub fn open_spot_near(&self, p: Vec3, enough: f32) -> Option<Vec3> {
        let clearance = self.clearance_cells();
        let target = Vec2::new(p.x, p.z);
        let score = |k: usize| {
            let c = self.cell_center(k % self.width, k / self.width);
            let room = (clearance[k] as f32 * self.cell).min(enough);
            room - OPEN_SPOT_DISTANCE_COST * Vec2::new(c.x, c.z).distance(target)
        };
        (0..clearance.len())
            .filter(|&k| self.walkable[k])
            .max_by(|&a, &b| score(a).total_cmp(&score(b)))
            .map(|k| self.cell_center(k % self.width, k / self.width))
    }

    /// A start spot per character: the `picked` one where there is one, else the walkable cell with
    /// the most room (up to [`SPOT_ROOM`]) nearest `centre` (the trade [`Self::open_spot_near`] makes,
    /// so the first character stands where it always did) at least [`SPOT_SPACING`] from the others.
    pub fn start_spots(&self, centre: Vec3, picked: &[Option<Vec3>]) -> Vec<Vec3> {
        let clearance = self.clearance_cells();
        let mut cells: Vec<(f32, Vec3)> = (0..clearance.len())
            .filter(|&k| self.walkable[k])
            .map(|k| {
                let c = self.cell_center(k % self.width, k / self.width);
                let room = (clearance[k] as f32 * self.cell).min(SPOT_ROOM);
                let away = Vec3::new(c.x - centre.x, 0.0, c.z - centre.z).length();
                (room - OPEN_SPOT_DISTANCE_COST * away, c)
            })
            .collect();
        cells.sort_by(|a, b| b.0.total_cmp(&a.0));
        let mut taken: Vec<Vec3> = picked.iter().flatten().copied().collect();
        let free = |p: Vec3, taken: &[Vec3]| {
            taken.iter().all(|q| Vec3::new(p.x - q.x, 0.0, p.z - q.z).length() >= SPOT_SPACING)
        };
        let fallback = Vec3::new(centre.x, self.floor_height, centre.z);
        let mut out = Vec::with_capacity(picked.len());
        for pick in picked {
            let p = pick.unwrap_or_else(|| {
                let best = cells.iter().find(|(_, c)| free(*c, &taken)).or(cells.first());
                best.map_or(fallback, |(_, c)| *c)
            });
            if pick.is_none() {
                taken.push(p);
            }
            out.push(p);
        }
        out
    }

    /// The heading (radians about +Y, 0 = +Z) of the straight walk of `distance` metres from `from`
    /// that stays on walkable cells farthest, of 16, and among those the one that ends with the most
    /// room around it (towards a room's open middle). For showing a motion in the open.
    pub fn clear_heading(&self, from: Vec3, distance: f32) -> f32 {
        let clearance = self.clearance_cells();
        let steps = (distance / (0.5 * self.cell)).ceil().max(1.0) as usize;
        let score = |h: f32| {
            let at = |k: usize| from + Vec3::new(h.sin(), 0.0, h.cos()) * (distance * k as f32 / steps as f32);
            let clear = (1..=steps).take_while(|&k| self.is_walkable(at(k))).count();
            let room = self.cell_of(at(clear)).map_or(0, |(i, j)| clearance[self.index(i, j)]);
            (clear, room)
        };
        let headings = (0..16).map(|k| k as f32 * std::f32::consts::TAU / 16.0);
        headings.map(|h| (h, score(h))).fold((0.0, (0, 0)), |best, c| if c.1 > best.1 { c } else { best }).0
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
    let cells: Vec<(bool, bool)> =
        crate::par::map_range(width * depth, |k| cell_state(&grid, k, sdf, bvh, real_floor, opts));
    for (k, (s, w)) in cells.into_iter().enumerate() {
        grid.supported[k] = s;
        grid.walkable[k] = w;
    }
    grid
}

/// Whether cell `k` of `grid` has floor under it and room for a body: (supported, walkable).
pub(crate) fn cell_state(
    grid: &WalkableGrid,
    k: usize,
    sdf: &SdfGrid,
    bvh: &SceneBvh,
    real_floor: bool,
    opts: &WalkableOptions,
) -> (bool, bool) {
    let c = grid.cell_center(k % grid.width, k / grid.width);
    let floor_height = grid.floor_height;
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
    fn clearance_counts_cells_to_the_nearest_blocked_one() {
        let g = grid(&["#######", "#.....#", "#.....#", "#.....#", "#######"]);
        let c = g.clearance_cells();
        assert_eq!(c[g.index(0, 0)], 0);
        assert_eq!(c[g.index(1, 1)], 1);
        assert_eq!(c[g.index(3, 2)], 2);
        // Walkable cells on the grid's edge are one cell from the outside.
        assert_eq!(grid(&["...", "...", "..."]).clearance_cells()[0], 1);
    }

    /// The walk goes round a wall through its gap, diagonal steps counted as 1.4 cells; a closed-off
    /// cell cannot be walked to.
    #[test]
    fn walking_distances_go_round_walls() {
        let g = grid(&["...#...", "...#.#.", ".....#."]);
        let d = g.walking_distances(&[g.index(0, 0)]);
        assert_eq!(d[g.index(2, 0)], 2.0);
        assert!((d[g.index(2, 2)] - 2.8).abs() < 1e-5, "{}", d[g.index(2, 2)]);
        // Over the wall it is 4 cells; round it through the gap in the bottom row 6.2.
        assert!((d[g.index(4, 0)] - 6.2).abs() < 1e-5, "{}", d[g.index(4, 0)]);
        assert_eq!(d[g.index(3, 0)], f32::INFINITY);
        assert!(d[g.index(6, 0)] > 6.0 && d[g.index(6, 0)].is_finite());
    }

    #[test]
    fn the_clear_heading_points_down_the_corridor() {
        let g = grid(&["#######", "#.....#", "#######"]);
        // From the corridor's left end only +X (heading pi/2) stays walkable.
        let h = g.clear_heading(Vec3::new(1.0, 0.5, 1.0), 3.0);
        assert!((h - std::f32::consts::FRAC_PI_2).abs() < 1e-5, "{h}");
        // In a hall, from beside the left wall, a short walk heads into the middle (+X), not along the wall.
        let hall = grid(&["#########", "#.......#", "#.......#", "#.......#", "#.......#", "#.......#", "#########"]);
        let h = hall.clear_heading(Vec3::new(1.0, 0.5, 3.0), 2.0);
        assert!((h - std::f32::consts::FRAC_PI_2).abs() < 1e-5, "{h}");
    }

    #[test]
    fn open_spots_trade_room_against_distance() {
        // A corridor on the left opens into a hall on the right.
        let g = grid(&[
            "###########",
            "#.#.......#",
            "#.#.......#",
            "#.........#",
            "#.#.......#",
            "#.#.......#",
            "###########",
        ]);
        // From the corridor, the hall (3 cells of room, 4 m away) beats staying (1 cell of room).
        assert_eq!(g.open_spot_near(Vec3::new(1.0, 0.0, 3.0), 3.0), Some(Vec3::new(5.0, 0.5, 3.0)));
        // With little room needed, the nearest walkable cell is good enough.
        assert_eq!(g.open_spot_near(Vec3::new(1.0, 0.0, 3.0), 1.0), Some(Vec3::new(1.0, 0.5, 3.0)));
        assert_eq!(grid(&["##", "##"]).open_spot_near(Vec3::ZERO, 1.0), None);
    }
}
