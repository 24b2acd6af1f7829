//! GPU kernels against their CPU twins at realistic sizes, side by side in one criterion group each.
//!
//! `cargo bench --bench kernels` (set `XDG_RUNTIME_DIR=/tmp WGPU_BACKEND=vulkan` for lavapipe). The
//! GPU timings include uploading the per-call inputs and reading the results back; the scene SDF
//! and the BPS basis are uploaded once, as the app does. Without a GPU only the twins run.

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use glam::{UVec3, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use scenewalk::body::{
    self,
    pose_scoring::{BodyPointSets, Candidate},
};
use scenewalk::gpu::kernels::{bps, pose_scoring, sdf_sample};
use scenewalk::gpu::{GpuContext, GpuSdf, block_on};
use scenewalk::scene::SdfGrid;
use scenewalk::scene::{self, bps::BasisPoints};

/// A 10 x 3.5 x 10 m room at 5 cm voxels (200 x 70 x 200): floor, walls and a few boxes of furniture.
fn room() -> SdfGrid {
    let boxes = [
        (Vec3::new(5.0, -0.1, 5.0), Vec3::new(5.0, 0.1, 5.0)), // floor slab
        (Vec3::new(-0.1, 1.75, 5.0), Vec3::new(0.1, 1.75, 5.0)),
        (Vec3::new(10.1, 1.75, 5.0), Vec3::new(0.1, 1.75, 5.0)),
        (Vec3::new(5.0, 1.75, -0.1), Vec3::new(5.0, 1.75, 0.1)),
        (Vec3::new(5.0, 1.75, 10.1), Vec3::new(5.0, 1.75, 0.1)),
        (Vec3::new(2.0, 0.4, 1.0), Vec3::new(1.0, 0.4, 0.45)), // sofa
        (Vec3::new(6.0, 0.37, 4.0), Vec3::new(0.6, 0.37, 0.4)), // table
        (Vec3::new(8.5, 0.3, 8.0), Vec3::new(1.0, 0.3, 1.1)),  // bed
        (Vec3::new(0.3, 1.0, 7.0), Vec3::new(0.25, 1.0, 0.8)), // shelf
    ];
    let dims = UVec3::new(200, 70, 200);
    let mut grid = SdfGrid { origin: Vec3::new(0.025, 0.025, 0.025), voxel: 0.05, dims, values: Vec::new() };
    grid.values.reserve((dims.x * dims.y * dims.z) as usize);
    for z in 0..dims.z {
        for y in 0..dims.y {
            for x in 0..dims.x {
                let p = grid.voxel_center(x, y, z);
                let d = boxes.iter().map(|&(c, h)| {
                    let q = (p - c).abs() - h;
                    q.max(Vec3::ZERO).length() + q.max_element().min(0.0)
                });
                grid.values.push(d.fold(f32::INFINITY, f32::min));
            }
        }
    }
    grid
}

fn headless() -> Option<GpuContext> {
    match GpuContext::headless_blocking() {
        Ok(ctx) => {
            eprintln!("GPU: {}", ctx.describe());
            Some(ctx)
        }
        Err(e) => {
            eprintln!("no GPU, benchmarking the CPU twins only: {e}");
            None
        }
    }
}

fn kernels(c: &mut Criterion) {
    let ctx = headless();
    let grid = room();
    let gpu_sdf = ctx.as_ref().map(|ctx| block_on(GpuSdf::new(ctx, &grid)).expect("SDF upload"));
    let mut rng = ChaCha8Rng::seed_from_u64(1);

    // sdf_sample: 100k points anywhere in the room.
    let points: Vec<Vec3> = (0..100_000)
        .map(|_| Vec3::new(rng.random_range(0.0..10.0), rng.random_range(0.0..3.5), rng.random_range(0.0..10.0)))
        .collect();
    let mut group = c.benchmark_group("sdf_sample/100k_points_200x70x200_grid");
    group.sample_size(10).throughput(Throughput::Elements(points.len() as u64));
    if let (Some(ctx), Some(sdf)) = (&ctx, &gpu_sdf) {
        group.bench_function("gpu", |b| b.iter(|| block_on(sdf_sample::gpu(ctx, sdf, &points)).expect("sdf_sample")));
    }
    group.bench_function("cpu_twin", |b| b.iter(|| scene::sdf_sample::cpu(&grid, &points)));
    group.finish();

    // bps: the full 10 x 10 m floor at 10 cm cells is 10_000 centres; every tenth row of it (1_000
    // centres, 10^7 features) is benchmarked, so the full floor takes 10x the time shown.
    let basis = BasisPoints::new(0, scenewalk::contract::BPS_COUNT);
    let centres: Vec<Vec3> = (0..100)
        .step_by(10)
        .flat_map(|row| (0..100).map(move |col| Vec3::new(0.05 + 0.1 * col as f32, 1.0, 0.05 + 0.1 * row as f32)))
        .collect();
    let features = (centres.len() * basis.len()) as u64;
    let mut group = c.benchmark_group("bps/1k_centres_x_10k_basis (full 10x10m floor = 10x)");
    // Seconds per iteration: flat sampling runs the minimum 10 samples of one iteration each.
    group.sample_size(10).sampling_mode(SamplingMode::Flat).throughput(Throughput::Elements(features));
    if let (Some(ctx), Some(sdf)) = (&ctx, &gpu_sdf) {
        let gpu_basis = block_on(bps::GpuBasis::new(ctx, &basis)).expect("basis upload");
        group.bench_function("gpu", |b| b.iter(|| block_on(bps::gpu(ctx, sdf, &gpu_basis, &centres)).expect("bps")));
    }
    group.bench_function("cpu_twin", |b| b.iter(|| scene::bps::cpu(&grid, &basis, &centres)));
    group.finish();

    // pose_scoring: 2_000 placements of body point sets of 1_500 points over the floor.
    let mut sets = BodyPointSets::default();
    for _ in 0..8 {
        let set: Vec<(Vec3, u32)> = (0..1500)
            .map(|_| {
                let p = Vec3::new(rng.random_range(-0.3..0.3), rng.random_range(0.0..1.7), rng.random_range(-0.2..0.2));
                (p, rng.random_range(0..8))
            })
            .collect();
        sets.push_set(set);
    }
    let candidates: Vec<Candidate> = (0..2000)
        .map(|_| Candidate {
            set: rng.random_range(0..8),
            heading: rng.random_range(-std::f32::consts::PI..std::f32::consts::PI),
            translation: [rng.random_range(0.0..10.0), rng.random_range(-0.05..0.3), rng.random_range(0.0..10.0)],
        })
        .collect();
    let mut group = c.benchmark_group("pose_scoring/2k_candidates_x_1500_points");
    group.sample_size(10).throughput(Throughput::Elements(candidates.len() as u64 * 1500));
    if let (Some(ctx), Some(sdf)) = (&ctx, &gpu_sdf) {
        group.bench_function("gpu", |b| {
            b.iter(|| block_on(pose_scoring::gpu(ctx, sdf, &sets, &candidates)).expect("pose_scoring"));
        });
    }
    group.bench_function("cpu_twin", |b| b.iter(|| body::pose_scoring::cpu(&grid, &sets, &candidates)));
    group.finish();
}

criterion_group!(benches, kernels);
criterion_main!(benches);
