//! Upward-facing surfaces of one object, measured for what a body needs of them.
//!
//! The object is seen from above on a 5 cm raster: rays down through its own triangles find every
//! upward-facing face per column (up to four layers: a bunk bed has two); neighbouring faces within
//! 3 cm of height join into one region. Each region is then measured, never named: its oriented
//! rectangle (the smallest-area one, so a turned bed keeps its 2 x 1.4 m), how much of that rectangle
//! it fills (a bathtub's rim fills little), the free space above it, whether there is knee space under
//! a thin top (a table) or something solid (a mattress), and what lies just beyond each edge (a
//! backrest rising, room for the legs falling away, or more of the same surface).

use glam::{Vec2, Vec3};
use serde::Serialize;

use super::{Aabb, accel::SceneBvh};

pub const RASTER: f32 = 0.05;
const JOIN_HEIGHT: f32 = 0.03;
const MIN_AREA: f32 = 0.04;
/// Samples per region for the free space above and the space beneath.
const SAMPLES: usize = 25;

/// A rectangle on the floor plane, turned by `axis` (the unit direction of its first side in x, z).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Rect {
    /// Centre (x, z).
    pub center: Vec2,
    pub axis: Vec2,
    /// Side lengths along `axis` and across it; `size.x >= size.y`.
    pub size: Vec2,
}

impl Rect {
    pub fn across(&self) -> Vec2 {
        Vec2::new(-self.axis.y, self.axis.x)
    }

    /// `p` (x, z) in the rectangle's frame: along and across, from its centre.
    pub fn local(&self, p: Vec2) -> Vec2 {
        let d = p - self.center;
        Vec2::new(d.dot(self.axis), d.dot(self.across()))
    }

    /// The point at (u, v) in [-0.5, 0.5]^2 of the rectangle.
    pub fn point(&self, u: f32, v: f32) -> Vec2 {
        self.center + self.axis * (u * self.size.x) + self.across() * (v * self.size.y)
    }

    pub fn contains(&self, p: Vec2, margin: f32) -> bool {
        let l = self.local(p).abs();
        l.x <= self.size.x * 0.5 + margin && l.y <= self.size.y * 0.5 + margin
    }

    /// The smallest-area rectangle around square cells of edge `cell` centred at `points`: tried at
    /// every 3 degrees of a quarter turn, axis-aligned first so that ties keep a room's own axes.
    pub fn enclosing(points: &[Vec2], cell: f32) -> Rect {
        let mut best: Option<(f32, Rect)> = None;
        for step in 0..30 {
            let a = (step as f32 * 3.0).to_radians();
            let axis = Vec2::new(a.cos(), a.sin());
            let across = Vec2::new(-axis.y, axis.x);
            let (mut lo, mut hi) = (Vec2::splat(f32::MAX), Vec2::splat(f32::MIN));
            for p in points {
                let l = Vec2::new(p.dot(axis), p.dot(across));
                lo = lo.min(l);
                hi = hi.max(l);
            }
            // A cell's half-width in the turned frame.
            let pad = (axis.x.abs() + axis.y.abs()) * cell * 0.5;
            let (lo, hi) = (lo - pad, hi + pad);
            let size = hi - lo;
            let mid = (lo + hi) * 0.5;
            let center = axis * mid.x + across * mid.y;
            let area = size.x * size.y;
            if best.as_ref().is_none_or(|(b, _)| area < b * 0.99) {
                let r = if size.x >= size.y {
                    Rect { center, axis, size }
                } else {
                    Rect { center, axis: across, size: Vec2::new(size.y, size.x) }
                };
                best = Some((area, r));
            }
        }
        best.map(|(_, r)| r).unwrap_or(Rect { center: Vec2::ZERO, axis: Vec2::X, size: Vec2::ZERO })
    }
}

/// What lies just beyond one edge of a surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Edge {
    /// The object rises at least 15 cm above the surface within 18 cm of the edge: a backrest, an armrest, a headboard.
    Raised,
    /// Nothing in the scene within 20 cm below the surface's height: room to put the legs down.
    Free,
    /// Anything else (the next cushion, a rim, a wall close by).
    Level,
}

/// One measured region. Edges are in the order +axis, -axis, +across, -across.
#[derive(Clone, Debug)]
pub struct Region {
    /// Median world height.
    pub height: f32,
    pub rect: Rect,
    pub area: f32,
    /// Share of the rectangle the region covers.
    pub fill: f32,
    /// Median free space above (capped at 2.5 m).
    pub free_above: f32,
    /// Share of samples with knee space beneath: a top at most 12 cm thick with 30 cm clear under it.
    pub open_beneath: f32,
    pub edges: [Edge; 4],
    /// The raster cells (x, z centres), for joining regions.
    pub cells: Vec<Vec2>,
}

/// The regions of an object (`own`: its triangles alone; `scene`: everything), and its footprint area
/// seen from above.
pub fn regions(own: &SceneBvh, scene: &SceneBvh, b: Aabb, floor: f32) -> (Vec<Region>, f32) {
    let nx = ((b.size().x / RASTER).ceil() as usize).max(1);
    let nz = ((b.size().z / RASTER).ceil() as usize).max(1);
    let top = b.max.y + 0.01;
    let column =
        |k: usize| Vec2::new(b.min.x + ((k % nx) as f32 + 0.5) * RASTER, b.min.z + ((k / nx) as f32 + 0.5) * RASTER);
    // Every upward face per column, top down.
    let layers: Vec<Vec<f32>> = crate::par::map_range(nx * nz, |k| {
        let c = column(k);
        let mut o = Vec3::new(c.x, top, c.y);
        let mut found = Vec::new();
        while let Some(h) = own.ray_cast(o, -Vec3::Y, o.y - b.min.y + 0.02) {
            // The winding normal: a ray inside a slab also meets its bottom face, which faces down.
            if h.winding_normal.y > 0.9 && found.last().is_none_or(|&last: &f32| last - h.point.y > JOIN_HEIGHT) {
                found.push(h.point.y);
            }
            o = h.point - Vec3::Y * 0.005;
            if found.len() == 4 {
                break;
            }
        }
        found
    });
    let footprint = layers.iter().filter(|l| !l.is_empty()).count() as f32 * RASTER * RASTER;
    let regions = flood(&layers, nx, nz)
        .into_iter()
        .filter(|cells| cells.len() as f32 * RASTER * RASTER >= MIN_AREA)
        .map(|cells| {
            let points: Vec<Vec2> = cells.iter().map(|&(k, _)| column(k)).collect();
            let mut hs: Vec<f32> = cells.iter().map(|&(_, h)| h).collect();
            hs.sort_by(f32::total_cmp);
            measure(own, scene, floor, b, hs[hs.len() / 2], points)
        })
        .collect();
    (regions, footprint)
}

/// Flood fill over (column, layer) nodes whose heights are within JOIN_HEIGHT of a neighbour's.
fn flood(layers: &[Vec<f32>], nx: usize, nz: usize) -> Vec<Vec<(usize, f32)>> {
    let base: Vec<usize> = layers
        .iter()
        .scan(0, |acc, l| {
            let b = *acc;
            *acc += l.len();
            Some(b)
        })
        .collect();
    let mut seen = vec![false; layers.iter().map(Vec::len).sum()];
    let mut out = Vec::new();
    for start in 0..nx * nz {
        for layer in 0..layers[start].len() {
            if std::mem::replace(&mut seen[base[start] + layer], true) {
                continue;
            }
            let mut stack = vec![(start, layers[start][layer])];
            let mut cells = Vec::new();
            while let Some((k, h)) = stack.pop() {
                cells.push((k, h));
                let (i, j) = (k % nx, k / nx);
                let neighbours = [
                    (i > 0).then(|| k - 1),
                    (i + 1 < nx).then_some(k + 1),
                    (j > 0).then(|| k - nx),
                    (j + 1 < nz).then_some(k + nx),
                ];
                for n in neighbours.into_iter().flatten() {
                    for (l, &hn) in layers[n].iter().enumerate() {
                        if !seen[base[n] + l] && (hn - h).abs() < JOIN_HEIGHT {
                            seen[base[n] + l] = true;
                            stack.push((n, hn));
                        }
                    }
                }
            }
            out.push(cells);
        }
    }
    out
}

fn measure(own: &SceneBvh, scene: &SceneBvh, floor: f32, b: Aabb, height: f32, cells: Vec<Vec2>) -> Region {
    let rect = Rect::enclosing(&cells, RASTER);
    let area = cells.len() as f32 * RASTER * RASTER;
    let step = (cells.len() / SAMPLES).max(1);
    let samples: Vec<Vec2> = cells.iter().step_by(step).copied().collect();
    let at = |p: Vec2, y: f32| Vec3::new(p.x, y, p.y);
    let median = |mut v: Vec<f32>| {
        v.sort_by(f32::total_cmp);
        v[v.len() / 2]
    };
    let free_above = median(
        samples.iter().map(|&p| scene.ray_cast(at(p, height + 0.01), Vec3::Y, 2.5).map_or(2.5, |h| h.t)).collect(),
    );
    // Nothing of the object under a top: an open sheet, or a solid standing on the floor with no
    // bottom face (a scan: fused to the floor). Inside a solid, rays out sideways leave through
    // the backs of its faces.
    let within_solid = |p: Vec2| {
        let o = at(p, height - 0.05);
        let out = [Vec3::X, -Vec3::X, Vec3::Z, -Vec3::Z];
        out.iter()
            .filter(|&&d| own.ray_cast(o, d, b.size().max_element()).is_some_and(|h| h.winding_normal.dot(d) > 0.0))
            .count()
            >= 3
    };
    let knee_space = |p: Vec2| {
        // Below the top face: its own bottom face (a slab's thickness), then what stands under it.
        let below = |y: f32| own.ray_cast(at(p, y), -Vec3::Y, y - b.min.y + 0.02);
        let Some(first) = below(height - 0.005) else { return height - floor >= 0.3 && !within_solid(p) };
        let (thickness, bottom) =
            if first.winding_normal.y < -0.5 { (height - first.point.y, first.point.y) } else { (0.0, height) };
        let next = if thickness > 0.0 { below(bottom - 0.005).map_or(floor, |h| h.point.y) } else { first.point.y };
        thickness <= 0.12 && bottom - next.max(floor) >= 0.3
    };
    let open_beneath = samples.iter().filter(|&&p| knee_space(p)).count() as f32 / samples.len() as f32;
    let edge = |u: f32, v: f32, outward: Vec2| {
        let mut raised = 0;
        let mut free = 0;
        for t in [-0.4, -0.2, 0.0, 0.2, 0.4] {
            let (pu, pv) = if u != 0.0 { (u, t) } else { (t, v) };
            let p = rect.point(pu, pv);
            // Every 3 cm across the edge: a chair's back is a 3 cm slab, which 7 cm steps stepped over.
            let rises = [-0.08, -0.05, -0.02, 0.01, 0.04, 0.07, 0.1, 0.14, 0.18].iter().any(|&d| {
                own.ray_cast(at(p + outward * d, b.max.y + 0.01), -Vec3::Y, b.max.y - height)
                    .is_some_and(|h| h.point.y >= height + 0.15)
            });
            let q = p + outward * 0.15;
            let drops = scene.ray_cast(at(q, height + 0.05), -Vec3::Y, 0.25).is_none();
            raised += rises as u32;
            free += drops as u32;
        }
        if raised >= 2 {
            Edge::Raised
        } else if free >= 3 {
            Edge::Free
        } else {
            Edge::Level
        }
    };
    let (axis, across) = (rect.axis, rect.across());
    let edges = [edge(0.5, 0.0, axis), edge(-0.5, 0.0, -axis), edge(0.0, 0.5, across), edge(0.0, -0.5, -across)];
    let fill = (area / (rect.size.x * rect.size.y).max(1e-6)).min(1.0);
    Region { height, rect, area, fill, free_above, open_beneath, edges, cells }
}

/// Regions whose cells come within `gap` of each other, at heights within 3 cm, as groups of indices
/// (a sofa's cushions make one run a body can lie along).
pub fn runs(regions: &[&Region], gap: f32) -> Vec<Vec<usize>> {
    let near = |a: &Region, b: &Region| {
        (a.height - b.height).abs() <= JOIN_HEIGHT
            && a.cells.iter().any(|p| b.cells.iter().any(|q| (*p - *q).abs().max_element() <= gap + RASTER))
    };
    let mut group: Vec<usize> = (0..regions.len()).collect();
    for i in 0..regions.len() {
        for j in i + 1..regions.len() {
            if near(regions[i], regions[j]) {
                let (gi, gj) = (group[i], group[j]);
                group.iter_mut().filter(|g| **g == gj).for_each(|g| *g = gi);
            }
        }
    }
    let mut out: Vec<Vec<usize>> = Vec::new();
    for g in 0..regions.len() {
        let members: Vec<usize> = (0..regions.len()).filter(|&i| group[i] == g).collect();
        if !members.is_empty() {
            out.push(members);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enclosing_rectangle_follows_a_turned_bed() {
        let turn = 30f32.to_radians();
        let (axis, across) = (Vec2::new(turn.cos(), turn.sin()), Vec2::new(-turn.sin(), turn.cos()));
        let mut points = Vec::new();
        for i in 0..40 {
            for j in 0..28 {
                let (u, v) = ((i as f32 + 0.5) * RASTER - 1.0, (j as f32 + 0.5) * RASTER - 0.7);
                points.push(axis * u + across * v + Vec2::new(3.0, -1.0));
            }
        }
        let r = Rect::enclosing(&points, RASTER);
        assert!((r.size - Vec2::new(2.0, 1.4)).abs().max_element() < 0.12, "{:?}", r.size);
        assert!(r.axis.dot(axis).abs() > 0.99, "{:?}", r.axis);
        assert!(r.contains(Vec2::new(3.0, -1.0) + axis * 0.9, 0.0));
        assert!(!r.contains(Vec2::new(3.0, -1.0) + across * 0.9, 0.0));
    }

    #[test]
    fn an_axis_aligned_square_keeps_the_axes() {
        let points: Vec<Vec2> =
            (0..100).map(|k| Vec2::new((k % 10) as f32 * RASTER, (k / 10) as f32 * RASTER)).collect();
        let r = Rect::enclosing(&points, RASTER);
        assert!(r.axis.x.abs() > 0.999 || r.axis.y.abs() > 0.999, "{:?}", r.axis);
        assert!((r.size - Vec2::splat(0.5)).abs().max_element() < 1e-4, "{:?}", r.size);
    }
}
