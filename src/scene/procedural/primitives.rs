//! Primitives: quarter turns, boxes and cylinders as meshes, rectangles.

use super::*;

/// Quarter turns about +Y; `Turn::SOUTH` (0) is the local frame, where fronts face +z.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Turn(pub(super) u8);

impl Turn {
    pub(super) const SOUTH: Turn = Turn(0);
    pub(super) const EAST: Turn = Turn(1);
    pub(super) const NORTH: Turn = Turn(2);
    pub(super) const WEST: Turn = Turn(3);

    pub(super) fn then(self, o: Turn) -> Turn {
        Turn((self.0 + o.0) % 4)
    }

    /// Exact rotation (no trigonometry, so horizontal faces stay exactly horizontal).
    pub(super) fn apply(self, v: Vec3) -> Vec3 {
        match self.0 {
            0 => v,
            1 => Vec3::new(v.z, v.y, -v.x),
            2 => Vec3::new(-v.x, v.y, -v.z),
            _ => Vec3::new(-v.z, v.y, v.x),
        }
    }

    /// A local footprint of `size` (x, z) once turned.
    pub(super) fn footprint(self, size: Vec2) -> Vec2 {
        if self.0.is_multiple_of(2) { size } else { Vec2::new(size.y, size.x) }
    }
}

#[derive(Clone, Copy, Debug)]
pub(super) enum Shape {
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
    pub(super) fn cuboid(min: Vec3, max: Vec3) -> Shape {
        Shape::Cuboid { min: min.min(max), max: min.max(max) }
    }

    pub(super) fn cylinder(base: Vec3, radius: f32, height: f32, segments: u32) -> Shape {
        Shape::Cylinder { base, radius, height, segments }
    }

    pub(super) fn turned(self, turn: Turn, offset: Vec3) -> Shape {
        match self {
            Shape::Cuboid { min, max } => Shape::cuboid(turn.apply(min) + offset, turn.apply(max) + offset),
            Shape::Cylinder { base, radius, height, segments } => {
                Shape::Cylinder { base: turn.apply(base) + offset, radius, height, segments }
            }
        }
    }

    pub(super) fn bounds(&self) -> (Vec3, Vec3) {
        match *self {
            Shape::Cuboid { min, max } => (min, max),
            Shape::Cylinder { base, radius, height, .. } => {
                (base - Vec3::new(radius, 0.0, radius), base + Vec3::new(radius, height, radius))
            }
        }
    }

    /// Append the closed surface: flat-shaded faces, outward normals, counter-clockwise seen from outside.
    pub(super) fn append_to(&self, mesh: &mut Mesh) {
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
pub(super) struct Rect {
    pub(super) min: Vec2,
    pub(super) max: Vec2,
}

impl Rect {
    pub(super) const EMPTY: Rect = Rect { min: Vec2::splat(f32::INFINITY), max: Vec2::splat(f32::NEG_INFINITY) };

    pub(super) fn new(x0: f32, z0: f32, x1: f32, z1: f32) -> Rect {
        Rect { min: Vec2::new(x0.min(x1), z0.min(z1)), max: Vec2::new(x0.max(x1), z0.max(z1)) }
    }

    pub(super) fn grow(self, m: f32) -> Rect {
        Rect { min: self.min - m, max: self.max + m }
    }

    pub(super) fn union(&self, o: &Rect) -> Rect {
        Rect { min: self.min.min(o.min), max: self.max.max(o.max) }
    }

    pub(super) fn size(&self) -> Vec2 {
        self.max - self.min
    }

    pub(super) fn center(&self) -> Vec2 {
        (self.min + self.max) * 0.5
    }

    /// Interiors overlap (touching does not count).
    pub(super) fn overlaps(&self, o: &Rect) -> bool {
        self.min.cmplt(o.max).all() && o.min.cmplt(self.max).all()
    }

    pub(super) fn contains(&self, p: Vec2) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    pub(super) fn contains_rect(&self, o: &Rect) -> bool {
        o.min.cmpge(self.min).all() && o.max.cmple(self.max).all()
    }

    pub(super) fn distance(&self, p: Vec2) -> f32 {
        (self.min - p).max(p - self.max).max(Vec2::ZERO).length()
    }
}

pub(super) fn uniform(rng: &mut ChaCha8Rng, lo: f32, hi: f32) -> f32 {
    if hi > lo { rng.random_range(lo..=hi) } else { lo }
}
