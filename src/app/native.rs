//! The desktop app's start: an eframe window with the wgpu renderer (the CLI's `app` subcommand and
//! the default command call it).

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Context as _;

use crate::character::Character;

/// Opens the app window and runs it until it closes. `autorun`: a program (and seed) the first
/// character runs by itself once the scene is ready; `scene`: a glTF/GLB opened at start;
/// `characters`: per cast member its character file (`None`: the mannequin).
pub fn run_native(
    autorun: Option<(String, u64)>,
    scene: Option<PathBuf>,
    characters: Vec<Option<PathBuf>>,
) -> anyhow::Result<()> {
    // Read before the window opens, so a bad file is a clear error on the command line.
    let bodies = characters
        .iter()
        .map(|path| {
            let Some(path) = path else { return Ok(None) };
            let c = Character::from_file(path).with_context(|| format!("loading the character {}", path.display()))?;
            Ok(Some(Arc::new(c)))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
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
        app.set_bodies(bodies);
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
