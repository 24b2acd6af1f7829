//! File > Export take: the viewed take's characters as GLB (each on its own rig when it wears one,
//! one animation per program step; the scene beside it) or BVH, one file per character, saved where
//! the user picks natively and downloaded in the browser.

use std::sync::{Arc, Mutex};

use super::SceneWalkApp;
use crate::synth::export::{Format, encode};

/// How an export ended: what was written, or why not; the app shows it on its next frame.
pub type Outcome = Arc<Mutex<Option<Result<String, String>>>>;

/// Encodes the viewed take (it must be finished) and hands the files to the platform's save.
pub fn export(app: &SceneWalkApp, format: Format, outcome: Outcome, ctx: &egui::Context) {
    let report = |r: Result<String, String>| {
        *outcome.lock().unwrap_or_else(std::sync::PoisonError::into_inner) = Some(r);
    };
    let Some(take) = app.director.takes.viewed().filter(|t| t.finished) else {
        report(Err("no finished take to export: press Go and let it finish".into()));
        return;
    };
    let ext = if format == Format::Glb { "glb" } else { "bvh" };
    let mut files = Vec::new();
    for (c, m) in take.characters.iter().zip(&app.director.cast.members) {
        let Some(t) = c.done() else { continue };
        match encode(&t.result, &m.name, m.body.as_deref(), Some(&app.scene), format) {
            Ok(bytes) => files.push((file_name(&m.name), bytes)),
            Err(e) => return report(Err(format!("{}: {e}", m.name))),
        }
    }
    if files.is_empty() {
        return report(Err("no character of the take finished its program".into()));
    }
    save(files, ext, outcome.clone(), ctx.clone());
}

/// A file stem from a character's name: letters, digits, '-' and '_' only.
fn file_name(name: &str) -> String {
    let s: String = name.chars().map(|c| if c.is_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect();
    if s.is_empty() { "character".into() } else { s }
}

#[cfg(not(target_arch = "wasm32"))]
fn save(files: Vec<(String, Vec<u8>)>, ext: &'static str, outcome: Outcome, ctx: egui::Context) {
    std::thread::spawn(move || {
        let dialog = rfd::AsyncFileDialog::new().add_filter(ext, &[ext]).set_file_name(format!("take.{ext}"));
        let Some(path) = pollster::block_on(dialog.save_file()).map(|f| f.path().to_path_buf()) else { return };
        let n = files.len();
        let mut written = Vec::new();
        let mut result = Ok(());
        for (name, bytes) in files {
            let file = if n == 1 {
                path.clone()
            } else {
                let stem = path.file_stem().map_or_else(|| "take".into(), |s| s.to_string_lossy().into_owned());
                path.with_file_name(format!("{stem}_{name}.{ext}"))
            };
            if let Err(e) = crate::atomic::write(&file, bytes) {
                result = Err(format!("writing {}: {e}", file.display()));
                break;
            }
            written.push(file.display().to_string());
        }
        *outcome.lock().unwrap_or_else(std::sync::PoisonError::into_inner) =
            Some(result.map(|()| format!("exported {}", written.join(", "))));
        ctx.request_repaint();
    });
}

#[cfg(target_arch = "wasm32")]
fn save(files: Vec<(String, Vec<u8>)>, ext: &'static str, outcome: Outcome, ctx: egui::Context) {
    let mime = if ext == "glb" { "model/gltf-binary" } else { "text/plain" };
    let names: Vec<String> = files.iter().map(|(n, _)| format!("take_{n}.{ext}")).collect();
    for ((_, bytes), name) in files.iter().zip(&names) {
        crate::download::save(name, bytes, mime);
    }
    *outcome.lock().unwrap_or_else(std::sync::PoisonError::into_inner) =
        Some(Ok(format!("downloaded {}", names.join(", "))));
    ctx.request_repaint();
}

#[cfg(test)]
mod tests {
    #[test]
    fn file_names_keep_only_safe_characters() {
        assert_eq!(super::file_name("Character 1"), "Character_1");
        assert_eq!(super::file_name("../x"), "___x");
        assert_eq!(super::file_name(""), "character");
    }
}
