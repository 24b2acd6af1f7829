//! Pieces of furniture, built in a local frame: footprint from the origin, back at z = 0, front to +z.

use super::*;

pub(super) type Part = (Shape, Rgba);

#[derive(Clone, Debug)]
pub(super) struct Piece {
    pub(super) category: Category,
    /// Where its front points.
    pub(super) facing: Turn,
    pub(super) parts: Vec<Part>,
    /// Footprint (x, z).
    pub(super) rect: Rect,
}

impl Piece {
    pub(super) fn new(category: Category, parts: Vec<Part>) -> Piece {
        let rect = parts_rect(&parts);
        Piece { category, facing: Turn::SOUTH, parts, rect }
    }

    /// Turned about the origin, then moved by `offset`.
    pub(super) fn turned(&self, turn: Turn, offset: Vec3) -> Piece {
        let parts: Vec<Part> = self.parts.iter().map(|(s, c)| (s.turned(turn, offset), *c)).collect();
        let rect = parts_rect(&parts);
        Piece { category: self.category, facing: turn.then(self.facing), parts, rect }
    }
}

pub(super) fn parts_rect(parts: &[Part]) -> Rect {
    parts.iter().fold(Rect::EMPTY, |r, (s, _)| {
        let (lo, hi) = s.bounds();
        r.union(&Rect { min: Vec2::new(lo.x, lo.z), max: Vec2::new(hi.x, hi.z) })
    })
}

pub(super) fn union_rect(pieces: &[Piece]) -> Rect {
    pieces.iter().fold(Rect::EMPTY, |r, p| r.union(&p.rect))
}

/// `template` turned by `turn`, its footprint's minimum corner moved to `at`.
pub(super) fn place(template: &[Piece], turn: Turn, at: Vec2) -> Vec<Piece> {
    let turned: Vec<Piece> = template.iter().map(|p| p.turned(turn, Vec3::ZERO)).collect();
    let min = union_rect(&turned).min;
    let shift = Vec3::new(at.x - min.x, 0.0, at.y - min.y);
    turned.iter().map(|p| p.turned(Turn::SOUTH, shift)).collect()
}

pub(super) fn corners(w: f32, d: f32, inset: f32) -> [(f32, f32); 4] {
    [(inset, inset), (w - inset, inset), (inset, d - inset), (w - inset, d - inset)]
}

/// Sofa or armchair: `[width, depth, seat top]`, `[backrest top, armrest top, armrest width]`.
pub(super) fn upholstered(
    category: Category,
    [w, d, seat]: [f32; 3],
    [back, arm, arm_w]: [f32; 3],
    fabric: Rgba,
    legs: Rgba,
) -> Piece {
    pub(super) const LEG: f32 = 0.08;
    pub(super) const FRAME: f32 = 0.28;
    pub(super) const BACK: f32 = 0.2;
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
pub(super) fn chair(rng: &mut ChaCha8Rng, s: &Style) -> Piece {
    let (w, d) = (uniform(rng, 0.42, 0.46), uniform(rng, 0.42, 0.46));
    let (seat, back) = (uniform(rng, 0.44, 0.47), uniform(rng, 0.84, 0.9));
    let legs = Legs { size: 0.035, inset: 0.0, color: s.wood };
    let mut parts = legs_and_top(w, d, seat, 0.04, s.chair_seat, legs);
    parts.push((Shape::cuboid(Vec3::new(0.0, seat, 0.0), Vec3::new(w, back, 0.03)), s.wood));
    Piece::new(Category::Chair, parts)
}

/// Table or desk: a 4 cm top on four square legs; `l` along x, `d` along z.
pub(super) fn legged_top(category: Category, l: f32, d: f32, top: f32, top_color: Rgba, leg_color: Rgba) -> Piece {
    Piece::new(category, legs_and_top(l, d, top, 0.04, top_color, Legs { size: 0.06, inset: 0.04, color: leg_color }))
}

/// Square legs at the corners of an `l` x `d` footprint, inset from its edges.
pub(super) struct Legs {
    pub(super) size: f32,
    pub(super) inset: f32,
    pub(super) color: Rgba,
}

/// A slab `thickness` thick whose top is at `top`, on four legs reaching the floor.
pub(super) fn legs_and_top(l: f32, d: f32, top: f32, thickness: f32, top_color: Rgba, legs: Legs) -> Vec<Part> {
    let leg = legs.size;
    let mut parts: Vec<Part> = corners(l - leg, d - leg, legs.inset)
        .iter()
        .map(|&(x, z)| (Shape::cuboid(Vec3::new(x, 0.0, z), Vec3::new(x + leg, top - thickness, z + leg)), legs.color))
        .collect();
    parts.push((Shape::cuboid(Vec3::new(0.0, top - thickness, 0.0), Vec3::new(l, top, d)), top_color));
    parts
}

pub(super) fn bed(rng: &mut ChaCha8Rng, s: &Style) -> Piece {
    let (w, l) = (uniform(rng, 1.4, 1.6), uniform(rng, 2.0, 2.1));
    let (mattress, head) = (uniform(rng, 0.53, 0.57), uniform(rng, 1.0, 1.1));
    pub(super) const HEAD: f32 = 0.06;
    pub(super) const LEG: f32 = 0.12;
    pub(super) const FRAME: f32 = 0.32;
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
pub(super) fn shelf(w: f32, d: f32, h: f32, color: Rgba) -> Piece {
    pub(super) const T: f32 = 0.025;
    pub(super) const BACK: f32 = 0.01;
    pub(super) const PLINTH: f32 = 0.08;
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
pub(super) fn lamp(h: f32, shade_r: f32, shade: Rgba, metal: Rgba) -> Piece {
    pub(super) const BASE_R: f32 = 0.16;
    pub(super) const SHADE_H: f32 = 0.32;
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
pub(super) fn stool(top: f32, r: f32, seat: Rgba, metal: Rgba) -> Piece {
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
