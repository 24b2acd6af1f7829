//! Directing takes in the app: a cast of characters, each with an action program edited in the Program
//! panel or by clicking the view; Go runs them on the worker ([`runner`], [`work`]); the takes play
//! on one timeline; overlays and the metrics panel look inside.
//!
//! Only [`panel`], [`pick_menu`] and [`metrics_panel`] draw with egui; the rest is plain state.

pub mod avoid;
pub mod bodies;
pub mod cast;
pub mod editor;
pub mod metrics_panel;
pub mod overlays;
pub mod panel;
pub mod pick_menu;
pub mod runner;
pub mod takes;
pub mod timeline;
pub mod work;

use std::sync::Arc;

use glam::Vec3;

use crate::body::{BodyModel, Pose};
use crate::character::Character;
use crate::render::{BodyRef, CharacterDraw, Overlay};
use crate::scene::{Scene, SceneAnalysis};
use crate::synth::program::{self, MotionBase};
use crate::synth::take::CharacterProgram;
use avoid::AvoidMask;
use cast::Cast;
use overlays::{OverlayInput, OverlayToggles};
use pick_menu::PendingPick;
use runner::Runner;
use takes::Takes;
use timeline::Timeline;
use work::Job;

/// Brush radius bounds of the avoid painter (metres).
pub const BRUSH_RANGE: std::ops::RangeInclusive<f32> = 0.1..=1.0;

/// What the overlay was built from; a different key rebuilds it.
#[derive(Clone, PartialEq)]
struct OverlayKey {
    analysis: usize,
    takes: u64,
    viewing: usize,
    mask: u64,
    selected: usize,
    step: Option<usize>,
    toggles: OverlayToggles,
    spots: Vec<([f32; 3], [u32; 3])>,
}

/// What the start spots were found for: the analysis and the picked spots (as bits, to compare).
type SpotsKey = (usize, Vec<Option<[u32; 3]>>);

pub struct ProgramState {
    pub cast: Cast,
    pub runner: Runner,
    pub takes: Takes,
    pub timeline: Timeline,
    /// Play the post-optimised motion (else the networks' raw one).
    pub optimised: bool,
    /// Where the walking comes from (matching, or the paper's networks).
    pub base: MotionBase,
    pub toggles: OverlayToggles,
    /// The step of the selected character whose anchor candidates the overlay shows.
    pub selected_step: Option<usize>,
    pub mask: AvoidMask,
    /// Left-drag on the floor paints regions to avoid instead of orbiting.
    pub painting: bool,
    pub erasing: bool,
    pub brush: f32,
    pub pick: Option<PendingPick>,
    pub show_metrics: bool,
    /// The seed Go starts from; "Another take" counts up from the last take's.
    pub seed: u64,
    /// Why Go could not start (shown under the button).
    pub notice: Option<String>,
    /// The programs and spots the listed takes were run with, and the painted regions' generation.
    ran: Option<(String, u64)>,
    /// What the last Go kept of the take before it (shown under the button).
    pub kept: Option<String>,
    overlay: Option<(OverlayKey, Arc<Overlay>)>,
    spots: Option<(SpotsKey, Vec<Vec3>)>,
    /// Network samples that came back, for the clip browser to take.
    pub samples: Vec<Result<work::Samples, String>>,
    /// The users' characters loaded this session, for any cast member to wear.
    pub bodies: Vec<Arc<Character>>,
    /// The camera follows the selected character.
    pub follow: bool,
    /// Why the last character file or joint correction was refused.
    pub body_error: Option<String>,
}

impl ProgramState {
    pub fn new(ctx: egui::Context, gpu: Option<crate::gpu::GpuContext>) -> ProgramState {
        ProgramState {
            cast: Cast::default(),
            runner: Runner::start(ctx, gpu),
            takes: Takes::default(),
            timeline: Timeline::default(),
            optimised: true,
            base: Default::default(),
            toggles: OverlayToggles::default(),
            selected_step: None,
            mask: AvoidMask::default(),
            painting: false,
            erasing: false,
            brush: 0.3,
            pick: None,
            show_metrics: false,
            seed: 0,
            notice: None,
            ran: None,
            kept: None,
            overlay: None,
            spots: None,
            samples: Vec::new(),
            bodies: Vec::new(),
            follow: false,
            body_error: None,
        }
    }

    /// A loaded character: kept for the session and worn by the selected cast member.
    pub fn add_body(&mut self, body: Arc<Character>) {
        self.body_error = None;
        self.bodies.push(body.clone());
        self.cast.selected_mut().body = Some(body);
    }

    /// `new` (a corrected joint mapping) in place of `old`, for everyone wearing it.
    pub fn replace_body(&mut self, old: &Arc<Character>, new: Arc<Character>) {
        for b in self.bodies.iter_mut().filter(|b| Arc::ptr_eq(b, old)) {
            *b = new.clone();
        }
        for m in self.cast.members.iter_mut().filter(|m| m.body.as_ref().is_some_and(|b| Arc::ptr_eq(b, old))) {
            m.body = Some(new.clone());
        }
    }

    /// A new scene: takes, painted regions and picked spots belonged to the old one.
    pub fn scene_changed(&mut self) {
        self.runner.cancel();
        self.takes.clear();
        self.mask = AvoidMask::default();
        self.cast.forget_spots();
        self.pick = None;
        self.ran = None;
        self.kept = None;
        self.spots = None;
        self.overlay = None;
    }

    /// Takes in the worker's events and moves the clock; true while something moves on screen.
    pub fn update(&mut self, dt: f32) -> bool {
        let before = self.takes.in_flight().map(|t| t.job);
        for e in self.runner.poll() {
            match e {
                work::Event::Samples(s) => self.samples.push(s),
                e => self.takes.apply(e),
            }
        }
        // A take that just finished goes on from the frame its stream was playing (the final motion
        // fades in there); one that had not started playing plays from the start.
        if before.is_some() && self.takes.in_flight().is_none() {
            let frames = self.takes.viewed().map_or(0, |t| t.frames(self.optimised));
            if !self.timeline.playing || self.timeline.frame(frames) == 0 {
                self.timeline.rewind();
                self.timeline.playing = true;
            }
        }
        let Some(take) = self.takes.viewed() else { return false };
        let frames = take.frames(self.optimised);
        self.timeline.advance(dt, frames, take.finished);
        let fading = take.characters.iter().any(takes::TakeCharacter::fading);
        // A take still in flight with nothing to play yet is drawn when its events come, not every
        // frame: where the page composites in software, a frame takes 0.3 s from the take's work.
        (self.timeline.playing && frames > 1) || fading
    }

    /// Each character's start spot (cached: the search looks at every walkable cell).
    pub fn spots(&mut self, analysis: &Arc<SceneAnalysis>, scene: &Scene) -> Vec<Vec3> {
        let picked: Vec<Option<[u32; 3]>> =
            self.cast.members.iter().map(|m| m.start.map(|p| p.to_array().map(f32::to_bits))).collect();
        let key = (Arc::as_ptr(analysis) as usize, picked);
        if let Some((k, s)) = &self.spots
            && *k == key
        {
            return s.clone();
        }
        let spots = self.cast.start_spots(analysis, scene.bounds().center());
        self.spots = Some((key, spots.clone()));
        spots
    }

    /// The characters to draw this frame: each at its take's current frame (with its planted feet
    /// marked when `contacts`), or standing at its start.
    pub fn characters(&mut self, analysis: &Arc<SceneAnalysis>, scene: &Scene, contacts: bool) -> Vec<CharacterDraw> {
        let spots = self.spots(analysis, scene);
        let take = self.takes.viewed();
        let frames = take.map_or(0, |t| t.frames(self.optimised));
        let frame = self.timeline.frame(frames);
        self.cast
            .members
            .iter()
            .zip(&spots)
            .enumerate()
            .map(|(i, (m, spot))| {
                let character = take.and_then(|t| t.characters.get(i));
                let motion = character.map_or(0, |c| c.motion(self.optimised).len());
                let f = frame.min(motion.saturating_sub(1));
                let pose = character
                    .and_then(|c| c.pose(self.optimised, f))
                    .unwrap_or_else(|| start_pose(m.model(), analysis, *spot));
                let mut draw = CharacterDraw::new(pose, m.color);
                draw.body = m.body.clone().map(BodyRef);
                if contacts && let Some(c) = character {
                    draw.contacts = c.contacts(self.optimised, f);
                }
                draw
            })
            .collect()
    }

    /// Where the viewed take has moved objects by this frame (the chairs its characters pulled out).
    pub fn moved_objects(&self) -> Vec<(usize, Vec3)> {
        let Some(take) = self.takes.viewed() else { return Vec::new() };
        let frame = self.timeline.frame(take.frames(self.optimised));
        crate::synth::pull::offsets_at(take.characters.iter().flat_map(|c| c.pulls()), frame)
    }

    /// What the takes are run with (programs and spots), to tell "another take" or a re-plan of the
    /// routes from a new program.
    fn signature(&self, spots: &[Vec3]) -> String {
        let programs: Vec<String> = self.cast.members.iter().map(|m| m.program.text.clone()).collect();
        let bodies: Vec<usize> =
            self.cast.members.iter().map(|m| m.body.as_ref().map_or(0, |b| Arc::as_ptr(b) as usize)).collect();
        format!("{programs:?} {spots:?} {bodies:?}")
    }

    /// Whether the listed takes ran with these programs and spots, and with these painted regions.
    fn same_programs(&mut self, analysis: &Arc<SceneAnalysis>, scene: &Scene) -> Option<bool> {
        let spots = self.spots(analysis, scene);
        let sig = self.signature(&spots);
        let (ran, generation) = self.ran.as_ref()?;
        (self.takes.finished().next().is_some() && *ran == sig).then_some(*generation == self.mask.generation)
    }

    /// Whether "Another take" would add to the listed takes (nothing changed since they ran).
    pub fn can_add_take(&mut self, analysis: &Arc<SceneAnalysis>, scene: &Scene) -> bool {
        self.same_programs(analysis, scene) == Some(true)
    }

    /// Whether only the painted regions changed since the viewed take: Go then keeps its anchors and
    /// neural maps and re-plans only the routes and the motion.
    pub fn replans_routes(&mut self, analysis: &Arc<SceneAnalysis>, scene: &Scene) -> bool {
        self.same_programs(analysis, scene) == Some(false) && self.takes.viewed().is_some_and(|t| t.finished)
    }

    /// Where the walking comes from; the `network` base's transformer is loaded now, before Go.
    pub fn set_base(&mut self, base: MotionBase) {
        if base == MotionBase::Network && self.base != base {
            self.runner.prefetch_motion();
        }
        self.base = base;
    }

    /// Starts a take: Go (`another` false: the takes start over at `seed`) or "Another take" (the
    /// next seed, the takes kept). When only the painted regions changed, Go keeps the viewed take's
    /// anchors and maps and re-plans the routes (its seed too). A program that does not resolve stops
    /// it with a notice.
    pub fn go(&mut self, scene: &Arc<Scene>, analysis: &Arc<SceneAnalysis>, another: bool) {
        self.notice = None;
        self.kept = None;
        let replan = !another && self.replans_routes(analysis, scene);
        let kept: Vec<Option<program::Plan>> = match self.takes.viewed() {
            Some(t) if replan => t.characters.iter().map(|c| c.done().map(|d| d.result.plan.clone())).collect(),
            _ => Vec::new(),
        };
        if !self.runner.can_run() {
            self.notice = Some("the networks are not loaded".into());
            return;
        }
        let spots = self.spots(analysis, scene);
        let mut characters = Vec::new();
        for (m, spot) in self.cast.members.iter().zip(&spots) {
            if let Some(e) = m.program.parse_error() {
                self.notice = Some(format!("{}: {e}", m.name));
                return;
            }
            let steps = match m.program.resolve(analysis) {
                Ok(s) => s,
                Err(errors) => {
                    self.notice = Some(format!("{}: {}", m.name, errors[0]));
                    return;
                }
            };
            let keep = kept.get(characters.len()).cloned().flatten();
            let style = m.style.clone();
            let (start, body) = (start_pose(m.model(), analysis, *spot), m.body.clone());
            characters.push(CharacterProgram { steps, start, keep, style, body });
        }
        if characters.iter().all(|c| c.steps.is_empty()) {
            self.notice = Some("no character has a step yet: click an object or the floor, or type a program".into());
            return;
        }
        let another = another && self.can_add_take(analysis, scene);
        let seed = match (self.takes.list.last(), self.takes.viewed()) {
            (Some(t), _) if another => t.seed.wrapping_add(1),
            (_, Some(t)) if replan => t.seed,
            _ => self.seed,
        };
        if replan {
            let n = self.takes.viewing + 1;
            self.kept = Some(format!(
                "kept the anchors and neural maps of take {n}; re-planned the routes and motion around the painted regions"
            ));
        }
        let avoid = self.mask.for_runner(&analysis.walkable);
        let n = characters.len();
        let (scene, analysis) = (scene.clone(), analysis.clone());
        let base = self.base;
        let id = self.runner.submit(|id| Job { id, scene, analysis, characters, seed, avoid, base });
        self.takes.start(id, seed, n, another);
        self.ran = Some((self.signature(&spots), self.mask.generation));
        self.timeline.rewind();
        self.timeline.playing = true;
    }

    pub fn cancel(&mut self) {
        self.runner.cancel();
        // The runner drops the cancelled job's events; close its take here.
        if let Some(job) = self.takes.in_flight().map(|t| t.job) {
            self.takes.apply(work::Event::Finished { job, error: Some("cancelled".into()) });
        }
    }

    /// Paints (or erases) the avoid mask around a floor point.
    pub fn paint(&mut self, analysis: &SceneAnalysis, p: Vec3) {
        self.mask.paint(&analysis.walkable, p, self.brush, !self.erasing);
    }

    /// The overlay for this frame (rebuilt only when what it shows changed).
    pub fn overlay(&mut self, analysis: &Arc<SceneAnalysis>, scene: &Scene) -> Arc<Overlay> {
        let spots = self.spots(analysis, scene);
        let characters: Vec<([f32; 3], Vec3)> = self.cast.members.iter().map(|m| m.color).zip(spots).collect();
        self.mask.fit(&analysis.walkable);
        let key = OverlayKey {
            analysis: Arc::as_ptr(analysis) as usize,
            takes: self.takes.generation,
            viewing: self.takes.viewing,
            mask: self.mask.generation,
            selected: self.cast.selected,
            step: self.selected_step,
            toggles: self.toggles,
            spots: characters.iter().map(|(c, p)| (*c, p.to_array().map(f32::to_bits))).collect(),
        };
        if let Some((k, o)) = &self.overlay
            && *k == key
        {
            return o.clone();
        }
        let inp = OverlayInput {
            analysis,
            take: self.takes.viewed(),
            characters: &characters,
            selected: self.cast.selected,
            step: self.selected_step,
            toggles: self.toggles,
            mask: &self.mask,
        };
        let o = Arc::new(overlays::build(&inp));
        self.overlay = Some((key, o.clone()));
        o
    }
}

/// A character standing at `spot`, facing +Z, on the walkable cell nearest it.
fn start_pose(model: &BodyModel, analysis: &SceneAnalysis, spot: Vec3) -> Pose {
    program::standing_start(model, analysis, spot, 0.0).unwrap_or_else(|| {
        let mut p = Pose::rest(&model.skeleton);
        p.root += Vec3::new(spot.x, analysis.floor.height, spot.z);
        p
    })
}
