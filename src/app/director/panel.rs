//! The Program panel: the characters, the selected one's steps (reorder, change the action, remove)
//! and its text form, Go / Another take / Cancel with per-stage progress, each step's outcome, the
//! timeline, the overlay toggles and the avoid painter.

use egui::{Color32, RichText};

use super::ProgramState;
use super::editor::actions_for;
use super::runner::NetworksState;
use super::takes::Take;
use crate::app::SceneWalkApp;
use crate::motion::clip::FPS;
use crate::synth::program::Stage;
use crate::synth::steps::StepAction;

pub(super) const ERROR: Color32 = Color32::from_rgb(200, 40, 40);
const GOOD: Color32 = Color32::from_rgb(40, 140, 60);

/// A character's colour (linear RGB) as egui paints it.
pub fn swatch(c: [f32; 3]) -> Color32 {
    Color32::from(egui::Rgba::from_rgb(c[0], c[1], c[2]))
}

/// A small disc in a character's colour (the default fonts have no round glyph).
pub fn dot(ui: &mut egui::Ui, c: [f32; 3]) {
    let (rect, _) = ui.allocate_exact_size(egui::vec2(12.0, 12.0), egui::Sense::hover());
    ui.painter().circle_filled(rect.center(), 5.0, swatch(c));
}

pub fn panel(app: &mut SceneWalkApp, ui: &mut egui::Ui) {
    if !app.show_program {
        return;
    }
    egui::Panel::right("program").default_size(340.0).resizable(true).show(ui, |ui| {
        ui.horizontal(|ui| {
            ui.heading("Program");
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                if ui.small_button("Close").clicked() {
                    app.show_program = false;
                }
                ui.toggle_value(&mut app.director.show_metrics, "Metrics");
            });
        });
        egui::ScrollArea::vertical().id_salt("program scroll").show(ui, |ui| {
            networks_line(&app.director, ui);
            ui.separator();
            cast_section(&mut app.director, ui);
            ui.separator();
            steps_section(app, ui);
            ui.separator();
            run_section(app, ui);
            ui.separator();
            timeline_section(&mut app.director, &mut app.show_contacts, ui);
            ui.separator();
            overlay_section(&mut app.director, ui);
        });
    });
}

fn networks_line(p: &ProgramState, ui: &mut egui::Ui) {
    match &p.runner.networks {
        NetworksState::Loading(step) => {
            crate::app::panels::loading(ui, step.as_deref().unwrap_or("loading the networks…"));
        }
        NetworksState::Ready(backend) => {
            ui.weak(format!("networks ready ({backend})"));
        }
        NetworksState::Missing(why) => {
            ui.colored_label(ERROR, "The trained networks are missing, so programs cannot run (Go is off).");
            ui.label(RichText::new(why).small());
            ui.label(RichText::new("Train and export them (training/), which writes models/*.onnx.").small());
        }
    }
    if let Some(why) = &p.runner.compute_fault {
        ui.colored_label(ERROR, RichText::new(why).small());
    }
}

fn cast_section(p: &mut ProgramState, ui: &mut egui::Ui) {
    ui.horizontal_wrapped(|ui| {
        for (i, m) in p.cast.members.iter().enumerate() {
            dot(ui, m.color);
            let text = RichText::new(&m.name).color(swatch(m.color));
            if ui.selectable_label(p.cast.selected == i, text).clicked() && p.cast.selected != i {
                p.cast.selected = i;
                p.selected_step = None;
            }
        }
    });
    ui.horizontal(|ui| {
        if ui.add_enabled(p.cast.members.len() < super::cast::MAX_CAST, egui::Button::new("Add character")).clicked() {
            p.cast.add();
            p.selected_step = None;
        }
        if ui.add_enabled(p.cast.members.len() > 1, egui::Button::new("Remove")).clicked() {
            let i = p.cast.selected;
            p.cast.remove(i);
            p.selected_step = None;
        }
    });
    let styles = p.runner.styles.clone();
    let m = p.cast.selected_mut();
    ui.horizontal(|ui| {
        ui.label("Name");
        ui.text_edit_singleline(&mut m.name);
    });
    ui.horizontal(|ui| {
        ui.label("Walks");
        egui::ComboBox::from_id_salt("walking style").selected_text(m.style.as_deref().unwrap_or("any style")).show_ui(
            ui,
            |ui| {
                ui.selectable_value(&mut m.style, None, "any style");
                for s in &styles {
                    ui.selectable_value(&mut m.style, Some(s.clone()), s);
                }
            },
        );
    })
    .response
    .on_hover_text("The Bandai-Namco walking style of the clips this character walks on (matching base).");
    super::bodies::body_section(p, ui);
    let m = p.cast.selected_mut();
    ui.horizontal(|ui| match m.start {
        Some(s) => {
            ui.label(format!("starts at ({:.2}, {:.2})", s.x, s.z));
            if ui.small_button("Default spot").clicked() {
                m.start = None;
            }
        }
        None => {
            ui.label("starts at a default spot");
        }
    })
    .response
    .on_hover_text("Click the floor in the view and pick \"starts here\".");
}

/// A change to one step, made after the list is drawn.
enum StepEdit {
    Action(usize, StepAction),
    Up(usize),
    Down(usize),
    Remove(usize),
}

impl StepEdit {
    fn apply(self, p: &mut ProgramState) {
        let program = &mut p.cast.selected_mut().program;
        match self {
            StepEdit::Action(i, a) => program.set_action(i, a),
            StepEdit::Up(i) => {
                program.move_up(i);
                p.selected_step = Some(i.saturating_sub(1));
            }
            StepEdit::Down(i) => {
                program.move_down(i);
                p.selected_step = Some(i + 1);
            }
            StepEdit::Remove(i) => {
                program.remove(i);
                p.selected_step = None;
            }
        }
    }
}

fn steps_section(app: &mut SceneWalkApp, ui: &mut egui::Ui) {
    let analysis = app.analysis.clone();
    let p = &mut app.director;
    let who = p.cast.selected().name.clone();
    ui.strong(format!("{who}'s steps"));
    let outcome = p.takes.viewed().and_then(|t| t.characters.get(p.cast.selected)).and_then(|c| c.done());
    let steps = p.cast.selected().program.steps().to_vec();
    // The take's outcome per step, while the program is still the one it ran.
    let reports: Vec<(bool, Option<String>)> = outcome
        .filter(|t| t.result.steps.iter().map(|r| r.step.clone()).eq(steps.iter().map(ToString::to_string)))
        .map(|t| t.result.steps.iter().map(|s| (s.reached, s.error.clone())).collect())
        .unwrap_or_default();
    if steps.is_empty() {
        ui.weak("No steps yet: click an object or the floor in the view, or type below.");
    }
    let mut edit = None;
    for (i, s) in steps.iter().enumerate() {
        ui.horizontal(|ui| {
            let selected = p.selected_step == Some(i);
            let label =
                ui.selectable_label(selected, format!("{}. {s}", i + 1)).on_hover_text("Show its anchor candidates");
            if label.clicked() {
                p.selected_step = if selected { None } else { Some(i) };
            }
            let mut action = s.action;
            egui::ComboBox::from_id_salt(("step action", i)).width(70.0).selected_text(action.name()).show_ui(
                ui,
                |ui| {
                    for a in actions_for(&s.target, analysis.as_deref()) {
                        ui.selectable_value(&mut action, a, a.name());
                    }
                },
            );
            if action != s.action {
                edit = Some(StepEdit::Action(i, action));
            }
            if ui.add_enabled(i > 0, egui::Button::new("up").small()).on_hover_text("Earlier").clicked() {
                edit = Some(StepEdit::Up(i));
            }
            if ui.add_enabled(i + 1 < steps.len(), egui::Button::new("down").small()).on_hover_text("Later").clicked() {
                edit = Some(StepEdit::Down(i));
            }
            if ui.small_button("×").on_hover_text("Remove").clicked() {
                edit = Some(StepEdit::Remove(i));
            }
            match reports.get(i) {
                Some((true, _)) => {
                    ui.colored_label(GOOD, "done");
                }
                Some((false, Some(e))) => {
                    ui.colored_label(ERROR, "not done").on_hover_text(e.as_str());
                }
                _ => {}
            }
        });
        if let Some((false, Some(e))) = reports.get(i) {
            ui.colored_label(ERROR, format!("step {}: {e}", i + 1));
        }
    }
    if let Some(e) = edit {
        e.apply(p);
    }
    if !steps.is_empty() && ui.small_button("Clear steps").clicked() {
        p.cast.selected_mut().program.clear();
        p.selected_step = None;
    }
    ui.label("Text form");
    let index = p.cast.selected;
    let m = p.cast.selected_mut();
    // A stable id: typing a step adds a row above the field, which would move an automatic id and
    // take the focus away mid-word.
    let field = egui::TextEdit::multiline(&mut m.program.text)
        .id_salt(("program text", index))
        .desired_rows(2)
        .desired_width(f32::INFINITY)
        .hint_text("sit on the sofa, then lie on the bed; or sit@sofa_1; stand@(1.2,0.4)");
    if ui.add(field).changed() {
        m.program.text_edited();
        p.selected_step = None;
    }
    for problem in p.cast.selected().program.problems(analysis.as_deref()) {
        ui.colored_label(ERROR, problem);
    }
}

/// The fraction shown for `stage` while the worker is at `at`.
fn stage_fraction(stage: Stage, at: (Stage, f32)) -> f32 {
    let index = |s: Stage| Stage::ALL.iter().position(|x| *x == s).unwrap_or(0);
    match index(stage).cmp(&index(at.0)) {
        std::cmp::Ordering::Less => 1.0,
        std::cmp::Ordering::Equal => at.1.clamp(0.0, 1.0),
        std::cmp::Ordering::Greater => 0.0,
    }
}

fn run_section(app: &mut SceneWalkApp, ui: &mut egui::Ui) {
    let (Some(analysis), scene) = (app.analysis.clone(), app.scene.clone()) else {
        ui.weak("Programs run once the scene is analysed.");
        return;
    };
    let p = &mut app.director;
    let running = p.takes.in_flight().is_some();
    let can_run = p.runner.can_run();
    let another = p.can_add_take(&analysis, &scene);
    let replan = p.replans_routes(&analysis, &scene);
    ui.horizontal(|ui| {
        use crate::synth::program::MotionBase;
        ui.label("Walking from");
        ui.selectable_value(&mut p.base, MotionBase::Full, "real clips + networks").on_hover_text(
            "Motion matching over the Bandai-Namco clips along the route as the Path Refiner samples it \
             (each seed walks its own natural path), the upper body styled by the Motion Synthesizer, \
             entries into sits and lies on transition clips",
        );
        ui.selectable_value(&mut p.base, MotionBase::RefinedMatching, "real clips, refined paths")
            .on_hover_text("Motion matching along the Path Refiner's route, the clips' own upper body");
        ui.selectable_value(&mut p.base, MotionBase::Matching, "real clips, planned paths")
            .on_hover_text("Motion matching along the planned route itself");
        let networks = ui.selectable_label(p.base == MotionBase::Network, "networks");
        if networks
            .on_hover_text("The paper's transformer CVAE between intermediate anchors, as trained here")
            .clicked()
        {
            p.set_base(MotionBase::Network);
        }
    });
    ui.horizontal(|ui| {
        let go = ui.add_enabled(can_run && !running, egui::Button::new(RichText::new("Go").strong()));
        let hint = if replan {
            "Only the painted regions changed: keep the anchors and neural maps, re-plan the routes"
        } else {
            "Run every character's program (from the seed)"
        };
        if go.on_hover_text(hint).clicked() {
            p.go(&scene, &analysis, false);
        }
        let more = ui.add_enabled(can_run && !running && another, egui::Button::new("Another take"));
        if more.on_hover_text("The same programs with the next seed (up to 10 takes are kept)").clicked() {
            p.go(&scene, &analysis, true);
        }
        if ui.add_enabled(running, egui::Button::new("Cancel")).clicked() {
            p.cancel();
        }
        ui.label("seed");
        ui.add_enabled(!running, egui::DragValue::new(&mut p.seed));
    });
    if let Some(n) = &p.notice {
        ui.colored_label(ERROR, n.as_str());
    }
    if let Some(k) = &p.kept {
        ui.weak(k.as_str());
    }
    let Some(take) = p.takes.list.last() else { return };
    if let Some(e) = &take.error {
        ui.colored_label(ERROR, format!("take {}: {e}", p.takes.list.len()));
    }
    for (i, c) in take.characters.iter().enumerate() {
        let Some(m) = p.cast.members.get(i) else { continue };
        ui.horizontal_wrapped(|ui| {
            dot(ui, m.color);
            ui.label(&m.name);
            match (&c.outcome, c.progress) {
                (Some(Ok(t)), _) => {
                    let reached = t.result.steps.iter().filter(|s| s.reached).count();
                    let mut s = format!("{reached}/{} steps, {} frames", t.result.steps.len(), t.result.refined.len());
                    if t.delay > 0 {
                        s += &format!(", waited {:.1} s", t.delay as f32 / FPS);
                    }
                    if t.replans > 0 {
                        s += &format!(", re-planned {}×", t.replans);
                    }
                    if let Some(style) = &t.result.style {
                        s += &format!(", walks {style}");
                    }
                    ui.label(s);
                    if t.conflicts > 0 {
                        ui.colored_label(ERROR, format!("{} frames too close to another", t.conflicts));
                    }
                }
                (Some(Err(e)), _) => {
                    ui.colored_label(ERROR, e.as_str());
                }
                (None, Some((stage, _))) => {
                    crate::app::panels::loading(ui, stage.name());
                }
                (None, None) if !take.finished => {
                    ui.weak("waiting");
                }
                (None, None) => {
                    ui.weak("not run");
                }
            }
        });
        if let Some(at) = c.progress {
            for stage in Stage::ALL {
                let f = stage_fraction(stage, at);
                ui.add(egui::ProgressBar::new(f).desired_height(12.0).text(RichText::new(stage.name()).small()));
            }
        }
    }
}

fn take_label(t: &Take, k: usize) -> String {
    format!("take {} (seed {}){}", k + 1, t.seed, if t.finished { "" } else { " …" })
}

fn timeline_section(p: &mut ProgramState, contacts: &mut bool, ui: &mut egui::Ui) {
    if p.takes.list.is_empty() {
        return;
    }
    ui.strong("Playback");
    if p.takes.list.len() > 1 {
        let current = p.takes.viewing.min(p.takes.list.len() - 1);
        egui::ComboBox::from_id_salt("view take").selected_text(take_label(&p.takes.list[current], current)).show_ui(
            ui,
            |ui| {
                for k in 0..p.takes.list.len() {
                    let label = take_label(&p.takes.list[k], k);
                    if ui.selectable_label(p.takes.viewing == k, label).clicked() {
                        p.takes.viewing = k;
                        p.takes.generation += 1;
                    }
                }
            },
        );
    }
    let Some(take) = p.takes.viewed() else { return };
    let frames = take.frames(p.optimised);
    let label = take.characters.get(p.cast.selected).and_then(|c| c.label(p.timeline.frame(frames)));
    ui.horizontal(|ui| {
        if ui.button(if p.timeline.playing { "Pause" } else { "Play" }).clicked() {
            p.timeline.toggle(frames);
        }
        ui.checkbox(&mut p.timeline.looping, "Loop");
        ui.add(egui::Slider::new(&mut p.timeline.speed, 0.1..=2.0).text("speed").fixed_decimals(1));
    });
    let mut frame = p.timeline.frame(frames);
    let last = frames.saturating_sub(1);
    if ui.add(egui::Slider::new(&mut frame, 0..=last).text("frame")).changed() {
        p.timeline.seek(frame);
    }
    ui.horizontal(|ui| {
        ui.label(format!("{:.2} s", frame as f32 / FPS));
        if let Some(a) = label {
            ui.label(format!("· {}: {}", p.cast.selected().name, a.name()));
        }
    });
    ui.horizontal(|ui| {
        ui.label("Motion");
        ui.selectable_value(&mut p.optimised, true, "optimised");
        ui.selectable_value(&mut p.optimised, false, "raw");
    })
    .response
    .on_hover_text("Before and after the post-optimisation (contact, penetration, foot skating)");
    ui.checkbox(contacts, "Foot-contact markers");
}

fn overlay_section(p: &mut ProgramState, ui: &mut egui::Ui) {
    ui.strong("Overlays");
    ui.horizontal_wrapped(|ui| {
        ui.checkbox(&mut p.toggles.candidates, "anchor candidates").on_hover_text("Of the selected step");
        ui.checkbox(&mut p.toggles.anchors, "chosen anchors");
        ui.checkbox(&mut p.toggles.map, "neural map");
        ui.checkbox(&mut p.toggles.routes, "routes");
    });
    ui.horizontal(|ui| {
        ui.toggle_value(&mut p.painting, "Paint regions to avoid")
            .on_hover_text("Left-drag on the floor marks where the characters must not walk (shift-drag pans)");
        if ui.add_enabled(!p.mask.is_empty(), egui::Button::new("Clear")).clicked() {
            p.mask.clear();
        }
    });
    if p.painting {
        ui.horizontal(|ui| {
            ui.checkbox(&mut p.erasing, "erase");
            ui.add(egui::Slider::new(&mut p.brush, super::BRUSH_RANGE).text("brush (m)").fixed_decimals(2));
        });
    }
    if !p.mask.is_empty() {
        ui.weak(format!("{} cells to avoid", p.mask.count()));
    }
}
