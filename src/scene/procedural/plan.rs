//! The floor plan: rooms, walls and doors.

use super::*;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum RoomKind {
    Living,
    Bed,
}

pub(super) struct Room {
    pub(super) kind: RoomKind,
    pub(super) interior: Rect,
}

pub(super) struct Wall {
    pub(super) name: &'static str,
    pub(super) rect: Rect,
    /// Door and window openings.
    pub(super) openings: Vec<Opening>,
}

/// A hole through a wall: its range along the wall's long axis, from `sill` (0 for a door) up to `head`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Opening {
    pub(super) span: (f32, f32),
    pub(super) sill: f32,
    pub(super) head: f32,
}

pub(super) struct Door {
    pub(super) exterior: bool,
    /// The open leaf, flat against the wall beside the opening.
    pub(super) leaf: Rect,
    /// The walking lane through the opening (lateral half-width 0.1 m), reaching 0.7 m past both
    /// faces of the wall so that it joins the rooms' walkable interiors.
    pub(super) lane: Rect,
    /// No furniture here: the opening plus 0.2 m on each side, 1.2 m deep on both sides.
    pub(super) zone: Rect,
    /// The part of the lane outside the building, where walkers come from (exterior door only).
    pub(super) outside: Option<Rect>,
}

pub(super) struct Plan {
    pub(super) rooms: Vec<Room>,
    pub(super) walls: Vec<Wall>,
    pub(super) doors: Vec<Door>,
    /// Outer footprint of the walls: the floor slab.
    pub(super) floor: Rect,
}

impl Plan {
    pub(super) fn draw(layout: Layout, rng: &mut ChaCha8Rng) -> Plan {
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
    pub(super) fn new(wall: &mut Wall, along_x: bool, c: f32, inward: f32, exterior: bool, span: (f32, f32)) -> Door {
        let r = wall.rect;
        let across = if along_x { (r.min.y, r.max.y) } else { (r.min.x, r.max.x) };
        let rect = |a: (f32, f32), b: (f32, f32)| {
            if along_x { Rect::new(a.0, b.0, a.1, b.1) } else { Rect::new(b.0, a.0, b.1, a.1) }
        };
        let half = DOOR_WIDTH / 2.0;
        wall.openings.push(Opening { span: (c - half, c + half), sill: 0.0, head: DOOR_HEIGHT });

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
