//! The selected character's body in the Program panel: the mannequin or a user's rigged humanoid
//! (loaded from a file, by the dialog or dropped on the window), and that rig's joint mapping,
//! shown and correctable joint by joint.

use std::sync::Arc;

use egui::RichText;

use super::ProgramState;
use crate::body::{JOINT_COUNT, Joint};
use crate::character::{Character, mapping};

pub fn body_section(p: &mut ProgramState, ui: &mut egui::Ui) {
    let bodies = p.bodies.clone();
    let m = p.cast.selected_mut();
    let name = m.body.as_ref().map_or_else(|| "Mannequin".to_string(), |b| b.name.clone());
    ui.horizontal(|ui| {
        ui.label("Body");
        egui::ComboBox::from_id_salt("body").selected_text(name).show_ui(ui, |ui| {
            if ui.selectable_label(m.body.is_none(), "Mannequin").clicked() {
                m.body = None;
            }
            for b in &bodies {
                let worn = m.body.as_ref().is_some_and(|w| Arc::ptr_eq(w, b));
                if ui.selectable_label(worn, format!("{} ({:.2} m)", b.name, b.height())).clicked() {
                    m.body = Some(b.clone());
                }
            }
        });
        if ui
            .button("Load character…")
            .on_hover_text("A rigged humanoid glTF / GLB (or drop one on the window)")
            .clicked()
        {
            crate::app::panels::open_file_dialog(ui.ctx());
        }
    });
    ui.checkbox(&mut p.follow, "Camera follows this character");
    if let Some(e) = &p.body_error {
        ui.colored_label(super::panel::ERROR, RichText::new(e).small());
    }
    let Some(body) = p.cast.selected().body.clone() else { return };
    let mapped = body.map.rig_of.iter().flatten().count();
    egui::CollapsingHeader::new(format!("Joint mapping ({mapped} of {JOINT_COUNT} canonical joints)"))
        .id_salt("joint mapping")
        .show(ui, |ui| {
            for note in &body.map.notes {
                ui.label(RichText::new(note).small());
            }
            let mut changed = None;
            egui::Grid::new("joints").num_columns(2).striped(true).show(ui, |ui| {
                for joint in Joint::ALL {
                    let required = mapping::REQUIRED.contains(&joint);
                    ui.label(if required { RichText::new(joint.name()).strong() } else { RichText::new(joint.name()) });
                    let current = body.map.get(joint);
                    let shown =
                        current.map_or("— (placed between its neighbours)", |r| body.rig.joints[r].name.as_str());
                    egui::ComboBox::from_id_salt(("joint", joint as usize)).selected_text(shown).show_ui(ui, |ui| {
                        if ui.selectable_label(current.is_none(), "—").clicked() {
                            changed = Some((joint, None));
                        }
                        for (r, j) in body.rig.joints.iter().enumerate() {
                            if ui.selectable_label(current == Some(r), &j.name).clicked() {
                                changed = Some((joint, Some(r)));
                            }
                        }
                    });
                    ui.end_row();
                }
            });
            if let Some((joint, rig_joint)) = changed {
                let mut map = body.map.clone();
                map.set(joint, rig_joint);
                match body.remapped(map) {
                    Ok(new) => {
                        p.body_error = None;
                        p.replace_body(&body, Arc::new(new));
                    }
                    Err(e) => p.body_error = Some(format!("{}: {e}", body.name)),
                }
            }
        });
}

/// Parses a character file off the UI thread (natively; the web has one thread) and hands the result
/// to `done` (a loaded character, or why the file is none).
pub fn load(name: String, bytes: Arc<[u8]>, done: impl FnOnce(Result<Character, String>) + Send + 'static) {
    let work = move || done(Character::from_glb(&name, &bytes).map_err(|e| format!("{name}: {e}")));
    #[cfg(not(target_arch = "wasm32"))]
    std::thread::spawn(work);
    #[cfg(target_arch = "wasm32")]
    work();
}
