//! Furnishing: which pieces each room holds and where they may stand.

use super::*;

#[derive(Clone, Copy, Debug)]
pub(super) enum Item {
    Sofa,
    Dining,
    Armchair,
    Shelf,
    Lamp,
    Stool,
    Bed,
    DeskSet,
}

pub(super) fn items(kind: RoomKind) -> &'static [Item] {
    // Largest first: they are the hardest to fit.
    match kind {
        RoomKind::Living => &[Item::Sofa, Item::Dining, Item::Armchair, Item::Shelf, Item::Lamp, Item::Stool],
        RoomKind::Bed => &[Item::Bed, Item::DeskSet, Item::Shelf, Item::Lamp],
    }
}

/// Place every room's items; `None` as soon as one does not fit when `strict`, else skip it.
pub(super) fn furnish(plan: &Plan, style: &Style, rng: &mut ChaCha8Rng, strict: bool) -> Option<Vec<Piece>> {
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

pub(super) fn template(item: Item, s: &Style, rng: &mut ChaCha8Rng) -> Vec<Piece> {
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
pub(super) fn candidate(
    item: Item,
    size: Vec2,
    room: &Rect,
    here: &[Piece],
    rng: &mut ChaCha8Rng,
) -> Option<(Turn, Vec2)> {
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
pub(super) fn against_wall(size: Vec2, room: &Rect, rng: &mut ChaCha8Rng) -> Option<(Turn, Vec2)> {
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
pub(super) fn beside(anchor: &Rect, facing: Turn, foot: Vec2, gap: f32, right: bool) -> Vec2 {
    if facing.0.is_multiple_of(2) {
        let z = if facing == Turn::SOUTH { anchor.min.y } else { anchor.max.y - foot.y };
        Vec2::new(if right { anchor.max.x + gap } else { anchor.min.x - gap - foot.x }, z)
    } else {
        let x = if facing == Turn::EAST { anchor.min.x } else { anchor.max.x - foot.x };
        Vec2::new(x, if right { anchor.max.y + gap } else { anchor.min.y - gap - foot.y })
    }
}

/// Inside the room, clear of doors, leaves and the pieces already placed.
pub(super) fn fits(plan: &Plan, room: &Rect, placed: &[Piece], new: &[Piece]) -> bool {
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
pub(super) fn reachable(plan: &Plan, pieces: &[Piece]) -> bool {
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
pub(super) fn approach_sides(category: Category) -> &'static [u8] {
    match category {
        Category::Sofa | Category::Armchair | Category::Shelf => &[0],
        Category::Bed => &[0, 1, 3],
        Category::Chair | Category::Stool => &[0, 1, 2, 3],
        _ => &[],
    }
}

/// Where the walking disc stands to use side `dir` of `r`: just beyond its own clearance, 10 cm deep.
pub(super) fn approach_strip(r: &Rect, dir: Turn) -> Rect {
    let (near, far) = (CLEARANCE, CLEARANCE + 0.1);
    match dir.0 {
        0 => Rect::new(r.min.x, r.max.y + near, r.max.x, r.max.y + far),
        1 => Rect::new(r.max.x + near, r.min.y, r.max.x + far, r.max.y),
        2 => Rect::new(r.min.x, r.min.y - far, r.max.x, r.min.y - near),
        _ => Rect::new(r.min.x - far, r.min.y, r.min.x - near, r.max.y),
    }
}
