//! The takes run so far for the current programs: what each character did in each (streamed motion,
//! then the finished result and its metrics), and the diversity measures across takes. "Another take"
//! adds one (up to [`MAX_TAKES`]); a changed program starts over.

use glam::Vec3;

use super::work::{CharacterMetrics, CharacterTake, Event};
use crate::body::Pose;
use crate::eval::metrics;
use crate::motion::clip::Action;
use crate::synth::program::Stage;
use crate::synth::pull::Pull;

pub const MAX_TAKES: usize = 10;
/// Seconds over which a character's finished motion fades in over the streamed one it was playing
/// (the post-optimisation moves feet and hips by centimetres: switched at once, the body would jump).
const FADE_SECONDS: f32 = 0.4;
/// K of the anchor-diversity K-means (DESIGN.md, "Metrics").
const DIVERSITY_K: usize = 20;

#[derive(Default)]
pub struct TakeCharacter {
    /// The raw motion as it arrives, before the result, and the chairs it pulled out.
    pub streamed: Vec<Pose>,
    streamed_pulls: Vec<Pull>,
    pub outcome: Option<Result<std::sync::Arc<CharacterTake>, String>>,
    pub metrics: Option<Box<CharacterMetrics>>,
    pub progress: Option<(Stage, f32)>,
    /// The streamed motion that was playing when the result came, and when it came: the result fades
    /// in over it.
    fading_from: Option<(Vec<Pose>, web_time::Instant)>,
}

impl TakeCharacter {
    /// The pose to draw at `frame` of [`TakeCharacter::motion`] (clamped to its end); `None` without
    /// motion. Just after the result came, on its way from the streamed pose at the same frame.
    pub fn pose(&self, optimised: bool, frame: usize) -> Option<Pose> {
        let motion = self.motion(optimised);
        let f = frame.min(motion.len().checked_sub(1)?);
        let shown = &motion[f];
        let Some((from, since)) = &self.fading_from else { return Some(shown.clone()) };
        let w = since.elapsed().as_secs_f32() / FADE_SECONDS;
        match from.get(f) {
            Some(old) if w < 1.0 => Some(old.blend(shown, w.max(0.0))),
            _ => Some(shown.clone()),
        }
    }

    /// Whether a result is still fading in (the view must keep drawing).
    pub fn fading(&self) -> bool {
        self.fading_from.as_ref().is_some_and(|(_, since)| since.elapsed().as_secs_f32() < FADE_SECONDS)
    }

    /// The motion to play: the post-optimised one when asked for and there, else the raw one.
    pub fn motion(&self, optimised: bool) -> &[Pose] {
        match &self.outcome {
            Some(Ok(t)) if plays_refined(t, optimised) => &t.result.refined,
            Some(Ok(t)) => &t.result.raw,
            _ => &self.streamed,
        }
    }

    /// Which feet are planted at `frame` of the motion [`TakeCharacter::motion`] plays.
    pub fn contacts(&self, optimised: bool, frame: usize) -> [bool; 2] {
        let Some(t) = self.done() else { return [false; 2] };
        let c = if plays_refined(t, optimised) { &t.contacts_refined } else { &t.contacts_raw };
        c.get(frame).copied().unwrap_or_default()
    }

    /// The chairs its motion pulls out ([`TakeCharacter::motion`]'s frames).
    pub fn pulls(&self) -> &[Pull] {
        self.done().map_or(&self.streamed_pulls, |t| &t.result.pulls)
    }

    pub fn done(&self) -> Option<&CharacterTake> {
        match &self.outcome {
            Some(Ok(t)) => Some(t),
            _ => None,
        }
    }

    pub fn label(&self, frame: usize) -> Option<Action> {
        let labels = &self.done()?.result.labels;
        labels.get(frame.min(labels.len().checked_sub(1)?)).copied()
    }
}

/// Whether a finished take plays its post-optimised motion: when asked for and there.
fn plays_refined(t: &CharacterTake, optimised: bool) -> bool {
    optimised && !t.result.refined.is_empty()
}

pub struct Take {
    pub job: u64,
    pub seed: u64,
    pub characters: Vec<TakeCharacter>,
    pub finished: bool,
    /// Why the take stopped short (cancelled, networks failed).
    pub error: Option<String>,
    /// A new program's take: once it finishes, the earlier takes go (until then they stay playable).
    pub replaces: bool,
    /// When the worker had the take's first motion to play (more than one frame).
    pub first_motion_made: Option<web_time::Instant>,
}

impl Take {
    /// The longest motion of the take (the timeline's length).
    pub fn frames(&self, optimised: bool) -> usize {
        self.characters.iter().map(|c| c.motion(optimised).len()).max().unwrap_or(0)
    }
}

/// Measures over the finished takes of one character.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Across {
    pub takes: usize,
    /// Metres (DLow's APD on network joints), 0 below two takes.
    pub apd: f32,
    pub entropy: f32,
    pub max_entropy: f32,
    pub cluster_distance: f32,
    pub anchors: usize,
}

#[derive(Default)]
pub struct Takes {
    pub list: Vec<Take>,
    /// Index into `list` of the take on screen.
    pub viewing: usize,
    /// Counts changes, so views (the overlay, the measures) know when to recompute.
    pub generation: u64,
    across: Vec<(u64, usize, Across)>,
}

impl Takes {
    /// A new take for job `job` with `characters` characters; `another` keeps the earlier takes
    /// (dropping the oldest beyond [`MAX_TAKES`]), otherwise they go once this one finishes. A take
    /// that fails or is cancelled leaves the earlier ones as they were, the last of them on screen.
    pub fn start(&mut self, job: u64, seed: u64, characters: usize, another: bool) {
        // A take that never finished (cancelled, failed) is not one of the takes.
        self.list.retain(|t| t.finished && t.error.is_none());
        while self.list.len() >= MAX_TAKES {
            self.list.remove(0);
        }
        let characters = (0..characters).map(|_| TakeCharacter::default()).collect();
        self.list.push(Take {
            job,
            seed,
            characters,
            finished: false,
            error: None,
            replaces: !another,
            first_motion_made: None,
        });
        self.viewing = self.list.len() - 1;
        self.generation += 1;
    }

    pub fn clear(&mut self) {
        self.list.clear();
        self.viewing = 0;
        self.generation += 1;
    }

    pub fn viewed(&self) -> Option<&Take> {
        self.list.get(self.viewing)
    }

    /// The take being made, if any.
    pub fn in_flight(&self) -> Option<&Take> {
        self.list.last().filter(|t| !t.finished)
    }

    /// Finished takes (those the metrics plot).
    pub fn finished(&self) -> impl Iterator<Item = &Take> {
        self.list.iter().filter(|t| t.finished && t.error.is_none())
    }

    /// Files a worker event under its take; events of takes no longer listed are dropped.
    pub fn apply(&mut self, event: Event) {
        let Some(job) = event.job() else { return };
        let Some(take) = self.list.iter_mut().find(|t| t.job == job) else { return };
        self.generation += 1;
        let slot = |take: &mut Take, c: usize| {
            if take.characters.len() <= c {
                take.characters.resize_with(c + 1, TakeCharacter::default);
            }
            c
        };
        match event {
            Event::Progress { character, stage, fraction, .. } => {
                let c = slot(take, character);
                take.characters[c].progress = Some((stage, fraction));
            }
            Event::Motion { character, poses, pulls, made, .. } => {
                if poses.len() > 1 {
                    take.first_motion_made.get_or_insert(made);
                }
                let c = slot(take, character);
                take.characters[c].streamed = poses;
                take.characters[c].streamed_pulls = pulls;
            }
            Event::Character { character, outcome, .. } => {
                let c = slot(take, character);
                let ch = &mut take.characters[c];
                let streamed = std::mem::take(&mut ch.streamed);
                ch.streamed_pulls.clear();
                // A result that waited at its start has other frame numbers than its stream: no fade.
                let aligned = matches!(&outcome, Ok(t) if t.delay == 0);
                ch.fading_from = (aligned && !streamed.is_empty()).then(|| (streamed, web_time::Instant::now()));
                ch.progress = None;
                ch.outcome = Some(outcome);
            }
            Event::Metrics { character, metrics, .. } => {
                let c = slot(take, character);
                take.characters[c].metrics = Some(metrics);
            }
            Event::Finished { error, .. } => {
                take.finished = true;
                for c in &mut take.characters {
                    c.progress = None;
                }
                let (failed, replaces) = (error.is_some(), take.replaces);
                take.error = error;
                if failed {
                    // Back to the last good take; the failed one stays listed (its error shown) until the next.
                    let good = self.list.iter().rposition(|t| t.finished && t.error.is_none());
                    self.viewing = good.unwrap_or(self.list.len() - 1);
                } else if replaces {
                    self.list.retain(|t| t.job == job);
                    self.viewing = 0;
                }
            }
            Event::NetworksLoading(_)
            | Event::Warmed
            | Event::Networks(_)
            | Event::Styles(_)
            | Event::Samples(_)
            | Event::ComputeFault(_) => {}
        }
    }

    /// APD and anchor diversity of `character` over the finished takes (cached until the next change).
    pub fn across(&mut self, character: usize) -> Across {
        if let Some((_, _, a)) = self.across.iter().find(|(g, c, _)| *g == self.generation && *c == character) {
            return a.clone();
        }
        let metrics: Vec<&CharacterMetrics> =
            self.finished().filter_map(|t| t.characters.get(character)?.metrics.as_deref()).collect();
        let tracks: Vec<Vec<Vec<Vec3>>> = metrics.iter().map(|m| m.tracks.clone()).collect();
        let vectors: Vec<Vec<f32>> = metrics.iter().flat_map(|m| m.anchor_vectors.iter().cloned()).collect();
        let d = metrics::diversity(&vectors, DIVERSITY_K, 0);
        let a = Across {
            takes: metrics.len(),
            apd: metrics::apd(&tracks),
            entropy: d.entropy,
            max_entropy: (d.clusters.max(1) as f32).ln(),
            cluster_distance: d.mean_distance,
            anchors: vectors.len(),
        };
        self.across.retain(|(g, _, _)| *g == self.generation);
        self.across.push((self.generation, character, a.clone()));
        a
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::Skeleton;

    fn walk(n: usize, x: f32) -> Vec<Pose> {
        let rest = Pose::rest(Skeleton::canonical());
        (0..n).map(|i| Pose { root: rest.root + Vec3::new(x + 0.01 * i as f32, 0.0, 0.0), ..rest.clone() }).collect()
    }

    fn metrics(x: f32) -> Box<CharacterMetrics> {
        Box::new(CharacterMetrics {
            tracks: vec![vec![Vec3::new(x, 0.0, 0.0)]; 5],
            anchor_vectors: vec![vec![x, 0.0]],
            ..Default::default()
        })
    }

    #[test]
    fn events_fill_their_take_and_stale_ones_are_dropped() {
        let mut takes = Takes::default();
        takes.start(1, 10, 2, false);
        takes.apply(Event::Motion {
            job: 1,
            character: 1,
            poses: walk(61, 0.0),
            pulls: Vec::new(),
            made: web_time::Instant::now(),
        });
        takes.apply(Event::Progress { job: 1, character: 0, stage: Stage::Motion, fraction: 0.5 });
        takes.apply(Event::Motion {
            job: 99,
            character: 0,
            poses: walk(200, 0.0),
            pulls: Vec::new(),
            made: web_time::Instant::now(),
        });
        let t = takes.viewed().unwrap();
        assert_eq!((t.frames(true), t.characters[1].motion(false).len()), (61, 61));
        assert_eq!(t.characters[0].progress, Some((Stage::Motion, 0.5)));
        assert!(takes.in_flight().is_some());
        takes.apply(Event::Character { job: 1, character: 0, outcome: Err("nothing fits".into()) });
        takes.apply(Event::Metrics { job: 1, character: 1, metrics: metrics(0.0) });
        takes.apply(Event::Finished { job: 1, error: None });
        assert!(takes.in_flight().is_none() && takes.finished().count() == 1);
        assert!(takes.list[0].characters[0].progress.is_none());
    }

    #[test]
    fn another_take_accumulates_up_to_ten_and_a_new_program_starts_over() {
        let mut takes = Takes::default();
        for k in 0..12u64 {
            takes.start(k + 1, k, 1, true);
            takes.apply(Event::Metrics { job: k + 1, character: 0, metrics: metrics(k as f32) });
            takes.apply(Event::Finished { job: k + 1, error: None });
        }
        assert_eq!(takes.list.len(), MAX_TAKES);
        assert_eq!(takes.list[0].seed, 2, "the oldest went first");
        assert_eq!(takes.viewing, MAX_TAKES - 1);
        let a = takes.across(0);
        assert_eq!((a.takes, a.anchors), (MAX_TAKES, MAX_TAKES));
        assert!(a.apd > 1.0 && a.entropy > 0.0, "{a:?}");
        assert_eq!(takes.across(0), a, "cached");
        // A cancelled take does not count and goes at the next start.
        takes.start(50, 50, 1, true);
        takes.apply(Event::Finished { job: 50, error: Some("cancelled".into()) });
        assert_eq!(takes.finished().count(), MAX_TAKES - 1);
        takes.start(51, 51, 1, true);
        assert!(takes.list.iter().all(|t| t.job != 50));
        takes.start(60, 60, 3, false);
        takes.apply(Event::Finished { job: 60, error: None });
        assert_eq!(takes.list.len(), 1);
        assert_eq!(takes.across(0).takes, 0);
    }

    #[test]
    fn a_failed_or_cancelled_program_leaves_the_previous_take_playing() {
        let mut takes = Takes::default();
        takes.start(1, 1, 1, false);
        takes.apply(Event::Motion {
            job: 1,
            character: 0,
            poses: walk(90, 0.0),
            pulls: Vec::new(),
            made: web_time::Instant::now(),
        });
        takes.apply(Event::Finished { job: 1, error: None });
        for (job, error) in [(2, "cancelled"), (3, "the take failed unexpectedly: boom")] {
            takes.start(job, job, 1, false);
            takes.apply(Event::Motion {
                job,
                character: 0,
                poses: walk(30, 5.0),
                pulls: Vec::new(),
                made: web_time::Instant::now(),
            });
            assert_eq!(takes.viewed().unwrap().job, job, "the new take streams on screen");
            takes.apply(Event::Finished { job, error: Some(error.into()) });
            let viewed = takes.viewed().unwrap();
            assert_eq!(viewed.job, 1, "after {error}");
            assert!(viewed.finished && viewed.error.is_none());
            assert_eq!(takes.list.last().unwrap().error.as_deref(), Some(error), "the error stays to be read");
        }
        takes.start(4, 4, 1, false);
        assert_eq!(takes.list.iter().map(|t| t.job).collect::<Vec<_>>(), [1, 4], "failed takes go, the good one stays");
    }

    #[test]
    fn a_result_fades_in_over_the_stream_it_replaces() {
        let (old, new) = (walk(61, 0.0), walk(61, 1.0));
        let at = |seconds_ago: f32| {
            let since = web_time::Instant::now() - std::time::Duration::from_secs_f32(seconds_ago);
            let c =
                TakeCharacter { streamed: new.clone(), fading_from: Some((old.clone(), since)), ..Default::default() };
            (c.pose(false, 10).unwrap().root.x - old[10].root.x, c.fading())
        };
        let (just, fading) = at(0.0);
        assert!(just < 0.05 && fading, "just after the result: the streamed pose ({just})");
        let (half, _) = at(FADE_SECONDS / 2.0);
        assert!((0.3..0.7).contains(&half), "half way: {half}");
        assert_eq!(at(FADE_SECONDS * 2.0), (1.0, false), "then the result alone");
        let plain = TakeCharacter { streamed: new.clone(), ..Default::default() };
        assert_eq!(plain.pose(false, 500).unwrap().root, new[60].root, "past the end: the last frame");
        assert!(TakeCharacter::default().pose(false, 0).is_none());
    }
}
