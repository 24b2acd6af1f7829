//! A whole room in one object (a scan, a one-mesh export) split into pieces the analysis can judge.
//!
//! An object is split only when it holds a floor among its parts: a connected piece with at least
//! 1 m² of upward faces at its lowest level, with the object rising [`ROOM_RISE`] above it (a
//! bathtub's bottom is a floor's worth of upward faces inside 0.5 m walls). A chair's legs or a sofa's cushions are never split off, because a lone
//! piece of furniture has no floor. The pieces are the object's connected components (vertices welded
//! at 1 mm, across its meshes); the floor and walls (at least 1.8 m tall and at most 35 cm thick, or
//! covering half the room's footprint) stay apart, and the other components join wherever their turned
//! boxes overlap (a cushion on its frame, a lamp's shade on its stand) into one object each. Where
//! furniture is fused to the floor and the walls (a scan), the floor's component is first cut into
//! the floor, its walls and the rest ([`cut_floor`]).
//! Named `<object>_<k>`, in the order of their first triangle, so that a sidecar of user labels keeps
//! naming the same pieces.

use std::collections::HashMap;

use glam::{Vec2, Vec3};

use super::surfaces::Rect;
use super::{Aabb, Mesh, Scene, SceneObject};

const WELD: f32 = 0.001;
/// Least height (m) of an object above its floor piece's top for it to hold a room: a wall, a
/// shelf, a chair's back; more than a bathtub (0.46 m in the Quaternius pack) or a shower tray.
const ROOM_RISE: f32 = 0.75;
const TOUCH: f32 = 0.02;
/// Where furniture is fused to the floor (a scan), what lies this close above the floor's top is
/// floor: the fillet where a leg meets it.
const FLOOR_CUT: f32 = 0.04;
/// A wall rises at least this high above the floor ...
const WALL_RISE: f32 = 1.8;
/// ... over at least this area of its plane ...
const MIN_WALL_AREA: f32 = 1.0;
/// ... and is at most this thick: nothing of the room lies farther behind it (a wardrobe's front
/// has the wall behind it) but for this share of the triangles (a scan's stray bits).
const WALL_DEPTH: f32 = 0.35;
const EMPTY_SHARE: f32 = 0.005;
/// Furniture against a wall is cut this far in front of it.
const WALL_CUT: f32 = 0.03;
/// Bits cut off smaller than this (the fillets at a cut) go to the floor.
const CRUMB: f32 = 0.1;

/// Split every object of `scene` that holds a room (see the module).
pub fn split_rooms(scene: &mut Scene) {
    let objects = std::mem::take(&mut scene.objects);
    for o in objects {
        match split(&o) {
            Some(parts) => scene.objects.extend(parts),
            None => scene.objects.push(o),
        }
    }
}

/// One connected component: (mesh index, triangle indices) and its box.
struct Component {
    tris: Vec<(usize, usize)>,
    bounds: Aabb,
    /// The smallest rectangle around it on the floor plane: a turned room's walls stay thin.
    plan: Rect,
    /// Area and height of the upward faces within 12 cm of its bottom (a floor's top, where it is one).
    low_up_area: f32,
    floor_top: f32,
}

fn split(object: &SceneObject) -> Option<Vec<SceneObject>> {
    let all = object.bounds();
    let every =
        || object.meshes.iter().enumerate().flat_map(|(m, mesh)| (0..mesh.triangle_count()).map(move |t| (m, t)));
    // Cheap first: no floor's worth of upward faces near the bottom (every piece of furniture), no
    // components to weld. A floor piece's own bottom is within 12 cm of the object's.
    if low_up(&object.meshes, every(), all.min.y, 0.24).0 < 1.0 {
        return None;
    }
    let comps = components(&object.meshes, every());
    let footprint = |b: &Aabb| b.size().x * b.size().z;
    let is_floor = |c: &Component| {
        c.low_up_area >= 1.0 && c.bounds.min.y - all.min.y < 0.12 && all.max.y - c.floor_top >= ROOM_RISE
    };
    let is_wall = |c: &Component| {
        let (h, p) = (c.bounds.size().y, c.plan.size);
        (h >= 1.8 && p.y <= 0.35 && p.x >= 1.0) || p.x * p.y >= 0.5 * footprint(&all)
    };
    if !comps.iter().any(is_floor) {
        return None;
    }
    // Floor and walls first (each its own object), then the furniture.
    let mut structure: Vec<Vec<(usize, usize)>> = Vec::new();
    let mut furniture: Vec<Component> = Vec::new();
    for c in comps {
        if is_floor(&c) {
            let cut = cut_floor(&object.meshes, &c);
            let floor = structure.len();
            structure.push(cut.floor);
            structure.extend(cut.walls);
            for piece in components(&object.meshes, cut.rest.into_iter()) {
                if piece.bounds.size().max_element() < CRUMB {
                    structure[floor].extend(piece.tris);
                } else if is_wall(&piece) {
                    structure.push(piece.tris);
                } else {
                    furniture.push(piece);
                }
            }
        } else if is_wall(&c) {
            structure.push(c.tris);
        } else {
            furniture.push(c);
        }
    }
    structure.retain(|s| !s.is_empty());
    if structure.len() + furniture.len() < 2 {
        return None;
    }
    // Union-find over the furniture components whose boxes overlap.
    let mut parent: Vec<usize> = (0..furniture.len()).collect();
    for i in 0..furniture.len() {
        for j in i + 1..furniture.len() {
            if overlaps(&furniture[i], &furniture[j]) {
                let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    let mut groups: Vec<Vec<(usize, usize)>> = structure;
    let mut group_of: HashMap<usize, usize> = HashMap::new();
    for (i, c) in furniture.iter().enumerate() {
        let r = root(&mut parent, i);
        let g = *group_of.entry(r).or_insert_with(|| {
            groups.push(Vec::new());
            groups.len() - 1
        });
        groups[g].extend(&c.tris);
    }
    // In the order of their first triangle, whatever the cut did.
    groups.iter_mut().for_each(|g| g.sort_unstable());
    groups.sort_by_key(|g| g[0]);
    let parts = groups
        .into_iter()
        .enumerate()
        .map(|(k, tris)| SceneObject {
            name: format!("{}_{k}", object.name),
            name_category: None,
            meshes: meshes_of(&object.meshes, tris.into_iter()),
        })
        .collect();
    Some(parts)
}

/// A floor component's triangles: the floor itself, one set per wall, and the rest (furniture fused
/// to the floor or a wall, as in a scan; nothing for a clean floor).
struct FloorCut {
    floor: Vec<(usize, usize)>,
    walls: Vec<Vec<(usize, usize)>>,
    rest: Vec<(usize, usize)>,
}

/// Cuts a floor component where furniture is fused to it: the floor is every triangle within
/// [`FLOOR_CUT`] of the floor's top; a wall is a vertical plane rising [`WALL_RISE`] above it with
/// nothing of the room more than [`WALL_DEPTH`] behind it (a wardrobe's front has the wall behind), and
/// takes every triangle from [`WALL_CUT`] in front of it to its back.
fn cut_floor(meshes: &[Mesh], c: &Component) -> FloorCut {
    let corners = |(m, t): (usize, usize)| {
        let i = &meshes[m].indices[t * 3..t * 3 + 3];
        [0, 1, 2].map(|k| meshes[m].positions[i[k] as usize])
    };
    let top = c.floor_top;
    let (floor, mut rest): (Vec<_>, Vec<_>) =
        c.tris.iter().partition(|&&tri| corners(tri).iter().all(|p| p.y <= top + FLOOR_CUT));
    let mut walls = Vec::new();
    for plane in wall_planes(&rest, corners, top) {
        let (wall, others): (Vec<_>, Vec<_>) = rest.into_iter().partition(|&tri| plane.holds(&corners(tri)));
        rest = others;
        walls.push(wall);
    }
    FloorCut { floor, walls, rest }
}

/// A wall's plane seen from above: `normal . p = offset`, its run `along` the plane, and the side
/// (+1 or -1 along the normal) where nothing of the room lies.
struct WallPlane {
    normal: Vec2,
    offset: f32,
    along: (f32, f32),
    empty_side: f32,
}

impl WallPlane {
    fn holds(&self, t: &[Vec3; 3]) -> bool {
        let across = Vec2::new(-self.normal.y, self.normal.x);
        t.iter().all(|p| {
            let q = Vec2::new(p.x, p.z);
            let s = q.dot(across);
            self.empty_side * (q.dot(self.normal) - self.offset) >= -WALL_CUT
                && s >= self.along.0 - WALL_DEPTH
                && s <= self.along.1 + WALL_DEPTH
        })
    }
}

/// One vertical face's vote: its bin, its direction (either way, folded to one half-turn), offset
/// along it, area, and which triangle it is.
struct Vote {
    bin: (i32, i32),
    normal: Vec2,
    offset: f32,
    area: f32,
    tri: usize,
}

/// The walls among `tris` (a floor component above its floor): peaks of a Hough vote of vertical
/// faces by direction (5 degrees) and offset (5 cm), weighted by area.
fn wall_planes(tris: &[(usize, usize)], corners: impl Fn((usize, usize)) -> [Vec3; 3], floor: f32) -> Vec<WallPlane> {
    const ANGLE_BINS: i32 = 36;
    const OFFSET_BIN: f32 = 0.05;
    let pts: Vec<[Vec3; 3]> = tris.iter().map(|&t| corners(t)).collect();
    let mut votes: Vec<Vote> = Vec::new();
    for (tri, [a, b, d]) in pts.iter().enumerate() {
        let n = (*b - *a).cross(*d - *a);
        let len = n.length();
        if len < 1e-9 || n.y.abs() > 0.1 * len {
            continue;
        }
        let mut u = Vec2::new(n.x, n.z).normalize();
        if u.y < 0.0 || (u.y == 0.0 && u.x < 0.0) {
            u = -u;
        }
        let turn = (u.y.atan2(u.x) / std::f32::consts::PI * ANGLE_BINS as f32) as i32;
        let offset = u.dot(Vec2::new(a.x + b.x + d.x, a.z + b.z + d.z) / 3.0);
        let bin = (turn.min(ANGLE_BINS - 1), (offset / OFFSET_BIN).floor() as i32);
        votes.push(Vote { bin, normal: u, offset, area: 0.5 * len, tri });
    }
    let mut by_bin: HashMap<(i32, i32), f32> = HashMap::new();
    for v in &votes {
        *by_bin.entry(v.bin).or_default() += v.area;
    }
    let mut peaks: Vec<((i32, i32), f32)> = by_bin.into_iter().collect();
    peaks.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    // Neighbouring bins, the direction wrapping round at a half-turn (where the offset changes sign).
    let near = |a: (i32, i32), b: (i32, i32)| {
        let turn = (a.0 - b.0).rem_euclid(ANGLE_BINS);
        let wraps = a.0.min(b.0) == 0 && a.0.max(b.0) == ANGLE_BINS - 1;
        let offset = if wraps { a.1 + b.1 + 1 } else { a.1 - b.1 };
        turn.min(ANGLE_BINS - turn) <= 1 && offset.abs() <= 1
    };
    let mut taken: Vec<(i32, i32)> = Vec::new();
    let mut planes = Vec::new();
    for (peak, _) in peaks {
        if taken.iter().any(|&t| near(t, peak)) {
            continue;
        }
        taken.push(peak);
        let members: Vec<&Vote> = votes.iter().filter(|v| near(v.bin, peak)).collect();
        let area: f32 = members.iter().map(|v| v.area).sum();
        if area < MIN_WALL_AREA {
            break; // the peaks only get smaller
        }
        let u0 = members[0].normal;
        let normal = members.iter().map(|v| v.normal * v.normal.dot(u0).signum() * v.area).sum::<Vec2>().normalize();
        let offset = members.iter().map(|v| v.offset * v.normal.dot(normal).signum() * v.area).sum::<f32>() / area;
        let across = Vec2::new(-normal.y, normal.x);
        let flat = |p: &Vec3| Vec2::new(p.x, p.z);
        let mut along = (f32::MAX, f32::MIN);
        let mut rise = floor;
        for p in members.iter().flat_map(|v| pts[v.tri].iter()) {
            let s = flat(p).dot(across);
            along = (along.0.min(s), along.1.max(s));
            rise = rise.max(p.y);
        }
        if rise - floor < WALL_RISE {
            continue;
        }
        // Nothing of the room beyond the wall's depth behind it, over its run and height.
        let behind = |side: f32| {
            pts.iter()
                .map(|t| (t[0] + t[1] + t[2]) / 3.0)
                .filter(|c| {
                    let s = flat(c).dot(across);
                    s > along.0 + 0.1 && s < along.1 - 0.1 && c.y < rise
                })
                .filter(|c| side * (flat(c).dot(normal) - offset) > WALL_DEPTH)
                .count()
        };
        let limit = (EMPTY_SHARE * pts.len() as f32) as usize;
        if let Some(empty_side) = [1.0, -1.0].into_iter().find(|&side| behind(side) <= limit) {
            planes.push(WallPlane { normal, offset, along, empty_side });
        }
    }
    planes
}

/// Union-find root, halving the path.
fn root(p: &mut [usize], mut i: usize) -> usize {
    while p[i] != i {
        p[i] = p[p[i]];
        i = p[i];
    }
    i
}

/// Whether two components' turned boxes come within TOUCH: their heights overlap and no side of
/// either rectangle separates them.
fn overlaps(a: &Component, b: &Component) -> bool {
    let heights = a.bounds.min.y - TOUCH <= b.bounds.max.y && b.bounds.min.y - TOUCH <= a.bounds.max.y;
    let d = b.plan.center - a.plan.center;
    let radius =
        |r: &Rect, axis: Vec2| (r.axis.dot(axis).abs() * r.size.x + r.across().dot(axis).abs() * r.size.y) * 0.5;
    let axes = [a.plan.axis, a.plan.across(), b.plan.axis, b.plan.across()];
    heights && axes.iter().all(|&u| d.dot(u).abs() <= radius(&a.plan, u) + radius(&b.plan, u) + TOUCH)
}

/// Connected components of `tris` (mesh index, triangle index), vertices welded by position; in the
/// order of their first triangle.
fn components(meshes: &[Mesh], tris: impl Iterator<Item = (usize, usize)>) -> Vec<Component> {
    let tris: Vec<(usize, usize)> = tris.collect();
    let corner = |(m, t): (usize, usize), k: usize| meshes[m].positions[meshes[m].indices[t * 3 + k] as usize];
    let mut key_of: HashMap<[i64; 3], usize> = HashMap::new();
    let ids: Vec<[usize; 3]> = tris
        .iter()
        .map(|&tri| {
            [0, 1, 2].map(|k| {
                let key = (corner(tri, k) / WELD).round().as_i64vec3().to_array();
                let next = key_of.len();
                *key_of.entry(key).or_insert(next)
            })
        })
        .collect();
    let mut parent: Vec<usize> = (0..key_of.len()).collect();
    for t in &ids {
        let a = root(&mut parent, t[0]);
        for &v in &t[1..] {
            let b = root(&mut parent, v);
            parent[b] = a;
        }
    }
    // Each component's triangles, in the order of their first triangle.
    let mut groups: Vec<Vec<(usize, usize)>> = Vec::new();
    let mut comp_of: HashMap<usize, usize> = HashMap::new();
    for (&tri, t) in tris.iter().zip(&ids) {
        let r = root(&mut parent, t[0]);
        let c = *comp_of.entry(r).or_insert_with(|| {
            groups.push(Vec::new());
            groups.len() - 1
        });
        groups[c].push(tri);
    }
    groups
        .into_iter()
        .map(|tris| {
            let corners = || tris.iter().flat_map(|&tri| (0..3).map(move |k| corner(tri, k)));
            let bounds = Aabb::from_points(corners());
            let points: Vec<Vec2> = corners().map(|p| Vec2::new(p.x, p.z)).collect();
            let plan = Rect::enclosing(&points, 0.0);
            let (low_up_area, floor_top) = low_up(meshes, tris.iter().copied(), bounds.min.y, 0.12);
            Component { tris, bounds, plan, low_up_area, floor_top }
        })
        .collect()
}

/// The upward faces among `tris` (mesh index, triangle index) whose centres are within `band` above
/// `bottom`: their area and area-weighted height (a floor's area and top, where there is one).
fn low_up(meshes: &[Mesh], tris: impl Iterator<Item = (usize, usize)>, bottom: f32, band: f32) -> (f32, f32) {
    let (area, weighted) = tris.fold((0.0, 0.0), |(area, weighted), (m, t)| {
        let i = &meshes[m].indices[t * 3..t * 3 + 3];
        let [a, b, d] = [0, 1, 2].map(|k| meshes[m].positions[i[k] as usize]);
        let n = (b - a).cross(d - a);
        let y = (a.y + b.y + d.y) / 3.0;
        if n.y > 0.95 * n.length() && y - bottom <= band {
            (area + 0.5 * n.length(), weighted + 0.5 * n.length() * y)
        } else {
            (area, weighted)
        }
    });
    (area, if area > 0.0 { weighted / area } else { bottom })
}

/// New meshes holding only `tris` (mesh index, triangle index) of `meshes`, vertices renumbered.
fn meshes_of(meshes: &[Mesh], tris: impl Iterator<Item = (usize, usize)>) -> Vec<Mesh> {
    let mut by_mesh: Vec<Vec<usize>> = vec![Vec::new(); meshes.len()];
    for (m, t) in tris {
        by_mesh[m].push(t);
    }
    by_mesh
        .into_iter()
        .enumerate()
        .filter(|(_, ts)| !ts.is_empty())
        .map(|(m, ts)| {
            let src = &meshes[m];
            let mut remap: HashMap<u32, u32> = HashMap::new();
            let mut out = Mesh { color: src.color, ..Default::default() };
            for t in ts {
                for &i in &src.indices[t * 3..t * 3 + 3] {
                    let j = *remap.entry(i).or_insert_with(|| {
                        out.positions.push(src.positions[i as usize]);
                        if let Some(n) = src.normals.get(i as usize) {
                            out.normals.push(*n);
                        }
                        (out.positions.len() - 1) as u32
                    });
                    out.indices.push(j);
                }
            }
            out
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::test_meshes::{boxed, closed_room, joined, scene_of};
    use glam::Vec3;

    #[test]
    fn a_one_mesh_room_splits_into_floor_walls_and_furniture() {
        let floor = boxed(Vec3::new(-3.0, -0.1, -2.0), Vec3::new(3.0, 0.0, 2.0));
        let wall = boxed(Vec3::new(-3.0, 0.0, -2.1), Vec3::new(3.0, 2.6, -2.0));
        // A bed: frame and a mattress resting on it (touching boxes join).
        let frame = boxed(Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.25, 2.0));
        let mattress = boxed(Vec3::new(0.02, 0.25, 0.02), Vec3::new(0.98, 0.45, 1.98));
        let chair = boxed(Vec3::new(-2.0, 0.0, 0.0), Vec3::new(-1.6, 0.45, 0.4));
        let mesh = joined(&[floor, wall, frame, mattress, chair]);
        let mut scene = Scene {
            name: "scan".into(),
            objects: vec![SceneObject { name: "scan".into(), name_category: None, meshes: vec![mesh] }],
            frame: super::super::units::FrameFix::identity(),
        };
        split_rooms(&mut scene);
        let sizes: Vec<Vec3> = scene.objects.iter().map(|o| o.bounds().size()).collect();
        // The wall stands on the floor's corners and welds to it; the cut parts them again.
        assert_eq!(scene.objects.len(), 4, "{sizes:?}");
        assert!(sizes[1].y > 2.5 && sizes[1].z < 0.11, "the wall: {sizes:?}");
        assert_eq!(scene.objects[2].triangle_count(), 24, "frame and mattress are one bed");
        assert_eq!(scene.objects[3].name, "scan_3");
        assert_eq!(scene.triangle_count(), 60);
    }

    #[test]
    fn a_scanned_room_is_cut_from_its_floor_and_walls() {
        // A closed room, a bed with its headboard against a wall and a chair, fused by the scan into
        // one surface.
        let mut parts = closed_room([3.0, 2.0], 2.6);
        parts.extend([
            boxed(Vec3::new(0.0, 0.0, -1.9), Vec3::new(1.0, 0.45, 0.0)),
            boxed(Vec3::new(0.0, 0.0, -2.0), Vec3::new(1.0, 0.9, -1.9)),
            boxed(Vec3::new(-2.0, 0.0, 0.0), Vec3::new(-1.6, 0.45, 0.4)),
        ]);
        let mut scene = crate::scene::scan::scanned(&scene_of(parts), 0.025);
        // One surface, but for a few crumbs where the walls meet the floor slab.
        let mesh = &scene.objects[0].meshes;
        let cs = components(mesh, (0..mesh[0].triangle_count()).map(|t| (0, t)));
        let largest = cs.iter().map(|c| c.tris.len()).max().unwrap_or(0);
        assert!(largest as f32 >= 0.99 * mesh[0].triangle_count() as f32);
        split_rooms(&mut scene);
        let furniture: Vec<_> =
            scene.objects.iter().map(|o| o.bounds()).filter(|b| b.size().y > 0.3 && b.size().y < 1.5).collect();
        assert_eq!(furniture.len(), 2, "{:?}", scene.objects.iter().map(|o| o.bounds()).collect::<Vec<_>>());
        let (bed, chair) = (furniture[0], furniture[1]);
        // Each within the scan's offset and cuts of the real piece.
        assert!((bed.max - Vec3::new(1.0, 0.9, 0.0)).abs().max_element() < 0.04, "{bed:?}");
        assert!(bed.min.z < -1.9 && bed.min.z > -1.98, "cut off the wall: {bed:?}");
        assert!((chair.max - Vec3::new(-1.6, 0.45, 0.4)).abs().max_element() < 0.04, "{chair:?}");
    }

    #[test]
    fn a_bathtub_is_not_a_room() {
        // Its bottom, a separate slab (as the Quaternius bathtub's), inside a shell 0.46 m high.
        let bottom = boxed(Vec3::new(0.05, 0.0, 0.05), Vec3::new(0.75, 0.1, 1.85));
        let sides = [
            boxed(Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.05, 0.46, 1.9)),
            boxed(Vec3::new(0.75, 0.0, 0.0), Vec3::new(0.8, 0.46, 1.9)),
            boxed(Vec3::new(0.05, 0.0, 0.0), Vec3::new(0.75, 0.46, 0.05)),
            boxed(Vec3::new(0.05, 0.0, 1.85), Vec3::new(0.75, 0.46, 1.9)),
        ];
        let mut parts = vec![bottom];
        parts.extend(sides);
        let o = SceneObject { name: "bathtub".into(), name_category: None, meshes: vec![joined(&parts)] };
        assert!(split(&o).is_none());
    }

    #[test]
    fn a_lone_piece_of_furniture_is_not_split() {
        let seat = boxed(Vec3::new(0.0, 0.4, 0.0), Vec3::new(0.5, 0.45, 0.5));
        let leg = boxed(Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.05, 0.4, 0.05));
        let o = SceneObject { name: "chair".into(), name_category: None, meshes: vec![joined(&[seat, leg])] };
        assert!(split(&o).is_none());
    }
}
