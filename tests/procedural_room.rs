//! The procedural rooms, checked from their geometry alone: determinism, the furniture and its real
//! sizes (measured by casting rays at the triangles), no intersections, floor, walls and door openings,
//! and that a walker can reach every seat from the exterior door (flood fill on a 5 cm grid).

use std::collections::{BTreeSet, HashMap};

use glam::{Vec2, Vec3};
use scenewalk::scene::procedural::{Layout, RoomSpec, default_scene, generate};
use scenewalk::scene::{Aabb, Category, Scene, SceneObject};

const SEEDS: std::ops::Range<u64> = 0..10;

fn all_scenes() -> Vec<(String, Scene)> {
    let mut scenes = Vec::new();
    for layout in Layout::ALL {
        for seed in SEEDS {
            scenes.push((format!("{layout:?} seed {seed}"), generate(&RoomSpec { layout, seed })));
        }
    }
    scenes
}

fn tris(object: &SceneObject) -> Vec<[Vec3; 3]> {
    object.meshes.iter().flat_map(|m| m.triangles()).collect()
}

/// Nearest hit of the ray `o + t d`, `t` in (0, t_max], with the hit triangle's geometric normal.
fn cast(tris: &[[Vec3; 3]], o: Vec3, d: Vec3, t_max: f32) -> Option<(f32, Vec3)> {
    let mut best: Option<(f32, Vec3)> = None;
    for t in tris {
        let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
        let p = d.cross(e2);
        let det = e1.dot(p);
        if det.abs() < 1e-12 {
            continue;
        }
        let inv = 1.0 / det;
        let s = o - t[0];
        let u = s.dot(p) * inv;
        let q = s.cross(e1);
        let v = d.dot(q) * inv;
        if u < -1e-6 || v < -1e-6 || u + v > 1.0 + 1e-6 {
            continue;
        }
        let tt = e2.dot(q) * inv;
        if tt > 0.0 && tt <= t_max && best.is_none_or(|(b, _)| tt < b) {
            best = Some((tt, e1.cross(e2).normalize()));
        }
    }
    best
}

/// Height of the highest surface of `object` straight above (x, z), which must be horizontal and face up.
fn top_at(object: &SceneObject, x: f32, z: f32) -> Option<f32> {
    let b = object.bounds();
    let o = Vec3::new(x, b.max.y + 1.0, z);
    let (t, n) = cast(&tris(object), o, Vec3::NEG_Y, 10.0)?;
    (n.y > 0.99).then_some(o.y - t)
}

fn centre_top(object: &SceneObject) -> f32 {
    let c = object.bounds().center();
    top_at(object, c.x, c.z).unwrap_or_else(|| panic!("{}: no upward face above its centre", object.name))
}

fn xz(v: Vec3) -> Vec2 {
    Vec2::new(v.x, v.z)
}

/// Unit axis the object's front faces, from where its backrest / headboard (everything more than
/// 0.25 m above the seat) sits: `None` without one (stool).
fn front(object: &SceneObject) -> Option<Vec2> {
    let seat = centre_top(object);
    let high: Vec<Vec3> =
        object.meshes.iter().flat_map(|m| m.positions.iter().copied()).filter(|p| p.y > seat + 0.25).collect();
    if high.is_empty() {
        return None;
    }
    let back = xz(high.iter().sum::<Vec3>() / high.len() as f32) - xz(object.bounds().center());
    Some(if back.x.abs() > back.y.abs() { Vec2::new(-back.x.signum(), 0.0) } else { Vec2::new(0.0, -back.y.signum()) })
}

fn expected_names(layout: Layout) -> BTreeSet<String> {
    let living =
        ["sofa_1", "armchair_1", "table_1", "chair_1", "chair_2", "chair_3", "chair_4", "shelf_1", "lamp_1", "stool_1"];
    let walls = ["floor", "wall_north", "wall_south", "wall_east", "wall_west", "door_1", "window_1"];
    let names: Vec<&str> = match layout {
        Layout::LivingRoom => living.iter().chain(&walls).copied().collect(),
        Layout::Bedroom => ["bed_1", "desk_1", "chair_1", "shelf_1", "lamp_1"].iter().chain(&walls).copied().collect(),
        Layout::Apartment => living
            .iter()
            .chain(&walls)
            .chain(&["bed_1", "desk_1", "chair_5", "shelf_2", "lamp_2", "door_2", "wall_middle", "window_2"])
            .copied()
            .collect(),
    };
    names.into_iter().map(String::from).collect()
}

#[test]
fn same_seed_same_scene_and_different_seeds_differ() {
    let key = |s: &Scene| {
        s.objects
            .iter()
            .map(|o| {
                let meshes: Vec<_> = o
                    .meshes
                    .iter()
                    .map(|m| {
                        let p: Vec<[u32; 3]> = m.positions.iter().map(|v| v.to_array().map(f32::to_bits)).collect();
                        let n: Vec<[u32; 3]> = m.normals.iter().map(|v| v.to_array().map(f32::to_bits)).collect();
                        (p, n, m.indices.clone(), m.color.map(f32::to_bits))
                    })
                    .collect();
                (o.name.clone(), o.name_category, meshes)
            })
            .collect::<Vec<_>>()
    };
    for layout in Layout::ALL {
        let a = generate(&RoomSpec { layout, seed: 7 });
        let b = generate(&RoomSpec { layout, seed: 7 });
        assert!(key(&a) == key(&b), "{layout:?}: seed 7 gave two different scenes");
        let c = generate(&RoomSpec { layout, seed: 8 });
        let tri_set =
            |s: &Scene| s.triangles().map(|(t, _)| t.map(|v| v.to_array().map(f32::to_bits))).collect::<Vec<_>>();
        assert!(tri_set(&a) != tri_set(&c), "{layout:?}: seeds 7 and 8 gave the same triangles");
    }
    assert!(key(&default_scene()) == key(&generate(&RoomSpec { layout: Layout::Apartment, seed: 0 })));
}

#[test]
fn every_layout_has_its_furniture_named_and_categorised() {
    for layout in Layout::ALL {
        for seed in SEEDS {
            let scene = generate(&RoomSpec { layout, seed });
            let names: BTreeSet<String> = scene.objects.iter().map(|o| o.name.clone()).collect();
            assert_eq!(names.len(), scene.objects.len(), "{layout:?} seed {seed}: duplicate object names");
            assert_eq!(names, expected_names(layout), "{layout:?} seed {seed}: objects");
            for o in &scene.objects {
                assert!(o.name_category.is_some(), "{}: no category", o.name);
                assert_eq!(
                    o.name_category,
                    Category::from_name(&o.name),
                    "{}: category disagrees with the name",
                    o.name
                );
                assert!(o.triangle_count() > 0, "{}: no triangles", o.name);
                for m in &o.meshes {
                    assert!(
                        m.color.iter().all(|c| (0.0..=1.0).contains(c)) && m.color[3] == 1.0,
                        "{}: colour {:?}",
                        o.name,
                        m.color
                    );
                }
            }
        }
    }
}

#[test]
fn furniture_has_real_sizes_measured_from_geometry() {
    let in_range =
        |what: &str, v: f32, lo: f32, hi: f32| assert!((lo..=hi).contains(&v), "{what} = {v:.3}, expected {lo}..{hi}");
    for (label, scene) in all_scenes() {
        for o in &scene.objects {
            let b = o.bounds();
            let size = b.size();
            let (long, short) = (size.x.max(size.z), size.x.min(size.z));
            let what = |m: &str| format!("{label}: {} {m}", o.name);
            let Some(category) = o.name_category else { continue };
            match category {
                Category::Sofa | Category::Armchair => {
                    let seat = centre_top(o);
                    in_range(&what("seat top"), seat, 0.38, 0.48);
                    assert!(b.max.y >= seat + 0.3, "{}: backrest only {:.2} above the seat", what(""), b.max.y - seat);
                    let f = front(o).unwrap_or_else(|| panic!("{}: no backrest", what("")));
                    // Armrests: near both lateral ends the top is above the seat.
                    let lateral = Vec2::new(f.y, f.x).abs();
                    let c = xz(b.center());
                    let half = xz(size) * lateral * 0.5;
                    for end in [-0.92, 0.92] {
                        let p = c + half * end;
                        let arm = top_at(o, p.x, p.y).unwrap_or(0.0);
                        in_range(&what("armrest top"), arm, seat + 0.1, seat + 0.3);
                    }
                    let (width, depth) = (xz(size).dot(lateral), xz(size).dot(f.abs()));
                    if category == Category::Sofa {
                        in_range(&what("width"), width, 1.6, 2.4);
                    } else {
                        in_range(&what("width"), width, 0.65, 1.0);
                    }
                    in_range(&what("depth"), depth, 0.7, 1.05);
                }
                Category::Chair => {
                    let seat = centre_top(o);
                    in_range(&what("seat top"), seat, 0.42, 0.48);
                    assert!(b.max.y >= seat + 0.3, "{}: backrest only {:.2} above the seat", what(""), b.max.y - seat);
                    assert!(front(o).is_some(), "{}: no backrest", what(""));
                    in_range(&what("footprint side"), short, 0.38, 0.55);
                    in_range(&what("footprint side"), long, 0.38, 0.55);
                }
                Category::Stool => {
                    let seat = centre_top(o);
                    in_range(&what("seat top"), seat, 0.45, 0.65);
                    assert!((b.max.y - seat).abs() < 1e-4, "{}: something above the seat", what(""));
                    in_range(&what("diameter"), long, 0.28, 0.45);
                }
                Category::Bed => {
                    let top = centre_top(o);
                    in_range(&what("mattress top"), top, 0.5, 0.6);
                    assert!(
                        b.max.y >= top + 0.3,
                        "{}: headboard only {:.2} above the mattress",
                        what(""),
                        b.max.y - top
                    );
                    assert!(front(o).is_some(), "{}: no headboard", what(""));
                    in_range(&what("length"), long, 1.9, 2.2);
                    in_range(&what("width"), short, 0.9, 1.8);
                }
                Category::Table => {
                    in_range(&what("top"), centre_top(o), 0.72, 0.78);
                    in_range(&what("length"), long, 1.0, 2.0);
                    in_range(&what("width"), short, 0.7, 1.0);
                }
                Category::Desk => {
                    in_range(&what("top"), centre_top(o), 0.72, 0.78);
                    in_range(&what("width"), long, 0.9, 1.6);
                    in_range(&what("depth"), short, 0.5, 0.8);
                }
                Category::Shelf => {
                    in_range(&what("height"), b.max.y, 1.7, 2.0);
                    in_range(&what("depth"), short, 0.25, 0.45);
                    in_range(&what("width"), long, 0.6, 1.4);
                }
                Category::Lamp => {
                    in_range(&what("height"), b.max.y, 1.4, 1.9);
                    in_range(&what("footprint"), long, 0.2, 0.5);
                }
                Category::Door => in_range(&what("leaf height"), b.max.y, 1.9, 2.05),
                Category::Window => {
                    in_range(&what("sill (its ledge)"), b.min.y, 0.85, 1.0);
                    in_range(&what("head"), b.max.y, 2.0, 2.3);
                    in_range(&what("width"), long, 0.9, 1.6);
                    in_range(&what("depth"), short, 0.1, 0.25);
                }
                Category::Floor | Category::Wall | Category::Other => {}
            }
            // Door leaves swing 1 cm above the floor; windows are in the walls.
            if !matches!(category, Category::Floor | Category::Door | Category::Window) {
                assert!(b.min.y.abs() < 1e-5, "{}: stands at y = {}, not on the floor", what(""), b.min.y);
            }
        }
    }
}

#[test]
fn no_two_objects_intersect() {
    for (label, scene) in all_scenes() {
        let objs: Vec<(&SceneObject, Aabb, Category)> =
            scene.objects.iter().map(|o| (o, o.bounds(), o.name_category.unwrap_or(Category::Other))).collect();
        for (i, (a, ab, ac)) in objs.iter().enumerate() {
            for (b, bb, bc) in &objs[i + 1..] {
                // A window fills an opening in a wall (`every_room_has_a_window_in_an_outer_wall`).
                if matches!((ac, bc), (Category::Window, Category::Wall) | (Category::Wall, Category::Window)) {
                    continue;
                }
                let structural = |c: &Category| matches!(c, Category::Floor | Category::Wall);
                // Walls and the floor may touch; a door leaf stands 1 cm off its wall; furniture keeps 1 cm
                // from everything (it stands on the floor, which the y overlap test allows).
                let margin = if structural(ac) && structural(bc) {
                    0.0
                } else if matches!((ac, bc), (Category::Door, _) | (_, Category::Door)) {
                    0.005
                } else {
                    0.01
                };
                let gap = (ab.min - bb.max).max(bb.min - ab.max); // > 0 on an axis where they are apart
                let apart = gap.x >= margin - 1e-5 || gap.z >= margin - 1e-5 || gap.y >= -1e-5;
                assert!(apart, "{label}: {} {:?} and {} {:?} intersect (gap {gap:?})", a.name, ab, b.name, bb);
            }
        }
    }
}

#[test]
fn floor_walls_and_room_sizes() {
    for (label, scene) in all_scenes() {
        let floor = scene.object("floor").expect("floor").bounds();
        assert_eq!(floor.max.y, 0.0, "{label}: floor top");
        assert!(floor.min.y < -0.01, "{label}: floor is not a slab");
        // The floor's top really is up there: rays from above land on it, facing up.
        let floor_tris = tris(scene.object("floor").unwrap());
        for f in [0.2, 0.5, 0.8] {
            let p = floor.min + (floor.max - floor.min) * f;
            let (t, n) = cast(&floor_tris, Vec3::new(p.x, 1.0, p.z), Vec3::NEG_Y, 2.0).expect("floor under the room");
            assert!((t - 1.0).abs() < 1e-5 && n.y > 0.99, "{label}: floor top face");
        }
        let mut x_walls = Vec::new();
        let mut z_walls = Vec::new();
        for o in scene.objects.iter().filter(|o| o.name_category == Some(Category::Wall)) {
            let b = o.bounds();
            assert!(
                b.min.y.abs() < 1e-6 && (b.max.y - 2.6).abs() < 1e-5,
                "{label}: {} spans y {}..{}",
                o.name,
                b.min.y,
                b.max.y
            );
            let s = b.size();
            let thin = s.x.min(s.z);
            assert!((thin - 0.1).abs() < 1e-4, "{label}: {} is {thin} thick", o.name);
            assert!(
                b.min.x >= floor.min.x - 1e-5
                    && b.max.x <= floor.max.x + 1e-5
                    && b.min.z >= floor.min.z - 1e-5
                    && b.max.z <= floor.max.z + 1e-5
            );
            if s.x < s.z { x_walls.push((b.min.x, b.max.x)) } else { z_walls.push((b.min.z, b.max.z)) }
        }
        for walls in [&mut x_walls, &mut z_walls] {
            walls.sort_by(|a, b| a.0.total_cmp(&b.0));
            assert!(walls.len() >= 2, "{label}: walls on both sides");
            for pair in walls.windows(2) {
                let side = pair[1].0 - pair[0].1;
                assert!((3.99..=6.01).contains(&side), "{label}: a room side is {side:.2} m");
            }
        }
    }
}

/// A door opening found by casting rays across a wall at hip height.
#[derive(Debug)]
struct Opening {
    wall: String,
    exterior: bool,
    /// The opening's box on the floor.
    rect: (Vec2, Vec2),
}

impl Opening {
    fn centre(&self) -> Vec2 {
        (self.rect.0 + self.rect.1) * 0.5
    }
}

fn openings(scene: &Scene) -> Vec<Opening> {
    let all: Vec<[Vec3; 3]> = scene.triangles().map(|(t, _)| t).collect();
    let floor = scene.object("floor").expect("floor").bounds();
    let mut found = Vec::new();
    for wall in scene.objects.iter().filter(|o| o.name_category == Some(Category::Wall)) {
        let b = wall.bounds();
        let along_x = b.size().x > b.size().z;
        let (axis, across) = if along_x { (Vec3::X, Vec3::Z) } else { (Vec3::Z, Vec3::X) };
        let (lo, hi) = (b.min.dot(axis), b.max.dot(axis));
        let (a0, a1) = (b.min.dot(across), b.max.dot(across));
        let exterior = if along_x {
            (a0 - floor.min.z).abs() < 1e-4 || (a1 - floor.max.z).abs() < 1e-4
        } else {
            (a0 - floor.min.x).abs() < 1e-4 || (a1 - floor.max.x).abs() < 1e-4
        };
        // Does a ray at `s` along the wall and height `y` cross the wall's thickness unhindered?
        let passes = |s: f32, y: f32| {
            let o = axis * s + across * (a0 - 0.005) + Vec3::Y * y;
            cast(&all, o, across, a1 - a0 + 0.01).is_none()
        };
        // Runs of passing rays at hip height, 1 cm apart.
        let step = 0.01;
        let mut runs = Vec::new();
        let mut start: Option<f32> = None;
        let mut s = lo + step / 2.0;
        while s < hi + step {
            let open = s < hi && passes(s, 1.0);
            match (open, start) {
                (true, None) => start = Some(s - step / 2.0),
                (false, Some(r0)) => {
                    runs.push((r0, s - step / 2.0));
                    start = None;
                }
                _ => {}
            }
            s += step;
        }
        for (r0, r1) in runs {
            let (mid, width) = ((r0 + r1) / 2.0, r1 - r0);
            assert!((0.85..=0.95).contains(&width), "{}: opening in {} is {width:.2} m wide", scene.name, wall.name);
            for y in [0.05, 1.0, 2.0] {
                assert!(passes(mid, y), "{}: opening in {} blocked at y = {y}", scene.name, wall.name);
            }
            for y in [2.2, 2.5] {
                assert!(
                    !passes(mid, y),
                    "{}: opening in {} not closed above the door (y = {y})",
                    scene.name,
                    wall.name
                );
            }
            let (p0, p1) = (xz(axis * r0 + across * a0), xz(axis * r1 + across * a1));
            found.push(Opening { wall: wall.name.clone(), exterior, rect: (p0.min(p1), p0.max(p1)) });
        }
    }
    found
}

#[test]
fn door_openings_let_a_ray_through() {
    for (label, scene) in all_scenes() {
        let found = openings(&scene);
        let exterior: Vec<&Opening> = found.iter().filter(|o| o.exterior).collect();
        let interior: Vec<&Opening> = found.iter().filter(|o| !o.exterior).collect();
        assert_eq!(exterior.len(), 1, "{label}: exterior openings {found:?}");
        if label.starts_with("Apartment") {
            assert_eq!(interior.len(), 1, "{label}: inner openings {found:?}");
            assert_eq!(interior[0].wall, "wall_middle", "{label}");
        } else {
            assert!(interior.is_empty(), "{label}: inner openings {found:?}");
        }
    }
}

/// Every room has a window in an outer wall: glass from the room side at eye height, wall below the
/// sill, the outdoors behind it, and nothing taller than the sill standing against the wall under it.
#[test]
fn every_room_has_a_window_in_an_outer_wall() {
    for (label, scene) in all_scenes() {
        let all: Vec<[Vec3; 3]> = scene.triangles().map(|(t, _)| t).collect();
        let floor = scene.object("floor").expect("floor").bounds();
        let windows: Vec<&SceneObject> =
            scene.objects.iter().filter(|o| o.name_category == Some(Category::Window)).collect();
        let rooms = if label.starts_with("Apartment") { 2 } else { 1 };
        assert_eq!(windows.len(), rooms, "{label}: windows");
        for w in windows {
            let b = w.bounds();
            // Which side is the room: the window's thin axis points out of the floor slab on one side.
            let along_x = b.size().x > b.size().z;
            let c = b.center();
            let (out, outer) = if along_x {
                let north = c.z - floor.min.z < floor.max.z - c.z;
                (if north { Vec3::NEG_Z } else { Vec3::Z }, if north { floor.min.z } else { floor.max.z })
            } else {
                let west = c.x - floor.min.x < floor.max.x - c.x;
                (if west { Vec3::NEG_X } else { Vec3::X }, if west { floor.min.x } else { floor.max.x })
            };
            let across = if along_x { c.z } else { c.x };
            assert!((across - outer).abs() < 0.2, "{label}: {} is not in an outer wall", w.name);
            let inside = c - out * 0.5;
            let first_hit = |y: f32| {
                let o = Vec3::new(inside.x, y, inside.z);
                let wall = cast(&all, o, out, 2.0).map(|(t, _)| t);
                let glass = cast(&tris(w), o, out, 2.0).map(|(t, _)| t);
                (wall, glass)
            };
            let (any, glass) = first_hit(1.5);
            assert!(glass.is_some() && any == glass, "{label}: {} is not what one sees at eye height", w.name);
            let (any, glass) = first_hit(0.5);
            assert!(any.is_some() && glass.is_none(), "{label}: no wall under {}", w.name);
            let beyond = c + out * 0.2 + Vec3::Y * (1.5 - c.y);
            assert!(cast(&all, beyond, out, 20.0).is_none(), "{label}: something outside {}", w.name);
            // Nothing taller than the sill stands within 0.4 m of the wall under the window.
            let zone = Aabb { min: b.min - out.abs() * 0.35, max: b.max + out.abs() * 0.35 };
            for o in scene
                .objects
                .iter()
                .filter(|o| !matches!(o.name_category, Some(Category::Floor | Category::Wall | Category::Window)))
            {
                let ob = o.bounds();
                let overlaps =
                    ob.min.x < zone.max.x && zone.min.x < ob.max.x && ob.min.z < zone.max.z && zone.min.z < ob.max.z;
                assert!(!overlaps || ob.max.y < b.min.y, "{label}: {} stands in front of {}", o.name, w.name);
            }
        }
    }
}

/// Flood fill on a 5 cm grid from the exterior opening: cells are blocked within `body` of the
/// footprint (between 2 cm and 1.8 m above the floor) of furniture and walls; within 0.9 m of an opening
/// walls and door leaves only block within `door_body`, and leaves never more. Every seat must have a
/// reached cell at its front (sofa, armchair), any side but the head (bed) or any side (chair, stool),
/// between `body` and 0.6 m away from its footprint.
fn check_seats_reachable(label: &str, scene: &Scene, body: f32, door_body: f32) {
    const CELL: f32 = 0.05;
    let found = openings(scene);
    let bounds = scene.bounds();
    let origin = xz(bounds.min) - 1.0;
    let nx = ((bounds.max.x - bounds.min.x + 2.0) / CELL).ceil() as usize;
    let nz = ((bounds.max.z - bounds.min.z + 2.0) / CELL).ceil() as usize;
    let centre = |i: usize, j: usize| origin + (Vec2::new(i as f32, j as f32) + 0.5) * CELL;
    let dist = |(lo, hi): (Vec2, Vec2), p: Vec2| (lo - p).max(p - hi).max(Vec2::ZERO).length();
    let near_door = |p: Vec2| found.iter().any(|o| o.centre().distance(p) <= 0.9);

    let mut blocked = vec![false; nx * nz];
    for o in &scene.objects {
        let category = o.name_category.unwrap_or(Category::Other);
        if category == Category::Floor {
            continue;
        }
        for t in tris(o) {
            let (lo, hi) = (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2]));
            if hi.y <= 0.02 || lo.y >= 1.8 {
                continue;
            }
            let rect = (xz(lo), xz(hi));
            let reach = body.max(door_body);
            let i0 = ((rect.0.x - reach - origin.x) / CELL).floor().max(0.0) as usize;
            let j0 = ((rect.0.y - reach - origin.y) / CELL).floor().max(0.0) as usize;
            let i1 = (((rect.1.x + reach - origin.x) / CELL).ceil() as usize).min(nx - 1);
            let j1 = (((rect.1.y + reach - origin.y) / CELL).ceil() as usize).min(nz - 1);
            for i in i0..=i1 {
                for j in j0..=j1 {
                    let p = centre(i, j);
                    let r = match category {
                        Category::Door => door_body,
                        Category::Wall if near_door(p) => door_body,
                        _ => body,
                    };
                    if dist(rect, p) < r {
                        blocked[i + nx * j] = true;
                    }
                }
            }
        }
    }

    let mut reached = vec![false; nx * nz];
    let mut stack = Vec::new();
    let door = found.iter().find(|o| o.exterior).unwrap_or_else(|| panic!("{label}: no exterior opening"));
    for i in 0..nx {
        for j in 0..nz {
            if !blocked[i + nx * j] && dist(door.rect, centre(i, j)) == 0.0 {
                reached[i + nx * j] = true;
                stack.push((i, j));
            }
        }
    }
    assert!(!stack.is_empty(), "{label}: no free cell in the exterior opening at body radius {body}");
    while let Some((i, j)) = stack.pop() {
        for (a, b) in [(i.wrapping_sub(1), j), (i + 1, j), (i, j.wrapping_sub(1)), (i, j + 1)] {
            if a < nx && b < nz && !blocked[a + nx * b] && !reached[a + nx * b] {
                reached[a + nx * b] = true;
                stack.push((a, b));
            }
        }
    }

    for o in &scene.objects {
        let category = o.name_category.unwrap_or(Category::Other);
        let dirs = [Vec2::X, Vec2::NEG_X, Vec2::Y, Vec2::NEG_Y];
        let sides: Vec<Vec2> = match category {
            Category::Sofa | Category::Armchair => vec![front(o).expect("backrest")],
            Category::Bed => {
                let f = front(o).expect("headboard");
                dirs.into_iter().filter(|&d| d != -f).collect()
            }
            Category::Chair | Category::Stool => dirs.to_vec(),
            _ => continue,
        };
        let b = o.bounds();
        let (lo, hi) = (xz(b.min), xz(b.max));
        let ok = (0..nx).any(|i| {
            (0..nz).any(|j| {
                let p = centre(i, j);
                reached[i + nx * j]
                    && sides.iter().any(|&d| {
                        // Distance beyond the face on side `d`, and inside the face's lateral extent.
                        let out = if d.x > 0.5 {
                            p.x - hi.x
                        } else if d.x < -0.5 {
                            lo.x - p.x
                        } else if d.y > 0.5 {
                            p.y - hi.y
                        } else {
                            lo.y - p.y
                        };
                        let lateral =
                            if d.x.abs() > 0.5 { (lo.y..=hi.y).contains(&p.y) } else { (lo.x..=hi.x).contains(&p.x) };
                        lateral && out > body && out <= 0.6
                    })
            })
        });
        assert!(ok, "{label}: {} cannot be reached from the exterior door at body radius {body}", o.name);
    }
}

#[test]
fn every_seat_is_reachable_from_the_door() {
    for (label, scene) in all_scenes() {
        check_seats_reachable(&label, &scene, 0.25, 0.25);
    }
}

#[test]
fn corridors_to_every_seat_are_0_8_m_wide() {
    // A 0.4 m radius disc (0.8 m corridor) away from the doors; only the 0.9 m openings are narrower.
    for (label, scene) in all_scenes() {
        check_seats_reachable(&label, &scene, 0.4, 0.25);
    }
}

#[test]
fn meshes_are_closed_with_outward_counter_clockwise_faces() {
    for (label, scene) in all_scenes() {
        for o in &scene.objects {
            for m in &o.meshes {
                assert_eq!(m.normals.len(), m.positions.len(), "{label}: {}", o.name);
                for n in &m.normals {
                    assert!((n.length() - 1.0).abs() < 1e-5, "{label}: {}: normal {n}", o.name);
                }
                // Counter-clockwise seen from outside: the winding normal agrees with the vertex normals.
                for t in m.indices.chunks_exact(3) {
                    let [a, b, c] = [t[0], t[1], t[2]].map(|i| m.positions[i as usize]);
                    let face = (b - a).cross(c - a);
                    let normal: Vec3 = t.iter().map(|&i| m.normals[i as usize]).sum();
                    assert!(face.length() > 1e-9, "{label}: {}: degenerate triangle", o.name);
                    assert!(face.dot(normal) > 0.0, "{label}: {}: triangle wound against its normal", o.name);
                }
                // Closed: every directed edge is matched by its reverse (vertices are welded by position).
                let key = |p: Vec3| (p * 1e4).round().as_ivec3().to_array();
                let mut edges: HashMap<([i32; 3], [i32; 3]), i32> = HashMap::new();
                for t in m.indices.chunks_exact(3) {
                    for k in 0..3 {
                        let (a, b) = (key(m.positions[t[k] as usize]), key(m.positions[t[(k + 1) % 3] as usize]));
                        *edges.entry((a, b)).or_default() += 1;
                        *edges.entry((b, a)).or_default() -= 1;
                    }
                }
                assert!(edges.values().all(|&n| n == 0), "{label}: {}: mesh is not closed", o.name);
                // Outward overall: positive enclosed volume.
                let volume: f32 = m.triangles().map(|[a, b, c]| a.dot(b.cross(c)) / 6.0).sum();
                assert!(volume > 0.0, "{label}: {}: volume {volume}", o.name);
            }
        }
    }
}
