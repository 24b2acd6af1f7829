//! What each object's surfaces afford a body, from geometry alone; a name only confirms.
//!
//! [`surfaces::regions`] measures every upward-facing region of an object; the rules here turn those
//! measurements into kinds a body can use, in order (each names the furniture it keeps apart, as
//! measured on the Quaternius pack, `tests/affordance_corpus.rs`):
//! 1. **Floor**: within 5 cm of the floor and larger than 0.5 m² (carpets).
//! 2. **Lying** (a bed): 0.25-0.9 m up, at least 1.6 x 0.8 m and 1.2 m², filling 60 % of its
//!    rectangle, 40 cm free above, and *solid beneath*: no knee space under a thin top. The last rule
//!    keeps dining and coffee tables of bed size off the lying list.
//! 3. **Seat**: 0.3-0.75 m up, at least 25 cm across, filling half its rectangle (not a bathtub's rim),
//!    45 cm free above, with room for the legs beyond one edge, and either a backrest beyond another
//!    (chairs, sofas, toilets) or, without one, a small open top on legs (a stool: at most 50 cm
//!    across). Solid boxes without a back (night stands, drawers) and wide tops on legs (coffee
//!    tables) are not seats; a seat walled on both sides must be 45 cm wide (not a shelf's box).
//! 4. A **sofa's lying run**: a seat, or seats of one object at one height whose cushions join
//!    (within 20 cm), at least 1.6 x 0.45 m (a lying body, as for a bed); a sofa is lain on
//!    when a room has no bed.
//! 5. **Table**: 0.35-1.2 m up (a standing adult's elbow is about 1.1 m: higher tops, a mantel, a
//!    fridge, are reached, not leant on), at least 25 cm across and 0.1 m², filling half its
//!    rectangle. Hands touch it, or any top up to 1.3 m, or any piece but the room's floor and walls
//!    whose box a hand reaches ([`TOUCH_BAND`]: a lamp on a night stand, a shelf on the wall).
//!
//! 6. **A seat by its name**: an object named as a seat (a chair, a stool, an ottoman, a toilet) with no
//!    seat by rule 3 sits on its top that rule 5 calls a table, when that top is at seat height with
//!    45 cm free above: a lidded toilet without a tank, a cube ottoman (solid boxes with no back).
//!
//! A **bed** is an object whose mattress (rule 2) is half its footprint, has no seat, and is at most
//! 2.3 m long (a body's length and a little: a 3.5 m lounge with one flat cushion run is a sofa).

use glam::{Vec2, Vec3};
use serde::Serialize;

use super::surfaces::{self, Edge, Rect, Region};

/// Rule 5's highest table top above the floor.
const TABLE_TOP_MAX: f32 = 1.2;
/// The longest mattress a bed has.
const MATTRESS_LONGEST: f32 = 2.3;
use super::{Aabb, Category, SceneObject, accel::SceneBvh};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Affordance {
    Sit,
    Lie,
    StandOn,
    Touch,
    Obstacle,
}

impl Affordance {
    pub fn label(self) -> &'static str {
        match self {
            Affordance::Sit => "sit",
            Affordance::Lie => "lie",
            Affordance::StandOn => "stand-on",
            Affordance::Touch => "touch",
            Affordance::Obstacle => "obstacle",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SurfaceKind {
    /// Floor-level: people stand on it.
    Floor,
    /// Sat on: see rule 3 of the module.
    Seat,
    /// Lain on: a bed's mattress (rule 2) or a sofa's run of cushions (rule 4).
    Lying,
    /// Hands rest or reach there (rule 5).
    Table,
    Other,
}

#[derive(Clone, Debug, Serialize)]
pub struct SupportSurface {
    pub kind: SurfaceKind,
    /// Which rule gave the kind, in words (shown when the user inspects an object).
    pub why: String,
    /// World height (y) of the surface, metres.
    pub height: f32,
    /// Height above the floor.
    pub height_above_floor: f32,
    /// Centre of the surface's rectangle (x, y = height, z).
    pub center: Vec3,
    /// The smallest rectangle around it, turned with the object.
    pub rect: Rect,
    pub area: f32,
    /// Median free space above the surface (capped at 2.5 m).
    pub free_above: f32,
    /// The way a body sitting on it faces (unit x, z): away from the backrest, over the edge with room
    /// for the legs. `None` for a seat without a backrest (a stool may be sat on facing any way) and for
    /// the other kinds; a sofa's lying run has its cushions' front when they share one.
    pub front: Option<Vec2>,
}

#[derive(Clone, Debug, Serialize)]
pub struct ObjectInfo {
    pub name: String,
    pub category: Category,
    /// Where the category came from: "name", "shape" or "user".
    pub category_source: &'static str,
    pub bounds: Aabb,
    pub size: Vec3,
    pub affordances: Vec<Affordance>,
    pub surfaces: Vec<SupportSurface>,
}

impl SupportSurface {
    /// Whether the point's (x, z) lies over the surface's rectangle grown by `margin`.
    pub fn covers(&self, p: Vec3, margin: f32) -> bool {
        self.rect.contains(Vec2::new(p.x, p.z), margin)
    }
}

impl ObjectInfo {
    /// Distance from `p` to the object's bounding box (0 inside).
    pub fn box_distance(&self, p: Vec3) -> f32 {
        (self.bounds.min - p).max(p - self.bounds.max).max(Vec3::ZERO).length()
    }

    /// The way (unit x, z) from `p` to the nearest point of the object's box seen from above; `None`
    /// over the box (standing on a carpet faces nowhere in particular).
    pub fn toward(&self, p: Vec3) -> Option<Vec2> {
        let nearest =
            Vec2::new(p.x.clamp(self.bounds.min.x, self.bounds.max.x), p.z.clamp(self.bounds.min.z, self.bounds.max.z));
        (nearest - Vec2::new(p.x, p.z)).try_normalize()
    }
}

/// Whether a person would sit on `s` of `o` as on a seat: a seat-kind surface, or a sofa's long
/// cushion (a lying surface at seat height); never a bed's, whose edge is only a seat when there is
/// nothing else.
pub fn is_seat(o: &ObjectInfo, s: &SupportSurface) -> bool {
    o.category != Category::Bed
        && (s.kind == SurfaceKind::Seat
            || (s.kind == SurfaceKind::Lying && (0.3..=0.7).contains(&s.height_above_floor)))
}

pub fn analyse_object(object: &SceneObject, scene_bvh: &SceneBvh, floor: f32) -> ObjectInfo {
    let bounds = object.bounds();
    let tris: Vec<[Vec3; 3]> = object.meshes.iter().flat_map(|m| m.triangles()).collect();
    let own = SceneBvh::from_triangles(&tris, &vec![0; tris.len()]);
    let (regions, footprint) = surfaces::regions(&own, scene_bvh, bounds, floor);
    let mut surfaces = classify(&regions, floor);
    if matches!(object.name_category, Some(Category::Chair | Category::Armchair | Category::Stool)) {
        seats_by_name(&regions, &mut surfaces, floor);
    }
    let (category, category_source) = match object.name_category {
        Some(c) => (c, "name"),
        None => (category_from_shape(&surfaces, bounds, floor, footprint), "shape"),
    };
    ObjectInfo {
        name: object.name.clone(),
        category,
        category_source,
        bounds,
        size: bounds.size(),
        affordances: affordances_of(&surfaces, bounds, floor, category),
        surfaces,
    }
}

/// Lowest and highest a hand touches, over the floor (m): crouched to a low plant, and an arm raised
/// to a shelf on the wall (a standing adult's fingertips reach about 2.1 m).
const TOUCH_BAND: std::ops::RangeInclusive<f32> = 0.35..=1.9;

/// The affordances that an object's surfaces (and its box and `category`) give it.
pub fn affordances_of(surfaces: &[SupportSurface], bounds: Aabb, floor: f32, category: Category) -> Vec<Affordance> {
    let kinds = |k: SurfaceKind| surfaces.iter().any(|s| s.kind == k);
    let mut out = Vec::new();
    // A bed's edge and a sofa's run are seats too.
    let seat_high = |s: &SupportSurface| (0.3..=0.7).contains(&s.height_above_floor);
    if surfaces.iter().any(|s| s.kind == SurfaceKind::Seat || (s.kind == SurfaceKind::Lying && seat_high(s))) {
        out.push(Affordance::Sit);
    }
    if kinds(SurfaceKind::Lying) {
        out.push(Affordance::Lie);
    }
    if kinds(SurfaceKind::Floor) {
        out.push(Affordance::StandOn);
    }
    // Hands touch a table top, or the top of a sofa's back and arms; and any piece (not the room's
    // floor or walls) within a hand's reach of the floor, whatever its top: a lamp on a night stand,
    // a shelf on the wall, a window.
    let at_hand = |s: &SupportSurface| s.kind != SurfaceKind::Floor && (0.35..=1.3).contains(&s.height_above_floor);
    let room_part = matches!(category, Category::Floor | Category::Wall);
    let in_reach = bounds.min.y - floor <= *TOUCH_BAND.end() && bounds.max.y - floor >= *TOUCH_BAND.start();
    if kinds(SurfaceKind::Table)
        || surfaces.iter().any(|s| at_hand(s) && s.area >= 0.1 && s.kind == SurfaceKind::Other)
        || (in_reach && !room_part)
    {
        out.push(Affordance::Touch);
    }
    let is_floor = kinds(SurfaceKind::Floor) && bounds.max.y - floor < 0.1;
    if !is_floor && bounds.max.y > floor + 0.1 && bounds.min.y < floor + 1.8 {
        out.push(Affordance::Obstacle);
    }
    out
}

fn surface(r: &Region, floor: f32, kind: SurfaceKind, why: String) -> SupportSurface {
    let front = if kind == SurfaceKind::Seat { seat_front(r) } else { None };
    SupportSurface {
        kind,
        why,
        height: r.height,
        height_above_floor: r.height - floor,
        center: Vec3::new(r.rect.center.x, r.height, r.rect.center.y),
        rect: r.rect,
        area: r.area,
        free_above: r.free_above,
        front,
    }
}

/// The outward normal (x, z) of edge `i` of `rect`, in [`Region::edges`]' order: +axis, -axis, +across,
/// -across.
fn edge_normal(rect: &Rect, i: usize) -> Vec2 {
    let n = if i < 2 { rect.axis } else { rect.across() };
    if i.is_multiple_of(2) { n } else { -n }
}

/// The edge of `r` a backrest rises beyond, with room for the legs beyond the opposite edge.
fn backrest(r: &Region) -> Option<usize> {
    (0..4).find(|&i| r.edges[i] == Edge::Raised && r.edges[i ^ 1] == Edge::Free)
}

/// The way a body sat on `r` faces: away from its backrest.
fn seat_front(r: &Region) -> Option<Vec2> {
    backrest(r).map(|b| -edge_normal(&r.rect, b))
}

/// The front the seats of a sofa's run share (within 30 degrees of their mean), if every one has one.
fn shared_front(fronts: &[Option<Vec2>]) -> Option<Vec2> {
    let all: Option<Vec<Vec2>> = fronts.iter().copied().collect();
    let mean = all.as_ref()?.iter().sum::<Vec2>().try_normalize()?;
    all?.iter().all(|f| f.dot(mean) >= 30f32.to_radians().cos()).then_some(mean)
}

/// Rules 1-5 of the module over one object's regions.
fn classify(regions: &[Region], floor: f32) -> Vec<SupportSurface> {
    let mut out: Vec<SupportSurface> = regions
        .iter()
        .map(|r| {
            let (kind, why) = kind_of(r, r.height - floor);
            surface(r, floor, kind, why)
        })
        .collect();
    // Rule 4: a sofa's cushions joined into a run a body can lie along.
    let seats: Vec<&Region> =
        regions.iter().zip(&out).filter(|(_, s)| s.kind == SurfaceKind::Seat).map(|(r, _)| r).collect();
    for run in surfaces::runs(&seats, 0.2) {
        let cells: Vec<Vec2> = run.iter().flat_map(|&i| seats[i].cells.iter().copied()).collect();
        let rect = Rect::enclosing(&cells, surfaces::RASTER);
        let height = run.iter().map(|&i| seats[i].height).sum::<f32>() / run.len() as f32;
        if rect.size.x >= 1.6 && rect.size.y >= 0.45 {
            let area = run.iter().map(|&i| seats[i].area).sum();
            let free_above = run.iter().map(|&i| seats[i].free_above).fold(f32::MAX, f32::min);
            let merged =
                Region { height, rect, area, fill: 1.0, free_above, open_beneath: 0.0, edges: [Edge::Level; 4], cells };
            let why = format!("{} seat(s) make a {:.1} m run to lie along (rule 4)", run.len(), rect.size.x);
            let mut lying = surface(&merged, floor, SurfaceKind::Lying, why);
            lying.front = shared_front(&run.iter().map(|&i| seat_front(seats[i])).collect::<Vec<_>>());
            out.push(lying);
        }
    }
    out
}

/// Rule 6 over the surfaces `classify` made of `regions` (one per region, in order).
fn seats_by_name(regions: &[Region], surfaces: &mut [SupportSurface], floor: f32) {
    if surfaces.iter().any(|s| s.kind == SurfaceKind::Seat) {
        return;
    }
    for (r, s) in regions.iter().zip(surfaces.iter_mut()) {
        let above = r.height - floor;
        if s.kind == SurfaceKind::Table && (0.3..=0.75).contains(&above) && r.free_above >= 0.45 {
            let why = format!(
                "{:.2} x {:.2} m at {above:.2} m: a top at seat height of an object named a seat (rule 6)",
                r.rect.size.x, r.rect.size.y
            );
            *s = surface(r, floor, SurfaceKind::Seat, why);
        }
    }
}

fn kind_of(r: &Region, above: f32) -> (SurfaceKind, String) {
    let (long, short) = (r.rect.size.x, r.rect.size.y);
    let dims = format!("{long:.2} x {short:.2} m at {above:.2} m");
    if above < 0.05 && r.area > 0.5 {
        return (SurfaceKind::Floor, format!("{dims}: floor level (rule 1)"));
    }
    let solid = r.open_beneath < 0.5;
    if (0.25..=0.9).contains(&above)
        && long >= 1.6
        && short >= 0.8
        && r.area >= 1.2
        && r.fill >= 0.6
        && r.free_above >= 0.4
    {
        if solid {
            return (SurfaceKind::Lying, format!("{dims}, solid beneath: a mattress (rule 2)"));
        }
        return (SurfaceKind::Table, format!("{dims} with knee space beneath: a table, not a bed (rules 2, 5)"));
    }
    if let Some(why) = seat(r, above) {
        return (SurfaceKind::Seat, format!("{dims}: {why} (rule 3)"));
    }
    if (0.35..=TABLE_TOP_MAX).contains(&above) && short >= 0.25 && r.area >= 0.1 && r.fill >= 0.5 {
        return (SurfaceKind::Table, format!("{dims}: a top hands rest on (rule 5)"));
    }
    (SurfaceKind::Other, format!("{dims}: no rule fits"))
}

/// Rule 3: why `r` is a seat, or `None`.
fn seat(r: &Region, above: f32) -> Option<&'static str> {
    if !(0.3..=0.75).contains(&above) || r.rect.size.y < 0.25 || r.fill < 0.5 || r.free_above < 0.45 {
        return None;
    }
    let free = |i: usize| r.edges[i] == Edge::Free;
    if let Some(b) = backrest(r) {
        // The two sides beside the back, and the seat's width between them.
        let (s1, s2) = if b < 2 { (2, 3) } else { (0, 1) };
        let width = if b < 2 { r.rect.size.y } else { r.rect.size.x };
        if r.edges[s1] == Edge::Raised && r.edges[s2] == Edge::Raised && width < 0.45 {
            return None;
        }
        return Some("a backrest behind and room for the legs in front");
    }
    let legs_room = (0..4).any(free);
    (legs_room && r.open_beneath >= 0.5 && r.rect.size.x <= 0.5).then_some("a small open top on legs: a stool")
}

/// The category of an unnamed object from its surfaces; `footprint` is its area seen from above.
fn category_from_shape(surfaces: &[SupportSurface], b: Aabb, floor: f32, footprint: f32) -> Category {
    let size = b.size();
    let of = |k: SurfaceKind| surfaces.iter().filter(move |s| s.kind == k);
    let seats = of(SurfaceKind::Seat).count();
    let longest_seat = of(SurfaceKind::Seat).map(|s| s.rect.size.x).fold(0.0, f32::max);
    // A mattress is most of a bed seen from above; a sofa's run or chaise is a part of the sofa.
    let mattress = of(SurfaceKind::Lying)
        .any(|s| s.rect.size.y >= 0.8 && s.rect.size.x <= MATTRESS_LONGEST && s.area >= 0.5 * footprint);
    // Shelf boards: surfaces with room for books and another board close above (not a hearth's
    // covered floor).
    let boards = surfaces.iter().filter(|s| s.height_above_floor > 0.2 && (0.15..0.5).contains(&s.free_above)).count();
    if of(SurfaceKind::Floor).next().is_some() && b.max.y - floor < 0.1 {
        Category::Floor
    } else if mattress && seats == 0 {
        Category::Bed
    } else if of(SurfaceKind::Lying).next().is_some() || seats >= 2 || longest_seat >= 1.2 {
        Category::Sofa
    } else if seats == 1 {
        // A chair's back rises above its seat; a stool's top is its highest part.
        let backed = of(SurfaceKind::Seat).any(|s| b.max.y - s.height >= 0.15);
        if backed { Category::Chair } else { Category::Stool }
    } else if size.y > 1.2 && boards >= 2 {
        Category::Shelf
    } else if of(SurfaceKind::Table).next().is_some() {
        Category::Table
    } else if size.y > 1.8 && size.x.min(size.z) < 0.3 {
        Category::Wall
    } else {
        Category::Other
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use glam::Vec3;

    use super::*;
    use crate::scene::test_meshes::{boxed, closed_room};
    use crate::scene::units::FrameFix;
    use crate::scene::{Scene, analyse};

    /// A room with one solid box 0.5 x 0.6 m, 0.48 m high (a lidded toilet, a cube ottoman, a night
    /// stand) named `name`: what it affords.
    fn solid_box_named(name: &str) -> Vec<Affordance> {
        let mut objects: Vec<SceneObject> = closed_room([2.0, 2.0], 2.5)
            .into_iter()
            .enumerate()
            .map(|(i, m)| SceneObject { name: format!("shell_{i}"), name_category: None, meshes: vec![m] })
            .collect();
        let top = boxed(Vec3::new(-0.25, 0.0, -0.3), Vec3::new(0.25, 0.48, 0.3));
        objects.push(SceneObject { name: name.into(), name_category: Category::from_name(name), meshes: vec![top] });
        let scene = Arc::new(Scene { name: "t".into(), objects, frame: FrameFix::identity() });
        let a = analyse(scene, Default::default(), |_| {}, || false).unwrap();
        a.objects.iter().find(|o| o.name == name).unwrap().affordances.clone()
    }

    #[test]
    fn a_solid_box_at_seat_height_is_a_seat_only_when_its_name_says_so() {
        assert!(solid_box_named("toilet_1").contains(&Affordance::Sit));
        assert!(solid_box_named("Ottoman").contains(&Affordance::Sit));
        let stand = solid_box_named("nightstand_1");
        assert!(!stand.contains(&Affordance::Sit) && stand.contains(&Affordance::Touch), "{stand:?}");
    }
}
