//! The paper's metrics, with the community's definitions (DESIGN.md, "Metrics").
//!
//! - Non-collision (PSI / PLACE): the scene SDF at every body vertex; 1 when none is negative, else the
//!   fraction of vertices with SDF > 0.
//! - Contact: 1 when any vertex is within [`CONTACT_TOLERANCE`] of a surface (SDF below it), else 0.
//! - APD (DLow): mean pairwise L2 distance between k samples of the same input, on joint positions,
//!   per frame, averaged.
//! - Anchor diversity: K-means (K = 20) on pose vectors; entropy of the cluster sizes (natural log, at
//!   most ln 20) and mean distance to the assigned centre.

use glam::Vec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// SDF below which a vertex counts as touching (metres): the SDF's own resolution at 5 cm voxels
/// blurs surfaces by about half a voxel.
pub const CONTACT_TOLERANCE: f32 = 0.02;

/// Non-collision score of one body from its vertices' SDF values.
pub fn non_collision(sdf_values: &[f32]) -> f32 {
    if sdf_values.is_empty() {
        return 1.0;
    }
    let outside = sdf_values.iter().filter(|&&d| d > 0.0).count();
    if outside == sdf_values.len() { 1.0 } else { outside as f32 / sdf_values.len() as f32 }
}

/// Contact score of one body: 1 when any vertex is within [`CONTACT_TOLERANCE`] of a surface.
pub fn contact(sdf_values: &[f32]) -> f32 {
    f32::from(sdf_values.iter().any(|&d| d < CONTACT_TOLERANCE))
}

/// APD over `samples[k][frame][joint]`: mean over frames of the mean pairwise distance between
/// samples, where the distance of two samples at a frame is the L2 norm over all their joints.
pub fn apd(samples: &[Vec<Vec<Vec3>>]) -> f32 {
    let k = samples.len();
    if k < 2 {
        return 0.0;
    }
    let frames = samples.iter().map(|s| s.len()).min().unwrap_or(0);
    if frames == 0 {
        return 0.0;
    }
    let mut total = 0.0;
    for t in 0..frames {
        let mut sum = 0.0;
        for a in 0..k {
            for b in a + 1..k {
                let sq: f32 = samples[a][t].iter().zip(&samples[b][t]).map(|(p, q)| p.distance_squared(*q)).sum();
                sum += sq.sqrt();
            }
        }
        total += sum / (k * (k - 1) / 2) as f32;
    }
    total / frames as f32
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Diversity {
    /// Entropy of the cluster sizes, natural log (at most ln k).
    pub entropy: f32,
    /// Mean distance of each vector to its cluster centre.
    pub mean_distance: f32,
    pub clusters: usize,
}

fn nearest(centres: &[Vec<f32>], v: &[f32]) -> (usize, f32) {
    centres
        .iter()
        .enumerate()
        .map(|(i, c)| (i, c.iter().zip(v).map(|(a, b)| (a - b) * (a - b)).sum::<f32>()))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((0, 0.0))
}

/// K-means (k-means++ seeding, Lloyd iterations until stable or 100) on `vectors`; `k` is capped at
/// the number of vectors.
pub fn diversity(vectors: &[Vec<f32>], k: usize, seed: u64) -> Diversity {
    let n = vectors.len();
    if n == 0 {
        return Diversity { entropy: 0.0, mean_distance: 0.0, clusters: 0 };
    }
    let k = k.min(n).max(1);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut centres = vec![vectors[rng.random_range(0..n)].clone()];
    while centres.len() < k {
        let d: Vec<f32> = vectors.iter().map(|v| nearest(&centres, v).1).collect();
        let total: f32 = d.iter().sum();
        let next = if total <= 0.0 {
            rng.random_range(0..n)
        } else {
            let mut r = rng.random::<f32>() * total;
            d.iter()
                .position(|&x| {
                    r -= x;
                    r <= 0.0
                })
                .unwrap_or(n - 1)
        };
        centres.push(vectors[next].clone());
    }
    let dim = vectors[0].len();
    let mut assign = vec![usize::MAX; n];
    for _ in 0..100 {
        let new: Vec<usize> = vectors.iter().map(|v| nearest(&centres, v).0).collect();
        if new == assign {
            break;
        }
        assign = new;
        for (c, centre) in centres.iter_mut().enumerate() {
            let members: Vec<&Vec<f32>> =
                vectors.iter().zip(&assign).filter(|(_, a)| **a == c).map(|(v, _)| v).collect();
            if members.is_empty() {
                continue;
            }
            *centre = (0..dim).map(|d| members.iter().map(|m| m[d]).sum::<f32>() / members.len() as f32).collect();
        }
    }
    let mut sizes = vec![0usize; k];
    let mut dist = 0.0;
    for v in vectors {
        let (c, d2) = nearest(&centres, v);
        sizes[c] += 1;
        dist += d2.sqrt();
    }
    let entropy = sizes.iter().filter(|&&s| s > 0).map(|&s| {
        let p = s as f32 / n as f32;
        -p * p.ln()
    });
    Diversity { entropy: entropy.sum(), mean_distance: dist / n as f32, clusters: k }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn collision_and_contact_follow_the_definitions() {
        assert_eq!(non_collision(&[0.1, 0.2, 0.3, 0.4]), 1.0);
        assert_eq!(non_collision(&[-0.1, 0.2, 0.3, 0.4]), 0.75);
        assert_eq!(contact(&[0.1, 0.5]), 0.0);
        assert_eq!(contact(&[0.01, 0.5]), 1.0);
        assert_eq!(contact(&[-0.3, 0.5]), 1.0);
    }

    #[test]
    fn apd_of_identical_samples_is_zero_and_of_shifted_ones_is_the_shift() {
        let a = vec![vec![Vec3::ZERO, Vec3::X]; 3];
        assert_eq!(apd(&[a.clone(), a.clone()]), 0.0);
        let b: Vec<Vec<Vec3>> = a.iter().map(|f| f.iter().map(|p| *p + Vec3::Y * 0.5).collect()).collect();
        // Two joints each 0.5 m apart: sqrt(0.25 + 0.25).
        assert!((apd(&[a, b]) - 0.5f32.sqrt()).abs() < 1e-6);
    }

    #[test]
    fn kmeans_entropy_is_maximal_for_evenly_spread_clusters() {
        let vectors: Vec<Vec<f32>> = (0..200).map(|i| vec![(i % 20) as f32 * 10.0, 0.0]).collect();
        let d = diversity(&vectors, 20, 1);
        assert!((d.entropy - 20f32.ln()).abs() < 1e-4, "{d:?}");
        assert!(d.mean_distance < 1e-5);
        let same: Vec<Vec<f32>> = vec![vec![1.0, 2.0]; 50];
        assert_eq!(diversity(&same, 20, 1).entropy, 0.0);
    }
}
