//! One character's action program, as a sequence of the stages: per step an anchor
//! ([`anchor::place`]), the neural map ([`mapper::neural_map`]), per leg a route ([`path::route`])
//! cut into pieces with intermediate anchors and 60 frames per piece ([`motion::piece`]), then the
//! post-optimisation ([`refine::refine`]). This file only orders them, reports progress, checks
//! cancellation and hands out the motion as each piece is made.
//!
//! Every stage draws from its own seed ([`stage_seed`]), so a stage can be re-run alone: [`walk`]
//! takes the [`Plan`] (anchors and map) of an earlier run and re-plans only the routes and the
//! motion (the app does this when the user paints a region to avoid). A step that cannot be done
//! (nothing fits, unreachable) is reported and skipped; the rest still runs.

use glam::Vec3;
use serde::Serialize;

use super::anchor::{self, Anchor};
use super::context::Context;
use super::mapper::{self, NeuralMap};
use super::motion::{self, HOLD_FRAMES};
use super::path;
use super::refine::{self, RefineOptions, RefineReport};
use super::steps::Step;
use crate::body::{BodyModel, Pose};
use crate::gpu::Compute;
use crate::motion::clip::Action;
use crate::motion::feet;
use crate::scene::{Scene, SceneAnalysis};

use super::networks::Networks;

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

/// The seed of unit `index` of `stage` in a program run with `seed` (splitmix64 of the three), so
/// that re-running one stage leaves the draws of the others as they were.
pub fn stage_seed(seed: u64, stage: Stage, index: u64) -> u64 {
    let mut z =
        seed ^ (stage as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ index.wrapping_mul(0xd1b5_4a32_d192_ed03);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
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

/// What the first two stages decided, kept so that the later ones can be re-run without them.
#[derive(Clone, Debug)]
pub struct Plan {
    /// (step index, its anchor) for the steps that got one.
    pub anchors: Vec<(usize, Anchor)>,
    /// Why each step without an anchor has none.
    pub anchor_errors: Vec<(usize, String)>,
    pub map: NeuralMap,
    /// Seconds of the anchors and the map stage when they ran.
    pub timings: Vec<(&'static str, f64)>,
}

#[derive(Clone)]
pub struct ProgramResult {
    pub steps: Vec<StepReport>,
    pub plan: Plan,
    pub routes: Vec<Vec<Vec3>>,
    /// The motion as the networks made it, and after the post-optimisation.
    pub raw: Vec<Pose>,
    pub refined: Vec<Pose>,
    pub labels: Vec<Action>,
    pub refine: RefineReport,
    /// (stage, seconds); a run that kept an earlier plan has no anchors and map entries.
    pub timings: Vec<(&'static str, f64)>,
    /// Whether the anchors and the map came from an earlier run.
    pub kept_plan: bool,
}

impl ProgramResult {
    pub fn anchors(&self) -> &[(usize, Anchor)] {
        &self.plan.anchors
    }

    pub fn reached(&self) -> usize {
        self.steps.iter().filter(|s| s.reached).count()
    }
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

/// Progress reports and the cancellation check of one run.
struct Monitor<'f, P, C> {
    progress: &'f mut P,
    cancel: &'f C,
}

impl<P: FnMut(Progress), C: Fn() -> bool> Monitor<'_, P, C> {
    fn check(&mut self, stage: Stage, fraction: f32) -> Result<(), RunError> {
        (self.progress)(Progress { stage, fraction });
        if (self.cancel)() { Err(RunError::Cancelled) } else { Ok(()) }
    }
}

/// The anchors of every step and the neural map (the first two stages).
pub async fn plan(
    inp: &Inputs<'_>,
    ctx: &Context<'_>,
    mut progress: impl FnMut(Progress),
    cancel: impl Fn() -> bool,
) -> Result<Plan, RunError> {
    let mut m = Monitor { progress: &mut progress, cancel: &cancel };
    let mut timings = Vec::new();
    let t0 = web_time::Instant::now();
    let mut anchors = Vec::new();
    let mut anchor_errors = Vec::new();
    for (i, step) in inp.steps.iter().enumerate() {
        m.check(Stage::Anchors, i as f32 / inp.steps.len() as f32)?;
        crate::par::yield_now().await;
        match anchor::place(ctx, step, stage_seed(inp.seed, Stage::Anchors, i as u64)).await {
            Ok(a) => anchors.push((i, a)),
            Err(e) => anchor_errors.push((i, e.to_string())),
        }
    }
    timings.push((Stage::Anchors.name(), t0.elapsed().as_secs_f64()));
    m.check(Stage::Map, 0.0)?;
    let t0 = web_time::Instant::now();
    let map = mapper::neural_map(ctx, stage_seed(inp.seed, Stage::Map, 0)).await?;
    timings.push((Stage::Map.name(), t0.elapsed().as_secs_f64()));
    Ok(Plan { anchors, anchor_errors, map, timings })
}

/// Runs the program (see the module docs). `on_motion` receives the motion made so far after each
/// piece, so playback can start before the end.
pub async fn run(
    inp: &Inputs<'_>,
    mut progress: impl FnMut(Progress),
    cancel: impl Fn() -> bool,
    on_motion: impl FnMut(&[Pose]),
) -> Result<ProgramResult, RunError> {
    let ctx = Context::prepare(inp.scene, inp.analysis, inp.model, inp.networks, inp.compute).await;
    let plan = plan(inp, &ctx, &mut progress, &cancel).await?;
    walk(inp, plan, false, progress, cancel, on_motion).await
}

/// Re-runs only the routes, the motion and the refinement of `inp` on an earlier run's `plan`
/// (its anchors and map are kept as they are), e.g. after the avoided cells changed. `earlier_take`:
/// the plan came from another take, so its timings are not this run's and the result says it kept it.
pub async fn replan_routes(
    inp: &Inputs<'_>,
    plan: Plan,
    earlier_take: bool,
    progress: impl FnMut(Progress),
    cancel: impl Fn() -> bool,
    on_motion: impl FnMut(&[Pose]),
) -> Result<ProgramResult, RunError> {
    walk(inp, plan, earlier_take, progress, cancel, on_motion).await
}

/// The stages after the plan: per leg the route and its pieces, then the post-optimisation.
async fn walk(
    inp: &Inputs<'_>,
    plan: Plan,
    kept_plan: bool,
    mut progress: impl FnMut(Progress),
    cancel: impl Fn() -> bool,
    mut on_motion: impl FnMut(&[Pose]),
) -> Result<ProgramResult, RunError> {
    let mut m = Monitor { progress: &mut progress, cancel: &cancel };
    let mut timings = if kept_plan { Vec::new() } else { plan.timings.clone() };
    let mut reports: Vec<StepReport> = inp
        .steps
        .iter()
        .map(|s| StepReport { step: s.spec.to_string(), reached: false, error: None, frame: None })
        .collect();
    for (i, e) in &plan.anchor_errors {
        reports[*i].error = Some(e.clone());
    }
    let grid = if inp.avoid.is_empty() {
        inp.analysis.walkable.clone()
    } else {
        path::with_avoided(&inp.analysis.walkable, inp.avoid)
    };
    let floor = inp.analysis.floor.height;
    let start = motion::standing_at(inp.networks, &inp.start, floor, stage_seed(inp.seed, Stage::Motion, u64::MAX))?;
    let mut poses: Vec<Pose> = vec![start.clone()];
    let mut labels: Vec<Action> = vec![Action::Stand];
    let mut routes = Vec::new();
    // Per frame, whether it holds a step's anchor (the refinement keeps those where they are).
    let mut anchored: Vec<bool> = Vec::new();
    let (mut path_seconds, motion_started) = (0.0, web_time::Instant::now());
    let legs = plan.anchors.len().max(1) as f32;
    for (leg, (step_index, anchor)) in plan.anchors.iter().enumerate() {
        m.check(Stage::Motion, leg as f32 / legs)?;
        let t0 = web_time::Instant::now();
        let current = poses.last().cloned().unwrap_or_else(|| start.clone());
        let route = path::route(inp.analysis, &grid, Some(&plan.map), &current, &anchor.pose);
        path_seconds += t0.elapsed().as_secs_f64();
        let route = match route {
            Ok(r) => r,
            Err(e) => {
                reports[*step_index].error = Some(e.to_string());
                continue;
            }
        };
        let action = inp.steps[*step_index].spec.action;
        let bounds = motion::pieces(&route);
        for (k, (s0, s1)) in bounds.iter().enumerate() {
            let last = k + 1 == bounds.len();
            let seed = stage_seed(inp.seed, Stage::Motion, (leg as u64) << 16 | k as u64);
            let from = poses.last().cloned().unwrap_or_else(|| start.clone());
            let end = if last {
                anchor.pose.clone()
            } else {
                motion::intermediate_anchor(inp.networks, &route, *s1, floor, seed ^ 1)?
            };
            let samples = motion::piece_path(&route, *s0, *s1, last.then(|| anchor.pose.heading()));
            let mut frames = motion::piece(inp.networks, &from, &end, &samples, seed)?;
            if last {
                motion::land(&mut frames, &anchor.pose);
            }
            labels.extend(motion::piece_labels(frames.len(), last, action));
            poses.extend(frames);
            on_motion(&poses);
            crate::par::yield_now().await;
            m.check(Stage::Motion, (leg as f32 + (k + 1) as f32 / bounds.len() as f32) / legs)?;
        }
        reports[*step_index].frame = Some(poses.len());
        reports[*step_index].reached = true;
        anchored.resize(poses.len(), false);
        anchored.extend(std::iter::repeat_n(true, HOLD_FRAMES));
        let held = anchor.pose.clone();
        poses.extend(std::iter::repeat_n(held, HOLD_FRAMES));
        labels.extend(std::iter::repeat_n(action.pose_action(), HOLD_FRAMES));
        on_motion(&poses);
        routes.push(route);
    }
    // Route planning ran inside the motion loop: report it apart, not twice.
    timings.push((Stage::Paths.name(), path_seconds));
    timings.push((Stage::Motion.name(), motion_started.elapsed().as_secs_f64() - path_seconds));
    if !reports.iter().any(|r| r.reached) {
        let why: Vec<String> =
            reports.iter().map(|r| format!("{}: {}", r.step, r.error.as_deref().unwrap_or("?"))).collect();
        return Err(RunError::NothingDone(why.join("; ")));
    }

    m.check(Stage::Refine, 0.0)?;
    crate::par::yield_now().await;
    let t0 = web_time::Instant::now();
    let mut refined = poses.clone();
    let contacts = feet::on_floor(&inp.model.skeleton, &refined, floor).contacts();
    anchored.resize(poses.len(), false);
    let report = refine::refine(inp.model, inp.analysis, &mut refined, &contacts, &anchored, &RefineOptions::default());
    timings.push((Stage::Refine.name(), t0.elapsed().as_secs_f64()));
    (m.progress)(Progress { stage: Stage::Refine, fraction: 1.0 });
    Ok(ProgramResult { steps: reports, plan, routes, raw: poses, refined, labels, refine: report, timings, kept_plan })
}

/// A standing start for a character: the rest pose on the walkable cell nearest `near`.
pub fn standing_start(model: &BodyModel, analysis: &SceneAnalysis, near: Vec3, heading: f32) -> Option<Pose> {
    let (i, j) = path::nearest_walkable(&analysis.walkable, near, 30)?;
    let c = analysis.walkable.cell_center(i, j);
    let mut p = Pose::rest(&model.skeleton).with_heading(heading);
    p.root = Vec3::new(c.x, p.root.y + analysis.floor.height, c.z);
    Some(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stage_seeds_differ_by_stage_and_index_and_repeat() {
        let a = stage_seed(3, Stage::Anchors, 0);
        assert_eq!(a, stage_seed(3, Stage::Anchors, 0));
        assert_ne!(a, stage_seed(3, Stage::Anchors, 1));
        assert_ne!(a, stage_seed(3, Stage::Map, 0));
        assert_ne!(a, stage_seed(4, Stage::Anchors, 0));
    }
}
