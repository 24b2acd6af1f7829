//! What the worker does for one Go: the take of every character's program ([`crate::synth::take`]),
//! its events tagged with the job they belong to, and the clip browser's network samples. Nothing here
//! blocks on the UI.

use std::sync::Arc;

use glam::Vec3;

use crate::body::{BodyModel, Pose};
use crate::gpu::Compute;
use crate::motion::clip::Action;
use crate::scene::{Scene, SceneAnalysis};
use crate::synth::networks::Networks;
use crate::synth::program::{RunError, Stage};
use crate::synth::take::{self, CharacterProgram, TakeEvent, TakeInputs};

pub use crate::synth::take::{CharacterMetrics, CharacterTake};

/// One Go (or "Another take"): every character's program in one scene.
pub struct Job {
    pub id: u64,
    pub scene: Arc<Scene>,
    pub analysis: Arc<SceneAnalysis>,
    pub characters: Vec<CharacterProgram>,
    pub seed: u64,
    /// Per walkable cell, painted by the user; empty: none.
    pub avoid: Vec<bool>,
    pub base: crate::synth::program::MotionBase,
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
    /// A scene just loaded: compute what every take on it needs and no seed changes (the BPS
    /// features of the neural map's cells), before the user presses Go.
    Warm {
        scene: Arc<Scene>,
        analysis: Arc<SceneAnalysis>,
    },
}

pub enum Event {
    /// A step of loading the networks (a file fetched, a model being read).
    NetworksLoading(String),
    /// A [`Task::Warm`] is over (what it computed, if anything, stays with the analysis).
    Warmed,
    /// The networks loaded (the runtime's name) or could not (why).
    Networks(Result<String, String>),
    /// The walking styles of the matching database, once it is loaded.
    Styles(Vec<String>),
    Progress {
        job: u64,
        character: usize,
        stage: Stage,
        fraction: f32,
    },
    /// The motion made so far (raw), to play before the take is done, and the chairs it pulled out;
    /// `made` when the worker had it (the UI shows it at its next frame).
    Motion {
        job: u64,
        character: usize,
        poses: Vec<Pose>,
        pulls: Vec<crate::synth::pull::Pull>,
        made: web_time::Instant,
    },
    Character {
        job: u64,
        character: usize,
        outcome: take::Outcome,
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
    /// The GPU was retired (a lost device): the kernels run on the CPU twins from now on.
    ComputeFault(String),
}

impl Event {
    /// The job an event belongs to (`None` for the networks).
    pub fn job(&self) -> Option<u64> {
        match self {
            Event::NetworksLoading(_)
            | Event::Warmed
            | Event::Networks(_)
            | Event::Styles(_)
            | Event::Samples(_)
            | Event::ComputeFault(_) => None,
            Event::Progress { job, .. }
            | Event::Motion { job, .. }
            | Event::Character { job, .. }
            | Event::Metrics { job, .. }
            | Event::Finished { job, .. } => Some(*job),
        }
    }

    fn of_take(job: u64, e: TakeEvent) -> Event {
        match e {
            TakeEvent::Progress { character, stage, fraction } => Event::Progress { job, character, stage, fraction },
            TakeEvent::Motion { character, poses, pulls } => {
                Event::Motion { job, character, poses, pulls, made: web_time::Instant::now() }
            }
            TakeEvent::Character { character, outcome } => Event::Character { job, character, outcome },
            TakeEvent::Metrics { character, metrics } => Event::Metrics { job, character, metrics },
        }
    }
}

/// Runs `job`'s take; `cancelled` is polled between units of work.
pub async fn run_job(
    networks: &Networks,
    compute: &Compute,
    job: &Job,
    emit: &dyn Fn(Event),
    cancelled: &dyn Fn() -> bool,
) {
    let inputs = TakeInputs {
        scene: &job.scene,
        analysis: &job.analysis,
        model: BodyModel::canonical(),
        networks,
        compute,
        characters: &job.characters,
        seed: job.seed,
        avoid: &job.avoid,
        metrics: true,
        base: job.base,
        anchors: Default::default(),
    };
    let id = job.id;
    let error = match take::run(&inputs, &|e| emit(Event::of_take(id, e)), cancelled).await {
        Ok(_) => None,
        Err(RunError::Cancelled) => Some("cancelled".to_string()),
        Err(e) => Some(e.to_string()),
    };
    if let Some(why) = compute.fault() {
        emit(Event::ComputeFault(why));
    }
    emit(Event::Finished { job: id, error });
}

/// Runs [`Task::Warm`]: what it computes stays with the analysis.
pub async fn warm(networks: &Networks, compute: &Compute, scene: &Scene, analysis: &SceneAnalysis) {
    let started = web_time::Instant::now();
    let ctx = crate::synth::context::Context::prepare(scene, analysis, BodyModel::canonical(), networks, compute).await;
    match crate::synth::mapper::cell_contexts(&ctx).await {
        Ok((cells, _)) => log::info!(
            "scenewalk: {cells} neural-map cells' scene contexts ready in {:.2} s",
            started.elapsed().as_secs_f64()
        ),
        // Go computes them again and reports the error there, in the take.
        Err(e) => log::warn!("scenewalk: the neural map's scene contexts: {e}"),
    }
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
