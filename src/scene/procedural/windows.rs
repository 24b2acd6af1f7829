//! Windows: one in each room, in an outer wall, where nothing taller than its sill stands against
//! the wall; where the room allows, with the floor in front of it free to stand on.

use super::*;

/// Sill and head over the floor (m): the sill clears a sofa's back, the head the doors'.
pub(super) const SILL: f32 = 0.95;
pub(super) const HEAD: f32 = 2.15;
/// A piece against the wall under a window keeps this far below its sill (the ledge hangs 3 cm).
const UNDER_SILL: f32 = 0.05;
/// How deep in front of the wall a piece counts as against it, under the window.
const AGAINST: f32 = 0.4;
/// Where a person stands at the window: this deep in front of it, free of every piece.
const STAND_DEPTH: f32 = 0.7;
/// Window edges keep this far from room corners, door openings and door leaves.
const EDGE: f32 = 0.35;
const FRAME: f32 = 0.05;
const LEDGE: f32 = 0.06;
const STEP: f32 = 0.05;
const FRAME_COLOUR: u32 = 0xF5F3EE;
const GLASS_COLOUR: u32 = 0xA9C8DC;

/// A place for a window in a wall that bounds a room.
struct Spot {
    wall: usize,
    along_x: bool,
    /// The window's extent along the wall.
    span: (f32, f32),
    /// The sign of the across-wall axis that points into the room.
    inward: f32,
    /// The floor in front is free of every piece (else only pieces below the sill stand there).
    free_front: bool,
}

/// Cut a window into an outer wall of each room (the plan's walls get the openings) and return the
/// window frames, glass and ledges, one part list per window. `rng` is the windows' own stream, so the
/// furniture of a seed does not depend on them.
pub(super) fn windows(plan: &mut Plan, pieces: &[Piece], rng: &mut ChaCha8Rng) -> Vec<Vec<Part>> {
    let mut out = Vec::new();
    for r in 0..plan.rooms.len() {
        let width = uniform(rng, 1.0, 1.4);
        let spots = spots(plan, &plan.rooms[r].interior, pieces, width);
        let free: Vec<&Spot> = spots.iter().filter(|s| s.free_front).collect();
        let pool: Vec<&Spot> = if free.is_empty() { spots.iter().collect() } else { free };
        if pool.is_empty() {
            log::warn!("procedural room: no wall free for a window in room {r}");
            continue;
        }
        let spot = pool[rng.random_range(0..pool.len())];
        plan.walls[spot.wall].openings.push(Opening { span: spot.span, sill: SILL, head: HEAD });
        out.push(parts(spot, plan.walls[spot.wall].rect));
    }
    out
}

/// Every window place of `width` in the outer walls of `room`, on a [`STEP`] grid along each wall.
fn spots(plan: &Plan, room: &Rect, pieces: &[Piece], width: f32) -> Vec<Spot> {
    let mut out = Vec::new();
    let near = |a: f32, b: f32| (a - b).abs() < 1e-3;
    for (wi, wall) in plan.walls.iter().enumerate() {
        let r = wall.rect;
        let along_x = r.size().x >= r.size().y;
        let outer = if along_x {
            near(r.min.y, plan.floor.min.y) || near(r.max.y, plan.floor.max.y)
        } else {
            near(r.min.x, plan.floor.min.x) || near(r.max.x, plan.floor.max.x)
        };
        // The wall's face on this room's side, if it bounds the room.
        let (lo_face, hi_face, room_lo, room_hi) = if along_x {
            (r.min.y, r.max.y, room.min.y, room.max.y)
        } else {
            (r.min.x, r.max.x, room.min.x, room.max.x)
        };
        let (face, inward) = if near(hi_face, room_lo) {
            (hi_face, 1.0)
        } else if near(lo_face, room_hi) {
            (lo_face, -1.0)
        } else {
            continue;
        };
        if !outer {
            continue;
        }
        let (lo, hi) = if along_x { (room.min.x, room.max.x) } else { (room.min.y, room.max.y) };
        let blocked: Vec<(f32, f32)> = wall
            .openings
            .iter()
            .map(|o| o.span)
            .chain(
                plan.doors
                    .iter()
                    .filter(|d| d.leaf.grow(0.1).overlaps(&r))
                    .map(|d| if along_x { (d.leaf.min.x, d.leaf.max.x) } else { (d.leaf.min.y, d.leaf.max.y) }),
            )
            .collect();
        let strip = |span: (f32, f32), depth: f32| {
            let (a, b) = (face, face + inward * depth);
            if along_x { Rect::new(span.0, a, span.1, b) } else { Rect::new(a, span.0, b, span.1) }
        };
        let mut c = lo + EDGE + width / 2.0;
        while c <= hi - EDGE - width / 2.0 {
            let span = (c - width / 2.0, c + width / 2.0);
            let clear_of_doors = blocked.iter().all(|&(a, b)| span.1 + EDGE <= a || b + EDGE <= span.0);
            let under = strip((span.0 - 0.1, span.1 + 0.1), AGAINST);
            let below_sill = pieces.iter().all(|p| !p.rect.overlaps(&under) || top(p) <= SILL - UNDER_SILL);
            if clear_of_doors && below_sill {
                let front = strip(span, STAND_DEPTH);
                let free_front = pieces.iter().all(|p| !p.rect.overlaps(&front));
                out.push(Spot { wall: wi, along_x, span, inward, free_front });
            }
            c += STEP;
        }
    }
    out
}

fn top(piece: &Piece) -> f32 {
    piece.parts.iter().map(|(s, _)| s.bounds().1.y).fold(0.0, f32::max)
}

/// Frame, mullion and glass in the opening (`wall` is the wall's footprint), and a ledge on the room's
/// side. The jambs reach 1 cm into the wall, so no ray slips between them. The frame stays within the
/// wall's outer face (the building keeps its footprint) and stands proud of the inner one, each piece
/// by its own depth, so no two boxes share an edge.
fn parts(spot: &Spot, wall: Rect) -> Vec<Part> {
    let (frame, glass) = (linear(FRAME_COLOUR), linear(GLASS_COLOUR));
    let (a, b) = spot.span;
    let (lo, hi) = if spot.along_x { (wall.min.y, wall.max.y) } else { (wall.min.x, wall.max.x) };
    let (inner, outer) = if spot.inward > 0.0 { (hi, lo) } else { (lo, hi) };
    let mid = (lo + hi) / 2.0;
    // Across the wall: from `into` in from the outer face to `proud` out of the inner one.
    let depth = |into: f32, proud: f32| (outer + spot.inward * into, inner + spot.inward * proud);
    let cuboid = |along: (f32, f32), y: (f32, f32), across: (f32, f32)| {
        if spot.along_x {
            Shape::cuboid(Vec3::new(along.0, y.0, across.0), Vec3::new(along.1, y.1, across.1))
        } else {
            Shape::cuboid(Vec3::new(across.0, y.0, along.0), Vec3::new(across.1, y.1, along.1))
        }
    };
    let c = (a + b) / 2.0;
    let between = (a + FRAME, b - FRAME);
    vec![
        (cuboid((a - 0.01, a + FRAME), (SILL, HEAD), depth(0.0, 0.02)), frame),
        (cuboid((b - FRAME, b + 0.01), (SILL, HEAD), depth(0.0, 0.02)), frame),
        (cuboid(between, (HEAD - FRAME, HEAD), depth(0.005, 0.01)), frame),
        (cuboid(between, (SILL, SILL + FRAME), depth(0.005, 0.01)), frame),
        (cuboid((c - 0.02, c + 0.02), (SILL + FRAME, HEAD - FRAME), depth(0.01, 0.005)), frame),
        (cuboid((a, b), (SILL + 0.01, HEAD - 0.01), (mid - 0.01, mid + 0.01)), glass),
        (cuboid((a - 0.05, b + 0.05), (SILL - 0.03, SILL), (inner, inner + spot.inward * LEDGE)), frame),
    ]
}
