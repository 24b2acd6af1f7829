//! One character's action program, as a sequence of the stages: per step an anchor
//! ([`anchor::place`]), the neural map ([`mapper::neural_map`]), per leg a route ([`path::route`])
//! cut into pieces with intermediate anchors and 60 frames per piece ([`motion::piece`]), then the
//! post-optimisation ([`refine::refine`]). This file only orders them, reports progress, checks
//! cancellation and hands out the motion as each piece is made. The first leg comes first: its anchor
//! and the map, then its motion, and each later anchor just before its leg, so that playback starts
//! while the rest is planned.
//!
//! Every stage draws from its own seed ([`stage_seed`]), so a stage can be re-run alone: [`walk`]
//! takes the [`Plan`] (anchors and map) of an earlier run and re-plans only the routes and the
//! motion (the app does this when the user paints a region to avoid). A step that cannot be done
//! (nothing fits, unreachable) is reported and skipped; the rest still runs.

use std::sync::Arc;

use glam::Vec3;
use serde::Serialize;

use super::anchor::{self, Anchor, AnchorMethod};
use super::context::Context;
use super::duck;
use super::mapper::{self, NeuralMap};
use super::matching::{self, Placed as PlacedClip, Played, Walker};
use super::motion::{self, HOLD_FRAMES};
use super::path::{self, RouteError};
use super::path_refiner;
use super::pull::{self, Pull};
use super::refine::{self, RefineOptions, RefineReport};
use super::steps::{Step, StepAction};
use super::synthesizer;
use crate::body::{BodyModel, Pose};
use crate::gpu::Compute;
use crate::motion::clip::{Action, FPS};
use crate::motion::{feet, ik};
use crate::scene::{Scene, SceneAnalysis, WalkableGrid};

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

/// Where the frames between anchors come from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionBase {
    /// Motion matching over the real clips ([`matching`]), entries into and exits from the held
    /// poses on real and derived transition clips.
    Matching,
    /// Motion matching along the route as the Path Refiner refines it ([`path_refiner`]): the
    /// paper's Path Refiner on top of the real clips, one sampled trajectory per piece.
    RefinedMatching,
    /// Motion matching along the planned route, the upper body styled by the Motion Synthesizer
    /// ([`synthesizer`]): the paper's "Ours*", without the Path Refiner.
    SynthesizedMatching,
    /// Both networks on top of the real clips: the refined route walked, the upper body styled.
    #[default]
    Full,
    /// The paper's pipeline as trained here: intermediate anchors from the pose CVAE and 60-frame
    /// pieces from the transformer CVAE ([`motion::piece`]).
    Network,
}

impl MotionBase {
    pub const ALL: [MotionBase; 5] = [
        MotionBase::Matching,
        MotionBase::RefinedMatching,
        MotionBase::SynthesizedMatching,
        MotionBase::Full,
        MotionBase::Network,
    ];

    /// The base called `name` ([`MotionBase::name`]).
    pub fn from_name(name: &str) -> Option<MotionBase> {
        MotionBase::ALL.into_iter().find(|b| b.name() == name)
    }

    pub fn name(self) -> &'static str {
        match self {
            MotionBase::Matching => "matching",
            MotionBase::RefinedMatching => "refined",
            MotionBase::SynthesizedMatching => "synthesized",
            MotionBase::Full => "full",
            MotionBase::Network => "network",
        }
    }

    /// Whether the walker walks the Path Refiner's route instead of the planned one.
    pub fn refines_paths(self) -> bool {
        matches!(self, MotionBase::RefinedMatching | MotionBase::Full)
    }

    /// Whether the Motion Synthesizer styles the walk's upper body.
    pub fn synthesizes(self) -> bool {
        matches!(self, MotionBase::SynthesizedMatching | MotionBase::Full)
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
    /// The routes walked (the refined ones where [`MotionBase::refines_paths`]), and as planned.
    pub routes: Vec<Vec<Vec3>>,
    pub planned: Vec<Vec<Vec3>>,
    /// The motion as the networks made it, and after the post-optimisation.
    pub raw: Vec<Pose>,
    pub refined: Vec<Pose>,
    pub labels: Vec<Action>,
    pub refine: RefineReport,
    /// (stage, seconds); a run that kept an earlier plan has no anchors and map entries.
    pub timings: Vec<(&'static str, f64)>,
    /// Whether the anchors and the map came from an earlier run.
    pub kept_plan: bool,
    /// The walking style the matching base played (the one asked for, or drawn for "any").
    pub style: Option<String>,
    /// The chairs it pulled out, in order ([`pull`]).
    pub pulls: Vec<Pull>,
    /// Each walked step's anchor where the body took it: moved with the chair pulled out under it,
    /// or placed with the chair unmoved where the pull it was placed for was not made.
    pub sat: Vec<(usize, Pose)>,
}

impl ProgramResult {
    pub fn anchors(&self) -> &[(usize, Anchor)] {
        &self.plan.anchors
    }

    pub fn reached(&self) -> usize {
        self.steps.iter().filter(|s| s.reached).count()
    }

    /// Each anchor's pose as taken ([`ProgramResult::sat`]), as placed for a step not walked.
    pub fn anchor_poses(&self) -> Vec<(usize, Pose)> {
        let sat = |i: usize| self.sat.iter().find(|(j, _)| *j == i).map(|(_, p)| p.clone());
        self.plan.anchors.iter().map(|(i, a)| (*i, sat(*i).unwrap_or_else(|| a.pose.clone()))).collect()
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
    pub base: MotionBase,
    pub anchors: AnchorMethod,
    /// The walking style of the matching base's clips (`None`: any).
    pub style: Option<&'a str>,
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

/// The first anchors (up to the first step that gets one) and the neural map: what the first leg
/// needs. The walk places each later anchor just before its leg, so the first piece plays while the
/// rest of the program is still being planned; each anchor has its own seed, so the order changes
/// nothing.
async fn plan_first(
    inp: &Inputs<'_>,
    ctx: &Context<'_>,
    m: &mut Monitor<'_, impl FnMut(Progress), impl Fn() -> bool>,
) -> Result<Plan, RunError> {
    let mut placed = Placed::default();
    let mut seconds = 0.0;
    for i in 0..inp.steps.len() {
        seconds += place_anchor(inp, ctx, inp.scene, i, &mut placed, m).await?;
        if !placed.anchors.is_empty() {
            break;
        }
    }
    m.check(Stage::Map, 0.0)?;
    let t0 = web_time::Instant::now();
    let map = mapper::neural_map(ctx, stage_seed(inp.seed, Stage::Map, 0)).await?;
    let timings = vec![(Stage::Anchors.name(), seconds), (Stage::Map.name(), t0.elapsed().as_secs_f64())];
    Ok(Plan { anchors: placed.anchors, anchor_errors: placed.anchor_errors, map, timings })
}

/// The anchors placed so far, and why the steps without one have none.
#[derive(Default)]
struct Placed {
    anchors: Vec<(usize, Anchor)>,
    anchor_errors: Vec<(usize, String)>,
}

/// Places step `i`'s anchor into `placed` (or its error), in `scene` as `ctx` analysed it; returns the
/// seconds it took.
async fn place_anchor(
    inp: &Inputs<'_>,
    ctx: &Context<'_>,
    scene: &Scene,
    i: usize,
    placed: &mut Placed,
    m: &mut Monitor<'_, impl FnMut(Progress), impl Fn() -> bool>,
) -> Result<f64, RunError> {
    m.check(Stage::Anchors, i as f32 / inp.steps.len() as f32)?;
    crate::par::yield_now().await;
    let t0 = web_time::Instant::now();
    let seed = stage_seed(inp.seed, Stage::Anchors, i as u64);
    match anchor::place(ctx, &inp.steps[i], seed).await {
        // The network base walks into the anchor as placed: it pulls no chair.
        Ok(a) if inp.base == MotionBase::Network => placed.anchors.push((i, a)),
        Ok(a) => placed.anchors.push((i, pulled_first(inp, ctx, scene, i, a, seed).await)),
        Err(e) => placed.anchor_errors.push((i, e.to_string())),
    }
    Ok(t0.elapsed().as_secs_f64())
}

/// A sit on a chair pushed in so far that its anchor turned from the seat's front or put a limb in
/// the furniture ([`pull::pressed`]) placed again with the chair pulled back, the least pull after
/// which it faces the front with its limbs clear ([`pull::PullFirst`]); `anchor` where none does.
/// A person pulls the chair out rather than sit sideways to a table too low for the knees.
async fn pulled_first(
    inp: &Inputs<'_>,
    ctx: &Context<'_>,
    scene: &Scene,
    i: usize,
    anchor: Anchor,
    seed: u64,
) -> Anchor {
    let (skel, step) = (&inp.model.skeleton, &inp.steps[i]);
    if step.spec.action != StepAction::Sit {
        return anchor;
    }
    let Some(chair) = pull::chair_under(ctx.analysis, skel, &anchor.pose, &step.objects) else { return anchor };
    if !pull::pressed(ctx.analysis, skel, &anchor.pose, chair.1) {
        return anchor;
    }
    for (offset, scene, analysis) in pull::pulled_back(scene, ctx.analysis, chair, 0.0) {
        let reach = path::reachable_from(&analysis.walkable, inp.start.root);
        let moved = Context::moved(ctx, &scene, &analysis, reach).await;
        let Ok(a) = anchor::place(&moved, step, seed).await else { continue };
        let same_chair = pull::chair_under(&analysis, skel, &a.pose, &step.objects).is_some_and(|c| c.0 == chair.0);
        if same_chair && !pull::pressed(&analysis, skel, &a.pose, chair.1) {
            let pose = pull::moved(&a.pose, -offset);
            let first = pull::PullFirst { object: chair.0, offset, unpulled: Box::new(anchor) };
            return Anchor { pose, pull_first: Some(first), ..a };
        }
        crate::par::yield_now().await;
    }
    anchor
}

/// Runs the program (see the module docs). `on_motion` receives the motion made so far after each
/// piece, and the chairs pulled out in it, so playback can start before the end.
pub async fn run(
    inp: &Inputs<'_>,
    mut progress: impl FnMut(Progress),
    cancel: impl Fn() -> bool,
    on_motion: impl FnMut(&[Pose], &[Pull]),
) -> Result<ProgramResult, RunError> {
    let mut ctx = Context::prepare(inp.scene, inp.analysis, inp.model, inp.networks, inp.compute).await;
    ctx.anchors = inp.anchors;
    ctx.reach = Some(path::reachable_from(&inp.analysis.walkable, inp.start.root));
    let plan = plan_first(inp, &ctx, &mut Monitor { progress: &mut progress, cancel: &cancel }).await?;
    walk(inp, plan, Planning::AsItGoes(&ctx), progress, cancel, on_motion).await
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
    on_motion: impl FnMut(&[Pose], &[Pull]),
) -> Result<ProgramResult, RunError> {
    walk(inp, plan, Planning::Kept { earlier_take }, progress, cancel, on_motion).await
}

/// Where the walk's anchors come from.
enum Planning<'c> {
    /// All in the plan already; `earlier_take`: it came from another take (its timings are not this run's).
    Kept { earlier_take: bool },
    /// The plan holds the first; the rest are placed as the walk reaches their steps.
    AsItGoes(&'c Context<'c>),
}

/// The stages after the plan: per leg (its anchor first, when placed as it goes) the route and its
/// pieces, then the post-optimisation.
async fn walk(
    inp: &Inputs<'_>,
    mut plan: Plan,
    planning: Planning<'_>,
    mut progress: impl FnMut(Progress),
    cancel: impl Fn() -> bool,
    mut on_motion: impl FnMut(&[Pose], &[Pull]),
) -> Result<ProgramResult, RunError> {
    let mut m = Monitor { progress: &mut progress, cancel: &cancel };
    let kept_plan = matches!(planning, Planning::Kept { earlier_take: true });
    let mut reports: Vec<StepReport> = inp
        .steps
        .iter()
        .map(|s| StepReport { step: s.spec.to_string(), reached: false, error: None, frame: None })
        .collect();
    // Only the floor the start walks to: a get-up that stood in a pocket the grid does not connect
    // (a gap between a chair and its table at an angle to the grid) had no route on (the studio turned 30
    // degrees), and a route from there began on the nearest cell of the pocket.
    let mut world = World {
        scene: inp.scene,
        first: inp.analysis,
        pulled: None,
        grid: walk_grid(inp.analysis, inp.avoid, inp.start.root),
    };
    let (mut pulls, mut sat): (Vec<Pull>, Vec<(usize, Pose)>) = (Vec::new(), Vec::new());
    let floor = inp.analysis.floor.height;
    let start = motion::standing_at(inp.networks, &inp.start, floor, stage_seed(inp.seed, Stage::Motion, u64::MAX))?;
    let mut out = Played::not_played(vec![start.clone()], [Action::Stand]);
    let (mut routes, mut planned) = (Vec::new(), Vec::new());
    // Per frame, whether it holds a step's anchor (the refinement keeps those where they are).
    let mut anchored: Vec<bool> = Vec::new();
    // The anchor the character holds now and its action (the matching base leaves it on a clip).
    let mut held: Option<(StepAction, Pose)> = None;
    let style = match inp.base {
        MotionBase::Network => None,
        _ => inp.style.map(str::to_string).or_else(|| {
            matching::any_style(inp.networks.matching(), stage_seed(inp.seed, Stage::Motion, u64::MAX - 1))
        }),
    };
    let loco =
        (inp.base != MotionBase::Network).then(|| matching::Locomotion::new(inp.networks.matching(), style.as_deref()));
    let (mut path_seconds, mut anchor_seconds, motion_started) = (0.0, 0.0, web_time::Instant::now());
    let legs = inp.steps.len().max(1) as f32;
    let mut placed =
        Placed { anchors: std::mem::take(&mut plan.anchors), anchor_errors: std::mem::take(&mut plan.anchor_errors) };
    let mut legs_done = 0;
    for step in 0..inp.steps.len() {
        if let Planning::AsItGoes(ctx) = planning
            && !placed.anchors.iter().any(|(i, _)| *i == step)
            && !placed.anchor_errors.iter().any(|(i, _)| *i == step)
        {
            // After a pull, in the scene as the pull left it: a stand at the sideboard behind a
            // chair pulled out stood in the chair.
            let here;
            let ctx = match &world.pulled {
                Some((scene, analysis)) => {
                    here = Context::moved(ctx, scene, analysis, world.grid.clone()).await;
                    &here
                }
                None => ctx,
            };
            anchor_seconds += place_anchor(inp, ctx, world.scene(), step, &mut placed, &mut m).await?;
            if let Some((_, a)) = placed.anchors.iter_mut().find(|(i, _)| *i == step) {
                a.after_pulls = pulls.len();
            }
        }
        if let Some((_, e)) = placed.anchor_errors.iter().find(|(i, _)| *i == step) {
            reports[step].error = Some(e.clone());
        }
        let Some((_, anchor)) = placed.anchors.iter().find(|(i, _)| *i == step).cloned() else { continue };
        let anchor = &anchor;
        // The leg's index among the steps with an anchor: its pieces' seeds.
        let leg = legs_done;
        legs_done += 1;
        m.check(Stage::Motion, step as f32 / legs)?;
        let action = inp.steps[step].spec.action;
        let seed = stage_seed(inp.seed, Stage::Motion, (leg as u64) << 16);
        let t0 = web_time::Instant::now();
        let leg_start = out.poses.len();
        let leg_result = match inp.base {
            MotionBase::Network => {
                let current = out.poses.last().cloned().unwrap_or_else(|| start.clone());
                let route = path::route(inp.analysis, &world.grid, Some(&plan.map), &current, &anchor.pose);
                path_seconds += t0.elapsed().as_secs_f64();
                match route {
                    Ok(route) => {
                        network_leg(inp, &route, anchor, action, leg, &mut out, &mut on_motion, &mut m).await?;
                        Ok((route.clone(), route, anchor.pose.clone(), anchor.pose.clone()))
                    }
                    Err(e) => Err(e),
                }
            }
            _ => {
                let targets = &inp.steps[step].objects;
                // An anchor placed on a chair pulled out since goes with it.
                let k = anchor.after_pulls.min(pulls.len());
                let placed_in = k.checked_sub(1).map_or(inp.analysis, |p| &*pulls[p].analysis);
                let anchor = &pull::moved_with(anchor, &pulls[k..], placed_in, &inp.model.skeleton);
                let on = Leg { inp, world: &world, map: &plan.map, loco: loco.as_ref(), seed, stand: &start };
                let leg = matching_leg(&on, anchor, (action, targets), held.take(), &mut out);
                leg.map(|(walked, route, pose, pulled, sat)| {
                    if let Some(p) = pulled {
                        world.pulled = Some((p.scene.clone(), p.analysis.clone()));
                        // From where the body stood to pull: the leg ends seated on the chair, off the
                        // walkable floor (from there the turned studio's next two steps had no floor).
                        world.grid = walk_grid(&p.analysis, inp.avoid, p.stood);
                        pulls.push(p);
                    }
                    (walked, route, pose, sat)
                })
            }
        };
        let (walked, route, pose, as_sat) = match leg_result {
            Ok(r) => r,
            Err(e) => {
                reports[step].error = Some(e.to_string());
                continue;
            }
        };
        reports[step].frame = Some(out.poses.len());
        reports[step].reached = true;
        sat.push((step, as_sat));
        anchored.resize(out.poses.len(), false);
        anchored.extend(std::iter::repeat_n(true, HOLD_FRAMES));
        out.extend(Played::not_played(
            vec![pose.clone(); HOLD_FRAMES],
            std::iter::repeat_n(action.pose_action(), HOLD_FRAMES),
        ));
        held = Some((action, pose));
        if inp.base != MotionBase::Network {
            // The clips' heads under what is low over a seat (a bunk's top bed), before they are shown.
            duck::duck_frames(world.analysis(), &inp.model.skeleton, &mut out.poses, leg_start);
        }
        on_motion(&out.poses, &pulls);
        crate::par::yield_now().await;
        routes.push(walked);
        planned.push(route);
    }
    let Played { mut poses, labels, contacts } = out;
    anchored.resize(poses.len(), false);
    if inp.base != MotionBase::Network {
        lock_between_anchors(&inp.model.skeleton, &mut poses, &contacts, &anchored, floor);
    }
    (plan.anchors, plan.anchor_errors) = (placed.anchors, placed.anchor_errors);
    if let (Planning::AsItGoes(_), Some((_, seconds))) = (&planning, plan.timings.first_mut()) {
        *seconds += anchor_seconds;
    }
    let mut timings = if kept_plan { Vec::new() } else { plan.timings.clone() };
    // Route planning and the later anchors ran inside the motion loop: report them apart, not twice.
    timings.push((Stage::Paths.name(), path_seconds));
    let motion_seconds = motion_started.elapsed().as_secs_f64() - path_seconds - anchor_seconds;
    timings.push((Stage::Motion.name(), motion_seconds));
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
    let options = RefineOptions::default();
    let resting = settled_on_furniture(&poses, &labels);
    // Each stretch in the scene as it stands then (before, between and after the pulls), the pulls'
    // frames held where they are: the hand stays on the chair, the stretches meet where they were.
    let mut held_still = anchored.clone();
    for p in &pulls {
        held_still[p.frames.clone()].fill(true);
    }
    let mut report = RefineReport::default();
    let cuts: Vec<usize> =
        std::iter::once(0).chain(pulls.iter().map(Pull::from_frame)).chain([refined.len()]).collect();
    for (k, span) in cuts.windows(2).enumerate() {
        let analysis = k.checked_sub(1).map_or(inp.analysis, |p| &*pulls[p].analysis);
        let r = span[0]..span[1];
        let part = refine::refine(
            inp.model,
            analysis,
            &mut refined[r.clone()],
            &contacts[r.clone()],
            &held_still[r.clone()],
            &resting[r],
            &options,
            &cancel,
        )
        .ok_or(RunError::Cancelled)?;
        report.add(part);
    }
    timings.push((Stage::Refine.name(), t0.elapsed().as_secs_f64()));
    (m.progress)(Progress { stage: Stage::Refine, fraction: 1.0 });
    Ok(ProgramResult {
        steps: reports,
        plan,
        routes,
        planned,
        raw: poses,
        refined,
        labels,
        refine: report,
        timings,
        kept_plan,
        style,
        pulls,
        sat,
    })
}

/// Planted feet stay where they were put down (the pull towards the route, the blends of the jumps
/// and the warps into the anchors would otherwise let them creep), between the held anchors: a held
/// pose is where the placing put it, and so are the frames landing in it (the last
/// [`motion::LANDING_FRAMES`]). A foot is planted where it is slow near the floor or where the clip
/// it was played from (`clip_contacts`, per frame) has it down.
fn lock_between_anchors(
    skel: &crate::body::Skeleton,
    poses: &mut [Pose],
    clip_contacts: &[[bool; 2]],
    anchored: &[bool],
    floor: f32,
) {
    let mut start = 0;
    while start < poses.len() {
        if anchored[start] {
            start += 1;
            continue;
        }
        let end = (start..poses.len()).find(|&t| anchored[t]).unwrap_or(poses.len());
        let free = if end < poses.len() { end.saturating_sub(motion::LANDING_FRAMES).max(start) } else { end };
        let hands_over = free < poses.len();
        let span = &mut poses[start..free];
        let tracks = feet::on_floor(skel, span, floor).with_clip_contacts(clip_contacts[start..free].to_vec());
        ik::lock_feet_until(skel, span, &tracks, 3, hands_over, ik::Knees::Facing);
        start = end;
    }
}

/// One leg of the network base: the route's pieces with intermediate anchors, 60 frames each.
#[allow(clippy::too_many_arguments)]
async fn network_leg<P: FnMut(Progress), C: Fn() -> bool>(
    inp: &Inputs<'_>,
    route: &[Vec3],
    anchor: &Anchor,
    action: StepAction,
    leg: usize,
    out: &mut Played,
    on_motion: &mut impl FnMut(&[Pose], &[Pull]),
    m: &mut Monitor<'_, P, C>,
) -> Result<(), RunError> {
    let floor = inp.analysis.floor.height;
    let bounds = motion::pieces(route);
    let legs = inp.steps.len().max(1) as f32;
    for (k, (s0, s1)) in bounds.iter().enumerate() {
        let last = k + 1 == bounds.len();
        let seed = stage_seed(inp.seed, Stage::Motion, (leg as u64) << 16 | k as u64);
        let from = out.poses[out.poses.len() - 1].clone();
        let end = if last {
            anchor.pose.clone()
        } else {
            motion::intermediate_anchor(inp.networks, route, *s1, floor, seed ^ 1)?
        };
        let samples = motion::piece_path(route, *s0, *s1, last.then(|| anchor.pose.heading()));
        let mut frames = motion::piece(inp.networks, &from, &end, &samples, seed)?;
        if last {
            motion::land(&mut frames, &anchor.pose);
        }
        let labels = motion::piece_labels(frames.len(), last, action);
        out.extend(Played::not_played(frames, labels));
        on_motion(&out.poses, &[]);
        crate::par::yield_now().await;
        m.check(Stage::Motion, (leg as f32 + (k + 1) as f32 / bounds.len() as f32) / legs)?;
    }
    Ok(())
}

/// The scene a program walks in now: as analysed, or as the pulls so far left it; and the walkable
/// floor of it that the character's start reaches, less the avoided cells.
struct World<'a> {
    scene: &'a Scene,
    first: &'a SceneAnalysis,
    pulled: Option<(Arc<Scene>, Arc<SceneAnalysis>)>,
    grid: WalkableGrid,
}

impl World<'_> {
    fn scene(&self) -> &Scene {
        self.pulled.as_ref().map_or(self.scene, |p| &p.0)
    }

    fn analysis(&self) -> &SceneAnalysis {
        self.pulled.as_ref().map_or(self.first, |p| &p.1)
    }
}

/// What every part of one leg of the matching base reads: the program's inputs, the scene it walks
/// in now, the neural map, the walking clips, the leg's seed and the character's standing pose at its
/// start (the pull's settled stance).
#[derive(Clone, Copy)]
struct Leg<'a> {
    inp: &'a Inputs<'a>,
    world: &'a World<'a>,
    map: &'a NeuralMap,
    loco: Option<&'a matching::Locomotion>,
    seed: u64,
    stand: &'a Pose,
}

/// The walkable floor of `analysis` reachable from `from`, less the cells in `avoid` (empty: none).
fn walk_grid(analysis: &SceneAnalysis, avoid: &[bool], from: Vec3) -> WalkableGrid {
    let grid = if avoid.is_empty() { analysis.walkable.clone() } else { path::with_avoided(&analysis.walkable, avoid) };
    path::reachable_from(&grid, from)
}

/// `f` of what entries and exits are placed against in `analysis`, walking on `grid`.
fn with_ground<T>(analysis: &SceneAnalysis, grid: &WalkableGrid, f: impl FnOnce(&matching::Ground<'_>) -> T) -> T {
    let walkable = |p: Vec3| grid.is_walkable(p);
    let through = |a: Vec3, b: Vec3| crate::eval::judge::passes_through(analysis, a, b).is_some();
    f(&matching::Ground { sdf: &analysis.sdf, through: &through, walkable: &walkable, floor: analysis.floor.height })
}

/// What a leg of the matching base leaves: the route walked, the route planned, the pose to hold,
/// the chair it pulled out, if any, and the anchor as it took it ([`ProgramResult::sat`]).
type MatchedLeg = (Vec<Vec3>, Vec<Vec3>, Pose, Option<Pull>, Pose);

/// One leg of the matching base: out of the pose held (its exit clip), along the route to where the
/// entry clip into the anchor starts (the anchor itself when there is none or that spot cannot be
/// reached; [`walk_route`]), into the anchor; returns the routes and the pose to hold
/// ([`matching::held_pose`]: the entry clip's last frame where the action bears on a surface, the
/// anchor for a reach). A sit whose entry has no clear placement, on a chair pushed in at a table,
/// first walks beside the chair and pulls it out ([`pull_chair`]); the rest of the leg plays in the
/// scene with the chair moved.
fn matching_leg(
    on: &Leg<'_>,
    anchor: &Anchor,
    (action, targets): (StepAction, &[usize]),
    held: Option<(StepAction, Pose)>,
    out: &mut Played,
) -> Result<MatchedLeg, RouteError> {
    let Leg { inp, world, map, loco, seed, .. } = *on;
    let db = &*inp.networks.matching_for(&inp.model.skeleton);
    let skel = &inp.model.skeleton;
    let floor = world.first.floor.height;
    if let Some((was, pose)) = held
        && let Some(exit) =
            with_ground(world.analysis(), &world.grid, |g| matching::exit(db, skel, &pose, was, g, seed ^ 2))
    {
        let (before, shown) = out.shown();
        let frames = exit.play(db, &inp.model.skeleton, before, shown, floor);
        out.extend(frames);
    }
    let entry_in = |a: &SceneAnalysis, grid: &WalkableGrid, pose: &Pose| {
        with_ground(a, grid, |g| matching::entry(db, skel, pose, action, g, seed ^ 3))
    };
    // Only a sit's, and only once: its leg bones' ray casts cost as much as placing the entry.
    let clear = |a: &SceneAnalysis, grid: &WalkableGrid, e: &PlacedClip| with_ground(a, grid, |g| e.clear(db, skel, g));
    let (mut walked_all, mut planned_all) = (Vec::new(), Vec::new());
    let mut entry = entry_in(world.analysis(), &world.grid, &anchor.pose);
    let (here, grid) = (world.analysis(), &world.grid);
    // On a chair a hand pulls, placed for a pull, or with no clear way in or out (the exit of a
    // chair 3-10 cm from a low table stood up with a thigh in it).
    let blocked = action == StepAction::Sit
        && pull::chair_under(here, skel, &anchor.pose, targets).is_some()
        && (anchor.pull_first.is_some()
            || entry.as_ref().is_some_and(|e| !clear(here, grid, e))
            || with_ground(here, grid, |g| matching::exit(db, skel, &anchor.pose, action, g, seed ^ 2))
                .is_some_and(|x| !clear(here, grid, &x)));
    let pulled = match blocked {
        true => {
            // The entry's standing start in the scene after a pull, where both the entry into the
            // anchor and the exit from it are clear.
            let clear_start = |a: &SceneAnalysis, g: &WalkableGrid, p: &Pose| {
                let e = entry_in(a, g, p).filter(|e| clear(a, g, e))?;
                let exit = with_ground(a, g, |gr| matching::exit(db, skel, p, action, gr, seed ^ 2));
                exit.is_some_and(|x| clear(a, g, &x)).then(|| e.start(db, floor).0)
            };
            let ways = (&mut walked_all, &mut planned_all);
            let least = anchor.pull_first.as_ref().map_or(0.0, |p| p.offset.length());
            pull_chair(on, (&anchor.pose, targets), least, out, ways, &clear_start)
        }
        false => None,
    };
    let (analysis, grid, anchor_pose) = match (&pulled, &anchor.pull_first) {
        (Some(p), _) => {
            let grid = walk_grid(&p.analysis, inp.avoid, p.stood);
            let pose = pull::moved(&anchor.pose, p.offset);
            entry = entry_in(&p.analysis, &grid, &pose);
            (&*p.analysis, std::borrow::Cow::Owned(grid), pose)
        }
        // Placed for a pull that cannot be made: the sit placed with the chair where it stands.
        (None, Some(first)) => {
            entry = entry_in(world.analysis(), &world.grid, &first.unpulled.pose);
            (world.analysis(), std::borrow::Cow::Borrowed(&world.grid), first.unpulled.pose.clone())
        }
        (None, None) => (world.analysis(), std::borrow::Cow::Borrowed(&world.grid), anchor.pose.clone()),
    };
    // The entry's start, when a body can stand there: the route goes there instead.
    let entry_start = entry.as_ref().map(|e| e.start(db, floor)).filter(|(p, _)| grid.is_walkable(*p));
    let current = out.poses[out.poses.len() - 1].clone();
    let goal = entry_start.map(|(p, yaw)| {
        let mut goal = current.with_heading(yaw);
        goal.root = Vec3::new(p.x, current.root.y, p.z);
        goal
    });
    let end_yaw = entry_start.map_or(anchor_pose.facing(), |(_, yaw)| yaw);
    let leg_start = out.poses.len();
    let (target, fallback) = match &goal {
        Some(g) => (g, Some(&anchor_pose)),
        None => (&anchor_pose, None),
    };
    // After a pull the short way into the chair is walked as checked ([`pull::steps_clear`]): the
    // shortest route, not the neural map's nor the Path Refiner's, whose sway took a shin through it.
    let map = pulled.is_none().then_some(map);
    let (walked, route) = walk_route(inp, analysis, &grid, map, target, fallback, end_yaw, loco, out, seed)?;
    walked_all.extend(walked);
    planned_all.extend(route);
    let held = match entry {
        Some(e) => {
            let (before, shown) = out.shown();
            let mut played = e.play(db, &inp.model.skeleton, before, shown, floor);
            let held = played.poses.last().map_or_else(
                || anchor_pose.clone(),
                |last| matching::held_pose(inp.model, analysis, targets, &anchor_pose, last, action),
            );
            motion::land(&mut played.poses, &held);
            out.extend(played);
            held
        }
        None => {
            // Turned towards the anchor on the spot first, so the landing does not spin the body.
            let (_, shown) = out.shown();
            let turn = matching::turn_on_spot(shown, matching::wrap(anchor_pose.facing() - shown.facing()));
            let turns = turn.len();
            out.extend(Played::not_played(turn, std::iter::repeat_n(Action::Stand, turns)));
            motion::land(&mut out.poses[leg_start..], &anchor_pose);
            anchor_pose.clone()
        }
    };
    Ok((walked_all, planned_all, held, pulled, anchor_pose))
}

/// The pull of the chair under `anchor` when one frees a clear way into it and out (`clear_start`
/// gives the entry's standing start, in the scene after the pull, on its walkable floor, the anchor
/// moved with the chair): the walk to beside the chair (its routes appended to `walked` and
/// `planned`) and the pull's frames played into `out`. `None` when the seat is no chair a hand
/// pulls, no pull frees its entry or no route goes to beside it (the leg then goes on unpulled).
fn pull_chair(
    on: &Leg<'_>,
    (anchor, targets): (&Pose, &[usize]),
    least: f32,
    out: &mut Played,
    (walked, planned): (&mut Vec<Vec3>, &mut Vec<Vec3>),
    clear_start: &dyn Fn(&SceneAnalysis, &WalkableGrid, &Pose) -> Option<Vec3>,
) -> Option<Pull> {
    let Leg { inp, world, map, loco, seed, stand } = *on;
    let skel = &inp.model.skeleton;
    let chair = pull::chair_under(world.analysis(), skel, anchor, targets)?;
    let from = out.poses[out.poses.len() - 1].root;
    let (entry_clear, way_clear) = (
        |after: &SceneAnalysis, offset: Vec3| {
            clear_start(after, &walk_grid(after, inp.avoid, from), &pull::moved(anchor, offset))
        },
        |after: &SceneAnalysis, spot: Vec3, start: Vec3| {
            let grid = walk_grid(after, inp.avoid, spot);
            let (mut a, mut b) = (Pose::rest(skel), Pose::rest(skel));
            (a.root, b.root) = (spot, start);
            path::route(after, &grid, None, &a, &b).is_ok_and(|r| pull::steps_clear(after, &r))
        },
    );
    let plan = pull::plan(world.scene(), world.analysis(), &world.grid, chair, from, least, entry_clear, way_clear)?;
    let mut goal = out.poses[out.poses.len() - 1].with_heading(plan.yaw);
    goal.root = Vec3::new(plan.spot.x, goal.root.y, plan.spot.z);
    let (w, p) =
        walk_route(inp, world.analysis(), &world.grid, Some(map), &goal, None, plan.yaw, loco, out, seed).ok()?;
    walked.extend(w);
    planned.extend(p);
    // A walk stops within 0.15-0.45 m of its end; the hand reaches the backrest from the spot only
    // (stopped 0.27 m wide of it, the wrist stayed 15-23 cm from the chair): the rest of the way as
    // a short walk.
    if out.shown().1.root.with_y(0.0).distance(plan.spot.with_y(0.0)) > SPOT_MISS
        && let Ok((w, p)) = walk_route(inp, world.analysis(), &world.grid, None, &goal, None, plan.yaw, loco, out, seed)
    {
        walked.extend(w);
        planned.extend(p);
    }
    // Facing along the chair, as the hold was chosen for: the walk arrives facing the way it went.
    let turn = matching::turn_on_spot(out.shown().1, matching::wrap(plan.yaw - out.shown().1.facing()));
    let turns = turn.len();
    out.extend(Played::not_played(turn, std::iter::repeat_n(Action::Stand, turns)));
    let begin = out.poses.len();
    // Settled on the spot as the hand reaches: what the walks left of the way, a shuffle.
    let arrived = out.shown().1;
    let mut standing = stand.with_heading(arrived.heading());
    standing.root = Vec3::new(plan.spot.x, stand.root.y, plan.spot.z);
    let (poses, moving) = pull::frames(skel, arrived, &standing, plan.hold, plan.offset, plan.arm);
    let n = poses.len();
    out.extend(Played::not_played(poses, std::iter::repeat_n(Action::Stand, n)));
    Some(Pull {
        object: chair.0,
        offset: plan.offset,
        frames: begin + moving.start..begin + moving.end,
        stood: plan.spot,
        scene: Arc::new(plan.scene),
        analysis: Arc::new(plan.analysis),
    })
}

/// Walks from the last pose of `out` along a route to `goal` (to `fallback` where none goes to
/// `goal`) on the neural `map`, refined by the Path Refiner where [`MotionBase::refines_paths`] (without
/// a map: the shortest route, walked as planned), styled by the Motion Synthesizer where
/// [`MotionBase::synthesizes`], arriving facing `end_yaw`: the route walked and the route planned.
#[allow(clippy::too_many_arguments)]
fn walk_route(
    inp: &Inputs<'_>,
    analysis: &SceneAnalysis,
    grid: &WalkableGrid,
    map: Option<&NeuralMap>,
    goal: &Pose,
    fallback: Option<&Pose>,
    end_yaw: f32,
    loco: Option<&matching::Locomotion>,
    out: &mut Played,
    seed: u64,
) -> Result<(Vec<Vec3>, Vec<Vec3>), RouteError> {
    let db = &*inp.networks.matching_for(&inp.model.skeleton);
    let skel = &inp.model.skeleton;
    let current = out.poses[out.poses.len() - 1].clone();
    let route = match path::route(analysis, grid, map, &current, goal) {
        Ok(r) => r,
        Err(e) => match fallback {
            Some(f) => path::route(analysis, grid, map, &current, f)?,
            None => return Err(e),
        },
    };
    let walked = if inp.base.refines_paths() && map.is_some() {
        path_refiner::refine(inp.networks, grid, &route, seed ^ 5).unwrap_or_else(|e| {
            log::warn!("path refiner: {e}; walking the planned route");
            route.clone()
        })
    } else {
        route.clone()
    };
    // A short way beside furniture starts facing where it goes: a walk that turned as it stepped swung
    // a shin through the chair just pulled out beside the body.
    let most = if map.is_some() { WALK_START_TURN } else { SHORT_WAY_START_TURN };
    let turn = facing_route(out.shown().1, &route, most);
    let turns = turn.len();
    out.extend(Played::not_played(turn, std::iter::repeat_n(Action::Stand, turns)));
    let (before, shown) = out.shown();
    if let Some(mut walker) = loco.and_then(|l| Walker::new(db, skel, l, before, shown, analysis.floor.height)) {
        let mut walk = walker.walk(&walked, Some(end_yaw)).0;
        if inp.base.synthesizes()
            && let Err(e) = synthesizer::stylise(inp.networks, shown, &mut walk.poses, &walk.labels, seed ^ 6)
        {
            log::warn!("motion synthesizer: {e}; the walk keeps the clips' upper body");
        }
        out.extend(walk);
    }
    Ok((walked, route))
}

/// Vertical root speed (m/s, over [`SETTLE_WINDOW`] frames either side) under which a body on a seat
/// or bed counts as settled on it, not getting on or off.
const SETTLED_SPEED: f32 = 0.25;
const SETTLE_WINDOW: usize = 3;

/// Per frame, whether the body rests on a seat or bed and is not rising from it or going down onto
/// it: the refinement's resting term brings those frames down onto their surface. On the way up from
/// a chair it held the pelvis down until the body jumped up (a 0.5 m knee pop in one frame).
fn settled_on_furniture(poses: &[Pose], labels: &[Action]) -> Vec<bool> {
    (0..poses.len())
        .map(|t| {
            let (a, b) = (t.saturating_sub(SETTLE_WINDOW), (t + SETTLE_WINDOW).min(poses.len() - 1));
            let speed = (poses[b].root.y - poses[a].root.y).abs() * FPS / (b - a).max(1) as f32;
            labels.get(t).is_some_and(|l| l.rests_on_furniture()) && speed < SETTLED_SPEED
        })
        .collect()
}

/// How far along a route (m) the way it goes is taken, and the most a walk may start turned from it.
const ROUTE_AHEAD: f32 = 0.3;
const WALK_START_TURN: f32 = std::f32::consts::FRAC_PI_2;
/// How far from the spot beside a chair a walk may stop before another short one takes the body
/// there (m): the pull's settling covers the rest.
const SPOT_MISS: f32 = 0.1;
/// The most a walk without the neural map ([`walk_route`]) may start turned from its route.
const SHORT_WAY_START_TURN: f32 = std::f32::consts::FRAC_PI_8;

/// The frames of a turn on the spot towards `route` when it starts more than `most` (radians) from
/// where `shown` faces (none otherwise): no walking clip turns round in place, and a walker sent to a
/// point 0.75 m behind it circled the bedroom for 12 s.
fn facing_route(shown: &Pose, route: &[Vec3], most: f32) -> Vec<Pose> {
    let ahead =
        route.iter().map(|p| Vec3::new(p.x - shown.root.x, 0.0, p.z - shown.root.z)).find(|d| d.length() > ROUTE_AHEAD);
    let Some(d) = ahead else { return Vec::new() };
    let angle = matching::wrap(d.x.atan2(d.z) - shown.facing());
    if angle.abs() <= most {
        return Vec::new();
    }
    matching::turn_on_spot(shown, angle)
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
    fn a_base_is_found_by_its_name() {
        for base in MotionBase::ALL {
            assert_eq!(MotionBase::from_name(base.name()), Some(base));
        }
        assert_eq!(MotionBase::from_name("linear"), None);
    }

    #[test]
    fn a_route_behind_the_body_is_faced_on_the_spot_first() {
        let mut shown = Pose::rest(crate::body::Skeleton::canonical());
        shown.root = Vec3::new(1.0, shown.root.y, 2.0);
        let behind = [Vec3::new(1.0, 0.0, 2.0), Vec3::new(1.1, 0.0, 1.2)];
        let turn = facing_route(&shown, &behind, WALK_START_TURN);
        let last = turn.last().expect("a turn");
        let d = behind[1] - shown.root;
        assert!(matching::wrap(last.facing() - d.x.atan2(d.z)).abs() < 1e-3, "faces the route at the end");
        assert!(turn.iter().all(|p| p.root == shown.root), "on the spot");
        let ahead = [Vec3::new(1.0, 0.0, 2.0), Vec3::new(1.5, 0.0, 3.0)];
        assert!(facing_route(&shown, &ahead, WALK_START_TURN).is_empty(), "a route ahead is walked at once");
    }

    #[test]
    fn stage_seeds_differ_by_stage_and_index_and_repeat() {
        let a = stage_seed(3, Stage::Anchors, 0);
        assert_eq!(a, stage_seed(3, Stage::Anchors, 0));
        assert_ne!(a, stage_seed(3, Stage::Anchors, 1));
        assert_ne!(a, stage_seed(3, Stage::Map, 0));
        assert_ne!(a, stage_seed(4, Stage::Anchors, 0));
    }
}
