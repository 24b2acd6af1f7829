//! The matching features of a frame, in the body's own frame (root on the floor, facing +Z):
//!
//! | dims | what | weight |
//! |---|---|---|
//! | 0..6 | root position on the floor at +10, +20, +30 frames | 1.0 |
//! | 6..12 | facing direction at those horizons | 1.5 |
//! | 12..18 | left and right ankle positions | 0.75 |
//! | 18..24 | left and right ankle velocities | 1.0 |
//! | 24..27 | hip (root) velocity | 1.0 |
//!
//! Each group is divided by its mean standard deviation over the database, then weighted, so that
//! one group does not drown the others by its units (Holden et al. 2020, section 3). The facing
//! weight is the highest because a body that faces the wrong way is the error a person sees first.

use glam::{Quat, Vec3};

use super::MatchingDb;
use crate::body::{Joint, Pose, Skeleton};
use crate::motion::clip::FPS;

/// Horizons of the trajectory features (frames at 30 fps: a third, two thirds and one second).
pub const HORIZONS: [usize; 3] = [10, 20, 30];
pub const FEATURE_DIM: usize = 27;

/// The dimensions of the ankle positions.
pub const ANKLE_POSITIONS: std::ops::Range<usize> = 12..18;

const GROUPS: [(usize, usize, f32); 5] = [(0, 6, 1.0), (6, 12, 1.5), (12, 18, 0.75), (18, 24, 1.0), (24, 27, 1.0)];

/// Where the body will be at each horizon: root on the floor (y ignored) and facing.
pub type Future = [(Vec3, f32); 3];

fn ankles(skel: &Skeleton, pose: &Pose) -> [Vec3; 2] {
    let j = skel.joint_positions(pose);
    [j[Joint::LeftFoot as usize], j[Joint::RightFoot as usize]]
}

/// Per frame of `db`, the left and right ankle in its clip's world.
pub fn ankle_track(skel: &Skeleton, db: &MatchingDb) -> Vec<[Vec3; 2]> {
    crate::par::map(&(0..db.len()).collect::<Vec<_>>(), |&t| ankles(skel, &db.pose(t)))
}

/// The raw (unnormalised) features of `cur` after `prev` (one frame earlier), heading for `future`.
pub fn raw(skel: &Skeleton, prev: &Pose, cur: &Pose, future: &Future) -> [f32; FEATURE_DIM] {
    raw_from_ankles(cur, prev.root, cur.facing(), ankles(skel, prev), ankles(skel, cur), future)
}

fn raw_from_ankles(
    cur: &Pose,
    prev_root: Vec3,
    facing: f32,
    prev_ankles: [Vec3; 2],
    cur_ankles: [Vec3; 2],
    future: &Future,
) -> [f32; FEATURE_DIM] {
    let to_local = Quat::from_rotation_y(-facing);
    let ground = Vec3::new(cur.root.x, 0.0, cur.root.z);
    let mut f = [0.0; FEATURE_DIM];
    for (k, (at, yaw)) in future.iter().enumerate() {
        let d = to_local * Vec3::new(at.x - ground.x, 0.0, at.z - ground.z);
        f[2 * k] = d.x;
        f[2 * k + 1] = d.z;
        let dir = to_local * Vec3::new(yaw.sin(), 0.0, yaw.cos());
        f[6 + 2 * k] = dir.x;
        f[6 + 2 * k + 1] = dir.z;
    }
    for side in 0..2 {
        let p = to_local * (cur_ankles[side] - ground);
        let v = to_local * (cur_ankles[side] - prev_ankles[side]) * FPS;
        f[12 + 3 * side..15 + 3 * side].copy_from_slice(&p.to_array());
        f[18 + 3 * side..21 + 3 * side].copy_from_slice(&v.to_array());
    }
    let hip = to_local * (cur.root - prev_root) * FPS;
    f[24..27].copy_from_slice(&hip.to_array());
    f
}

/// The normalised features of every database frame, and the normalisation.
#[derive(Clone, Debug, Default)]
pub struct Table {
    rows: Vec<f32>,
    mean: Vec<f32>,
    /// Per dimension: weight / group standard deviation.
    scale: Vec<f32>,
}

impl Table {
    /// The table of `db`, whose per-frame ankle positions are `ankle_track` ([`ankle_track`]).
    pub fn build(db: &MatchingDb, ankle_track: &[[Vec3; 2]]) -> Table {
        let n = db.len();
        let mut raw_rows = Vec::with_capacity(n * FEATURE_DIM);
        for clip in &db.clips {
            let r = clip.range();
            for t in r.clone() {
                let prev = if t > r.start { t - 1 } else { (t + 1).min(r.end - 1) };
                let future: Future = HORIZONS.map(|h| {
                    let u = (t + h).min(r.end - 1);
                    (db.root[u], db.facing[u])
                });
                let cur = Pose { root: db.root[t], rotations: Vec::new() };
                let mut f =
                    raw_from_ankles(&cur, db.root[prev], db.facing[t], ankle_track[prev], ankle_track[t], &future);
                if t == r.start {
                    // The first frame has no past: its velocities are the second frame's, mirrored.
                    for v in &mut f[18..27] {
                        *v = -*v;
                    }
                }
                raw_rows.extend_from_slice(&f);
            }
        }
        let mut mean = vec![0.0f32; FEATURE_DIM];
        for row in raw_rows.chunks_exact(FEATURE_DIM) {
            for (m, x) in mean.iter_mut().zip(row) {
                *m += x / n.max(1) as f32;
            }
        }
        let mut var = [0.0f32; FEATURE_DIM];
        for row in raw_rows.chunks_exact(FEATURE_DIM) {
            for ((v, x), m) in var.iter_mut().zip(row).zip(&mean) {
                *v += (x - m) * (x - m) / n.max(1) as f32;
            }
        }
        let mut scale = vec![1.0f32; FEATURE_DIM];
        for (a, b, w) in GROUPS {
            let sd = var[a..b].iter().map(|v| v.sqrt()).sum::<f32>() / (b - a) as f32;
            scale[a..b].fill(w / sd.max(1e-4));
        }
        let mut table = Table { rows: raw_rows, mean, scale };
        for t in 0..n {
            let row: [f32; FEATURE_DIM] =
                table.rows[t * FEATURE_DIM..(t + 1) * FEATURE_DIM].try_into().unwrap_or([0.0; FEATURE_DIM]);
            let normalised = table.normalise(&row);
            table.rows[t * FEATURE_DIM..(t + 1) * FEATURE_DIM].copy_from_slice(&normalised);
        }
        table
    }

    pub fn row(&self, frame: usize) -> &[f32] {
        &self.rows[frame * FEATURE_DIM..(frame + 1) * FEATURE_DIM]
    }

    /// The normalisation for the same motion `k` times the size: every group but the facing
    /// directions is a length, so the raw features of a scaled body normalise to the same rows.
    pub fn scaled(&self, k: f32) -> Table {
        let mut t = self.clone();
        for d in (0..FEATURE_DIM).filter(|d| !(6..12).contains(d)) {
            t.mean[d] *= k;
            t.scale[d] /= k;
        }
        t
    }

    pub fn normalise(&self, raw: &[f32; FEATURE_DIM]) -> [f32; FEATURE_DIM] {
        std::array::from_fn(|i| (raw[i] - self.mean[i]) * self.scale[i])
    }
}
