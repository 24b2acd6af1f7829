//! The numbers training and inference must agree on, in one place.
//!
//! The Rust side imports these constants; the Python side (`training/scenewalk_training/contract.py`)
//! reads `training/scenewalk_training/contract.json`, which [`json`] writes and a test holds equal to
//! this module. The model cards repeat the shapes, and `nn` checks them against the files at load.

use serde_json::json;

/// Latent size of every CVAE decoder.
pub const LATENT: usize = 32;
/// Frames the motion decoder makes after its start anchor (a piece is this many frames plus one).
pub const PIECE_FRAMES: usize = 60;
/// Seed of the BPS basis: the dataset's Mapper features and the app's neural map use the same points.
pub const BPS_SEED: u64 = 0;
/// Basis points of the BPS feature (the paper's 10^4).
pub const BPS_COUNT: usize = 10_000;
/// Scene context points per Place Refiner sample, and their horizontal radius (metres).
pub const CONTEXT_POINTS: usize = 2048;
pub const CONTEXT_RADIUS: f32 = 1.5;
/// Pose feature: 25 network joints x 6D rotation, then the root height.
pub const POSE_DIM: usize = 151;
/// Motion frame feature: 25 x 6D rotation, then the root position.
pub const MOTION_FRAME_DIM: usize = 153;
/// Anchor candidates: floor cell size (metres) and headings per cell.
pub const CANDIDATE_CELL: f32 = 0.2;
pub const HEADINGS: usize = 8;
/// Direction bins of the Neural Mapper's output.
pub const MAPPER_BINS: usize = 16;

/// An f32 as the f64 of its shortest decimal form (0.2, not 0.200000003).
fn decimal(x: f32) -> f64 {
    x.to_string().parse().unwrap_or(f64::from(x))
}

/// The contract as the Python side reads it.
pub fn json() -> serde_json::Value {
    json!({
        "latent": LATENT,
        "piece_frames": PIECE_FRAMES,
        "bps_seed": BPS_SEED,
        "bps_count": BPS_COUNT,
        "context_points": CONTEXT_POINTS,
        "context_radius": decimal(CONTEXT_RADIUS),
        "pose_dim": POSE_DIM,
        "motion_frame_dim": MOTION_FRAME_DIM,
        "candidate_cell": decimal(CANDIDATE_CELL),
        "headings": HEADINGS,
        "mapper_bins": MAPPER_BINS,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The file the trainers read says what this module says. To update it after a change here:
    /// `SCENEWALK_WRITE_CONTRACT=1 cargo test --lib contract`.
    #[test]
    fn training_reads_the_same_contract() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/training/scenewalk_training/contract.json");
        let want = serde_json::to_string_pretty(&json()).unwrap() + "\n";
        if std::env::var_os("SCENEWALK_WRITE_CONTRACT").is_some() {
            std::fs::write(path, &want).unwrap();
        }
        let have = std::fs::read_to_string(path).unwrap_or_default();
        assert_eq!(have, want, "{path} differs from src/contract.rs");
    }

    #[test]
    fn dims_follow_the_network_joints() {
        assert_eq!(POSE_DIM, crate::body::NET_JOINTS.len() * 6 + 1);
        assert_eq!(MOTION_FRAME_DIM, crate::body::NET_JOINTS.len() * 6 + 3);
    }
}
