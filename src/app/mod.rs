//! The egui application: menu, side panel, 3D viewport, status bar. The only module that knows egui
//! (besides the paint callback in `render::viewport`).

mod autorun;
mod clip_browser;
mod clip_library;
mod director;
mod loader;
mod motion_file;
#[cfg(not(target_arch = "wasm32"))]
mod native;
mod network_samples;
mod panels;
mod playback;
mod take_export;
mod viewport;

#[cfg(not(target_arch = "wasm32"))]
pub use native::run_native;

use std::sync::Arc;

use glam::Vec3;

use crate::{
    motion::clip::Clip,
    render::{CharacterDraw, OrbitCamera, viewport::ViewportResources},
    scene::{AnalysisOptions, Scene, SceneAnalysis, procedural::Layout, units::FrameFix},
};
use clip_library::ClipLibrary;
use director::ProgramState;
use loader::{LoadTask, SceneSource};
use playback::Playback;

/// MSAA samples of the 3D viewport.
const VIEWPORT_MSAA: u32 = 4;
/// Room (metres of free floor around it) the character's spot should have so a clip can start there.
const SPOT_ROOM: f32 = 1.0;

pub struct SceneWalkApp {
    source: SceneSource,
    scene: Arc<Scene>,
    analysis: Option<Arc<SceneAnalysis>>,
    loading: Option<LoadTask>,
    camera: OrbitCamera,
    selected: Option<usize>,
    hovered: Option<usize>,
    show_grid: bool,
    /// The user's unit / up-axis override for the next re-import.
    fix_override: Option<FrameFix>,
    analysis_options: AnalysisOptions,
    /// Shown in a dismissable banner; the scene on screen stays.
    error: Option<String>,
    adapter: String,
    frame_ms: f32,
    /// Whether the wgpu renderer is there (false only if eframe fell back to something else).
    has_renderer: bool,
    /// The scene uploaded to the GPU differs from `scene`.
    upload_pending: bool,
    /// Where the characters are skinned (`"GPU compute"` or `"CPU"`), for the status bar.
    skinning: &'static str,
    clips: ClipLibrary,
    /// The clip the room's character plays; it stands in the rest pose without one.
    playback: Option<Playback>,
    show_clips: bool,
    clip_filter: String,
    show_contacts: bool,
    /// The characters' action programs, their takes and overlays.
    director: ProgramState,
    show_program: bool,
    /// The clip browser's pose and motion samples from the networks.
    samples: network_samples::NetworkSamples,
    /// A program given at start, run by itself (see [`autorun`]).
    autorun: Option<autorun::Autorun>,
    /// How the last File > Export take ended, and what the status bar says of it.
    export_outcome: take_export::Outcome,
    status_note: Option<String>,
    /// Character files parsed off the UI thread, waiting to join the cast.
    bodies_loaded: Arc<std::sync::Mutex<Vec<Result<crate::character::Character, String>>>>,
}

impl SceneWalkApp {
    pub fn new(cc: &eframe::CreationContext<'_>) -> SceneWalkApp {
        let mut adapter = "no wgpu renderer".to_string();
        let has_renderer = if let Some(rs) = cc.wgpu_render_state.as_ref() {
            let info = rs.adapter.get_info();
            adapter = format!("{} ({:?})", info.name, info.backend);
            let resources = ViewportResources::new(&rs.device, rs.target_format, VIEWPORT_MSAA);
            enable_gpu_skinning(rs, &resources);
            rs.renderer.write().callback_resources.insert(resources);
            true
        } else {
            false
        };
        let source = SceneSource::Generated { layout: Layout::Apartment, seed: 0 };
        let scene = Arc::new(crate::scene::procedural::default_scene());
        let camera = OrbitCamera::framing(scene.bounds());
        let mut app = SceneWalkApp {
            source: source.clone(),
            scene,
            analysis: None,
            loading: None,
            camera,
            selected: None,
            hovered: None,
            show_grid: true,
            fix_override: None,
            analysis_options: AnalysisOptions::default(),
            error: None,
            adapter,
            frame_ms: 0.0,
            has_renderer,
            upload_pending: true,
            skinning: "CPU",
            clips: ClipLibrary::new(clip_library::data_root(), {
                let ctx = cc.egui_ctx.clone();
                Arc::new(move || ctx.request_repaint())
            }),
            playback: None,
            show_clips: false,
            clip_filter: String::new(),
            show_contacts: true,
            director: ProgramState::new(cc.egui_ctx.clone(), compute_gpu(cc)),
            show_program: true,
            samples: Default::default(),
            autorun: None,
            bodies_loaded: Default::default(),
            export_outcome: Default::default(),
            status_note: None,
        };
        app.load(source, None, &cc.egui_ctx);
        app
    }

    /// The bodies given at start (`app --character "F1 | F2"`): character `i` wears `bodies[i]`
    /// (`None`: the mannequin); the cast grows to hold them.
    pub fn set_bodies(&mut self, bodies: Vec<Option<Arc<crate::character::Character>>>) {
        let selected = self.director.cast.selected;
        for (i, body) in bodies.into_iter().enumerate() {
            if i >= self.director.cast.members.len() && self.director.cast.add().is_none() {
                break;
            }
            if let Some(b) = body {
                self.director.cast.selected = i;
                self.director.add_body(b);
            }
        }
        self.director.cast.selected = selected;
    }

    /// Where a character fetched after start (the page's `?character=`) goes: parsed, then worn by
    /// the selected cast member; an autorun waits for it.
    pub fn open_character_later(&mut self) -> impl FnOnce(String, Result<Vec<u8>, String>) + 'static {
        if let Some(run) = &mut self.autorun {
            run.wait_for_body();
        }
        let slot = self.bodies_loaded.clone();
        move |name, bytes| {
            let push = move |r| slot.lock().unwrap_or_else(std::sync::PoisonError::into_inner).push(r);
            match bytes {
                Ok(bytes) => director::bodies::load(name, bytes.into(), push),
                Err(e) => push(Err(format!("{name}: {e}"))),
            }
        }
    }

    /// Characters parsed since the last frame join the cast (or say why they could not).
    fn poll_bodies(&mut self) {
        let done: Vec<_> =
            std::mem::take(&mut *self.bodies_loaded.lock().unwrap_or_else(std::sync::PoisonError::into_inner));
        for r in done {
            match r {
                Ok(c) => self.director.add_body(Arc::new(c)),
                Err(e) => {
                    self.director.body_error = Some(e.clone());
                    self.error = Some(e);
                }
            }
        }
    }

    /// Runs `program` with `seed` by itself once the scene is ready (a scene file when `on_file`: one
    /// given at start, see [`SceneWalkApp::open_bytes`]), and reports how it went.
    pub fn set_autorun(&mut self, program: String, seed: u64, on_file: bool) {
        self.autorun = Some(autorun::Autorun::new(program, seed, on_file));
    }

    /// Where the takes' walking comes from (the page's `?base=`).
    pub fn set_base(&mut self, base: crate::synth::program::MotionBase) {
        self.director.set_base(base);
    }

    /// Opens a scene file given at start (the CLI's `--scene`, the page's `?scene=`), as if dropped.
    pub fn open_bytes(
        name: String,
        bytes: Result<Vec<u8>, String>,
        path: Option<std::path::PathBuf>,
        ctx: &egui::Context,
    ) {
        panels::deliver_file(name, bytes, path, ctx);
    }

    fn load(&mut self, source: SceneSource, fix: Option<FrameFix>, ctx: &egui::Context) {
        if let Some(old) = self.loading.take() {
            old.cancel();
        }
        self.loading = Some(LoadTask::start(source, fix, self.analysis_options.clone(), ctx.clone()));
    }

    /// Loads a scene file; `path` (native) is where it was read, so that its sidecar of corrections
    /// is read and written beside it.
    fn load_bytes(&mut self, name: String, bytes: Arc<[u8]>, path: Option<&std::path::Path>, ctx: &egui::Context) {
        // A file whose every mesh is skinned is a character for the selected cast member, not a scene.
        if crate::character::rig::is_character(&bytes) {
            let (slot, ctx) = (self.bodies_loaded.clone(), ctx.clone());
            director::bodies::load(name, bytes, move |r| {
                slot.lock().unwrap_or_else(std::sync::PoisonError::into_inner).push(r);
                ctx.request_repaint();
            });
            return;
        }
        self.fix_override = None;
        let sidecar = path.map(crate::scene::labels::sidecar);
        let labels = match sidecar.as_deref().filter(|p| p.is_file()).map(crate::scene::labels::Labels::load) {
            Some(Ok(labels)) => labels,
            Some(Err(e)) => {
                self.error = Some(format!("{e}: the scene loads without its corrections"));
                Default::default()
            }
            None => Default::default(),
        };
        self.load(SceneSource::File { name, bytes, labels, sidecar }, None, ctx);
    }

    fn poll_loading(&mut self) {
        let Some(task) = &mut self.loading else { return };
        let Some(result) = task.poll() else { return };
        let stages = result.as_ref().map_or(String::new(), |l| {
            l.analysis.timings.iter().map(|(stage, s)| format!("{stage} {s:.2} s")).collect::<Vec<_>>().join(", ")
        });
        let seconds = task.started.elapsed().as_secs_f64();
        log::info!("scenewalk: {} loaded and analysed in {seconds:.2} s ({stages})", task.label);
        self.loading = None;
        match result {
            Ok(loaded) => {
                let new_file = loaded.scene.name != self.scene.name;
                self.source = loaded.source;
                self.scene = loaded.scene;
                self.director.runner.warm(self.scene.clone(), loaded.analysis.clone());
                self.analysis = Some(loaded.analysis);
                // A re-analysis (a correction, another unit) keeps the objects and the selection.
                if new_file {
                    self.selected = None;
                    self.hovered = None;
                }
                self.error = None;
                self.upload_pending = true;
                if new_file {
                    self.camera = OrbitCamera::framing(self.scene.bounds());
                }
                self.director.scene_changed();
                let spot = self.character_spot();
                if let Some(p) = &mut self.playback {
                    p.place(spot);
                }
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    fn upload_scene(&mut self, frame: &eframe::Frame) {
        if !self.upload_pending {
            return;
        }
        if let Some(rs) = frame.wgpu_render_state() {
            let floor = match &self.analysis {
                Some(a) => a.floor.height,
                None => crate::scene::analysis::detect_floor(&self.scene).height,
            };
            if let Some(r) = rs.renderer.write().callback_resources.get_mut::<ViewportResources>() {
                r.set_scene(&rs.device, &rs.queue, &self.scene, floor);
            }
        }
        self.upload_pending = false;
    }

    /// Where the room's character stands: an open walkable spot near the scene's centre, on the floor.
    fn character_spot(&self) -> Vec3 {
        let c = self.scene.bounds().center();
        match &self.analysis {
            Some(a) => a.walkable.open_spot_near(c, SPOT_ROOM).unwrap_or(Vec3::new(c.x, a.floor.height, c.z)),
            None => Vec3::new(c.x, crate::scene::analysis::detect_floor(&self.scene).height, c.z),
        }
    }

    /// The characters of this frame: the program's cast, playing the take on screen or standing at
    /// their starts; without a take the first one plays the browsed clip. None until the analysis has
    /// found where they can stand.
    fn characters(&mut self) -> Vec<CharacterDraw> {
        let Some(analysis) = self.analysis.clone() else { return Vec::new() };
        // The gallery stands around the first character's (cached) spot: searching the walkable grid
        // every frame would cost more than drawing.
        if self.director.takes.viewed().is_none()
            && self.samples.gallery.is_some()
            && let Some(&spot) = self.director.spots(&analysis, &self.scene).first()
            && let Some(gallery) = self.samples.gallery_characters(spot)
        {
            return gallery;
        }
        let mut cast = self.director.characters(&analysis, &self.scene, self.show_contacts);
        if self.director.takes.viewed().is_none()
            && let (Some(first), Some(p)) = (cast.first_mut(), &self.playback)
            && let Some(pose) = p.pose()
        {
            first.pose = pose;
            if self.show_contacts {
                first.contacts = p.contacts();
            }
        }
        cast
    }

    fn play(&mut self, clip: Arc<Clip>) {
        self.samples.gallery = None;
        let spot = self.character_spot();
        self.playback = Some(Playback::new(clip, spot));
    }

    fn handle_dropped_files(&mut self, ctx: &egui::Context) {
        let dropped = ctx.input(|i| i.raw.dropped_files.clone());
        let Some(file) = dropped.into_iter().next() else { return };
        let name =
            file.path().file_name().map_or_else(|| "dropped file".to_string(), |n| n.to_string_lossy().into_owned());
        #[cfg(not(target_arch = "wasm32"))]
        match file.bytes() {
            Ok(bytes) => self.load_bytes(name, bytes.into(), Some(file.path()), ctx),
            Err(e) => self.error = Some(format!("could not read {name}: {e}")),
        }
        #[cfg(target_arch = "wasm32")]
        {
            // Browsers read files asynchronously: hand the bytes over like a file-dialog pick.
            let ctx = ctx.clone();
            wasm_bindgen_futures::spawn_local(async move {
                let result = file.bytes_async().await;
                panels::deliver_file(name, result, None, &ctx);
            });
        }
    }
}

impl eframe::App for SceneWalkApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        let dt = ctx.input(|i| i.unstable_dt) * 1000.0;
        self.frame_ms = if self.frame_ms == 0.0 { dt } else { self.frame_ms * 0.95 + dt * 0.05 };
        self.poll_loading();
        self.poll_bodies();
        match self.export_outcome.lock().unwrap_or_else(std::sync::PoisonError::into_inner).take() {
            Some(Ok(note)) => self.status_note = Some(note),
            Some(Err(e)) => self.error = Some(e),
            None => {}
        }
        self.handle_dropped_files(&ctx);
        panels::poll_file_dialog(self, &ctx);
        clip_browser::poll(self);
        self.upload_scene(frame);
        self.skinning = skinning_backend(frame);
        if let Some(p) = &mut self.playback {
            p.advance(dt / 1000.0);
            if p.playing {
                ctx.request_repaint();
            }
        }
        if self.director.update(dt / 1000.0) {
            ctx.request_repaint();
        }
        autorun::step(self);
        if self.autorun.as_ref().is_some_and(autorun::Autorun::active) {
            // Polled, not drawn every frame: the loading it waits for has the page's thread meanwhile.
            ctx.request_repaint_after(autorun::POLL);
        }

        panels::menu_bar(self, ui);
        panels::status_bar(self, ui);
        panels::side_panel(self, ui);
        clip_browser::panel(self, ui);
        director::panel::panel(self, ui);
        egui::CentralPanel::default().frame(egui::Frame::NONE).show(ui, |ui| viewport::show(self, ui));
        director::pick_menu::show(self, &ctx);
        director::metrics_panel::window(self, &ctx);
    }

    #[cfg(target_arch = "wasm32")]
    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(&mut *self)
    }
}

/// Natively, skin on eframe's device with the compute kernel when it has compute shaders
/// (`SCENEWALK_CPU_SKINNING=1` keeps the CPU path); the web stays on the CPU (WebGL2 has no compute).
fn enable_gpu_skinning(rs: &egui_wgpu::RenderState, resources: &ViewportResources) {
    #[cfg(not(target_arch = "wasm32"))]
    {
        if std::env::var_os("SCENEWALK_CPU_SKINNING").is_some() {
            log::info!("SCENEWALK_CPU_SKINNING is set: characters are skinned on the CPU");
            return;
        }
        let flags = rs.adapter.get_downlevel_capabilities().flags;
        let ctx = crate::gpu::GpuContext::from_parts(rs.device.clone(), rs.queue.clone(), rs.adapter.get_info(), flags);
        if let Err(e) = pollster::block_on(resources.renderer().enable_gpu_skinning(&ctx)) {
            log::info!("characters are skinned on the CPU: {e}");
        }
    }
    #[cfg(target_arch = "wasm32")]
    let _ = (rs, resources);
}

/// The GPU the compute kernels of the programs run on: eframe's device when it is a real one (a
/// software rasteriser is slower than the CPU twins); on the web a WebGPU device (WebGL2 has no
/// compute shaders: `Compute::with_gpu` keeps the twins there).
fn compute_gpu(cc: &eframe::CreationContext<'_>) -> Option<crate::gpu::GpuContext> {
    let rs = cc.wgpu_render_state.as_ref()?;
    let info = rs.adapter.get_info();
    if info.device_type == wgpu::DeviceType::Cpu {
        return None;
    }
    let flags = rs.adapter.get_downlevel_capabilities().flags;
    Some(crate::gpu::GpuContext::from_parts(rs.device.clone(), rs.queue.clone(), info, flags))
}

fn skinning_backend(frame: &eframe::Frame) -> &'static str {
    let Some(rs) = frame.wgpu_render_state() else { return "CPU" };
    rs.renderer.read().callback_resources.get::<ViewportResources>().map_or("CPU", |r| r.renderer().skinning_backend())
}
