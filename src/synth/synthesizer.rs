//! The Motion Synthesizer over the matching base (supplement 1.2's Motion Synthesizer, as a residual
//! CVAE): the walk that matching played is cut into [`PIECE_FRAMES`]-frame chunks, and each chunk's
//! upper body (spine, neck, head, arms) gets a residual sampled from the network's latent: how far
//! this walker swings the arms, how the torso and head carry themselves. The legs and the root stay
//! the clip's, so the steps and the planted feet do too.
//!
//! The residual is zero at each chunk's first and last frame (a sine basis), so the chunks meet where
//! the base does. It was learnt on steady walking: over the frames of a start or a stop it fades out
//! (the share of walking frames around each frame weighs it). Where a chunk's residual would turn an
//! upper joint faster than the base ever does there, and than [`MAX_STEP`], that joint's residual is
//! scaled down over the chunk ([`limited`]).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::networks::{self, Networks, PIECE_FRAMES};
use crate::body::{NET_JOINTS, Pose, rot6d};
use crate::motion::clip::Action;
use crate::nn::NnError;

/// The network joints the residual moves (LowerBack .. RightHand, `NET_JOINTS` indices).
pub const UPPER_JOINTS: std::ops::Range<usize> = 11..25;
/// Values of one frame's residual: 6D per upper joint.
pub const UPPER_DIMS: usize = (UPPER_JOINTS.end - UPPER_JOINTS.start) * 6;
/// Frames either side over which the share of walking frames sets the residual's weight.
const RAMP: usize = 10;

/// Per frame of `labels`, the share of walking frames within [`RAMP`] of it.
fn walking_weights(labels: &[Action]) -> Vec<f32> {
    (0..labels.len())
        .map(|t| {
            let (a, b) = (t.saturating_sub(RAMP), (t + RAMP + 1).min(labels.len()));
            labels[a..b].iter().filter(|l| **l == Action::Walk).count() as f32 / (b - a) as f32
        })
        .collect()
}

/// Fastest an upper joint turns in a frame with its residual (rad, 10 degrees: a real walk's forearm
/// turns faster in 0.6 % of the database's frames) where the base itself turns it slower. A 6D
/// residual added to a turning base can swing the joint faster than either (the default scene's
/// walk to the desk: the forearm 24 degrees a frame, the fingertips 0.29 m).
const MAX_STEP: f32 = 0.175;

/// Bisection steps of a residual's scale in [`limited`].
const SCALE_STEPS: usize = 6;

/// An upper joint's rotation: `base` with the 6D `residual` (its 6 values) added at weight `w`.
fn styled(base: glam::Quat, residual: &[f32], w: f32) -> glam::Quat {
    let mut r = rot6d::from_quat(base);
    for (v, d) in r.iter_mut().zip(residual) {
        *v += w * d;
    }
    rot6d::to_quat(&r)
}

/// The scale (0..1) of upper joint `k`'s residual over one chunk (`poses`, with `residuals` and
/// `weights` per frame, after `before`) at which the joint turns no faster in a frame than
/// [`MAX_STEP`] or the base's own fastest: 1 where the full residual does not. Per chunk, so the
/// residual stays zero where the chunks meet.
fn limited(k: usize, before: &Pose, poses: &[Pose], residuals: &[&[f32]], weights: &[f32]) -> f32 {
    let j = NET_JOINTS[UPPER_JOINTS.start + k];
    let turned = |a: glam::Quat, b: glam::Quat| a.angle_between(b);
    let bases: Vec<glam::Quat> = std::iter::once(before).chain(poses).map(|p| p.rotations[j]).collect();
    let allowed = bases.windows(2).map(|w| turned(w[0], w[1])).fold(MAX_STEP, f32::max);
    let fastest = |scale: f32| {
        let mut last = bases[0];
        let mut most = 0.0f32;
        for ((&b, r), &w) in bases[1..].iter().zip(residuals).zip(weights) {
            let q = styled(b, &r[k * 6..k * 6 + 6], w * scale);
            most = most.max(turned(last, q));
            last = q;
        }
        most
    };
    if fastest(1.0) <= allowed {
        return 1.0;
    }
    let (mut lo, mut hi) = (0.0f32, 1.0f32);
    for _ in 0..SCALE_STEPS {
        let mid = 0.5 * (lo + hi);
        if fastest(mid) <= allowed { lo = mid } else { hi = mid }
    }
    lo
}

/// The upper body of `walk` (frames after `before`, the pose shown before them, labelled `labels`)
/// styled chunk by chunk with latents drawn from `seed`. A last chunk shorter than
/// [`PIECE_FRAMES`] (the end of a stop, mostly) keeps the base.
pub fn stylise(
    networks: &Networks,
    before: &Pose,
    walk: &mut [Pose],
    labels: &[Action],
    seed: u64,
) -> Result<(), NnError> {
    let chunks = walk.len() / PIECE_FRAMES;
    let weights = walking_weights(labels);
    // Chunks that walk at all (a stand turning on the spot is left as it is).
    let todo: Vec<usize> =
        (0..chunks).filter(|&c| weights[c * PIECE_FRAMES..(c + 1) * PIECE_FRAMES].iter().any(|w| *w > 0.0)).collect();
    if todo.is_empty() {
        return Ok(());
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let zs: Vec<_> = (0..chunks).map(|_| networks::latent(&mut rng)).collect();
    let inputs: Vec<(&Pose, &[Pose])> = todo
        .iter()
        .map(|&c| {
            let origin = if c == 0 { before } else { &walk[c * PIECE_FRAMES - 1] };
            (origin, &walk[c * PIECE_FRAMES..(c + 1) * PIECE_FRAMES])
        })
        .collect();
    let picked: Vec<_> = todo.iter().map(|&c| zs[c]).collect();
    let residuals = networks.synthesize(&inputs, &picked)?;
    for (&c, residual) in todo.iter().zip(&residuals) {
        let frames = c * PIECE_FRAMES..(c + 1) * PIECE_FRAMES;
        let per_frame: Vec<&[f32]> = residual.chunks(UPPER_DIMS).collect();
        let w = &weights[frames.clone()];
        let origin = if c == 0 { before.clone() } else { walk[c * PIECE_FRAMES - 1].clone() };
        let scales: Vec<f32> =
            (0..UPPER_JOINTS.len()).map(|k| limited(k, &origin, &walk[frames.clone()], &per_frame, w)).collect();
        for (t, r) in per_frame.iter().enumerate() {
            let pose = &mut walk[frames.start + t];
            for (k, &scale) in scales.iter().enumerate() {
                let j = NET_JOINTS[UPPER_JOINTS.start + k];
                pose.rotations[j] = styled(pose.rotations[j], &r[k * 6..k * 6 + 6], w[t] * scale);
            }
        }
    }
    Ok(())
}

/// How far (m, mean over frames and upper joints) the styled upper body of `a` is from `b`'s.
#[cfg(test)]
fn upper_distance(skel: &crate::body::Skeleton, a: &[Pose], b: &[Pose]) -> f32 {
    let mut sum = 0.0;
    for (p, q) in a.iter().zip(b) {
        let (jp, jq) = (skel.joint_positions(p), skel.joint_positions(q));
        sum += UPPER_JOINTS.map(|k| jp[NET_JOINTS[k]].distance(jq[NET_JOINTS[k]])).sum::<f32>();
    }
    sum / (a.len() * UPPER_JOINTS.len()).max(1) as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::Skeleton;

    fn networks() -> Networks {
        Networks::load(crate::nn::Backend::Builtin).expect("models/ loads")
    }

    /// Three chunks of a real walk from the database, with its labels.
    fn walk(nets: &Networks) -> (Pose, Vec<Pose>, Vec<Action>) {
        let db = nets.matching();
        let clip = db
            .clips
            .iter()
            .find(|c| c.content.starts_with("walk") && c.frames > 3 * PIECE_FRAMES + 1 && c.derived.is_none())
            .expect("a long walking clip");
        let poses: Vec<Pose> = clip.range().map(|f| db.pose(f)).collect();
        let n = 3 * PIECE_FRAMES;
        (poses[0].clone(), poses[1..=n].to_vec(), vec![Action::Walk; n])
    }

    #[test]
    fn the_residual_moves_the_upper_body_only_and_meets_the_base_at_chunk_ends() {
        let nets = networks();
        let (before, base, labels) = walk(&nets);
        let mut a = base.clone();
        stylise(&nets, &before, &mut a, &labels, 1).unwrap();
        let skel = Skeleton::canonical();
        assert!(upper_distance(skel, &a, &base) > 0.002, "the styled walk is the base");
        for (p, q) in a.iter().zip(&base) {
            assert_eq!(p.root, q.root);
            for k in (0..UPPER_JOINTS.start).map(|k| NET_JOINTS[k]) {
                assert_eq!(p.rotations[k], q.rotations[k], "joint {k} (below the spine) moved");
            }
        }
        // Each chunk's last frame is where the next one starts: there the residual is zero.
        for c in 1..=3 {
            let f = c * PIECE_FRAMES - 1;
            assert!(upper_distance(skel, &a[f..=f], &base[f..=f]) < 1e-3, "chunk {c} ends off the base");
        }
    }

    #[test]
    fn the_same_seed_styles_the_same_and_two_seeds_differ() {
        let nets = networks();
        let (before, base, labels) = walk(&nets);
        let styled = |seed| {
            let mut w = base.clone();
            stylise(&nets, &before, &mut w, &labels, seed).unwrap();
            w
        };
        let (a, b) = (styled(1), styled(2));
        assert_eq!(a, styled(1));
        assert!(upper_distance(Skeleton::canonical(), &a, &b) > 0.002, "two latents, one style");
    }

    /// Over many latents, no upper joint turns faster in a frame than the base does in its chunk or
    /// [`MAX_STEP`]: the residual adds a carriage, not a flick.
    #[test]
    fn the_residual_never_turns_a_joint_faster_than_the_base_or_the_limit() {
        let nets = networks();
        let (before, base, labels) = walk(&nets);
        for seed in 0..8 {
            let mut a = base.clone();
            stylise(&nets, &before, &mut a, &labels, seed).unwrap();
            for c in 0..base.len() / PIECE_FRAMES {
                let frames = c * PIECE_FRAMES..(c + 1) * PIECE_FRAMES;
                for net in UPPER_JOINTS {
                    let j = NET_JOINTS[net];
                    let turns = |poses: &[Pose], origin: &Pose| {
                        let q: Vec<_> =
                            std::iter::once(origin).chain(&poses[frames.clone()]).map(|p| p.rotations[j]).collect();
                        q.windows(2).map(|w| w[0].angle_between(w[1])).fold(0.0f32, f32::max)
                    };
                    let origin = |poses: &[Pose]| if c == 0 { before.clone() } else { poses[frames.start - 1].clone() };
                    let allowed = turns(&base, &origin(&base)).max(MAX_STEP);
                    let styled = turns(&a, &origin(&a));
                    assert!(styled <= allowed + 1e-3, "seed {seed} chunk {c} joint {j}: {styled} rad a frame");
                }
            }
        }
    }

    #[test]
    fn standing_frames_keep_the_base() {
        let nets = networks();
        let (before, base, _) = walk(&nets);
        let labels = vec![Action::Stand; base.len()];
        let mut a = base.clone();
        stylise(&nets, &before, &mut a, &labels, 1).unwrap();
        assert_eq!(a, base);
    }
}
