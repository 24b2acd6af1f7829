//! The motion-matching base: the character walks its route on real clips ([`Walker`]), then enters the
//! step's pose on a real or derived transition clip warped onto the anchor ([`entry`]), and leaves it
//! again the same way ([`exit`]). Jumps between clips are inertialised; feet are locked afterwards by
//! the program ([`crate::motion::ik::lock_feet`]).
//!
//! The walker follows the route the way game characters follow a path: the clip's own root motion
//! moves the body (so the feet do not slide), the search every [`SEARCH_EVERY`] frames picks the clip
//! frame whose future trajectory best matches the route ahead, and a small pull per frame keeps the
//! body on the route where the clip drifts off it.

use glam::{Quat, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::soles::SOLE_CLEARANCE;
use super::steps::StepAction;
use super::{duck, limbs, path};
use crate::body::{BodyModel, BodyPart, Joint, Pose, Skeleton};
use crate::motion::clip::{Action, FPS};
use crate::motion::ik;
use crate::motion::inertialize::{Inertializer, angular_velocity};
use crate::motion::matching::features::{self, Future};
use crate::motion::matching::search::{self, Candidates};
use crate::motion::matching::{DbClip, HORIZONS, MatchingDb};
use crate::motion::smoothstep;
use crate::scene::{SceneAnalysis, SdfGrid};

/// Frames between searches (Clavet 2016: every few frames is enough and keeps clips playing).
pub const SEARCH_EVERY: usize = 10;

/// Farthest (squared, normalised) a walking search may land from the ankle positions shown. Over 107
/// searches of three studio takes, 95 % landed within 2.7; the three beyond 12 went to frames with the
/// legs the other way round, chosen for a sharp turn of the route, and the inertialised swap kicked an
/// ankle 0.46 m up, 0.24 m in a frame.
const ANKLE_GATE: f32 = 6.0;

/// A search landing within this many frames of the frame playing on is not a jump.
const SAME_PLACE: usize = 4;
/// A jump must lower the cost by this factor over playing on (against flicker between near-equal frames).
const JUMP_GAIN: f32 = 0.7;
/// Pull towards the route per frame (fraction of the lateral error) and its cap (m per frame).
const PULL: f32 = 0.08;
const PULL_MAX: f32 = 0.01;
/// Turn towards the route per frame while walking (fraction of the error) and its cap (radians).
const STEER: f32 = 0.06;
const STEER_MAX: f32 = 0.03;
/// Arrived: within this of the route's end (m) and slower than [`STOPPED`] (m/s).
const ARRIVED: f32 = 0.15;
const STOPPED: f32 = 0.3;
/// Slower than this (m/s) the body stands (the label's own threshold, `motion::label`).
const STILL: f32 = 0.15;
/// Walks a route gets before the leg goes on from wherever the body stands.
const TRIES: usize = 3;
/// Frames standing still after which a stop has played out.
const STILL_FRAMES: usize = 10;
/// Entry and exit clips: held frames searched for the best match to the anchor.
const HOLD_SEARCH: usize = 45;
/// Most turn per frame (radians) an entry or exit clip takes on top of its own; more turns on the spot first.
const MAX_TURN: f32 = 0.05;
/// Fewest frames of an entry clip (the last [`super::motion::LANDING_FRAMES`] blend into the anchor).
const MIN_SEGMENT: usize = 24;
/// Decay per frame of the root velocity offset after a jump (half-life about 0.1 s).
const VELOCITY_DECAY: f32 = 0.8;

/// `a` wrapped into [-pi, pi).
pub fn wrap(a: f32) -> f32 {
    (a + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI
}

fn flat(v: Vec3) -> Vec3 {
    Vec3::new(v.x, 0.0, v.z)
}

/// Whether a clip may be played for a character of `style` (`None`: any).
fn style_ok(style: Option<&str>, clip_style: Option<&str>) -> bool {
    style.is_none_or(|s| clip_style == Some(s))
}

/// The style a character of "any" style walks in, drawn by `seed`: one style for the whole take,
/// because switching between styles mid-walk is what makes feet slide (0.30 cm/frame median on a
/// curved route against 0.08-0.09 within one style, `scratch` figures in the closing note).
pub fn any_style(db: &MatchingDb, seed: u64) -> Option<String> {
    let styles = db.styles();
    (!styles.is_empty()).then(|| styles[ChaCha8Rng::seed_from_u64(seed).random_range(0..styles.len())].clone())
}

/// What a search looks among: the locomotion frames (jumping only when it pays), the same always
/// jumping (the clip ran out), or the starts.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Set {
    Locomotion,
    Forced,
    Starting,
}

/// Labels the walker plays: walking on the way (it stops only by braking, it starts only from the
/// starts), slowing and standing over the last stretch, standing and starting out of a stand.
const LOCOMOTION: [Action; 1] = [Action::Walk];
const STOPPING: [Action; 2] = [Action::WalkToStand, Action::Stand];
const STARTING: [Action; 2] = [Action::Stand, Action::StandToWalk];
/// Weight of a stop's length error (per m squared) against the feature distance when braking.
const STOP_WEIGHT: f32 = 40.0;

/// How far frame `f` goes on before its clip stands still (m on the floor).
fn rest_distance(db: &MatchingDb, f: usize) -> f32 {
    let end = db.clip_of(f).range().end;
    let mut t = f;
    while t + 1 < end && !(db.labels[t] == Action::Stand && flat(db.root[t + 1] - db.root[t]).length() * FPS < 0.1) {
        t += 1;
    }
    flat(db.root[t] - db.root[f]).length()
}

/// What a walker of one style searches among, made once per character and program (not per leg).
pub struct Locomotion {
    candidates: Candidates,
    /// The frames of slowing down and standing with the distance each goes on to rest, searched alone
    /// over the last stretch of a route so that the body stops at its end instead of walking past it.
    stopping: Vec<(usize, f32)>,
    /// How far before the end braking starts (m): a typical stop's length in this style.
    brake_at: f32,
    /// The standing and starting frames of the clips that start walking, searched alone when the
    /// body stands with a way still to go (a stop's own standing frames lead nowhere).
    starting: Candidates,
    /// Walking speed of the style (m/s): how far ahead along the route the trajectory query looks.
    speed: f32,
}

impl Locomotion {
    /// The frames of `style` (or any when that style has no clips).
    pub fn new(db: &MatchingDb, style: Option<&str>) -> Locomotion {
        Locomotion::excluding(db, style, |_| false)
    }

    /// As [`Locomotion::new`], without the clips `skip` names (a training pair's own clip and what
    /// was derived from it, `dataset::pairs`).
    pub fn excluding(db: &MatchingDb, style: Option<&str>, skip: impl Fn(&DbClip) -> bool) -> Locomotion {
        let walking = |c: &DbClip| c.content.starts_with("walk") && !skip(c);
        let styled = db.clips.iter().any(|c| walking(c) && style_ok(style, c.style.as_deref()));
        let ok = |c: &DbClip| walking(c) && (!styled || style_ok(style, c.style.as_deref()));
        let candidates = Candidates::new(db, &LOCOMOTION, ok);
        let starts_walking = |c: &DbClip| c.range().any(|t| db.labels[t] == Action::StandToWalk);
        let starting = Candidates::new(db, &STARTING, |c| ok(c) && starts_walking(c));
        let stopping: Vec<(usize, f32)> =
            Candidates::new(db, &STOPPING, ok).frames().map(|f| (f, rest_distance(db, f))).collect();
        // Start braking where a typical stop (from its first slowing frame) would end.
        let mut stops: Vec<f32> = stopping
            .iter()
            .filter(|(f, _)| *f > 0 && db.labels[*f] == Action::WalkToStand && db.labels[*f - 1] == Action::Walk)
            .map(|(_, d)| *d)
            .collect();
        stops.sort_by(f32::total_cmp);
        let brake_at = stops.get(stops.len() / 2).copied().unwrap_or(0.8).max(0.3);
        let mut speeds: Vec<f32> = candidates
            .frames()
            .filter(|&f| db.labels[f] == Action::Walk && db.has_next(f))
            .map(|f| flat(db.root[f + 1] - db.root[f]).length() * FPS)
            .collect();
        speeds.sort_by(f32::total_cmp);
        let speed = speeds.get(speeds.len() / 2).copied().unwrap_or(1.2).clamp(0.6, 1.8);
        Locomotion { candidates, stopping, brake_at, starting, speed }
    }
}

/// Frames played from the database: the poses, their labels, and whether the clip frame each was
/// played from has the left and right foot down (the foot lock's evidence, `feet::FootTracks::with_clip_contacts`).
#[derive(Clone, Debug, Default)]
pub struct Played {
    pub poses: Vec<Pose>,
    pub labels: Vec<Action>,
    pub contacts: Vec<[bool; 2]>,
}

impl Played {
    fn push(&mut self, pose: Pose, label: Action, contacts: [bool; 2]) {
        self.poses.push(pose);
        self.labels.push(label);
        self.contacts.push(contacts);
    }

    /// Frames no clip played (a held anchor, a turn on the spot, a network piece): their feet are
    /// down where the motion says so, not the database.
    pub fn not_played(poses: Vec<Pose>, labels: impl IntoIterator<Item = Action>) -> Played {
        let labels: Vec<Action> = labels.into_iter().collect();
        Played { contacts: vec![[false; 2]; labels.len()], labels, poses }
    }

    /// The last two poses (the same one twice at the start).
    pub fn shown(&self) -> (&Pose, &Pose) {
        let n = self.poses.len();
        (&self.poses[n.saturating_sub(2)], &self.poses[n - 1])
    }

    pub fn extend(&mut self, more: Played) {
        self.poses.extend(more.poses);
        self.labels.extend(more.labels);
        self.contacts.extend(more.contacts);
    }
}

/// Plays the database along routes for one character.
pub struct Walker<'a> {
    db: &'a MatchingDb,
    skel: &'a Skeleton,
    loco: &'a Locomotion,
    /// Over the last stretch: search only the stops.
    braking: bool,
    /// Playing a start out (until it walks).
    rising: bool,
    /// Frames the body has stood still.
    standing: usize,
    frame: usize,
    /// The body's place on the floor and its facing.
    pos: Vec3,
    yaw: f32,
    floor: f32,
    inert: Inertializer,
    /// World root step (m per frame) and yaw step offsets left from the last jump.
    step_offset: (Vec3, f32),
    prev: Pose,
    cur: Pose,
    since_search: usize,
    progress: f32,
}

/// The route the search's cost is measured on (`benches/matching.rs` natively, the page's
/// `?matchbench=1` in the browser): 10 m with a right-angle turn.
pub const COST_ROUTE: [Vec3; 3] = [Vec3::ZERO, Vec3::new(0.0, 0.0, 6.0), Vec3::new(4.0, 0.0, 6.0)];

impl<'a> Walker<'a> {
    /// A walker on `loco` starting from `shown`, the pose on screen now (after `before`, the one
    /// before it); `None` when `loco` has no frames.
    pub fn new(
        db: &'a MatchingDb,
        skel: &'a Skeleton,
        loco: &'a Locomotion,
        before: &Pose,
        shown: &Pose,
        floor: f32,
    ) -> Option<Walker<'a>> {
        let first = loco.candidates.frames().next()?;
        let mut w = Walker {
            db,
            skel,
            loco,
            braking: false,
            rising: false,
            standing: 0,
            frame: first,
            pos: Vec3::new(shown.root.x, floor, shown.root.z),
            yaw: shown.facing(),
            floor,
            inert: Inertializer::default(),
            step_offset: (Vec3::ZERO, 0.0),
            prev: before.clone(),
            cur: shown.clone(),
            since_search: 0,
            progress: 0.0,
        };
        // Standing where it is: the best frame to stand still from, jumped to from `shown`.
        let here: Future = [(w.pos, w.yaw); 3];
        w.search_in(&here, if loco.starting.is_empty() { Set::Forced } else { Set::Starting });
        Some(w)
    }

    /// Joins `route` in stride: a walker made from a walking pose (not a stand) jumps straight to the
    /// walking frame that matches it and the route ahead.
    pub fn join_walking(&mut self, route: &[Vec3]) {
        self.progress = path::project_all(route, self.pos);
        let future = self.wanted(route, None);
        self.search(&future, true);
    }

    /// The pose of database frame `f` placed where the walker is.
    fn placed(&self, f: usize) -> Pose {
        let mut p = self.db.pose(f);
        p.rotations[0] = Quat::from_rotation_y(wrap(self.yaw - self.db.facing[f])) * p.rotations[0];
        p.root = Vec3::new(self.pos.x, self.db.root[f].y + self.floor, self.pos.z);
        p
    }

    /// Root step of database frame `f` to the next, in the walker's world (m per frame), and its yaw step.
    fn clip_step(&self, f: usize) -> (Vec3, f32) {
        let g = if self.db.has_next(f) { f + 1 } else { f };
        let local = Quat::from_rotation_y(-self.db.facing[f]) * flat(self.db.root[g] - self.db.root[f]);
        (Quat::from_rotation_y(self.yaw) * local, wrap(self.db.facing[g] - self.db.facing[f]))
    }

    /// Searches `future` and jumps when the best frame is elsewhere (always when `force`).
    fn search(&mut self, future: &Future, force: bool) {
        self.search_in(future, if force { Set::Forced } else { Set::Locomotion });
    }

    fn search_in(&mut self, future: &Future, set: Set) {
        self.since_search = 0;
        let force = set != Set::Locomotion;
        let q = self.db.normalise(&features::raw(self.skel, &self.prev, &self.cur, future));
        let candidates = if set == Set::Starting { &self.loco.starting } else { &self.loco.candidates };
        // Only a forced search may land with the feet elsewhere; otherwise it plays on and searches
        // again on the next frame, when the feet may match.
        let gate = if force { f32::INFINITY } else { ANKLE_GATE };
        let Some((best, best_cost)) = candidates.nearest_gated(self.db, &q, gate) else {
            self.since_search = SEARCH_EVERY;
            return;
        };
        let next = self.frame + 1;
        let playing_on = self.db.has_next(self.frame) && self.db.searchable(next);
        if !force && playing_on {
            let same_clip = self.db.clip_of(best).start == self.db.clip_of(self.frame).start;
            if same_clip && best.abs_diff(next) <= SAME_PLACE {
                return;
            }
            if best_cost > search::cost(self.db, next, &q) * JUMP_GAIN {
                return;
            }
        }
        self.jump(best);
    }

    /// The stop whose pose and trajectory match and whose way to rest is nearest `left` (m).
    fn brake(&mut self, future: &Future, left: f32) {
        self.since_search = 0;
        let q = self.db.normalise(&features::raw(self.skel, &self.prev, &self.cur, future));
        let cost = |&(f, rest): &(usize, f32)| search::cost(self.db, f, &q) + STOP_WEIGHT * (rest - left).powi(2);
        if let Some(&(best, _)) = self.loco.stopping.iter().min_by(|a, b| cost(a).total_cmp(&cost(b))) {
            self.jump(best);
        }
    }

    /// Jumps to `best`: the pose and velocities on screen become offsets that decay into the new clip.
    fn jump(&mut self, best: usize) {
        let target = self.placed(best);
        // The target's velocities from the frame before it, or at a clip's first frame from the one
        // after it (taking them as zero there doubled the shown velocity in the offset: a 0.26 m
        // pop of a foot on the frame after the jump).
        let (from, to) = if best > self.db.clip_of(best).start {
            (self.placed(best - 1), target.clone())
        } else if self.db.has_next(best) {
            (target.clone(), self.placed(best + 1))
        } else {
            (target.clone(), target.clone())
        };
        let shown_vel = velocities(&self.prev, &self.cur);
        let target_vel = velocities(&from, &to);
        let heights = [(self.cur.root.y - self.prev.root.y) * FPS, (to.root.y - from.root.y) * FPS];
        self.inert.start(&self.cur, &shown_vel, &target, &target_vel, heights);
        let shown_step = flat(self.cur.root - self.prev.root);
        let shown_turn = wrap(self.cur.facing() - self.prev.facing());
        self.frame = best;
        let (step, turn) = self.clip_step(best);
        // The turn carried over is capped like an entry's extra turn: jumps on consecutive frames (a
        // walk's end forcing a search into a stop and back) compounded it into a spin of 0.7 rad a
        // frame (a 0.53 m toe pop).
        self.step_offset = (shown_step - step, wrap(shown_turn - turn).clamp(-MAX_TURN, MAX_TURN));
    }

    /// Where the route wants the body over the next second: `progress` plus the walking speed times
    /// each horizon, facing along the route (the end facing is for the entry or the landing to turn
    /// to: walking clips turn only by walking that way).
    fn wanted(&self, route: &[Vec3], end_yaw: Option<f32>) -> Future {
        let len = path::length(route);
        HORIZONS.map(|h| {
            let s = (self.progress + self.loco.speed * h as f32 / FPS).min(len);
            let (p, d) = path::at_length(route, s);
            // Past the end (a short way left), the body faces where it is to end up facing.
            let along = if s >= len - 1e-3 { end_yaw.unwrap_or(d.x.atan2(d.z)) } else { d.x.atan2(d.z) };
            (p, along)
        })
    }

    /// One frame along `route`; returns the pose.
    fn step(&mut self, route: &[Vec3], end_yaw: Option<f32>) -> Pose {
        let left = path::length(route) - self.progress;
        // Playing on must stay in locomotion (a clip may go on into something else).
        let stuck = !self.db.has_next(self.frame)
            || self.db.labels[self.frame + 1].is_transition() && !self.rising && !self.braking;
        // Braking needs walking speed: from standing, a short way is walked by a start first.
        let speed = flat(self.cur.root - self.prev.root).length() * FPS;
        let moving = speed > STOPPED;
        self.standing = if speed < STILL { self.standing + 1 } else { 0 };
        if !self.braking && moving && left < self.loco.brake_at {
            // One search among the stops, then that stop plays out (searching on would start new ones).
            self.braking = true;
            let future = self.wanted(route, end_yaw);
            self.brake(&future, left);
        } else if !self.braking
            && !self.rising
            && self.standing > 4
            && left > 2.0 * ARRIVED
            && !self.loco.starting.is_empty()
        {
            // Standing with a way to go: one search among the starts, played out until it walks.
            self.rising = true;
            let future = self.wanted(route, end_yaw);
            self.search_in(&future, Set::Starting);
        } else if self.rising && self.db.labels[self.frame] == Action::Walk {
            self.rising = false;
        } else if !self.braking && !self.rising && (self.since_search >= SEARCH_EVERY || stuck) {
            let future = self.wanted(route, end_yaw);
            self.search(&future, stuck);
        }
        let (step, turn) = self.clip_step(self.frame);
        self.pos += step + self.step_offset.0;
        self.yaw = wrap(self.yaw + turn + self.step_offset.1);
        self.step_offset.0 *= VELOCITY_DECAY;
        self.step_offset.1 *= VELOCITY_DECAY;
        if self.db.has_next(self.frame) {
            self.frame += 1;
        }
        // Stay on the route: pull sideways towards it, steer along it while walking.
        self.progress = path::project(route, self.pos, self.progress);
        let (on, dir) = path::at_length(route, self.progress);
        let off = flat(on - self.pos);
        let lateral = off - dir * off.dot(dir);
        self.pos += (lateral * PULL).clamp_length_max(PULL_MAX);
        let walking = step.length() * FPS > STOPPED;
        if walking {
            let (ahead, _) = path::at_length(route, self.progress + 0.5);
            let to = flat(ahead - self.pos);
            if to.length() > 0.05 {
                let err = wrap(to.x.atan2(to.z) - self.yaw);
                self.yaw = wrap(self.yaw + (err * STEER).clamp(-STEER_MAX, STEER_MAX));
            }
        }
        self.inert.step(1.0 / FPS);
        let mut out = self.placed(self.frame);
        self.inert.apply(&mut out);
        self.prev = std::mem::replace(&mut self.cur, out.clone());
        self.since_search += 1;
        out
    }

    /// Walks `route` to its end and stops there (facing towards `end_yaw` where given); the frames and
    /// their labels, and whether it got there. A stop that came to rest short of the end walks on
    /// from where it stands, up to [`TRIES`] times.
    pub fn walk(&mut self, route: &[Vec3], end_yaw: Option<f32>) -> (Played, bool) {
        let mut out = Played::default();
        for _ in 0..TRIES {
            let (more, arrived) = self.walk_once(route, end_yaw);
            out.extend(more);
            if arrived {
                return (out, true);
            }
        }
        (out, false)
    }

    /// One walk to the end of `route`: gives up after twice the time walking it should take, or when
    /// a stop has come to rest (`true` when that is near the end).
    fn walk_once(&mut self, route: &[Vec3], end_yaw: Option<f32>) -> (Played, bool) {
        self.progress = path::project_all(route, self.pos);
        self.braking = false;
        self.rising = false;
        let len = path::length(route);
        let budget = ((2.0 * len / self.loco.speed + 3.0) * FPS) as usize;
        let mut out = Played::default();
        let mut still = 0;
        for _ in 0..budget {
            let pose = self.step(route, end_yaw);
            out.push(pose, self.db.labels[self.frame], self.db.contacts[self.frame]);
            let left = flat(*route.last().unwrap_or(&self.pos) - self.pos).length();
            let speed = flat(self.cur.root - self.prev.root).length() * FPS;
            still = if speed < STOPPED { still + 1 } else { 0 };
            if left < ARRIVED && still > 0 && out.poses.len() > SEARCH_EVERY {
                return (out, true);
            }
            // The stop has played out: what is left of the way is for the entry or the landing.
            let stopped = still > STILL_FRAMES || !self.db.has_next(self.frame);
            if self.braking && stopped {
                return (out, left < 3.0 * ARRIVED);
            }
        }
        (out, false)
    }

    /// One search as the walk makes it (for the benchmark): the route's wanted future from where the
    /// walker is, matched against every candidate.
    pub fn search_once(&mut self, route: &[Vec3]) -> usize {
        let future = self.wanted(route, None);
        self.search(&future, false);
        self.frame
    }
}

/// Gap (m) left between a held seated body's buttocks and its seat.
const SEAT_GAP: f32 = 0.005;

fn lowest(model: &BodyModel, pose: &Pose, part: BodyPart) -> f32 {
    model.lowest_point(pose, &[part])
}

/// Each foot of `pose` put down (or up) by leg IK so its lowest point is [`SOLE_CLEARANCE`] over
/// `floor`: a seat higher than the clip's left the feet of its seated pose hanging (7 cm on a sofa).
fn feet_on_floor(model: &BodyModel, pose: &mut Pose, floor: f32) {
    let skel = &model.skeleton;
    for (side, (ankle, part)) in
        [(Joint::LeftFoot, BodyPart::LeftFoot), (Joint::RightFoot, BodyPart::RightFoot)].into_iter().enumerate()
    {
        let by = lowest(model, pose, part) - floor - SOLE_CLEARANCE;
        if by.is_finite() && by.abs() > 1e-3 {
            let at = skel.joint_positions(pose)[ankle as usize];
            let pole = ik::knee_pole(skel, pose, side == 0);
            ik::reach_ankle_towards(skel, pose, side == 0, at - Vec3::Y * by, Some(pole));
        }
    }
}

/// The pose to hold at `anchor` after an entry clip whose last frame is `arrived`. For a sit the
/// clip's own seated pose (knees forward, feet flat, hands on the thighs), its buttocks put on the
/// seat under its pelvis (`targets`: the objects the step named), or as high as the anchor's where
/// no seat is found: the pose network's seated samples lean far back with a leg stretched out; its
/// shins upright where its own legs would pass through furniture. For a
/// lie or a squat the anchor with the clip's arms (an arm of the clip's that would pass through
/// furniture keeps the anchor's): a lie-down's entry ends as the back lands, the legs still in the
/// air, and a squat's before it is down. For a reach the anchor (its hands are what was placed).
pub fn held_pose(
    model: &BodyModel,
    analysis: &SceneAnalysis,
    targets: &[usize],
    anchor: &Pose,
    arrived: &Pose,
    action: StepAction,
) -> Pose {
    match action {
        StepAction::Sit => {
            let mut held = arrived.clone();
            let pelvis = model.skeleton.joint_positions(arrived)[Joint::Hips as usize];
            let want = crate::eval::judge::seat_under(analysis, targets, pelvis)
                .map_or_else(|| lowest(model, anchor, BodyPart::Pelvis), |(_, seat)| seat.height + SEAT_GAP);
            let has = lowest(model, arrived, BodyPart::Pelvis);
            if want.is_finite() && has.is_finite() {
                held.root.y += want - has;
            }
            feet_on_floor(model, &mut held, analysis.floor.height);
            // Its head kept under what is low over the seat (a bunk's top bed), as the anchor's is.
            duck::duck_clear(analysis, &model.skeleton, &mut held);
            // A clip's feet tucked back under its seat went through a chair's front rail: shins
            // upright below the knees instead.
            if crate::eval::judge::bone_through(analysis, &model.skeleton, &held).is_some() {
                limbs::plant_feet(&model.skeleton, analysis, &mut held);
                feet_on_floor(model, &mut held, analysis.floor.height);
            }
            held
        }
        StepAction::Lie | StepAction::Squat => {
            // The clip's arms, one at a time, where they keep out of the furniture: a lie-down's
            // propping arm ended 5-10 cm into the mattress. Else the anchor's, placed clear of it.
            let mut held = anchor.clone();
            for arm in 0..2 {
                let with = limbs::with_arm(&held, arrived, arm);
                if !limbs::arm_through(analysis, &model.skeleton, &with, arm) {
                    held = with;
                }
            }
            held
        }
        _ => anchor.clone(),
    }
}

/// The label an action's anchor pose holds, `None` for the standing actions (no entry clip).
fn held_label(action: StepAction) -> Option<Action> {
    match action {
        StepAction::Sit => Some(Action::Sit),
        StepAction::Lie => Some(Action::Lie),
        StepAction::Squat => Some(Action::Squat),
        StepAction::Reach => Some(Action::Reach),
        StepAction::Stand | StepAction::WalkTo => None,
    }
}

/// A body's shape for [`nearest_in_shape`]: root-relative positions of the head, hands, knees and
/// feet with the body facing +Z, and the root's height over the floor.
fn shape(skel: &Skeleton, p: &Pose, floor: f32) -> ([Vec3; 7], f32) {
    const JOINTS: [Joint; 7] = [
        Joint::Head,
        Joint::LeftHand,
        Joint::RightHand,
        Joint::LeftLeg,
        Joint::RightLeg,
        Joint::LeftFoot,
        Joint::RightFoot,
    ];
    let j = skel.joint_positions(p);
    let q = Quat::from_rotation_y(-p.facing());
    (JOINTS.map(|k| q * (j[k as usize] - p.root)), p.root.y - floor)
}

/// The frame of `frames` nearest `target` (on a floor at `floor`) in body shape, and how far: the
/// mean distance of the shape's joints plus half the root height difference (metres).
fn nearest_in_shape(
    db: &MatchingDb,
    skel: &Skeleton,
    frames: impl Iterator<Item = usize>,
    target: &Pose,
    floor: f32,
) -> Option<(f32, usize)> {
    let (want, height) = shape(skel, target, floor);
    frames
        .map(|t| {
            let (got, h) = shape(skel, &db.pose(t), 0.0);
            let joints = got.iter().zip(&want).map(|(a, b)| a.distance(*b)).sum::<f32>() / got.len() as f32;
            (joints + 0.5 * (h - height).abs(), t)
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
}

/// Height of a clip's ankle over its rest height (m) up to which the foot counts as down; it stops
/// counting at twice that.
const FOOT_DOWN: f32 = 0.04;

/// Most a foot's put-back-down correction changes in a frame (m).
const FEET_DOWN_STEP: f32 = 0.03;

/// Frames on either side over which a foot's clip contact is averaged when the lift is taken off it.
const FOOT_CONTACT_WINDOW: usize = 3;

/// SDF under which a knee or ankle joint counts as in the scene (m): an ankle stands 7 cm over the
/// floor, a knee resting on a seat 6 cm over it.
const INTRUSION_MARGIN: f32 = 0.02;

/// What a thigh or shin through furniture costs in [`Placed::intrusion`], as metres of a joint in it.
const BONE_THROUGH: f32 = 0.2;

/// The thighs and shins of the judge's limbs.
const LEG_BONES: &[(Joint, Joint, &str)] = crate::eval::judge::LIMB_BONES.split_at(4).0;

/// Most [`Placed::intrusion`] a segment counts as clear with ([`Placed::clear`]): 2 mm of joint in
/// the scene on average (a knee grazing a seat's front edge as the body sits: 1.3 mm on the default
/// scene's chairs), less than one bone through furniture in one frame of the segment's.
const CLEAR_INTRUSION: f32 = INTRUSION_WEIGHT * 0.002;

/// Cost of a metre of knee or ankle in the scene against the shape distance (a mean joint distance
/// in metres) when entries and exits are chosen.
const INTRUSION_WEIGHT: f32 = 20.0;

/// Farthest an entry's or exit's standing end is moved back from its surface (m), in steps of
/// [`BACK_STEP`], what a metre of it costs against intrusion, and what a standing spot off the
/// walkable floor costs ([`Placed::backed_off`]).
const MAX_BACK: f32 = 0.3;
/// Farthest it is moved to the side (m): out from between a chair and the table it is pushed in at,
/// past the chair's side (0.3 m left the shins through the studio's chair seats as it stood up).
const MAX_SIDE: f32 = 0.5;
pub const BACK_STEP: f32 = 0.03;
const BACK_COST: f32 = 2.0;
const UNWALKABLE_COST: f32 = 1.0;

/// Farthest a lie-down's or get-up's sitting on the edge is moved from where it lies (m): the derived
/// clips sit 0.4 m from the lying line, and a body lying in the middle of a double bed (1.5 m wide)
/// sat 0.75 m in from its edge, its lower legs through the mattress; a king-size bed is 2 m wide.
pub const MAX_EDGE: f32 = 1.0;

/// Root height change under which a segment counts as staying at one height (m).
const MIN_DESCENT: f32 = 0.05;

/// Share of the way up from the standing ankle height to the lying one at which a lie-down's feet
/// are over its surface: pulled from the edge before that, they swung into its side.
const FEET_UP: f32 = 0.85;

/// Per frame of `frames` (a lie-down when `standing_first`, else a get-up), how much of its offset
/// from the lying line the segment has: all of it from the standing end until the mean ankle is up
/// over the surface ([`FEET_UP`]), then none by the lying end, eased. A lie-down sits on the edge
/// with its lower legs hanging and swings them onto the surface as it lies back: it can slide in to
/// where it lies only once they are up.
fn legs_down(db: &MatchingDb, frames: std::ops::RangeInclusive<usize>, standing_first: bool) -> Vec<f32> {
    let mut ankles: Vec<f32> = frames
        .map(|i| {
            let [left, right] = db.ankle_heights(i);
            0.5 * (left + right)
        })
        .collect();
    // From the standing end.
    if !standing_first {
        ankles.reverse();
    }
    let (standing, lying) = (ankles[0], ankles[ankles.len() - 1]);
    let up_at = standing + FEET_UP * (lying - standing);
    let n = ankles.len();
    let up = ankles.iter().position(|&a| a >= up_at).unwrap_or(n - 1);
    let mut share: Vec<f32> =
        (0..n).map(|i| if i <= up { 1.0 } else { 1.0 - smoothstep((i - up) as f32 / (n - 1 - up) as f32) }).collect();
    if !standing_first {
        share.reverse();
    }
    share
}

/// A database segment placed in the scene: frames `first..=last`, turned by `turn` about +Y and
/// shifted by `shift` on the floor.
#[derive(Clone, Debug)]
pub struct Placed {
    pub first: usize,
    pub last: usize,
    turn: f32,
    shift: Vec3,
    /// Root height offset at the first and the last frame (the scene's surface against the clip's).
    lift: [f32; 2],
    /// Floor offset of the standing end (an entry's first frame, an exit's last), fading as the body
    /// goes down onto or comes up from its surface ([`Placed::backed_off`]).
    back: Vec3,
    /// Whether the first frame is the standing end (an entry, placed to end on its anchor).
    standing_first: bool,
    /// Per frame of a lie-down or get-up, how much of [`Placed::back`] it has ([`legs_down`]); `None`
    /// for the others, whose offset follows the root's descent.
    legs_down: Option<Vec<f32>>,
    /// Per frame, how far each ankle is put back down against the lift ([`Placed::feet_down`]).
    feet: Vec<[f32; 2]>,
}

impl Placed {
    fn aligned(
        db: &MatchingDb,
        skel: &Skeleton,
        (first, last, at): (usize, usize, usize),
        pose: &Pose,
        floor: f32,
    ) -> Placed {
        let turn = wrap(pose.facing() - db.facing[at]);
        let shift = flat(pose.root - Quat::from_rotation_y(turn) * db.root[at]);
        let lift = pose.root.y - floor - db.root[at].y;
        let lift = if at == last { [0.0, lift] } else { [lift, 0.0] };
        let (back, standing_first) = (Vec3::ZERO, at == last);
        let placed = Placed { first, last, turn, shift, lift, back, standing_first, legs_down: None, feet: Vec::new() };
        Placed { feet: placed.feet_down(db, skel), ..placed }
    }

    /// The offset [`Placed::back`] at frame `i`: all of it at the standing end, none where the body
    /// is on its surface: following the root's descent ([`Placed::lift_share`]), or for a lie the legs'
    /// rise onto the surface ([`Placed::legs_down`]).
    fn back_at(&self, db: &MatchingDb, i: usize) -> Vec3 {
        if let Some(down) = &self.legs_down {
            return self.back * down[i - self.first];
        }
        let u = (i - self.first) as f32 / (self.last - self.first).max(1) as f32;
        let share = self.lift_share(db, i, u);
        self.back * if self.standing_first { 1.0 - share } else { share }
    }

    /// The segment as a lie-down or get-up: its [`Placed::back`] held while the legs hang over the
    /// edge ([`legs_down`]), and searched up to [`MAX_EDGE`].
    fn lying(self, db: &MatchingDb) -> Placed {
        let down = legs_down(db, self.first..=self.last, self.standing_first);
        Placed { legs_down: Some(down), ..self }
    }

    /// The segment with its standing end moved from its surface end, up to [`MAX_BACK`] along `away`
    /// or [`MAX_SIDE`] to either side of it (a lie: up to [`MAX_EDGE`] along `away`), where that takes
    /// the legs out of the scene or the standing spot onto walkable floor, and its cost: intrusion,
    /// [`BACK_COST`] a metre and [`UNWALKABLE_COST`] for a standing spot off the walkable floor.
    /// - A lie-down lands its pelvis 0.4-0.5 m from where it stood, so beside a chaise solid to the
    ///   floor its standing feet were inside it (studio, 2 % of the take's body inside for 80 frames),
    ///   and a start too near furniture to walk to had the body walk to the anchor and slide from
    ///   there into the clip's start, through the chaise.
    /// - A chair pushed in at a table has no room in front of it: the body stood up with its thighs
    ///   through the table top (the held-out den, 7 of 10 get-ups there). It steps out to the side.
    fn backed_off(self, db: &MatchingDb, skel: &Skeleton, ground: &Ground<'_>, away: Vec3) -> (f32, Placed) {
        let away = flat(away).normalize_or_zero();
        let side = Vec3::new(away.z, 0.0, -away.x);
        let ways = match self.legs_down.is_some() {
            true => vec![(away, MAX_EDGE)],
            false => vec![(away, MAX_BACK), (side, MAX_SIDE), (-side, MAX_SIDE)],
        };
        let standing = if self.standing_first { self.first } else { self.last };
        let steps = |most: f32| if away == Vec3::ZERO { 0 } else { (most / BACK_STEP).round() as usize };
        let moves = ways.into_iter().flat_map(|(way, most)| (1..=steps(most)).map(move |k| (k, way)));
        let cost = |placed: &Placed, k: usize| {
            let unwalkable = !(ground.walkable)(placed.placed_root(db, standing, ground.floor));
            placed.intrusion(db, skel, ground)
                + BACK_COST * k as f32 * BACK_STEP
                + if unwalkable { UNWALKABLE_COST } else { 0.0 }
        };
        // Clear and walkable as it is: any move would only cost more.
        let unmoved = cost(&self, 0);
        if unmoved <= 0.0 {
            return (unmoved, self);
        }
        moves
            .map(|(k, way)| {
                let placed = Placed { back: way * (k as f32 * BACK_STEP), ..self.clone() };
                (cost(&placed, k), placed)
            })
            .fold((unmoved, self.clone()), |best, next| if next.0 < best.0 { next } else { best })
    }

    /// Whether the segment keeps its knees and ankles out of the scene ([`CLEAR_INTRUSION`]) and its
    /// legs out of the furniture, and stands on walkable floor.
    pub fn clear(&self, db: &MatchingDb, skel: &Skeleton, ground: &Ground<'_>) -> bool {
        let standing = if self.standing_first { self.first } else { self.last };
        (ground.walkable)(self.placed_root(db, standing, ground.floor))
            && self.intrusion(db, skel, ground) <= CLEAR_INTRUSION
    }

    /// How much of the way from the first frame's lift to the last's frame `i` (at `u` of the
    /// segment's time) has gone. Where the body goes down or up (sit, lie, squat and back) it goes with
    /// the root's own descent: the standing frames keep their feet on the floor and the surface's
    /// height difference arrives with the body on it (a lift spread over time floated the feet of a
    /// stand-to-lie by up to 10 cm while still standing). Otherwise, eased over time.
    fn lift_share(&self, db: &MatchingDb, i: usize, u: f32) -> f32 {
        let (from, to) = (db.root[self.first].y, db.root[self.last].y);
        if (from - to).abs() < MIN_DESCENT {
            return smoothstep(u);
        }
        ((db.root[i].y - from) / (to - from)).clamp(0.0, 1.0)
    }

    /// Per frame of the segment, how far each ankle is put back down against the lift ([`Placed::lift_at`]):
    /// the lift moves the body onto the scene's surface, not the feet the clip has on the floor.
    /// Weighted by the clip's contact over a few frames and by how near the floor the clip's ankle
    /// is (a foot that lifts off, or hangs from a bed, goes with the body), and changing by at most
    /// [`FEET_DOWN_STEP`] a frame (the weights can change faster than a foot moves).
    fn feet_down(&self, db: &MatchingDb, skel: &Skeleton) -> Vec<[f32; 2]> {
        let rest = skel.rest_positions();
        let mut out: Vec<[f32; 2]> = Vec::with_capacity(self.last + 1 - self.first);
        for i in self.first..=self.last {
            let clip = db.ankle_heights(i);
            let window =
                i.saturating_sub(FOOT_CONTACT_WINDOW).max(self.first)..=(i + FOOT_CONTACT_WINDOW).min(self.last);
            let wanted = [(0, Joint::LeftFoot), (1, Joint::RightFoot)].map(|(side, ankle)| {
                let planted =
                    window.clone().filter(|&k| db.contacts[k][side]).count() as f32 / window.clone().count() as f32;
                let height = clip[side] - rest[ankle as usize].y;
                let near = (1.0 - (height - FOOT_DOWN) / FOOT_DOWN).clamp(0.0, 1.0);
                self.lift_at(db, i) * planted * near
            });
            let before = out.last().copied().unwrap_or(wanted);
            out.push([0, 1].map(|s| before[s] + (wanted[s] - before[s]).clamp(-FEET_DOWN_STEP, FEET_DOWN_STEP)));
        }
        out
    }

    /// Frame `i` placed (`pose`) with its ankles put back down by [`Placed::feet`], its knees bending
    /// to take them there.
    fn put_feet_down(&self, skel: &Skeleton, pose: &mut Pose, i: usize) {
        let by = self.feet[i - self.first];
        if by.iter().all(|b| b.abs() <= 1e-4) {
            return;
        }
        let ankles = skel.joint_positions(pose);
        for (side, ankle) in [(0, Joint::LeftFoot), (1, Joint::RightFoot)] {
            if by[side].abs() > 1e-4 {
                let pole = ik::knee_pole(skel, pose, side == 0);
                ik::reach_ankle_towards(skel, pose, side == 0, ankles[ankle as usize] - Vec3::Y * by[side], Some(pole));
            }
        }
    }

    /// How far the segment's knees and ankles go into the scene (`ground`'s SDF), placed as it is
    /// before the start's difference fades in, its feet put down on the floor as played (without,
    /// a body lifted onto a bed higher than the clip's sat on its edge with its knees dropped into
    /// the mattress's side): metres over the joints, and [`BONE_THROUGH`] for each thigh or shin
    /// through furniture, averaged over every third frame, times [`INTRUSION_WEIGHT`].
    /// A lie-down that sits on the wrong side of a sofa, or a get-up that steps into a bed's frame,
    /// costs more than any difference in shape.
    fn intrusion(&self, db: &MatchingDb, skel: &Skeleton, ground: &Ground<'_>) -> f32 {
        let joints = [Joint::LeftLeg, Joint::RightLeg, Joint::LeftFoot, Joint::RightFoot];
        let frames: Vec<usize> = (self.first..=self.last).step_by(3).collect();
        let depth: f32 = frames
            .iter()
            .map(|&i| {
                let mut p = db.pose(i);
                p.rotations[0] = Quat::from_rotation_y(self.turn) * p.rotations[0];
                p.root = self.placed_root(db, i, ground.floor + self.lift_at(db, i));
                self.put_feet_down(skel, &mut p, i);
                let at = skel.joint_positions(&p);
                let into = joints
                    .iter()
                    .map(|&j| (INTRUSION_MARGIN - ground.sdf.sample(at[j as usize])).max(0.0))
                    .sum::<f32>();
                let through =
                    LEG_BONES.iter().filter(|&&(a, b, _)| ground.bone_through(at[a as usize], at[b as usize])).count();
                into + BONE_THROUGH * through as f32
            })
            .sum();
        INTRUSION_WEIGHT * depth / frames.len().max(1) as f32
    }

    /// The root height offset of frame `i`: from the first frame's lift to the last's, as far as
    /// [`Placed::lift_share`] says.
    fn lift_at(&self, db: &MatchingDb, i: usize) -> f32 {
        let u = (i - self.first) as f32 / (self.last - self.first).max(1) as f32;
        self.lift[0] + (self.lift[1] - self.lift[0]) * self.lift_share(db, i, u)
    }

    /// Root of frame `i` turned and shifted onto the scene, at `height` over the clip's own.
    fn placed_root(&self, db: &MatchingDb, i: usize, height: f32) -> Vec3 {
        let r = Quat::from_rotation_y(self.turn) * db.root[i] + self.shift + self.back_at(db, i);
        Vec3::new(r.x, db.root[i].y + height, r.z)
    }

    /// The floor point and facing the segment starts at.
    pub fn start(&self, db: &MatchingDb, floor: f32) -> (Vec3, f32) {
        let p = self.placed_root(db, self.first, 0.0);
        (Vec3::new(p.x, floor, p.z), wrap(db.facing[self.first] + self.turn))
    }

    /// Plays the segment after `before`, `shown` (the poses on screen): the start's difference from
    /// `shown` in place and facing fades out over the segment, the joints are inertialised.
    pub fn play(&self, db: &MatchingDb, skel: &Skeleton, before: &Pose, shown: &Pose, floor: f32) -> Played {
        let (start, start_yaw) = self.start(db, floor);
        let d_pos = flat(shown.root - start);
        let n = (self.last - self.first).max(1) as f32;
        // More turn than the clip can take without spinning: first turn on the spot (walking clips do
        // not turn in place, so the body can arrive facing away from where the clip starts).
        let total = wrap(shown.facing() - start_yaw);
        let excess = (total.abs() - MAX_TURN * n).max(0.0) * total.signum();
        let turned = turn_on_spot(shown, -excess);
        let d_yaw = total - excess;
        // What the clip starts from: the end of the turn, if any.
        let (before, shown) = match turned.len() {
            0 => (before, shown),
            1 => (shown, &turned[0]),
            k => (&turned[k - 2], &turned[k - 1]),
        };
        let frame = |i: usize| {
            let u = (i - self.first) as f32 / n;
            let w = 1.0 - smoothstep(u);
            let turn = Quat::from_rotation_y(self.turn + d_yaw * w);
            let mut p = db.pose(i);
            p.rotations[0] = turn * p.rotations[0];
            let pivot = db.root[self.first];
            let at = Quat::from_rotation_y(self.turn) * pivot + self.shift + self.back_at(db, i) + d_pos * w;
            let r = turn * (db.root[i] - pivot);
            p.root = Vec3::new(at.x + r.x, db.root[i].y + floor + self.lift_at(db, i), at.z + r.z);
            self.put_feet_down(skel, &mut p, i);
            p
        };
        let mut inert = Inertializer::gentle_arms();
        let first = frame(self.first);
        // The clip's own velocities at its first frame go into the offset too: taken as zero, the
        // shown velocity came on top of the clip's (a squat entry's arm swing jumped 0.25 m a frame).
        // From the clip's frames, not the placed ones: the foot IK starting on the second frame is
        // no velocity of the clip's (taken as one, a seated foot flew up 0.2 m).
        let second = (self.first + 1).min(self.last);
        let clip_vel = velocities(&db.pose(self.first), &db.pose(second));
        let heights = [(shown.root.y - before.root.y) * FPS, (db.root[second].y - db.root[self.first].y) * FPS];
        inert.start(shown, &velocities(before, shown), &first, &clip_vel, heights);
        // A turn on the spot pivots the feet with the body: no clip has them down.
        let turns = turned.len();
        let mut out = Played::not_played(turned, std::iter::repeat_n(Action::Stand, turns));
        for i in self.first + 1..=self.last {
            inert.step(1.0 / FPS);
            let mut p = frame(i);
            inert.apply(&mut p);
            out.push(p, db.labels[i], db.contacts[i]);
        }
        out
    }
}

/// Per joint the angular velocity from `a` to `b`, one frame apart.
fn velocities(a: &Pose, b: &Pose) -> Vec<Vec3> {
    a.rotations.iter().zip(&b.rotations).map(|(x, y)| angular_velocity(*x, *y, 1.0 / FPS)).collect()
}

/// `shown` turned by `angle` about its root's vertical, at most [`MAX_TURN`] per frame, eased in and
/// out: the frames of the turn (none for no turn).
pub fn turn_on_spot(shown: &Pose, angle: f32) -> Vec<Pose> {
    let frames = (angle.abs() / MAX_TURN).ceil() as usize;
    (1..=frames)
        .map(|k| {
            let mut p = shown.rotate_about_y(angle * smoothstep(k as f32 / frames as f32));
            p.root = shown.root;
            p
        })
        .collect()
}

/// Runs of `label` in the clips of `db` (frame ranges).
fn runs(db: &MatchingDb, label: Action) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    for c in &db.clips {
        let r = c.range();
        let mut t = r.start;
        while t < r.end {
            if db.labels[t] == label {
                let s = t;
                while t < r.end && db.labels[t] == label {
                    t += 1;
                }
                out.push(s..t);
            } else {
                t += 1;
            }
        }
    }
    out
}

/// Where a run of a held label settles: its lowest root for the actions that go down (sit, lie,
/// squat), its highest wrist for a reach.
fn bottom(db: &MatchingDb, skel: &Skeleton, r: &std::ops::Range<usize>, label: Action) -> usize {
    let key = |t: usize| match label {
        Action::Reach => {
            let j = skel.joint_positions(&db.pose(t));
            -(j[Joint::LeftHand as usize].y.max(j[Joint::RightHand as usize].y))
        }
        _ => db.root[t].y,
    };
    r.clone().min_by(|&a, &b| key(a).total_cmp(&key(b))).unwrap_or(r.start)
}

/// Cost over the cheapest under which an option can still be picked: a lie anchor taken from one
/// clip's lying frames matches that clip's entry at 0 and the others' at 0.3, and picked among the
/// three cheapest regardless, two in three lie-downs came from another clip (and stood elsewhere).
const PICK_MARGIN: f32 = 0.1;

/// Picks one of the best few (cost, value) by `seed`, within [`PICK_MARGIN`] of the cheapest: the
/// same anchor gets different clips.
fn pick<T>(mut options: Vec<(f32, T)>, seed: u64) -> Option<T> {
    options.sort_by(|a, b| a.0.total_cmp(&b.0));
    options.truncate(3);
    let cheapest = options.first()?.0;
    options.retain(|o| o.0 <= cheapest + PICK_MARGIN);
    let k = ChaCha8Rng::seed_from_u64(seed).random_range(0..options.len());
    Some(options.swap_remove(k).1)
}

/// What entries and exits are placed against: the scene's SDF, whether a bone from one point to
/// another passes through furniture, whether a floor point is walkable, and the floor's height.
pub struct Ground<'a> {
    pub sdf: &'a SdfGrid,
    /// A hollow model (a mattress over an empty frame) is no obstacle in the SDF: a shin down through
    /// it has both ends outside.
    pub through: &'a dyn Fn(Vec3, Vec3) -> bool,
    pub walkable: &'a dyn Fn(Vec3) -> bool,
    pub floor: f32,
}

/// Most the trilinear SDF reads over the distance to the nearest surface (m): half a 5 cm voxel's
/// diagonal, with some to spare.
const SDF_SLACK: f32 = 0.05;

impl Ground<'_> {
    /// [`Ground::through`], asked only of a bone with a surface within its half length of its middle
    /// (the SDF says so): most bones of most frames are in the open, and the ray casts were most of
    /// the cost of placing an entry.
    fn bone_through(&self, a: Vec3, b: Vec3) -> bool {
        self.sdf.sample((a + b) * 0.5) <= 0.5 * a.distance(b) + SDF_SLACK && (self.through)(a, b)
    }
}

/// Of a run of `label` in `clip`, the frames an entry into it may end on (its first [`HOLD_SEARCH`],
/// up to where it settles, [`bottom`]) and the standing frame before the run it starts from.
fn entry_span(
    db: &MatchingDb,
    skel: &Skeleton,
    run: &std::ops::Range<usize>,
    clip: &std::ops::Range<usize>,
    label: Action,
) -> Option<(usize, std::ops::RangeInclusive<usize>)> {
    let first = (clip.start..run.start).rev().find(|&t| db.labels[t] == Action::Stand)?;
    Some((first, run.start..=bottom(db, skel, run, label).min(run.start + HOLD_SEARCH)))
}

/// Per lie-down of the database, the frame its entry ends on when the anchor is that frame's pose
/// (the last it may end on: the most settled) and the standing frame it starts from.
pub fn lie_downs(db: &MatchingDb, skel: &Skeleton) -> Vec<(usize, usize)> {
    runs(db, Action::Lie)
        .into_iter()
        .filter_map(|run| {
            let (first, ends) = entry_span(db, skel, &run, &db.clip_of(run.start).range(), Action::Lie)?;
            Some((*ends.end(), first))
        })
        .collect()
}

/// The clip into `anchor` (a pose of `action`): per run of the held label, the frame of its
/// [`entry_span`] nearest the anchor in shape, from the standing frame before the run; placed so
/// that it ends on the anchor, its standing start backed off where that is in the scene or not
/// walkable ([`Placed::backed_off`]). `None` for standing actions or when the database has no such
/// clip.
pub fn entry(
    db: &MatchingDb,
    skel: &Skeleton,
    anchor: &Pose,
    action: StepAction,
    ground: &Ground<'_>,
    seed: u64,
) -> Option<Placed> {
    let label = held_label(action)?;
    best_run(db, label, seed, |run, clip| {
        let (first, ends) = entry_span(db, skel, &run, &clip, label)?;
        let (cost, last) = nearest_in_shape(db, skel, ends, anchor, ground.floor)?;
        // Long enough to blend into the anchor: earlier standing frames lead in.
        let first = first.min(last.saturating_sub(MIN_SEGMENT)).max(clip.start);
        let placed = Placed::aligned(db, skel, (first, last, last), anchor, ground.floor);
        let placed = if label == Action::Lie { placed.lying(db) } else { placed };
        let away = placed.placed_root(db, first, 0.0) - anchor.root;
        (last - first >= MIN_SEGMENT).then(|| {
            let (intrusion, placed) = placed.backed_off(db, skel, ground, away);
            (cost + intrusion, placed)
        })
    })
}

/// The clip out of `held` (the anchor pose of `action`) back to standing: per run of the held label
/// followed by standing, the frame among its last [`HOLD_SEARCH`] (from where it settles) nearest `held`,
/// up to the first standing frame after it; placed so that it starts on `held`.
pub fn exit(
    db: &MatchingDb,
    skel: &Skeleton,
    held: &Pose,
    action: StepAction,
    ground: &Ground<'_>,
    seed: u64,
) -> Option<Placed> {
    let label = held_label(action)?;
    best_run(db, label, seed, |run, clip| {
        let last = (run.end..clip.end).find(|&t| db.labels[t] == Action::Stand)?;
        let last = (last + SEARCH_EVERY).min(clip.end - 1);
        let from = bottom(db, skel, &run, label).max(run.end.saturating_sub(HOLD_SEARCH)).min(run.end - 1);
        let (cost, first) = nearest_in_shape(db, skel, from..run.end, held, ground.floor)?;
        let placed = Placed::aligned(db, skel, (first, last, first), held, ground.floor);
        let placed = if label == Action::Lie { placed.lying(db) } else { placed };
        let away = placed.placed_root(db, last, 0.0) - held.root;
        let (intrusion, placed) = placed.backed_off(db, skel, ground, away);
        Some((cost + intrusion, placed))
    })
}

/// Over every run of `label` (and the range of its clip), the placed segment `candidate` finds, one of
/// the cheapest picked by `seed`.
fn best_run(
    db: &MatchingDb,
    label: Action,
    seed: u64,
    candidate: impl Fn(std::ops::Range<usize>, std::ops::Range<usize>) -> Option<(f32, Placed)>,
) -> Option<Placed> {
    let options = runs(db, label).into_iter().filter_map(|run| {
        let clip = db.clip_of(run.start).range();
        candidate(run, clip)
    });
    pick(options.collect(), seed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::judge::motion_figures;
    use crate::motion::{feet, ik};

    fn db() -> MatchingDb {
        let path = crate::nn::models_dir().join(super::super::networks::MATCHING_FILE);
        MatchingDb::load(Skeleton::canonical(), &path).expect("models/ holds the matching database")
    }

    /// Walks `route` from a rest pose at its start, feet locked as the program does.
    fn walked(db: &MatchingDb, route: &[Vec3], style: Option<&str>) -> (Vec<Pose>, bool) {
        let skel = Skeleton::canonical();
        let mut start = Pose::rest(skel);
        start.root = Vec3::new(route[0].x, start.root.y, route[0].z);
        let loco = Locomotion::new(db, style);
        let mut w = Walker::new(db, skel, &loco, &start, &start, 0.0).unwrap();
        let (Played { mut poses, contacts, .. }, arrived) = w.walk(route, None);
        let tracks = feet::on_floor(skel, &poses, 0.0).with_clip_contacts(contacts);
        ik::lock_feet(skel, &mut poses, &tracks, 3, ik::Knees::Facing);
        (poses, arrived)
    }

    #[test]
    fn the_walker_steps_along_a_turning_route_like_the_real_clips() {
        let db = db();
        let route = [Vec3::ZERO, Vec3::new(0.0, 0.0, 4.0), Vec3::new(3.0, 0.0, 4.0)];
        // One style, as a program plays it (mixing styles mid-walk is what slides).
        let (poses, arrived) = walked(&db, &route, Some("normal"));
        assert!(arrived, "stops at the end of the route");
        let end = poses.last().unwrap().root;
        assert!(Vec3::new(end.x - 3.0, 0.0, end.z - 4.0).length() < 0.3, "ends at the route's end: {end}");
        let mut s = 0.0;
        let mut worst = 0.0f32;
        for p in &poses {
            s = path::project(&route, p.root, s);
            let (on, _) = path::at_length(&route, s);
            worst = worst.max(Vec3::new(on.x - p.root.x, 0.0, on.z - p.root.z).length());
        }
        assert!(worst < 0.35, "stays near the route: {worst}");
        let f = motion_figures(Skeleton::canonical(), &poses, 0.0);
        // Real val walks: 1.55-2.31 steps/s, median slide 0.04 cm/frame, joint jumps up to 0.24 m.
        assert!((1.4..2.5).contains(&f.cadence), "{f:?}");
        assert!(f.alternation > 0.8, "{f:?}");
        assert!(f.median_slide_cm < 0.2, "{f:?}");
        assert!(f.max_joint_jump < 0.3, "{f:?}");
        assert_eq!(f.bind_pose_frames, 0);
    }

    #[test]
    fn the_committed_database_is_the_one_its_card_describes() {
        use sha2::Digest;
        let dir = crate::nn::models_dir();
        let bytes = std::fs::read(dir.join("matching.bin")).unwrap();
        let card: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("matching.json")).unwrap()).unwrap();
        assert_eq!(card["sha256"].as_str().unwrap(), format!("{:x}", sha2::Sha256::digest(&bytes)));
        let db = db();
        assert_eq!(card["frames"].as_u64().unwrap() as usize, db.len());
        assert!(
            card["licence"].to_string().contains("CC BY-NC 4.0")
                && card["licence"].to_string().contains("CC BY-SA 3.0")
        );
        // Every held action has clips into it and out of it; the walking styles are all there.
        for label in [Action::Sit, Action::Lie, Action::Squat, Action::Reach] {
            assert!(!runs(&db, label).is_empty(), "{label:?}");
        }
        assert_eq!(db.styles().len(), 7, "{:?}", db.styles());
        assert!(db.clips.iter().all(|c| !c.name.is_empty()));
    }

    #[test]
    fn every_seated_frame_of_the_database_has_a_foot_on_the_floor() {
        let db = db();
        let model = BodyModel::canonical();
        let (mut worst, mut at) = (0.0f32, 0);
        // The judge's rule for a sit (a foot point within FOOT_DOWN of the floor), on every clip's seated frames.
        for f in (0..db.len()).filter(|&f| db.labels[f] == Action::Sit) {
            let lowest = model.lowest_point(&db.pose(f), &[BodyPart::LeftFoot, BodyPart::RightFoot]);
            if lowest > worst {
                (worst, at) = (lowest, f);
            }
        }
        let name = &db.clip_of(at).name;
        assert!(worst < crate::eval::judge::FOOT_DOWN, "{name} frame {at}: the lowest foot point {worst:.3} m up");
    }

    #[test]
    fn a_style_walks_on_its_own_clips_and_an_unknown_one_on_any() {
        let db = db();
        let skel = Skeleton::canonical();
        let start = Pose::rest(skel);
        for style in db.styles() {
            let loco = Locomotion::new(&db, Some(&style));
            assert!(Walker::new(&db, skel, &loco, &start, &start, 0.0).is_some());
            assert!(loco.candidates.frames().all(|f| db.clip_of(f).style.as_deref() == Some(style.as_str())));
        }
        let any = Locomotion::new(&db, Some("no such style"));
        assert!(any.candidates.len() > 1000);
    }

    /// `sdf` at `floor` with every floor point walkable.
    fn open_ground(sdf: &SdfGrid, floor: f32) -> Ground<'_> {
        Ground { sdf, through: &|_, _| false, walkable: &|_| true, floor }
    }

    /// A scene with nothing near the body.
    fn open() -> SdfGrid {
        crate::motion::derive::Support { min: Vec3::splat(50.0), max: Vec3::splat(50.1) }.sdf()
    }

    #[test]
    fn a_lie_down_sits_on_the_side_of_the_anchor_where_its_legs_are_free() {
        let db = db();
        let skel = Skeleton::canonical();
        // Lie-downs turn either way as they lie back (sit-downs all stand where the seat's front is).
        let anchor = db.pose(runs(&db, Action::Lie).remove(0).start);
        let first_choice =
            entry(&db, skel, &anchor, StepAction::Lie, &open_ground(&open(), 0.0), 3).expect("an entry clip");
        // A low block where that entry stood before it went down.
        let (start, _) = first_choice.start(&db, 0.0);
        let block = crate::motion::derive::Support {
            min: start - Vec3::new(0.3, 0.0, 0.3),
            max: start + Vec3::new(0.3, 0.3, 0.3),
        }
        .sdf();
        let before = first_choice.intrusion(&db, skel, &open_ground(&block, 0.0));
        assert!(before > 0.5, "the block is in the way ({before})");
        let chosen = entry(&db, skel, &anchor, StepAction::Lie, &open_ground(&block, 0.0), 3).expect("an entry clip");
        let after = chosen.intrusion(&db, skel, &open_ground(&block, 0.0));
        assert!(after < 0.2 * before, "{after} in the block against {before}");
    }

    #[test]
    fn a_lie_down_too_near_its_bed_to_walk_to_stands_further_back_and_still_lands_on_the_anchor() {
        let db = db();
        let skel = Skeleton::canonical();
        let (end, stood) = lie_downs(&db, skel)[0];
        let anchor = db.pose(end);
        let placed = Placed::aligned(&db, skel, (stood.min(end - MIN_SEGMENT), end, end), &anchor, 0.0);
        let (start, _) = placed.start(&db, 0.0);
        // The floor within 10 cm more than that of the anchor is the bed's and its clearance.
        let reach = flat(start - anchor.root).length() + 0.1;
        let walkable = |p: Vec3| flat(p - anchor.root).length() > reach;
        assert!(!walkable(start));
        let ground = Ground { sdf: &open(), through: &|_, _| false, walkable: &walkable, floor: 0.0 };
        let away = placed.placed_root(&db, placed.first, 0.0) - anchor.root;
        let (_, backed) = placed.backed_off(&db, skel, &ground, away);
        let (start, _) = backed.start(&db, 0.0);
        assert!(
            walkable(start),
            "starts {:.2} m from the anchor, within {reach:.2}",
            flat(start - anchor.root).length()
        );
        let played = backed.play(&db, skel, &Pose::rest(skel), &Pose::rest(skel), 0.0);
        let last = played.poses.last().expect("frames");
        assert!(
            flat(last.root - anchor.root).length() < 0.02,
            "ends {:.3} m off",
            flat(last.root - anchor.root).length()
        );
    }

    /// Frames of `poses` with a thigh or shin that `through` says passes through something.
    fn legs_through(poses: &[Pose], through: &dyn Fn(Vec3, Vec3) -> bool) -> usize {
        let skel = Skeleton::canonical();
        let through_in = |p: &&Pose| {
            let at = skel.joint_positions(p);
            LEG_BONES.iter().any(|&(a, b, _)| through(at[a as usize], at[b as usize]))
        };
        poses.iter().filter(through_in).count()
    }

    #[test]
    fn a_get_up_from_a_chair_pushed_in_at_a_table_steps_out_to_the_side() {
        let db = db();
        let skel = Skeleton::canonical();
        let run = runs(&db, Action::Sit).remove(0);
        let seated = db.pose(bottom(&db, skel, &run, Action::Sit));
        // Seated facing +Z, a table top 8 cm thick at 0.7 m over the knees.
        let mut held = seated.rotate_about_y(-seated.facing());
        held.root = seated.root;
        let j = skel.joint_positions(&held);
        let knees = (j[Joint::LeftLeg as usize] + j[Joint::RightLeg as usize]) * 0.5;
        let top = crate::motion::derive::Support {
            min: Vec3::new(knees.x - 0.6, 0.68, knees.z - 0.1),
            max: Vec3::new(knees.x + 0.6, 0.76, knees.z + 1.0),
        };
        let sdf = top.sdf();
        let through = |a: Vec3, b: Vec3| (1..20).any(|k| sdf.sample(a.lerp(b, k as f32 / 20.0)) < -0.01);
        let walkable = |p: Vec3| sdf.sample(Vec3::new(p.x, 0.72, p.z)) > 0.1;
        let ground = Ground { sdf: &sdf, through: &through, walkable: &walkable, floor: 0.0 };
        for seed in 0..3 {
            let placed = exit(&db, skel, &held, StepAction::Sit, &ground, seed).expect("an exit clip");
            let played = placed.play(&db, skel, &held, &held, 0.0);
            // Stood up in place, the thighs went up through the table top's edge.
            let frames = legs_through(&played.poses, &through);
            assert!(frames <= 3, "seed {seed}: {frames} frames with a leg through the table");
            let first = &played.poses[0];
            assert!(flat(first.root - held.root).length() < 0.02, "seed {seed}: starts from the seat");
        }
    }

    /// The first lie-down's lying pose, turned to lie along +Z where it lies.
    fn lying_along_z(db: &MatchingDb) -> Pose {
        let skel = Skeleton::canonical();
        let lying = db.pose(lie_downs(db, skel)[0].0);
        let j = skel.joint_positions(&lying);
        let along = flat(j[Joint::Head as usize] - lying.root);
        let mut turned = lying.rotate_about_y(-along.x.atan2(along.z));
        turned.root = lying.root;
        turned
    }

    #[test]
    fn a_lie_down_into_the_middle_of_a_wide_bed_sits_on_its_edge_with_the_lower_legs_over_it() {
        let db = db();
        let (skel, model) = (Skeleton::canonical(), BodyModel::canonical());
        // In the middle of a bed 1.6 m wide: a mattress 16 cm thick over an open frame, as the
        // Quaternius beds are.
        let anchor = lying_along_z(&db);
        let top = model.lowest_point(&anchor, &[BodyPart::Pelvis, BodyPart::Back]) - 0.01;
        let mattress = crate::motion::derive::Support {
            min: Vec3::new(anchor.root.x - 0.8, top - 0.16, anchor.root.z - 1.2),
            max: Vec3::new(anchor.root.x + 0.8, top, anchor.root.z + 1.2),
        };
        let sdf = mattress.sdf();
        let through = |a: Vec3, b: Vec3| (1..10).any(|k| sdf.sample(a.lerp(b, k as f32 / 10.0)) < -0.02);
        let walkable = |p: Vec3| sdf.sample(Vec3::new(p.x, top, p.z)) > 0.2;
        let ground = Ground { sdf: &sdf, through: &through, walkable: &walkable, floor: 0.0 };
        for seed in 0..3 {
            let placed = entry(&db, skel, &anchor, StepAction::Lie, &ground, seed).expect("an entry clip");
            let (start, _) = placed.start(&db, 0.0);
            let mut shown = Pose::rest(skel);
            shown.root = Vec3::new(start.x, shown.root.y, start.z);
            let played = placed.play(&db, skel, &shown, &shown, 0.0);
            // Sat 0.8 m in from the edge, the lower legs hung down through the mattress.
            let through_frames = legs_through(&played.poses, &through);
            assert!(through_frames <= 3, "seed {seed}: {through_frames} frames with a leg through the mattress");
            let last = played.poses.last().expect("frames");
            assert!(flat(last.root - anchor.root).length() < 0.02, "seed {seed}: ends on the anchor");
        }
    }

    /// A get-up from a bed 14 cm higher than the derived clips' surface: lifted onto it, the sitting
    /// body's feet are put back down on the floor, which drops its knees. Placed without that drop,
    /// the body sat 0.3 m in from the edge and its thighs sloped down into the mattress's side (the
    /// default scene's bed, 10-20 frames a get-up).
    #[test]
    fn a_get_up_from_a_bed_higher_than_the_clips_keeps_the_thighs_out_of_its_side() {
        let db = db();
        let (skel, model) = (Skeleton::canonical(), BodyModel::canonical());
        let mut held = lying_along_z(&db);
        held.root.y += 0.14;
        let top = model.lowest_point(&held, &[BodyPart::Pelvis, BodyPart::Back]) - 0.01;
        let bed = crate::motion::derive::Support {
            min: Vec3::new(held.root.x - 0.75, 0.0, held.root.z - 1.1),
            max: Vec3::new(held.root.x + 0.75, top, held.root.z + 1.1),
        };
        let sdf = bed.sdf();
        let through = |a: Vec3, b: Vec3| (1..20).any(|k| sdf.sample(a.lerp(b, k as f32 / 20.0)) < -0.01);
        let walkable = |p: Vec3| sdf.sample(Vec3::new(p.x, top, p.z)) > 0.2;
        let ground = Ground { sdf: &sdf, through: &through, walkable: &walkable, floor: 0.0 };
        let counts: Vec<usize> = (0..6)
            .map(|seed| {
                let placed = exit(&db, skel, &held, StepAction::Lie, &ground, seed).expect("an exit clip");
                legs_through(&placed.play(&db, skel, &held, &held, 0.0).poses, &through)
            })
            .collect();
        assert!(counts.iter().all(|&n| n <= 2), "frames with a leg in the bed's side per seed: {counts:?}");
    }

    fn default_analysis() -> &'static SceneAnalysis {
        static A: std::sync::OnceLock<SceneAnalysis> = std::sync::OnceLock::new();
        A.get_or_init(|| {
            let scene = std::sync::Arc::new(crate::scene::procedural::default_scene());
            crate::scene::analyse(scene, Default::default(), |_| {}, || false).unwrap()
        })
    }

    #[test]
    fn a_sit_holds_its_clips_seated_pose_on_the_seat() {
        let db = db();
        let model = BodyModel::canonical();
        let analysis = default_analysis();
        let run = runs(&db, Action::Sit).remove(0);
        let mut arrived = db.pose(run.start + 10);
        // Over the default scene's sofa seat, 6 cm too high; the anchor leaning back with a leg out.
        let sofa = analysis.objects.iter().position(|o| o.name == "sofa_1").unwrap();
        let seat = analysis.objects[sofa]
            .surfaces
            .iter()
            .find(|s| s.kind == crate::scene::affordance::SurfaceKind::Seat)
            .unwrap();
        let pelvis = model.skeleton.joint_positions(&arrived)[Joint::Hips as usize];
        arrived.root += Vec3::new(seat.center.x - pelvis.x, 0.0, seat.center.z - pelvis.z);
        arrived.root.y += seat.height + 0.06 - lowest(model, &arrived, BodyPart::Pelvis);
        let mut anchor = arrived.clone();
        anchor.rotations[Joint::LowerBack as usize] = Quat::from_rotation_x(-0.5);
        anchor.rotations[Joint::LeftLeg as usize] = Quat::IDENTITY;
        let held = held_pose(model, analysis, &[sofa], &anchor, &arrived, StepAction::Sit);
        // The buttocks on the seat (the legs' IK moves the pelvis points the thighs weigh a little),
        // the feet on the floor, the rest of the body as the clip has it.
        let gap = lowest(model, &held, BodyPart::Pelvis) - seat.height;
        assert!((gap - SEAT_GAP).abs() < 4e-3, "the buttocks {gap} over the seat");
        for foot in [BodyPart::LeftFoot, BodyPart::RightFoot] {
            let up = lowest(model, &held, foot) - analysis.floor.height;
            assert!((up - SOLE_CLEARANCE).abs() < 2e-3, "{foot:?} {up} over the floor");
        }
        let legs =
            [Joint::LeftUpLeg, Joint::LeftLeg, Joint::LeftFoot, Joint::RightUpLeg, Joint::RightLeg, Joint::RightFoot];
        for (j, (a, b)) in held.rotations.iter().zip(&arrived.rotations).enumerate() {
            assert!(legs.iter().any(|l| *l as usize == j) || a.angle_between(*b) < 1e-4, "joint {j}");
        }
        // A reach keeps the anchor (its hand is what was placed); a lie keeps it with the clip's arms.
        assert_eq!(held_pose(model, analysis, &[], &anchor, &arrived, StepAction::Reach).rotations, anchor.rotations);
        let lying = held_pose(model, analysis, &[], &anchor, &arrived, StepAction::Lie);
        assert_eq!(lying.rotations[Joint::LeftLeg as usize], anchor.rotations[Joint::LeftLeg as usize]);
        assert_eq!(lying.rotations[Joint::LeftArm as usize], arrived.rotations[Joint::LeftArm as usize]);
    }

    #[test]
    fn entries_end_on_the_anchor_and_exits_start_on_it() {
        let db = db();
        let skel = Skeleton::canonical();
        // A seated pose: the last frame of the database's first sit entry, placed somewhere else.
        for (action, label) in [(StepAction::Sit, Action::Sit), (StepAction::Lie, Action::Lie)] {
            let run = runs(&db, label).remove(0);
            let mut anchor = db.pose(run.start).rotate_about_y(1.0);
            anchor.root += Vec3::new(2.0, 0.1, -1.0);
            let floor = 0.0;
            let e = entry(&db, skel, &anchor, action, &open_ground(&open(), floor), 3).expect("an entry clip");
            let (start, yaw) = e.start(&db, floor);
            let mut shown = db.pose(e.first).with_heading(yaw);
            shown.root = Vec3::new(start.x, shown.root.y, start.z);
            let Played { poses, labels, .. } = e.play(&db, skel, &shown, &shown, floor);
            let last = poses.last().unwrap();
            // Arriving facing the other way, the body turns on the spot first instead of spinning.
            let away = shown.rotate_about_y(3.0);
            let away = Pose { root: shown.root, ..away };
            let turning = e.play(&db, skel, &away, &away, floor).poses;
            assert!(turning.len() > poses.len() || (e.last - e.first) as f32 * MAX_TURN >= 3.0);
            let fastest = std::iter::once(&away)
                .chain(&turning)
                .collect::<Vec<_>>()
                .windows(2)
                .map(|w| wrap(w[1].facing() - w[0].facing()).abs())
                .fold(0.0f32, f32::max);
            assert!(fastest < 0.2, "{action:?}: turns {fastest} rad in a frame");
            assert!(
                last.root.distance(anchor.root) < 0.15,
                "{action:?}: ends {} from the anchor",
                last.root.distance(anchor.root)
            );
            assert!(labels.contains(&label));
            let x = exit(&db, skel, &anchor, action, &open_ground(&open(), floor), 3).expect("an exit clip");
            let Played { poses, labels, .. } = x.play(&db, skel, &anchor, &anchor, floor);
            assert!(poses[0].root.distance(anchor.root) < 0.1, "{action:?}: the exit starts on the anchor");
            assert_eq!(labels.last(), Some(&Action::Stand), "{action:?}: and ends standing");
        }
    }

    #[test]
    fn lifting_an_entry_onto_a_higher_surface_leaves_the_planted_feet_on_the_floor() {
        let db = db();
        let skel = Skeleton::canonical();
        let rest = skel.rest_positions();
        for (action, label) in [(StepAction::Sit, Action::Sit), (StepAction::Lie, Action::Lie)] {
            let run = runs(&db, label).remove(0);
            let mut anchor = db.pose(run.start);
            anchor.root.y += 0.1;
            let e = entry(&db, skel, &anchor, action, &open_ground(&open(), 0.0), 3).expect("an entry clip");
            let (start, yaw) = e.start(&db, 0.0);
            let mut shown = db.pose(e.first).with_heading(yaw);
            shown.root = Vec3::new(start.x, shown.root.y, start.z);
            let poses = e.play(&db, skel, &shown, &shown, 0.0).poses;
            let (end, own) = (poses.last().unwrap().root.y, db.root[e.last].y);
            assert!(
                (end - anchor.root.y).abs() < 0.01,
                "{action:?}: ends at the anchor's height ({end} vs {})",
                anchor.root.y
            );
            assert!(end > own + 0.05, "{action:?}: the body is lifted ({end} over the clip's {own})");
            // `play` gives the frames after the first (after a turn on the spot, if any).
            let played_from = poses.len() - (e.last - e.first);
            let mut checked = 0;
            for (k, i) in (e.first + 1..=e.last).enumerate() {
                let window = i.saturating_sub(FOOT_CONTACT_WINDOW).max(e.first)..=(i + FOOT_CONTACT_WINDOW).min(e.last);
                let clip = skel.joint_positions(&db.pose(i));
                let played = skel.joint_positions(&poses[played_from + k]);
                for (side, ankle) in [(0, Joint::LeftFoot), (1, Joint::RightFoot)] {
                    let down = clip[ankle as usize].y - rest[ankle as usize].y < FOOT_DOWN;
                    if down && window.clone().all(|w| db.contacts[w][side]) {
                        let (got, want) = (played[ankle as usize].y, clip[ankle as usize].y);
                        assert!(
                            (got - want).abs() < 0.02,
                            "{action:?} frame {k}: a planted ankle at {got}, the clip's at {want}"
                        );
                        checked += 1;
                    }
                }
            }
            assert!(checked >= 5, "{action:?}: {checked} planted ankle frames");
        }
    }
}
