//! The Motion Synthesizer over the matching base (supplement 1.2's Motion Synthesizer, as a residual
//! CVAE): the walk that matching played is cut into [`PIECE_FRAMES`]-frame chunks, and each chunk's
//! upper body (spine, neck, head, arms) gets a residual sampled from the network's latent: how far
//! this walker swings the arms, how the torso and head carry themselves. The legs and the root stay
//! the clip's, so the steps and the planted feet do too.
//!
//! The residual is zero at each chunk's first and last frame (a sine basis), so the chunks meet where
//! the base does. It was learnt on steady walking: over the frames of a start or a stop it fades out
//! (the share of walking frames around each frame weighs it).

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

/// `residual` (one frame's [`UPPER_DIMS`] values) added with weight `w` to `pose`'s upper body.
fn apply(pose: &mut Pose, residual: &[f32], w: f32) {
    for (k, net) in UPPER_JOINTS.enumerate() {
        let j = NET_JOINTS[net];
        let mut r = rot6d::from_quat(pose.rotations[j]);
        for (v, d) in r.iter_mut().zip(&residual[k * 6..k * 6 + 6]) {
            *v += w * d;
        }
        pose.rotations[j] = rot6d::to_quat(&r);
    }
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
        for (t, r) in residual.chunks(UPPER_DIMS).enumerate() {
            let f = c * PIECE_FRAMES + t;
            apply(&mut walk[f], r, weights[f]);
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
