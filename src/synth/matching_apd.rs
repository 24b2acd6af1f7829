//! The matching bases' diversity for one input (issue 15's per-piece APD: "10 samples of the same
//! anchors and path"), as [`motion::piece_apd`] measures the network base's.

use super::networks::{Networks, PIECE_FRAMES};
use super::program::{MotionBase, ProgramResult};
use super::{matching, motion, path_refiner, synthesizer};
use crate::body::BodyModel;
use crate::nn::NnError;
use crate::scene::SceneAnalysis;

/// The walking style of the samples.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum SampleStyle {
    /// The one the take played: only the networks' latents vary (issue 15's per-piece APD).
    Played,
    /// One drawn per sample, as a take with another seed draws one for a program that asks for
    /// any style: the generator's whole diversity, the style's gait and pace with it.
    Drawn,
}

/// The APD of [`motion::PIECE_APD_SAMPLES`] walks of [`PIECE_FRAMES`] frames from the program's
/// first frame along its first planned route, each with its own latents from `seed` for what `base`
/// samples: the route refined by the Path Refiner, the upper body styled by the Motion Synthesizer,
/// and the walking style where `style` is [`SampleStyle::Drawn`]. With nothing sampled (the planned
/// route as matched, in the style played) every walk is the same: one is walked (and the APD of one
/// is 0). `None` without a route.
pub fn piece_apd(
    networks: &Networks,
    model: &BodyModel,
    analysis: &SceneAnalysis,
    result: &ProgramResult,
    base: MotionBase,
    style: SampleStyle,
    seed: u64,
) -> Result<Option<f32>, NnError> {
    let (Some(route), Some(start)) = (result.planned.first(), result.raw.first()) else { return Ok(None) };
    let db = networks.matching_for(&model.skeleton);
    let played = matching::Locomotion::new(&db, result.style.as_deref());
    let floor = analysis.floor.height;
    let sampled = base.refines_paths() || base.synthesizes() || style == SampleStyle::Drawn;
    let count = if sampled { motion::PIECE_APD_SAMPLES } else { 1 };
    let mut samples = Vec::with_capacity(count);
    for k in 0..count as u64 {
        let seed = seed.wrapping_add(k + 1);
        let drawn = (style == SampleStyle::Drawn)
            .then(|| matching::Locomotion::new(&db, matching::any_style(&db, seed ^ 0x5717).as_deref()));
        let loco = drawn.as_ref().unwrap_or(&played);
        let walked = if base.refines_paths() {
            path_refiner::refine(networks, &analysis.walkable, route, seed)?
        } else {
            route.clone()
        };
        let Some(mut walker) = matching::Walker::new(&db, &model.skeleton, loco, start, start, floor) else {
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
