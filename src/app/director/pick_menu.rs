//! The small menu at a click in the view: the actions the clicked object affords (plus standing,
//! squatting and walking beside it), or for a floor point standing / walking there and making it the
//! selected character's start. Escape or a press outside closes it.

use glam::Vec3;

use super::editor::{actions_for, floor_target};
use crate::app::SceneWalkApp;
use crate::scene::Category;
use crate::synth::steps::{StepAction, StepSpec, TargetSpec};

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Picked {
    /// Index into the analysis' objects.
    Object(usize),
    /// A point on the floor.
    Floor(Vec3),
}

#[derive(Clone, Copy, Debug)]
pub struct PendingPick {
    pub pos: egui::Pos2,
    pub target: Picked,
}

/// What a ray hit means for a program: the floor (or nothing: the floor plane) is a point; anything
/// else is that object.
pub fn classify(app: &SceneWalkApp, hit: Option<(usize, Vec3)>, ray: (Vec3, Vec3)) -> Option<Picked> {
    let a = app.analysis.as_ref()?;
    match hit {
        Some((i, _)) if a.objects.get(i).is_some_and(|o| o.category != Category::Floor) => Some(Picked::Object(i)),
        Some((_, p)) => Some(Picked::Floor(Vec3::new(p.x, a.floor.height, p.z))),
        None => {
            let (o, d) = ray;
            let t = (a.floor.height - o.y) / d.y;
            (d.y.abs() > 1e-6 && t > 0.0 && t.is_finite()).then(|| Picked::Floor(o + d * t))
        }
    }
}

/// How the menu words an action at an object.
fn phrase(action: StepAction) -> &'static str {
    match action {
        StepAction::Sit => "Sit on",
        StepAction::Lie => "Lie on",
        StepAction::Stand => "Stand beside",
        StepAction::Squat => "Squat beside",
        StepAction::Reach => "Reach / touch",
        StepAction::WalkTo => "Walk to",
    }
}

pub fn show(app: &mut SceneWalkApp, ctx: &egui::Context) {
    let Some(pick) = app.director.pick else { return };
    if ctx.input(|i| i.key_pressed(egui::Key::Escape)) {
        app.director.pick = None;
        return;
    }
    let who = app.director.cast.selected().name.clone();
    let mut chosen: Option<StepSpec> = None;
    let mut start_here = None;
    let mut close = false;
    let area = egui::Area::new(egui::Id::unique("program pick menu"))
        .fixed_pos(pick.pos + egui::vec2(8.0, 8.0))
        .order(egui::Order::Foreground)
        .show(ctx, |ui| {
            egui::Frame::popup(ui.style()).show(ui, |ui| {
                ui.set_min_width(170.0);
                match pick.target {
                    Picked::Object(i) => {
                        let Some(o) = app.analysis.as_ref().and_then(|a| a.objects.get(i)) else {
                            close = true;
                            return;
                        };
                        ui.strong(format!("{} ({:?})", o.name, o.category));
                        ui.weak(format!("add to {who}'s program:"));
                        let target = TargetSpec::Object(o.name.clone());
                        for action in actions_for(&target, app.analysis.as_deref()) {
                            if ui.button(phrase(action)).clicked() {
                                chosen = Some(StepSpec { action, target: target.clone() });
                            }
                        }
                    }
                    Picked::Floor(p) => {
                        ui.strong(format!("floor at ({:.2}, {:.2})", p.x, p.z));
                        let walkable = app.analysis.as_ref().is_some_and(|a| a.walkable.is_walkable(p));
                        if !walkable {
                            ui.colored_label(egui::Color32::from_rgb(190, 120, 0), "not walkable here");
                        }
                        ui.weak(format!("add to {who}'s program:"));
                        for (label, action) in [
                            ("Stand here", StepAction::Stand),
                            ("Walk here", StepAction::WalkTo),
                            ("Squat here", StepAction::Squat),
                        ] {
                            if ui.add_enabled(walkable, egui::Button::new(label)).clicked() {
                                chosen = Some(StepSpec { action, target: floor_target(p.x, p.z) });
                            }
                        }
                        ui.separator();
                        if ui.add_enabled(walkable, egui::Button::new(format!("{who} starts here"))).clicked() {
                            start_here = Some(p);
                        }
                    }
                }
                if ui.small_button("Close").clicked() {
                    close = true;
                }
            });
        });
    let pressed_outside = ctx.input(|i| {
        i.pointer.any_pressed() && i.pointer.press_origin().is_some_and(|p| !area.response.rect.contains(p))
    });
    if let Some(spec) = chosen {
        let m = app.director.cast.selected_mut();
        m.program.push(spec);
        app.director.selected_step = Some(m.program.steps().len() - 1);
        close = true;
    }
    if let Some(p) = start_here {
        app.director.cast.selected_mut().start = Some(p);
        close = true;
    }
    if close || pressed_outside {
        app.director.pick = None;
    }
}
