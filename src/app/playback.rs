//! Playing one clip on the room's character: the clock (play, pause, scrub, loop, speed) and where the
//! clip stands in the room. No egui here; `clip_browser` draws the controls.

use std::sync::Arc;

use glam::Vec3;

use crate::body::Pose;
use crate::motion::clip::{Action, Clip, FPS};

pub struct Playback {
    pub clip: Arc<Clip>,
    /// Added to every root: puts the first frame's root over the chosen floor spot.
    offset: Vec3,
    /// Fractional frame, in `0..frame_count`.
    frame: f32,
    pub playing: bool,
    pub looping: bool,
    pub speed: f32,
}

impl Playback {
    /// Starts `clip` (playing, looping) with its first frame's root over `spot` (a point on the floor,
    /// `spot.y` the floor height) and its heading as recorded. The clip's own floor is y = 0.
    pub fn new(clip: Arc<Clip>, spot: Vec3) -> Playback {
        let mut p = Playback { clip, offset: Vec3::ZERO, frame: 0.0, playing: true, looping: true, speed: 1.0 };
        p.place(spot);
        p
    }

    /// Moves the clip so its first frame's root is over `spot`, heading kept.
    pub fn place(&mut self, spot: Vec3) {
        let first = self.clip.poses.first().map_or(Vec3::ZERO, |p| p.root);
        self.offset = Vec3::new(spot.x - first.x, spot.y, spot.z - first.z);
    }

    pub fn frame_count(&self) -> usize {
        self.clip.frame_count()
    }

    /// The frame on screen.
    pub fn frame(&self) -> usize {
        (self.frame.max(0.0) as usize).min(self.frame_count().saturating_sub(1))
    }

    /// Jumps to `frame` (clamped), e.g. from the scrub slider.
    pub fn seek(&mut self, frame: usize) {
        self.frame = frame.min(self.frame_count().saturating_sub(1)) as f32;
    }

    /// Advances the clock by `dt` seconds when playing; at the end it wraps when looping, else stops.
    pub fn advance(&mut self, dt: f32) {
        let n = self.frame_count() as f32;
        if !self.playing || n <= 1.0 || !dt.is_finite() {
            return;
        }
        self.frame += dt.clamp(0.0, 0.25) * FPS * self.speed.clamp(0.0, 10.0);
        if self.frame >= n - 1.0 {
            if self.looping {
                self.frame = self.frame.rem_euclid(n - 1.0);
            } else {
                self.frame = n - 1.0;
                self.playing = false;
            }
        }
    }

    /// Play from the start when paused at the end; otherwise toggle.
    pub fn toggle(&mut self) {
        if !self.playing && self.frame() + 1 >= self.frame_count() {
            self.frame = 0.0;
        }
        self.playing = !self.playing;
    }

    /// The current frame's pose, placed in the room; `None` for a clip without frames.
    pub fn pose(&self) -> Option<Pose> {
        let mut pose = self.clip.poses.get(self.frame())?.clone();
        pose.root += self.offset;
        Some(pose)
    }

    pub fn label(&self) -> Option<Action> {
        self.clip.labels.get(self.frame()).copied()
    }

    pub fn contacts(&self) -> [bool; 2] {
        self.clip.contacts.get(self.frame()).copied().unwrap_or_default()
    }

    pub fn time_s(&self) -> f32 {
        self.frame() as f32 / FPS
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::Skeleton;
    use crate::motion::clip::ClipMeta;

    fn clip(frames: usize) -> Arc<Clip> {
        let rest = Pose::rest(Skeleton::canonical());
        let poses: Vec<Pose> = (0..frames)
            .map(|i| Pose { root: rest.root + Vec3::new(2.0 + 0.01 * i as f32, 0.0, -3.0), ..rest.clone() })
            .collect();
        let meta = ClipMeta {
            dataset: "test".into(),
            files: vec![],
            performer: String::new(),
            style: None,
            content: "walk".into(),
            licence: String::new(),
            derived: None,
        };
        Arc::new(Clip {
            name: "c".into(),
            meta,
            labels: vec![Action::Walk; frames],
            contacts: vec![[true, false]; frames],
            poses,
        })
    }

    #[test]
    fn first_root_lands_on_the_spot_and_height_is_kept() {
        let p = Playback::new(clip(10), Vec3::new(1.0, 0.2, 1.0));
        let pose = p.pose().unwrap();
        let rest = Pose::rest(Skeleton::canonical());
        assert!((pose.root - Vec3::new(1.0, rest.root.y + 0.2, 1.0)).length() < 1e-6, "{}", pose.root);
    }

    #[test]
    fn the_clock_loops_or_stops_and_never_leaves_the_clip() {
        let mut p = Playback::new(clip(31), Vec3::ZERO);
        p.advance(0.25);
        p.advance(0.25);
        assert_eq!(p.frame(), 15);
        // A long stall (a dragged window) advances a quarter second at most.
        p.advance(60.0);
        assert_eq!(p.frame(), 22);
        for _ in 0..3 {
            p.advance(0.25);
        }
        assert!(p.frame() == 15 && p.playing, "looped to {}", p.frame());
        p.looping = false;
        for _ in 0..10 {
            p.advance(0.25);
        }
        assert_eq!((p.frame(), p.playing), (30, false));
        p.toggle();
        assert_eq!((p.frame(), p.playing), (0, true));
        p.seek(1000);
        assert_eq!(p.frame(), 30);
        p.advance(f32::NAN);
        assert_eq!(p.frame(), 30);
        let empty = Playback::new(clip(0), Vec3::ZERO);
        assert!(empty.pose().is_none() && empty.label().is_none());
        assert_eq!(empty.frame(), 0);
    }
}
