//! The 3D view: camera interaction, picking (objects, and floor points for programs), painting
//! regions to avoid, and the paint callback.

use egui::{Sense, Vec2};
use glam::{Vec2 as GVec2, Vec3};

use super::SceneWalkApp;
use super::director::pick_menu::{self, PendingPick, Picked};
use crate::render::{FrameParams, OrbitCamera, Overlay, viewport::ViewportCallback};

pub fn show(app: &mut SceneWalkApp, ui: &mut egui::Ui) {
    let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
    let aspect = rect.width() / rect.height().max(1.0);
    let ray_at = |app: &SceneWalkApp, pos: egui::Pos2| {
        let uv = (pos - rect.min) / rect.size();
        app.camera.ray(GVec2::new(uv.x, uv.y), aspect)
    };
    // What is under a screen point: the object and the hit point, and the ray.
    let hit_at = |app: &SceneWalkApp, pos: egui::Pos2| {
        let (o, d) = ray_at(app, pos);
        let hit = app.analysis.as_ref().and_then(|a| a.bvh.ray_cast(o, d, 1000.0)).map(|h| (h.object, h.point));
        (hit, (o, d))
    };

    // Left drag orbits (paints in paint mode), right or middle drag (or shift + left) pans, the wheel zooms.
    let shift = ui.input(|i| i.modifiers.shift);
    let painting = app.show_program && app.director.painting && app.analysis.is_some();
    let delta = response.drag_delta();
    let primary = response.dragged_by(egui::PointerButton::Primary) || (painting && response.clicked());
    if primary && painting && !shift {
        if let Some(pos) = response.interact_pointer_pos() {
            let (hit, ray) = hit_at(app, pos);
            if let Some(Picked::Floor(p)) = floor_point(app, hit, ray)
                && let Some(a) = app.analysis.clone()
            {
                app.director.paint(&a, p);
            }
        }
    } else if response.dragged_by(egui::PointerButton::Primary) && !shift {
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

    let pick = |app: &SceneWalkApp, pos: egui::Pos2| hit_at(app, pos).0.map(|(object, _)| object);
    app.hovered = response.hover_pos().and_then(|p| pick(app, p));
    if response.double_clicked() {
        app.camera = OrbitCamera::framing(app.scene.bounds());
        app.director.pick = None;
    } else if response.clicked() && !painting {
        let pos = response.interact_pointer_pos();
        app.selected = pos.and_then(|p| pick(app, p));
        // With the Program panel open a click also offers steps for what was clicked; a floor point
        // is not a selection (the whole floor would light up).
        if app.show_program
            && let Some(pos) = pos
        {
            let (hit, ray) = hit_at(app, pos);
            let target = pick_menu::classify(app, hit, ray);
            if let Some(Picked::Floor(_)) = target {
                app.selected = None;
            }
            app.director.pick = target.map(|target| PendingPick { pos, target });
        }
    }
    if ui.input(|i| i.key_pressed(egui::Key::F)) && !ui.ctx().egui_wants_keyboard_input() {
        let bounds = app.selected.and_then(|i| app.scene.objects.get(i)).map_or(app.scene.bounds(), |o| o.bounds());
        app.camera.frame(bounds);
    }

    let ppp = ui.ctx().pixels_per_point();
    let size = [(rect.width() * ppp).round().max(1.0) as u32, (rect.height() * ppp).round().max(1.0) as u32];
    let characters = app.characters();
    let moved = app.director.moved_objects();
    let cast = app.director.cast.members.len() == characters.len();
    if app.director.follow
        && cast
        && let Some(c) = characters.get(app.director.cast.selected)
    {
        // Eased, so the view does not shake with the pelvis.
        let at = head(c) - Vec3::new(0.0, 0.6, 0.0);
        app.camera.target = app.camera.target.lerp(at, 0.15);
        ui.ctx().request_repaint();
    }
    let params =
        FrameParams { camera: app.camera, selected: app.selected, hovered: app.hovered, show_grid: app.show_grid };
    let labels: Vec<(String, [f32; 3], Vec3)> = if cast {
        app.director.cast.members.iter().zip(&characters).map(|(m, c)| (m.name.clone(), m.color, head(c))).collect()
    } else {
        Vec::new()
    };
    let overlay = match (&app.analysis, app.show_program) {
        (Some(a), true) => {
            let a = a.clone();
            app.director.overlay(&a, &app.scene)
        }
        _ => empty_overlay(),
    };
    ui.painter().add(egui_wgpu::Callback::new_paint_callback(
        rect,
        ViewportCallback { params, characters, overlay, moved, size },
    ));
    name_labels(app, ui, rect, &labels);
    if painting && let Some(pos) = response.hover_pos() {
        let (hit, ray) = hit_at(app, pos);
        if let Some(Picked::Floor(c)) = floor_point(app, hit, ray) {
            brush_outline(app, ui, rect, c);
        }
    }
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

/// The top of a drawn character's head.
fn head(c: &crate::render::CharacterDraw) -> Vec3 {
    let skel = c.body.as_ref().map_or(crate::body::Skeleton::canonical(), |b| &b.0.body.skeleton);
    let head = crate::body::Joint::Head as usize;
    let top = skel.end_sites[head].map_or(0.15, |e| e.length());
    skel.joint_positions(&c.pose)[head] + Vec3::new(0.0, top, 0.0)
}

/// Each character's name over its head, in its colour, on a light plate.
fn name_labels(app: &SceneWalkApp, ui: &egui::Ui, rect: egui::Rect, labels: &[(String, [f32; 3], Vec3)]) {
    let vp = app.camera.view_proj(rect.width() / rect.height().max(1.0));
    let painter = ui.painter_at(rect);
    for (name, color, at) in labels {
        let q = vp.project_point3(*at + Vec3::new(0.0, 0.12, 0.0));
        if !(q.z > 0.0 && q.z < 1.0 && q.x.abs() < 1.0 && q.y.abs() < 1.0) {
            continue; // behind the camera or off screen
        }
        let pos = rect.min + Vec2::new((q.x * 0.5 + 0.5) * rect.width(), (0.5 - q.y * 0.5) * rect.height());
        let font = egui::FontId::proportional(13.0);
        let galley = painter.layout_no_wrap(name.clone(), font, super::director::panel::swatch(*color));
        let plate = egui::Rect::from_center_size(pos, galley.size() + Vec2::new(8.0, 4.0));
        painter.rect_filled(plate, 3.0, egui::Color32::from_white_alpha(200));
        painter.galley(plate.min + Vec2::new(4.0, 2.0), galley, egui::Color32::BLACK);
    }
}

/// The floor point under the pointer for painting: objects standing on the floor do not stop the
/// brush (their cells are unwalkable anyway), so any hit is projected onto the floor plane.
fn floor_point(app: &SceneWalkApp, hit: Option<(usize, Vec3)>, ray: (Vec3, Vec3)) -> Option<Picked> {
    match pick_menu::classify(app, hit, ray)? {
        Picked::Floor(p) => Some(Picked::Floor(p)),
        Picked::Object(_) => pick_menu::classify(app, None, ray),
    }
}

/// The brush as a ring on screen around `c`, the floor point under the pointer.
fn brush_outline(app: &SceneWalkApp, ui: &egui::Ui, rect: egui::Rect, c: Vec3) {
    let vp = app.camera.view_proj(rect.width() / rect.height().max(1.0));
    let screen = |p: Vec3| {
        let q = vp.project_point3(p);
        rect.min + egui::vec2((q.x * 0.5 + 0.5) * rect.width(), (0.5 - q.y * 0.5) * rect.height())
    };
    let r = app.director.brush;
    let points: Vec<egui::Pos2> = (0..=32)
        .map(|k| {
            let a = k as f32 / 32.0 * std::f32::consts::TAU;
            screen(c + Vec3::new(a.cos() * r, 0.0, a.sin() * r))
        })
        .collect();
    let color = if app.director.erasing { egui::Color32::WHITE } else { egui::Color32::from_rgb(220, 30, 30) };
    ui.painter().add(egui::Shape::line(points, egui::Stroke::new(1.5, color)));
}

/// One shared empty overlay, so hiding the overlays does not upload anything each frame.
fn empty_overlay() -> std::sync::Arc<Overlay> {
    static EMPTY: std::sync::OnceLock<std::sync::Arc<Overlay>> = std::sync::OnceLock::new();
    EMPTY.get_or_init(Default::default).clone()
}
