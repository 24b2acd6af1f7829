//! Horizontal support surfaces of each object and the actions they afford, from geometry first.
//!
//! Each object is seen from above on a 5 cm raster: rays down through its own triangles find every
//! upward-facing face per column (up to four layers: a bunk bed has two); neighbouring faces within
//! 3 cm of height join into one surface. A surface's height above the floor, its extent and the free space above it (a ray up
//! through the whole scene) decide what it is: a seat, a lying surface, a table top, a standing
//! surface. The node name only names the category when the geometry leaves it open.

use glam::{Vec2, Vec3};
use serde::Serialize;

use super::{Aabb, Category, SceneObject, accel::SceneBvh};

const RASTER: f32 = 0.05;
const JOIN_HEIGHT: f32 = 0.03;
const MIN_AREA: f32 = 0.04;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Affordance {
    Sit,
    Lie,
    StandOn,
    Touch,
    Obstacle,
}

impl Affordance {
    pub fn label(self) -> &'static str {
        match self {
            Affordance::Sit => "sit",
            Affordance::Lie => "lie",
            Affordance::StandOn => "stand-on",
            Affordance::Touch => "touch",
            Affordance::Obstacle => "obstacle",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SurfaceKind {
    /// Floor-level: people stand on it.
    Floor,
    /// 0.3-0.7 m high, at least 0.3 m across, room for a torso above.
    Seat,
    /// 0.25-0.9 m high, at least 1.6 x 0.5 m, room above.
    Lying,
    /// 0.6-1.3 m high, at least 0.25 m across: hands rest or reach there.
    Table,
    Other,
}

#[derive(Clone, Debug, Serialize)]
pub struct SupportSurface {
    pub kind: SurfaceKind,
    /// World height (y) of the surface, metres.
    pub height: f32,
    /// Height above the floor.
    pub height_above_floor: f32,
    /// Centre of the surface's bounding rectangle (x, y = height, z).
    pub center: Vec3,
    /// Size along x and z of the bounding rectangle.
    pub extent: Vec2,
    pub area: f32,
    /// Median free space above the surface (capped at 2.5 m).
    pub free_above: f32,
}

#[derive(Clone, Debug, Serialize)]
pub struct ObjectInfo {
    pub name: String,
    pub category: Category,
    /// Where the category came from: "name" or "shape".
    pub category_source: &'static str,
    pub bounds: Aabb,
    pub size: Vec3,
    pub affordances: Vec<Affordance>,
    pub surfaces: Vec<SupportSurface>,
}

impl SupportSurface {
    /// Whether the point's (x, z) lies over the surface's rectangle grown by `margin`.
    pub fn covers(&self, p: Vec3, margin: f32) -> bool {
        (p.x - self.center.x).abs() <= self.extent.x * 0.5 + margin
            && (p.z - self.center.z).abs() <= self.extent.y * 0.5 + margin
    }
}

impl ObjectInfo {
    /// Distance from `p` to the object's bounding box (0 inside).
    pub fn box_distance(&self, p: Vec3) -> f32 {
        (self.bounds.min - p).max(p - self.bounds.max).max(Vec3::ZERO).length()
    }
}

/// Whether a person would sit on `s` of `o` as on a seat: a seat-kind surface, or a sofa's long
/// cushion (a lying surface at seat height); never a bed's, whose edge is only a seat when there is
/// nothing else.
pub fn is_seat(o: &ObjectInfo, s: &SupportSurface) -> bool {
    o.category != Category::Bed
        && (s.kind == SurfaceKind::Seat
            || (s.kind == SurfaceKind::Lying && (0.3..=0.7).contains(&s.height_above_floor)))
}

pub fn analyse_object(object: &SceneObject, scene_bvh: &SceneBvh, floor: f32) -> ObjectInfo {
    let bounds = object.bounds();
    let tris: Vec<[Vec3; 3]> = object.meshes.iter().flat_map(|m| m.triangles()).collect();
    let own = SceneBvh::from_triangles(&tris, &vec![0; tris.len()]);
    let surfaces = support_surfaces(&own, scene_bvh, bounds, floor);

    let mut affordances = Vec::new();
    let kinds = |k: SurfaceKind| surfaces.iter().any(|s| s.kind == k);
    // The edge of a bed or a sofa's cushions are seats too.
    let seat_high = |s: &SupportSurface| (0.3..=0.7).contains(&s.height_above_floor);
    if surfaces.iter().any(|s| s.kind == SurfaceKind::Seat || (s.kind == SurfaceKind::Lying && seat_high(s))) {
        affordances.push(Affordance::Sit);
    }
    if kinds(SurfaceKind::Lying) {
        affordances.push(Affordance::Lie);
    }
    if kinds(SurfaceKind::Floor) {
        affordances.push(Affordance::StandOn);
    }
    if kinds(SurfaceKind::Table) {
        affordances.push(Affordance::Touch);
    }
    let is_floor = kinds(SurfaceKind::Floor) && bounds.max.y - floor < 0.1;
    if !is_floor && bounds.max.y > floor + 0.1 && bounds.min.y < floor + 1.8 {
        affordances.push(Affordance::Obstacle);
    }
    let (category, category_source) = match object.name_category {
        Some(c) => (c, "name"),
        None => (category_from_shape(&surfaces, bounds, floor), "shape"),
    };
    ObjectInfo {
        name: object.name.clone(),
        category,
        category_source,
        bounds,
        size: bounds.size(),
        affordances,
        surfaces,
    }
}

fn category_from_shape(surfaces: &[SupportSurface], b: Aabb, floor: f32) -> Category {
    let longest_seat =
        surfaces.iter().filter(|s| s.kind == SurfaceKind::Seat).map(|s| s.extent.max_element()).fold(0.0, f32::max);
    let size = b.size();
    if surfaces.iter().any(|s| s.kind == SurfaceKind::Floor) && b.max.y - floor < 0.1 {
        Category::Floor
    } else if let Some(lying) = surfaces.iter().find(|s| s.kind == SurfaceKind::Lying) {
        // Sofa cushions are ~0.55-0.65 m deep; mattresses at least 0.85 m wide.
        if lying.extent.min_element() >= 0.85 { Category::Bed } else { Category::Sofa }
    } else if longest_seat >= 1.2 {
        Category::Sofa
    } else if longest_seat > 0.0 {
        Category::Chair
    } else if surfaces.iter().any(|s| s.kind == SurfaceKind::Table) {
        Category::Table
    } else if size.y > 1.8 && size.x.min(size.z) < 0.3 {
        Category::Wall
    } else {
        Category::Other
    }
}

fn support_surfaces(own: &SceneBvh, scene: &SceneBvh, b: Aabb, floor: f32) -> Vec<SupportSurface> {
    let nx = ((b.size().x / RASTER).ceil() as usize).max(1);
    let nz = ((b.size().z / RASTER).ceil() as usize).max(1);
    let top = b.max.y + 0.01;
    let column =
        |i: usize, j: usize| Vec3::new(b.min.x + (i as f32 + 0.5) * RASTER, top, b.min.z + (j as f32 + 0.5) * RASTER);
    // Every upward face per column, top down (a bunk bed has two lying surfaces in one column).
    let layers: Vec<Vec<f32>> = crate::par::map_range(nx * nz, |k| {
        let mut o = column(k % nx, k / nx);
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

    // Flood fill over (column, layer) nodes whose heights are within JOIN_HEIGHT of a neighbour's.
    let node_base: Vec<usize> = layers
        .iter()
        .scan(0, |acc, l| {
            let b = *acc;
            *acc += l.len();
            Some(b)
        })
        .collect();
    let total = layers.iter().map(Vec::len).sum();
    let mut label = vec![usize::MAX; total];
    let mut out: Vec<Vec<(usize, f32)>> = Vec::new();
    for start_col in 0..nx * nz {
        for start_layer in 0..layers[start_col].len() {
            if label[node_base[start_col] + start_layer] != usize::MAX {
                continue;
            }
            let id = out.len();
            label[node_base[start_col] + start_layer] = id;
            let mut stack = vec![(start_col, layers[start_col][start_layer])];
            let mut cells = Vec::new();
            while let Some((k, h)) = stack.pop() {
                cells.push((k, h));
                let (i, j) = (k % nx, k / nx);
                let mut neighbours = Vec::with_capacity(4);
                if i > 0 {
                    neighbours.push(k - 1);
                }
                if i + 1 < nx {
                    neighbours.push(k + 1);
                }
                if j > 0 {
                    neighbours.push(k - nx);
                }
                if j + 1 < nz {
                    neighbours.push(k + nx);
                }
                for n in neighbours {
                    for (l, &hn) in layers[n].iter().enumerate() {
                        if label[node_base[n] + l] == usize::MAX && (hn - h).abs() < JOIN_HEIGHT {
                            label[node_base[n] + l] = id;
                            stack.push((n, hn));
                        }
                    }
                }
            }
            out.push(cells);
        }
    }

    out.into_iter()
        .filter_map(|cells| {
            let area = cells.len() as f32 * RASTER * RASTER;
            if area < MIN_AREA {
                return None;
            }
            let mut hs: Vec<f32> = cells.iter().map(|&(_, h)| h).collect();
            hs.sort_by(f32::total_cmp);
            let height = hs[hs.len() / 2];
            let (mut lo, mut hi) = (Vec2::splat(f32::MAX), Vec2::splat(f32::MIN));
            for &(k, _) in &cells {
                let c = column(k % nx, k / nx);
                lo = lo.min(Vec2::new(c.x, c.z) - RASTER * 0.5);
                hi = hi.max(Vec2::new(c.x, c.z) + RASTER * 0.5);
            }
            // Free space above: sample up to 25 columns of the surface.
            let step = (cells.len() / 25).max(1);
            let mut free: Vec<f32> = cells
                .iter()
                .step_by(step)
                .map(|&(k, h)| {
                    let c = column(k % nx, k / nx);
                    let o = Vec3::new(c.x, h + 0.01, c.z);
                    scene.ray_cast(o, Vec3::Y, 2.5).map_or(2.5, |h| h.t)
                })
                .collect();
            free.sort_by(f32::total_cmp);
            let free_above = free[free.len() / 2];
            let extent = hi - lo;
            let above = height - floor;
            let (short, long) = (extent.min_element(), extent.max_element());
            let kind = if above < 0.05 && area > 0.5 {
                SurfaceKind::Floor
            } else if (0.25..=0.9).contains(&above) && long >= 1.6 && short >= 0.5 && free_above >= 0.4 && area >= 0.8 {
                SurfaceKind::Lying
            } else if (0.3..=0.7).contains(&above) && short >= 0.3 && free_above >= 0.6 {
                SurfaceKind::Seat
            } else if (0.6..=1.3).contains(&above) && area >= 0.1 && short >= 0.25 {
                SurfaceKind::Table
            } else {
                SurfaceKind::Other
            };
            let mid = (lo + hi) * 0.5;
            Some(SupportSurface {
                kind,
                height,
                height_above_floor: above,
                center: Vec3::new(mid.x, height, mid.y),
                extent,
                area,
                free_above,
            })
        })
        .collect()
}
