//! `bps`: the basis point set feature of Prokudin et al. (ICCV 2019), as the paper uses it for scenes.
//!
//! A fixed set of basis points is drawn uniformly inside the unit ball. For a query centre `c`, the
//! local cube `c ± BPS_CUBE_HALF_EXTENT` (a 2 m cube) is scaled by `1 / BPS_SCALE` so its corners
//! touch the unit sphere; basis point `b` therefore stands for the world point `c + b * BPS_SCALE`,
//! and its feature is the distance from there to the nearest surface in the same normalised units,
//! `|sdf(c + b * BPS_SCALE)| / BPS_SCALE`, with the SDF sampled by exactly the `sdf_sample` rule.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::gpu::context::GpuContext;
use crate::gpu::dispatch::{self, WORKGROUP_SIZE};
use crate::gpu::error::GpuError;
use crate::gpu::kernels::Kernel;
use crate::gpu::kernels::sdf_sample::GpuSdf;
use crate::scene::SdfGrid;

pub(crate) const SHADER: &str = include_str!("../../../shaders/bps.wgsl");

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
    /// The basis size used in the paper.
    pub const PAPER_COUNT: usize = 10_000;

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

/// The world point basis point `b` stands for around `centre`.
pub fn world_point(centre: Vec3, b: Vec3) -> Vec3 {
    centre + b * BPS_SCALE
}

/// CPU twin: features centre-major, `centres.len() * basis.len()` values, parallel over centres.
pub fn cpu(grid: &SdfGrid, basis: &BasisPoints, centres: &[Vec3]) -> Vec<f32> {
    crate::par::map(centres, |&c| {
        basis.points.iter().map(|&b| grid.sample(world_point(c, b)).abs() / BPS_SCALE).collect::<Vec<_>>()
    })
    .concat()
}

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

/// GPU version of [`cpu`]. The output is split into chunks of whole centres that fit one storage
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
