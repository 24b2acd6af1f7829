//! Menu bar, side panel and status bar.

use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};

use super::director::runner::NetworksState;
use super::{SceneWalkApp, loader::SceneSource};
use crate::{
    render::OrbitCamera,
    scene::{
        Category,
        affordance::{Affordance, ObjectInfo},
        analysis::FloorSource,
        procedural::Layout,
        units::{FrameFix, UpAxis},
    },
};

/// A picked or dropped file arrives here from the dialog's thread (natively) or task (web), with its
/// path where the platform tells it.
type Picked = Arc<Mutex<Option<(String, Result<Vec<u8>, String>, Option<PathBuf>)>>>;

fn picked() -> &'static Picked {
    static PICKED: OnceLock<Picked> = OnceLock::new();
    PICKED.get_or_init(Default::default)
}

pub fn open_file_dialog(ctx: &egui::Context) {
    let ctx = ctx.clone();
    let task = async move {
        let file =
            rfd::AsyncFileDialog::new().add_filter("glTF scene or character", &["glb", "gltf"]).pick_file().await;
        if let Some(file) = file {
            let bytes = file.read().await;
            #[cfg(not(target_arch = "wasm32"))]
            let path = Some(file.path().to_path_buf());
            #[cfg(target_arch = "wasm32")]
            let path = None;
            deliver_file(file.file_name(), Ok(bytes), path, &ctx);
        }
    };
    #[cfg(not(target_arch = "wasm32"))]
    std::thread::spawn(move || pollster::block_on(task));
    #[cfg(target_arch = "wasm32")]
    wasm_bindgen_futures::spawn_local(task);
}

pub fn deliver_file(name: String, bytes: Result<Vec<u8>, String>, path: Option<PathBuf>, ctx: &egui::Context) {
    if let Ok(mut slot) = picked().lock() {
        *slot = Some((name, bytes, path));
    }
    ctx.request_repaint();
}

pub fn poll_file_dialog(app: &mut SceneWalkApp, ctx: &egui::Context) {
    match picked().lock().ok().and_then(|mut s| s.take()) {
        Some((name, Ok(bytes), path)) => app.load_bytes(name, bytes.into(), path.as_deref(), ctx),
        Some((name, Err(e), _)) => app.error = Some(format!("could not read {name}: {e}")),
        None => {}
    }
}

pub fn menu_bar(app: &mut SceneWalkApp, ui: &mut egui::Ui) {
    egui::Panel::top("menu").show(ui, |ui| {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui
                    .button("Open glTF / GLB…")
                    .on_hover_text("A scene, or a rigged character for the selected cast member")
                    .clicked()
                {
                    open_file_dialog(ui.ctx());
                    ui.close();
                }
                let finished = app.director.takes.viewed().is_some_and(|t| t.finished);
                for (label, format) in [
                    ("Export take as GLB…", crate::synth::export::Format::Glb),
                    ("Export take as BVH…", crate::synth::export::Format::Bvh),
                ] {
                    let hint =
                        "Each character's motion, on its own rig when it wears a character (one animation per step)";
                    if ui.add_enabled(finished, egui::Button::new(label)).on_hover_text(hint).clicked() {
                        super::take_export::export(app, format, app.export_outcome.clone(), ui.ctx());
                        ui.close();
                    }
                }
                if ui.button("Open motion file…").clicked() {
                    app.show_clips = true;
                    super::clip_browser::open_motion_dialog(ui.ctx());
                    ui.close();
                }
                ui.separator();
                for (label, layout) in [
                    ("Apartment", Layout::Apartment),
                    ("Living room", Layout::LivingRoom),
                    ("Bedroom", Layout::Bedroom),
                ] {
                    if ui.button(format!("New room: {label}")).clicked() {
                        let seed = match &app.source {
                            SceneSource::Generated { seed, .. } => seed + 1,
                            SceneSource::File { .. } => 0,
                        };
                        let ctx = ui.ctx().clone();
                        app.fix_override = None;
                        app.load(SceneSource::Generated { layout, seed }, None, &ctx);
                        ui.close();
                    }
                }
            });
            ui.menu_button("View", |ui| {
                if ui.button("Reset view").clicked() {
                    app.camera = OrbitCamera::framing(app.scene.bounds());
                    ui.close();
                }
                ui.checkbox(&mut app.show_grid, "Floor grid");
                ui.checkbox(&mut app.show_clips, "Clip browser");
                ui.checkbox(&mut app.show_program, "Program panel");
                ui.checkbox(&mut app.director.show_metrics, "Metrics");
            });
            ui.separator();
            ui.toggle_value(&mut app.show_clips, "Clips").on_hover_text("Browse and play motion clips");
            ui.toggle_value(&mut app.show_program, "Program").on_hover_text("Action programs for the characters");
        });
    });
}

pub fn status_bar(app: &mut SceneWalkApp, ui: &mut egui::Ui) {
    egui::Panel::bottom("status").show(ui, |ui| {
        ui.horizontal(|ui| {
            ui.label(&app.adapter);
            ui.separator();
            ui.label(format!("{:.1} ms/frame", app.frame_ms));
            ui.separator();
            ui.label(format!("skinning: {}", app.skinning));
            ui.separator();
            ui.label(format!("{} · {} triangles", app.scene.name, app.scene.triangle_count()));
            if let Some(note) = &app.status_note {
                ui.separator();
                ui.label(note);
            }
            if let Some(task) = &app.loading {
                ui.separator();
                ui.label(format!("loading {}: {}", task.label, task.progress.stage));
                ui.add(egui::ProgressBar::new(task.progress.fraction).desired_width(160.0).show_percentage());
                if ui.button("Cancel").clicked() {
                    task.cancel();
                }
            }
            if let NetworksState::Loading(step) = &app.director.runner.networks {
                ui.separator();
                loading(ui, step.as_deref().unwrap_or("loading the networks…"));
            } else if app.director.runner.warming > 0 {
                ui.separator();
                loading(ui, "preparing the scene for takes (the neural map's scene contexts)…");
            }
        });
    });
}

/// A line of page-load work: an hourglass, not a spinner. A spinner draws every frame, and where the
/// browser composites in software a frame takes the page's thread from the loading it shows.
pub fn loading(ui: &mut egui::Ui, what: &str) {
    ui.label(format!("⏳ {what}"));
}

pub fn side_panel(app: &mut SceneWalkApp, ui: &mut egui::Ui) {
    egui::Panel::left("side").default_size(310.0).resizable(true).show(ui, |ui| {
        egui::ScrollArea::vertical().show(ui, |ui| {
            if let Some(err) = app.error.clone() {
                ui.colored_label(egui::Color32::from_rgb(200, 40, 40), format!("⚠ {err}"));
                ui.label("The previous scene is still loaded.");
                if ui.button("Dismiss").clicked() {
                    app.error = None;
                }
                ui.separator();
            }
            if !app.has_renderer {
                ui.colored_label(egui::Color32::from_rgb(200, 40, 40), "No wgpu renderer: the 3D view is unavailable.");
            }
            scene_section(app, ui);
            ui.separator();
            selection_section(app, ui);
        });
    });
}

fn scene_section(app: &mut SceneWalkApp, ui: &mut egui::Ui) {
    ui.heading("Scene");
    ui.label(app.source.label());
    ui.label(format!("{} objects, {} triangles", app.scene.objects.len(), app.scene.triangle_count()));
    if let Some(a) = &app.analysis {
        let floor = match a.floor.source {
            FloorSource::Detected => format!("floor at {:.2} m ({:.1} m²)", a.floor.height, a.floor.area),
            FloorSource::AssumedGroundPlane => {
                format!("no floor found: ground plane assumed at {:.2} m", a.floor.height)
            }
        };
        ui.label(floor);
        ui.label(format!(
            "walkable {:.0}% of the floor ({:.0} cm cells) · SDF {}×{}×{} at {:.0} mm",
            a.walkable.walkable_fraction() * 100.0,
            a.walkable.cell * 100.0,
            a.sdf.dims.x,
            a.sdf.dims.y,
            a.sdf.dims.z,
            a.sdf.voxel * 1000.0
        ));
        for w in &a.warnings {
            ui.colored_label(egui::Color32::from_rgb(190, 120, 0), w);
        }
    }
    ui.collapsing("Units and up axis", |ui| {
        ui.label(format!("Assumed: {}", app.scene.frame.reason));
        if let SceneSource::File { .. } = app.source {
            let current = app.fix_override.clone().unwrap_or_else(|| app.scene.frame.clone());
            let (mut up, mut scale) = (current.up, current.scale);
            ui.horizontal(|ui| {
                ui.label("Up");
                ui.radio_value(&mut up, UpAxis::Y, "Y");
                ui.radio_value(&mut up, UpAxis::Z, "Z");
            });
            ui.horizontal(|ui| {
                ui.label("Metres per unit");
                ui.add(egui::DragValue::new(&mut scale).range(0.0001..=100.0).speed(0.01));
                for (label, s) in [("m", 1.0), ("cm", 0.01), ("½", 0.5)] {
                    if ui.small_button(label).clicked() {
                        scale = s;
                    }
                }
            });
            if up != current.up || scale != current.scale {
                app.fix_override = Some(FrameFix::user(up, scale));
            }
            if app.fix_override.is_some() && ui.button("Re-import with these").clicked() {
                let ctx = ui.ctx().clone();
                let source = app.source.clone();
                app.load(source, app.fix_override.clone(), &ctx);
            }
        } else {
            ui.label("Generated scenes are in metres, Y up.");
        }
    });
}

fn selection_section(app: &mut SceneWalkApp, ui: &mut egui::Ui) {
    ui.heading("Selection");
    let info = app.selected.and_then(|i| app.analysis.as_ref().and_then(|a| a.objects.get(i))).cloned();
    match info {
        Some(info) => {
            object_details(ui, &info);
            correction(app, ui, &info);
        }
        None => {
            ui.label("Click an object in the view. F frames it, double-click resets the view.");
        }
    }
}

/// Lets the user set the selected object's category and affordances; a change is kept in the scene's
/// labels (saved to its sidecar natively) and the scene is analysed again with it.
fn correction(app: &mut SceneWalkApp, ui: &mut egui::Ui, o: &ObjectInfo) {
    let SceneSource::File { labels, sidecar, .. } = &mut app.source else {
        ui.label("Corrections are kept for scene files (generated rooms are always analysed afresh).");
        return;
    };
    let mut category = o.category;
    let mut affords = o.affordances.clone();
    ui.horizontal(|ui| {
        ui.label("Correct: category");
        egui::ComboBox::from_id_salt("category").selected_text(format!("{category:?}")).show_ui(ui, |ui| {
            for c in Category::ALL {
                ui.selectable_value(&mut category, c, format!("{c:?}"));
            }
        });
    });
    ui.horizontal_wrapped(|ui| {
        for a in [Affordance::Sit, Affordance::Lie, Affordance::StandOn, Affordance::Touch, Affordance::Obstacle] {
            let mut on = affords.contains(&a);
            if ui.checkbox(&mut on, a.label()).changed() {
                if on {
                    affords.push(a);
                } else {
                    affords.retain(|x| *x != a);
                }
            }
        }
    });
    if category == o.category && affords == o.affordances {
        return;
    }
    let label = labels.objects.entry(o.name.clone()).or_default();
    label.category = Some(category);
    label.affordances = Some(affords);
    // Only a native file has a place beside it; on the web the labels last the session.
    if let Some(Err(e)) = sidecar.as_deref().map(|path| labels.save(path)) {
        app.error = Some(e.to_string());
    }
    let (ctx, source, fix) = (ui.ctx().clone(), app.source.clone(), app.fix_override.clone());
    app.load(source, fix, &ctx);
}

fn object_details(ui: &mut egui::Ui, o: &ObjectInfo) {
    ui.strong(&o.name);
    ui.label(format!("category: {:?} (from {})", o.category, o.category_source));
    ui.label(format!("size: {:.2} × {:.2} × {:.2} m (x × y × z)", o.size.x, o.size.y, o.size.z));
    let affords: Vec<&str> = o.affordances.iter().map(|a| a.label()).collect();
    ui.label(format!("affords: {}", if affords.is_empty() { "nothing".to_string() } else { affords.join(", ") }));
    for s in &o.surfaces {
        ui.label(format!("· {:?} surface, {:.2} m free above: {}", s.kind, s.free_above, s.why));
    }
}
