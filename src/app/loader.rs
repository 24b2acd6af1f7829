//! Loading and analysing a scene off the UI's critical path: a worker thread natively, a few
//! analysis steps per frame on the web. The previous scene stays until the new one is ready.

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
    pub progress: Progress,
    inner: Inner,
}

enum Inner {
    #[cfg(not(target_arch = "wasm32"))]
    Thread { rx: std::sync::mpsc::Receiver<LoadEvent>, cancel: Arc<std::sync::atomic::AtomicBool> },
    #[cfg(target_arch = "wasm32")]
    Stepped { source: SceneSource, scene: Arc<Scene>, job: Box<crate::scene::analysis::AnalysisJob> },
    #[cfg(target_arch = "wasm32")]
    Failed(Option<SceneError>),
}

impl LoadTask {
    pub fn start(source: SceneSource, fix: Option<FrameFix>, opts: AnalysisOptions, ctx: egui::Context) -> LoadTask {
        let label = source.label();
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
            LoadTask { label, progress, inner: Inner::Thread { rx, cancel } }
        }
        #[cfg(target_arch = "wasm32")]
        {
            let _ = ctx;
            let inner = match source.build(fix).and_then(|scene| {
                let scene = Arc::new(scene);
                Ok((scene.clone(), crate::scene::analysis::AnalysisJob::new(scene, opts)?))
            }) {
                Ok((scene, job)) => Inner::Stepped { source, scene, job: Box::new(job) },
                Err(e) => Inner::Failed(Some(e)),
            };
            LoadTask { label, progress, inner }
        }
    }

    pub fn cancel(&self) {
        // On the web a stepped job simply stops being stepped once dropped.
        #[cfg(not(target_arch = "wasm32"))]
        {
            let Inner::Thread { cancel, .. } = &self.inner;
            cancel.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    }

    /// Advance the task; returns the result once it is finished. On the web this does up to
    /// ~25 ms of analysis so the page keeps drawing.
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
            Inner::Stepped { source, scene, job } => {
                let start = web_time::Instant::now();
                while start.elapsed().as_millis() < 25 {
                    match job.step() {
                        crate::scene::analysis::Step::Running(p) => self.progress = p,
                        crate::scene::analysis::Step::Done(a) => {
                            return Some(Ok(Loaded {
                                source: source.clone(),
                                scene: scene.clone(),
                                analysis: Arc::new(source.corrected(*a)),
                            }));
                        }
                    }
                }
                None
            }
            #[cfg(target_arch = "wasm32")]
            Inner::Failed(e) => e.take().map(Err),
        }
    }
}
