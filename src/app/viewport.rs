//! The 3D view: camera interaction, picking, and the paint callback.

use egui::{Sense, Vec2};
use glam::Vec2 as GVec2;

use super::SceneWalkApp;
use crate::render::{FrameParams, OrbitCamera, viewport::ViewportCallback};

pub fn show(app: &mut SceneWalkApp, ui: &mut egui::Ui) {
    let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
    let aspect = rect.width() / rect.height().max(1.0);

    // Left drag orbits, right or middle drag (or shift + left) pans, the wheel zooms.
    let shift = ui.input(|i| i.modifiers.shift);
    let delta = response.drag_delta();
    if response.dragged_by(egui::PointerButton::Primary) && !shift {
        app.camera.orbit(GVec2::new(delta.x, delta.y));
    } else if response.dragged_by(egui::PointerButton::Secondary)
        || response.dragged_by(egui::PointerButton::Middle)
        || (response.dragged_by(egui::PointerButton::Primary) && shift)
    {
        app.camera.pan(GVec2::new(delta.x, delta.y), rect.height());
    }
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            app.camera.zoom(scroll / 50.0);
        }
    }

    let pick = |app: &SceneWalkApp, pos: egui::Pos2| {
        let a = app.analysis.as_ref()?;
        let uv = (pos - rect.min) / rect.size();
        let (o, d) = app.camera.ray(GVec2::new(uv.x, uv.y), aspect);
        a.bvh.ray_cast(o, d, 1000.0).map(|h| h.object)
    };
    app.hovered = response.hover_pos().and_then(|p| pick(app, p));
    if response.double_clicked() {
        app.camera = OrbitCamera::framing(app.scene.bounds());
    } else if response.clicked() {
        app.selected = response.interact_pointer_pos().and_then(|p| pick(app, p));
    }
    if ui.input(|i| i.key_pressed(egui::Key::F)) {
        let bounds = app.selected.and_then(|i| app.scene.objects.get(i)).map_or(app.scene.bounds(), |o| o.bounds());
        app.camera.frame(bounds);
    }

    let ppp = ui.ctx().pixels_per_point();
    let size = [(rect.width() * ppp).round().max(1.0) as u32, (rect.height() * ppp).round().max(1.0) as u32];
    let params =
        FrameParams { camera: app.camera, selected: app.selected, hovered: app.hovered, show_grid: app.show_grid };
    let characters = app.characters();
    ui.painter().add(egui_wgpu::Callback::new_paint_callback(rect, ViewportCallback { params, characters, size }));
    if app.analysis.is_none() {
        ui.painter().text(
            rect.center_top() + Vec2::new(0.0, 20.0),
            egui::Align2::CENTER_TOP,
            "analysing the scene…",
            egui::FontId::proportional(16.0),
            egui::Color32::from_gray(40),
        );
    }
}
