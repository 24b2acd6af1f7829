//! The egui application: menu, side panel, 3D viewport, status bar. The only module that knows egui
//! (besides the paint callback in `render::viewport`).

mod loader;
mod panels;
mod viewport;

use std::sync::Arc;

use crate::{
    render::{viewport::ViewportResources, OrbitCamera},
    scene::{procedural::Layout, units::FrameFix, AnalysisOptions, Scene, SceneAnalysis},
};
use loader::{LoadTask, SceneSource};

/// MSAA samples of the 3D viewport.
const VIEWPORT_MSAA: u32 = 4;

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
}

impl SceneWalkApp {
    pub fn new(cc: &eframe::CreationContext<'_>) -> SceneWalkApp {
        let mut adapter = "no wgpu renderer".to_string();
        let has_renderer = if let Some(rs) = cc.wgpu_render_state.as_ref() {
            let info = rs.adapter.get_info();
            adapter = format!("{} ({:?})", info.name, info.backend);
            let resources = ViewportResources::new(&rs.device, rs.target_format, VIEWPORT_MSAA);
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
        };
        app.load(source, None, &cc.egui_ctx);
        app
    }

    fn load(&mut self, source: SceneSource, fix: Option<FrameFix>, ctx: &egui::Context) {
        if let Some(old) = self.loading.take() {
            old.cancel();
        }
        self.loading = Some(LoadTask::start(source, fix, self.analysis_options.clone(), ctx.clone()));
    }

    fn load_bytes(&mut self, name: String, bytes: Arc<[u8]>, ctx: &egui::Context) {
        self.fix_override = None;
        self.load(SceneSource::File { name, bytes }, None, ctx);
    }

    fn poll_loading(&mut self) {
        let Some(task) = &mut self.loading else { return };
        let Some(result) = task.poll() else { return };
        self.loading = None;
        match result {
            Ok(loaded) => {
                let new_file = loaded.scene.name != self.scene.name;
                self.source = loaded.source;
                self.scene = loaded.scene;
                self.analysis = Some(loaded.analysis);
                self.selected = None;
                self.hovered = None;
                self.error = None;
                self.upload_pending = true;
                if new_file {
                    self.camera = OrbitCamera::framing(self.scene.bounds());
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
                r.renderer.set_scene(&rs.device, &self.scene, floor);
            }
        }
        self.upload_pending = false;
    }

    fn handle_dropped_files(&mut self, ctx: &egui::Context) {
        let dropped = ctx.input(|i| i.raw.dropped_files.clone());
        let Some(file) = dropped.into_iter().next() else { return };
        let name = file.path().file_name().map_or_else(|| "dropped file".to_string(), |n| n.to_string_lossy().into_owned());
        #[cfg(not(target_arch = "wasm32"))]
        match file.bytes() {
            Ok(bytes) => self.load_bytes(name, bytes.into(), ctx),
            Err(e) => self.error = Some(format!("could not read {name}: {e}")),
        }
        #[cfg(target_arch = "wasm32")]
        {
            // Browsers read files asynchronously: hand the bytes over like a file-dialog pick.
            let ctx = ctx.clone();
            wasm_bindgen_futures::spawn_local(async move {
                let result = file.bytes_async().await;
                panels::deliver_file(name, result, &ctx);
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
        self.handle_dropped_files(&ctx);
        panels::poll_file_dialog(self, &ctx);
        self.upload_scene(frame);

        panels::menu_bar(self, ui);
        panels::status_bar(self, ui);
        panels::side_panel(self, ui);
        egui::CentralPanel::default().frame(egui::Frame::NONE).show(ui, |ui| viewport::show(self, ui));
        if self.loading.is_some() {
            ctx.request_repaint();
        }
    }

    #[cfg(target_arch = "wasm32")]
    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(&mut *self)
    }
}
