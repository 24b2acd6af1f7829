//! `bps` on the GPU: the basis point set features of [`crate::scene::bps`], one thread per
//! (centre, basis point).

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::gpu::context::GpuContext;
use crate::gpu::dispatch::{self, WORKGROUP_SIZE};
use crate::gpu::error::GpuError;
use crate::gpu::kernels::Kernel;
use crate::gpu::kernels::sdf_sample::GpuSdf;
use crate::scene::bps::{BPS_SCALE, BasisPoints};

pub(crate) const SHADER: &str = include_str!("../../../shaders/bps.wgsl");

/// Basis points on the GPU; upload once, reuse across calls.
pub struct GpuBasis {
    points: wgpu::Buffer,
    count: u32,
}

impl GpuBasis {
    pub async fn new(ctx: &GpuContext, basis: &BasisPoints) -> Result<GpuBasis, GpuError> {
        let count = u32::try_from(basis.len())
            .map_err(|_| GpuError::InvalidInput(format!("{} basis points is too many", basis.len())))?;
        let bytes: &[u8] = bytemuck::cast_slice(basis.points());
        dispatch::check_fits(ctx, "the BPS basis", bytes.len() as u64)?;
        let (points, errors) =
            dispatch::scoped(ctx, "BPS basis upload", || dispatch::storage_init(ctx, "bps basis", bytes));
        errors.await?;
        Ok(GpuBasis { points, count })
    }

    pub fn len(&self) -> usize {
        self.count as usize
    }

    pub fn is_empty(&self) -> bool {
        self.count == 0
    }
}

/// Per-chunk parameters; the layout of the WGSL `Params`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Params {
    basis_count: u32,
    centre_offset: u32,
    centre_count: u32,
    scale: f32,
}

/// GPU version of [`crate::scene::bps::cpu`]. The output is split into chunks of whole centres that fit one storage
/// binding, so 10^4 centres x 10^4 basis points (400 MB) runs on any device.
pub async fn gpu(ctx: &GpuContext, sdf: &GpuSdf, basis: &GpuBasis, centres: &[Vec3]) -> Result<Vec<f32>, GpuError> {
    const K: Kernel = Kernel::Bps;
    let per_centre = basis.len();
    if centres.is_empty() || per_centre == 0 {
        return Ok(Vec::new());
    }
    let centres_per_chunk = (dispatch::chunk_items(ctx, 4, WORKGROUP_SIZE) / per_centre).min(centres.len());
    // Chunks hold whole centres, so one centre's features must fit a binding.
    if centres_per_chunk == 0 {
        let limit = ctx.max_binding_bytes();
        return Err(GpuError::TooLarge { what: "one centre's BPS features", bytes: per_centre as u64 * 4, limit });
    }
    let centre_bytes: &[u8] = bytemuck::cast_slice(centres);
    dispatch::check_fits(ctx, "the BPS centres", centre_bytes.len() as u64)?;
    let out_bytes = (centres_per_chunk * per_centre * 4) as u64;
    let (buffers, errors) = dispatch::scoped(ctx, K.name(), || {
        let params = dispatch::uniform_init(ctx, "bps params", bytemuck::bytes_of(&Params::zeroed()));
        let centres = dispatch::storage_init(ctx, "bps centres", centre_bytes);
        let output =
            dispatch::buffer(ctx, "bps out", out_bytes, wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC);
        let staging = dispatch::buffer(
            ctx,
            "bps staging",
            out_bytes,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        );
        let bind_group =
            dispatch::bind_group(ctx, K, &[&sdf.info, &sdf.values, &params, &basis.points, &centres, &output]);
        (params, centres, output, staging, bind_group)
    });
    errors.await?;
    // `_centres` is only read through the bind group, but stays owned for the whole call.
    let (params, _centres, output, staging, bind_group) = buffers;

    let mut features = Vec::with_capacity(centres.len() * per_centre);
    for offset in (0..centres.len()).step_by(centres_per_chunk) {
        let count = centres_per_chunk.min(centres.len() - offset);
        let items = (count * per_centre) as u32;
        let bytes = u64::from(items) * 4;
        let (submission, errors) = dispatch::scoped(ctx, K.name(), || {
            let p = Params {
                basis_count: basis.count,
                centre_offset: offset as u32,
                centre_count: count as u32,
                scale: BPS_SCALE,
            };
            ctx.queue.write_buffer(&params, 0, bytemuck::bytes_of(&p));
            dispatch::dispatch(ctx, K, &bind_group, items.div_ceil(WORKGROUP_SIZE), &output, &staging, bytes)
        });
        errors.await?;
        features.extend(dispatch::read_back::<f32>(ctx, K, &staging, bytes, submission).await?);
    }
    Ok(features)
}
