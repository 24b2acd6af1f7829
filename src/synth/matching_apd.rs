//! The matching bases' diversity for one input (issue 15's per-piece APD: "10 samples of the same
//! anchors and path"), as [`motion::piece_apd`] measures the network base's.

use super::networks::{Networks, PIECE_FRAMES};
use super::program::{MotionBase, ProgramResult};
use super::{matching, motion, path_refiner, synthesizer};
use crate::body::BodyModel;
use crate::nn::NnError;
use crate::scene::SceneAnalysis;

/// The APD of [`motion::PIECE_APD_SAMPLES`] walks of [`PIECE_FRAMES`] frames from the program's
/// first frame along its first planned route, each with its own latents from `seed` for what `base`
/// samples: the route refined by the Path Refiner, the upper body styled by the Motion Synthesizer.
/// Along the planned route as matched every walk is the same: one is walked (and the APD of one is
/// 0). `None` without a route.
pub fn piece_apd(
    networks: &Networks,
    model: &BodyModel,
    analysis: &SceneAnalysis,
    result: &ProgramResult,
    base: MotionBase,
    seed: u64,
) -> Result<Option<f32>, NnError> {
    let (Some(route), Some(start)) = (result.planned.first(), result.raw.first()) else { return Ok(None) };
    let db = networks.matching_for(&model.skeleton);
    let loco = matching::Locomotion::new(&db, result.style.as_deref());
    let floor = analysis.floor.height;
    let sampled = base.refines_paths() || base.synthesizes();
    let count = if sampled { motion::PIECE_APD_SAMPLES } else { 1 };
    let mut samples = Vec::with_capacity(count);
    for k in 0..count as u64 {
        let seed = seed.wrapping_add(k + 1);
        let walked = if base.refines_paths() {
            path_refiner::refine(networks, &analysis.walkable, route, seed)?
        } else {
            route.clone()
        };
        let Some(mut walker) = matching::Walker::new(&db, &model.skeleton, &loco, start, start, floor) else {
            return Ok(None);
        };
        let mut walk = walker.walk(&walked, None).0;
        walk.poses.truncate(PIECE_FRAMES);
        walk.labels.truncate(PIECE_FRAMES);
        if base.synthesizes() {
            synthesizer::stylise(networks, start, &mut walk.poses, &walk.labels, seed ^ 6)?;
        }
        let mut poses = walk.poses;
        let last = poses.last().cloned().unwrap_or_else(|| start.clone());
        poses.resize(PIECE_FRAMES, last);
        samples.push(poses);
    }
    Ok(Some(motion::samples_apd(&model.skeleton, &samples)))
}
