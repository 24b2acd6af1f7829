//! What the worker does for one Go: every character's program, one after the other, so that none
//! walks through another (`synth::crowd`: re-plan around the conflicts, then wait), then each one's
//! metrics. It tells the UI everything through `emit`; nothing here blocks on the UI.

use std::sync::Arc;

use glam::Vec3;

use crate::body::{BodyModel, Pose};
use crate::eval::report::{self, BodyMetrics};
use crate::gpu::Compute;
use crate::motion::clip::Action;
use crate::motion::feet;
use crate::scene::{Scene, SceneAnalysis};
use crate::synth::crowd;
use crate::synth::networks::Networks;
use crate::synth::program::{self, Inputs, ProgramResult, RunError, Stage};
use crate::synth::steps::Step;

/// Every n-th frame the motion metrics skin the full mesh for.
const METRIC_STRIDE: usize = 5;
/// Seeds of the characters of one take are this far apart, so two identical programs differ.
const CHARACTER_SEED_STEP: u64 = 7919;

/// One Go (or "Another take"): every character's program in one scene.
pub struct Job {
    pub id: u64,
    pub scene: Arc<Scene>,
    pub analysis: Arc<SceneAnalysis>,
    pub characters: Vec<CharacterJob>,
    pub seed: u64,
    /// Per walkable cell, painted by the user; empty: none.
    pub avoid: Vec<bool>,
}

/// Network samples for the clip browser: they run on the same worker (and networks) as the takes,
/// and never cancel one.
#[derive(Clone, Debug)]
pub enum SampleRequest {
    /// Pose CVAE samples of one action.
    Poses { action: Action, count: usize, seed: u64 },
    /// A transformer CVAE motion between two anchors sampled for the request.
    Motion { from: Vec3, heading: f32, distance: f32, turn: f32, end_action: Action, seed: u64 },
}

#[derive(Clone, Debug)]
pub struct Samples {
    pub request: SampleRequest,
    /// The poses (heading-free, over the origin), or the motion (world, start anchor first).
    pub poses: Vec<Pose>,
}

/// What the worker is asked to do.
pub enum Task {
    Take(Job),
    Samples(SampleRequest),
}

pub struct CharacterJob {
    /// Empty: the character stands at its start.
    pub steps: Vec<Step>,
    pub start: Pose,
}

/// One character's finished program in a take.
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
}

pub enum Event {
    /// The networks loaded (the runtime's name) or could not (why).
    Networks(Result<String, String>),
    Progress {
        job: u64,
        character: usize,
        stage: Stage,
        fraction: f32,
    },
    /// The motion made so far (raw), to play before the take is done.
    Motion {
        job: u64,
        character: usize,
        poses: Vec<Pose>,
    },
    Character {
        job: u64,
        character: usize,
        outcome: Result<Box<CharacterTake>, String>,
    },
    Metrics {
        job: u64,
        character: usize,
        metrics: Box<CharacterMetrics>,
    },
    /// The take is over; `error` when it was cancelled or failed as a whole.
    Finished {
        job: u64,
        error: Option<String>,
    },
    Samples(Result<Samples, String>),
}

impl Event {
    /// The job an event belongs to (`None` for the networks).
    pub fn job(&self) -> Option<u64> {
        match self {
            Event::Networks(_) | Event::Samples(_) => None,
            Event::Progress { job, .. }
            | Event::Motion { job, .. }
            | Event::Character { job, .. }
            | Event::Metrics { job, .. }
            | Event::Finished { job, .. } => Some(*job),
        }
    }
}

fn reached(r: &ProgramResult) -> usize {
    r.steps.iter().filter(|s| s.reached).count()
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
    r
}

/// Runs `job` (see the module docs). `cancelled` is polled between units of work.
pub async fn run_job(
    networks: &Networks,
    compute: &Compute,
    job: &Job,
    emit: &dyn Fn(Event),
    cancelled: &dyn Fn() -> bool,
) {
    let model = BodyModel::canonical();
    let id = job.id;
    // The motions of the characters planned so far, as they will play: obstacles in time.
    let mut placed: Vec<Vec<Pose>> = Vec::new();
    for (c, cj) in job.characters.iter().enumerate() {
        // On the web: let the page draw the last character's take before the next one starts.
        crate::par::yield_now().await;
        if cj.steps.is_empty() {
            placed.push(vec![cj.start.clone()]);
            emit(Event::Character { job: id, character: c, outcome: Err("no steps: it stands at its start".into()) });
            continue;
        }
        let seed = job.seed.wrapping_add(c as u64 * CHARACTER_SEED_STEP);
        let mut avoid = job.avoid.clone();
        let mut best: Option<ProgramResult> = None;
        let mut replans = 0;
        let mut failure = None;
        for attempt in 0..=crowd::REPLANS {
            let inputs = Inputs {
                scene: &job.scene,
                analysis: &job.analysis,
                model,
                networks,
                compute,
                steps: &cj.steps,
                start: cj.start.clone(),
                seed,
                avoid: &avoid,
            };
            let progress = |p: program::Progress| {
                emit(Event::Progress { job: id, character: c, stage: p.stage, fraction: p.fraction })
            };
            let on_motion = |m: &[Pose]| emit(Event::Motion { job: id, character: c, poses: m.to_vec() });
            let result = match program::run(&inputs, progress, cancelled, on_motion).await {
                Ok(r) => r,
                Err(RunError::Cancelled) => {
                    emit(Event::Finished { job: id, error: Some("cancelled".into()) });
                    return;
                }
                Err(e) => {
                    // A re-plan that fails keeps the plan before it.
                    if best.is_none() {
                        failure = Some(e.to_string());
                    }
                    break;
                }
            };
            // Re-planning around someone must not cost a step the first plan reached.
            if best.as_ref().is_some_and(|b| reached(&result) < reached(b)) {
                break;
            }
            let clashes = crowd::conflicts(&result.refined, &placed);
            best = Some(result);
            if clashes.is_empty() || attempt == crowd::REPLANS {
                break;
            }
            let positions: Vec<Vec3> = clashes.iter().map(|(_, p)| *p).collect();
            avoid = crowd::avoid_around(&job.analysis.walkable, &avoid, &positions);
            replans += 1;
        }
        let Some(result) = best else {
            placed.push(vec![cj.start.clone()]);
            let why = failure.unwrap_or_else(|| "nothing was made".into());
            emit(Event::Character { job: id, character: c, outcome: Err(why) });
            continue;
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
        // The take plays first; its metrics (the full mesh skinned at every 5th frame) follow.
        let measured = Measured {
            anchors: result.anchors.iter().map(|(_, a)| a.pose.clone()).collect(),
            raw: result.raw.clone(),
            refined: result.refined.clone(),
            reached: reached(&result),
            steps: result.steps.len(),
        };
        emit(Event::Character {
            job: id,
            character: c,
            outcome: Ok(Box::new(CharacterTake {
                contacts_raw: feet::on_floor(&model.skeleton, &result.raw, job.analysis.floor.height).contacts(),
                contacts_refined: feet::on_floor(&model.skeleton, &result.refined, job.analysis.floor.height)
                    .contacts(),
                result,
                delay: wait,
                replans,
                conflicts,
            })),
        });
        crate::par::yield_now().await;
        let metrics = character_metrics(model, &job.analysis, &measured);
        emit(Event::Metrics { job: id, character: c, metrics: Box::new(metrics) });
        if cancelled() {
            emit(Event::Finished { job: id, error: Some("cancelled".into()) });
            return;
        }
    }
    emit(Event::Finished { job: id, error: None });
}

/// Runs a sample request (fast: one or two decoder calls).
pub fn run_samples(networks: &Networks, request: SampleRequest) -> Event {
    use crate::synth::samples;
    let result = match &request {
        SampleRequest::Poses { action, count, seed } => samples::poses(networks, *action, *count, *seed),
        SampleRequest::Motion { from, heading, distance, turn, end_action, seed } => {
            samples::anchors(networks, *from, *heading, *distance, *turn, *end_action, *seed)
                .and_then(|(start, end)| samples::motion_between(networks, &start, &end, from.y, *seed))
        }
    };
    Event::Samples(result.map(|poses| Samples { request, poses }).map_err(|e| e.to_string()))
}

/// What the metrics of one character's take are computed from.
pub struct Measured {
    pub anchors: Vec<Pose>,
    pub raw: Vec<Pose>,
    pub refined: Vec<Pose>,
    pub reached: usize,
    pub steps: usize,
}

/// The paper's metrics of one character's take (DESIGN.md, "Metrics").
pub fn character_metrics(model: &BodyModel, analysis: &SceneAnalysis, m: &Measured) -> CharacterMetrics {
    CharacterMetrics {
        anchors: report::body_metrics(model, analysis, &m.anchors, 1),
        raw: report::body_metrics(model, analysis, &m.raw, METRIC_STRIDE),
        refined: report::body_metrics(model, analysis, &m.refined, METRIC_STRIDE),
        skating_raw: report::foot_skating(model, analysis, &m.raw),
        skating_refined: report::foot_skating(model, analysis, &m.refined),
        reached: m.reached,
        steps: m.steps,
        tracks: report::joint_tracks(model, &m.refined),
        anchor_vectors: m.anchors.iter().map(report::pose_vector).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::program::cast::Cast;
    use crate::scene::{AnalysisOptions, procedural};
    use crate::synth::steps;

    /// Three characters with programs in one take: each reaches its steps, none ends up walking
    /// through another (the re-plans and waits leave no conflicting frame), events arrive in order.
    #[test]
    fn three_characters_run_in_one_take_without_meeting() {
        let scene = Arc::new(procedural::default_scene());
        let analysis =
            Arc::new(crate::scene::analyse(scene.clone(), AnalysisOptions::default(), |_| {}, || false).unwrap());
        let networks = Networks::load(crate::nn::Backend::Tract).expect("models/ holds the trained networks");
        let model = BodyModel::canonical();
        let mut cast = Cast::default();
        cast.add();
        cast.add();
        let spots = cast.start_spots(&analysis, scene.bounds().center());
        let programs = ["sit@sofa_1; stand@table_1", "lie@bed_1; sit@chair_1", "stand@desk_1; sit@armchair_1"];
        let characters = programs
            .iter()
            .zip(&spots)
            .map(|(p, spot)| CharacterJob {
                steps: steps::resolve(&steps::parse(p).unwrap(), &analysis).unwrap(),
                start: program::standing_start(model, &analysis, *spot, 0.0).unwrap(),
            })
            .collect();
        let job = Job { id: 1, scene, analysis, characters, seed: 4, avoid: Vec::new() };
        let events = std::sync::Mutex::new(Vec::new());
        let compute = Compute::cpu_only();
        pollster::block_on(run_job(&networks, &compute, &job, &|e| events.lock().unwrap().push(e), &|| false));
        let events = events.into_inner().unwrap();
        let takes: Vec<&CharacterTake> = events
            .iter()
            .filter_map(|e| match e {
                Event::Character { outcome: Ok(t), .. } => Some(t.as_ref()),
                Event::Character { outcome: Err(e), .. } => panic!("a character failed: {e}"),
                _ => None,
            })
            .collect();
        assert_eq!(takes.len(), 3);
        for t in &takes {
            assert!(t.result.steps.iter().all(|s| s.reached), "{:?}", t.result.steps);
            assert_eq!(t.conflicts, 0, "frames too close to another character");
            assert_eq!(t.contacts_refined.len(), t.result.refined.len());
        }
        assert!(matches!(events.last(), Some(Event::Finished { error: None, .. })));
        assert_eq!(events.iter().filter(|e| matches!(e, Event::Metrics { .. })).count(), 3);
    }
}
