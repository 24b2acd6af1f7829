//! The motion stage: a route cut into equal pieces of about [`PIECE_LENGTH`], an intermediate anchor
//! (a walking pose from the pose CVAE) at each cut, and [`PIECE_FRAMES`] frames per piece from the
//! transformer CVAE between consecutive anchors along the route.

use glam::Vec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::networks::{self, Networks, PIECE_FRAMES};
use super::path;
use super::steps::StepAction;
use crate::body::Pose;
use crate::motion::clip::Action;
use crate::nn::NnError;

/// Route length per 60-frame piece: about walking speed times two seconds.
pub const PIECE_LENGTH: f32 = 2.0;
/// Frames an anchor's pose is held once reached (sit, lie, ... for a second).
pub const HOLD_FRAMES: usize = 30;

/// Arc-length bounds of the pieces of `route`: as many as make pieces closest to [`PIECE_LENGTH`].
pub fn pieces(route: &[Vec3]) -> Vec<(f32, f32)> {
    let n = ((path::length(route) / PIECE_LENGTH).round() as usize).max(1);
    path::split(route, n)
}

/// The path samples of one piece: 60 positions at equal arc length with the tangent's heading; the
/// last piece turns to `end_heading` over its final third.
pub fn piece_path(route: &[Vec3], s0: f32, s1: f32, end_heading: Option<f32>) -> Vec<(Vec3, f32)> {
    (1..=PIECE_FRAMES)
        .map(|k| {
            let f = k as f32 / PIECE_FRAMES as f32;
            let (p, d) = path::at_length(route, s0 + (s1 - s0) * f);
            let mut o = d.x.atan2(d.z);
            if let Some(h) = end_heading {
                let w = ((f - 2.0 / 3.0) * 3.0).clamp(0.0, 1.0);
                let diff = (h - o + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI;
                o += diff * w;
            }
            (p, o)
        })
        .collect()
}

/// An intermediate anchor at arc length `s` of `route`: a walking pose sampled with `seed`, facing
/// along the route, standing on the floor at `floor`.
pub fn intermediate_anchor(
    networks: &Networks,
    route: &[Vec3],
    s: f32,
    floor: f32,
    seed: u64,
) -> Result<Pose, NnError> {
    let z = networks::latent(&mut ChaCha8Rng::seed_from_u64(seed));
    let p = networks.sample_poses(Action::Walk, &[z])?.remove(0);
    let (at, dir) = path::at_length(route, s);
    let mut p = p.with_heading(dir.x.atan2(dir.z));
    p.root = Vec3::new(at.x, p.root.y + floor, at.z);
    Ok(p)
}

/// The pose a program starts from: a standing pose of the pose CVAE (seeded by `seed`) where `at`
/// stands and facing as it faces, so no take starts in the bind pose.
pub fn standing_at(networks: &Networks, at: &Pose, floor: f32, seed: u64) -> Result<Pose, NnError> {
    let z = networks::latent(&mut ChaCha8Rng::seed_from_u64(seed));
    let mut p = networks.sample_poses(Action::Stand, &[z])?.remove(0).with_heading(at.heading());
    p.root = Vec3::new(at.root.x, p.root.y + floor, at.root.z);
    Ok(p)
}

/// Stage: one piece, [`PIECE_FRAMES`] frames after `start` that end at `end` along `samples`
/// ([`piece_path`]), with the latent drawn from `seed`.
pub fn piece(
    networks: &Networks,
    start: &Pose,
    end: &Pose,
    samples: &[(Vec3, f32)],
    seed: u64,
) -> Result<Vec<Pose>, NnError> {
    let z = networks::latent(&mut ChaCha8Rng::seed_from_u64(seed));
    networks.motion(start, end, samples, &z)
}

/// Latent samples of [`piece_apd`] (issue 15: "10 samples of the same anchors and path").
pub const PIECE_APD_SAMPLES: usize = 10;

/// The motion network's diversity for one input: the APD (m, [`crate::eval::metrics::apd`] over the
/// network joints) of [`PIECE_APD_SAMPLES`] pieces of the same start, end anchor and path, each with
/// its own latent drawn from `seed`. The input is the first piece of `result`'s first route: from the
/// program's first frame to the route's first intermediate anchor (or the step's anchor, when the
/// route is one piece long). `None` for a program without a route.
pub fn piece_apd(
    networks: &Networks,
    skel: &crate::body::Skeleton,
    result: &super::program::ProgramResult,
    floor: f32,
    seed: u64,
) -> Result<Option<f32>, NnError> {
    let (Some(route), Some(start), Some((_, anchor))) =
        (result.routes.first(), result.refined.first(), result.anchors().first())
    else {
        return Ok(None);
    };
    let Some(&(s0, s1)) = pieces(route).first() else { return Ok(None) };
    let last = (path::length(route) - s1).abs() < 1e-3;
    let end = if last { anchor.pose.clone() } else { intermediate_anchor(networks, route, s1, floor, seed)? };
    let samples = piece_path(route, s0, s1, last.then(|| anchor.pose.heading()));
    let samples = (0..PIECE_APD_SAMPLES as u64)
        .map(|k| piece(networks, start, &end, &samples, seed.wrapping_add(k + 1)))
        .collect::<Result<Vec<_>, NnError>>()?;
    Ok(Some(samples_apd(skel, &samples)))
}

/// The APD ([`crate::eval::metrics::apd`], over the network joints) of samples of one piece.
pub fn samples_apd(skel: &crate::body::Skeleton, samples: &[Vec<Pose>]) -> f32 {
    let tracks: Vec<Vec<Vec<Vec3>>> = samples
        .iter()
        .map(|poses| {
            poses
                .iter()
                .map(|p| {
                    let j = skel.joint_positions(p);
                    crate::body::NET_JOINTS.iter().map(|&k| j[k]).collect()
                })
                .collect()
        })
        .collect();
    crate::eval::metrics::apd(&tracks)
}

/// Frames over which a step's last piece blends into its anchor pose.
pub const LANDING_FRAMES: usize = 15;

/// `frames` (a step's last piece) eased into `anchor` over their last [`LANDING_FRAMES`]: the motion
/// network's last frame only approximates its end anchor, and the anchor is what was placed against
/// the scene (buttocks on the seat, feet down), so the held pose is the anchor itself.
pub fn land(frames: &mut [Pose], anchor: &Pose) {
    let n = frames.len();
    let k = LANDING_FRAMES.min(n);
    for (i, p) in frames[n - k..].iter_mut().enumerate() {
        let t = (i + 1) as f32 / k as f32;
        let w = t * t * (3.0 - 2.0 * t);
        p.root = p.root.lerp(anchor.root, w);
        for (q, a) in p.rotations.iter_mut().zip(&anchor.rotations) {
            *q = q.slerp(*a, w).normalize();
        }
    }
}

/// The label of a piece's arrival frames (its last third, when it ends at the step's anchor).
pub fn arrival_label(action: StepAction) -> Action {
    match action {
        StepAction::Sit => Action::StandToSit,
        StepAction::Lie => Action::StandToLie,
        StepAction::Stand | StepAction::WalkTo => Action::WalkToStand,
        StepAction::Squat => Action::Squat,
        StepAction::Reach => Action::Reach,
    }
}

/// Labels of a piece of `frames` frames: walking, then the arrival at the step when `last`.
pub fn piece_labels(frames: usize, last: bool, action: StepAction) -> impl Iterator<Item = Action> {
    (0..frames).map(move |f| if last && f * 3 >= frames * 2 { arrival_label(action) } else { Action::Walk })
}
