//! GPU kernels against their CPU twins on random inputs, plus properties of the twins themselves.
//!
//! The GPU tests need an adapter; in CI that is lavapipe (`mesa-vulkan-drivers`), run with
//! `XDG_RUNTIME_DIR=/tmp WGPU_BACKEND=vulkan`. With no adapter they fail, never skip.
//!
//! Tolerances (GPU vs twin), and why:
//! - SDF values 1e-5 m: same operations in the same order; the GPU may fuse multiply-adds and
//!   divide less exactly, which moves a metre-scale value by a few ulp (~1e-7).
//! - Gradients 1e-3: central differences divide that value error by a voxel (0.05 m).
//! - BPS features 1e-5: an SDF value divided by sqrt(3).
//! - Penetration count: exact, except for points whose SDF is within `AMBIGUOUS` of zero, where the
//!   sign may legitimately differ; the test counts those with the twin and allows that many.
//! - Penetration depth: relative 1e-4 (the GPU sums in another order) plus the ambiguous points.
//! - Max depth and per-part contact: 1e-5 m; `NO_CONTACT` exactly.
//! - Skinned positions and normals 1e-4 (m, and unit vectors): four matrix-vector products summed,
//!   which the GPU may fuse differently (~1e-7 on a 2 m body); the margin is for drivers' looser maths.

use std::sync::OnceLock;

use glam::Mat4;
use glam::{Quat, UVec3, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use scenewalk::body::pose_scoring::{BodyPointSets, Candidate, MAX_PARTS, NO_CONTACT, PoseScore};
use scenewalk::body::{self, BodyModel, Pose, Skeleton, SkinnedVertex};
use scenewalk::gpu::kernels::skinning::{self, GpuSkinning};
use scenewalk::gpu::kernels::{bps, pose_scoring, sdf_sample};
use scenewalk::gpu::{Compute, GpuContext, GpuError, GpuSdf, block_on, selftest};
use scenewalk::scene::bps::BasisPoints;
use scenewalk::scene::sdf_sample::SdfSample;
use scenewalk::scene::{self, SdfGrid};

const VALUE_TOL: f32 = 1e-5;
const GRADIENT_TOL: f32 = 1e-3;
const BPS_TOL: f32 = 1e-5;
const DEPTH_REL_TOL: f32 = 1e-4;
const CONTACT_TOL: f32 = 1e-5;
const SKIN_TOL: f32 = 1e-4;
/// SDF values this close to zero may take either sign on the GPU.
const AMBIGUOUS: f32 = 1e-5;

/// One device for the whole test process.
fn gpu() -> &'static GpuContext {
    static CTX: OnceLock<GpuContext> = OnceLock::new();
    CTX.get_or_init(|| {
        GpuContext::headless_blocking().unwrap_or_else(|e| {
            panic!(
                "the GPU kernel tests need a GPU adapter and found none: {e}\n\
                 install mesa-vulkan-drivers (lavapipe) and run with XDG_RUNTIME_DIR=/tmp WGPU_BACKEND=vulkan"
            )
        })
    })
}

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

fn random_vec(rng: &mut ChaCha8Rng, lo: Vec3, hi: Vec3) -> Vec3 {
    Vec3::new(rng.random_range(lo.x..=hi.x), rng.random_range(lo.y..=hi.y), rng.random_range(lo.z..=hi.z))
}

fn grid_from(origin: Vec3, voxel: f32, dims: UVec3, mut f: impl FnMut(Vec3) -> f32) -> SdfGrid {
    let mut grid = SdfGrid { origin, voxel, dims, values: Vec::new() };
    for z in 0..dims.z {
        for y in 0..dims.y {
            for x in 0..dims.x {
                grid.values.push(f(grid.voxel_center(x, y, z)));
            }
        }
    }
    grid
}

/// A sphere and a box (union), with noise so no two cells are alike; odd dims, non-zero origin.
fn random_grid(seed: u64) -> SdfGrid {
    let mut rng = rng(seed);
    let noise: Vec<f32> = (0..37 * 23 * 29).map(|_| rng.random_range(-0.01..0.01)).collect();
    let mut i = 0;
    grid_from(Vec3::new(-0.9, 0.2, -0.6), 0.05, UVec3::new(37, 23, 29), |p| {
        let sphere = (p - Vec3::new(0.0, 0.75, 0.1)).length() - 0.35;
        let q = (p - Vec3::new(0.4, 0.5, -0.2)).abs() - Vec3::new(0.2, 0.25, 0.2);
        let cube = q.max(Vec3::ZERO).length() + q.max_element().min(0.0);
        i += 1;
        sphere.min(cube) + noise[i - 1]
    })
}

/// Points in and around the grid (half a metre beyond each face), a few far away, and the exact
/// voxel centres at the corners, where the cell clamping matters.
fn random_points(grid: &SdfGrid, n: usize, seed: u64) -> Vec<Vec3> {
    let mut rng = rng(seed);
    let (lo, hi) = (grid.origin - 0.5, grid.max_corner() + 0.5);
    let mut points: Vec<Vec3> = (0..n).map(|_| random_vec(&mut rng, lo, hi)).collect();
    points.extend([grid.origin, grid.max_corner(), grid.origin - 7.0, grid.max_corner() + Vec3::new(3.0, -9.0, 2.0)]);
    points
}

fn assert_samples_close(gpu: &[SdfSample], cpu: &[SdfSample], points: &[Vec3]) {
    assert_eq!(gpu.len(), cpu.len());
    for ((g, c), p) in gpu.iter().zip(cpu).zip(points) {
        assert!((g.value - c.value).abs() <= VALUE_TOL, "value at {p}: gpu {} cpu {}", g.value, c.value);
        let dg = (Vec3::from(g.gradient) - Vec3::from(c.gradient)).abs().max_element();
        assert!(dg <= GRADIENT_TOL, "gradient at {p}: gpu {:?} cpu {:?}", g.gradient, c.gradient);
    }
}

fn assert_features_close(gpu: &[f32], cpu: &[f32]) {
    assert_eq!(gpu.len(), cpu.len());
    for (i, (g, c)) in gpu.iter().zip(cpu).enumerate() {
        assert!((g - c).abs() <= BPS_TOL, "feature {i}: gpu {g} cpu {c}");
    }
}

fn assert_scores_close(
    grid: &SdfGrid,
    sets: &BodyPointSets,
    candidates: &[Candidate],
    gpu: &[PoseScore],
    cpu: &[PoseScore],
) {
    assert_eq!(gpu.len(), cpu.len());
    for ((c, g), t) in candidates.iter().zip(gpu).zip(cpu) {
        let ambiguous =
            sets.range(c.set).filter(|&i| grid.sample(c.world_point(sets.points[i])).abs() < AMBIGUOUS).count() as u32;
        assert!(
            g.penetration_count.abs_diff(t.penetration_count) <= ambiguous,
            "{c:?}: count gpu {} cpu {} ({ambiguous} ambiguous)",
            g.penetration_count,
            t.penetration_count
        );
        let depth_tol = DEPTH_REL_TOL * t.penetration_depth + AMBIGUOUS * (ambiguous + 1) as f32;
        assert!(
            (g.penetration_depth - t.penetration_depth).abs() <= depth_tol,
            "{c:?}: depth gpu {} cpu {}",
            g.penetration_depth,
            t.penetration_depth
        );
        assert!(
            (g.max_depth - t.max_depth).abs() <= CONTACT_TOL,
            "{c:?}: max depth gpu {} cpu {}",
            g.max_depth,
            t.max_depth
        );
        for k in 0..MAX_PARTS {
            let (gc, tc) = (g.contact[k], t.contact[k]);
            if tc == NO_CONTACT {
                assert_eq!(gc, NO_CONTACT, "{c:?}: part {k} has no points");
            } else {
                assert!((gc - tc).abs() <= CONTACT_TOL, "{c:?}: contact {k} gpu {gc} cpu {tc}");
            }
        }
    }
}

/// Body-sized sets, including an empty one and ones that leave parts without points.
fn random_sets(seed: u64) -> BodyPointSets {
    let mut rng = rng(seed);
    let mut sets = BodyPointSets::default();
    for (n, parts) in [(0, 8), (1, 8), (37, 3), (300, 8), (1500, 8), (64, 5)] {
        let set: Vec<(Vec3, u32)> = (0..n)
            .map(|_| {
                let p = random_vec(&mut rng, Vec3::new(-0.3, 0.0, -0.2), Vec3::new(0.3, 1.7, 0.2));
                (p, rng.random_range(0..parts))
            })
            .collect();
        sets.push_set(set);
    }
    sets
}

/// Placements over the grid, so many bodies cut through the sphere and the box.
fn random_candidates(sets: &BodyPointSets, grid: &SdfGrid, n: usize, seed: u64) -> Vec<Candidate> {
    let mut rng = rng(seed);
    (0..n)
        .map(|_| Candidate {
            set: rng.random_range(0..sets.set_count() as u32),
            heading: rng.random_range(-std::f32::consts::PI..std::f32::consts::PI),
            translation: random_vec(&mut rng, grid.origin - 0.3, grid.max_corner() - Vec3::Y).to_array(),
        })
        .collect()
}

// ---- GPU against the twins ----

#[test]
fn sdf_sample_gpu_matches_twin() {
    let ctx = gpu();
    let grid = random_grid(1);
    let points = random_points(&grid, 20_000, 2);
    let sdf = block_on(GpuSdf::new(ctx, &grid)).expect("upload");
    let gpu = block_on(sdf_sample::gpu(ctx, &sdf, &points)).expect("sdf_sample on the GPU");
    assert_samples_close(&gpu, &scene::sdf_sample::cpu(&grid, &points), &points);
    // The upload is reusable.
    let again = block_on(sdf_sample::gpu(ctx, &sdf, &points[..100])).expect("second call");
    assert_eq!(again, gpu[..100]);
    assert!(block_on(sdf_sample::gpu(ctx, &sdf, &[])).expect("empty batch").is_empty());
}

#[test]
fn sdf_sample_gpu_in_many_chunks() {
    // 4 KiB bindings: 256 points a chunk, so 3004 points take 12 dispatches.
    let ctx = gpu().clone().with_max_chunk_bytes(4096);
    let grid = grid_from(Vec3::new(0.3, -0.2, 0.1), 0.1, UVec3::new(5, 4, 3), |p| p.length() - 0.3);
    let points = random_points(&grid, 3000, 3);
    let sdf = block_on(GpuSdf::new(&ctx, &grid)).expect("upload");
    let gpu = block_on(sdf_sample::gpu(&ctx, &sdf, &points)).expect("chunked sdf_sample");
    assert_samples_close(&gpu, &scene::sdf_sample::cpu(&grid, &points), &points);
}

#[test]
fn bps_gpu_matches_twin() {
    let ctx = gpu();
    let grid = random_grid(4);
    let basis = BasisPoints::new(5, 2000);
    let centres = random_points(&grid, 150, 6);
    let sdf = block_on(GpuSdf::new(ctx, &grid)).expect("upload");
    let gpu_basis = block_on(bps::GpuBasis::new(ctx, &basis)).expect("basis upload");
    let cpu = scene::bps::cpu(&grid, &basis, &centres);
    assert_eq!(cpu.len(), centres.len() * basis.len());
    let gpu = block_on(bps::gpu(ctx, &sdf, &gpu_basis, &centres)).expect("bps on the GPU");
    assert_features_close(&gpu, &cpu);

    // 128 KiB bindings: 16 centres a chunk, 10 chunks, the last one short.
    let small = ctx.clone().with_max_chunk_bytes(128 << 10);
    let sdf = block_on(GpuSdf::new(&small, &grid)).expect("upload");
    let chunked = block_on(bps::gpu(&small, &sdf, &gpu_basis, &centres)).expect("chunked bps");
    assert_features_close(&chunked, &cpu);
}

#[test]
fn bps_gpu_refuses_a_basis_bigger_than_a_binding() {
    let ctx = gpu().clone().with_max_chunk_bytes(4096);
    let grid = grid_from(Vec3::ZERO, 0.1, UVec3::splat(4), |p| p.y - 0.1);
    let sdf = block_on(GpuSdf::new(&ctx, &grid)).expect("upload");
    let basis = BasisPoints::new(1, 2000);
    let gpu_basis = block_on(bps::GpuBasis::new(gpu(), &basis)).expect("basis upload");
    match block_on(bps::gpu(&ctx, &sdf, &gpu_basis, &[Vec3::ZERO])) {
        Err(e @ GpuError::TooLarge { .. }) => assert!(!e.is_device_fault()),
        other => panic!("expected TooLarge, got {:?}", other.map(|v| v.len())),
    }
}

#[test]
fn pose_scoring_gpu_matches_twin() {
    let ctx = gpu();
    let grid = random_grid(7);
    let sets = random_sets(8);
    let candidates = random_candidates(&sets, &grid, 600, 9);
    let sdf = block_on(GpuSdf::new(ctx, &grid)).expect("upload");
    let cpu = body::pose_scoring::cpu(&grid, &sets, &candidates);
    assert!(cpu.iter().filter(|s| s.penetration_count > 0).count() > 100, "the inputs should penetrate often");
    assert!(cpu.iter().any(|s| s.penetration_count == 0 && s.contact.iter().any(|&c| c != NO_CONTACT)));
    let gpu = block_on(pose_scoring::gpu(ctx, &sdf, &sets, &candidates)).expect("pose_scoring on the GPU");
    assert_scores_close(&grid, &sets, &candidates, &gpu, &cpu);
}

#[test]
fn pose_scoring_gpu_beyond_65535_workgroups() {
    // One workgroup per candidate: 70 000 of them spill into the dispatch's second dimension.
    let ctx = gpu();
    let grid = random_grid(10);
    let mut sets = BodyPointSets::default();
    sets.push_set([(Vec3::ZERO, 0), (Vec3::Y, 1), (Vec3::new(0.1, 0.5, 0.2), 2), (Vec3::new(-0.1, 1.2, 0.0), 7)]);
    let candidates = random_candidates(&sets, &grid, 70_000, 11);
    let sdf = block_on(GpuSdf::new(ctx, &grid)).expect("upload");
    let gpu = block_on(pose_scoring::gpu(ctx, &sdf, &sets, &candidates)).expect("pose_scoring on the GPU");
    assert_scores_close(&grid, &sets, &candidates, &gpu, &body::pose_scoring::cpu(&grid, &sets, &candidates));
}

#[test]
fn pose_scoring_gpu_rejects_bad_labels() {
    let ctx = gpu();
    let grid = random_grid(12);
    let sdf = block_on(GpuSdf::new(ctx, &grid)).expect("upload");
    let mut sets = BodyPointSets::default();
    sets.push_set([(Vec3::ZERO, MAX_PARTS as u32)]);
    let candidate = Candidate { set: 0, ..Default::default() };
    let result = block_on(pose_scoring::gpu(ctx, &sdf, &sets, &[candidate]));
    assert!(matches!(result, Err(GpuError::InvalidInput(_))), "{:?}", result.map(|v| v.len()));
}

/// A pose with every joint turned up to 1.5 rad about a random axis, the root anywhere in a room.
fn random_pose(rng: &mut ChaCha8Rng, skel: &Skeleton) -> Pose {
    let mut pose = Pose::rest(skel);
    pose.root = random_vec(rng, Vec3::new(-3.0, 0.2, -3.0), Vec3::new(3.0, 1.2, 3.0));
    for r in &mut pose.rotations {
        let axis = random_vec(rng, Vec3::splat(-1.0), Vec3::ONE).try_normalize().unwrap_or(Vec3::Y);
        *r = Quat::from_axis_angle(axis, rng.random_range(-1.5..1.5));
    }
    pose
}

fn assert_skinned_close(gpu: &[SkinnedVertex], cpu: &[SkinnedVertex]) {
    assert_eq!(gpu.len(), cpu.len());
    for (i, (g, c)) in gpu.iter().zip(cpu).enumerate() {
        let dp = (Vec3::from(g.position) - Vec3::from(c.position)).abs().max_element();
        let dn = (Vec3::from(g.normal) - Vec3::from(c.normal)).abs().max_element();
        assert!(dp <= SKIN_TOL && dn <= SKIN_TOL, "vertex {i}: gpu {g:?} cpu {c:?}");
    }
}

#[test]
fn skinning_gpu_matches_twin() {
    let ctx = gpu();
    let model = BodyModel::canonical();
    let skel = &model.skeleton;
    let mut rng = rng(30);
    let mut skins = skel.skin_matrices(&Pose::rest(skel));
    for _ in 0..4 {
        skins.extend(skel.skin_matrices(&random_pose(&mut rng, skel)));
    }
    let cpu = body::skin_characters(model, &skins);
    assert_eq!(cpu.len(), 5 * model.vertex_count());
    let (rest, posed) = cpu.split_at(model.vertex_count());
    assert!(rest.iter().zip(&model.positions).all(|(s, p)| Vec3::from(s.position).distance(Vec3::from(*p)) < 1e-6));
    let moved = posed
        .iter()
        .zip(model.positions.iter().cycle())
        .filter(|(s, p)| Vec3::from(s.position).distance(Vec3::from(**p)) > 0.1);
    assert!(moved.count() > posed.len() / 2, "the random poses should move the body");
    let gpu = block_on(skinning::gpu(ctx, model, &skins)).expect("skinning on the GPU");
    assert_skinned_close(&gpu, &cpu);

    // A reusable skinning with spare capacity: fewer characters, then a different pose set.
    let skinning = block_on(GpuSkinning::new(ctx, model, 8)).expect("skinning upload");
    assert!(skinning.output().usage().contains(wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE));
    assert_eq!(skinning.character_offset(2), 2 * model.vertex_count() as u64 * 24);
    let two = &skins[skel.len() * 3..];
    assert_skinned_close(
        &block_on(skinning.skin_and_read(ctx, two)).expect("two characters"),
        &body::skin_characters(model, two),
    );
    block_on(skinning.skin(ctx, &skins)).expect("skin without reading back");
    assert!(block_on(skinning.skin_and_read(ctx, &[])).expect("no characters").is_empty());
    for bad in [&skins[..skel.len() + 1], &[Mat4::IDENTITY; 31 * 9][..]] {
        let result = block_on(skinning.skin_and_read(ctx, bad));
        assert!(matches!(result, Err(GpuError::InvalidInput(_))), "{} matrices", bad.len());
    }
}

#[test]
fn context_describes_itself() {
    let ctx = gpu();
    assert!(ctx.supports_compute());
    let text = ctx.describe();
    assert!(text.contains(" / ") && text.starts_with(&ctx.adapter_info.name), "{text}");
}

#[test]
fn selftest_report_passes() {
    let report: serde_json::Value = serde_json::from_str(&block_on(selftest::run())).expect("JSON report");
    assert_eq!(report["all_pass"], true, "{report:#}");
    assert_eq!(report["kernels"].as_array().map(Vec::len), Some(7), "{report:#}");
    assert!(report["backend"].as_str().is_some_and(|b| b.contains(" / ")), "{report:#}");
}

// ---- Compute, the front door ----

#[test]
fn compute_cpu_only_is_the_twins() {
    let compute = Compute::cpu_only();
    assert_eq!(compute.backend_name(), "CPU");
    let grid = random_grid(13);
    let points = random_points(&grid, 500, 14);
    let basis = BasisPoints::new(15, 300);
    let sets = random_sets(16);
    let candidates = random_candidates(&sets, &grid, 50, 17);
    let sdf = block_on(compute.prepare_sdf(&grid));
    let prepared_basis = block_on(compute.prepare_basis(&basis));
    assert!(!sdf.on_gpu() && !prepared_basis.on_gpu());
    assert_eq!(block_on(compute.sdf_sample(&sdf, &points)), scene::sdf_sample::cpu(&grid, &points));
    assert_eq!(block_on(compute.bps(&sdf, &prepared_basis, &points)), scene::bps::cpu(&grid, &basis, &points));
    assert_eq!(
        block_on(compute.pose_scores(&sdf, &sets, &candidates)),
        body::pose_scoring::cpu(&grid, &sets, &candidates)
    );
}

#[test]
fn compute_with_gpu_matches_the_twins() {
    let compute = Compute::with_gpu(gpu().clone());
    assert!(compute.backend_name().starts_with("GPU: "), "{}", compute.backend_name());
    let grid = random_grid(18);
    let points = random_points(&grid, 500, 19);
    let basis = BasisPoints::new(20, 300);
    let sets = random_sets(21);
    let candidates = random_candidates(&sets, &grid, 50, 22);
    let sdf = block_on(compute.prepare_sdf(&grid));
    let prepared_basis = block_on(compute.prepare_basis(&basis));
    assert!(sdf.on_gpu() && prepared_basis.on_gpu());

    // Natively Compute and its futures are Send, so callers may drive them on a worker thread.
    fn assert_send<T: Send>(_: &T) {}
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<Compute>();
    let samples = compute.sdf_sample(&sdf, &points);
    assert_send(&samples);
    assert_samples_close(&block_on(samples), &scene::sdf_sample::cpu(&grid, &points), &points);
    assert_features_close(
        &block_on(compute.bps(&sdf, &prepared_basis, &points)),
        &scene::bps::cpu(&grid, &basis, &points),
    );
    let scores = block_on(compute.pose_scores(&sdf, &sets, &candidates));
    assert_scores_close(&grid, &sets, &candidates, &scores, &body::pose_scoring::cpu(&grid, &sets, &candidates));
    assert!(compute.gpu().is_some(), "no GPU error, so the GPU stays");
}

#[test]
fn compute_sends_what_the_gpu_cannot_hold_to_the_cpu() {
    // The grid (98 KB) exceeds 4 KiB bindings: that grid runs on the CPU, the GPU stays for others.
    let compute = Compute::with_gpu(gpu().clone().with_max_chunk_bytes(4096));
    let grid = random_grid(23);
    let points = random_points(&grid, 200, 24);
    let sdf = block_on(compute.prepare_sdf(&grid));
    assert!(!sdf.on_gpu());
    assert_eq!(block_on(compute.sdf_sample(&sdf, &points)), scene::sdf_sample::cpu(&grid, &points));
    assert!(compute.gpu().is_some());
}

#[test]
fn compute_falls_back_when_the_device_is_lost() {
    // A device of its own, destroyed under the prepared upload: every later GPU call fails.
    let ctx = GpuContext::headless_blocking().expect("a second device");
    let compute = Compute::with_gpu(ctx.clone());
    let grid = random_grid(25);
    let points = random_points(&grid, 300, 26);
    let sdf = block_on(compute.prepare_sdf(&grid));
    assert!(sdf.on_gpu());
    ctx.device.destroy();
    assert_eq!(block_on(compute.sdf_sample(&sdf, &points)), scene::sdf_sample::cpu(&grid, &points));
    assert!(compute.gpu().is_none(), "a device fault retires the GPU");
    assert_eq!(compute.backend_name(), "CPU");
    let fault = compute.fault().expect("the fault is kept for the user");
    assert!(fault.contains("sdf_sample") && fault.contains("using the CPU"), "{fault}");
}

// ---- Properties of the twins ----

#[test]
fn sdf_of_a_plane_is_the_plane_distance() {
    let n = Vec3::new(0.3, 0.9, 0.2).normalize();
    let plane = |p: Vec3| n.dot(p) - 0.4;
    let grid = grid_from(Vec3::new(-0.7, 0.1, -0.3), 0.05, UVec3::new(23, 17, 19), plane);
    let mut rng = rng(27);
    for _ in 0..2000 {
        let p = random_vec(&mut rng, grid.origin, grid.max_corner());
        assert!((grid.sample(p) - plane(p)).abs() < 2e-6, "at {p}");
    }
    // Above the grid a horizontal floor's distance is still exact: the outside term is vertical.
    let floor = grid_from(Vec3::new(-0.7, 0.1, -0.3), 0.05, UVec3::new(23, 17, 19), |p| p.y - 0.3);
    for _ in 0..200 {
        // Half a voxel in from the sides, so the central differences stay over the grid.
        let mut p = random_vec(&mut rng, floor.origin + floor.voxel, floor.max_corner() - floor.voxel);
        p.y += 2.0;
        assert!((floor.sample(p) - (p.y - 0.3)).abs() < 2e-6, "above the grid at {p}");
        let s = scene::sdf_sample::cpu(&floor, &[p])[0];
        assert!((Vec3::from(s.gradient) - Vec3::Y).length() < 1e-4, "gradient above the grid {:?}", s.gradient);
    }
}

#[test]
fn gradient_of_a_linear_field_is_its_slope() {
    let slope = Vec3::new(0.3, -1.2, 0.7);
    let grid = grid_from(Vec3::new(0.5, -0.5, 1.0), 0.05, UVec3::new(21, 15, 18), |p| slope.dot(p) + 0.25);
    let mut rng = rng(28);
    let points: Vec<Vec3> =
        (0..2000).map(|_| random_vec(&mut rng, grid.origin + grid.voxel, grid.max_corner() - grid.voxel)).collect();
    for (s, p) in scene::sdf_sample::cpu(&grid, &points).iter().zip(&points) {
        assert!((Vec3::from(s.gradient) - slope).abs().max_element() < 1e-4, "at {p}: {:?}", s.gradient);
        assert!((s.value - (slope.dot(*p) + 0.25)).abs() < 2e-6);
    }
}

#[test]
fn basis_points_are_uniform_in_the_unit_ball_and_reproducible() {
    let basis = BasisPoints::new(7, scenewalk::contract::BPS_COUNT);
    assert_eq!(basis.len(), 10_000);
    assert_eq!(basis, BasisPoints::new(7, scenewalk::contract::BPS_COUNT));
    assert_ne!(basis.points(), BasisPoints::new(8, scenewalk::contract::BPS_COUNT).points());
    assert_eq!(basis.points()[..100], BasisPoints::new(7, 100).points()[..], "a prefix of a longer draw");
    let radii: Vec<f32> = basis.points().iter().map(|p| p.length()).collect();
    assert!(radii.iter().all(|&r| r <= 1.0));
    // Uniform in volume: E[r] = 3/4, P(r < 1/2) = 1/8, centroid at the origin.
    let mean = radii.iter().sum::<f32>() / radii.len() as f32;
    assert!((mean - 0.75).abs() < 0.01, "mean radius {mean}");
    let inner = radii.iter().filter(|&&r| r < 0.5).count() as f32 / radii.len() as f32;
    assert!((inner - 0.125).abs() < 0.015, "fraction inside r = 1/2: {inner}");
    let centroid = basis.points().iter().sum::<Vec3>() / radii.len() as f32;
    assert!(centroid.length() < 0.03, "centroid {centroid}");
}

#[test]
fn bps_normalises_the_2m_cube_into_the_unit_ball() {
    let centre = Vec3::new(0.2, 0.9, -0.4);
    // The basis direction to the cube's corner, at the unit sphere, is the corner itself.
    let corner = scene::bps::world_point(centre, Vec3::ONE.normalize());
    assert!((corner - (centre + Vec3::splat(scene::bps::BPS_CUBE_HALF_EXTENT))).abs().max_element() < 1e-6);
    // A floor at y = 0, with a grid wide enough that every world point is over it.
    let grid = grid_from(Vec3::new(-4.0, -2.5, -4.0), 0.1, UVec3::new(81, 56, 81), |p| p.y);
    let mut basis = BasisPoints::new(3, 50);
    let features = scene::bps::cpu(&grid, &basis, &[centre, centre + Vec3::X]);
    assert_eq!(features.len(), 100);
    assert_eq!(features[..50], features[50..], "a floor looks the same one metre along it");
    for (f, b) in features.iter().zip(basis.points()) {
        let w = centre + *b * 3f32.sqrt();
        assert!((f - w.y.abs() / 3f32.sqrt()).abs() < 1e-5);
    }
    basis = BasisPoints::new(3, 0);
    assert!(scene::bps::cpu(&grid, &basis, &[centre]).is_empty());
}

#[test]
fn pose_above_a_floor_only_touches() {
    let floor = grid_from(Vec3::new(-2.0, -0.5, -2.0), 0.1, UVec3::new(41, 31, 41), |p| p.y);
    let mut sets = BodyPointSets::default();
    let feet = [(Vec3::new(-0.1, 0.0, 0.1), 0), (Vec3::new(0.1, 0.02, 0.12), 0)];
    let head = [(Vec3::new(0.0, 1.6, 0.0), 3), (Vec3::new(0.05, 1.7, 0.02), 3)];
    sets.push_set(feet.into_iter().chain(head));
    let candidates = [0.0, 1.0, -2.5].map(|heading| Candidate { set: 0, heading, translation: [0.3, 0.15, -0.4] });
    for score in body::pose_scoring::cpu(&floor, &sets, &candidates) {
        assert_eq!((score.penetration_count, score.penetration_depth, score.max_depth), (0, 0.0, 0.0));
        assert!((score.contact[0] - 0.15).abs() < 1e-5, "feet {}", score.contact[0]);
        assert!((score.contact[3] - 1.75).abs() < 1e-5, "head {}", score.contact[3]);
        for k in [1, 2, 4, 5, 6, 7] {
            assert_eq!(score.contact[k], NO_CONTACT);
        }
    }
    // Sunk 0.1 m: both feet are inside; contact clamps to 0.
    let sunk = Candidate { set: 0, heading: 0.0, translation: [0.0, -0.1, 0.0] };
    let score = body::pose_scoring::cpu(&floor, &sets, &[sunk])[0];
    assert_eq!(score.penetration_count, 2);
    assert!((score.penetration_depth - 0.18).abs() < 1e-5 && (score.max_depth - 0.1).abs() < 1e-5);
    assert_eq!(score.contact[0], 0.0);
}

#[test]
fn heading_turns_facing_z_towards_x() {
    // Solid for x > 0.5; one point a metre in front of the body.
    let wall = grid_from(Vec3::splat(-2.0), 0.1, UVec3::splat(41), |p| 0.5 - p.x);
    let mut sets = BodyPointSets::default();
    sets.push_set([(Vec3::new(0.0, 1.0, 1.0), 0)]);
    let turn = |heading: f32| Candidate { set: 0, heading, translation: [0.0; 3] };
    let left = std::f32::consts::FRAC_PI_2;
    let scores = body::pose_scoring::cpu(&wall, &sets, &[turn(left), turn(-left)]);
    assert_eq!(scores[0].penetration_count, 1, "+pi/2 turns +Z into +X, into the wall");
    assert!((scores[0].max_depth - 0.5).abs() < 1e-5);
    assert_eq!(scores[1].penetration_count, 0);
    assert!((scores[1].contact[0] - 1.5).abs() < 1e-5);

    let mut rng = rng(29);
    for _ in 0..1000 {
        let p = random_vec(&mut rng, Vec3::splat(-2.0), Vec3::splat(2.0));
        let c = Candidate {
            set: 0,
            heading: rng.random_range(-7.0..7.0),
            translation: random_vec(&mut rng, Vec3::splat(-5.0), Vec3::splat(5.0)).to_array(),
        };
        let expected = Quat::from_rotation_y(c.heading) * p + Vec3::from(c.translation);
        assert!((c.world_point(p) - expected).abs().max_element() < 1e-5, "{c:?} at {p}");
    }
}

#[test]
fn body_point_sets_check_their_shape() {
    let mut sets = BodyPointSets::default();
    assert_eq!(sets.push_set([(Vec3::ZERO, 0)]), 0);
    assert_eq!(sets.push_set([]), 1);
    assert_eq!((sets.set_count(), sets.range(0), sets.range(1)), (2, 0..1, 1..1));
    assert!(sets.check(&[Candidate { set: 1, ..Default::default() }]).is_ok());
    assert!(sets.check(&[Candidate { set: 2, ..Default::default() }]).is_err());
    sets.offsets[1] = 2;
    assert!(sets.check(&[]).is_err());
}
