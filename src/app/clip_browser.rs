//! The clip browser: a right-hand panel listing the dataset's clips by dataset and content with a text
//! filter, the player controls and the playing clip's metadata, and "Open motion file…".

use std::sync::{Arc, Mutex, OnceLock};

use egui::{Color32, RichText};

use super::SceneWalkApp;
use super::clip_library::{Catalogue, ClipItem, ItemState};
use super::motion_file::PickedFile;

const ERROR: Color32 = Color32::from_rgb(200, 40, 40);
/// Derived (not performed) motion is told apart by colour wherever it shows.
const DERIVED: Color32 = Color32::from_rgb(170, 90, 200);

/// Motion files picked in the dialog arrive here from its thread (natively) or task (web).
type Picked = Arc<Mutex<Option<Vec<PickedFile>>>>;

fn picked() -> &'static Picked {
    static PICKED: OnceLock<Picked> = OnceLock::new();
    PICKED.get_or_init(Default::default)
}

pub fn open_motion_dialog(ctx: &egui::Context) {
    let ctx = ctx.clone();
    let task = async move {
        let dialog = rfd::AsyncFileDialog::new()
            .add_filter("motion (BVH, ASF + AMC, DeepMimic)", &["bvh", "amc", "asf", "txt", "json"]);
        let Some(handles) = dialog.pick_files().await else { return };
        let mut files = Vec::with_capacity(handles.len());
        for h in handles {
            #[cfg(not(target_arch = "wasm32"))]
            let path = Some(h.path().to_path_buf());
            #[cfg(target_arch = "wasm32")]
            let path = None;
            files.push(PickedFile { name: h.file_name(), path, bytes: h.read().await });
        }
        if let Ok(mut slot) = picked().lock() {
            *slot = Some(files);
        }
        ctx.request_repaint();
    };
    #[cfg(not(target_arch = "wasm32"))]
    std::thread::spawn(move || pollster::block_on(task));
    #[cfg(target_arch = "wasm32")]
    wasm_bindgen_futures::spawn_local(task);
}

/// Takes in picked files and finished imports; starts the clip that just became ready.
pub fn poll(app: &mut SceneWalkApp) {
    if let Some(files) = picked().lock().ok().and_then(|mut s| s.take()) {
        app.clips.open_user_files(files);
    }
    if let Some(clip) = app.clips.poll() {
        app.play(clip);
    }
}

pub fn panel(app: &mut SceneWalkApp, ui: &mut egui::Ui) {
    if !app.show_clips {
        return;
    }
    app.clips.ensure_catalogue();
    egui::Panel::right("clips").default_size(360.0).resizable(true).show(ui, |ui| {
        ui.horizontal(|ui| {
            ui.heading("Clips");
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                if ui.small_button("Close").clicked() {
                    app.show_clips = false;
                }
            });
        });
        if ui.button("Open motion file…").on_hover_text("BVH, DeepMimic .txt/.json, or an .amc with its .asf").clicked()
        {
            open_motion_dialog(ui.ctx());
        }
        if app.clips.user_file_loading {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.label("importing your file…");
            });
        }
        if let Some(e) = app.clips.file_error.clone() {
            ui.colored_label(ERROR, e.as_str());
            if ui.small_button("Dismiss").clicked() {
                app.clips.file_error = None;
            }
        }
        ui.separator();
        super::network_samples::section(app, ui);
        ui.separator();
        player(app, ui);
        ui.separator();
        list(app, ui);
    });
}

fn player(app: &mut SceneWalkApp, ui: &mut egui::Ui) {
    let Some(p) = &mut app.playback else {
        ui.label("Pick a clip below: the character in the room plays it.");
        return;
    };
    let clip = p.clip.clone();
    ui.strong(&clip.name);
    ui.horizontal(|ui| {
        if ui.button(if p.playing { "Pause" } else { "Play" }).clicked() {
            p.toggle();
        }
        ui.checkbox(&mut p.looping, "Loop");
        ui.add(egui::Slider::new(&mut p.speed, 0.1..=2.0).text("speed").fixed_decimals(1));
    });
    let last = p.frame_count().saturating_sub(1);
    let mut frame = p.frame();
    let scrub = ui.add(egui::Slider::new(&mut frame, 0..=last).text("frame"));
    if scrub.changed() {
        p.seek(frame);
    }
    let feet = match p.contacts() {
        [true, true] => "both feet",
        [true, false] => "left foot",
        [false, true] => "right foot",
        [false, false] => "no foot",
    };
    ui.label(format!("{:.2} s · action: {} · {feet} on the floor", p.time_s(), p.label().map_or("?", |a| a.name())));
    ui.checkbox(&mut app.show_contacts, "Foot-contact markers");
    ui.collapsing("Clip details", |ui| {
        let m = &clip.meta;
        ui.label(format!("source: {} · {}", m.dataset, m.files.join(", ")));
        ui.label(format!("content: {}", m.content));
        if let Some(style) = &m.style {
            ui.label(format!("style: {style}"));
        }
        if !m.performer.is_empty() {
            ui.label(format!("performer: {}", m.performer));
        }
        ui.label(format!("licence: {}", m.licence));
        ui.label(format!("{} frames at 30 fps ({:.1} s)", clip.frame_count(), clip.duration_s()));
        match &m.derived {
            Some(how) => {
                // The description says it is derived and how; the colour marks it apart.
                ui.colored_label(DERIVED, how.as_str());
            }
            None => {
                ui.label("real motion capture, retargeted to the body");
            }
        }
    });
}

/// A content's name and its items' indices.
type ContentGroup = (String, Vec<usize>);

fn list(app: &mut SceneWalkApp, ui: &mut egui::Ui) {
    match &app.clips.catalogue {
        Catalogue::NotListed | Catalogue::Listing => {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.label(format!("listing {}…", app.clips.root.display()));
            });
        }
        Catalogue::Unavailable(why) => {
            ui.label(why.as_str());
        }
        Catalogue::Listed => {}
    }
    ui.horizontal(|ui| {
        ui.label("Filter");
        ui.add(egui::TextEdit::singleline(&mut app.clip_filter).hint_text("walk, squat, hdm05, old…"));
    });
    let filter = app.clip_filter.trim().to_lowercase();
    // Top-level items (catalogue files and opened files) grouped by dataset, then content, in order.
    let mut groups: Vec<(String, Vec<ContentGroup>)> = Vec::new();
    for (i, item) in app.clips.items.iter().enumerate().filter(|(_, it)| it.derived_from.is_none()) {
        let matches = filter.is_empty()
            || matches_filter(item, &filter)
            || app
                .clips
                .children(i)
                .any(|c| app.clips.items.get(c).is_some_and(|child| matches_filter(child, &filter)));
        if !matches {
            continue;
        }
        let dataset = match groups.iter_mut().position(|(d, _)| *d == item.dataset) {
            Some(d) => d,
            None => {
                groups.push((item.dataset.clone(), Vec::new()));
                groups.len() - 1
            }
        };
        let contents = &mut groups[dataset].1;
        match contents.iter_mut().find(|(c, _)| *c == item.content) {
            Some((_, items)) => items.push(i),
            None => contents.push((item.content.clone(), vec![i])),
        }
    }
    if groups.is_empty() && !app.clips.items.is_empty() {
        ui.label("No clip matches the filter.");
    }
    let mut clicked = None;
    egui::ScrollArea::vertical().id_salt("clip list").show(ui, |ui| {
        for (dataset, contents) in &groups {
            let count: usize = contents.iter().map(|(_, items)| items.len()).sum();
            egui::CollapsingHeader::new(format!("{dataset} ({count})"))
                .id_salt(("dataset", dataset))
                .open((!filter.is_empty()).then_some(true))
                .show(ui, |ui| {
                    for (content, items) in contents {
                        egui::CollapsingHeader::new(format!("{content} ({})", items.len()))
                            .id_salt(("content", dataset, content))
                            .open((!filter.is_empty()).then_some(true))
                            .show(ui, |ui| {
                                for &i in items {
                                    row(app, ui, i, false, &mut clicked);
                                    for c in app.clips.children(i).collect::<Vec<_>>() {
                                        row(app, ui, c, true, &mut clicked);
                                    }
                                }
                            });
                    }
                });
        }
    });
    if let Some(i) = clicked {
        if let Some(clip) = app.clips.select(i) {
            app.play(clip);
        }
    }
}

fn row(app: &SceneWalkApp, ui: &mut egui::Ui, i: usize, derived: bool, clicked: &mut Option<usize>) {
    let Some(item) = app.clips.items.get(i) else { return };
    ui.horizontal(|ui| {
        if derived {
            ui.add_space(14.0);
        }
        let mut text = RichText::new(&item.label);
        if derived {
            text = text.color(DERIVED);
        }
        let selected = app.clips.selected == Some(i);
        let mut response = ui.selectable_label(selected, text);
        match &item.state {
            ItemState::Loading => {
                ui.spinner();
            }
            ItemState::Failed(e) => {
                ui.colored_label(ERROR, "failed").on_hover_text(e.as_str());
            }
            ItemState::Listed | ItemState::Ready(_) => {}
        }
        if let Some(split) = item.split {
            ui.weak(split.name());
        }
        if let Some(note) = &item.note {
            response = response.on_hover_text(note.as_str());
        }
        if response.clicked() {
            *clicked = Some(i);
        }
    });
    if let ItemState::Failed(e) = &item.state {
        if app.clips.selected == Some(i) {
            ui.colored_label(ERROR, e.as_str());
        }
    }
}

fn matches_filter(item: &ClipItem, filter: &str) -> bool {
    let style = item.source.as_ref().and_then(|s| s.style.as_deref()).unwrap_or("");
    [item.label.as_str(), item.content.as_str(), item.dataset.as_str(), style]
        .iter()
        .any(|s| s.to_lowercase().contains(filter))
}
