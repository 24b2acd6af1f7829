//! Loading and analysing a scene off the UI's critical path: a worker thread natively, a task that
//! yields to the browser every [`SLICE_MS`] on the web. The previous scene stays until the new one
//! is ready.

use std::path::PathBuf;
use std::sync::Arc;

use crate::scene::{
    AnalysisOptions, Scene, SceneAnalysis, SceneError, analysis::Progress, labels::Labels, units::FrameFix,
};

/// Where a scene comes from; kept so the user can re-import with another unit / up-axis choice.
#[derive(Clone)]
pub enum SceneSource {
    Generated {
        layout: crate::scene::procedural::Layout,
        seed: u64,
    },
    /// A file, with the user's corrections of its analysis and where they are kept (natively, the
    /// sidecar beside the file; on the web they last the session).
    File {
        name: String,
        bytes: Arc<[u8]>,
        labels: Labels,
        sidecar: Option<PathBuf>,
    },
}

impl SceneSource {
    pub fn label(&self) -> String {
        match self {
            SceneSource::Generated { layout, seed } => format!("generated {layout:?} (seed {seed})"),
            SceneSource::File { name, .. } => name.clone(),
        }
    }

    fn build(&self, fix: Option<FrameFix>) -> Result<Scene, SceneError> {
        match self {
            SceneSource::Generated { layout, seed } => {
                Ok(crate::scene::procedural::generate(&crate::scene::procedural::RoomSpec {
                    layout: *layout,
                    seed: *seed,
                }))
            }
            SceneSource::File { name, bytes, .. } => crate::scene::import::from_bytes(bytes, name, fix),
        }
    }

    /// The analysis with the user's corrections applied.
    fn corrected(&self, mut analysis: SceneAnalysis) -> SceneAnalysis {
        if let SceneSource::File { labels, .. } = self {
            labels.apply(&mut analysis);
        }
        analysis
    }
}

pub struct Loaded {
    pub source: SceneSource,
    pub scene: Arc<Scene>,
    pub analysis: Arc<SceneAnalysis>,
}

#[cfg(not(target_arch = "wasm32"))]
enum LoadEvent {
    Progress(Progress),
    Done(Result<Loaded, SceneError>),
}

/// A load in flight.
pub struct LoadTask {
    pub label: String,
    pub started: web_time::Instant,
    pub progress: Progress,
    inner: Inner,
}

enum Inner {
    #[cfg(not(target_arch = "wasm32"))]
    Thread { rx: std::sync::mpsc::Receiver<LoadEvent>, cancel: Arc<std::sync::atomic::AtomicBool> },
    #[cfg(target_arch = "wasm32")]
    Stepped(std::rc::Rc<std::cell::RefCell<Shared>>),
    #[cfg(target_arch = "wasm32")]
    Failed(Option<SceneError>),
}

/// Milliseconds of analysis between yields to the browser on the web.
#[cfg(target_arch = "wasm32")]
const SLICE_MS: u128 = 25;

/// What the web's analysis task and its [`LoadTask`] share.
#[cfg(target_arch = "wasm32")]
#[derive(Default)]
struct Shared {
    progress: Option<Progress>,
    done: Option<Result<Loaded, SceneError>>,
}

/// Runs `job` to its end in slices, yielding between them; stops once its [`LoadTask`] is dropped
/// (the task then holds the only reference to `shared`).
#[cfg(target_arch = "wasm32")]
async fn analyse_yielding(
    source: SceneSource,
    scene: Arc<Scene>,
    mut job: Box<crate::scene::analysis::AnalysisJob>,
    shared: std::rc::Rc<std::cell::RefCell<Shared>>,
    ctx: egui::Context,
) {
    use crate::scene::analysis::Step;
    while std::rc::Rc::strong_count(&shared) > 1 {
        let start = web_time::Instant::now();
        while start.elapsed().as_millis() < SLICE_MS {
            match job.step() {
                Step::Running(p) => shared.borrow_mut().progress = Some(p),
                Step::Done(a) => {
                    let analysis = Arc::new(source.corrected(*a));
                    shared.borrow_mut().done = Some(Ok(Loaded { source, scene, analysis }));
                    ctx.request_repaint();
                    return;
                }
            }
        }
        ctx.request_repaint_after(crate::app::director::runner::PROGRESS_EVERY);
        crate::par::yield_now().await;
    }
}

impl LoadTask {
    pub fn start(source: SceneSource, fix: Option<FrameFix>, opts: AnalysisOptions, ctx: egui::Context) -> LoadTask {
        let (label, started) = (source.label(), web_time::Instant::now());
        let progress = Progress { stage: "importing", fraction: 0.0 };
        #[cfg(not(target_arch = "wasm32"))]
        {
            use std::sync::atomic::{AtomicBool, Ordering};
            let (tx, rx) = std::sync::mpsc::channel();
            let cancel = Arc::new(AtomicBool::new(false));
            let stop = cancel.clone();
            std::thread::spawn(move || {
                let label = source.label();
                let load = || {
                    source.build(fix).and_then(|scene| {
                        let scene = Arc::new(scene);
                        let analysis = crate::scene::analyse(
                            scene.clone(),
                            opts,
                            |p| {
                                let _ = tx.send(LoadEvent::Progress(p));
                                ctx.request_repaint();
                            },
                            || stop.load(Ordering::Relaxed),
                        )?;
                        Ok(Loaded { analysis: Arc::new(source.corrected(analysis)), source: source.clone(), scene })
                    })
                };
                // A panic in the analysis is this file's error; the open scene stays as it was.
                let result = crate::guard::catch(load).unwrap_or_else(|panic| {
                    Err(SceneError::InvalidGeometry {
                        file: label,
                        reason: format!("the analysis failed unexpectedly: {panic}"),
                    })
                });
                let _ = tx.send(LoadEvent::Done(result));
                ctx.request_repaint();
            });
            LoadTask { label, started, progress, inner: Inner::Thread { rx, cancel } }
        }
        #[cfg(target_arch = "wasm32")]
        {
            let inner = match source.build(fix).and_then(|scene| {
                let scene = Arc::new(scene);
                Ok((scene.clone(), crate::scene::analysis::AnalysisJob::new(scene, opts)?))
            }) {
                Ok((scene, job)) => {
                    let shared = std::rc::Rc::default();
                    let task = analyse_yielding(source, scene, Box::new(job), std::rc::Rc::clone(&shared), ctx);
                    wasm_bindgen_futures::spawn_local(task);
                    Inner::Stepped(shared)
                }
                Err(e) => Inner::Failed(Some(e)),
            };
            LoadTask { label, started, progress, inner }
        }
    }

    pub fn cancel(&self) {
        // On the web the analysis task stops once this task is dropped.
        #[cfg(not(target_arch = "wasm32"))]
        {
            let Inner::Thread { cancel, .. } = &self.inner;
            cancel.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    }

    /// The result once the task is finished (the latest progress until then).
    pub fn poll(&mut self) -> Option<Result<Loaded, SceneError>> {
        match &mut self.inner {
            #[cfg(not(target_arch = "wasm32"))]
            Inner::Thread { rx, .. } => {
                while let Ok(event) = rx.try_recv() {
                    match event {
                        LoadEvent::Progress(p) => self.progress = p,
                        LoadEvent::Done(r) => return Some(r),
                    }
                }
                None
            }
            #[cfg(target_arch = "wasm32")]
            Inner::Stepped(shared) => {
                let mut shared = shared.borrow_mut();
                if let Some(p) = shared.progress.take() {
                    self.progress = p;
                }
                shared.done.take()
            }
            #[cfg(target_arch = "wasm32")]
            Inner::Failed(e) => e.take().map(Err),
        }
    }
}
