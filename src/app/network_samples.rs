//! The clip browser's "Network samples": pose CVAE samples of one action standing in a row in the
//! room, and transformer CVAE motions between two anchors played like a clip. The networks run on
//! the program worker; this holds what was asked and what came back.

use std::sync::Arc;

use glam::Vec3;

use super::SceneWalkApp;
use super::director::work::{SampleRequest, Samples};
use crate::body::{BodyModel, Pose};
use crate::motion::clip::{Action, Clip, ClipMeta};
use crate::motion::feet;
use crate::render::CharacterDraw;

/// The pose model's actions a user can sample (the transitions are motion labels, not poses).
const POSE_ACTIONS: [Action; 6] = [Action::Walk, Action::Stand, Action::Sit, Action::Lie, Action::Squat, Action::Reach];
/// End anchors a free-standing motion sample can have (sitting or lying needs furniture).
const END_ACTIONS: [Action; 3] = [Action::Walk, Action::Stand, Action::Squat];
/// The gallery stands in a grid this many wide, this far apart (metres): small enough for a room.
const GALLERY_COLUMNS: usize = 4;
const GALLERY_SPACING: f32 = 0.9;
const GALLERY_COLOR: [f32; 3] = [0.55, 0.62, 0.78];
/// Hold the end anchor this long after a motion sample so the loop reads.
const HOLD_FRAMES: usize = 20;

pub struct NetworkSamples {
    pub action: Action,
    pub count: usize,
    pub seed: u64,
    pub distance: f32,
    pub turn_deg: f32,
    pub end_action: Action,
    pub motion_seed: u64,
    /// Poses of the last pose request, heading-free over the origin; shown in the room while set.
    pub gallery: Option<(Action, Vec<Pose>)>,
    pub waiting: bool,
    pub error: Option<String>,
}

impl Default for NetworkSamples {
    fn default() -> Self {
        NetworkSamples {
            action: Action::Sit,
            count: 8,
            seed: 0,
            distance: 2.0,
            turn_deg: 0.0,
            end_action: Action::Stand,
            motion_seed: 0,
            gallery: None,
            waiting: false,
            error: None,
        }
    }
}

impl NetworkSamples {
    pub fn request_poses(&mut self) -> SampleRequest {
        self.waiting = true;
        SampleRequest::Poses { action: self.action, count: self.count, seed: self.seed }
    }

    /// The clip's own floor is y = 0 and it starts over the origin, walking off along `heading`;
    /// playback places it in the room.
    pub fn request_motion(&mut self, heading: f32) -> SampleRequest {
        self.waiting = true;
        SampleRequest::Motion {
            from: Vec3::ZERO,
            heading,
            distance: self.distance,
            turn: self.turn_deg.to_radians(),
            end_action: self.end_action,
            seed: self.motion_seed,
        }
    }

    /// Takes in an answer: a pose gallery, or a motion clip to play (returned).
    pub fn receive(&mut self, answer: Result<Samples, String>) -> Option<Arc<Clip>> {
        self.waiting = false;
        let samples = match answer {
            Ok(s) => s,
            Err(e) => {
                self.error = Some(e);
                return None;
            }
        };
        self.error = None;
        match samples.request {
            SampleRequest::Poses { action, .. } => {
                self.gallery = Some((action, samples.poses));
                None
            }
            SampleRequest::Motion { end_action, distance, turn, seed, .. } => {
                self.gallery = None;
                Some(Arc::new(motion_clip(samples.poses, end_action, distance, turn, seed)))
            }
        }
    }

    /// The gallery's characters in rows of [`GALLERY_COLUMNS`] centred on `spot` (on the floor), facing +Z.
    pub fn gallery_characters(&self, spot: Vec3) -> Option<Vec<CharacterDraw>> {
        let (_, poses) = self.gallery.as_ref()?;
        let columns = poses.len().clamp(1, GALLERY_COLUMNS);
        let rows = poses.len().div_ceil(columns);
        let centre = Vec3::new((columns - 1) as f32, 0.0, (rows - 1) as f32) * 0.5;
        Some(
            poses
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let cell = Vec3::new((i % columns) as f32, 0.0, (i / columns) as f32) - centre;
                    let mut pose = p.clone();
                    pose.root += spot + cell * GALLERY_SPACING;
                    CharacterDraw::new(pose, GALLERY_COLOR)
                })
                .collect(),
        )
    }
}

fn motion_clip(mut poses: Vec<Pose>, end_action: Action, distance: f32, turn: f32, seed: u64) -> Clip {
    let moving = poses.len();
    if let Some(last) = poses.last().cloned() {
        poses.extend(std::iter::repeat_n(last, HOLD_FRAMES));
    }
    let skeleton = &BodyModel::canonical().skeleton;
    let contacts = feet::on_floor(skeleton, &poses, 0.0).contacts();
    let labels = (0..poses.len()).map(|f| if f < moving { Action::Walk } else { end_action }).collect();
    let describe = format!("walk {distance:.1} m to {}, turning {:.0}°", end_action.name(), turn.to_degrees());
    Clip {
        name: format!("motion CVAE sample {seed}: {describe}"),
        meta: ClipMeta {
            dataset: "scenewalk networks".into(),
            files: vec!["models/motion.onnx".into(), "models/pose.onnx".into()],
            performer: String::new(),
            style: None,
            content: describe,
            licence: "generated by models trained on CC BY-NC 4.0 and CC BY-SA 3.0 data: see models/*.json".into(),
            derived: Some(format!(
                "sampled: anchors from the pose CVAE, {} frames from the transformer CVAE along the straight line, then the end anchor held",
                moving - 1
            )),
        },
        poses,
        labels,
        contacts,
    }
}

/// The "Network samples" section of the clip browser.
pub fn section(app: &mut SceneWalkApp, ui: &mut egui::Ui) {
    for answer in std::mem::take(&mut app.director.samples) {
        if let Some(clip) = app.samples.receive(answer) {
            app.play(clip);
        }
    }
    let ready = app.director.runner.can_run();
    let s = &mut app.samples;
    let (mut poses, mut motion) = (false, false);
    egui::CollapsingHeader::new("Network samples").default_open(true).show(ui, |ui| {
        ui.horizontal(|ui| {
            egui::ComboBox::from_id_salt("sample action").selected_text(s.action.name()).show_ui(ui, |ui| {
                for a in POSE_ACTIONS {
                    ui.selectable_value(&mut s.action, a, a.name());
                }
            });
            ui.add(egui::DragValue::new(&mut s.count).range(1..=8).suffix(" poses"));
            ui.add(egui::DragValue::new(&mut s.seed).prefix("seed "));
        });
        ui.horizontal(|ui| {
            let button = ui.add_enabled(ready && !s.waiting, egui::Button::new("Sample poses"));
            if button.on_hover_text("draw poses of this action from the pose CVAE, in a row in the room").clicked() {
                poses = true;
            }
            if s.gallery.is_some() && ui.button("Hide poses").clicked() {
                s.gallery = None;
            }
        });
        if let Some((action, poses)) = &s.gallery {
            ui.label(format!(
                "{} {} poses from the pose CVAE (seed {})",
                poses.len(),
                action.name(),
                s.seed.saturating_sub(1)
            ));
        }
        ui.separator();
        ui.horizontal(|ui| {
            ui.add(egui::Slider::new(&mut s.distance, 0.5..=3.0).text("m").fixed_decimals(1));
            ui.add(egui::Slider::new(&mut s.turn_deg, -180.0..=180.0).text("° turn").fixed_decimals(0));
        });
        ui.horizontal(|ui| {
            ui.label("then");
            egui::ComboBox::from_id_salt("sample end").selected_text(s.end_action.name()).show_ui(ui, |ui| {
                for a in END_ACTIONS {
                    ui.selectable_value(&mut s.end_action, a, a.name());
                }
            });
            let button = ui.add_enabled(ready && !s.waiting, egui::Button::new("Sample motion"));
            if button
                .on_hover_text("two anchors from the pose CVAE, the 60 frames between them from the motion CVAE")
                .clicked()
            {
                motion = true;
            }
        });
        if s.waiting {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.label("sampling…");
            });
        } else if !ready {
            ui.weak(format!("networks: {}", networks_note(&app.director.runner.networks)));
        }
        if let Some(e) = &s.error {
            ui.colored_label(egui::Color32::from_rgb(200, 40, 40), e.as_str());
        }
    });
    if poses {
        let request = app.samples.request_poses();
        app.samples.seed += 1;
        app.director.runner.sample(request);
    }
    if motion {
        // The motion walks off where the room is open from the character's spot.
        let spot = app.character_spot();
        let heading = app.analysis.as_ref().map_or(0.0, |a| a.walkable.clear_heading(spot, app.samples.distance));
        let request = app.samples.request_motion(heading);
        app.samples.motion_seed += 1;
        app.director.runner.sample(request);
    }
}

fn networks_note(state: &super::director::runner::NetworksState) -> String {
    use super::director::runner::NetworksState;
    match state {
        NetworksState::Loading(step) => step.clone().unwrap_or_else(|| "loading…".into()),
        NetworksState::Ready(r) => format!("ready ({r})"),
        NetworksState::Missing(why) => why.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::Skeleton;

    #[test]
    fn a_motion_answer_becomes_a_labelled_clip_and_a_pose_answer_a_gallery() {
        let mut s = NetworkSamples::default();
        let rest = Pose::rest(Skeleton::canonical());
        let request = s.request_motion(0.0);
        let motion = vec![rest.clone(); 61];
        let clip = s.receive(Ok(Samples { request, poses: motion })).unwrap();
        assert_eq!(clip.frame_count(), 61 + HOLD_FRAMES);
        assert_eq!((clip.labels[0], *clip.labels.last().unwrap()), (Action::Walk, Action::Stand));
        assert!(clip.meta.derived.is_some());
        assert!(!s.waiting);

        let request = s.request_poses();
        assert!(s.receive(Ok(Samples { request, poses: vec![rest.clone(); 3] })).is_none());
        let row = s.gallery_characters(Vec3::new(1.0, 0.5, 2.0)).unwrap();
        assert_eq!(row.len(), 3);
        assert!((row[0].pose.root.x - (1.0 - GALLERY_SPACING)).abs() < 1e-5);
        assert!((row[0].pose.root.z - (2.0 + rest.root.z)).abs() < 1e-5, "one row, centred");
        assert!(s.receive(Err("no networks".into())).is_none());
        assert_eq!(s.error.as_deref(), Some("no networks"));
    }
}
