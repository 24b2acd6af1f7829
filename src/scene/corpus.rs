//! A labelled corpus for the geometry-first analysis: rooms furnished at random from the Quaternius
//! pack, each written as a GLB in six variants (named; names stripped; stripped and turned; stripped,
//! turned, Z up and in centimetres; stripped, turned and joined into one mesh on one node; stripped,
//! turned and remeshed as one fused surface, as a scan arrives, [`scan`]) and read back through the
//! importer, with the true class and seat or mattress height of every piece.
//! [`Score`] counts per class precision and recall, false lying surfaces and height errors.
//! Native only: it reads the furniture folder.

use std::collections::HashMap;
use std::path::Path;

use glam::{Quat, Vec2, Vec3};
use rand::{Rng, SeedableRng, seq::IndexedRandom};
use rand_chacha::ChaCha8Rng;

use super::affordance::{Affordance, ObjectInfo, SurfaceKind};
use super::compose::{self, Item, RoomPlan};
use super::units::{FrameFix, UpAxis};
use super::{Category, Mesh, Scene, SceneAnalysis, SceneError, SceneObject, export, import, scan};

/// What a piece is for a body.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Class {
    Seat,
    Sofa,
    Bed,
    Table,
    Shelf,
    Other,
}

impl Class {
    pub const ALL: [Class; 6] = [Class::Seat, Class::Sofa, Class::Bed, Class::Table, Class::Shelf, Class::Other];

    pub fn of(c: Category) -> Class {
        match c {
            Category::Chair | Category::Armchair | Category::Stool => Class::Seat,
            Category::Sofa => Class::Sofa,
            Category::Bed => Class::Bed,
            Category::Table | Category::Desk => Class::Table,
            Category::Shelf => Class::Shelf,
            _ => Class::Other,
        }
    }

    /// The word a named variant uses (its category by name, where it has one).
    fn word(self) -> &'static str {
        match self {
            Class::Seat => "seat",
            Class::Sofa => "sofa",
            Class::Bed => "bed",
            Class::Table => "table",
            Class::Shelf => "shelf",
            Class::Other => "thing",
        }
    }
}

/// The pack's pieces with their class and the height of the surface a body sits or lies on, metres at
/// the pack's 1/2 scale, read off each model's mesh (the top of the seat cushion, the mattress).
const PACK: &[(&str, Class, Option<f32>)] = &[
    ("Chair_1", Class::Seat, Some(0.39)),
    ("Chair_2", Class::Seat, Some(0.43)),
    ("Chair_3", Class::Seat, Some(0.43)),
    ("Chair_4", Class::Seat, Some(0.39)),
    ("Stool", Class::Seat, Some(0.69)),
    ("Couch_Small1", Class::Seat, Some(0.65)),
    ("Couch_Small2", Class::Seat, Some(0.45)),
    ("Bathroom_Toilet", Class::Seat, Some(0.50)),
    ("Bathroom_Toilet2", Class::Seat, Some(0.50)),
    ("Couch_L", Class::Sofa, Some(0.48)),
    ("Couch_Large1", Class::Sofa, Some(0.45)),
    ("Couch_Large2", Class::Sofa, Some(0.45)),
    ("Couch_Large3", Class::Sofa, Some(0.48)),
    ("Couch_Medium1", Class::Sofa, Some(0.65)),
    ("Couch_Medium2", Class::Sofa, Some(0.48)),
    ("Bed_Single", Class::Bed, Some(0.40)),
    ("Bed_King", Class::Bed, Some(0.36)),
    ("Bed_Bunk", Class::Bed, Some(0.41)),
    ("Table_RoundLarge", Class::Table, None),
    ("Table_RoundSmall", Class::Table, None),
    ("Table_RoundSmall2", Class::Table, None),
    ("NightStand_1", Class::Table, None),
    ("NightStand_2", Class::Table, None),
    ("NightStand_3", Class::Table, None),
    ("Drawer_1", Class::Table, None),
    ("Drawer_2", Class::Table, None),
    ("Drawer_3", Class::Table, None),
    ("Drawer_4", Class::Table, None),
    ("Drawer_5", Class::Table, None),
    ("Kitchen_1Drawers", Class::Table, None),
    ("Kitchen_Oven", Class::Table, None),
    ("Kitchen_2Drawers", Class::Table, None),
    ("Kitchen_Cabinet1", Class::Table, None),
    ("Kitchen_Sink", Class::Table, None),
    ("Bookshelf", Class::Shelf, None),
    ("Shelf_1", Class::Shelf, None),
    ("Shelf_2", Class::Shelf, None),
    ("Shelf_Large", Class::Shelf, None),
    ("Houseplant_1", Class::Other, None),
    ("Houseplant_6", Class::Other, None),
    ("Houseplant_8", Class::Other, None),
    ("Light_Floor1", Class::Other, None),
    ("Light_Stand1", Class::Other, None),
    ("Trashcan_Cylindric", Class::Other, None),
    ("Kitchen_Fridge", Class::Other, None),
    ("Bathroom_Bathtub", Class::Other, None),
    ("Trashcan_Large", Class::Other, None),
    ("Fireplace", Class::Other, None),
    ("Column_Round1", Class::Other, None),
];

/// Pieces no geometry can class, in the rooms as clutter and reported, not scored: a backless solid
/// toilet is a night stand's box to a body, and a bin's or a pedestal's flat lid is a table top.
const AMBIGUOUS: &[&str] = &["Bathroom_Toilet2", "Trashcan_Large", "Column_Round1"];

/// The pack is modelled at twice real size.
const SCALE: f32 = 0.5;
/// A scanned variant's sampling: a depth scan's resolution.
const SCAN_VOXEL: f32 = 0.035;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    Named,
    Stripped,
    Turned,
    ZUpCentimetres,
    OneMesh,
    Scan,
}

impl Variant {
    pub const ALL: [Variant; 6] =
        [Variant::Named, Variant::Stripped, Variant::Turned, Variant::ZUpCentimetres, Variant::OneMesh, Variant::Scan];

    pub fn label(self) -> &'static str {
        match self {
            Variant::Named => "named",
            Variant::Stripped => "names stripped",
            Variant::Turned => "stripped, turned",
            Variant::ZUpCentimetres => "stripped, turned, Z up, cm",
            Variant::OneMesh => "stripped, turned, one mesh",
            Variant::Scan => "stripped, turned, scanned",
        }
    }
}

/// A piece of a corpus room: its class, the height of its seat or mattress, and where its footprint's
/// centre is in the scene as imported.
#[derive(Clone, Debug)]
pub struct Truth {
    pub model: String,
    pub class: Class,
    pub surface: Option<f32>,
    pub at: Vec2,
}

pub struct CorpusRoom {
    pub name: String,
    pub variant: Variant,
    /// The variant as imported (unit, axis and splitting as a user's file gets them).
    pub scene: Scene,
    pub truth: Vec<Truth>,
}

/// `count` random rooms, seeded, each in every variant.
pub fn rooms(furniture: &Path, count: usize, seed: u64) -> Result<Vec<CorpusRoom>, SceneError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut sizes: HashMap<&str, Vec2> = HashMap::new();
    for (model, _, _) in PACK {
        let s = import::from_path(&furniture.join(format!("{model}.glb")), Some(FrameFix::user(UpAxis::Y, SCALE)))?;
        let size = s.bounds().size();
        sizes.insert(model, Vec2::new(size.x, size.z));
    }
    let mut out = Vec::new();
    for r in 0..count {
        let (plan, classes) = random_plan(&format!("corpus_{r}"), &sizes, &mut rng);
        let scene = compose::compose(&plan, furniture)?;
        let yaw = rng.random_range(15.0f32..75.0).to_radians();
        for variant in Variant::ALL {
            let (scene, turn) = variant_of(&scene, variant, yaw)?;
            let truth = plan
                .items
                .iter()
                .zip(&classes)
                .map(|(item, &(class, surface))| {
                    let at = turn.mul_vec3(Vec3::new(item.at[0], 0.0, item.at[1]));
                    Truth { model: item.model.clone(), class, surface, at: Vec2::new(at.x, at.z) }
                })
                .collect();
            out.push(CorpusRoom { name: plan.name.clone(), variant, scene, truth });
        }
    }
    Ok(out)
}

/// A room of 5-7 x 4-6 m with a bed (two rooms in three), a sofa, seats, tables, a shelf and other
/// things, placed with 40 cm between pieces.
fn random_plan(name: &str, sizes: &HashMap<&str, Vec2>, rng: &mut ChaCha8Rng) -> (RoomPlan, Vec<(Class, Option<f32>)>) {
    let size = [rng.random_range(5.0f32..7.0), rng.random_range(4.0f32..6.0)];
    let half = Vec2::from(size) * 0.5;
    let of = |c: Class| PACK.iter().filter(move |p| p.1 == c).collect::<Vec<_>>();
    let mut wanted = Vec::new();
    if rng.random_bool(2.0 / 3.0) {
        wanted.push(Class::Bed);
    }
    wanted.extend([Class::Sofa, Class::Seat, Class::Seat, Class::Seat, Class::Table, Class::Table, Class::Shelf]);
    wanted.extend([Class::Other, Class::Other]);
    let mut items: Vec<Item> = Vec::new();
    let mut classes = Vec::new();
    let mut placed: Vec<(Vec2, Vec2)> = Vec::new();
    for (k, class) in wanted.into_iter().enumerate() {
        let &&(model, _, surface) = of(class).choose(rng).expect("every class has models");
        let facing = 90.0 * rng.random_range(0..4) as f32;
        let mut s = sizes[model];
        if facing % 180.0 != 0.0 {
            s = Vec2::new(s.y, s.x);
        }
        for _ in 0..200 {
            let room = half - s * 0.5 - 0.05;
            if room.min_element() <= 0.0 {
                break;
            }
            let at = Vec2::new(rng.random_range(-room.x..room.x), rng.random_range(-room.y..room.y));
            let clear = placed.iter().all(|(p, q)| ((at - *p).abs() - (s + *q) * 0.5).max_element() > 0.4);
            if clear {
                placed.push((at, s));
                let name = format!("{}_{k}", class.word());
                items.push(Item { model: model.to_string(), name, at: at.to_array(), facing, above: 0.0, hang: false });
                classes.push((class, surface));
                break;
            }
        }
    }
    (RoomPlan { name: name.to_string(), size, scale: SCALE, items }, classes)
}

/// The variant's scene as the importer reads it back, and the turn applied to the room.
fn variant_of(named: &Scene, variant: Variant, yaw: f32) -> Result<(Scene, Quat), SceneError> {
    let mut scene = named.clone();
    if variant != Variant::Named {
        for (i, o) in scene.objects.iter_mut().enumerate() {
            o.name = format!("node_{i}");
            o.name_category = None;
        }
    }
    let turn =
        if matches!(variant, Variant::Named | Variant::Stripped) { Quat::IDENTITY } else { Quat::from_rotation_y(yaw) };
    // Into the file's frame: Y up metres, or Z up centimetres ((x, y, z) -> (x, -z, y) x 100).
    let (to_file, scale) = match variant {
        Variant::ZUpCentimetres => (Quat::from_rotation_x(std::f32::consts::FRAC_PI_2) * turn, 100.0),
        _ => (turn, 1.0),
    };
    scene = scene.transformed(to_file, Vec3::ZERO, scale);
    if variant == Variant::Scan {
        scene = scan::scanned(&scene, SCAN_VOXEL);
    }
    if variant == Variant::OneMesh {
        let mut one = Mesh { color: [0.6, 0.6, 0.6, 1.0], ..Default::default() };
        for m in scene.objects.iter().flat_map(|o| &o.meshes) {
            let base = one.positions.len() as u32;
            one.positions.extend(&m.positions);
            one.normals.extend(&m.normals);
            one.indices.extend(m.indices.iter().map(|i| i + base));
        }
        scene.objects = vec![SceneObject { name: "room".into(), name_category: None, meshes: vec![one] }];
    }
    let back = import::from_bytes(&export::to_glb(&scene)?, &scene.name, None)?;
    Ok((back, turn))
}

/// Counts over a corpus.
#[derive(Default, Debug, Clone)]
pub struct Score {
    /// Per class: (true positives, false positives, false negatives).
    pub counts: HashMap<Class, (usize, usize, usize)>,
    /// Objects with a lying surface that are no bed or sofa: "room / variant: object".
    pub false_lie: Vec<String>,
    /// The [`AMBIGUOUS`] pieces and what they were read as.
    pub ambiguous: Vec<String>,
    /// Pieces read as another class: "room / variant: model (truth) read as class".
    pub confusions: Vec<String>,
    /// Seats, sofas and beds: (what, |height error| in metres, or infinity when no surface was found).
    pub heights: Vec<(String, f32)>,
}

impl Score {
    /// Scores one analysed room; its objects are matched to the truth by the nearest footprint centre.
    pub fn add(&mut self, room: &CorpusRoom, analysis: &SceneAnalysis) {
        let tag = format!("{} / {}", room.name, room.variant.label());
        let furniture: Vec<&ObjectInfo> =
            analysis.objects.iter().filter(|o| !matches!(o.category, Category::Floor | Category::Wall)).collect();
        let centre = |o: &ObjectInfo| Vec2::new(o.bounds.center().x, o.bounds.center().z);
        let mut used = vec![false; furniture.len()];
        for t in &room.truth {
            let nearest = (0..furniture.len())
                .filter(|&i| !used[i])
                .map(|i| (i, centre(furniture[i]).distance(t.at)))
                .filter(|&(_, d)| d < 0.6)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let predicted = nearest.map(|(i, _)| {
                used[i] = true;
                furniture[i]
            });
            let class = predicted.map_or(Class::Other, |o| Class::of(o.category));
            if AMBIGUOUS.contains(&t.model.as_str()) {
                self.ambiguous.push(format!("{tag}: {} read as {class:?}", t.model));
                continue;
            }
            self.count(t.class, class);
            if class != t.class {
                let what = predicted.map_or("nothing".to_string(), |o| format!("{} {class:?}", o.name));
                self.confusions.push(format!("{tag}: {} ({:?}) read as {what}", t.model, t.class));
            }
            if let Some(o) = predicted
                && o.affordances.contains(&Affordance::Lie)
                && !matches!(t.class, Class::Bed | Class::Sofa)
            {
                self.false_lie.push(format!("{tag}: {} ({}) lies", o.name, t.model));
            }
            if let Some(h) = t.surface {
                let err = predicted
                    .into_iter()
                    .flat_map(|o| o.surfaces.iter())
                    .filter(|s| matches!(s.kind, SurfaceKind::Seat | SurfaceKind::Lying))
                    .map(|s| (s.height_above_floor - h).abs())
                    .fold(f32::INFINITY, f32::min);
                self.heights.push((format!("{tag}: {}", t.model), err));
            }
        }
        for (i, o) in furniture.iter().enumerate().filter(|(i, _)| !used[*i]) {
            let class = Class::of(o.category);
            if class != Class::Other {
                self.counts.entry(class).or_default().1 += 1;
                self.confusions.push(format!("{tag}: {} read as {class:?}, no piece there", o.name));
            }
            if o.affordances.contains(&Affordance::Lie) {
                self.false_lie.push(format!("{tag}: {} (no piece) lies", furniture[i].name));
            }
        }
    }

    fn count(&mut self, truth: Class, predicted: Class) {
        if truth == predicted {
            self.counts.entry(truth).or_default().0 += 1;
        } else {
            self.counts.entry(predicted).or_default().1 += 1;
            self.counts.entry(truth).or_default().2 += 1;
        }
    }

    /// (precision, recall) of a class; 1 where nothing was predicted or there was nothing to find.
    pub fn precision_recall(&self, c: Class) -> (f32, f32) {
        let (tp, fp, fnn) = self.counts.get(&c).copied().unwrap_or_default();
        let ratio = |a: usize, b: usize| if a + b == 0 { 1.0 } else { a as f32 / (a + b) as f32 };
        (ratio(tp, fp), ratio(tp, fnn))
    }

    /// Surfaces more than `tolerance` from their true height.
    pub fn height_misses(&self, tolerance: f32) -> Vec<&(String, f32)> {
        self.heights.iter().filter(|(_, e)| *e > tolerance).collect()
    }

    /// One line: the lowest precision and recall over the classes, false lies, heights missed.
    pub fn summary(&self) -> String {
        let pr: Vec<(f32, f32)> = Class::ALL.iter().map(|&c| self.precision_recall(c)).collect();
        let low = |f: fn(&(f32, f32)) -> f32| pr.iter().map(f).fold(1.0, f32::min) * 100.0;
        format!(
            "lowest precision {:.0}%, lowest recall {:.0}%, {} false lies, {} of {} heights off",
            low(|p| p.0),
            low(|p| p.1),
            self.false_lie.len(),
            self.height_misses(0.05).len(),
            self.heights.len()
        )
    }

    /// A Markdown table: per class precision, recall and counts; then lies and heights.
    pub fn table(&self) -> String {
        let mut s = String::from(
            "| class | precision | recall | true pos. | false pos. | missed |\n|---|---:|---:|---:|---:|---:|\n",
        );
        for c in Class::ALL {
            let (tp, fp, fnn) = self.counts.get(&c).copied().unwrap_or_default();
            let (p, r) = self.precision_recall(c);
            s += &format!("| {c:?} | {:.1}% | {:.1}% | {tp} | {fp} | {fnn} |\n", p * 100.0, r * 100.0);
        }
        let found: Vec<f32> = self.heights.iter().map(|h| h.1).filter(|e| e.is_finite()).collect();
        let mean = found.iter().sum::<f32>() / found.len().max(1) as f32;
        let worst = found.iter().copied().fold(0.0, f32::max);
        s += &format!(
            "\nfalse lying surfaces: {}; seat and bed heights: {} of {} found, mean error {:.1} cm, worst {:.1} cm; {} pieces of no class by shape (bins, pedestals, a backless toilet) not scored\n",
            self.false_lie.len(),
            found.len(),
            self.heights.len(),
            mean * 100.0,
            worst * 100.0,
            self.ambiguous.len()
        );
        s
    }
}
