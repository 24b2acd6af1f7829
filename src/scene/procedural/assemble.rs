//! Scene assembly: the plan and its pieces as named scene objects.

use super::*;

pub(super) fn build(spec: &RoomSpec, plan: &Plan, style: &Style, pieces: Vec<Piece>, windows: Vec<Vec<Part>>) -> Scene {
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
    for parts in windows {
        objects.push(object(name(Category::Window), Category::Window, &parts));
    }
    for piece in pieces {
        objects.push(object(name(piece.category), piece.category, &piece.parts));
    }
    Scene { name: format!("{}_{}", spec.layout.name(), spec.seed), objects, frame: FrameFix::identity() }
}

pub(super) fn prefix(category: Category) -> &'static str {
    match category {
        Category::Floor => "floor",
        Category::Wall => "wall",
        Category::Door => "door",
        Category::Window => "window",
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

/// Full-height segments between the openings, and a lintel above each and the wall under a window, as
/// separate closed boxes.
pub(super) fn wall_shapes(wall: &Wall) -> Vec<Shape> {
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
    cuts.sort_by(|a, b| a.span.0.total_cmp(&b.span.0));
    let mut shapes = Vec::new();
    let mut start = lo;
    for Opening { span: (a, b), sill, head } in cuts {
        if a > start {
            shapes.push(span(start, a, 0.0, WALL_HEIGHT));
        }
        if sill > 0.0 {
            shapes.push(span(a, b, 0.0, sill));
        }
        shapes.push(span(a, b, head, WALL_HEIGHT));
        start = b;
    }
    if hi > start {
        shapes.push(span(start, hi, 0.0, WALL_HEIGHT));
    }
    shapes
}

/// One object with one mesh per distinct colour.
pub(super) fn object(name: String, category: Category, parts: &[Part]) -> SceneObject {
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
