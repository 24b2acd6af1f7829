//! Motion matching (Clavet, "Motion Matching and The Road to Next-Gen Animation", GDC 2016; Holden et
//! al., "Learned Motion Matching", SIGGRAPH 2020): the real clips themselves are the motion source.
//! Every frame of the database has a feature vector (where the root goes over the next second, where
//! the feet are and how they move, how the hips move); playback searches the frame whose features best
//! match the character's pose and the path it must follow, and plays on from there.
//!
//! - [`features`]: the feature vector, the same function for database frames and for queries.
//! - [`search`]: the nearest frame among a candidate set.
//! - [`file`]: the compact file `models/matching.bin` (built by `scenewalk dataset build`).

pub mod features;
pub mod file;
pub mod search;

use glam::{Quat, Vec3};
use serde::{Deserialize, Serialize};

use super::clip::{Action, Clip};
use crate::body::{JOINT_COUNT, NET_JOINTS, Pose, Skeleton};
pub use features::{FEATURE_DIM, HORIZONS};

/// One source clip of the database and where its frames are.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DbClip {
    pub name: String,
    pub dataset: String,
    pub style: Option<String>,
    pub content: String,
    pub licence: String,
    /// How the clip was derived; `None` for retargeted mocap.
    pub derived: Option<String>,
    pub start: usize,
    pub frames: usize,
}

impl DbClip {
    pub fn range(&self) -> std::ops::Range<usize> {
        self.start..self.start + self.frames
    }
}

/// The database: clips on the canonical body, frames concatenated, with their normalised features.
#[derive(Clone, Debug)]
pub struct MatchingDb {
    pub clips: Vec<DbClip>,
    /// Per frame: the root position (the clip's own world, floor at y = 0) and the body's facing.
    pub root: Vec<Vec3>,
    pub facing: Vec<f32>,
    /// Per frame, the rotations of `NET_JOINTS` (the fingers keep their rest pose).
    rotations: Vec<Quat>,
    pub labels: Vec<Action>,
    pub contacts: Vec<[bool; 2]>,
    /// Per frame, its clip.
    clip_of: Vec<u32>,
    features: features::Table,
    /// Per frame, the height of the left and the right ankle over the clip's floor (m): what placing
    /// a clip reads of its feet without forward kinematics per candidate.
    ankle_heights: Vec<[f32; 2]>,
}

impl MatchingDb {
    /// The database of `clips` (each kept whole, in order).
    pub fn from_clips(skel: &Skeleton, clips: &[&Clip]) -> MatchingDb {
        let (mut index, mut root, mut facing, mut rotations, mut labels, mut contacts) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for clip in clips {
            index.push(DbClip {
                name: clip.name.clone(),
                dataset: clip.meta.dataset.clone(),
                style: clip.meta.style.clone(),
                content: clip.meta.content.clone(),
                licence: clip.meta.licence.clone(),
                derived: clip.meta.derived.clone(),
                start: root.len(),
                frames: clip.poses.len(),
            });
            for (t, p) in clip.poses.iter().enumerate() {
                root.push(p.root);
                facing.push(p.facing());
                rotations.extend(NET_JOINTS.iter().map(|&j| p.rotations.get(j).copied().unwrap_or(Quat::IDENTITY)));
                labels.push(clip.labels.get(t).copied().unwrap_or(Action::Stand));
                contacts.push(clip.contacts.get(t).copied().unwrap_or([false; 2]));
            }
        }
        MatchingDb::from_parts(skel, index, root, facing, rotations, labels, contacts)
    }

    pub fn len(&self) -> usize {
        self.root.len()
    }

    pub fn is_empty(&self) -> bool {
        self.root.is_empty()
    }

    pub fn clip_of(&self, frame: usize) -> &DbClip {
        &self.clips[self.clip_of[frame] as usize]
    }

    /// Whether `frame + 1` is still in `frame`'s clip.
    pub fn has_next(&self, frame: usize) -> bool {
        frame + 1 < self.clip_of(frame).range().end
    }

    /// Frame `frame` as a canonical pose (in its clip's world).
    pub fn pose(&self, frame: usize) -> Pose {
        let mut rotations = vec![Quat::IDENTITY; JOINT_COUNT];
        for (k, &j) in NET_JOINTS.iter().enumerate() {
            rotations[j] = self.rotations[frame * NET_JOINTS.len() + k];
        }
        Pose { root: self.root[frame], rotations }
    }

    /// The height of `frame`'s left and right ankle over its clip's floor (m).
    pub fn ankle_heights(&self, frame: usize) -> [f32; 2] {
        self.ankle_heights[frame]
    }

    /// The normalised feature vector of `frame`.
    pub fn features(&self, frame: usize) -> &[f32] {
        self.features.row(frame)
    }

    /// A raw feature vector normalised like the database's.
    pub fn normalise(&self, raw: &[f32; FEATURE_DIM]) -> [f32; FEATURE_DIM] {
        self.features.normalise(raw)
    }

    /// Whether `frame`'s trajectory features are real: its clip goes on for the longest horizon, or
    /// ends standing still (the clamped trajectory then says "stop", which is true).
    pub fn searchable(&self, frame: usize) -> bool {
        let end = self.clip_of(frame).range().end;
        frame + HORIZONS[HORIZONS.len() - 1] < end || self.labels[end - 1] == Action::Stand
    }

    /// The database for a body `k` times the canonical one's size: root motion scaled, the joints'
    /// rotations as they are (the same motion, bigger), features normalised to match.
    pub fn scaled(&self, k: f32) -> MatchingDb {
        MatchingDb {
            root: self.root.iter().map(|&r| r * k).collect(),
            features: self.features.scaled(k),
            ankle_heights: self.ankle_heights.iter().map(|a| a.map(|h| h * k)).collect(),
            ..self.clone()
        }
    }

    /// The styles of the database's clips, sorted.
    pub fn styles(&self) -> Vec<String> {
        let mut s: Vec<String> = self.clips.iter().filter_map(|c| c.style.clone()).collect();
        s.sort();
        s.dedup();
        s
    }
}
