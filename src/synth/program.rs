//! Runs a whole action program for one character: per step a pose and its anchor, the neural map,
//! a route between consecutive anchors split into equal pieces with intermediate anchors, 60 frames
//! per piece from the motion model, then the post-optimisation. Reports progress per stage, can be
//! cancelled between units of work, and hands out the motion as each piece is made. A step that
//! cannot be done (nothing fits, unreachable) is reported and skipped; the rest still runs.

use glam::Vec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::anchor::{self, Anchor};
use super::mapper::{self, NeuralMap};
use super::networks::{self, Networks, PIECE_FRAMES, PlaceQuery};
use super::path;
use super::refine::{self, RefineOptions, RefineReport};
use super::steps::{Step, StepAction};
use crate::body::{BodyModel, Pose};
use crate::gpu::Compute;
use crate::gpu::kernels::bps::BasisPoints;
use crate::motion::clip::Action;
use crate::motion::feet;
use crate::scene::{Scene, SceneAnalysis};

/// Route length per 60-frame piece: about walking speed times two seconds.
pub const PIECE_LENGTH: f32 = 2.0;
/// Frames an anchor's pose is held once reached (sit, lie, ... for a second).
pub const HOLD_FRAMES: usize = 30;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    Anchors,
    Map,
    Paths,
    Motion,
    Refine,
}

impl Stage {
    pub const ALL: [Stage; 5] = [Stage::Anchors, Stage::Map, Stage::Paths, Stage::Motion, Stage::Refine];

    pub fn name(self) -> &'static str {
        match self {
            Stage::Anchors => "anchors",
            Stage::Map => "neural map",
            Stage::Paths => "paths",
            Stage::Motion => "motion",
            Stage::Refine => "refine",
        }
    }
}

#[derive(Clone, Debug, Serialize)]
pub struct Progress {
    pub stage: Stage,
    /// 0..1 within the stage.
    pub fraction: f32,
}

#[derive(Clone, Debug, Serialize)]
pub struct StepReport {
    pub step: String,
    pub reached: bool,
    pub error: Option<String>,
    /// First frame of the hold at this step's anchor in the motion.
    pub frame: Option<usize>,
}

pub struct ProgramResult {
    pub steps: Vec<StepReport>,
    pub anchors: Vec<(usize, Anchor)>,
    pub map: Option<NeuralMap>,
    pub routes: Vec<Vec<Vec3>>,
    /// The motion as the networks made it, and after the post-optimisation.
    pub raw: Vec<Pose>,
    pub refined: Vec<Pose>,
    pub labels: Vec<Action>,
    pub refine: RefineReport,
    /// (stage, seconds).
    pub timings: Vec<(&'static str, f64)>,
}

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("cancelled")]
    Cancelled,
    #[error("the networks failed: {0}")]
    Network(#[from] crate::nn::NnError),
    #[error("no step of the program could be done: {0}")]
    NothingDone(String),
}

pub struct Inputs<'a> {
    pub scene: &'a Scene,
    pub analysis: &'a SceneAnalysis,
    pub model: &'a BodyModel,
    pub networks: &'a Networks,
    pub compute: &'a Compute,
    pub steps: &'a [Step],
    /// Where the character starts: a standing pose in the scene.
    pub start: Pose,
    pub seed: u64,
    /// Walkable cells the user painted to avoid (empty: none).
    pub avoid: &'a [bool],
}

struct Clock {
    at: web_time::Instant,
    timings: Vec<(&'static str, f64)>,
}

impl Clock {
    fn lap(&mut self, stage: Stage) {
        self.timings.push((stage.name(), self.at.elapsed().as_secs_f64()));
        self.at = web_time::Instant::now();
    }
}

/// Poses tried per step: when a sampled pose fits nowhere near the target, another is sampled.
pub const POSE_TRIES: usize = 8;

/// Places the anchor of `step` for a pose sampled from the pose model (another pose when one fits
/// nowhere, up to [`POSE_TRIES`]).
async fn place_step(
    inp: &Inputs<'_>,
    sdf: &crate::gpu::PreparedSdf<'_>,
    step: &Step,
    cloud: &[Vec3],
    rng: &mut ChaCha8Rng,
) -> Result<Anchor, String> {
    let floor = inp.analysis.floor.height;
    let mut last = String::new();
    for _ in 0..POSE_TRIES {
        let z = networks::latent(rng);
        let pose =
            inp.networks.sample_poses(step.spec.action.pose_action(), &[z]).map_err(|e| e.to_string())?.remove(0);
        let (sets, candidates) = anchor::candidates(inp.model, inp.analysis, step, &pose, rng);
        let scores = inp.compute.pose_scores(sdf, &sets, &candidates).await;
        let refine_z = networks::latent(rng);
        let refine = |c: &crate::gpu::kernels::pose_scoring::Candidate| {
            let at = Vec3::from(c.translation);
            let mut ctx = ChaCha8Rng::seed_from_u64(inp.seed ^ 0xc0);
            let points = crate::scene::points::context(cloud, at, floor, c.heading, &mut ctx);
            let q = PlaceQuery { pose: &pose, points: &points };
            match inp.networks.place_offsets(&[q], &[refine_z]) {
                // Candidate-frame offsets to world: rotate (dx, dz) by the candidate heading.
                Ok(o) => {
                    let (s, co) = c.heading.sin_cos();
                    let (dx, dz) = (o[0][0], o[0][1]);
                    [dx * co + dz * s, -dx * s + dz * co, o[0][2]]
                }
                Err(e) => {
                    log::warn!("place refiner: {e}");
                    [0.0; 3]
                }
            }
        };
        match anchor::choose(inp.model, inp.analysis, step, &pose, &candidates, &scores, Some(&refine), rng) {
            Ok(a) => return Ok(a),
            Err(e) => last = e.to_string(),
        }
    }
    Err(format!("{last} ({POSE_TRIES} sampled poses tried)"))
}

/// The floor point a route uses for a pose: its own root if walkable, else the nearest walkable
/// cell within 1.6 m (a seated body's root is over the seat).
fn floor_point(analysis: &SceneAnalysis, pose: &Pose) -> Option<Vec3> {
    let p = Vec3::new(pose.root.x, analysis.floor.height, pose.root.z);
    if analysis.walkable.is_walkable(p) {
        return Some(p);
    }
    path::nearest_walkable(&analysis.walkable, p, 16).map(|(i, j)| analysis.walkable.cell_center(i, j))
}

/// The path samples of one piece: 60 positions at equal arc length with the tangent's heading; the
/// last piece turns to `end_heading` over its final third.
pub(crate) fn piece_path(route: &[Vec3], s0: f32, s1: f32, end_heading: Option<f32>) -> Vec<(Vec3, f32)> {
    (1..=PIECE_FRAMES)
        .map(|k| {
            let f = k as f32 / PIECE_FRAMES as f32;
            let (p, d) = path::at_length(route, s0 + (s1 - s0) * f);
            let mut o = d.x.atan2(d.z);
            if let Some(h) = end_heading {
                let w = ((f - 2.0 / 3.0) * 3.0).clamp(0.0, 1.0);
                let diff = (h - o + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI;
                o += diff * w;
            }
            (p, o)
        })
        .collect()
}

/// Runs the program (see the module docs). `on_motion` receives the motion made so far after each
/// piece, so playback can start before the end.
pub async fn run(
    inp: &Inputs<'_>,
    mut progress: impl FnMut(Progress),
    cancel: impl Fn() -> bool,
    mut on_motion: impl FnMut(&[Pose]),
) -> Result<ProgramResult, RunError> {
    let mut rng = ChaCha8Rng::seed_from_u64(inp.seed);
    let mut clock = Clock { at: web_time::Instant::now(), timings: Vec::new() };
    let check = |p: &mut dyn FnMut(Progress), stage: Stage, fraction: f32| {
        p(Progress { stage, fraction });
        if cancel() { Err(RunError::Cancelled) } else { Ok(()) }
    };

    // The SDF goes to the GPU once for every stage that samples it.
    let sdf = inp.compute.prepare_sdf(&inp.analysis.sdf).await;

    // Anchors.
    let cloud = crate::scene::points::surface_points(inp.scene, 400.0, &mut rng);
    let mut reports: Vec<StepReport> = inp
        .steps
        .iter()
        .map(|s| StepReport { step: s.spec.to_string(), reached: false, error: None, frame: None })
        .collect();
    let mut anchors: Vec<(usize, Anchor)> = Vec::new();
    for (i, step) in inp.steps.iter().enumerate() {
        check(&mut progress, Stage::Anchors, i as f32 / inp.steps.len() as f32)?;
        crate::par::yield_now().await;
        match place_step(inp, &sdf, step, &cloud, &mut rng).await {
            Ok(a) => anchors.push((i, a)),
            Err(e) => reports[i].error = Some(e),
        }
    }
    clock.lap(Stage::Anchors);

    // The neural map: one latent per program, BPS of every map cell in one batch.
    check(&mut progress, Stage::Map, 0.0)?;
    let (_, _, _, cells) = mapper::cells(&inp.analysis.walkable);
    let centres = mapper::bps_centres(&cells);
    let basis = BasisPoints::new(crate::dataset::interaction::BPS_SEED, BasisPoints::PAPER_COUNT);
    let prepared = inp.compute.prepare_basis(&basis).await;
    let features = inp.compute.bps(&sdf, &prepared, &centres).await;
    check(&mut progress, Stage::Map, 0.5)?;
    crate::par::yield_now().await;
    let z_map = networks::latent(&mut rng);
    let dists = inp.networks.directions(&features, centres.len(), &z_map)?;
    let map = NeuralMap::new(inp.analysis, &dists);
    clock.lap(Stage::Map);

    // Routes and motion, leg by leg.
    let grid = if inp.avoid.is_empty() {
        inp.analysis.walkable.clone()
    } else {
        path::with_avoided(&inp.analysis.walkable, inp.avoid)
    };
    let mut motion: Vec<Pose> = vec![inp.start.clone()];
    let mut labels: Vec<Action> = vec![Action::Stand];
    let mut routes = Vec::new();
    let mut path_seconds = 0.0;
    for (leg, (step_index, anchor)) in anchors.iter().enumerate() {
        check(&mut progress, Stage::Motion, leg as f32 / anchors.len().max(1) as f32)?;
        let t0 = web_time::Instant::now();
        let current = motion.last().cloned().unwrap_or_else(|| inp.start.clone());
        let (Some(a), Some(b)) = (floor_point(inp.analysis, &current), floor_point(inp.analysis, &anchor.pose)) else {
            reports[*step_index].error = Some("the anchor has no walkable floor within 1.6 m".into());
            continue;
        };
        let mut route = match path::plan(&grid, Some(&map), a, b) {
            Ok(r) => r,
            Err(e) => {
                reports[*step_index].error = Some(format!("unreachable: {e}"));
                continue;
            }
        };
        // The last stretch leaves the floor grid for the anchor itself (onto a seat, a bed).
        let target = Vec3::new(anchor.pose.root.x, inp.analysis.floor.height, anchor.pose.root.z);
        if route.last().is_some_and(|l| l.distance(target) > 0.05) {
            route.push(target);
        }
        path_seconds += t0.elapsed().as_secs_f64();
        let len = path::length(&route);
        let pieces = ((len / PIECE_LENGTH).round() as usize).max(1);
        let bounds = path::split(&route, pieces);
        for (k, (s0, s1)) in bounds.iter().enumerate() {
            let last = k + 1 == bounds.len();
            let start = motion.last().cloned().unwrap_or_else(|| inp.start.clone());
            let end = if last {
                anchor.pose.clone()
            } else {
                // Intermediate anchor: a walking pose on the route, facing along it.
                let z = networks::latent(&mut rng);
                let mut p = inp.networks.sample_poses(Action::Walk, &[z])?.remove(0);
                let (at, dir) = path::at_length(&route, *s1);
                p = p.with_heading(dir.x.atan2(dir.z));
                p.root = Vec3::new(at.x, p.root.y + inp.analysis.floor.height, at.z);
                p
            };
            let samples = piece_path(&route, *s0, *s1, last.then(|| anchor.pose.heading()));
            let z = networks::latent(&mut rng);
            let frames = inp.networks.motion(&start, &end, &samples, &z)?;
            let action = inp.steps[*step_index].spec.action;
            let n = frames.len();
            for (f, pose) in frames.into_iter().enumerate() {
                let arriving = last && f * 3 >= n * 2;
                labels.push(if arriving { arrival_label(action) } else { Action::Walk });
                motion.push(pose);
            }
            on_motion(&motion);
            crate::par::yield_now().await;
            check(
                &mut progress,
                Stage::Motion,
                (leg as f32 + (k + 1) as f32 / bounds.len() as f32) / anchors.len().max(1) as f32,
            )?;
        }
        reports[*step_index].frame = Some(motion.len());
        reports[*step_index].reached = true;
        let held = motion.last().cloned().unwrap_or_else(|| anchor.pose.clone());
        for _ in 0..HOLD_FRAMES {
            motion.push(held.clone());
            labels.push(inp.steps[*step_index].spec.action.pose_action());
        }
        on_motion(&motion);
        routes.push(route);
    }
    // Route planning ran inside the motion loop: report it apart, not twice.
    clock.timings.push((Stage::Paths.name(), path_seconds));
    clock.lap(Stage::Motion);
    if let Some(m) = clock.timings.last_mut() {
        m.1 -= path_seconds;
    }
    if !reports.iter().any(|r| r.reached) {
        let why: Vec<String> =
            reports.iter().map(|r| format!("{}: {}", r.step, r.error.as_deref().unwrap_or("?"))).collect();
        return Err(RunError::NothingDone(why.join("; ")));
    }

    // Post-optimisation.
    check(&mut progress, Stage::Refine, 0.0)?;
    crate::par::yield_now().await;
    let mut refined = motion.clone();
    let contacts = feet::on_floor(&inp.model.skeleton, &refined, inp.analysis.floor.height).contacts();
    let report = refine::refine(inp.model, inp.analysis, &mut refined, &contacts, &RefineOptions::default());
    clock.lap(Stage::Refine);
    progress(Progress { stage: Stage::Refine, fraction: 1.0 });
    Ok(ProgramResult {
        steps: reports,
        anchors,
        map: Some(map),
        routes,
        raw: motion,
        refined,
        labels,
        refine: report,
        timings: clock.timings,
    })
}

/// The label of a piece's arrival frames.
fn arrival_label(action: StepAction) -> Action {
    match action {
        StepAction::Sit => Action::StandToSit,
        StepAction::Lie => Action::StandToLie,
        StepAction::Stand | StepAction::WalkTo => Action::WalkToStand,
        StepAction::Squat => Action::Squat,
        StepAction::Reach => Action::Reach,
    }
}

/// A standing start for a character: the rest pose on the walkable cell nearest `near`.
pub fn standing_start(model: &BodyModel, analysis: &SceneAnalysis, near: Vec3, heading: f32) -> Option<Pose> {
    let (i, j) = path::nearest_walkable(&analysis.walkable, near, 30)?;
    let c = analysis.walkable.cell_center(i, j);
    let mut p = Pose::rest(&model.skeleton).with_heading(heading);
    p.root = Vec3::new(c.x, p.root.y + analysis.floor.height, c.z);
    Some(p)
}
