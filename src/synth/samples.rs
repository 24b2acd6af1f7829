//! The networks on their own, outside a program: pose samples of the pose CVAE for one action, and a
//! motion sample of the transformer CVAE between two anchors along the straight line it was trained
//! on. The app shows both; seeded, so the same seed gives the same samples.

use glam::Vec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::motion::{piece, piece_path};
use super::networks::{self, Networks};
use crate::body::Pose;
use crate::motion::clip::Action;
use crate::nn::NnError;

/// `count` poses for `action` (heading-free, root over the origin at its sampled height).
pub fn poses(networks: &Networks, action: Action, count: usize, seed: u64) -> Result<Vec<Pose>, NnError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let zs: Vec<_> = (0..count).map(|_| networks::latent(&mut rng)).collect();
    networks.sample_poses(action, &zs)
}

/// Two anchors on a floor at height `floor`: a walking pose at `from` facing `heading`, and a pose
/// of `end_action` `distance` metres ahead, turned by `turn` radians from the line.
pub fn anchors(
    networks: &Networks,
    from: Vec3,
    heading: f32,
    distance: f32,
    turn: f32,
    end_action: Action,
    seed: u64,
) -> Result<(Pose, Pose), NnError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let place = |mut p: Pose, at: Vec3, h: f32| {
        p = p.with_heading(h);
        p.root = Vec3::new(at.x, p.root.y + from.y, at.z);
        p
    };
    let start = networks.sample_poses(Action::Walk, &[networks::latent(&mut rng)])?.remove(0);
    let end = networks.sample_poses(end_action, &[networks::latent(&mut rng)])?.remove(0);
    let ahead = from + Vec3::new(heading.sin(), 0.0, heading.cos()) * distance;
    Ok((place(start, from, heading), place(end, ahead, heading + turn)))
}

/// The motion decoder's frames from `start` to `end` along the straight line between their roots,
/// turning to `end`'s heading over the last third (as a program's last piece does); `start` first.
pub fn motion_between(
    networks: &Networks,
    start: &Pose,
    end: &Pose,
    floor: f32,
    seed: u64,
) -> Result<Vec<Pose>, NnError> {
    let on_floor = |p: &Pose| Vec3::new(p.root.x, floor, p.root.z);
    let route = [on_floor(start), on_floor(end)];
    let length = route[0].distance(route[1]);
    let frames = piece(networks, start, end, &piece_path(&route, 0.0, length, Some(end.heading())), seed)?;
    Ok(std::iter::once(start.clone()).chain(frames).collect())
}

#[cfg(test)]
mod tests {
    use glam::Vec3Swizzles;

    use super::*;
    use crate::nn::Backend;
    use crate::synth::networks::PIECE_FRAMES;

    #[test]
    fn seeded_samples_repeat_and_differ_across_seeds() {
        let n = Networks::load(Backend::Builtin).expect("models/ holds the trained networks");
        let a = poses(&n, Action::Sit, 4, 3).unwrap();
        assert_eq!(a.len(), 4);
        assert_eq!(a, poses(&n, Action::Sit, 4, 3).unwrap());
        assert_ne!(a, poses(&n, Action::Sit, 4, 4).unwrap());

        let (start, end) = anchors(&n, Vec3::ZERO, 0.5, 2.0, 0.3, Action::Stand, 1).unwrap();
        assert!((start.root.xz().distance(end.root.xz()) - 2.0).abs() < 1e-4);
        let m = motion_between(&n, &start, &end, 0.0, 1).unwrap();
        assert_eq!(m.len(), PIECE_FRAMES + 1);
        assert!(m.iter().all(|p| p.root.is_finite()));
        let arrival = m.last().unwrap().root.xz().distance(end.root.xz());
        assert!(arrival < 0.5, "the sample ends {arrival} m from its end anchor");
        assert_eq!(m, motion_between(&n, &start, &end, 0.0, 1).unwrap());
        assert_ne!(m, motion_between(&n, &start, &end, 0.0, 2).unwrap());
    }
}
