//! A program given at start (`scenewalk app --program P [--scene F]`, or `?program=P[&scene=URL]` on
//! the web page) runs by itself once the scene (the file, when one is given) is analysed and prepared
//! for takes (`Runner::warm`) and the networks are loaded, exactly as
//! if it were typed for the first character (`P1 | P2 | P3`: one per character) and Go pressed; when
//! the take ends a JSON report (steps reached, frames, per-stage timings, wall time to the first
//! motion and to the end) goes to stdout natively and to `window.__scenewalk_program` on the web. The browser test drives the app through it.

use serde::Serialize;
use web_time::Instant;

use super::SceneWalkApp;
use super::director::runner::NetworksState;

/// How often a waiting autorun looks whether the scene and the networks are ready (each of them
/// draws a frame when it is).
pub const POLL: std::time::Duration = std::time::Duration::from_secs(2);

pub struct Autorun {
    pub program: String,
    pub seed: u64,
    /// Wait for a scene file (given at start) instead of running on the generated default scene.
    on_file: bool,
    /// Wait for a character file (the page's `?character=`) for the first cast member.
    on_body: bool,
    state: State,
    /// When the app started, and seconds from then to the networks loaded.
    created: Instant,
    networks_ready_s: Option<f64>,
}

enum State {
    Waiting,
    Running { job: u64, since: Instant, times: Times },
    Done,
}

#[derive(Serialize)]
struct Report<'a> {
    program: &'a str,
    seed: u64,
    scene: &'a str,
    networks: String,
    /// Why the take did not run or stopped short.
    error: Option<String>,
    #[serde(flatten)]
    times: Times,
    characters: Vec<CharacterReport>,
}

/// Seconds from the app's start to the networks loaded (they load at start, before Go) and to Go (the
/// scene analysed and prepared for takes: the autorun presses Go then, as a person would once it is
/// shown), and from Go to the first motion made by the worker, to it on screen (the next frame drawn
/// after it) and to the end of the take.
#[derive(Clone, Copy, Default, Serialize)]
struct Times {
    networks_ready_s: Option<f64>,
    go_s: Option<f64>,
    first_motion_made_s: Option<f64>,
    first_motion_s: Option<f64>,
    seconds: f64,
}

#[derive(Default, Serialize)]
struct CharacterReport {
    steps: usize,
    reached: usize,
    frames: usize,
    any_nan: bool,
    timings: Vec<(&'static str, f64)>,
    /// Meeting the others: re-plans, frames waited at the start, frames still too close after both.
    replans: usize,
    waited_frames: usize,
    conflict_frames: usize,
    /// The body it wore: a character's name, or "mannequin".
    body: String,
    error: Option<String>,
}

impl Autorun {
    pub fn new(program: String, seed: u64, on_file: bool) -> Autorun {
        let (state, created) = (State::Waiting, Instant::now());
        Autorun { program, seed, on_file, on_body: false, state, created, networks_ready_s: None }
    }

    /// Waits for a character file too before it presses Go.
    pub fn wait_for_body(&mut self) {
        self.on_body = true;
    }

    /// Still waiting to start or for its take: the app must keep drawing frames.
    pub fn active(&self) -> bool {
        !matches!(self.state, State::Done)
    }
}

/// Moves the autorun on by one frame: starts the take when the scene is ready, reports when it ends.
pub fn step(app: &mut SceneWalkApp) {
    let Some(run) = &mut app.autorun else { return };
    if run.networks_ready_s.is_none() && matches!(app.director.runner.networks, NetworksState::Ready(_)) {
        run.networks_ready_s = Some(run.created.elapsed().as_secs_f64());
    }
    let networks_ready_s = run.networks_ready_s;
    match &mut run.state {
        State::Done => {}
        State::Waiting => {
            let Some(analysis) = app.analysis.clone() else { return };
            if let Some(e) = app.error.clone().filter(|_| run.on_file) {
                // The scene file did not load: say so instead of running on another scene.
                publish(&report(app, Some(e), Times::default()));
                if let Some(run) = &mut app.autorun {
                    run.state = State::Done;
                }
                return;
            }
            if let Some(e) = app.director.body_error.clone().filter(|_| run.on_body) {
                // The character did not load: say so instead of running on the mannequin.
                publish(&report(app, Some(e), Times::default()));
                if let Some(run) = &mut app.autorun {
                    run.state = State::Done;
                }
                return;
            }
            let on_file = matches!(app.source, super::loader::SceneSource::File { .. });
            if run.on_body && app.director.bodies.is_empty() {
                return;
            }
            if app.loading.is_some()
                || run.on_file != on_file
                || matches!(app.director.runner.networks, NetworksState::Loading(_))
                || app.director.runner.warming > 0
            {
                return;
            }
            for (k, text) in crate::synth::steps::characters(&run.program).into_iter().enumerate() {
                if k >= app.director.cast.members.len() && app.director.cast.add().is_none() {
                    break;
                }
                let member = &mut app.director.cast.members[k];
                member.program.text = text.to_owned();
                member.program.text_edited();
            }
            app.director.seed = run.seed;
            app.director.go(&app.scene, &analysis, false);
            match (&app.director.notice, app.director.takes.in_flight()) {
                (None, Some(take)) => {
                    let go_s = Some(run.created.elapsed().as_secs_f64());
                    log::info!("scenewalk: autorun pressed Go");
                    let times = Times { networks_ready_s, go_s, ..Times::default() };
                    run.state = State::Running { job: take.job, since: Instant::now(), times };
                }
                (notice, _) => {
                    let error = notice.clone().unwrap_or_else(|| "the take did not start".into());
                    publish(&report(app, Some(error), Times::default()));
                    if let Some(run) = &mut app.autorun {
                        run.state = State::Done;
                    }
                }
            }
        }
        State::Running { job, since, times } => {
            let Some(take) = app.director.takes.list.iter().find(|t| t.job == *job) else { return };
            let now = since.elapsed().as_secs_f64();
            if times.first_motion_s.is_none() && take.frames(false) > 1 {
                times.first_motion_s = Some(now);
                times.first_motion_made_s =
                    take.first_motion_made.map(|made| made.saturating_duration_since(*since).as_secs_f64());
            }
            if !take.finished {
                return;
            }
            let (error, times) = (take.error.clone(), Times { seconds: now, ..*times });
            publish(&report(app, error, times));
            if let Some(run) = &mut app.autorun {
                run.state = State::Done;
            }
        }
    }
}

fn report(app: &SceneWalkApp, error: Option<String>, times: Times) -> String {
    let run = app.autorun.as_ref().expect("called while an autorun is set");
    let characters = app
        .director
        .takes
        .in_flight()
        .or(app.director.takes.list.last())
        .map(|take| {
            take.characters
                .iter()
                .zip(&app.director.cast.members)
                .map(|(c, m)| (c, m.body.as_ref().map_or_else(|| "mannequin".to_string(), |b| b.name.clone())))
                .map(|(c, body)| match &c.outcome {
                    Some(Ok(t)) => CharacterReport {
                        steps: t.result.steps.len(),
                        reached: t.result.steps.iter().filter(|s| s.reached).count(),
                        frames: t.result.refined.len(),
                        any_nan: t
                            .result
                            .refined
                            .iter()
                            .any(|p| !p.root.is_finite() || p.rotations.iter().any(|q| !q.is_finite())),
                        timings: t.result.timings.clone(),
                        replans: t.replans,
                        waited_frames: t.delay,
                        conflict_frames: t.conflicts,
                        body,
                        error: None,
                    },
                    Some(Err(e)) => CharacterReport { error: Some(e.clone()), body, ..Default::default() },
                    None => CharacterReport { error: Some("no result".into()), body, ..Default::default() },
                })
                .collect()
        })
        .unwrap_or_default();
    let networks = format!("{:?}", app.director.runner.networks);
    let r =
        Report { program: &run.program, seed: run.seed, scene: &app.scene.name, networks, error, times, characters };
    serde_json::to_string(&r).unwrap_or_else(|e| format!("{{\"error\": \"report: {e}\"}}"))
}

/// On the web `window.__scenewalk_program` (the browser test reads it) and the log; natively stdout.
fn publish(json: &str) {
    #[cfg(target_arch = "wasm32")]
    {
        let key = wasm_bindgen::JsValue::from_str("__scenewalk_program");
        let _ = js_sys::Reflect::set(&js_sys::global(), &key, &wasm_bindgen::JsValue::from_str(json));
        log::info!("scenewalk: program finished: {json}");
    }
    #[cfg(not(target_arch = "wasm32"))]
    println!("{json}");
}
