//! A self-contained GPU-vs-twin parity check that needs no test harness: the browser build runs it
//! on WebGPU (`scenewalk_selftest` in `src/web.rs`), and it works natively as well.
//!
//! Smaller than `tests/gpu_kernels.rs`, with the same tolerances, so a browser's WebGPU gets the
//! same verdict the lavapipe CI run gives.

use glam::{UVec3, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::context::GpuContext;
use super::error::GpuError;
use super::kernels::bps::{self, GpuBasis};
use super::kernels::pose_scoring;
use super::kernels::sdf_sample::{self, GpuSdf};
use super::kernels::skinning;
use crate::body::pose_scoring::{BodyPointSets, Candidate, NO_CONTACT};
use crate::body::{BodyModel, Pose};
use crate::scene::SdfGrid;
use crate::scene::bps::BasisPoints;

/// One kernel output's verdict.
#[derive(Debug, Serialize)]
pub struct KernelCheck {
    pub name: &'static str,
    pub max_abs_err: f32,
    pub tol: f32,
    pub pass: bool,
}

/// Opens a headless GPU, runs every kernel against its twin and returns the JSON report
/// `{"backend", "kernels": [{"name", "max_abs_err", "tol", "pass"}], "all_pass"}`, or
/// `{"error", "kernels": [], "all_pass": false}` when no GPU could run them.
pub async fn run() -> String {
    let report = match GpuContext::headless().await {
        Ok(ctx) => match check(&ctx).await {
            Ok(kernels) => serde_json::json!({
                "backend": ctx.describe(),
                "all_pass": kernels.iter().all(|k| k.pass),
                "kernels": kernels,
            }),
            Err(e) => failure(&e),
        },
        Err(e) => failure(&e),
    };
    report.to_string()
}

fn failure(e: &GpuError) -> serde_json::Value {
    serde_json::json!({ "error": e.to_string(), "kernels": [], "all_pass": false })
}

fn verdict(name: &'static str, max_abs_err: f32, tol: f32) -> KernelCheck {
    KernelCheck { name, max_abs_err, tol, pass: max_abs_err <= tol }
}

fn max_err(pairs: impl Iterator<Item = (f32, f32)>) -> f32 {
    pairs.map(|(a, b)| (a - b).abs()).fold(0.0, f32::max)
}

/// Runs the kernels on `ctx` and on the CPU and compares them.
pub async fn check(ctx: &GpuContext) -> Result<Vec<KernelCheck>, GpuError> {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed);
    let grid = noisy_sphere(&mut rng);
    let (lo, hi) = (grid.origin - 0.5, grid.max_corner() + 0.5);
    let mut random_point =
        move || Vec3::new(rng.random_range(lo.x..hi.x), rng.random_range(lo.y..hi.y), rng.random_range(lo.z..hi.z));
    let points: Vec<Vec3> = (0..4096).map(|_| random_point()).collect();
    let sdf = GpuSdf::new(ctx, &grid).await?;

    let gpu = sdf_sample::gpu(ctx, &sdf, &points).await?;
    let cpu = crate::scene::sdf_sample::cpu(&grid, &points);
    let values = max_err(gpu.iter().zip(&cpu).map(|(g, c)| (g.value, c.value)));
    let gradients = max_err(gpu.iter().zip(&cpu).flat_map(|(g, c)| g.gradient.into_iter().zip(c.gradient)));

    let basis = BasisPoints::new(1, 1000);
    let centres = &points[..64];
    let gpu_features = bps::gpu(ctx, &sdf, &GpuBasis::new(ctx, &basis).await?, centres).await?;
    let features = max_err(gpu_features.into_iter().zip(crate::scene::bps::cpu(&grid, &basis, centres)));

    let mut sets = BodyPointSets::default();
    sets.push_set(points[..700].iter().enumerate().map(|(i, &p)| ((p - grid.origin) * 0.5, i as u32 % 7)));
    let candidates: Vec<Candidate> = (0..256)
        .map(|i| Candidate {
            set: 0,
            heading: i as f32 * 0.1,
            translation: (points[1000 + i] - Vec3::splat(0.4)).to_array(),
        })
        .collect();
    let gpu_scores = pose_scoring::gpu(ctx, &sdf, &sets, &candidates).await?;
    let cpu_scores = crate::body::pose_scoring::cpu(&grid, &sets, &candidates);
    // Counts may differ only where a point sits within 1e-5 m of the surface; charge the rest.
    let counts = candidates
        .iter()
        .zip(gpu_scores.iter().zip(&cpu_scores))
        .map(|(c, (g, t))| {
            let ambiguous =
                sets.range(c.set).filter(|&i| grid.sample(c.world_point(sets.points[i])).abs() < 1e-5).count() as u32;
            g.penetration_count.abs_diff(t.penetration_count).saturating_sub(ambiguous) as f32
        })
        .fold(0.0, f32::max);
    let depth = gpu_scores
        .iter()
        .zip(&cpu_scores)
        .map(|(g, t)| (g.penetration_depth - t.penetration_depth).abs() / t.penetration_depth.max(1.0))
        .fold(0.0, f32::max);
    let contact = max_err(
        gpu_scores
            .iter()
            .zip(&cpu_scores)
            .flat_map(|(g, t)| g.contact.into_iter().zip(t.contact))
            .chain(gpu_scores.iter().zip(&cpu_scores).map(|(g, t)| (g.max_depth, t.max_depth)))
            // Both sentinels compare as equal; a sentinel against a distance is a huge error.
            .map(|(g, t)| if g == NO_CONTACT && t == NO_CONTACT { (0.0, 0.0) } else { (g, t) }),
    );

    // Two characters: the rest pose and every joint turned a little.
    let model = BodyModel::canonical();
    let skel = &model.skeleton;
    let mut bent = Pose::rest(skel);
    for (j, r) in bent.rotations.iter_mut().enumerate() {
        *r = glam::Quat::from_rotation_x(0.05 * j as f32) * glam::Quat::from_rotation_z(-0.03 * j as f32);
    }
    let mut skins = skel.skin_matrices(&Pose::rest(skel));
    skins.extend(skel.skin_matrices(&bent));
    let gpu_skinned = skinning::gpu(ctx, model, &skins).await?;
    let skinned = max_err(
        gpu_skinned
            .iter()
            .zip(crate::body::skin_characters(model, &skins))
            .flat_map(|(g, c)| g.position.into_iter().chain(g.normal).zip(c.position.into_iter().chain(c.normal))),
    );

    Ok(vec![
        verdict("sdf_sample.value", values, 1e-5),
        verdict("sdf_sample.gradient", gradients, 1e-3),
        verdict("bps", features, 1e-5),
        verdict("pose_scoring.penetration_count", counts, 0.0),
        verdict("pose_scoring.penetration_depth_rel", depth, 1e-4),
        verdict("pose_scoring.contact", contact, 1e-5),
        verdict("skinning", skinned, 1e-4),
    ])
}

/// A noisy sphere on an odd-sized grid with a non-zero origin.
fn noisy_sphere(rng: &mut ChaCha8Rng) -> SdfGrid {
    let dims = UVec3::new(29, 19, 23);
    let mut grid = SdfGrid { origin: Vec3::new(-0.7, 0.1, -0.5), voxel: 0.05, dims, values: Vec::new() };
    for z in 0..dims.z {
        for y in 0..dims.y {
            for x in 0..dims.x {
                let p = grid.voxel_center(x, y, z);
                grid.values.push((p - Vec3::new(0.0, 0.55, 0.05)).length() - 0.3 + rng.random_range(-0.01..0.01));
            }
        }
    }
    grid
}
