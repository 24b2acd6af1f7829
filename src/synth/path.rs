//! Paths over the walkable grid: A* with a per-step cost, shortcutting by line of sight, and
//! resampling by arc length.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use glam::{Vec2, Vec3};

use super::mapper::NeuralMap;
use crate::body::Pose;
use crate::scene::{SceneAnalysis, WalkableGrid};

pub type Cell = (usize, usize);

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PathError {
    #[error("the start ({0:.2}, {1:.2}) is not on walkable floor")]
    StartBlocked(f32, f32),
    #[error("the goal ({0:.2}, {1:.2}) is not on walkable floor")]
    GoalBlocked(f32, f32),
    #[error(
        "no walkable route from ({0:.2}, {1:.2}) to ({2:.2}, {3:.2}): they are in areas the floor does not connect"
    )]
    Unreachable(f32, f32, f32, f32),
}

#[derive(PartialEq)]
struct Open {
    f: f32,
    g: f32,
    cell: usize,
}

impl Eq for Open {}
impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Open {
    // Smallest f first; ties by larger g (deeper) so the search runs straight.
    fn cmp(&self, other: &Self) -> Ordering {
        other.f.total_cmp(&self.f).then(self.g.total_cmp(&other.g))
    }
}

const STEPS: [(i32, i32); 8] = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)];

/// The nearest walkable cell to `p` within `radius` cells (people start next to furniture).
pub fn nearest_walkable(grid: &WalkableGrid, p: Vec3, radius: usize) -> Option<Cell> {
    walkable_near(grid, p, radius).first().copied()
}

/// The walkable cells within `radius` cells of `p`'s (a square), nearest first.
fn walkable_near(grid: &WalkableGrid, p: Vec3, radius: usize) -> Vec<Cell> {
    let Some((ci, cj)) = grid.cell_of(p) else { return Vec::new() };
    let r = radius as i64;
    let mut cells: Vec<(i64, Cell)> = (-r..=r)
        .flat_map(|dj| (-r..=r).map(move |di| (di, dj)))
        .filter_map(|(di, dj)| {
            let (i, j) = (ci as i64 + di, cj as i64 + dj);
            let inside = i >= 0 && j >= 0 && (i as usize) < grid.width && (j as usize) < grid.depth;
            (inside && grid.walkable[grid.index(i as usize, j as usize)])
                .then_some((di * di + dj * dj, (i as usize, j as usize)))
        })
        .collect();
    // Stable: of cells as near, the first in scan order.
    cells.sort_by_key(|c| c.0);
    cells.into_iter().map(|(_, c)| c).collect()
}

/// A* from `start` to `goal` over walkable cells, 8-connected (no corner cutting), where a step from
/// cell `a` in direction `dir` (unit, x/z) costs its length times `cost(a, dir)` (>= 1 keeps the
/// Euclidean heuristic admissible).
pub fn astar(
    grid: &WalkableGrid,
    start: Vec3,
    goal: Vec3,
    cost: impl Fn(Cell, Vec2) -> f32,
) -> Result<Vec<Vec3>, PathError> {
    let s = nearest_walkable(grid, start, 3).ok_or(PathError::StartBlocked(start.x, start.z))?;
    let g = nearest_walkable(grid, goal, 3).ok_or(PathError::GoalBlocked(goal.x, goal.z))?;
    let n = grid.width * grid.depth;
    let idx = |c: Cell| grid.index(c.0, c.1);
    let cell_of = |k: usize| (k % grid.width, k / grid.width);
    let h = |k: usize| {
        let (i, j) = cell_of(k);
        Vec2::new(i as f32 - g.0 as f32, j as f32 - g.1 as f32).length()
    };
    let mut best = vec![f32::INFINITY; n];
    let mut came = vec![usize::MAX; n];
    let mut heap = BinaryHeap::new();
    best[idx(s)] = 0.0;
    heap.push(Open { f: h(idx(s)), g: 0.0, cell: idx(s) });
    while let Some(Open { g: gk, cell, .. }) = heap.pop() {
        if cell == idx(g) {
            break;
        }
        if gk > best[cell] {
            continue;
        }
        let (i, j) = cell_of(cell);
        for (di, dj) in STEPS {
            let (ni, nj) = (i as i32 + di, j as i32 + dj);
            if ni < 0 || nj < 0 || ni as usize >= grid.width || nj as usize >= grid.depth {
                continue;
            }
            let (ni, nj) = (ni as usize, nj as usize);
            let walk = |a: usize, b: usize| grid.walkable[grid.index(a, b)];
            if !walk(ni, nj) || (di != 0 && dj != 0 && !(walk(ni, j) && walk(i, nj))) {
                continue;
            }
            let dir = Vec2::new(di as f32, dj as f32);
            let step = dir.length() * cost((i, j), dir.normalize()).max(1.0);
            let k = grid.index(ni, nj);
            let ng = gk + step;
            if ng < best[k] {
                best[k] = ng;
                came[k] = cell;
                heap.push(Open { f: ng + h(k), g: ng, cell: k });
            }
        }
    }
    if !best[idx(g)].is_finite() {
        return Err(PathError::Unreachable(start.x, start.z, goal.x, goal.z));
    }
    let mut cells = vec![idx(g)];
    while let Some(&k) = cells.last() {
        if came[k] == usize::MAX {
            break;
        }
        cells.push(came[k]);
    }
    cells.reverse();
    Ok(cells.into_iter().map(|k| grid.cell_center(k % grid.width, k / grid.width)).collect())
}

/// Whether the straight segment a-b stays on walkable cells (sampled at a quarter cell).
pub fn line_of_sight(grid: &WalkableGrid, a: Vec3, b: Vec3) -> bool {
    let steps = ((b - a).length() / (grid.cell * 0.25)).ceil().max(1.0) as usize;
    (0..=steps).all(|s| grid.is_walkable(a.lerp(b, s as f32 / steps as f32)))
}

/// Drops waypoints that a straight walkable segment can skip (string pulling).
pub fn shortcut(grid: &WalkableGrid, path: &[Vec3]) -> Vec<Vec3> {
    let Some(&first) = path.first() else { return Vec::new() };
    let mut out = vec![first];
    let mut k = 0;
    while k + 1 < path.len() {
        let mut next = k + 1;
        for j in (k + 2..path.len()).rev() {
            if line_of_sight(grid, path[k], path[j]) {
                next = j;
                break;
            }
        }
        out.push(path[next]);
        k = next;
    }
    out
}

pub fn length(path: &[Vec3]) -> f32 {
    path.windows(2).map(|w| w[0].distance(w[1])).sum()
}

/// The point at arc length `s` along `path` and the unit direction there.
pub fn at_length(path: &[Vec3], s: f32) -> (Vec3, Vec3) {
    let mut left = s.max(0.0);
    for w in path.windows(2) {
        let len = w[0].distance(w[1]);
        if left <= len && len > 1e-6 {
            return (w[0].lerp(w[1], left / len), (w[1] - w[0]) / len);
        }
        left -= len;
    }
    let n = path.len();
    let dir = if n >= 2 { (path[n - 1] - path[n - 2]).normalize_or_zero() } else { Vec3::Z };
    (path.last().copied().unwrap_or(Vec3::ZERO), dir)
}

/// Arc length of the point of `path` nearest `p` on the floor, among the stretch from 0.5 m before
/// `from` to 2 m after it, so that progress along a route that passes near itself does not jump.
pub fn project(path: &[Vec3], p: Vec3, from: f32) -> f32 {
    project_within(path, p, from - 0.5, from + 2.0)
}

/// Arc length of the point of `path` nearest `p` on the floor, anywhere along it.
pub fn project_all(path: &[Vec3], p: Vec3) -> f32 {
    project_within(path, p, f32::NEG_INFINITY, f32::INFINITY)
}

fn project_within(path: &[Vec3], p: Vec3, lo: f32, hi: f32) -> f32 {
    let mut best = (f32::INFINITY, lo.max(0.0));
    let mut s0 = 0.0;
    for w in path.windows(2) {
        let len = w[0].distance(w[1]);
        if len > 1e-6 && s0 + len >= lo && s0 <= hi {
            let d = w[1] - w[0];
            let t = ((p - w[0]).dot(d) / (len * len)).clamp(0.0, 1.0);
            let q = w[0] + d * t;
            let dist = Vec3::new(q.x - p.x, 0.0, q.z - p.z).length();
            if dist < best.0 {
                best = (dist, s0 + t * len);
            }
        }
        s0 += len;
    }
    best.1
}

/// Resampled every 10 cm and smoothed by a moving average over +-0.4 m, each point moved only where
/// it and the segments to its neighbours stay walkable: corners of the cell path become curves
/// people walk (checking the point alone, a curve cut the corner of a painted cell).
pub fn smooth(grid: &WalkableGrid, route: &[Vec3]) -> Vec<Vec3> {
    let len = length(route);
    let n = (len / 0.1).ceil().max(1.0) as usize;
    let dense: Vec<Vec3> = (0..=n).map(|k| at_length(route, len * k as f32 / n as f32).0).collect();
    let mut out = dense.clone();
    for k in 1..dense.len().saturating_sub(1) {
        let w = &dense[k.saturating_sub(4)..(k + 5).min(dense.len())];
        let m = w.iter().copied().sum::<Vec3>() / w.len() as f32;
        if grid.is_walkable(m) && line_of_sight(grid, out[k - 1], m) && line_of_sight(grid, m, dense[k + 1]) {
            out[k] = m;
        }
    }
    out
}

/// `grid` with only the cells a body at `from` can walk to: those 4-connected to its nearest walkable
/// cell (what [`astar`] reaches, as it cuts no corners). A floor anchor anywhere else has no route.
/// `grid` as it is when `from` is on no walkable cell: the route reports that.
pub fn reachable_from(grid: &WalkableGrid, from: Vec3) -> WalkableGrid {
    let Some((i, j)) = nearest_walkable(grid, from, 3) else {
        return grid.clone();
    };
    let mut reached = vec![false; grid.walkable.len()];
    reached[grid.index(i, j)] = true;
    let mut queue = vec![(i, j)];
    while let Some((i, j)) = queue.pop() {
        for (di, dj) in &STEPS[..4] {
            let (a, b) = (i as i32 + di, j as i32 + dj);
            if a < 0 || b < 0 || a as usize >= grid.width || b as usize >= grid.depth {
                continue;
            }
            let k = grid.index(a as usize, b as usize);
            if grid.walkable[k] && !reached[k] {
                reached[k] = true;
                queue.push((a as usize, b as usize));
            }
        }
    }
    WalkableGrid { walkable: reached, supported: grid.supported.clone(), ..*grid }
}

/// `grid` with the cells of `avoid` (same indexing) made unwalkable: regions the user painted.
pub fn with_avoided(grid: &WalkableGrid, avoid: &[bool]) -> WalkableGrid {
    let mut g = grid.clone();
    for (w, a) in g.walkable.iter_mut().zip(avoid) {
        *w &= !*a;
    }
    g
}

/// What a step costs on a cell this many cells from furniture or a wall (its clearance, index 0
/// blocked), against 1 in the open: walkable floor keeps the body's line 0.2 m from furniture, and a
/// route along that edge round a coffee table put a walking thigh through it (the held-out loft). A
/// person keeps a hand's width more where there is room; where there is not (a door) the route still
/// goes.
const MARGIN_COST: [f32; 3] = [1.0, 1.6, 1.25];

/// A natural route from `a` to `b`: A* over `grid` whose steps cost more against the neural map's
/// likely directions (plain distance without a map), then smoothed. Not shortcut: the map's
/// preferences are the point.
pub fn plan(grid: &WalkableGrid, map: Option<&NeuralMap>, a: Vec3, b: Vec3) -> Result<Vec<Vec3>, PathError> {
    let clearance = grid.clearance_cells();
    let cells = astar(grid, a, b, |(i, j), dir| {
        let margin = MARGIN_COST.get(clearance[grid.index(i, j)] as usize).copied().unwrap_or(1.0);
        margin * map.map_or(1.0, |m| m.cost(grid.cell_center(i, j), dir))
    })?;
    let mut route = smooth(grid, &cells);
    // Start and end where asked, not at the cell centres.
    if let Some(f) = route.first_mut() {
        *f = Vec3::new(a.x, f.y, a.z);
    }
    if let Some(l) = route.last_mut() {
        *l = Vec3::new(b.x, l.y, b.z);
    }
    Ok(route)
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RouteError {
    #[error("the anchor has no walkable floor within 1.6 m")]
    NoFloorNear,
    #[error("unreachable: {0}")]
    Unreachable(#[from] PathError),
}

/// The floor point a route uses for a pose: its own root if walkable, else the nearest walkable
/// cell within 1.6 m (a seated body's root is over the seat).
pub fn floor_point(analysis: &SceneAnalysis, root: Vec3) -> Option<Vec3> {
    let grid = &analysis.walkable;
    let p = Vec3::new(root.x, grid.floor_height, root.z);
    if grid.is_walkable(p) {
        return Some(p);
    }
    nearest_walkable(grid, p, FLOOR_POINT_CELLS).map(|(i, j)| grid.cell_center(i, j))
}

/// How far [`floor_point`] looks for walkable floor, in cells.
const FLOOR_POINT_CELLS: usize = 16;

/// Heights over the floor (m) at which the way from a body off the walkable floor to where its route
/// starts or ends must pass no surface: a shin's.
const LEG_HEIGHTS: [f32; 2] = [0.2, 0.4];

/// Where a route starts or ends for a pose at `root` on `grid`: its own floor point if walkable, else
/// the nearest walkable cell the body gets to in a straight line with its legs clear of the scene
/// ([`LEG_HEIGHTS`]; the nearest at all when none is): a body that got up beside a chair walked from
/// there to the nearest cell, on the chair's far side, with a shin through the chair.
fn floor_point_clear(analysis: &SceneAnalysis, grid: &WalkableGrid, root: Vec3) -> Option<Vec3> {
    let p = Vec3::new(root.x, grid.floor_height, root.z);
    if grid.is_walkable(p) {
        return Some(p);
    }
    let cells: Vec<Vec3> =
        walkable_near(grid, p, FLOOR_POINT_CELLS).into_iter().map(|(i, j)| grid.cell_center(i, j)).collect();
    let clear = |c: Vec3| {
        let d = c - p;
        d.length() < 1e-4
            || LEG_HEIGHTS.iter().all(|&h| analysis.bvh.ray_cast(p + Vec3::Y * h, d, d.length()).is_none())
    };
    cells.iter().find(|&&c| clear(c)).or(cells.first()).copied()
}

/// Stage: the route from the pose `from` to the anchor pose `to` over `grid` (the walkable floor the
/// character's start reaches, less the avoided cells; both ends on it, [`floor_point_clear`]), following
/// `map` ([`plan`]). The last stretch leaves the grid for the anchor itself (onto a seat, a bed).
/// Deterministic: the map carries the diversity.
pub fn route(
    analysis: &SceneAnalysis,
    grid: &WalkableGrid,
    map: Option<&NeuralMap>,
    from: &Pose,
    to: &Pose,
) -> Result<Vec<Vec3>, RouteError> {
    let (Some(a), Some(b)) = (floor_point_clear(analysis, grid, from.root), floor_point_clear(analysis, grid, to.root))
    else {
        return Err(RouteError::NoFloorNear);
    };
    let mut route = plan(grid, map, a, b)?;
    let target = Vec3::new(to.root.x, analysis.floor.height, to.root.z);
    if route.last().is_some_and(|l| l.distance(target) > 0.05) {
        route.push(target);
    }
    Ok(route)
}

/// Arc-length bounds of `pieces` equal pieces of `route`.
pub fn split(route: &[Vec3], pieces: usize) -> Vec<(f32, f32)> {
    let len = length(route);
    let n = pieces.max(1);
    (0..n).map(|k| (len * k as f32 / n as f32, len * (k + 1) as f32 / n as f32)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(walls: &[(usize, usize)]) -> WalkableGrid {
        let (w, d) = (20, 10);
        let mut walkable = vec![true; w * d];
        for &(i, j) in walls {
            walkable[i + w * j] = false;
        }
        WalkableGrid {
            origin: Vec2::ZERO,
            cell: 0.1,
            width: w,
            depth: d,
            floor_height: 0.0,
            supported: vec![true; w * d],
            walkable,
        }
    }

    /// A body in a slot too narrow to walk (0.3 m), between a low bench and a tall partition: the
    /// nearest walkable floor is over the partition, the way out is along the slot.
    #[test]
    fn a_body_off_the_walkable_floor_starts_its_route_where_its_legs_get_to_in_a_straight_line() {
        use crate::scene::test_meshes::{boxed, closed_room, scene_of};
        let mut parts = closed_room([2.0, 2.0], 2.5);
        parts.push(boxed(Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 0.5, 0.4)));
        parts.push(boxed(Vec3::new(-1.0, 0.0, 0.7), Vec3::new(1.0, 2.0, 0.8)));
        let scene = std::sync::Arc::new(scene_of(parts));
        let analysis = crate::scene::analyse(scene, Default::default(), |_| {}, || false).unwrap();
        let body = Vec3::new(0.3, 0.9, 0.55);
        assert!(!analysis.walkable.is_walkable(body), "the slot is walkable");
        let nearest = floor_point(&analysis, body).unwrap();
        assert!(nearest.z > 0.8, "the nearest floor {nearest} is not over the partition");
        let start = floor_point_clear(&analysis, &analysis.walkable, body).unwrap();
        assert!(
            start.x.abs() > 1.0 && (0.4..0.7).contains(&start.z),
            "the route starts at {start}, not out of the slot"
        );
    }

    #[test]
    fn goes_around_a_wall_and_reports_unreachable_goals() {
        let wall: Vec<(usize, usize)> = (0..8).map(|j| (10, j)).collect();
        let g = grid(&wall);
        let path = astar(&g, Vec3::new(0.2, 0.0, 0.2), Vec3::new(1.8, 0.0, 0.2), |_, _| 1.0).unwrap();
        assert!(path.iter().all(|p| g.is_walkable(*p)));
        assert!(path.iter().any(|p| p.z >= 0.8), "the path must go round the wall's end");
        let short = shortcut(&g, &path);
        assert!(short.len() < path.len() && short.windows(2).all(|w| line_of_sight(&g, w[0], w[1])));

        let closed: Vec<(usize, usize)> = (0..10).map(|j| (10, j)).collect();
        let g = grid(&closed);
        let err = astar(&g, Vec3::new(0.2, 0.0, 0.2), Vec3::new(1.8, 0.0, 0.2), |_, _| 1.0).unwrap_err();
        assert!(matches!(err, PathError::Unreachable(..)), "{err}");
        let reach = reachable_from(&g, Vec3::new(0.2, 0.0, 0.2));
        let cells = |g: &WalkableGrid| g.walkable.iter().filter(|&&w| w).count();
        assert_eq!(cells(&reach), 10 * 10, "the ten columns on the start's side of the wall");
        assert!(reach.is_walkable(Vec3::new(0.9, 0.0, 0.9)) && !reach.is_walkable(Vec3::new(1.1, 0.0, 0.2)));
        let open = grid(&wall);
        assert_eq!(cells(&reachable_from(&open, Vec3::new(0.2, 0.0, 0.2))), cells(&open), "round the wall's end");
    }

    /// Past a block in a room 2 m x 1 m, the route keeps a cell more than the walkable edge where
    /// the room has it, and still takes the one-cell gap where nothing else goes.
    #[test]
    fn a_route_keeps_off_the_furniture_where_there_is_room() {
        // A block over cells 8..12 x 0..4: the way past it is the 6 rows above.
        let block: Vec<(usize, usize)> = (8..12).flat_map(|i| (0..4).map(move |j| (i, j))).collect();
        let g = grid(&block);
        let clearance = g.clearance_cells();
        let (a, b) = (Vec3::new(0.25, 0.0, 0.25), Vec3::new(1.75, 0.0, 0.25));
        let route = plan(&g, None, a, b).unwrap();
        let passing: Vec<&Vec3> = route.iter().filter(|p| (0.8..1.2).contains(&p.x)).collect();
        assert!(!passing.is_empty());
        for p in passing {
            let (i, j) = g.cell_of(*p).unwrap();
            assert!(clearance[g.index(i, j)] >= 2, "{p} hugs the block");
        }
        // Only one row left open past a wall: the route takes it.
        let wall: Vec<(usize, usize)> = (0..9).map(|j| (10, j)).collect();
        let g = grid(&wall);
        assert!(plan(&g, None, a, b).is_ok());
    }

    #[test]
    fn arc_length_sampling_walks_the_polyline() {
        let path = [Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 1.0)];
        assert!((length(&path) - 2.0).abs() < 1e-6);
        let (p, d) = at_length(&path, 1.5);
        assert!(p.distance(Vec3::new(1.0, 0.0, 0.5)) < 1e-6 && d.distance(Vec3::Z) < 1e-6);
    }
}
