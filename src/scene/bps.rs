//! `bps`: the basis point set feature of Prokudin et al. (ICCV 2019), as the paper uses it for scenes.
//!
//! A fixed set of basis points is drawn uniformly inside the unit ball. For a query centre `c`, the
//! local cube `c ± BPS_CUBE_HALF_EXTENT` (a 2 m cube) is scaled by `1 / BPS_SCALE` so its corners
//! touch the unit sphere; basis point `b` therefore stands for the world point `c + b * BPS_SCALE`,
//! and its feature is the distance from there to the nearest surface in the same normalised units,
//! `|sdf(c + b * BPS_SCALE)| / BPS_SCALE`, with the SDF sampled by exactly the `sdf_sample` rule.
//!
//! The basis and the CPU twin live here, beside the SDF; `gpu::kernels::bps` dispatches the same sums.

use glam::Vec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::scene::SdfGrid;

/// Half the edge of the local cube around each centre, in metres.
pub const BPS_CUBE_HALF_EXTENT: f32 = 1.0;

/// sqrt(3) to f32 precision (`f32::consts::SQRT_3` is not stable yet).
const SQRT_3: f32 = 1.732_050_8;

/// Metres per normalised unit: the cube's half diagonal, `BPS_CUBE_HALF_EXTENT * sqrt(3)`.
pub const BPS_SCALE: f32 = BPS_CUBE_HALF_EXTENT * SQRT_3;

/// Basis points uniformly distributed inside the unit ball, reproducible from a seed.
#[derive(Clone, Debug, PartialEq)]
pub struct BasisPoints {
    seed: u64,
    points: Vec<Vec3>,
}

impl BasisPoints {
    /// `count` points drawn with `ChaCha8Rng::seed_from_u64(seed)` by rejection from the cube
    /// `[-1, 1]^3`: exactly uniform in volume, and portable (no transcendental functions).
    pub fn new(seed: u64, count: usize) -> BasisPoints {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut points = Vec::with_capacity(count);
        while points.len() < count {
            let p = Vec3::new(rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0));
            if p.length_squared() <= 1.0 {
                points.push(p);
            }
        }
        BasisPoints { seed, points }
    }

    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// In the unit ball, in normalised units.
    pub fn points(&self) -> &[Vec3] {
        &self.points
    }

    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

/// Features of one set of centres (the Neural Mapper's scene contexts of the map cells, made from their
/// BPS features), kept with the scene's analysis: they depend on the scene alone (no seed), so a take
/// reuses what the warm-up after loading, or an earlier take, computed.
#[derive(Default)]
pub struct FeatureCache(std::sync::Mutex<Option<KeptFeatures>>);

/// Centres and their features, centre-major.
type KeptFeatures = (Vec<Vec3>, std::sync::Arc<[f32]>);

impl FeatureCache {
    /// The features of exactly these centres, when they are kept.
    pub fn get(&self, centres: &[Vec3]) -> Option<std::sync::Arc<[f32]>> {
        let kept = self.0.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        kept.as_ref().filter(|(c, _)| c.as_slice() == centres).map(|(_, f)| f.clone())
    }

    pub fn put(&self, centres: Vec<Vec3>, features: std::sync::Arc<[f32]>) {
        *self.0.lock().unwrap_or_else(std::sync::PoisonError::into_inner) = Some((centres, features));
    }
}

/// The world point basis point `b` stands for around `centre`.
pub fn world_point(centre: Vec3, b: Vec3) -> Vec3 {
    centre + b * BPS_SCALE
}

/// CPU twin of `gpu::kernels::bps::gpu`: features centre-major, `centres.len() * basis.len()` values, parallel over centres.
pub fn cpu(grid: &SdfGrid, basis: &BasisPoints, centres: &[Vec3]) -> Vec<f32> {
    crate::par::map(centres, |&c| {
        basis.points.iter().map(|&b| grid.sample(world_point(c, b)).abs() / BPS_SCALE).collect::<Vec<_>>()
    })
    .concat()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kept_features_answer_only_their_own_centres() {
        let cache = FeatureCache::default();
        let centres = vec![Vec3::ZERO, Vec3::X];
        assert!(cache.get(&centres).is_none());
        cache.put(centres.clone(), vec![1.0, 2.0].into());
        assert_eq!(cache.get(&centres).as_deref(), Some(&[1.0, 2.0][..]));
        // Another walkable grid (a correction, an avoided region changing the cells) is not served stale.
        assert!(cache.get(&[Vec3::ZERO]).is_none());
        assert!(cache.get(&[Vec3::ZERO, Vec3::Y]).is_none());
    }
}
