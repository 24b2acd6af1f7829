//! The desktop app's start: an eframe window with the wgpu renderer (the CLI's `app` subcommand and
//! the default command call it).

use std::path::PathBuf;

/// Opens the app window and runs it until it closes. `autorun`: a program (and seed) the first
/// character runs by itself once the scene is ready; `scene`: a glTF/GLB opened at start.
pub fn run_native(autorun: Option<(String, u64)>, scene: Option<PathBuf>) -> anyhow::Result<()> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("scenewalk")
            .with_inner_size([1400.0, 900.0])
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    let start = move |cc: &eframe::CreationContext<'_>| -> Result<Box<dyn eframe::App>, _> {
        let mut app = super::SceneWalkApp::new(cc);
        if let Some((program, seed)) = autorun {
            app.set_autorun(program, seed, scene.is_some());
        }
        if let Some(path) = &scene {
            let name =
                path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
            let bytes = std::fs::read(path).map_err(|e| e.to_string());
            super::SceneWalkApp::open_bytes(name, bytes, Some(path.clone()), &cc.egui_ctx);
        }
        Ok(Box::new(app))
    };
    eframe::run_native("scenewalk", options, Box::new(start))
        .map_err(|e| anyhow::anyhow!("the app failed to start: {e}"))
}
