//! Several characters in one scene, none walking through another: re-planning, then waiting.
//!
//! Characters are planned one after the other. Each finished motion is a moving obstacle in time for
//! the ones after it: if a new motion comes within [`CLEARANCE`] of an earlier character at the same
//! frame, the walkable cells around the earlier character's positions during the conflict are marked
//! to avoid and the program is planned again (up to [`REPLANS`] times); if it still conflicts, the
//! character waits where it stands for a second more per try before starting.

use glam::Vec3;

use crate::body::Pose;
use crate::scene::WalkableGrid;

/// Closest two roots may come at the same frame (two body radii plus a margin), metres.
pub const CLEARANCE: f32 = 0.55;
pub const REPLANS: usize = 2;
pub const WAIT_FRAMES: usize = 30;
pub const MAX_WAITS: usize = 4;

/// Where an earlier motion is at `frame` (it holds its last pose after its end).
fn at(motion: &[Pose], frame: usize) -> Option<Vec3> {
    motion.get(frame.min(motion.len().checked_sub(1)?)).map(|p| p.root)
}

/// First frames where `motion` comes within [`CLEARANCE`] of any of `others`, with the other's
/// position then.
pub fn conflicts(motion: &[Pose], others: &[Vec<Pose>]) -> Vec<(usize, Vec3)> {
    let mut out = Vec::new();
    for (t, p) in motion.iter().enumerate() {
        for o in others {
            if let Some(q) = at(o, t) {
                let d = Vec3::new(p.root.x - q.x, 0.0, p.root.z - q.z).length();
                if d < CLEARANCE {
                    out.push((t, q));
                }
            }
        }
    }
    out
}

/// `avoid` extended by the cells within [`CLEARANCE`] of each conflict position.
pub fn avoid_around(grid: &WalkableGrid, avoid: &[bool], positions: &[Vec3]) -> Vec<bool> {
    let mut out = if avoid.is_empty() { vec![false; grid.walkable.len()] } else { avoid.to_vec() };
    for j in 0..grid.depth {
        for i in 0..grid.width {
            let c = grid.cell_center(i, j);
            if positions.iter().any(|p| Vec3::new(c.x - p.x, 0.0, c.z - p.z).length() < CLEARANCE) {
                out[grid.index(i, j)] = true;
            }
        }
    }
    out
}

/// `motion` delayed by `frames`: the first pose held before it starts.
pub fn delayed(motion: &[Pose], frames: usize) -> Vec<Pose> {
    let Some(first) = motion.first() else { return Vec::new() };
    std::iter::repeat_n(first.clone(), frames).chain(motion.iter().cloned()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walker(from: Vec3, to: Vec3, frames: usize) -> Vec<Pose> {
        (0..frames)
            .map(|t| Pose {
                root: from.lerp(to, t as f32 / (frames - 1) as f32),
                rotations: vec![glam::Quat::IDENTITY; 31],
            })
            .collect()
    }

    #[test]
    fn crossing_walkers_conflict_and_waiting_resolves_it() {
        let a = walker(Vec3::new(-2.0, 0.9, 0.0), Vec3::new(2.0, 0.9, 0.0), 61);
        let b = walker(Vec3::new(0.0, 0.9, -2.0), Vec3::new(0.0, 0.9, 2.0), 61);
        let c = conflicts(&b, std::slice::from_ref(&a));
        assert!(!c.is_empty() && c.iter().all(|(t, _)| (25..=35).contains(t)), "{c:?}");
        // After a wait the first walker is long past the crossing.
        assert!(conflicts(&delayed(&b, 40), std::slice::from_ref(&a)).is_empty());
        let parallel = walker(Vec3::new(-2.0, 0.9, 1.0), Vec3::new(2.0, 0.9, 1.0), 61);
        assert!(conflicts(&parallel, &[a]).is_empty());
    }
}
