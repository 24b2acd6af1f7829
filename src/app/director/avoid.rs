//! Regions the user paints on the floor for the characters to keep out of: one flag per walkable-grid
//! cell, handed to the program runner as `avoid` (the route planner treats them as blocked).

use glam::{Vec2, Vec3};

use crate::scene::WalkableGrid;

#[derive(Clone, Debug, Default, PartialEq)]
pub struct AvoidMask {
    cells: Vec<bool>,
    width: usize,
    depth: usize,
    /// Counts changes, so views of the mask (the overlay) know when to redraw.
    pub generation: u64,
}

impl AvoidMask {
    /// Fits the mask to `grid`: a grid of another shape (a new scene) starts it empty.
    pub fn fit(&mut self, grid: &WalkableGrid) {
        if self.width != grid.width || self.depth != grid.depth || self.cells.len() != grid.walkable.len() {
            *self = AvoidMask {
                cells: vec![false; grid.walkable.len()],
                width: grid.width,
                depth: grid.depth,
                generation: self.generation + 1,
            };
        }
    }

    /// Marks (or with `value` false, clears) the cells whose centres lie within `radius` of `p` on the
    /// floor. Returns whether anything changed.
    pub fn paint(&mut self, grid: &WalkableGrid, p: Vec3, radius: f32, value: bool) -> bool {
        self.fit(grid);
        let reach = (radius / grid.cell).ceil() as i64 + 1;
        let Some((ci, cj)) = cell_near(grid, p) else { return false };
        let mut changed = false;
        for j in (cj - reach).max(0)..=(cj + reach).min(grid.depth as i64 - 1) {
            for i in (ci - reach).max(0)..=(ci + reach).min(grid.width as i64 - 1) {
                let c = grid.cell_center(i as usize, j as usize);
                if Vec2::new(c.x - p.x, c.z - p.z).length() <= radius {
                    let k = grid.index(i as usize, j as usize);
                    changed |= self.cells[k] != value;
                    self.cells[k] = value;
                }
            }
        }
        if changed {
            self.generation += 1;
        }
        changed
    }

    pub fn clear(&mut self) {
        if self.cells.iter().any(|&c| c) {
            self.cells.iter_mut().for_each(|c| *c = false);
            self.generation += 1;
        }
    }

    pub fn is_empty(&self) -> bool {
        !self.cells.iter().any(|&c| c)
    }

    pub fn count(&self) -> usize {
        self.cells.iter().filter(|&&c| c).count()
    }

    /// Per cell of the grid it was fitted to.
    pub fn cells(&self) -> &[bool] {
        &self.cells
    }

    /// What the runner takes: empty when nothing is painted (no avoided cells) or the mask does not
    /// fit `grid`.
    pub fn for_runner(&self, grid: &WalkableGrid) -> Vec<bool> {
        if self.is_empty() || self.cells.len() != grid.walkable.len() { Vec::new() } else { self.cells.clone() }
    }

    /// Runs of marked cells per grid row, as (row, first column, last column): what the overlay draws
    /// as one quad each.
    pub fn runs(&self) -> Vec<(usize, usize, usize)> {
        let mut out = Vec::new();
        for j in 0..self.depth {
            let row = &self.cells[j * self.width..(j + 1) * self.width];
            let mut i = 0;
            while i < row.len() {
                if row[i] {
                    let start = i;
                    while i + 1 < row.len() && row[i + 1] {
                        i += 1;
                    }
                    out.push((j, start, i));
                }
                i += 1;
            }
        }
        out
    }
}

/// The grid cell under `p`, or the nearest one when `p` is just outside (signed, for the brush).
fn cell_near(grid: &WalkableGrid, p: Vec3) -> Option<(i64, i64)> {
    if grid.width == 0 || grid.depth == 0 || !p.is_finite() {
        return None;
    }
    let f = (Vec2::new(p.x, p.z) - grid.origin) / grid.cell + Vec2::splat(0.5);
    Some((f.x.floor() as i64, f.y.floor() as i64))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> WalkableGrid {
        WalkableGrid {
            origin: Vec2::new(-1.0, -1.0),
            cell: 0.1,
            width: 21,
            depth: 21,
            floor_height: 0.0,
            supported: vec![true; 441],
            walkable: vec![true; 441],
        }
    }

    #[test]
    fn painting_marks_a_disc_of_cells_and_erasing_and_clearing_undo_it() {
        let g = grid();
        let mut m = AvoidMask::default();
        assert!(m.for_runner(&g).is_empty());
        assert!(m.paint(&g, Vec3::ZERO, 0.25, true));
        let n = m.count();
        // Cells within 0.25 m of the origin on a 0.1 m grid: 21.
        assert_eq!(n, 21);
        assert!(!m.paint(&g, Vec3::ZERO, 0.25, true), "painting again changes nothing");
        let avoid = m.for_runner(&g);
        assert_eq!(avoid.len(), g.walkable.len());
        assert!(avoid[g.index(10, 10)] && !avoid[g.index(0, 0)]);
        let runs = m.runs();
        assert_eq!(runs.iter().map(|(_, a, b)| b - a + 1).sum::<usize>(), n);
        assert!(runs.contains(&(10, 8, 12)), "{runs:?}");
        m.paint(&g, Vec3::new(0.0, 0.0, 0.0), 0.05, false);
        assert_eq!(m.count(), n - 1);
        // A brush off the grid's edge paints the cells it reaches, and far off, none.
        m.paint(&g, Vec3::new(1.1, 0.0, 1.1), 0.2, true);
        assert!(m.cells()[g.index(20, 20)]);
        assert!(!m.paint(&g, Vec3::new(50.0, 0.0, 0.0), 0.2, true));
        assert!(!m.paint(&g, Vec3::splat(f32::NAN), 0.2, true));
        let generation = m.generation;
        m.clear();
        assert!(m.is_empty() && m.generation > generation);
        // Another grid (a new scene) starts empty.
        m.paint(&g, Vec3::ZERO, 0.3, true);
        let mut other = grid();
        other.width = 20;
        other.walkable = vec![true; 420];
        m.fit(&other);
        assert!(m.is_empty() && m.cells().len() == 420);
    }
}
