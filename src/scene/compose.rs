//! Rooms furnished from a folder of furniture models (the Quaternius house-interior pack): a plan in
//! JSON names each piece's file, its object name, where its footprint centre stands and which way its
//! front faces; the room gets a floor and four walls. The plans live in `assets/rooms/`; the furniture
//! is read in place, so a composed room is built, never committed. Native only: it reads a folder.

use std::path::Path;

use glam::{Quat, Vec2, Vec3};
use serde::Deserialize;

use super::procedural::{Rgba, WALL_HEIGHT, shell};
use super::units::{FrameFix, UpAxis};
use super::{Aabb, Category, Scene, SceneError, SceneObject, import};

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoomPlan {
    pub name: String,
    /// Inner size (x, z), metres; the room spans -size/2 .. size/2.
    pub size: [f32; 2],
    /// Metres per file unit of the furniture models (the Quaternius pack is modelled at 2x).
    pub scale: f32,
    pub items: Vec<Item>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Item {
    /// File stem in the furniture folder (`Couch_Large1` for `Couch_Large1.glb`).
    pub model: String,
    /// Object name in the scene; programs refer to it, and its words give the category (`sofa_1`).
    pub name: String,
    /// Footprint centre (x, z), metres.
    pub at: [f32; 2],
    /// Degrees about +Y from the model's front (+Z) to the facing in the room: 90 faces +X.
    #[serde(default)]
    pub facing: f32,
    /// Height of the piece's base over the floor (m): a window's sill, a shelf on the wall.
    #[serde(default)]
    pub above: f32,
    /// Hung from the ceiling (the walls' top) instead: a ceiling light, a chandelier.
    #[serde(default)]
    pub hang: bool,
}

/// A piece at most this tall (m) lies flat on the floor, and others may stand on it: a rug.
const FLAT: f32 = 0.05;

/// Pieces may touch walls and each other by this much (rounded model corners), no more.
const OVERLAP_TOLERANCE: f32 = 0.03;

const FLOOR: Rgba = [0.40, 0.33, 0.26, 1.0];
const WALL: Rgba = [0.80, 0.79, 0.76, 1.0];

pub fn load_plan(path: &Path) -> Result<RoomPlan, SceneError> {
    let file = path.display().to_string();
    let text =
        std::fs::read_to_string(path).map_err(|e| SceneError::Io { file: file.clone(), reason: e.to_string() })?;
    RoomPlan::from_json(&text, &file)
}

impl RoomPlan {
    /// A plan from its JSON text; `file` names it in the error.
    pub fn from_json(text: &str, file: &str) -> Result<RoomPlan, SceneError> {
        serde_json::from_str(text)
            .map_err(|e| SceneError::Parse { file: file.to_string(), reason: format!("room plan: {e}") })
    }
}

/// The room of `plan` with its furniture read from `furniture` (a folder of `<model>.glb`).
pub fn compose(plan: &RoomPlan, furniture: &Path) -> Result<Scene, SceneError> {
    let invalid = |reason: String| SceneError::InvalidGeometry { file: plan.name.clone(), reason };
    if !(plan.scale.is_finite() && plan.scale > 0.0) || plan.size.iter().any(|s| !(s.is_finite() && *s > 0.5)) {
        return Err(invalid(format!(
            "scale {} and size {:?} must be positive (size above 0.5 m)",
            plan.scale, plan.size
        )));
    }
    let half = Vec2::from(plan.size) * 0.5;
    let mut objects = shell(Vec2::ZERO, half, FLOOR, WALL);
    let mut footprints: Vec<(&str, Aabb)> = Vec::new();
    for item in &plan.items {
        if objects.iter().any(|o| o.name == item.name) {
            return Err(invalid(format!("two pieces are called '{}'", item.name)));
        }
        let object = piece(item, &furniture.join(format!("{}.glb", item.model)), plan.scale)?;
        let b = object.bounds();
        let inside = b.min.x >= -half.x - OVERLAP_TOLERANCE
            && b.max.x <= half.x + OVERLAP_TOLERANCE
            && b.min.z >= -half.y - OVERLAP_TOLERANCE
            && b.max.z <= half.y + OVERLAP_TOLERANCE;
        if !inside {
            return Err(invalid(format!(
                "'{}' ({:.2}..{:.2} x {:.2}..{:.2} m) reaches through a wall",
                item.name, b.min.x, b.max.x, b.min.z, b.max.z
            )));
        }
        if let Some((other, _)) = footprints.iter().find(|(_, o)| collide(&b, o)) {
            return Err(invalid(format!("'{}' overlaps '{other}'", item.name)));
        }
        footprints.push((&item.name, b));
        objects.push(object);
    }
    Ok(Scene { name: plan.name.clone(), objects, frame: FrameFix::identity() })
}

/// One model as one object: scaled, turned to `facing`, its footprint centred on `at`, standing on
/// the floor (or [`Item::above`] it), or hung from the ceiling ([`Item::hang`]).
fn piece(item: &Item, path: &Path, scale: f32) -> Result<SceneObject, SceneError> {
    let model = import::from_path(path, Some(FrameFix::user(UpAxis::Y, scale)))?;
    let turn = Quat::from_rotation_y(item.facing.to_radians());
    let mut meshes: Vec<_> = model.objects.into_iter().flat_map(|o| o.meshes).collect();
    let turned = meshes.iter().flat_map(|m| m.positions.iter().map(|&p| turn.mul_vec3(p)));
    let b = Aabb::from_points(turned);
    let base = if item.hang { WALL_HEIGHT - (b.max.y - b.min.y) } else { item.above };
    let offset = Vec3::new(item.at[0] - b.center().x, base - b.min.y, item.at[1] - b.center().z);
    for m in &mut meshes {
        m.positions.iter_mut().for_each(|p| *p = turn.mul_vec3(*p) + offset);
        m.normals.iter_mut().for_each(|n| *n = turn.mul_vec3(*n));
    }
    Ok(SceneObject { name: item.name.clone(), name_category: Category::from_name(&item.name), meshes })
}

/// Whether two pieces' boxes take the same room: their footprints overlap by more than
/// [`OVERLAP_TOLERANCE`] at heights both reach, neither of them a rug on the floor ([`FLAT`]): a
/// ceiling light hangs over a table, a table stands on a rug.
fn collide(a: &Aabb, b: &Aabb) -> bool {
    let tall = |x: &Aabb| x.max.y - x.min.y > FLAT;
    let heights = a.max.y.min(b.max.y) - a.min.y.max(b.min.y);
    tall(a) && tall(b) && heights > OVERLAP_TOLERANCE && overlap(a, b) > OVERLAP_TOLERANCE
}

/// How deep two footprints overlap on the floor (the smaller of the x and z overlaps; <= 0 apart).
fn overlap(a: &Aabb, b: &Aabb) -> f32 {
    let x = a.max.x.min(b.max.x) - a.min.x.max(b.min.x);
    let z = a.max.z.min(b.max.z) - a.min.z.max(b.min.z);
    x.min(z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlap_is_the_shallower_axis() {
        let a = Aabb { min: Vec3::ZERO, max: Vec3::new(1.0, 1.0, 1.0) };
        let b = Aabb { min: Vec3::new(0.9, 0.0, 0.5), max: Vec3::new(2.0, 1.0, 2.0) };
        assert!((overlap(&a, &b) - 0.1).abs() < 1e-6);
        let c = Aabb { min: Vec3::new(1.5, 0.0, 0.0), max: Vec3::new(2.0, 1.0, 1.0) };
        assert!(overlap(&a, &c) < 0.0);
    }

    #[test]
    fn a_light_over_a_table_and_a_table_on_a_rug_do_not_collide_two_tables_do() {
        let table = Aabb { min: Vec3::ZERO, max: Vec3::new(1.0, 0.75, 1.0) };
        let other = Aabb { min: Vec3::new(0.5, 0.0, 0.5), max: Vec3::new(1.5, 0.75, 1.5) };
        let light = Aabb { min: Vec3::new(0.2, 2.0, 0.2), max: Vec3::new(0.8, 2.6, 0.8) };
        let rug = Aabb { min: Vec3::new(-1.0, 0.0, -1.0), max: Vec3::new(2.0, 0.02, 2.0) };
        assert!(collide(&table, &other));
        assert!(!collide(&table, &light) && !collide(&light, &table));
        assert!(!collide(&table, &rug) && !collide(&rug, &other));
    }

    #[test]
    fn plans_in_assets_parse() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/rooms");
        let plans: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "json"))
            .collect();
        assert!(plans.len() >= 3, "{plans:?}");
        for p in plans {
            let plan = load_plan(&p).unwrap();
            assert!(!plan.items.is_empty(), "{}", p.display());
        }
    }
}
