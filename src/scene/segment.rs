//! A whole room in one object (a scan, a one-mesh export) split into pieces the analysis can judge.
//!
//! An object is split only when it holds a floor among its parts: a connected piece with at least
//! 1 m² of upward faces at its lowest level. A chair's legs or a sofa's cushions are never split off, because a lone
//! piece of furniture has no floor. The pieces are the object's connected components (vertices welded
//! at 1 mm, across its meshes); the floor and walls (at least 1.8 m tall and at most 35 cm thick, or
//! covering half the room's footprint) stay apart, and the other components join wherever their turned
//! boxes overlap (a cushion on its frame, a lamp's shade on its stand) into one object each.
//! Named `<object>_<k>`, in the order of their first triangle, so that a sidecar of user labels keeps
//! naming the same pieces.

use std::collections::HashMap;

use glam::Vec2;

use super::surfaces::Rect;
use super::{Aabb, Mesh, Scene, SceneObject};

const WELD: f32 = 0.001;
const TOUCH: f32 = 0.02;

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
    /// Area of upward faces within 12 cm of the component's bottom (a floor's top).
    low_up_area: f32,
}

fn split(object: &SceneObject) -> Option<Vec<SceneObject>> {
    let all = object.bounds();
    // Cheap first: no floor's worth of upward faces near the bottom (every piece of furniture), no
    // components to weld. A floor piece's own bottom is within 12 cm of the object's.
    let every = object.meshes.iter().enumerate().flat_map(|(m, mesh)| (0..mesh.triangle_count()).map(move |t| (m, t)));
    if low_up_area(&object.meshes, every, all.min.y, 0.24) < 1.0 {
        return None;
    }
    let comps = components(&object.meshes);
    if comps.len() < 2 {
        return None;
    }
    let footprint = |b: &Aabb| b.size().x * b.size().z;
    let is_floor = |c: &Component| c.low_up_area >= 1.0 && c.bounds.min.y - all.min.y < 0.12;
    let is_wall = |c: &Component| {
        let (h, p) = (c.bounds.size().y, c.plan.size);
        (h >= 1.8 && p.y <= 0.35 && p.x >= 1.0) || p.x * p.y >= 0.5 * footprint(&all)
    };
    if !comps.iter().any(is_floor) {
        return None;
    }
    let structural: Vec<bool> = comps.iter().map(|c| is_floor(c) || is_wall(c)).collect();
    // Union-find over the furniture components whose boxes overlap.
    let mut parent: Vec<usize> = (0..comps.len()).collect();
    for i in 0..comps.len() {
        for j in i + 1..comps.len() {
            if !structural[i] && !structural[j] && overlaps(&comps[i], &comps[j]) {
                let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut group_of: HashMap<usize, usize> = HashMap::new();
    for i in 0..comps.len() {
        let r = root(&mut parent, i);
        let g = *group_of.entry(r).or_insert_with(|| {
            groups.push(Vec::new());
            groups.len() - 1
        });
        groups[g].push(i);
    }
    let parts = groups
        .iter()
        .enumerate()
        .map(|(k, members)| SceneObject {
            name: format!("{}_{k}", object.name),
            name_category: None,
            meshes: meshes_of(&object.meshes, members.iter().flat_map(|&c| comps[c].tris.iter().copied())),
        })
        .collect();
    Some(parts)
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

/// Connected components over all meshes, vertices welded by position; in the order of their first
/// triangle.
fn components(meshes: &[Mesh]) -> Vec<Component> {
    let mut key_of: HashMap<[i64; 3], usize> = HashMap::new();
    let mut ids: Vec<Vec<usize>> = Vec::new();
    for m in meshes {
        ids.push(
            m.positions
                .iter()
                .map(|p| {
                    let k = (*p / WELD).round().as_i64vec3().to_array();
                    let next = key_of.len();
                    *key_of.entry(k).or_insert(next)
                })
                .collect(),
        );
    }
    let mut parent: Vec<usize> = (0..key_of.len()).collect();
    for (m, mesh) in meshes.iter().enumerate() {
        for t in mesh.indices.chunks_exact(3) {
            let a = root(&mut parent, ids[m][t[0] as usize]);
            for &v in &t[1..] {
                let b = root(&mut parent, ids[m][v as usize]);
                parent[b] = a;
            }
        }
    }
    // Each component's triangles, in the order of their first triangle.
    let mut groups: Vec<Vec<(usize, usize)>> = Vec::new();
    let mut comp_of: HashMap<usize, usize> = HashMap::new();
    for (m, mesh) in meshes.iter().enumerate() {
        for (t, tri) in mesh.indices.chunks_exact(3).enumerate() {
            let r = root(&mut parent, ids[m][tri[0] as usize]);
            let c = *comp_of.entry(r).or_insert_with(|| {
                groups.push(Vec::new());
                groups.len() - 1
            });
            groups[c].push((m, t));
        }
    }
    groups
        .into_iter()
        .map(|tris| {
            let corners = || {
                tris.iter().flat_map(|&(m, t)| {
                    meshes[m].indices[t * 3..t * 3 + 3].iter().map(move |&i| meshes[m].positions[i as usize])
                })
            };
            let bounds = Aabb::from_points(corners());
            let points: Vec<Vec2> = corners().map(|p| Vec2::new(p.x, p.z)).collect();
            let plan = Rect::enclosing(&points, 0.0);
            let low_up_area = low_up_area(meshes, tris.iter().copied(), bounds.min.y, 0.12);
            Component { tris, bounds, plan, low_up_area }
        })
        .collect()
}

/// Area of the upward faces among `tris` (mesh index, triangle index) whose centres are within `band`
/// above `bottom`.
fn low_up_area(meshes: &[Mesh], tris: impl Iterator<Item = (usize, usize)>, bottom: f32, band: f32) -> f32 {
    tris.map(|(m, t)| {
        let i = &meshes[m].indices[t * 3..t * 3 + 3];
        let [a, b, d] = [0, 1, 2].map(|k| meshes[m].positions[i[k] as usize]);
        let n = (b - a).cross(d - a);
        let up = n.y > 0.95 * n.length() && (a.y + b.y + d.y) / 3.0 - bottom <= band;
        if up { 0.5 * n.length() } else { 0.0 }
    })
    .sum()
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
    use glam::Vec3;

    fn boxed(min: Vec3, max: Vec3) -> Mesh {
        let c = |i: usize| {
            Vec3::new(
                if i & 1 == 0 { min.x } else { max.x },
                if i & 2 == 0 { min.y } else { max.y },
                if i & 4 == 0 { min.z } else { max.z },
            )
        };
        let positions: Vec<Vec3> = (0..8).map(c).collect();
        let faces = [
            0, 1, 3, 0, 3, 2, 4, 6, 7, 4, 7, 5, 0, 4, 5, 0, 5, 1, 2, 3, 7, 2, 7, 6, 0, 2, 6, 0, 6, 4, 1, 5, 7, 1, 7, 3,
        ];
        // Wound counter-clockwise seen from outside, as glTF fronts are.
        let centre = (min + max) * 0.5;
        let indices = faces
            .chunks_exact(3)
            .flat_map(|t| {
                let [a, b, d] = [0, 1, 2].map(|k| positions[t[k] as usize]);
                let outward = (b - a).cross(d - a).dot(a + b + d - centre * 3.0) > 0.0;
                if outward { [t[0], t[1], t[2]] } else { [t[0], t[2], t[1]] }
            })
            .collect();
        Mesh { positions, indices, ..Default::default() }
    }

    fn joined(parts: &[Mesh]) -> Mesh {
        let mut m = Mesh::default();
        for p in parts {
            let base = m.positions.len() as u32;
            m.positions.extend(&p.positions);
            m.indices.extend(p.indices.iter().map(|i| i + base));
        }
        m
    }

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
        // The wall stands on the floor's corners: the two weld into one shell.
        assert_eq!(scene.objects.len(), 3, "{sizes:?}");
        assert_eq!(scene.objects[1].triangle_count(), 24, "frame and mattress are one bed");
        assert_eq!(scene.objects[2].name, "scan_2");
        assert_eq!(scene.triangle_count(), 60);
    }

    #[test]
    fn a_lone_piece_of_furniture_is_not_split() {
        let seat = boxed(Vec3::new(0.0, 0.4, 0.0), Vec3::new(0.5, 0.45, 0.5));
        let leg = boxed(Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.05, 0.4, 0.05));
        let o = SceneObject { name: "chair".into(), name_category: None, meshes: vec![joined(&[seat, leg])] };
        assert!(split(&o).is_none());
    }
}
