//! `sdf_sample` on the GPU: signed distance and its gradient at a batch of points; the sample type
//! and the CPU twin are [`crate::scene::sdf_sample`].
//!
//! Value = [`SdfGrid::sample`], gradient = [`SdfGrid::gradient`] (central differences of half a
//! voxel), on the GPU and in the CPU twin alike. The grid is uploaded once as a [`GpuSdf`], which the
//! `bps` and `pose_scoring` kernels bind too.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::gpu::context::GpuContext;
use crate::gpu::dispatch::{self, WORKGROUP_SIZE};
use crate::gpu::error::GpuError;
use crate::gpu::kernels::Kernel;
use crate::scene::SdfGrid;
use crate::scene::sdf_sample::SdfSample;

pub(crate) const SHADER: &str = include_str!("../../../shaders/sdf_sample.wgsl");

/// The `SdfInfo` uniform of the WGSL (`vec3` + scalar pairs pack into 32 bytes).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct SdfInfo {
    origin: [f32; 3],
    voxel: f32,
    dims: [u32; 3],
    _pad: u32,
}

/// An [`SdfGrid`] on the GPU: its geometry uniform and its values, bound at bindings 0 and 1 of
/// every kernel that samples the field. Upload once, reuse across calls.
pub struct GpuSdf {
    pub(crate) info: wgpu::Buffer,
    pub(crate) values: wgpu::Buffer,
}

impl GpuSdf {
    pub async fn new(ctx: &GpuContext, grid: &SdfGrid) -> Result<GpuSdf, GpuError> {
        let cells = grid.dims.x as u64 * grid.dims.y as u64 * grid.dims.z as u64;
        if cells == 0 || grid.values.len() as u64 != cells {
            return Err(GpuError::InvalidInput(format!(
                "SDF grid of dims {} holds {} values",
                grid.dims,
                grid.values.len()
            )));
        }
        dispatch::check_fits(ctx, "the SDF grid", cells * 4)?;
        let info = SdfInfo { origin: grid.origin.to_array(), voxel: grid.voxel, dims: grid.dims.to_array(), _pad: 0 };
        let (sdf, errors) = dispatch::scoped(ctx, "SDF upload", || GpuSdf {
            info: dispatch::uniform_init(ctx, "sdf info", bytemuck::bytes_of(&info)),
            values: dispatch::storage_init(ctx, "sdf values", bytemuck::cast_slice(&grid.values)),
        });
        errors.await?;
        Ok(sdf)
    }
}

/// Per-chunk parameters (a uniform, so padded to 16 bytes).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Params {
    count: u32,
    _pad: [u32; 3],
}

const POINT_BYTES: u64 = size_of::<Vec3>() as u64;
const SAMPLE_BYTES: u64 = size_of::<SdfSample>() as u64;

/// GPU version of [`crate::scene::sdf_sample::cpu`], in chunks that fit the device's buffer limits.
pub async fn gpu(ctx: &GpuContext, sdf: &GpuSdf, points: &[Vec3]) -> Result<Vec<SdfSample>, GpuError> {
    const K: Kernel = Kernel::SdfSample;
    if points.is_empty() {
        return Ok(Vec::new());
    }
    let chunk = dispatch::chunk_items(ctx, SAMPLE_BYTES.max(POINT_BYTES), WORKGROUP_SIZE).min(points.len());
    let out_bytes = chunk as u64 * SAMPLE_BYTES;
    let (buffers, errors) = dispatch::scoped(ctx, K.name(), || {
        let params = dispatch::uniform_init(ctx, "sdf_sample params", bytemuck::bytes_of(&Params::zeroed()));
        let input = dispatch::buffer(
            ctx,
            "sdf_sample points",
            chunk as u64 * POINT_BYTES,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        );
        let output = dispatch::buffer(
            ctx,
            "sdf_sample out",
            out_bytes,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        );
        let staging = dispatch::buffer(
            ctx,
            "sdf_sample staging",
            out_bytes,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        let bind_group = dispatch::bind_group(ctx, K, &[&sdf.info, &sdf.values, &params, &input, &output]);
        (params, input, output, staging, bind_group)
    });
    errors.await?;
    let (params, input, output, staging, bind_group) = buffers;

    let mut samples = Vec::with_capacity(points.len());
    for part in points.chunks(chunk) {
        let bytes = part.len() as u64 * SAMPLE_BYTES;
        let (submission, errors) = dispatch::scoped(ctx, K.name(), || {
            let count = part.len() as u32;
            ctx.queue.write_buffer(&params, 0, bytemuck::bytes_of(&Params { count, _pad: [0; 3] }));
            ctx.queue.write_buffer(&input, 0, bytemuck::cast_slice(part));
            dispatch::dispatch(ctx, K, &bind_group, count.div_ceil(WORKGROUP_SIZE), &output, &staging, bytes)
        });
        errors.await?;
        samples.extend(dispatch::read_back::<SdfSample>(ctx, K, &staging, bytes, submission).await?);
    }
    Ok(samples)
}
