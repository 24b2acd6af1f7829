//! The neural map (main paper 3.3): per floor cell the Neural Mapper's distribution over moving
//! directions, from the BPS feature of the 2 m cube around the cell. A latent per map: another
//! latent, another map, other paths. A* pays less for stepping the way people move there.

use glam::{Vec2, Vec3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::context::Context;
use super::networks;
use crate::contract::{BPS_COUNT, BPS_SEED};
use crate::nn::NnError;
use crate::scene::bps::BasisPoints;
use crate::scene::{SceneAnalysis, WalkableGrid};

/// Stage: the neural map of the scene for the latent drawn from `seed` (one latent per map): the
/// Mapper's scene context of every map cell ([`cell_contexts`], kept from before Go), then its
/// direction distribution per cell.
pub async fn neural_map(ctx: &Context<'_>, seed: u64) -> Result<NeuralMap, NnError> {
    let (count, contexts) = cell_contexts(ctx).await?;
    crate::par::yield_now().await;
    let z = networks::latent(&mut ChaCha8Rng::seed_from_u64(seed));
    let distributions = ctx.networks.directions(&contexts, count, &z)?;
    Ok(NeuralMap::new(ctx.analysis, &distributions))
}

/// The Mapper's scene context of every map cell (the encoding of the BPS feature of the 2 m cube
/// around it), in one batch, and how many cells. It depends on the scene alone, so it is kept with
/// the analysis: the app computes it once after loading a scene (before Go), and every map of every
/// take is sampled from it by the small decoder.
pub async fn cell_contexts(ctx: &Context<'_>) -> Result<(usize, std::sync::Arc<[f32]>), NnError> {
    let (_, _, _, cells) = cells(&ctx.analysis.walkable);
    let centres = bps_centres(&cells);
    if let Some(kept) = ctx.analysis.map_contexts.get(&centres) {
        return Ok((centres.len(), kept));
    }
    let basis = BasisPoints::new(BPS_SEED, BPS_COUNT);
    let prepared = ctx.compute.prepare_basis(&basis).await;
    let mut contexts = Vec::new();
    // In chunks, yielding between them: on the web the twin shares the page's one thread.
    for chunk in centres.chunks(FEATURE_CHUNK) {
        let features = ctx.compute.bps(&ctx.sdf, &prepared, chunk).await;
        crate::par::yield_now().await;
        contexts.extend(ctx.networks.mapper_contexts(&features, chunk.len())?);
        crate::par::yield_now().await;
    }
    let contexts: std::sync::Arc<[f32]> = contexts.into();
    let count = centres.len();
    ctx.analysis.map_contexts.put(centres, contexts.clone());
    Ok((count, contexts))
}

/// Map cells whose BPS features are computed between two yields (about 0.1 s of the twin in wasm).
const FEATURE_CHUNK: usize = 128;

/// Map cells are coarser than the walkable grid: the BPS cube is 2 m wide, so 0.2 m loses nothing.
pub const MAP_CELL: f32 = 0.2;
/// How much an unlikely direction costs on top of the distance (1 + STRENGTH at probability 0).
pub const STRENGTH: f32 = 1.5;

#[derive(Clone, Debug)]
pub struct NeuralMap {
    pub origin: Vec2,
    pub cell: f32,
    pub width: usize,
    pub depth: usize,
    pub bins: usize,
    /// `width * depth * bins` probabilities; empty cells (no walkable floor) hold zeros.
    pub probs: Vec<f32>,
    pub valid: Vec<bool>,
}

/// Map cell centres over the walkable area: a map cell is used when any walkable cell falls in it.
/// Returns (width, depth, origin, [(cell index, centre on the floor)]).
pub fn cells(grid: &WalkableGrid) -> (usize, usize, Vec2, Vec<(usize, Vec3)>) {
    let step = (MAP_CELL / grid.cell).round().max(1.0) as usize;
    let width = grid.width.div_ceil(step);
    let depth = grid.depth.div_ceil(step);
    let origin = grid.origin + Vec2::splat(grid.cell * (step as f32 - 1.0) * 0.5);
    let mut out = Vec::new();
    for j in 0..depth {
        for i in 0..width {
            let any = (0..step).any(|b| {
                (0..step).any(|a| {
                    let (x, z) = (i * step + a, j * step + b);
                    x < grid.width && z < grid.depth && grid.walkable[grid.index(x, z)]
                })
            });
            if any {
                let c = origin + Vec2::new(i as f32, j as f32) * grid.cell * step as f32;
                out.push((i + width * j, Vec3::new(c.x, grid.floor_height, c.y)));
            }
        }
    }
    (width, depth, origin, out)
}

/// The BPS query centres of [`cells`]: 1 m above the floor (the cube spans floor to 2 m).
pub fn bps_centres(cells: &[(usize, Vec3)]) -> Vec<Vec3> {
    cells.iter().map(|(_, c)| *c + Vec3::Y * crate::scene::bps::BPS_CUBE_HALF_EXTENT).collect()
}

impl NeuralMap {
    /// Assembles a map from per-cell distributions (same order as `cells`).
    pub fn new(analysis: &SceneAnalysis, distributions: &[Vec<f32>]) -> NeuralMap {
        let (width, depth, origin, cells) = cells(&analysis.walkable);
        let bins = distributions.first().map_or(1, |d| d.len().max(1));
        let mut probs = vec![0.0; width * depth * bins];
        let mut valid = vec![false; width * depth];
        for ((k, _), d) in cells.iter().zip(distributions) {
            let total: f32 = d.iter().sum::<f32>().max(1e-9);
            for (b, p) in d.iter().enumerate().take(bins) {
                probs[k * bins + b] = p / total;
            }
            valid[*k] = true;
        }
        NeuralMap {
            origin,
            cell: analysis.walkable.cell * (MAP_CELL / analysis.walkable.cell).round().max(1.0),
            width,
            depth,
            bins,
            probs,
            valid,
        }
    }

    fn cell_of(&self, p: Vec3) -> Option<usize> {
        let f = (Vec2::new(p.x, p.z) - self.origin) / self.cell + Vec2::splat(0.5);
        let (i, j) = (f.x.floor(), f.y.floor());
        (i >= 0.0 && j >= 0.0 && (i as usize) < self.width && (j as usize) < self.depth)
            .then(|| i as usize + self.width * j as usize)
    }

    /// The direction bin of a unit floor direction (x, z): direction01 = (atan2(x, z) + pi) / (2 pi).
    pub fn bin(&self, dir: Vec2) -> usize {
        let d01 = (dir.x.atan2(dir.y) + std::f32::consts::PI) / std::f32::consts::TAU;
        ((d01 * self.bins as f32).floor() as usize).min(self.bins - 1)
    }

    /// Probability of moving along `dir` at `p`, relative to the cell's most likely direction (0..1);
    /// 1 where the map has no cell.
    pub fn likelihood(&self, p: Vec3, dir: Vec2) -> f32 {
        let Some(k) = self.cell_of(p).filter(|&k| self.valid[k]) else { return 1.0 };
        let row = &self.probs[k * self.bins..(k + 1) * self.bins];
        let max = row.iter().copied().fold(0.0, f32::max).max(1e-9);
        // Spread over the two nearest bins so the 8 grid directions see a smooth map.
        let d01 = (dir.x.atan2(dir.y) + std::f32::consts::PI) / std::f32::consts::TAU * self.bins as f32 - 0.5;
        let (lo, w) = (d01.floor(), d01 - d01.floor());
        let at = |b: f32| row[(b as i64).rem_euclid(self.bins as i64) as usize];
        ((1.0 - w) * at(lo) + w * at(lo + 1.0)) / max
    }

    /// A* step cost multiplier at `p` towards `dir`: 1 for the most likely direction.
    pub fn cost(&self, p: Vec3, dir: Vec2) -> f32 {
        1.0 + STRENGTH * (1.0 - self.likelihood(p, dir))
    }

    /// The most likely direction per valid cell (for the heat-map overlay): (centre, direction, peak).
    pub fn arrows(&self, floor: f32) -> Vec<(Vec3, Vec2, f32)> {
        let mut out = Vec::new();
        for k in 0..self.width * self.depth {
            if !self.valid[k] {
                continue;
            }
            let row = &self.probs[k * self.bins..(k + 1) * self.bins];
            let (b, p) = row.iter().enumerate().fold((0, 0.0), |m, (i, &v)| if v > m.1 { (i, v) } else { m });
            let a = (b as f32 + 0.5) / self.bins as f32 * std::f32::consts::TAU - std::f32::consts::PI;
            let c = self.origin + Vec2::new((k % self.width) as f32, (k / self.width) as f32) * self.cell;
            out.push((Vec3::new(c.x, floor, c.y), Vec2::new(a.sin(), a.cos()), p));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(bins: usize, peak: usize) -> NeuralMap {
        let mut row = vec![0.01; bins];
        row[peak] = 1.0;
        NeuralMap { origin: Vec2::ZERO, cell: 0.2, width: 1, depth: 1, bins, probs: row, valid: vec![true] }
    }

    #[test]
    fn the_map_of_kept_contexts_is_the_map_of_fresh_ones() {
        use crate::body::BodyModel;
        use crate::gpu::Compute;
        use crate::synth::networks::Networks;
        let scene = std::sync::Arc::new(crate::scene::procedural::default_scene());
        let analyse = || crate::scene::analyse(scene.clone(), Default::default(), |_| {}, || false).unwrap();
        let (fresh, kept) = (analyse(), analyse());
        let networks = Networks::load(crate::nn::Backend::Builtin).expect("models/ holds the trained networks");
        let compute = Compute::cpu_only();
        let map = |analysis: &SceneAnalysis| {
            let ctx =
                pollster::block_on(Context::prepare(&scene, analysis, BodyModel::canonical(), &networks, &compute));
            pollster::block_on(neural_map(&ctx, 7)).unwrap()
        };
        let ctx = pollster::block_on(Context::prepare(&scene, &kept, BodyModel::canonical(), &networks, &compute));
        let (cells, _) = pollster::block_on(cell_contexts(&ctx)).unwrap();
        let centres = bps_centres(&super::cells(&kept.walkable).3);
        assert!(cells > 100 && kept.map_contexts.get(&centres).is_some(), "{cells} cells");
        assert_eq!(map(&kept).probs, map(&fresh).probs);
    }

    #[test]
    fn likely_directions_are_cheap_and_unlikely_ones_dear() {
        // Bin 8 of 16 is centred at direction01 = 8.5 / 16, the angle 2 pi 8.5 / 16 - pi from +Z.
        let m = map(16, 8);
        let a = std::f32::consts::TAU * 8.5 / 16.0 - std::f32::consts::PI;
        let centre = Vec2::new(a.sin(), a.cos());
        assert_eq!(m.bin(centre), 8);
        let along = m.cost(Vec3::ZERO, centre);
        let against = m.cost(Vec3::ZERO, -centre);
        assert!(along < 1.6 && against > 2.4, "{along} {against}");
        assert_eq!(m.cost(Vec3::new(5.0, 0.0, 5.0), Vec2::X), 1.0, "off the map costs the distance only");
    }
}
