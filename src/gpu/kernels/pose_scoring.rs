//! `pose_scoring` on the GPU: one workgroup scores one candidate. The query types and the CPU twin
//! live beside the body points in [`crate::body::pose_scoring`].

use bytemuck::{Pod, Zeroable};

use crate::body::pose_scoring::{BodyPointSets, Candidate, PoseScore};
use crate::gpu::context::GpuContext;
use crate::gpu::dispatch;
use crate::gpu::error::GpuError;
use crate::gpu::kernels::Kernel;
use crate::gpu::kernels::sdf_sample::GpuSdf;

pub(crate) const SHADER: &str = include_str!("../../../shaders/pose_scoring.wgsl");

/// The WGSL `BodyPoint`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuPoint {
    p: [f32; 3],
    part: u32,
}

/// The WGSL `Candidate`: the set resolved to its range, the heading to the twin's sine and cosine
/// (WGSL's `sin`/`cos` are allowed to be far less accurate than the CPU's).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuCandidate {
    start: u32,
    end: u32,
    cos: f32,
    sin: f32,
    translation: [f32; 3],
    _pad: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Params {
    count: u32,
    _pad: [u32; 3],
}

const SCORE_BYTES: u64 = size_of::<PoseScore>() as u64;
const CANDIDATE_BYTES: u64 = size_of::<GpuCandidate>() as u64;

/// GPU version of [`crate::body::pose_scoring::cpu`]: one workgroup per candidate, candidates in chunks that fit the limits.
pub async fn gpu(
    ctx: &GpuContext,
    sdf: &GpuSdf,
    sets: &BodyPointSets,
    candidates: &[Candidate],
) -> Result<Vec<PoseScore>, GpuError> {
    const K: Kernel = Kernel::PoseScoring;
    sets.check(candidates).map_err(GpuError::InvalidInput)?;
    if candidates.is_empty() {
        return Ok(Vec::new());
    }
    let points: Vec<GpuPoint> =
        sets.points.iter().zip(&sets.parts).map(|(p, &part)| GpuPoint { p: p.to_array(), part }).collect();
    let point_bytes: &[u8] = bytemuck::cast_slice(&points);
    dispatch::check_fits(ctx, "the body point sets", point_bytes.len() as u64)?;
    let chunk = dispatch::chunk_items(ctx, SCORE_BYTES.max(CANDIDATE_BYTES), 1).min(candidates.len());
    let out_bytes = chunk as u64 * SCORE_BYTES;
    let (buffers, errors) = dispatch::scoped(ctx, K.name(), || {
        let params = dispatch::uniform_init(ctx, "pose params", bytemuck::bytes_of(&Params::zeroed()));
        let points = dispatch::storage_init(ctx, "pose points", point_bytes);
        let input = dispatch::buffer(
            ctx,
            "pose candidates",
            chunk as u64 * CANDIDATE_BYTES,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        );
        let output =
            dispatch::buffer(ctx, "pose out", out_bytes, wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC);
        let staging = dispatch::buffer(
            ctx,
            "pose staging",
            out_bytes,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        let bind_group = dispatch::bind_group(ctx, K, &[&sdf.info, &sdf.values, &params, &points, &input, &output]);
        (params, points, input, output, staging, bind_group)
    });
    errors.await?;
    // `_points` is only read through the bind group, but stays owned for the whole call.
    let (params, _points, input, output, staging, bind_group) = buffers;

    let mut scores = Vec::with_capacity(candidates.len());
    for part in candidates.chunks(chunk) {
        let gpu_candidates: Vec<GpuCandidate> = part
            .iter()
            .map(|c| {
                let (sin, cos) = c.heading.sin_cos();
                let range = sets.range(c.set);
                GpuCandidate {
                    start: range.start as u32,
                    end: range.end as u32,
                    cos,
                    sin,
                    translation: c.translation,
                    _pad: 0,
                }
            })
            .collect();
        let count = part.len() as u32;
        let bytes = u64::from(count) * SCORE_BYTES;
        let (submission, errors) = dispatch::scoped(ctx, K.name(), || {
            ctx.queue.write_buffer(&params, 0, bytemuck::bytes_of(&Params { count, _pad: [0; 3] }));
            ctx.queue.write_buffer(&input, 0, bytemuck::cast_slice(&gpu_candidates));
            dispatch::dispatch(ctx, K, &bind_group, count, &output, &staging, bytes)
        });
        errors.await?;
        scores.extend(dispatch::read_back::<PoseScore>(ctx, K, &staging, bytes, submission).await?);
    }
    Ok(scores)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::pose_scoring::MAX_PARTS;

    #[test]
    fn shader_holds_max_parts() {
        assert!(SHADER.contains(&format!("const PARTS: u32 = {MAX_PARTS}u;")));
        assert!(SHADER.contains(&format!("array<f32, {MAX_PARTS}>")));
        assert!(SHADER.contains(&format!("array<f32, {}>", 64 * MAX_PARTS)));
        assert_eq!(SCORE_BYTES as usize, 12 + 4 * MAX_PARTS);
    }
}
