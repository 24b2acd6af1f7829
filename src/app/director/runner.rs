//! Runs programs off the UI's critical path: natively a worker thread that loads the networks at
//! start and then takes jobs; on the web a local future that loads them at page load (from the
//! page's cache after the first visit) and one spawned future per job, which waits for them. Events
//! come back through an inbox the UI drains each frame; each new event asks for a repaint.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

use super::work::{Event, Job, SampleRequest, Task};

#[derive(Clone, Debug, PartialEq)]
pub enum NetworksState {
    /// With the step under way, when the loader says (the web's fetches).
    Loading(Option<String>),
    /// Loaded, on this runtime.
    Ready(String),
    /// Why they could not be loaded.
    Missing(String),
}

type Inbox = Arc<Mutex<Vec<Event>>>;

/// On the web: the networks once the page-load task has loaded them (or why it could not).
#[cfg(target_arch = "wasm32")]
type WebNetworks =
    std::rc::Rc<std::cell::RefCell<Option<Result<std::rc::Rc<crate::synth::networks::Networks>, String>>>>;

/// Pushes events and wakes the UI.
#[derive(Clone)]
struct Sink {
    inbox: Inbox,
    ctx: egui::Context,
}

/// How soon a progress report is drawn: reports in between are drawn together. Where the page is
/// composited in software, each frame of the WebGL canvas is read back (0.3 s a frame in headless
/// Chromium), and a frame per report took most of the page's thread from the work it reported on.
pub const PROGRESS_EVERY: std::time::Duration = std::time::Duration::from_secs(1);

impl Sink {
    fn emit(&self, e: Event) {
        let progress = matches!(e, Event::NetworksLoading(_) | Event::Progress { .. });
        self.inbox.lock().unwrap_or_else(PoisonError::into_inner).push(e);
        if progress {
            self.ctx.request_repaint_after(PROGRESS_EVERY);
        } else {
            self.ctx.request_repaint();
        }
    }
}

pub struct Runner {
    sink: Sink,
    pub networks: NetworksState,
    /// The matching database's walking styles (empty until it is loaded).
    pub styles: Vec<String>,
    /// Jobs with an id up to this one are cancelled.
    cancelled: Arc<AtomicU64>,
    next_id: u64,
    /// The job in flight.
    pub running: Option<u64>,
    /// Scenes still being prepared ([`Runner::warm`]).
    pub warming: usize,
    /// Why the kernels left the GPU, when they did.
    pub compute_fault: Option<String>,
    #[cfg(not(target_arch = "wasm32"))]
    jobs: Option<std::sync::mpsc::Sender<Task>>,
    #[cfg(target_arch = "wasm32")]
    loaded: WebNetworks,
    /// On the web: where the kernels run (the page's WebGPU device, or the CPU twins).
    #[cfg(target_arch = "wasm32")]
    compute: std::rc::Rc<crate::gpu::Compute>,
    /// On the web: scene preparations under way. A take waits for them, as the native worker's queue
    /// makes it, instead of computing the same features beside them on the page's one thread.
    #[cfg(target_arch = "wasm32")]
    preparing: std::rc::Rc<std::cell::Cell<usize>>,
}

impl Runner {
    /// Starts the worker. `gpu` runs the compute kernels natively (the CPU twins without it).
    pub fn start(ctx: egui::Context, gpu: Option<crate::gpu::GpuContext>) -> Runner {
        let sink = Sink { inbox: Arc::default(), ctx };
        let cancelled = Arc::new(AtomicU64::new(0));
        #[cfg(not(target_arch = "wasm32"))]
        {
            let (tx, rx) = std::sync::mpsc::channel::<Task>();
            let (worker_sink, stop) = (sink.clone(), cancelled.clone());
            let spawned = std::thread::Builder::new().name("program worker".into()).spawn(move || {
                native_worker(rx, gpu, &worker_sink, &stop);
            });
            let (networks, jobs) = match spawned {
                Ok(_) => (NetworksState::Loading(None), Some(tx)),
                Err(e) => (NetworksState::Missing(format!("could not start the worker thread: {e}")), None),
            };
            Runner {
                sink,
                networks,
                styles: Vec::new(),
                cancelled,
                next_id: 1,
                running: None,
                warming: 0,
                compute_fault: None,
                jobs,
            }
        }
        #[cfg(target_arch = "wasm32")]
        {
            let compute =
                std::rc::Rc::new(gpu.map_or_else(crate::gpu::Compute::cpu_only, crate::gpu::Compute::with_gpu));
            let loaded = WebNetworks::default();
            spawn_web_load(sink.clone(), loaded.clone());
            Runner {
                sink,
                networks: NetworksState::Loading(None),
                styles: Vec::new(),
                cancelled,
                next_id: 1,
                running: None,
                warming: 0,
                compute_fault: None,
                loaded,
                compute,
                preparing: Default::default(),
            }
        }
    }

    pub fn can_run(&self) -> bool {
        matches!(self.networks, NetworksState::Ready(_))
    }

    /// Starts `make(id)`, cancelling the job in flight. Returns the new job's id.
    pub fn submit(&mut self, make: impl FnOnce(u64) -> Job) -> u64 {
        self.cancel();
        let id = self.next_id;
        self.next_id += 1;
        let job = make(id);
        self.running = Some(id);
        if !self.send(Task::Take(job)) {
            self.sink.emit(Event::Finished { job: id, error: Some("the worker thread has stopped".into()) });
        }
        id
    }

    /// Prepares a just-loaded scene for the takes to come (see [`Task::Warm`]).
    pub fn warm(&mut self, scene: Arc<crate::scene::Scene>, analysis: Arc<crate::scene::SceneAnalysis>) {
        if self.send(Task::Warm { scene, analysis }) {
            self.warming += 1;
        }
    }

    /// Loads the motion transformer before the first take that needs it (the `network` base), as
    /// a scene preparation: the takes (and the page's autorun) wait for it. On the web it is left out
    /// of the page-load fetch, which only that base and the samples window need; natively it loaded
    /// with the others.
    pub fn prefetch_motion(&mut self) {
        #[cfg(target_arch = "wasm32")]
        {
            self.warming += 1;
            let (sink, loaded, preparing) = (self.sink.clone(), self.loaded.clone(), self.preparing.clone());
            preparing.set(preparing.get() + 1);
            wasm_bindgen_futures::spawn_local(async move {
                while loaded.borrow().is_none() {
                    crate::par::yield_now().await;
                }
                let networks = loaded.borrow().as_ref().and_then(|n| n.as_ref().ok()).cloned();
                if let Some(n) = networks
                    && let Err(e) = load_motion(&n, &sink).await
                {
                    // The take that needs it tries again and says why.
                    log::warn!("scenewalk: {e}");
                }
                preparing.set(preparing.get() - 1);
                sink.emit(Event::Warmed);
            });
        }
    }

    /// Asks for network samples; the answer comes back as an `Event::Samples`. A take in flight goes on.
    pub fn sample(&mut self, request: SampleRequest) {
        if !self.send(Task::Samples(request)) {
            self.sink.emit(Event::Samples(Err("the worker thread has stopped".into())));
        }
    }

    /// Hands `task` to the worker (natively) or spawns it (web); false when the worker is gone.
    fn send(&mut self, task: Task) -> bool {
        #[cfg(not(target_arch = "wasm32"))]
        return self.jobs.as_ref().is_some_and(|tx| tx.send(task).is_ok());
        #[cfg(target_arch = "wasm32")]
        {
            self.spawn_web(task);
            true
        }
    }

    /// Cancels the job in flight (it stops at its next check).
    pub fn cancel(&mut self) {
        if let Some(id) = self.running.take() {
            self.cancelled.fetch_max(id, Ordering::Relaxed);
        }
    }

    /// The events since the last call, without those of cancelled jobs.
    pub fn poll(&mut self) -> Vec<Event> {
        let events = std::mem::take(&mut *self.sink.inbox.lock().unwrap_or_else(PoisonError::into_inner));
        let cancelled = self.cancelled.load(Ordering::Relaxed);
        let mut out = Vec::with_capacity(events.len());
        for e in events {
            match &e {
                Event::NetworksLoading(step) => self.networks = NetworksState::Loading(Some(step.clone())),
                Event::Networks(Ok(backend)) => self.networks = NetworksState::Ready(backend.clone()),
                Event::Networks(Err(why)) => self.networks = NetworksState::Missing(why.clone()),
                Event::Styles(styles) => self.styles = styles.clone(),
                Event::Warmed => self.warming = self.warming.saturating_sub(1),
                Event::ComputeFault(why) => self.compute_fault = Some(why.clone()),
                Event::Finished { job, .. } if Some(*job) == self.running => self.running = None,
                _ => {}
            }
            if e.job().is_none_or(|j| j > cancelled) {
                out.push(e);
            }
        }
        out
    }

    #[cfg(target_arch = "wasm32")]
    fn spawn_web(&mut self, task: Task) {
        let (sink, loaded, stop) = (self.sink.clone(), self.loaded.clone(), self.cancelled.clone());
        let (compute, preparing) = (self.compute.clone(), self.preparing.clone());
        let (warm, take) = (matches!(task, Task::Warm { .. }), matches!(task, Task::Take(_)));
        if warm {
            preparing.set(preparing.get() + 1);
        }
        wasm_bindgen_futures::spawn_local(async move {
            while loaded.borrow().is_none() || (take && preparing.get() > 0) {
                crate::par::yield_now().await;
            }
            let networks = match loaded.borrow().as_ref() {
                Some(Ok(n)) => Ok(n.clone()),
                Some(Err(e)) => Err(e.clone()),
                None => return,
            };
            // The motion transformer is fetched when a take or sample first needs it.
            let needs_motion = match &task {
                Task::Take(job) => job.base == crate::synth::program::MotionBase::Network,
                Task::Samples(request) => matches!(request, SampleRequest::Motion { .. }),
                Task::Warm { .. } => false,
            };
            let networks = match networks {
                Ok(n) if needs_motion => load_motion(&n, &sink).await.map(|()| n),
                other => other,
            };
            match (task, networks) {
                (Task::Take(job), Ok(networks)) => {
                    let id = job.id;
                    let stop = || stop.load(Ordering::Relaxed) >= id;
                    super::work::run_job(&networks, &compute, &job, &|e| sink.emit(e), &stop).await;
                }
                (Task::Take(job), Err(e)) => sink.emit(Event::Finished { job: job.id, error: Some(e) }),
                (Task::Samples(request), Ok(networks)) => sink.emit(super::work::run_samples(&networks, request)),
                (Task::Samples(_), Err(e)) => sink.emit(Event::Samples(Err(e))),
                (Task::Warm { scene, analysis }, Ok(networks)) => {
                    super::work::warm(&networks, &compute, &scene, &analysis).await;
                    preparing.set(preparing.get() - 1);
                    sink.emit(Event::Warmed);
                }
                (Task::Warm { .. }, Err(_)) => {
                    preparing.set(preparing.get() - 1);
                    sink.emit(Event::Warmed);
                }
            }
        });
    }
}

/// Loads the motion transformer into `n` (nothing to do once it is there), telling each step.
#[cfg(target_arch = "wasm32")]
async fn load_motion(n: &crate::synth::networks::Networks, sink: &Sink) -> Result<(), String> {
    let progress = |step: String| sink.emit(Event::NetworksLoading(step));
    let loaded = n.load_motion_yielding(crate::nn::Backend::Builtin, &progress).await;
    sink.emit(Event::Networks(Ok(crate::nn::Backend::Builtin.name().into())));
    loaded.map_err(|e| format!("loading the motion transformer: {e}"))
}

/// Loads the networks in the page's background (yielding between files and models), telling each step.
#[cfg(target_arch = "wasm32")]
fn spawn_web_load(sink: Sink, loaded: WebNetworks) {
    wasm_bindgen_futures::spawn_local(async move {
        let progress = |step: String| sink.emit(Event::NetworksLoading(step));
        let r = crate::synth::networks::Networks::load_yielding(crate::nn::Backend::Builtin, &progress)
            .await
            .map(std::rc::Rc::new)
            .map_err(|e| e.to_string());
        sink.emit(Event::Networks(
            r.as_ref().map(|_| crate::nn::Backend::Builtin.name().to_string()).map_err(Clone::clone),
        ));
        if let Ok(n) = &r {
            sink.emit(Event::Styles(n.matching().styles()));
        }
        *loaded.borrow_mut() = Some(r);
    });
}

/// The native worker: loads the networks, then runs tasks until the app drops its sender. Takes queued
/// behind a newer one are skipped (a newer Go replaces them); sample requests all run, first.
#[cfg(not(target_arch = "wasm32"))]
fn native_worker(
    rx: std::sync::mpsc::Receiver<Task>,
    gpu: Option<crate::gpu::GpuContext>,
    sink: &Sink,
    cancelled: &AtomicU64,
) {
    let backend = crate::nn::Backend::default_native();
    let dir = crate::nn::models_dir();
    sink.emit(Event::NetworksLoading(format!("loading the networks from {} ({})", dir.display(), backend.name())));
    let networks = crate::guard::catch(|| crate::synth::networks::Networks::load(backend).map_err(|e| e.to_string()))
        .unwrap_or_else(|panic| Err(format!("loading the networks failed unexpectedly: {panic}")));
    sink.emit(Event::Networks(networks.as_ref().map(|_| backend.name().to_string()).map_err(Clone::clone)));
    if let Ok(n) = &networks {
        sink.emit(Event::Styles(n.matching().styles()));
    }
    let compute = gpu.map_or_else(crate::gpu::Compute::cpu_only, crate::gpu::Compute::with_gpu);
    while let Ok(first) = rx.recv() {
        let mut take = None;
        for task in std::iter::once(first).chain(rx.try_iter()) {
            match task {
                Task::Take(job) => take = Some(job),
                Task::Warm { scene, analysis } => {
                    if let Ok(n) = &networks {
                        let ran = crate::guard::catch(|| {
                            pollster::block_on(super::work::warm(n, &compute, &scene, &analysis));
                        });
                        if let Err(panic) = ran {
                            log::warn!("preparing the scene failed unexpectedly: {panic}");
                        }
                    }
                    sink.emit(Event::Warmed);
                }
                Task::Samples(request) => sink.emit(match &networks {
                    Ok(n) => crate::guard::catch(|| super::work::run_samples(n, request))
                        .unwrap_or_else(|panic| Event::Samples(Err(format!("sampling failed unexpectedly: {panic}")))),
                    Err(why) => Event::Samples(Err(why.clone())),
                }),
            }
        }
        let Some(job) = take else { continue };
        let id = job.id;
        match &networks {
            Ok(n) => {
                let stop = || cancelled.load(Ordering::Relaxed) >= id;
                // A panic in a take must not stop the worker: the take fails, the previous one stays.
                let ran = crate::guard::catch(|| {
                    pollster::block_on(super::work::run_job(n, &compute, &job, &|e| sink.emit(e), &stop));
                });
                if let Err(panic) = ran {
                    let error = Some(format!("the take failed unexpectedly: {panic}"));
                    sink.emit(Event::Finished { job: id, error });
                }
            }
            Err(why) => sink.emit(Event::Finished { job: id, error: Some(why.clone()) }),
        }
    }
}
