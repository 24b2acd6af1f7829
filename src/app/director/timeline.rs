//! The one clock all characters of a take play by: play / pause, scrub, loop, speed. While the take
//! is still being made it waits at the newest frame instead of looping, so playback can start with
//! the first piece and follow the worker.

use crate::motion::clip::FPS;

#[derive(Clone, Debug, PartialEq)]
pub struct Timeline {
    /// Fractional frame.
    frame: f32,
    pub playing: bool,
    pub looping: bool,
    pub speed: f32,
}

impl Default for Timeline {
    fn default() -> Self {
        Timeline { frame: 0.0, playing: true, looping: true, speed: 1.0 }
    }
}

impl Timeline {
    /// The frame on screen, within `0..frames`.
    pub fn frame(&self, frames: usize) -> usize {
        (self.frame.max(0.0) as usize).min(frames.saturating_sub(1))
    }

    pub fn seek(&mut self, frame: usize) {
        self.frame = frame as f32;
    }

    pub fn rewind(&mut self) {
        self.frame = 0.0;
    }

    /// Advances by `dt` seconds over a take of `frames` frames; `complete` says no more will come. At
    /// the end a complete take wraps when looping, else stops; an incomplete one waits there.
    pub fn advance(&mut self, dt: f32, frames: usize, complete: bool) {
        let n = frames as f32;
        if !self.playing || frames <= 1 || !dt.is_finite() {
            return;
        }
        // A long stall (a dragged window) moves a quarter second at most.
        self.frame += dt.clamp(0.0, 0.25) * FPS * self.speed.clamp(0.0, 10.0);
        if self.frame >= n - 1.0 {
            if !complete {
                self.frame = n - 1.0;
            } else if self.looping {
                self.frame = self.frame.rem_euclid(n - 1.0);
            } else {
                self.frame = n - 1.0;
                self.playing = false;
            }
        }
    }

    /// Play from the start when stopped at the end; otherwise toggle.
    pub fn toggle(&mut self, frames: usize) {
        if !self.playing && self.frame(frames) + 1 >= frames {
            self.frame = 0.0;
        }
        self.playing = !self.playing;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn waits_for_more_frames_then_loops_or_stops() {
        let mut t = Timeline::default();
        t.advance(0.25, 31, false);
        assert_eq!(t.frame(31), 7);
        for _ in 0..10 {
            t.advance(0.25, 31, false);
        }
        assert_eq!((t.frame(31), t.playing), (30, true), "waits at the newest frame");
        // More frames arrived: it carries on from there.
        t.advance(0.1, 91, false);
        assert_eq!(t.frame(91), 33);
        for _ in 0..10 {
            t.advance(0.25, 91, true);
        }
        assert!(t.frame(91) < 90 && t.playing, "looped to {}", t.frame(91));
        t.looping = false;
        for _ in 0..20 {
            t.advance(0.25, 91, true);
        }
        assert_eq!((t.frame(91), t.playing), (90, false));
        t.toggle(91);
        assert_eq!((t.frame(91), t.playing), (0, true));
        t.seek(500);
        assert_eq!(t.frame(91), 90, "a seek past the end shows the last frame");
        t.advance(f32::NAN, 91, true);
        assert_eq!(t.frame(0), 0);
    }
}
