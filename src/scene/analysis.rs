//! Scene analysis: BVH, floor, signed distance field, walkable grid, objects and their affordances.
//!
//! [`AnalysisJob`] does the work in small steps so that the caller decides where it runs: a worker
//! thread natively, a few steps per frame on the web. [`analyse`] runs a job to the end.

use std::sync::Arc;

use glam::{Vec2, Vec3};
use serde::Serialize;

use super::{
    Scene, SceneError, SdfGrid,
    accel::SceneBvh,
    affordance::{self, ObjectInfo},
    sdf_bake,
    units::FrameFix,
    walkable::{self, WalkableGrid, WalkableOptions},
};

#[derive(Clone, Debug, Serialize)]
pub struct AnalysisOptions {
    /// SDF voxel edge in metres.
    pub voxel: f32,
    /// Voxel budget: a larger scene gets coarser voxels (and says so in the warnings).
    pub max_voxels: usize,
    pub walkable: WalkableOptions,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions { voxel: 0.05, max_voxels: 24_000_000, walkable: WalkableOptions::default() }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FloorSource {
    /// The largest low upward-facing surface.
    Detected,
    /// No floor surface: a ground plane at the lowest point is assumed.
    AssumedGroundPlane,
}

#[derive(Clone, Copy, Debug, Serialize)]
pub struct Floor {
    pub height: f32,
    pub source: FloorSource,
    /// Area of the detected floor surface, m² (0 when assumed).
    pub area: f32,
}

pub struct SceneAnalysis {
    pub bvh: SceneBvh,
    pub sdf: SdfGrid,
    pub floor: Floor,
    pub walkable: WalkableGrid,
    pub objects: Vec<ObjectInfo>,
    pub warnings: Vec<String>,
    /// (stage, seconds).
    pub timings: Vec<(&'static str, f64)>,
    /// The Neural Mapper's scene contexts of the neural map's cells, once computed
    /// (`synth::mapper::cell_contexts`).
    pub map_contexts: crate::scene::bps::FeatureCache,
    /// The scene's surface points the Place Refiner's contexts are drawn from, once drawn
    /// (`synth::context::Context::prepare`: seeded by the scene alone, the same for every take).
    pub surface_cloud: std::sync::OnceLock<Arc<[Vec3]>>,
    /// What it was made with ([`SceneAnalysis::with_object_moved`] makes its walkable cells again).
    pub options: AnalysisOptions,
}

/// What `scenewalk scene analyse --json` prints.
#[derive(Serialize)]
pub struct AnalysisReport<'a> {
    pub scene: &'a str,
    pub frame: &'a FrameFix,
    pub triangles: usize,
    pub floor: Floor,
    pub sdf_voxel: f32,
    pub sdf_dims: [u32; 3],
    pub walkable_cell: f32,
    pub walkable_fraction: f32,
    pub objects: &'a [ObjectInfo],
    pub warnings: &'a [String],
    pub timings_s: Vec<(&'static str, f64)>,
}

impl SceneAnalysis {
    pub fn report<'a>(&'a self, scene: &'a Scene) -> AnalysisReport<'a> {
        AnalysisReport {
            scene: &scene.name,
            frame: &scene.frame,
            triangles: scene.triangle_count(),
            floor: self.floor,
            sdf_voxel: self.sdf.voxel,
            sdf_dims: self.sdf.dims.to_array(),
            walkable_cell: self.walkable.cell,
            walkable_fraction: self.walkable.walkable_fraction(),
            objects: &self.objects,
            warnings: &self.warnings,
            timings_s: self.timings.clone(),
        }
    }
}

/// Progress of a job: stage name and fraction of the whole analysis done.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    pub stage: &'static str,
    pub fraction: f32,
}

pub enum Step {
    Running(Progress),
    Done(Box<SceneAnalysis>),
}

enum Stage {
    Bvh,
    Floor,
    Sign,
    Distance { z: u32 },
    Walkable,
    Objects { next: usize },
}

pub struct AnalysisJob {
    scene: Arc<Scene>,
    opts: AnalysisOptions,
    stage: Stage,
    triangles: Vec<[Vec3; 3]>,
    bvh: Option<SceneBvh>,
    floor: Option<Floor>,
    grid: Option<SdfGrid>,
    votes: Vec<u8>,
    distances: Vec<f32>,
    walkable: Option<WalkableGrid>,
    objects: Vec<ObjectInfo>,
    warnings: Vec<String>,
    timings: Vec<(&'static str, f64)>,
    stage_start: web_time::Instant,
}

/// Z-slices of distance work per step: keeps a step well under a frame on the web.
const SLICES_PER_STEP: u32 = 2;

impl AnalysisJob {
    pub fn new(scene: Arc<Scene>, opts: AnalysisOptions) -> Result<AnalysisJob, SceneError> {
        let triangles: Vec<[Vec3; 3]> = scene.triangles().map(|(t, _)| t).collect();
        if triangles.is_empty() {
            return Err(SceneError::Empty { scene: scene.name.clone() });
        }
        Ok(AnalysisJob {
            scene,
            opts,
            stage: Stage::Bvh,
            triangles,
            bvh: None,
            floor: None,
            grid: None,
            votes: Vec::new(),
            distances: Vec::new(),
            walkable: None,
            objects: Vec::new(),
            warnings: Vec::new(),
            timings: Vec::new(),
            stage_start: web_time::Instant::now(),
        })
    }

    fn finish_stage(&mut self, name: &'static str, next: Stage) {
        self.timings.push((name, self.stage_start.elapsed().as_secs_f64()));
        self.stage_start = web_time::Instant::now();
        self.stage = next;
    }

    /// Do one bounded piece of work.
    pub fn step(&mut self) -> Step {
        match self.stage {
            Stage::Bvh => {
                let objects: Vec<usize> = self.scene.triangles().map(|(_, o)| o).collect();
                self.bvh = Some(SceneBvh::from_triangles(&self.triangles, &objects));
                self.finish_stage("bvh", Stage::Floor);
                Step::Running(Progress { stage: "finding the floor", fraction: 0.05 })
            }
            Stage::Floor => {
                let floor = floor_of(&self.triangles, self.scene.bounds().min.y);
                if floor.source == FloorSource::AssumedGroundPlane {
                    self.warnings.push(format!(
                        "no floor surface found: assuming a ground plane at the lowest point (y = {:.2} m)",
                        floor.height
                    ));
                }
                self.floor = Some(floor);
                let b = self.scene.bounds();
                // BPS cubes around centres 1 m above the floor reach 0.73 m below it: keep them in the grid.
                let margin = Vec3::splat(0.3);
                let min = (b.min - margin).min(Vec3::new(f32::MAX, floor.height - 0.8, f32::MAX));
                let max = b.max + margin + Vec3::Y * 0.5;
                let mut voxel = self.opts.voxel;
                let count = |v: f32| ((max - min) / v).ceil().as_uvec3().element_product() as usize;
                while count(voxel) > self.opts.max_voxels {
                    voxel *= 1.25;
                }
                if voxel > self.opts.voxel {
                    self.warnings.push(format!(
                        "scene too large for {:.0} mm voxels within {} voxels: using {:.0} mm",
                        self.opts.voxel * 1000.0,
                        self.opts.max_voxels,
                        voxel * 1000.0
                    ));
                }
                self.grid = Some(sdf_bake::empty_grid(min, max, voxel));
                self.finish_stage("floor", Stage::Sign);
                Step::Running(Progress { stage: "inside/outside", fraction: 0.08 })
            }
            Stage::Sign => {
                let grid = self.grid.as_ref().expect("grid after floor");
                self.votes = sdf_bake::inside_votes(grid, &self.triangles);
                self.distances = Vec::with_capacity(grid.values.len());
                self.finish_stage("sdf sign", Stage::Distance { z: 0 });
                Step::Running(Progress { stage: "distance field", fraction: 0.15 })
            }
            Stage::Distance { z } => {
                let grid = self.grid.as_ref().expect("grid");
                let bvh = self.bvh.as_ref().expect("bvh");
                let z1 = (z + SLICES_PER_STEP).min(grid.dims.z);
                self.distances.extend(sdf_bake::distance_slab(grid, bvh, z, z1));
                let fraction = 0.15 + 0.7 * z1 as f32 / grid.dims.z as f32;
                if z1 < grid.dims.z {
                    self.stage = Stage::Distance { z: z1 };
                    return Step::Running(Progress { stage: "distance field", fraction });
                }
                let floor = self.floor.expect("floor");
                let solid_floor = (floor.source == FloorSource::Detected).then_some(floor.height);
                let grid = self.grid.as_mut().expect("grid");
                let values: Vec<f32> = (0..self.distances.len())
                    .map(|i| sdf_bake::signed(grid, i, self.distances[i], self.votes[i], solid_floor))
                    .collect();
                grid.values = values;
                self.votes = Vec::new();
                self.distances = Vec::new();
                self.finish_stage("sdf distance", Stage::Walkable);
                Step::Running(Progress { stage: "walkable area", fraction: 0.86 })
            }
            Stage::Walkable => {
                let floor = self.floor.expect("floor");
                let b = self.scene.bounds();
                let real = floor.source == FloorSource::Detected;
                // An assumed ground plane extends a little around loose objects.
                let pad = if real { 0.0 } else { 1.0 };
                let grid = walkable::build(
                    self.grid.as_ref().expect("sdf"),
                    self.bvh.as_ref().expect("bvh"),
                    floor.height,
                    real,
                    Vec2::new(b.min.x - pad, b.min.z - pad),
                    Vec2::new(b.max.x + pad, b.max.z + pad),
                    &self.opts.walkable,
                );
                self.walkable = Some(grid);
                self.finish_stage("walkable", Stage::Objects { next: 0 });
                Step::Running(Progress { stage: "objects and affordances", fraction: 0.9 })
            }
            Stage::Objects { next } => {
                let floor = self.floor.expect("floor").height;
                let bvh = self.bvh.as_ref().expect("bvh");
                let object = &self.scene.objects[next];
                self.objects.push(affordance::analyse_object(object, bvh, floor));
                let n = self.scene.objects.len();
                if next + 1 < n {
                    self.stage = Stage::Objects { next: next + 1 };
                    return Step::Running(Progress {
                        stage: "objects and affordances",
                        fraction: 0.9 + 0.1 * (next + 1) as f32 / n as f32,
                    });
                }
                self.finish_stage("objects", Stage::Objects { next: n });
                Step::Done(Box::new(SceneAnalysis {
                    bvh: self.bvh.take().expect("bvh"),
                    sdf: self.grid.take().expect("sdf"),
                    floor: self.floor.expect("floor"),
                    walkable: self.walkable.take().expect("walkable"),
                    objects: std::mem::take(&mut self.objects),
                    warnings: std::mem::take(&mut self.warnings),
                    timings: std::mem::take(&mut self.timings),
                    map_contexts: Default::default(),
                    surface_cloud: Default::default(),
                    options: self.opts.clone(),
                }))
            }
        }
    }
}

/// Run a whole analysis, reporting progress; `cancel` is polled between steps.
pub fn analyse(
    scene: Arc<Scene>,
    opts: AnalysisOptions,
    mut progress: impl FnMut(Progress),
    cancel: impl Fn() -> bool,
) -> Result<SceneAnalysis, SceneError> {
    let name = scene.name.clone();
    let mut job = AnalysisJob::new(scene, opts)?;
    loop {
        if cancel() {
            return Err(SceneError::Cancelled { scene: name });
        }
        match job.step() {
            Step::Running(p) => progress(p),
            Step::Done(a) => return Ok(*a),
        }
    }
}

/// The floor is the lowest height bin (2 cm) of upward-facing area holding at least a third of the
/// largest bin's area and at least 1 m², within [`FLOOR_BAND`] of the scene's lowest point (a sofa's
/// seat base is large and flat but stands on legs); without one, a ground plane at the lowest point.
/// Cheap (one pass over the triangles): the renderer uses it before the analysis is done.
pub fn detect_floor(scene: &Scene) -> Floor {
    let triangles: Vec<[Vec3; 3]> = scene.triangles().map(|(t, _)| t).collect();
    floor_of(&triangles, scene.bounds().min.y)
}

const FLOOR_BAND: f32 = 0.12;

fn floor_of(triangles: &[[Vec3; 3]], lowest: f32) -> Floor {
    const BIN: f32 = 0.02;
    // Per bin: (area, area-weighted height sum).
    let mut bins: std::collections::BTreeMap<i64, (f32, f32)> = Default::default();
    for t in triangles {
        let n = (t[1] - t[0]).cross(t[2] - t[0]);
        let len = n.length();
        if len < 1e-12 || n.y / len < 0.95 {
            continue;
        }
        let y = (t[0].y + t[1].y + t[2].y) / 3.0;
        let bin = bins.entry(((y - lowest) / BIN).floor() as i64).or_default();
        bin.0 += 0.5 * len;
        bin.1 += 0.5 * len * y;
    }
    let largest = bins.values().map(|b| b.0).fold(0.0, f32::max);
    bins.iter()
        .take_while(|(k, _)| **k as f32 * BIN <= FLOOR_BAND)
        .find(|(_, b)| b.0 >= (largest / 3.0).max(1.0))
        .map(|(_, &(area, weighted))| Floor { height: weighted / area, source: FloorSource::Detected, area })
        .unwrap_or(Floor { height: lowest, source: FloorSource::AssumedGroundPlane, area: 0.0 })
}
