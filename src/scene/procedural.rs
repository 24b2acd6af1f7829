//! Seeded procedural rooms: a living room, a bedroom, or both joined by a door (the scene the app opens on).
//!
//! Frame: Y up, metres; x runs west to east, z north to south. Rooms are axis-aligned rectangles of
//! 4-6 m per side, enclosed by walls 2.6 m high and 0.1 m thick; the floor is one closed slab whose top
//! is y = 0. Door openings are 0.9 m wide and 2.05 m high: one exterior door in the living room (or in
//! the single room) and, in the apartment, one in the wall shared by the two rooms. The door leaves
//! (`door_1`, `door_2`) stand open flat against a wall: the exterior one outside, the inner one in the
//! bedroom.
//!
//! Everything is built from closed, outward-facing boxes and capped cylinders (counter-clockwise front
//! faces, as glTF requires) with real sizes: sofa and armchair seats at ~0.42 m with backrest and
//! armrests, dining and desk chairs at ~0.45 m with a backrest, a stool at 0.50-0.62 m, a bed whose
//! mattress top is ~0.55 m with a headboard, dining table and desk tops at ~0.75 m, a 1.8 m tall, shallow
//! shelf and a ~1.6 m floor lamp.
//!
//! Layout rules (all randomness comes from a ChaCha8 stream seeded by [`RoomSpec::seed`], so the same
//! seed gives the same scene):
//! - the living room holds a sofa, the dining table with four chairs around it, an armchair, a shelf, a
//!   lamp and a stool; the bedroom a bed, a desk with its chair, a shelf and a lamp;
//! - sofas, armchairs, shelves, beds and desks stand with their backs against a wall; the dining table
//!   stands free; lamps go beside a sofa, armchair or bed, or in a corner; the stool at a table end or
//!   against a wall;
//! - furniture keeps 3 cm from walls, 5 cm from other pieces and clear of a 1.3 m x 1.2 m zone in front
//!   of every door, so no two objects intersect;
//! - every seat (the front of sofas and armchairs, any side of a bed but its head, any side of a chair or
//!   stool) and the front of every shelf must be reachable from the exterior door by a disc of radius
//!   0.46 m (half of [`CORRIDOR_WIDTH`] plus a 6 cm margin for the 5 cm grid that checks it): walking
//!   corridors are at least 0.8 m wide between furniture and walls wherever people walk. Only the 0.9 m
//!   door openings themselves are narrower;
//! - colours come from small palettes of interior colours, one per category, never repeated between
//!   the sofa, armchair and chair seats, nor between the table, bed frame and shelves.
//!
//! A candidate position that breaks a rule is redrawn; after 80 candidates for one piece the room is
//! redrawn, after 24 rooms the last one keeps the pieces that fit (never seen in practice, but the
//! generator never fails).

use glam::{Vec2, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{Category, Mesh, Scene, SceneObject, units::FrameFix};

/// Wall height, floor to the top of the wall.
pub const WALL_HEIGHT: f32 = 2.6;
pub const WALL_THICKNESS: f32 = 0.1;
pub const DOOR_WIDTH: f32 = 0.9;
pub const DOOR_HEIGHT: f32 = 2.05;
/// Narrowest walking corridor kept between furniture, and between furniture and walls.
pub const CORRIDOR_WIDTH: f32 = 0.8;

/// Which rooms to generate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Layout {
    LivingRoom,
    Bedroom,
    /// A living room and a bedroom joined by a door opening.
    Apartment,
}

impl Layout {
    pub const ALL: [Layout; 3] = [Layout::LivingRoom, Layout::Bedroom, Layout::Apartment];

    pub fn name(self) -> &'static str {
        match self {
            Layout::LivingRoom => "living_room",
            Layout::Bedroom => "bedroom",
            Layout::Apartment => "apartment",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RoomSpec {
    pub layout: Layout,
    pub seed: u64,
}

/// The scene the app opens on: the apartment of seed 0.
pub fn default_scene() -> Scene {
    generate(&RoomSpec { layout: Layout::Apartment, seed: 0 })
}

/// Generate the rooms of `spec`; the same spec always gives the same scene.
pub fn generate(spec: &RoomSpec) -> Scene {
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let style = Style::draw(&mut rng);
    for _ in 0..RESTARTS {
        let plan = Plan::draw(spec.layout, &mut rng);
        if let Some(pieces) = furnish(&plan, &style, &mut rng, true) {
            return build(spec, &plan, &style, pieces);
        }
    }
    let plan = Plan::draw(spec.layout, &mut rng);
    let pieces = furnish(&plan, &style, &mut rng, false).unwrap_or_default();
    build(spec, &plan, &style, pieces)
}

const RESTARTS: usize = 24;
const CANDIDATES: usize = 80;
/// Furniture stands this far from walls ...
const WALL_GAP: f32 = 0.03;
/// ... and at least this far from other pieces.
const ITEM_GAP: f32 = 0.05;
/// Radius of the disc that must reach every seat: half the corridor plus the margin that lets an
/// independent check on another 5 cm grid (cells up to 3.5 cm off, paths up to 6 cm off) see 0.8 m.
const CLEARANCE: f32 = CORRIDOR_WIDTH / 2.0 + 0.06;
/// Clearance from door leaves, which stand flat against a wall beside the opening.
const LEAF_CLEARANCE: f32 = 0.3;
/// Cell of the reachability grid.
const CELL: f32 = 0.05;
/// Door centres keep this far from room corners.
const DOOR_EDGE: f32 = 0.75;
const LEAF_WIDTH: f32 = 0.88;
const LEAF_THICKNESS: f32 = 0.04;

pub(crate) type Rgba = [f32; 4];

// ---------------------------------------------------------------------------------------------------
// Plan: rooms, walls and doors.

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum RoomKind {
    Living,
    Bed,
}

struct Room {
    kind: RoomKind,
    interior: Rect,
}

struct Wall {
    name: &'static str,
    rect: Rect,
    /// Door openings as ranges along the wall's long axis.
    openings: Vec<(f32, f32)>,
}

struct Door {
    exterior: bool,
    /// The open leaf, flat against the wall beside the opening.
    leaf: Rect,
    /// The walking lane through the opening (lateral half-width 0.1 m), reaching 0.7 m past both
    /// faces of the wall so that it joins the rooms' walkable interiors.
    lane: Rect,
    /// No furniture here: the opening plus 0.2 m on each side, 1.2 m deep on both sides.
    zone: Rect,
    /// The part of the lane outside the building, where walkers come from (exterior door only).
    outside: Option<Rect>,
}

struct Plan {
    rooms: Vec<Room>,
    walls: Vec<Wall>,
    doors: Vec<Door>,
    /// Outer footprint of the walls: the floor slab.
    floor: Rect,
}

impl Plan {
    fn draw(layout: Layout, rng: &mut ChaCha8Rng) -> Plan {
        let t = WALL_THICKNESS;
        let kinds: &[RoomKind] = match layout {
            Layout::LivingRoom => &[RoomKind::Living],
            Layout::Bedroom => &[RoomKind::Bed],
            Layout::Apartment => &[RoomKind::Living, RoomKind::Bed],
        };
        let depth = match layout {
            Layout::Bedroom => uniform(rng, 4.0, 5.0),
            _ => uniform(rng, 4.2, 5.4),
        };
        let mut rooms = Vec::new();
        let mut x = 0.0;
        for &kind in kinds {
            let width = match kind {
                RoomKind::Living => uniform(rng, 4.8, 6.0),
                RoomKind::Bed => uniform(rng, 4.0, 5.0),
            };
            rooms.push(Room { kind, interior: Rect::new(x, 0.0, x + width, depth) });
            x += width + t;
        }
        let east = x - t;
        let wall = |name, rect| Wall { name, rect, openings: Vec::new() };
        let mut walls = vec![
            wall("wall_north", Rect::new(-t, -t, east + t, 0.0)),
            wall("wall_south", Rect::new(-t, depth, east + t, depth + t)),
            wall("wall_west", Rect::new(-t, 0.0, 0.0, depth)),
            wall("wall_east", Rect::new(east, 0.0, east + t, depth)),
        ];
        if rooms.len() == 2 {
            walls.push(wall("wall_middle", Rect::new(rooms[0].interior.max.x, 0.0, rooms[1].interior.min.x, depth)));
        }

        // Exterior door into the first room: any of its outer walls (the apartment's east wall is the
        // bedroom's). `inward` is the sign of the across-wall axis pointing into the room.
        let room = rooms[0].interior;
        let outer: &[(usize, f32)] = if rooms.len() == 2 {
            &[(0, 1.0), (1, -1.0), (2, 1.0)]
        } else {
            &[(0, 1.0), (1, -1.0), (2, 1.0), (3, -1.0)]
        };
        let (wi, inward) = outer[rng.random_range(0..outer.len())];
        let along_x = wi < 2;
        let span = if along_x { (room.min.x, room.max.x) } else { (room.min.y, room.max.y) };
        let c = uniform(rng, span.0 + DOOR_EDGE, span.1 - DOOR_EDGE);
        let mut doors = vec![Door::new(&mut walls[wi], along_x, c, inward, true, span)];
        if rooms.len() == 2 {
            let c = uniform(rng, DOOR_EDGE, depth - DOOR_EDGE);
            doors.push(Door::new(&mut walls[4], false, c, 1.0, false, (0.0, depth)));
        }
        Plan { rooms, walls, doors, floor: Rect::new(-t, -t, east + t, depth + t) }
    }
}

impl Door {
    /// A door centred at `c` along `wall`, cutting its opening. For the exterior door `inward` points
    /// into the room and the leaf opens outwards; for the inner door it points into the room the leaf
    /// opens into. `span` is the room's extent along the wall.
    fn new(wall: &mut Wall, along_x: bool, c: f32, inward: f32, exterior: bool, span: (f32, f32)) -> Door {
        let r = wall.rect;
        let across = if along_x { (r.min.y, r.max.y) } else { (r.min.x, r.max.x) };
        let rect = |a: (f32, f32), b: (f32, f32)| {
            if along_x { Rect::new(a.0, b.0, a.1, b.1) } else { Rect::new(b.0, a.0, b.1, a.1) }
        };
        let half = DOOR_WIDTH / 2.0;
        wall.openings.push((c - half, c + half));

        // Hinge on the jamb with more wall beside it, so that the open leaf lies against the wall.
        let hinge = if c - span.0 > span.1 - c { -1.0 } else { 1.0 };
        let leaf_along = (c + hinge * half, c + hinge * (half + LEAF_WIDTH));
        let leaf_side = if exterior { -inward } else { inward };
        let leaf_across = if leaf_side > 0.0 {
            (across.1 + 0.01, across.1 + 0.01 + LEAF_THICKNESS)
        } else {
            (across.0 - 0.01 - LEAF_THICKNESS, across.0 - 0.01)
        };
        let lane_along = (c - 0.1, c + 0.1);
        let outside = exterior.then(|| {
            rect(lane_along, if inward > 0.0 { (across.0 - 0.7, across.0) } else { (across.1, across.1 + 0.7) })
        });
        Door {
            exterior,
            leaf: rect(leaf_along, leaf_across),
            lane: rect(lane_along, (across.0 - 0.7, across.1 + 0.7)),
            zone: rect((c - half - 0.2, c + half + 0.2), (across.0 - 1.2, across.1 + 1.2)),
            outside,
        }
    }
}

// ---------------------------------------------------------------------------------------------------
// Furnishing.

#[derive(Clone, Copy, Debug)]
enum Item {
    Sofa,
    Dining,
    Armchair,
    Shelf,
    Lamp,
    Stool,
    Bed,
    DeskSet,
}

fn items(kind: RoomKind) -> &'static [Item] {
    // Largest first: they are the hardest to fit.
    match kind {
        RoomKind::Living => &[Item::Sofa, Item::Dining, Item::Armchair, Item::Shelf, Item::Lamp, Item::Stool],
        RoomKind::Bed => &[Item::Bed, Item::DeskSet, Item::Shelf, Item::Lamp],
    }
}

/// Place every room's items; `None` as soon as one does not fit when `strict`, else skip it.
fn furnish(plan: &Plan, style: &Style, rng: &mut ChaCha8Rng, strict: bool) -> Option<Vec<Piece>> {
    let mut placed: Vec<Piece> = Vec::new();
    for room in &plan.rooms {
        let first = placed.len();
        for &item in items(room.kind) {
            let template = template(item, style, rng);
            let size = union_rect(&template).size();
            let mut fitted = false;
            for _ in 0..CANDIDATES {
                let Some((turn, at)) = candidate(item, size, &room.interior, &placed[first..], rng) else { continue };
                let new = place(&template, turn, at);
                if !fits(plan, &room.interior, &placed, &new) {
                    continue;
                }
                let before = placed.len();
                placed.extend(new);
                if reachable(plan, &placed) {
                    fitted = true;
                    break;
                }
                placed.truncate(before);
            }
            if !fitted {
                if strict {
                    return None;
                }
                log::warn!("procedural room: no room left for {item:?}; leaving it out");
            }
        }
    }
    Some(placed)
}

fn template(item: Item, s: &Style, rng: &mut ChaCha8Rng) -> Vec<Piece> {
    match item {
        Item::Sofa => {
            let dims = [uniform(rng, 1.9, 2.2), uniform(rng, 0.86, 0.95), uniform(rng, 0.41, 0.44)];
            let tops = [uniform(rng, 0.80, 0.88), uniform(rng, 0.58, 0.64), uniform(rng, 0.17, 0.2)];
            vec![upholstered(Category::Sofa, dims, tops, s.sofa, s.legs)]
        }
        Item::Armchair => {
            let dims = [uniform(rng, 0.78, 0.9), uniform(rng, 0.78, 0.88), uniform(rng, 0.41, 0.44)];
            let tops = [uniform(rng, 0.80, 0.9), uniform(rng, 0.58, 0.64), uniform(rng, 0.13, 0.16)];
            vec![upholstered(Category::Armchair, dims, tops, s.armchair, s.legs)]
        }
        Item::Dining => {
            let (l, w) = (uniform(rng, 1.3, 1.6), uniform(rng, 0.8, 0.9));
            let table = legged_top(Category::Table, l, w, uniform(rng, 0.74, 0.76), s.wood, s.wood);
            let chair = chair(rng, s);
            let c = union_rect(std::slice::from_ref(&chair)).size();
            let mut group = vec![table];
            // Two chairs on each long side, facing the table, pulled out a little.
            for x in [0.25 * l, 0.75 * l] {
                let (gap, jitter) = (uniform(rng, 0.06, 0.12), uniform(rng, -0.03, 0.03));
                group.extend(place(
                    std::slice::from_ref(&chair),
                    Turn::SOUTH,
                    Vec2::new(x - c.x / 2.0 + jitter, -gap - c.y),
                ));
                let (gap, jitter) = (uniform(rng, 0.06, 0.12), uniform(rng, -0.03, 0.03));
                group.extend(place(
                    std::slice::from_ref(&chair),
                    Turn::NORTH,
                    Vec2::new(x - c.x / 2.0 + jitter, w + gap),
                ));
            }
            group
        }
        Item::DeskSet => {
            let (l, d) = (uniform(rng, 1.1, 1.4), uniform(rng, 0.6, 0.7));
            let desk = legged_top(Category::Desk, l, d, uniform(rng, 0.74, 0.76), s.furniture, s.legs);
            let chair = chair(rng, s);
            let c = union_rect(std::slice::from_ref(&chair)).size();
            let at = Vec2::new(l / 2.0 - c.x / 2.0 + uniform(rng, -0.1, 0.1), d + uniform(rng, 0.08, 0.15));
            let mut group = vec![desk];
            group.extend(place(std::slice::from_ref(&chair), Turn::NORTH, at));
            group
        }
        Item::Shelf => {
            vec![shelf(uniform(rng, 0.8, 1.2), uniform(rng, 0.3, 0.38), uniform(rng, 1.78, 1.9), s.furniture)]
        }
        Item::Lamp => vec![lamp(uniform(rng, 1.5, 1.7), uniform(rng, 0.18, 0.21), s.shade, s.metal)],
        Item::Stool => vec![stool(uniform(rng, 0.5, 0.62), uniform(rng, 0.16, 0.19), s.stool, s.metal)],
        Item::Bed => vec![bed(rng, s)],
    }
}

/// A position for `item` (local footprint `size`) in `room`, or `None` when the draw cannot work.
fn candidate(item: Item, size: Vec2, room: &Rect, here: &[Piece], rng: &mut ChaCha8Rng) -> Option<(Turn, Vec2)> {
    match item {
        Item::Dining => {
            let turn = Turn(rng.random_range(0..4));
            let foot = turn.footprint(size);
            let (lo, hi) = (room.min + WALL_GAP, room.max - WALL_GAP - foot);
            (lo.cmple(hi).all()).then(|| (turn, Vec2::new(uniform(rng, lo.x, hi.x), uniform(rng, lo.y, hi.y))))
        }
        Item::Lamp => {
            let anchors: Vec<&Piece> = here
                .iter()
                .filter(|p| matches!(p.category, Category::Sofa | Category::Armchair | Category::Bed))
                .collect();
            let beside_anchor = !anchors.is_empty() && rng.random_bool(0.75);
            if beside_anchor {
                let anchor = anchors[rng.random_range(0..anchors.len())];
                let gap = uniform(rng, 0.05, 0.15);
                Some((
                    anchor.facing,
                    beside(&anchor.rect, anchor.facing, anchor.facing.footprint(size), gap, rng.random_bool(0.5)),
                ))
            } else {
                let foot = size;
                let x = if rng.random_bool(0.5) { room.min.x + WALL_GAP } else { room.max.x - WALL_GAP - foot.x };
                let z = if rng.random_bool(0.5) { room.min.y + WALL_GAP } else { room.max.y - WALL_GAP - foot.y };
                Some((Turn::SOUTH, Vec2::new(x, z)))
            }
        }
        Item::Stool => {
            let table = here.iter().find(|p| p.category == Category::Table);
            match table {
                Some(t) if rng.random_bool(0.5) => {
                    // At one end of the table, along its long axis.
                    let (r, gap, far) = (t.rect, uniform(rng, 0.06, 0.15), rng.random_bool(0.5));
                    let c = r.center();
                    let at = if r.size().x >= r.size().y {
                        Vec2::new(if far { r.max.x + gap } else { r.min.x - gap - size.x }, c.y - size.y / 2.0)
                    } else {
                        Vec2::new(c.x - size.x / 2.0, if far { r.max.y + gap } else { r.min.y - gap - size.y })
                    };
                    Some((Turn::SOUTH, at))
                }
                _ => against_wall(size, room, rng),
            }
        }
        Item::Sofa | Item::Armchair | Item::Shelf | Item::Bed | Item::DeskSet => against_wall(size, room, rng),
    }
}

/// Back against a random wall of `room`, facing into it, anywhere along the wall.
fn against_wall(size: Vec2, room: &Rect, rng: &mut ChaCha8Rng) -> Option<(Turn, Vec2)> {
    let side = rng.random_range(0..4u8);
    let turn = match side {
        0 => Turn::SOUTH, // against the north wall
        1 => Turn::WEST,  // east wall
        2 => Turn::NORTH, // south wall
        _ => Turn::EAST,  // west wall
    };
    let foot = turn.footprint(size);
    let (lo, hi) = (room.min + WALL_GAP, room.max - WALL_GAP - foot);
    if !lo.cmple(hi).all() {
        return None;
    }
    let at = match side {
        0 => Vec2::new(uniform(rng, lo.x, hi.x), lo.y),
        1 => Vec2::new(hi.x, uniform(rng, lo.y, hi.y)),
        2 => Vec2::new(uniform(rng, lo.x, hi.x), hi.y),
        _ => Vec2::new(lo.x, uniform(rng, lo.y, hi.y)),
    };
    Some((turn, at))
}

/// Beside `anchor` (facing `facing`), with its back on the anchor's back line, `gap` to the left or right.
fn beside(anchor: &Rect, facing: Turn, foot: Vec2, gap: f32, right: bool) -> Vec2 {
    if facing.0.is_multiple_of(2) {
        let z = if facing == Turn::SOUTH { anchor.min.y } else { anchor.max.y - foot.y };
        Vec2::new(if right { anchor.max.x + gap } else { anchor.min.x - gap - foot.x }, z)
    } else {
        let x = if facing == Turn::EAST { anchor.min.x } else { anchor.max.x - foot.x };
        Vec2::new(x, if right { anchor.max.y + gap } else { anchor.min.y - gap - foot.y })
    }
}

/// Inside the room, clear of doors, leaves and the pieces already placed.
fn fits(plan: &Plan, room: &Rect, placed: &[Piece], new: &[Piece]) -> bool {
    let inside = room.grow(-WALL_GAP + 1e-4);
    new.iter().all(|p| {
        let r = p.rect;
        inside.contains_rect(&r)
            && !plan.doors.iter().any(|d| d.zone.overlaps(&r) || d.leaf.grow(ITEM_GAP).overlaps(&r))
            && !placed.iter().any(|q| q.rect.grow(ITEM_GAP - 1e-4).overlaps(&r))
    })
}

/// Whether a disc of radius [`CLEARANCE`] can walk from outside the exterior door to every door lane,
/// every seat and every shelf front (on a [`CELL`] grid; door lanes only need [`LEAF_CLEARANCE`] from
/// the leaves, and the walls' clearance is the rooms' interiors shrunk by the disc).
fn reachable(plan: &Plan, pieces: &[Piece]) -> bool {
    let bounds = plan.floor.grow(1.0);
    let nx = (bounds.size().x / CELL).ceil() as usize;
    let nz = (bounds.size().y / CELL).ceil() as usize;
    let centre = |i: usize, j: usize| bounds.min + (Vec2::new(i as f32, j as f32) + 0.5) * CELL;
    // Cells whose centres may lie in `r`, clamped to the grid.
    let cells = |r: &Rect| {
        let lo = ((r.min - bounds.min) / CELL - 0.5).floor().max(Vec2::ZERO);
        let hi = ((r.max - bounds.min) / CELL - 0.5).ceil().max(Vec2::ZERO);
        let (i1, j1) = ((hi.x as usize).min(nx - 1), (hi.y as usize).min(nz - 1));
        (lo.x as usize..=i1).flat_map(move |i| (lo.y as usize..=j1).map(move |j| (i, j)))
    };

    let mut free = vec![false; nx * nz];
    for room in &plan.rooms {
        let walkable = room.interior.grow(-CLEARANCE);
        for (i, j) in cells(&walkable) {
            free[i + nx * j] |= walkable.contains(centre(i, j));
        }
    }
    for door in &plan.doors {
        for (i, j) in cells(&door.lane) {
            free[i + nx * j] |= door.lane.contains(centre(i, j));
        }
    }
    let obstacles =
        pieces.iter().map(|p| (p.rect, CLEARANCE)).chain(plan.doors.iter().map(|d| (d.leaf, LEAF_CLEARANCE)));
    for (rect, radius) in obstacles {
        for (i, j) in cells(&rect.grow(radius)) {
            if rect.distance(centre(i, j)) < radius {
                free[i + nx * j] = false;
            }
        }
    }

    let mut reached = vec![false; nx * nz];
    let mut stack: Vec<(usize, usize)> = Vec::new();
    for outside in plan.doors.iter().filter_map(|d| d.outside) {
        for (i, j) in cells(&outside) {
            if free[i + nx * j] && outside.contains(centre(i, j)) && !reached[i + nx * j] {
                reached[i + nx * j] = true;
                stack.push((i, j));
            }
        }
    }
    while let Some((i, j)) = stack.pop() {
        let next = [(i.wrapping_sub(1), j), (i + 1, j), (i, j.wrapping_sub(1)), (i, j + 1)];
        for (a, b) in next {
            if a < nx && b < nz && free[a + nx * b] && !reached[a + nx * b] {
                reached[a + nx * b] = true;
                stack.push((a, b));
            }
        }
    }

    let any_reached = |r: &Rect| cells(r).any(|(i, j)| reached[i + nx * j] && r.contains(centre(i, j)));
    plan.doors.iter().filter(|d| !d.exterior).all(|d| any_reached(&d.lane))
        && pieces.iter().all(|p| {
            let sides = approach_sides(p.category);
            sides.is_empty() || sides.iter().any(|&s| any_reached(&approach_strip(&p.rect, p.facing.then(Turn(s)))))
        })
}

/// Sides a person stands at to use a piece, as quarter turns from its front (0 front, 1 left, 2 back,
/// 3 right); empty for pieces used through others (tables, desks) or not at all (lamps).
fn approach_sides(category: Category) -> &'static [u8] {
    match category {
        Category::Sofa | Category::Armchair | Category::Shelf => &[0],
        Category::Bed => &[0, 1, 3],
        Category::Chair | Category::Stool => &[0, 1, 2, 3],
        _ => &[],
    }
}

/// Where the walking disc stands to use side `dir` of `r`: just beyond its own clearance, 10 cm deep.
fn approach_strip(r: &Rect, dir: Turn) -> Rect {
    let (near, far) = (CLEARANCE, CLEARANCE + 0.1);
    match dir.0 {
        0 => Rect::new(r.min.x, r.max.y + near, r.max.x, r.max.y + far),
        1 => Rect::new(r.max.x + near, r.min.y, r.max.x + far, r.max.y),
        2 => Rect::new(r.min.x, r.min.y - far, r.max.x, r.min.y - near),
        _ => Rect::new(r.min.x - far, r.min.y, r.min.x - near, r.max.y),
    }
}

// ---------------------------------------------------------------------------------------------------
// Scene assembly.

fn build(spec: &RoomSpec, plan: &Plan, style: &Style, pieces: Vec<Piece>) -> Scene {
    let f = plan.floor;
    let mut objects = vec![object(
        "floor".into(),
        Category::Floor,
        &[(Shape::cuboid(Vec3::new(f.min.x, -0.1, f.min.y), Vec3::new(f.max.x, 0.0, f.max.y)), style.floor)],
    )];
    for wall in &plan.walls {
        let parts: Vec<Part> = wall_shapes(wall).into_iter().map(|s| (s, style.wall)).collect();
        objects.push(object(wall.name.into(), Category::Wall, &parts));
    }
    let mut counts: Vec<(Category, usize)> = Vec::new();
    let mut name = |category: Category| {
        let n = match counts.iter_mut().find(|(c, _)| *c == category) {
            Some((_, n)) => {
                *n += 1;
                *n
            }
            None => {
                counts.push((category, 1));
                1
            }
        };
        format!("{}_{n}", prefix(category))
    };
    for door in &plan.doors {
        let (lo, hi) = (door.leaf.min, door.leaf.max);
        let leaf = Shape::cuboid(Vec3::new(lo.x, 0.01, lo.y), Vec3::new(hi.x, 0.01 + DOOR_HEIGHT - 0.03, hi.y));
        objects.push(object(name(Category::Door), Category::Door, &[(leaf, style.door)]));
    }
    for piece in pieces {
        objects.push(object(name(piece.category), piece.category, &piece.parts));
    }
    Scene { name: format!("{}_{}", spec.layout.name(), spec.seed), objects, frame: FrameFix::identity() }
}

fn prefix(category: Category) -> &'static str {
    match category {
        Category::Floor => "floor",
        Category::Wall => "wall",
        Category::Door => "door",
        Category::Sofa => "sofa",
        Category::Armchair => "armchair",
        Category::Chair => "chair",
        Category::Stool => "stool",
        Category::Bed => "bed",
        Category::Table => "table",
        Category::Desk => "desk",
        Category::Shelf => "shelf",
        Category::Lamp => "lamp",
        Category::Other => "object",
    }
}

/// A closed room without openings: the floor slab (top at y = 0) over centre +- half (x, z) and four
/// full-height walls outside it. For rooms furnished from files (`scene::compose`).
#[cfg(not(target_arch = "wasm32"))]
pub(crate) fn shell(centre: Vec2, half: Vec2, floor: Rgba, wall: Rgba) -> Vec<SceneObject> {
    let (lo, hi, t) = (centre - half, centre + half, WALL_THICKNESS);
    let slab = Shape::cuboid(Vec3::new(lo.x - t, -0.1, lo.y - t), Vec3::new(hi.x + t, 0.0, hi.y + t));
    let walls = [
        ("wall_north", Vec3::new(lo.x - t, 0.0, lo.y - t), Vec3::new(hi.x + t, WALL_HEIGHT, lo.y)),
        ("wall_south", Vec3::new(lo.x - t, 0.0, hi.y), Vec3::new(hi.x + t, WALL_HEIGHT, hi.y + t)),
        ("wall_west", Vec3::new(lo.x - t, 0.0, lo.y), Vec3::new(lo.x, WALL_HEIGHT, hi.y)),
        ("wall_east", Vec3::new(hi.x, 0.0, lo.y), Vec3::new(hi.x + t, WALL_HEIGHT, hi.y)),
    ];
    let mut objects = vec![object("floor".into(), Category::Floor, &[(slab, floor)])];
    objects.extend(walls.map(|(name, a, b)| object(name.into(), Category::Wall, &[(Shape::cuboid(a, b), wall)])));
    objects
}

/// Full-height segments between the openings and a lintel above each, as separate closed boxes.
fn wall_shapes(wall: &Wall) -> Vec<Shape> {
    let r = wall.rect;
    let along_x = r.size().x >= r.size().y;
    let span = |a: f32, b: f32, y0: f32, y1: f32| {
        if along_x {
            Shape::cuboid(Vec3::new(a, y0, r.min.y), Vec3::new(b, y1, r.max.y))
        } else {
            Shape::cuboid(Vec3::new(r.min.x, y0, a), Vec3::new(r.max.x, y1, b))
        }
    };
    let (lo, hi) = if along_x { (r.min.x, r.max.x) } else { (r.min.y, r.max.y) };
    let mut cuts = wall.openings.clone();
    cuts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut shapes = Vec::new();
    let mut start = lo;
    for (a, b) in cuts {
        if a > start {
            shapes.push(span(start, a, 0.0, WALL_HEIGHT));
        }
        shapes.push(span(a, b, DOOR_HEIGHT, WALL_HEIGHT));
        start = b;
    }
    if hi > start {
        shapes.push(span(start, hi, 0.0, WALL_HEIGHT));
    }
    shapes
}

/// One object with one mesh per distinct colour.
fn object(name: String, category: Category, parts: &[Part]) -> SceneObject {
    let mut meshes: Vec<Mesh> = Vec::new();
    for (shape, color) in parts {
        let i = match meshes.iter().position(|m| m.color == *color) {
            Some(i) => i,
            None => {
                meshes.push(Mesh { color: *color, ..Mesh::default() });
                meshes.len() - 1
            }
        };
        shape.append_to(&mut meshes[i]);
    }
    SceneObject { name, name_category: Some(category), meshes }
}

// ---------------------------------------------------------------------------------------------------
// Pieces of furniture, built in a local frame: footprint from the origin, back at z = 0, front to +z.

type Part = (Shape, Rgba);

#[derive(Clone, Debug)]
struct Piece {
    category: Category,
    /// Where its front points.
    facing: Turn,
    parts: Vec<Part>,
    /// Footprint (x, z).
    rect: Rect,
}

impl Piece {
    fn new(category: Category, parts: Vec<Part>) -> Piece {
        let rect = parts_rect(&parts);
        Piece { category, facing: Turn::SOUTH, parts, rect }
    }

    /// Turned about the origin, then moved by `offset`.
    fn turned(&self, turn: Turn, offset: Vec3) -> Piece {
        let parts: Vec<Part> = self.parts.iter().map(|(s, c)| (s.turned(turn, offset), *c)).collect();
        let rect = parts_rect(&parts);
        Piece { category: self.category, facing: turn.then(self.facing), parts, rect }
    }
}

fn parts_rect(parts: &[Part]) -> Rect {
    parts.iter().fold(Rect::EMPTY, |r, (s, _)| {
        let (lo, hi) = s.bounds();
        r.union(&Rect { min: Vec2::new(lo.x, lo.z), max: Vec2::new(hi.x, hi.z) })
    })
}

fn union_rect(pieces: &[Piece]) -> Rect {
    pieces.iter().fold(Rect::EMPTY, |r, p| r.union(&p.rect))
}

/// `template` turned by `turn`, its footprint's minimum corner moved to `at`.
fn place(template: &[Piece], turn: Turn, at: Vec2) -> Vec<Piece> {
    let turned: Vec<Piece> = template.iter().map(|p| p.turned(turn, Vec3::ZERO)).collect();
    let min = union_rect(&turned).min;
    let shift = Vec3::new(at.x - min.x, 0.0, at.y - min.y);
    turned.iter().map(|p| p.turned(Turn::SOUTH, shift)).collect()
}

fn corners(w: f32, d: f32, inset: f32) -> [(f32, f32); 4] {
    [(inset, inset), (w - inset, inset), (inset, d - inset), (w - inset, d - inset)]
}

/// Sofa or armchair: `[width, depth, seat top]`, `[backrest top, armrest top, armrest width]`.
fn upholstered(
    category: Category,
    [w, d, seat]: [f32; 3],
    [back, arm, arm_w]: [f32; 3],
    fabric: Rgba,
    legs: Rgba,
) -> Piece {
    const LEG: f32 = 0.08;
    const FRAME: f32 = 0.28;
    const BACK: f32 = 0.2;
    let cushion = mix(fabric, [1.0; 4], 0.12);
    let mut parts: Vec<Part> = corners(w, d, 0.07)
        .iter()
        .map(|&(x, z)| (Shape::cylinder(Vec3::new(x, 0.0, z), 0.025, LEG, 12), legs))
        .collect();
    parts.extend([
        (Shape::cuboid(Vec3::new(0.0, LEG, 0.0), Vec3::new(w, FRAME, d)), fabric),
        (Shape::cuboid(Vec3::new(0.0, FRAME, 0.0), Vec3::new(arm_w, arm, d)), fabric),
        (Shape::cuboid(Vec3::new(w - arm_w, FRAME, 0.0), Vec3::new(w, arm, d)), fabric),
        (Shape::cuboid(Vec3::new(arm_w, FRAME, 0.0), Vec3::new(w - arm_w, back, BACK)), fabric),
        (Shape::cuboid(Vec3::new(arm_w, FRAME, BACK), Vec3::new(w - arm_w, seat, d)), cushion),
    ]);
    Piece::new(category, parts)
}

/// Dining or desk chair: four legs, a 4 cm seat, a thin backrest at the back.
fn chair(rng: &mut ChaCha8Rng, s: &Style) -> Piece {
    let (w, d) = (uniform(rng, 0.42, 0.46), uniform(rng, 0.42, 0.46));
    let (seat, back) = (uniform(rng, 0.44, 0.47), uniform(rng, 0.84, 0.9));
    let legs = Legs { size: 0.035, inset: 0.0, color: s.wood };
    let mut parts = legs_and_top(w, d, seat, 0.04, s.chair_seat, legs);
    parts.push((Shape::cuboid(Vec3::new(0.0, seat, 0.0), Vec3::new(w, back, 0.03)), s.wood));
    Piece::new(Category::Chair, parts)
}

/// Table or desk: a 4 cm top on four square legs; `l` along x, `d` along z.
fn legged_top(category: Category, l: f32, d: f32, top: f32, top_color: Rgba, leg_color: Rgba) -> Piece {
    Piece::new(category, legs_and_top(l, d, top, 0.04, top_color, Legs { size: 0.06, inset: 0.04, color: leg_color }))
}

/// Square legs at the corners of an `l` x `d` footprint, inset from its edges.
struct Legs {
    size: f32,
    inset: f32,
    color: Rgba,
}

/// A slab `thickness` thick whose top is at `top`, on four legs reaching the floor.
fn legs_and_top(l: f32, d: f32, top: f32, thickness: f32, top_color: Rgba, legs: Legs) -> Vec<Part> {
    let leg = legs.size;
    let mut parts: Vec<Part> = corners(l - leg, d - leg, legs.inset)
        .iter()
        .map(|&(x, z)| (Shape::cuboid(Vec3::new(x, 0.0, z), Vec3::new(x + leg, top - thickness, z + leg)), legs.color))
        .collect();
    parts.push((Shape::cuboid(Vec3::new(0.0, top - thickness, 0.0), Vec3::new(l, top, d)), top_color));
    parts
}

fn bed(rng: &mut ChaCha8Rng, s: &Style) -> Piece {
    let (w, l) = (uniform(rng, 1.4, 1.6), uniform(rng, 2.0, 2.1));
    let (mattress, head) = (uniform(rng, 0.53, 0.57), uniform(rng, 1.0, 1.1));
    const HEAD: f32 = 0.06;
    const LEG: f32 = 0.12;
    const FRAME: f32 = 0.32;
    let mut parts: Vec<Part> = vec![(Shape::cuboid(Vec3::ZERO, Vec3::new(w, head, HEAD)), s.bed_frame)];
    for (x, z) in corners(w - 0.06, l - HEAD - 0.06, 0.03) {
        let z = z + HEAD;
        parts.push((Shape::cuboid(Vec3::new(x, 0.0, z), Vec3::new(x + 0.06, LEG, z + 0.06)), s.bed_frame));
    }
    parts.push((Shape::cuboid(Vec3::new(0.0, LEG, HEAD), Vec3::new(w, FRAME, l)), s.bed_frame));
    parts
        .push((Shape::cuboid(Vec3::new(0.02, FRAME, HEAD + 0.02), Vec3::new(w - 0.02, mattress, l - 0.02)), s.bedding));
    // Two pillows near the headboard (they stay clear of the middle, where the mattress top is measured).
    let pillow = (w - 0.3 - 0.1) / 2.0;
    for x in [0.15, 0.25 + pillow] {
        let lo = Vec3::new(x, mattress, HEAD + 0.08);
        parts.push((Shape::cuboid(lo, Vec3::new(x + pillow, mattress + 0.1, HEAD + 0.45)), s.pillow));
    }
    Piece::new(Category::Bed, parts)
}

/// Open shelf: two sides, a back, a plinth, three boards and a top.
fn shelf(w: f32, d: f32, h: f32, color: Rgba) -> Piece {
    const T: f32 = 0.025;
    const BACK: f32 = 0.01;
    const PLINTH: f32 = 0.08;
    let board = |y0: f32, y1: f32| (Shape::cuboid(Vec3::new(T, y0, BACK), Vec3::new(w - T, y1, d)), color);
    let mut parts = vec![
        (Shape::cuboid(Vec3::ZERO, Vec3::new(T, h, d)), color),
        (Shape::cuboid(Vec3::new(w - T, 0.0, 0.0), Vec3::new(w, h, d)), color),
        (Shape::cuboid(Vec3::new(T, 0.0, 0.0), Vec3::new(w - T, h, BACK)), color),
        board(0.0, PLINTH),
        board(h - T, h),
    ];
    let step = (h - T - PLINTH) / 4.0;
    for k in 1..4 {
        let y = PLINTH + step * k as f32;
        parts.push(board(y, y + T));
    }
    Piece::new(Category::Shelf, parts)
}

/// Floor lamp: base disc, pole and a cylindrical shade; `h` tall.
fn lamp(h: f32, shade_r: f32, shade: Rgba, metal: Rgba) -> Piece {
    const BASE_R: f32 = 0.16;
    const SHADE_H: f32 = 0.32;
    let c = shade_r.max(BASE_R);
    let at = |y: f32| Vec3::new(c, y, c);
    Piece::new(
        Category::Lamp,
        vec![
            (Shape::cylinder(at(0.0), BASE_R, 0.03, 24), metal),
            (Shape::cylinder(at(0.03), 0.015, h - SHADE_H - 0.03, 12), metal),
            (Shape::cylinder(at(h - SHADE_H), shade_r, SHADE_H, 24), shade),
        ],
    )
}

/// Round stool: base disc, post and a 4 cm seat whose top is `top`.
fn stool(top: f32, r: f32, seat: Rgba, metal: Rgba) -> Piece {
    let at = |y: f32| Vec3::new(r, y, r);
    Piece::new(
        Category::Stool,
        vec![
            (Shape::cylinder(at(0.0), r, 0.03, 20), metal),
            (Shape::cylinder(at(0.03), 0.03, top - 0.07, 12), metal),
            (Shape::cylinder(at(top - 0.04), r, 0.04, 20), seat),
        ],
    )
}

// ---------------------------------------------------------------------------------------------------
// Primitives.

/// Quarter turns about +Y; `Turn::SOUTH` (0) is the local frame, where fronts face +z.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Turn(u8);

impl Turn {
    const SOUTH: Turn = Turn(0);
    const EAST: Turn = Turn(1);
    const NORTH: Turn = Turn(2);
    const WEST: Turn = Turn(3);

    fn then(self, o: Turn) -> Turn {
        Turn((self.0 + o.0) % 4)
    }

    /// Exact rotation (no trigonometry, so horizontal faces stay exactly horizontal).
    fn apply(self, v: Vec3) -> Vec3 {
        match self.0 {
            0 => v,
            1 => Vec3::new(v.z, v.y, -v.x),
            2 => Vec3::new(-v.x, v.y, -v.z),
            _ => Vec3::new(-v.z, v.y, v.x),
        }
    }

    /// A local footprint of `size` (x, z) once turned.
    fn footprint(self, size: Vec2) -> Vec2 {
        if self.0.is_multiple_of(2) { size } else { Vec2::new(size.y, size.x) }
    }
}

#[derive(Clone, Copy, Debug)]
enum Shape {
    Cuboid {
        min: Vec3,
        max: Vec3,
    },
    /// Upright, capped; `base` is the centre of the bottom cap.
    Cylinder {
        base: Vec3,
        radius: f32,
        height: f32,
        segments: u32,
    },
}

impl Shape {
    fn cuboid(min: Vec3, max: Vec3) -> Shape {
        Shape::Cuboid { min: min.min(max), max: min.max(max) }
    }

    fn cylinder(base: Vec3, radius: f32, height: f32, segments: u32) -> Shape {
        Shape::Cylinder { base, radius, height, segments }
    }

    fn turned(self, turn: Turn, offset: Vec3) -> Shape {
        match self {
            Shape::Cuboid { min, max } => Shape::cuboid(turn.apply(min) + offset, turn.apply(max) + offset),
            Shape::Cylinder { base, radius, height, segments } => {
                Shape::Cylinder { base: turn.apply(base) + offset, radius, height, segments }
            }
        }
    }

    fn bounds(&self) -> (Vec3, Vec3) {
        match *self {
            Shape::Cuboid { min, max } => (min, max),
            Shape::Cylinder { base, radius, height, .. } => {
                (base - Vec3::new(radius, 0.0, radius), base + Vec3::new(radius, height, radius))
            }
        }
    }

    /// Append the closed surface: flat-shaded faces, outward normals, counter-clockwise seen from outside.
    fn append_to(&self, mesh: &mut Mesh) {
        match *self {
            Shape::Cuboid { min, max } => {
                let c = |x: bool, y: bool, z: bool| {
                    Vec3::new(
                        if x { max.x } else { min.x },
                        if y { max.y } else { min.y },
                        if z { max.z } else { min.z },
                    )
                };
                let (o, l) = (false, true);
                // Corners (0,0) (1,0) (1,1) (0,1) in axes (u, v) with u x v = the outward normal.
                let faces = [
                    (Vec3::X, [c(l, o, o), c(l, l, o), c(l, l, l), c(l, o, l)]),
                    (Vec3::NEG_X, [c(o, o, o), c(o, o, l), c(o, l, l), c(o, l, o)]),
                    (Vec3::Y, [c(o, l, o), c(o, l, l), c(l, l, l), c(l, l, o)]),
                    (Vec3::NEG_Y, [c(o, o, o), c(l, o, o), c(l, o, l), c(o, o, l)]),
                    (Vec3::Z, [c(o, o, l), c(l, o, l), c(l, l, l), c(o, l, l)]),
                    (Vec3::NEG_Z, [c(o, o, o), c(o, l, o), c(l, l, o), c(l, o, o)]),
                ];
                for (normal, quad) in faces {
                    let b = mesh.positions.len() as u32;
                    mesh.positions.extend(quad);
                    mesh.normals.extend([normal; 4]);
                    mesh.indices.extend([b, b + 1, b + 2, b, b + 2, b + 3]);
                }
            }
            Shape::Cylinder { base, radius, height, segments } => {
                let n = segments.max(3);
                let ring: Vec<Vec3> = (0..n)
                    .map(|i| {
                        let a = std::f32::consts::TAU * i as f32 / n as f32;
                        Vec3::new(a.cos(), 0.0, a.sin())
                    })
                    .collect();
                let top = Vec3::new(0.0, height, 0.0);
                // Side: bottom ring then top ring, smooth radial normals.
                let b = mesh.positions.len() as u32;
                mesh.positions.extend(ring.iter().map(|&d| base + d * radius));
                mesh.positions.extend(ring.iter().map(|&d| base + d * radius + top));
                mesh.normals.extend(ring.iter().chain(ring.iter()));
                for i in 0..n {
                    let j = (i + 1) % n;
                    mesh.indices.extend([b + i, b + n + j, b + j, b + i, b + n + i, b + n + j]);
                }
                // Caps: a fan around the centre.
                for (y, normal) in [(Vec3::ZERO, Vec3::NEG_Y), (top, Vec3::Y)] {
                    let c = mesh.positions.len() as u32;
                    mesh.positions.push(base + y);
                    mesh.positions.extend(ring.iter().map(|&d| base + d * radius + y));
                    mesh.normals.extend(std::iter::repeat_n(normal, n as usize + 1));
                    for i in 0..n {
                        let j = (i + 1) % n;
                        let tri = if normal.y > 0.0 { [c, c + 1 + j, c + 1 + i] } else { [c, c + 1 + i, c + 1 + j] };
                        mesh.indices.extend(tri);
                    }
                }
            }
        }
    }
}

/// Axis-aligned rectangle on the floor; `y` of the vectors is world z.
#[derive(Clone, Copy, Debug)]
struct Rect {
    min: Vec2,
    max: Vec2,
}

impl Rect {
    const EMPTY: Rect = Rect { min: Vec2::splat(f32::INFINITY), max: Vec2::splat(f32::NEG_INFINITY) };

    fn new(x0: f32, z0: f32, x1: f32, z1: f32) -> Rect {
        Rect { min: Vec2::new(x0.min(x1), z0.min(z1)), max: Vec2::new(x0.max(x1), z0.max(z1)) }
    }

    fn grow(self, m: f32) -> Rect {
        Rect { min: self.min - m, max: self.max + m }
    }

    fn union(&self, o: &Rect) -> Rect {
        Rect { min: self.min.min(o.min), max: self.max.max(o.max) }
    }

    fn size(&self) -> Vec2 {
        self.max - self.min
    }

    fn center(&self) -> Vec2 {
        (self.min + self.max) * 0.5
    }

    /// Interiors overlap (touching does not count).
    fn overlaps(&self, o: &Rect) -> bool {
        self.min.cmplt(o.max).all() && o.min.cmplt(self.max).all()
    }

    fn contains(&self, p: Vec2) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    fn contains_rect(&self, o: &Rect) -> bool {
        o.min.cmpge(self.min).all() && o.max.cmple(self.max).all()
    }

    fn distance(&self, p: Vec2) -> f32 {
        (self.min - p).max(p - self.max).max(Vec2::ZERO).length()
    }
}

fn uniform(rng: &mut ChaCha8Rng, lo: f32, hi: f32) -> f32 {
    if hi > lo { rng.random_range(lo..=hi) } else { lo }
}

// ---------------------------------------------------------------------------------------------------
// Colours.

/// Base colours (linear RGBA) drawn once per scene from small palettes of pleasant interior colours.
struct Style {
    floor: Rgba,
    wall: Rgba,
    door: Rgba,
    sofa: Rgba,
    armchair: Rgba,
    legs: Rgba,
    /// Dining table and chair frames.
    wood: Rgba,
    chair_seat: Rgba,
    /// Shelves and desk.
    furniture: Rgba,
    bed_frame: Rgba,
    bedding: Rgba,
    pillow: Rgba,
    shade: Rgba,
    metal: Rgba,
    stool: Rgba,
}

const FLOORS: &[u32] = &[0xB08B62, 0x8A6446, 0xC9B392, 0x9C8570];
const WALLS: &[u32] = &[0xEDE8DF, 0xDCE3D5, 0xD9DEE4, 0xEFE2D3];
const FABRICS: &[u32] = &[0x2F6F73, 0xC9962E, 0xB5603F, 0x34466E, 0x7C8A5A, 0x8E8C8A, 0x9B4F5E];
const WOODS: &[u32] = &[0xA0714A, 0x7A5234, 0xC49A6C, 0x5C3E2A];
const PAINTS: &[u32] = &[0xF2F0EB, 0x2B2B2B, 0x6E8B74, 0xD8C8A8];
const BEDDING: &[u32] = &[0xF4F1EA, 0xDDE6EE, 0xEAD9D0];
const SHADES: &[u32] = &[0xF3E7C9, 0xF0EDE6, 0xE8D5B5];
const METALS: &[u32] = &[0x2A2A2C, 0xB08D57, 0x9A9DA1];
const ACCENTS: &[u32] = &[0xC0392B, 0x2E86AB, 0xE0B04A, 0x3D3D3D];

impl Style {
    fn draw(rng: &mut ChaCha8Rng) -> Style {
        let floor = pick(rng, FLOORS);
        let wall = pick(rng, WALLS);
        let sofa = pick(rng, FABRICS);
        let armchair = pick_except(rng, FABRICS, &[sofa]);
        let wood = pick(rng, WOODS);
        let chair_seat = pick_except(rng, FABRICS, &[sofa, armchair]);
        let furniture = if rng.random_bool(0.5) { pick(rng, PAINTS) } else { pick_except(rng, WOODS, &[wood]) };
        let bed_frame = pick_except(rng, WOODS, &[wood, furniture]);
        let bedding = pick(rng, BEDDING);
        let shade = pick(rng, SHADES);
        let metal = pick(rng, METALS);
        let stool = pick(rng, ACCENTS);
        Style {
            floor: linear(floor),
            wall: linear(wall),
            door: linear(0xF5F3EE),
            sofa: linear(sofa),
            armchair: linear(armchair),
            legs: linear(0x3A2E26),
            wood: linear(wood),
            chair_seat: linear(chair_seat),
            furniture: linear(furniture),
            bed_frame: linear(bed_frame),
            bedding: linear(bedding),
            pillow: mix(linear(bedding), [1.0; 4], 0.5),
            shade: linear(shade),
            metal: linear(metal),
            stool: linear(stool),
        }
    }
}

fn pick(rng: &mut ChaCha8Rng, palette: &[u32]) -> u32 {
    palette[rng.random_range(0..palette.len())]
}

/// A colour of `palette` other than those in `avoid` (which must leave one).
fn pick_except(rng: &mut ChaCha8Rng, palette: &[u32], avoid: &[u32]) -> u32 {
    let left: Vec<u32> = palette.iter().copied().filter(|c| !avoid.contains(c)).collect();
    if left.is_empty() { pick(rng, palette) } else { pick(rng, &left) }
}

/// sRGB `0xRRGGBB` to linear RGBA.
fn linear(hex: u32) -> Rgba {
    let channel = |shift: u32| {
        let c = ((hex >> shift) & 0xFF) as f32 / 255.0;
        if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
    };
    [channel(16), channel(8), channel(0), 1.0]
}

fn mix(a: Rgba, b: Rgba, t: f32) -> Rgba {
    std::array::from_fn(|i| a[i] + (b[i] - a[i]) * t)
}
