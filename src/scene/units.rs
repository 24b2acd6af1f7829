//! Unit and up-axis assumption of an imported file, detected by a stated heuristic, overridable.
//!
//! glTF says Y up and metres, but real files are often Z up, in centimetres, or at 2-5x scale (the CC0
//! Quaternius furniture is about 2x). The heuristic, in order:
//! 1. **Up axis**: Y (the glTF convention) unless the faces at the bottom of the scene (within 5% of
//!    its extent) facing +Z have more area (x1.2) than those at the bottom facing +Y: a floor shows
//!    which way is up. Loose furniture without a floor keeps Y.
//! 2. **Scale**: a reference size in the file is compared with the real-world value: the tallest
//!    door-named object should be 2.05 m; else a room with floor and wall names should be ~2.6 m
//!    tall; else named furniture should have its typical size (a chair 0.9 m tall, a sofa 0.85 m, a
//!    table 0.75 m, ..., a bed 2.05 m long; the median ratio counts); else a room by shape (a floor
//!    under 45 % of its box's footprint, 0.25-1.5 times as tall as it is wide) should be ~2.6 m tall;
//!    else the median object height should be ~0.8 m. The ratio snaps to the nearest common unit (1,
//!    1/2 .. 1/5, 0.01 cm, 0.001 mm, 0.0254 in, 0.3048 ft) and is left at 1 when the file
//!    is already plausible (ratio within 0.6-1.6).

use glam::{Mat4, Vec2, Vec3};

use super::Aabb;
use super::surfaces::Rect;
use serde::Serialize;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum UpAxis {
    Y,
    Z,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// No fix needed (generated scenes).
    Native,
    /// Chosen by the heuristic.
    Detected,
    /// Chosen by the user (UI or `--up` / `--scale`).
    User,
}

/// How raw file coordinates become the Y-up metre frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrameFix {
    pub up: UpAxis,
    /// Metres per file unit.
    pub scale: f32,
    pub source: Source,
    /// One sentence saying why (shown in the UI and the CLI).
    pub reason: String,
}

impl FrameFix {
    pub fn identity() -> FrameFix {
        FrameFix { up: UpAxis::Y, scale: 1.0, source: Source::Native, reason: "generated in metres, Y up".into() }
    }

    pub fn user(up: UpAxis, scale: f32) -> FrameFix {
        FrameFix { up, scale, source: Source::User, reason: "set by the user".into() }
    }

    /// Raw file coordinates -> scene frame.
    pub fn matrix(&self) -> Mat4 {
        let rot = match self.up {
            UpAxis::Y => Mat4::IDENTITY,
            // Z up -> Y up: (x, y, z) -> (x, z, -y), a right-handed rotation of -90 degrees about X.
            UpAxis::Z => Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2),
        };
        Mat4::from_scale(Vec3::splat(self.scale)) * rot
    }
}

/// Raw geometry the heuristic looks at: per object its name and triangles in file units.
pub struct RawObject<'a> {
    pub name: &'a str,
    pub triangles: &'a [[Vec3; 3]],
}

const UNITS: &[(f32, &str)] = &[
    (1.0, "metres"),
    (0.5, "2x scale"),
    (1.0 / 3.0, "3x scale"),
    (0.25, "4x scale"),
    (0.2, "5x scale"),
    (0.01, "centimetres"),
    (0.001, "millimetres"),
    (0.0254, "inches"),
    (0.3048, "feet"),
];

/// Detect the up axis, then the scale, of raw geometry.
pub fn detect(objects: &[RawObject<'_>]) -> FrameFix {
    let up = detect_up(objects);
    let fix = FrameFix { up, scale: 1.0, source: Source::Detected, reason: String::new() };
    let to_y_up = fix.matrix();
    let extents: Vec<Extent<'_>> = objects
        .iter()
        .filter(|o| !o.triangles.is_empty())
        .map(|o| {
            let b = Aabb::from_points(o.triangles.iter().flatten().map(|p| to_y_up.transform_point3(*p)));
            let s = b.size();
            Extent { name: o.name, lo: b.min.y, hi: b.max.y, long: s.x.max(s.z) }
        })
        .collect();
    let (measured, target, what) = reference_height(&extents, looks_like_a_room(objects, up));
    let ratio = if measured > 1e-6 { target / measured } else { 1.0 };
    let (scale, unit) = if (0.6..=1.6).contains(&ratio) {
        (1.0, "metres")
    } else {
        UNITS
            .iter()
            .copied()
            .min_by(|a, b| (a.0 / ratio).ln().abs().total_cmp(&(b.0 / ratio).ln().abs()))
            .unwrap_or((1.0, "metres"))
    };
    let up_text = match up {
        UpAxis::Y => "Y up (glTF convention)",
        UpAxis::Z => "Z up (a large floor faces +Z)",
    };
    FrameFix {
        up,
        scale,
        source: Source::Detected,
        reason: format!(
            "{up_text}; {what} measures {measured:.2} file units, expected ~{target:.2} m: assuming {unit} (x{scale:.4})"
        ),
    }
}

fn detect_up(objects: &[RawObject<'_>]) -> UpAxis {
    // Rooms are wider than tall, so the floor out-areas a wall standing at the bottom of another axis.
    let (y_area, z_area) = (bottom_facing_area(objects, 1), bottom_facing_area(objects, 2));
    if z_area > 1.2 * y_area { UpAxis::Z } else { UpAxis::Y }
}

/// (lowest, highest) raw coordinate along `axis`.
fn span(objects: &[RawObject<'_>], axis: usize) -> (f32, f32) {
    objects
        .iter()
        .flat_map(|o| o.triangles.iter().flatten())
        .fold((f32::MAX, f32::MIN), |(lo, hi), p| (lo.min(p[axis]), hi.max(p[axis])))
}

/// Area of faces facing +axis within 5% of the extent above the lowest vertex: wide enough that a
/// 0.1 m floor slab under a 2.7 m room still shows its top.
fn bottom_facing_area(objects: &[RawObject<'_>], axis: usize) -> f32 {
    let (lo, hi) = span(objects, axis);
    let band = 0.05 * (hi - lo).max(1e-6);
    objects
        .iter()
        .flat_map(|o| o.triangles.iter())
        .filter(|t| t.iter().all(|p| p[axis] - lo <= band))
        .filter_map(|t| {
            let n = (t[1] - t[0]).cross(t[2] - t[0]);
            let len = n.length();
            (n[axis] / len.max(1e-12) > 0.9).then_some(0.5 * len)
        })
        .sum::<f32>()
}

/// Whether the geometry is a room by its shape, names aside: a floor over 45 % of the smallest turned
/// rectangle around everything (a scan's floor has holes where furniture stands on it), and as tall as
/// a quarter to 1.5 times its shorter side (walls, or tall furniture at least; a rug with a few low
/// pieces on it is not, nor a lone tall piece standing on its base).
fn looks_like_a_room(objects: &[RawObject<'_>], up: UpAxis) -> bool {
    let (up_axis, others) = match up {
        UpAxis::Y => (1, [0, 2]),
        UpAxis::Z => (2, [0, 1]),
    };
    let plan: Vec<Vec2> = objects
        .iter()
        .flat_map(|o| o.triangles.iter().flatten())
        .map(|p| Vec2::new(p[others[0]], p[others[1]]))
        .collect();
    let size = Rect::enclosing(&plan, 0.0).size;
    let (lo, hi) = span(objects, up_axis);
    let h = (hi - lo).max(0.0) / size.y.max(1e-9);
    let footprint = size.x * size.y;
    footprint > 0.0 && bottom_facing_area(objects, up_axis) >= 0.45 * footprint && (0.25..=1.5).contains(&h)
}

/// Typical real height of a named piece of furniture, metres.
fn typical_height(c: super::Category) -> Option<f32> {
    use super::Category::*;
    match c {
        Door => Some(2.05),
        Chair | Armchair => Some(0.9),
        Sofa => Some(0.85),
        Table | Desk => Some(0.75),
        Stool => Some(0.65),
        Shelf => Some(1.8),
        Lamp => Some(1.5),
        Bed | Floor | Wall | Window | Other => None,
    }
}

/// One object's vertical span and longest horizontal side, in file units (Y up).
struct Extent<'a> {
    name: &'a str,
    lo: f32,
    hi: f32,
    long: f32,
}

/// (measured length in file units, expected metres, what was measured).
fn reference_height(objects: &[Extent<'_>], room: bool) -> (f32, f32, &'static str) {
    use super::Category;
    let named = |c: Category| objects.iter().filter(move |o| Category::from_name(o.name) == Some(c));
    let door = named(Category::Door).map(|o| o.hi - o.lo).fold(0.0f32, f32::max);
    if door > 0.0 {
        return (door, 2.05, "the tallest door");
    }
    let span = || {
        let lo = objects.iter().map(|o| o.lo).fold(f32::MAX, f32::min);
        objects.iter().map(|o| o.hi).fold(f32::MIN, f32::max) - lo
    };
    if objects.iter().any(|o| matches!(Category::from_name(o.name), Some(Category::Wall | Category::Floor))) {
        return (span(), 2.6, "the room height");
    }
    // Named furniture: the median ratio of typical to measured sizes, expressed as one length. A bed
    // is measured by its length (about 2 m, single or king, bunk or not): its height runs from a
    // low frame to a tall headboard.
    let mut ratios: Vec<f32> = objects
        .iter()
        .filter_map(|o| {
            let c = Category::from_name(o.name)?;
            let (typical, measured) =
                if c == Category::Bed { (2.05, o.long) } else { (typical_height(c)?, o.hi - o.lo) };
            (measured > 1e-6).then(|| typical / measured)
        })
        .collect();
    if !ratios.is_empty() {
        ratios.sort_by(f32::total_cmp);
        return (1.0, ratios[ratios.len() / 2], "named furniture (typical sizes) per file unit");
    }
    if room {
        return (span(), 2.6, "the room height (a floor under it, by shape)");
    }
    let mut h: Vec<f32> = objects.iter().map(|o| o.hi - o.lo).collect();
    h.sort_by(f32::total_cmp);
    (h.get(h.len() / 2).copied().unwrap_or(0.0), 0.8, "the median object height")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn boxed(size: Vec3) -> Vec<[Vec3; 3]> {
        // Two triangles per face are enough for heights; a floor-sized bottom face for up detection.
        let (x, y, z) = (size.x, size.y, size.z);
        vec![
            [Vec3::ZERO, Vec3::new(0.0, 0.0, z), Vec3::new(x, 0.0, z)],
            [Vec3::ZERO, Vec3::new(x, 0.0, z), Vec3::new(x, 0.0, 0.0)],
            [Vec3::new(0.0, y, 0.0), Vec3::new(x, y, 0.0), Vec3::new(x, y, z)],
        ]
    }

    #[test]
    fn metres_stay_metres() {
        let t = boxed(Vec3::new(0.5, 0.8, 0.5));
        let fix = detect(&[RawObject { name: "chair", triangles: &t }]);
        assert_eq!(fix.scale, 1.0);
        assert_eq!(fix.up, UpAxis::Y);
    }

    #[test]
    fn twice_scale_furniture_and_centimetre_doors() {
        let t = boxed(Vec3::new(1.0, 1.7, 1.0));
        assert_eq!(detect(&[RawObject { name: "Couch", triangles: &t }]).scale, 0.5);
        let d = boxed(Vec3::new(90.0, 205.0, 4.0));
        assert_eq!(detect(&[RawObject { name: "Door_1", triangles: &d }]).scale, 0.01);
    }

    #[test]
    fn a_floor_lamp_is_furniture_not_the_room() {
        // A sofa and a floor lamp in centimetres, without walls: read as a room 2.6 m high, the lamp's
        // 150 units made them inches.
        let (sofa, lamp) = (boxed(Vec3::new(200.0, 85.0, 90.0)), boxed(Vec3::new(30.0, 150.0, 30.0)));
        let objects =
            [RawObject { name: "Sofa", triangles: &sofa }, RawObject { name: "Floor_Lamp", triangles: &lamp }];
        assert_eq!(detect(&objects).scale, 0.01);
    }

    #[test]
    fn a_bed_is_measured_by_its_length() {
        // A tall headboard does not make a real bed look twice its size, and a 2x bed is halved.
        let real = boxed(Vec3::new(1.6, 1.3, 2.1));
        assert_eq!(detect(&[RawObject { name: "Bed", triangles: &real }]).scale, 1.0);
        let twice = boxed(Vec3::new(2.0, 1.36, 3.94));
        assert_eq!(detect(&[RawObject { name: "Bed_Single", triangles: &twice }]).scale, 0.5);
    }

    #[test]
    fn z_up_floor_is_detected() {
        // A 5 x 4 floor facing +Z at z = 0 plus a wall going up in z.
        let floor = vec![
            [Vec3::ZERO, Vec3::new(5.0, 0.0, 0.0), Vec3::new(5.0, 4.0, 0.0)],
            [Vec3::ZERO, Vec3::new(5.0, 4.0, 0.0), Vec3::new(0.0, 4.0, 0.0)],
            [Vec3::ZERO, Vec3::new(0.0, 0.0, 2.6), Vec3::new(5.0, 0.0, 2.6)],
        ];
        let fix = detect(&[RawObject { name: "floor", triangles: &floor }]);
        assert_eq!(fix.up, UpAxis::Z);
        let up = fix.matrix().transform_vector3(Vec3::Z);
        assert!((up - Vec3::Y).length() < 1e-6);
    }
}
