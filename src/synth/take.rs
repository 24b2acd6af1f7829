//! A take: every character's program in one scene, planned one after the other so that none walks
//! through another ([`crowd`]: re-plan the routes around the conflicts, then wait), then each one's
//! contacts and metrics. Everything is told through an event sink as it happens, so a UI can play a
//! character's motion while the next one is planned; the CLI reads the returned [`Take`].

use std::sync::Arc;

use glam::Vec3;

pub use super::anchor::AnchorMethod;
use super::crowd;
use super::networks::Networks;
use super::program::{self, Inputs, MotionBase, Plan, ProgramResult, RunError, Stage};
use super::pull::Pull;
use super::steps::Step;
use crate::body::{BodyModel, Pose};
use crate::character::Character;
use crate::eval::judge::{self, MotionFigures, StepJudgement};
use crate::eval::report::{self, BodyMetrics, JudgeAt, Measured};
use crate::gpu::Compute;
use crate::motion::clip::Action;
use crate::motion::feet;
use crate::scene::{Scene, SceneAnalysis};

/// Every n-th frame the motion metrics skin the full mesh for.
const METRIC_STRIDE: usize = 5;
/// Seeds of the characters of one take are this far apart, so two identical programs differ.
const CHARACTER_SEED_STEP: u64 = 7919;

pub struct CharacterProgram {
    /// Empty: the character stands at its start.
    pub steps: Vec<Step>,
    pub start: Pose,
    /// The anchors and the map of an earlier take of the same program: only the routes, the motion
    /// and the refinement are made again (the avoided cells changed).
    pub keep: Option<Plan>,
    /// Walking style of the matching base (a Bandai-Namco style name); `None`: any.
    pub style: Option<String>,
    /// The user's character this one is ([`crate::character`]); `None`: the canonical body.
    pub body: Option<Arc<Character>>,
}

impl CharacterProgram {
    /// The body this character plans, collides and is measured with.
    pub fn model<'a>(&'a self, canonical: &'a BodyModel) -> &'a BodyModel {
        self.body.as_deref().map_or(canonical, |c| &c.body)
    }
}

pub struct TakeInputs<'a> {
    pub scene: &'a Scene,
    pub analysis: &'a SceneAnalysis,
    pub model: &'a BodyModel,
    pub networks: &'a Networks,
    pub compute: &'a Compute,
    pub characters: &'a [CharacterProgram],
    pub seed: u64,
    /// Per walkable cell, painted by the user; empty: none.
    pub avoid: &'a [bool],
    /// Compute each character's metrics (the full mesh skinned every 5th frame) after its take; off
    /// for callers that pool their own figures over many takes (`eval`).
    pub metrics: bool,
    pub base: MotionBase,
    /// The anchor-placing parts that run (Table 2's ablation; all by default).
    pub anchors: AnchorMethod,
}

/// One character's finished program in a take.
#[derive(Clone)]
pub struct CharacterTake {
    /// Its motions (and step frames, labels) already include `delay`.
    pub result: ProgramResult,
    /// Frames it waited at its start for the others to pass.
    pub delay: usize,
    pub replans: usize,
    /// Frames it still comes too close to someone after the re-plans and waits.
    pub conflicts: usize,
    /// Left, right foot planted per frame of the raw and of the refined motion (the contact discs).
    pub contacts_raw: Vec<[bool; 2]>,
    pub contacts_refined: Vec<[bool; 2]>,
}

#[derive(Clone, Debug, Default)]
pub struct CharacterMetrics {
    pub anchors: BodyMetrics,
    pub raw: BodyMetrics,
    pub refined: BodyMetrics,
    pub skating_raw: f32,
    pub skating_refined: f32,
    pub reached: usize,
    pub steps: usize,
    /// Network joints per frame of the refined motion: APD's input across takes.
    pub tracks: Vec<Vec<Vec3>>,
    /// Anchor pose vectors: anchor diversity's input across takes.
    pub anchor_vectors: Vec<Vec<f32>>,
    /// Each step as a person sees it on the played motion (`None`: not reached).
    pub judgements: Vec<Option<StepJudgement>>,
    /// The walking figures of the played motion.
    pub figures: MotionFigures,
}

pub enum TakeEvent {
    Progress {
        character: usize,
        stage: Stage,
        fraction: f32,
    },
    /// The motion made so far (raw), to play before the take is done, and the chairs it pulled out.
    Motion {
        character: usize,
        poses: Vec<Pose>,
        pulls: Vec<Pull>,
    },
    /// A character's finished program, or why it has none.
    Character {
        character: usize,
        outcome: Outcome,
    },
    Metrics {
        character: usize,
        metrics: Box<CharacterMetrics>,
    },
}

/// One character's finished program, or why it has none.
pub type Outcome = Result<Arc<CharacterTake>, String>;

/// What [`run`] returns: per character its outcome and, when it has a take, its metrics.
pub struct Take {
    pub characters: Vec<(Outcome, Option<CharacterMetrics>)>,
}

/// Shifts a finished program by `frames` of waiting at its start.
fn delay(mut r: ProgramResult, frames: usize) -> ProgramResult {
    if frames == 0 {
        return r;
    }
    r.raw = crowd::delayed(&r.raw, frames);
    r.refined = crowd::delayed(&r.refined, frames);
    r.labels = std::iter::repeat_n(Action::Stand, frames).chain(r.labels).collect();
    for s in &mut r.steps {
        s.frame = s.frame.map(|f| f + frames);
    }
    r.pulls = r.pulls.into_iter().map(|p| p.delayed(frames)).collect();
    r
}

/// One character's program, re-planned around the `placed` ones: the anchors and the map are made
/// once (or kept), only the routes are planned again.
async fn plan_around(
    inp: &TakeInputs<'_>,
    c: usize,
    cp: &CharacterProgram,
    placed: &[Vec<Pose>],
    emit: &dyn Fn(TakeEvent),
    cancelled: &dyn Fn() -> bool,
) -> Result<(ProgramResult, usize), RunError> {
    let seed = inp.seed.wrapping_add(c as u64 * CHARACTER_SEED_STEP);
    let mut avoid = inp.avoid.to_vec();
    fn inputs<'a>(inp: &TakeInputs<'a>, cp: &'a CharacterProgram, seed: u64, avoid: &'a [bool]) -> Inputs<'a> {
        Inputs {
            scene: inp.scene,
            analysis: inp.analysis,
            model: cp.model(inp.model),
            networks: inp.networks,
            compute: inp.compute,
            steps: &cp.steps,
            start: cp.start.clone(),
            seed,
            avoid,
            base: inp.base,
            anchors: inp.anchors,
            style: cp.style.as_deref(),
        }
    }
    let progress =
        |p: program::Progress| emit(TakeEvent::Progress { character: c, stage: p.stage, fraction: p.fraction });
    let on_motion =
        |m: &[Pose], p: &[Pull]| emit(TakeEvent::Motion { character: c, poses: m.to_vec(), pulls: p.to_vec() });
    let mut best = match &cp.keep {
        Some(plan) => {
            program::replan_routes(&inputs(inp, cp, seed, &avoid), plan.clone(), true, progress, cancelled, on_motion)
                .await?
        }
        None => program::run(&inputs(inp, cp, seed, &avoid), progress, cancelled, on_motion).await?,
    };
    let mut replans = 0;
    for _ in 0..crowd::REPLANS {
        let clashes = crowd::conflicts(&best.refined, placed);
        if clashes.is_empty() {
            break;
        }
        let positions: Vec<Vec3> = clashes.iter().map(|(_, p)| *p).collect();
        avoid = crowd::avoid_around(&inp.analysis.walkable, &avoid, &positions);
        replans += 1;
        let plan = best.plan.clone();
        let result = match program::replan_routes(
            &inputs(inp, cp, seed, &avoid),
            plan,
            best.kept_plan,
            progress,
            cancelled,
            on_motion,
        )
        .await
        {
            Ok(r) => r,
            Err(RunError::Cancelled) => return Err(RunError::Cancelled),
            // A re-plan that fails keeps the plan before it.
            Err(_) => break,
        };
        // Re-planning around someone must not cost a step the first plan reached.
        if result.reached() < best.reached() {
            break;
        }
        best = result;
    }
    Ok((best, replans))
}

/// Runs the take (see the module docs). `cancelled` is polled between units of work; a cancelled
/// take returns [`RunError::Cancelled`], a character that fails is reported and the others go on.
pub async fn run(
    inp: &TakeInputs<'_>,
    emit: &dyn Fn(TakeEvent),
    cancelled: &dyn Fn() -> bool,
) -> Result<Take, RunError> {
    // The motions of the characters planned so far, as they will play: obstacles in time.
    let mut placed: Vec<Vec<Pose>> = Vec::new();
    let mut characters = Vec::new();
    for (c, cp) in inp.characters.iter().enumerate() {
        // On the web: let the page draw the last character's take before the next one starts.
        crate::par::yield_now().await;
        let fail = |why: String, placed: &mut Vec<Vec<Pose>>, characters: &mut Vec<_>| {
            placed.push(vec![cp.start.clone()]);
            emit(TakeEvent::Character { character: c, outcome: Err(why.clone()) });
            characters.push((Err(why), None));
        };
        if cp.steps.is_empty() {
            fail("no steps: it stands at its start".into(), &mut placed, &mut characters);
            continue;
        }
        let (result, replans) = match plan_around(inp, c, cp, &placed, emit, cancelled).await {
            Ok(r) => r,
            Err(RunError::Cancelled) => return Err(RunError::Cancelled),
            Err(e) => {
                fail(e.to_string(), &mut placed, &mut characters);
                continue;
            }
        };
        // Still in someone's way: wait at the start, a second more per try.
        let mut wait = 0;
        while wait < crowd::MAX_WAITS * crowd::WAIT_FRAMES
            && !crowd::conflicts(&crowd::delayed(&result.refined, wait), &placed).is_empty()
        {
            wait += crowd::WAIT_FRAMES;
        }
        let result = delay(result, wait);
        let conflicts = crowd::conflicts(&result.refined, &placed).len();
        placed.push(result.refined.clone());
        let floor = inp.analysis.floor.height;
        let model = cp.model(inp.model);
        let take = Arc::new(CharacterTake {
            contacts_raw: feet::on_floor(&model.skeleton, &result.raw, floor).contacts(),
            contacts_refined: feet::on_floor(&model.skeleton, &result.refined, floor).contacts(),
            result,
            delay: wait,
            replans,
            conflicts,
        });
        // The take plays first; its metrics (the full mesh skinned at every 5th frame) follow.
        emit(TakeEvent::Character { character: c, outcome: Ok(take.clone()) });
        crate::par::yield_now().await;
        let metrics = inp.metrics.then(|| character_metrics(model, inp.analysis, &measured(&take.result, &cp.steps)));
        if let Some(m) = &metrics {
            emit(TakeEvent::Metrics { character: c, metrics: Box::new(m.clone()) });
        }
        characters.push((Ok(take), metrics));
        if cancelled() {
            return Err(RunError::Cancelled);
        }
    }
    Ok(Take { characters })
}

/// A program's result (of `steps`) as the figures read it.
pub fn measured<'a>(r: &'a ProgramResult, steps: &[Step]) -> Measured<'a> {
    Measured {
        anchors: r
            .anchor_poses()
            .into_iter()
            .map(|(i, pose)| (pose, r.steps.get(i).and_then(|s| s.frame).unwrap_or(0)))
            .collect(),
        raw: &r.raw,
        refined: &r.refined,
        steps: r.steps.len(),
        reached: r.reached(),
        timings: &r.timings,
        judged: steps
            .iter()
            .zip(&r.steps)
            .map(|(s, report)| JudgeAt {
                expect: s.spec.action.expect(),
                targets: s.objects.clone(),
                frame: report.frame.filter(|_| report.reached),
            })
            .collect(),
        moved: super::pull::changes(&r.pulls),
    }
}

/// The paper's metrics of one character's take (DESIGN.md, "Metrics").
pub fn character_metrics(model: &BodyModel, analysis: &SceneAnalysis, m: &Measured<'_>) -> CharacterMetrics {
    CharacterMetrics {
        anchors: report::anchor_metrics(model, analysis, &[m]),
        raw: report::body_metrics_in(model, &[(m.scenes(analysis), m.raw)], METRIC_STRIDE),
        refined: report::body_metrics_in(model, &[(m.scenes(analysis), m.refined)], METRIC_STRIDE),
        skating_raw: report::foot_skating(model, analysis, m.raw),
        skating_refined: report::foot_skating(model, analysis, m.refined),
        reached: m.reached,
        steps: m.steps,
        tracks: report::joint_tracks(model, m.refined),
        anchor_vectors: m.anchors.iter().map(|(p, _)| report::anchor_vector(p)).collect(),
        judgements: report::judge_steps(model, analysis, m, m.refined),
        figures: judge::motion_figures_in(&m.scenes(analysis), &model.skeleton, m.refined),
    }
}

#[cfg(test)]
mod tests {
    use std::sync::{Mutex, OnceLock};

    use super::*;
    use crate::nn::Backend;
    use crate::scene::{AnalysisOptions, procedural};
    use crate::synth::steps;

    /// The default scene, its analysis and the networks, made once for the tests of this module.
    fn fixture() -> &'static (Scene, SceneAnalysis, Networks) {
        static F: OnceLock<(Scene, SceneAnalysis, Networks)> = OnceLock::new();
        F.get_or_init(|| {
            let scene = procedural::default_scene();
            let analysis =
                crate::scene::analyse(Arc::new(scene.clone()), AnalysisOptions::default(), |_| {}, || false).unwrap();
            let networks = Networks::load(Backend::Builtin).expect("models/ holds the trained networks");
            (scene, analysis, networks)
        })
    }

    fn programs(texts: &[&str], analysis: &SceneAnalysis, centre: Vec3) -> Vec<CharacterProgram> {
        let spots = analysis.walkable.start_spots(centre, &vec![None; texts.len()]);
        texts
            .iter()
            .zip(&spots)
            .map(|(p, spot)| CharacterProgram {
                steps: steps::resolve(&steps::parse(p).unwrap(), analysis).unwrap(),
                start: program::standing_start(BodyModel::canonical(), analysis, *spot, 0.0).unwrap(),
                keep: None,
                style: None,
                body: None,
            })
            .collect()
    }

    fn inputs<'a>(
        f: &'a (Scene, SceneAnalysis, Networks),
        compute: &'a Compute,
        characters: &'a [CharacterProgram],
        avoid: &'a [bool],
    ) -> TakeInputs<'a> {
        let (scene, analysis, networks) = f;
        TakeInputs {
            scene,
            analysis,
            model: BodyModel::canonical(),
            networks,
            compute,
            characters,
            seed: 4,
            avoid,
            metrics: true,
            base: MotionBase::default(),
            anchors: AnchorMethod::default(),
        }
    }

    /// Three characters with programs in one take: each reaches its steps, none ends up walking
    /// through another (the re-plans and waits leave no conflicting frame), events come per character.
    #[test]
    fn three_characters_run_in_one_take_without_meeting() {
        let f = fixture();
        // No character's goal is beside another's (a body standing at table_1 may stand where chair_1's
        // sitter must pass, and one that stays cannot be waited out).
        let texts = ["sit@sofa_1; stand@shelf_1", "lie@bed_1; sit@chair_1", "stand@desk_1; sit@armchair_1"];
        let characters = programs(&texts, &f.1, f.0.bounds().center());
        let compute = Compute::cpu_only();
        let events = Mutex::new(Vec::new());
        let take = pollster::block_on(run(
            &inputs(f, &compute, &characters, &[]),
            &|e| events.lock().unwrap().push(e),
            &|| false,
        ))
        .expect("the take runs");
        assert_eq!(take.characters.len(), 3);
        for (outcome, metrics) in &take.characters {
            let t = outcome.as_ref().unwrap_or_else(|e| panic!("a character failed: {e}"));
            assert!(t.result.steps.iter().all(|s| s.reached), "{:?}", t.result.steps);
            assert_eq!(t.conflicts, 0, "frames too close to another character");
            assert_eq!(t.contacts_refined.len(), t.result.refined.len());
            assert!(metrics.as_ref().is_some_and(|m| m.reached == t.result.steps.len()));
            // The network's samples of one piece differ, and by less than a body's size.
            let (networks, floor) = (&f.2, f.1.floor.height);
            let apd =
                crate::synth::motion::piece_apd(networks, crate::body::Skeleton::canonical(), &t.result, floor, 3)
                    .unwrap();
            assert!(apd.is_some_and(|a| a > 0.005 && a < 1.0), "piece APD {apd:?}");
        }
        let events = events.into_inner().unwrap();
        assert_eq!(events.iter().filter(|e| matches!(e, TakeEvent::Character { outcome: Ok(_), .. })).count(), 3);
        assert_eq!(events.iter().filter(|e| matches!(e, TakeEvent::Metrics { .. })).count(), 3);
    }

    /// A take of `sit@chair_1` in `f`, and that chair's index.
    fn sit_on_chair_1(f: &(Scene, SceneAnalysis, Networks)) -> (Take, usize) {
        let characters = programs(&["sit@chair_1"], &f.1, f.0.bounds().center());
        let compute = Compute::cpu_only();
        let take = pollster::block_on(run(&inputs(f, &compute, &characters, &[]), &|_| {}, &|| false)).unwrap();
        (take, f.0.objects.iter().position(|o| o.name == "chair_1").unwrap())
    }

    /// A sit on a chair pushed in at its table (the default scene's `chair_1`, 9 cm from `table_1`):
    /// the character pulls it back first, a hand on it while it moves, and sits on it with no limb
    /// through it; the judge sees the chair where it was pulled to.
    #[test]
    fn a_chair_pushed_in_at_its_table_is_pulled_out_and_sat_on() {
        let f = fixture();
        let (take, chair) = sit_on_chair_1(f);
        let (outcome, metrics) = &take.characters[0];
        let t = outcome.as_ref().expect("the program runs");
        let table = f.1.objects.iter().find(|o| o.name == "table_1").unwrap();
        let [pull] = t.result.pulls.as_slice() else { panic!("{} pulls", t.result.pulls.len()) };
        assert_eq!(pull.object, chair);
        let away = f.1.objects[chair].bounds.center() - table.bounds.center();
        assert!(pull.offset.y == 0.0 && pull.offset.dot(away) > 0.0, "back from the table: {}", pull.offset);
        let skel = &BodyModel::canonical().skeleton;
        let outside = |b: crate::scene::Aabb, p: Vec3| (b.min - p).max(p - b.max).max(Vec3::ZERO).length();
        for frame in pull.frames.clone().step_by(5) {
            let moved = f.1.objects[chair].bounds.translated(pull.offset * pull.share(frame));
            let j = skel.joint_positions(&t.result.refined[frame]);
            let wrists = [crate::body::Joint::LeftHand, crate::body::Joint::RightHand];
            let near = wrists.iter().map(|&w| outside(moved, j[w as usize])).fold(f32::MAX, f32::min);
            // The wrist is 3.5 cm over the backrest's top (the palm on it).
            assert!(near < 0.06, "frame {frame}: the nearest wrist is {near:.2} m from the moving chair");
        }
        let judged = metrics.as_ref().and_then(|m| m.judgements[0].clone()).expect("the sit is judged");
        assert!(judged.right, "{judged:?}");
        let scenes = crate::synth::pull::timeline(&f.1, &t.result.pulls);
        let hold = t.result.steps[0].frame.expect("the sit is reached");
        let through = (pull.frames.end..hold)
            .filter(|&k| {
                judge::bone_through(scenes.at(k), skel, &t.result.refined[k]).is_some_and(|(_, o)| o.name == "chair_1")
            })
            .count();
        assert!(
            through * 20 <= hold - pull.frames.end,
            "{through} of {} frames through the chair",
            hold - pull.frames.end
        );
    }

    /// The default scene with `table_1` lowered to a coffee table's 0.56 m, too low for seated thighs
    /// to go under (the heldout dining room's table), its chairs still pushed in 9 cm from it.
    fn low_table() -> &'static (Scene, SceneAnalysis, Networks) {
        static F: OnceLock<(Scene, SceneAnalysis, Networks)> = OnceLock::new();
        F.get_or_init(|| {
            let mut scene = procedural::default_scene();
            let table = scene.objects.iter_mut().find(|o| o.name == "table_1").unwrap();
            let top = table.bounds().max.y;
            table.meshes.iter_mut().flat_map(|m| m.positions.iter_mut()).for_each(|p| p.y *= 0.56 / top);
            let analysis =
                crate::scene::analyse(Arc::new(scene.clone()), AnalysisOptions::default(), |_| {}, || false).unwrap();
            let networks = Networks::load(Backend::Builtin).expect("models/ holds the trained networks");
            (scene, analysis, networks)
        })
    }

    /// A sit on a chair pushed in at a table too low for the knees is placed on the chair pulled back
    /// (facing the seat's front, not turned sideways to the table), and the take makes that pull.
    #[test]
    fn a_chair_at_a_table_too_low_for_the_knees_is_pulled_out_before_its_sit_is_placed() {
        let f = low_table();
        let (take, chair) = sit_on_chair_1(f);
        let (outcome, metrics) = &take.characters[0];
        let t = outcome.as_ref().expect("the program runs");
        let (_, anchor) = &t.result.anchors()[0];
        let first = anchor.pull_first.as_ref().expect("placed on the chair pulled back");
        assert_eq!(first.object, chair);
        let [pull] = t.result.pulls.as_slice() else { panic!("{} pulls", t.result.pulls.len()) };
        assert_eq!(pull.object, chair);
        assert!(pull.offset.length() >= first.offset.length() - 1e-3, "{} < {}", pull.offset, first.offset);
        let judged = metrics.as_ref().and_then(|m| m.judgements[0].clone()).expect("the sit is judged");
        assert!(judged.right, "{judged:?}");
        let turned = judged.turned_deg.expect("a chair has a front");
        assert!(turned <= 20.0, "sat {turned:.0} degrees from the seat's front");
        // Its anchor as taken sits on the chair where it was pulled to.
        let skel = &BodyModel::canonical().skeleton;
        let (_, sat) = &t.result.anchor_poses()[0];
        assert_eq!(crate::synth::pull::chair_under(&pull.analysis, skel, sat, &[]).map(|c| c.0), Some(chair));
    }

    /// A take that keeps an earlier plan (what the app does when the user paints a region to avoid)
    /// has the same anchors and map, and its routes go around the painted cells.
    #[test]
    fn keeping_the_plan_replans_only_the_routes() {
        let f = fixture();
        let compute = Compute::cpu_only();
        let mut characters = programs(&["sit@sofa_1; lie@bed_1"], &f.1, f.0.bounds().center());
        let first = pollster::block_on(run(&inputs(f, &compute, &characters, &[]), &|_| {}, &|| false)).unwrap();
        let first = first.characters[0].0.as_ref().unwrap().clone();
        // Paint over the middle of the first route.
        let grid = &f.1.walkable;
        let route = &first.result.routes[0];
        let mid = crate::synth::path::at_length(route, crate::synth::path::length(route) * 0.5).0;
        let avoid = crowd::avoid_around(grid, &[], &[mid]);
        characters[0].keep = Some(first.result.plan.clone());
        let again = pollster::block_on(run(&inputs(f, &compute, &characters, &avoid), &|_| {}, &|| false)).unwrap();
        let again = again.characters[0].0.as_ref().unwrap();
        assert!(again.result.kept_plan);
        let roots = |t: &CharacterTake| {
            t.result.anchors().iter().map(|(i, a)| (*i, a.pose.root, a.pose.rotations.clone())).collect::<Vec<_>>()
        };
        assert_eq!(roots(again), roots(&first), "the anchors were kept");
        assert_eq!(again.result.plan.map.probs, first.result.plan.map.probs, "the map was kept");
        assert!(again.result.timings.iter().all(|(s, _)| *s != Stage::Anchors.name()), "{:?}", again.result.timings);
        let crosses = |r: &[Vec3]| {
            (0..=100).any(|k| {
                let p = crate::synth::path::at_length(r, crate::synth::path::length(r) * k as f32 / 100.0).0;
                grid.cell_of(p).is_some_and(|(i, j)| avoid[grid.index(i, j)])
            })
        };
        assert!(crosses(route), "the painted region lies on the first route");
        assert!(!crosses(&again.result.routes[0]), "the new route goes around it");
    }
}
