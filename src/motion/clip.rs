//! Clips on the canonical body: 30 fps poses with a per-frame action label, foot contacts and the
//! provenance of every frame (real mocap, or derived from it and how).

use serde::{Deserialize, Serialize};

use crate::body::Pose;

/// Frames per second of every canonical clip.
pub const FPS: f32 = 30.0;

/// The per-frame labels the pipeline uses: the steady actions and the transitions between them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Action {
    Walk,
    Stand,
    Squat,
    Reach,
    Lie,
    Sit,
    StandToSit,
    SitToStand,
    StandToLie,
    LieToStand,
    WalkToStand,
    StandToWalk,
}

impl Action {
    pub const ALL: [Action; 12] = [
        Action::Walk,
        Action::Stand,
        Action::Squat,
        Action::Reach,
        Action::Lie,
        Action::Sit,
        Action::StandToSit,
        Action::SitToStand,
        Action::StandToLie,
        Action::LieToStand,
        Action::WalkToStand,
        Action::StandToWalk,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Action::Walk => "walk",
            Action::Stand => "stand",
            Action::Squat => "squat",
            Action::Reach => "reach",
            Action::Lie => "lie",
            Action::Sit => "sit",
            Action::StandToSit => "stand_to_sit",
            Action::SitToStand => "sit_to_stand",
            Action::StandToLie => "stand_to_lie",
            Action::LieToStand => "lie_to_stand",
            Action::WalkToStand => "walk_to_stand",
            Action::StandToWalk => "stand_to_walk",
        }
    }

    pub fn index(self) -> usize {
        Action::ALL.iter().position(|&a| a == self).unwrap_or(0)
    }

    pub fn from_name(name: &str) -> Option<Action> {
        Action::ALL.into_iter().find(|a| a.name() == name)
    }

    pub fn is_transition(self) -> bool {
        self.index() >= Action::StandToSit.index()
    }

    /// Sitting or lying, or on the way into or out of it: the body rests on a seat or bed.
    pub fn rests_on_furniture(self) -> bool {
        matches!(
            self,
            Action::Sit
                | Action::Lie
                | Action::StandToSit
                | Action::SitToStand
                | Action::StandToLie
                | Action::LieToStand
        )
    }
}

/// Where a clip comes from. `derived` is `None` for real motion capture (retargeted only) and says
/// how the motion was made otherwise: such frames were never performed by a person as they are.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClipMeta {
    /// Dataset folder under `../shared/data`, e.g. `bandai-namco/dataset-2`.
    pub dataset: String,
    /// Source file(s), relative to the dataset folder.
    pub files: Vec<String>,
    /// Performer id where the dataset has one (HDM05 actor, Bandai has one style per clip but no
    /// performer ids: the clip's content+take is used so splits never share a take).
    pub performer: String,
    pub style: Option<String>,
    /// The dataset's own name of the content, e.g. `walk-turn-left`, `squat1Reps`.
    pub content: String,
    pub licence: String,
    pub derived: Option<String>,
}

#[cfg(test)]
impl ClipMeta {
    /// Provenance of a clip a test makes up.
    pub fn made_up(style: &str) -> ClipMeta {
        ClipMeta {
            dataset: "test".into(),
            files: vec![],
            performer: "p".into(),
            style: Some(style.into()),
            content: "walk".into(),
            licence: "test".into(),
            derived: None,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Clip {
    pub name: String,
    pub meta: ClipMeta,
    pub poses: Vec<Pose>,
    pub labels: Vec<Action>,
    /// Left, right foot on the floor.
    pub contacts: Vec<[bool; 2]>,
}

impl Clip {
    pub fn frame_count(&self) -> usize {
        self.poses.len()
    }

    pub fn duration_s(&self) -> f32 {
        self.poses.len() as f32 / FPS
    }

    pub fn is_derived(&self) -> bool {
        self.meta.derived.is_some()
    }

    /// Frames `range` as a clip of their own (same provenance).
    pub fn slice(&self, range: std::ops::Range<usize>, name: String) -> Clip {
        Clip {
            name,
            meta: self.meta.clone(),
            poses: self.poses[range.clone()].to_vec(),
            labels: self.labels[range.clone()].to_vec(),
            contacts: self.contacts[range].to_vec(),
        }
    }
}
