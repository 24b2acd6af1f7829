//! [`Compute`], the front door to the kernels: the GPU when there is a usable one, the CPU twins
//! otherwise, and the twins again whenever the GPU fails, so every call returns a result.
//!
//! Inputs that live across calls (the scene SDF, the BPS basis) are uploaded once through
//! [`Compute::prepare_sdf`] and [`Compute::prepare_basis`].
//!
//! Natively, run the futures with [`crate::gpu::block_on`]; on the web, `.await` them.

use std::sync::{Arc, Mutex, PoisonError};

use glam::Vec3;

use super::context::GpuContext;
use super::error::GpuError;
use super::kernels::bps::{self, GpuBasis};
use super::kernels::pose_scoring;
use super::kernels::sdf_sample::{self, GpuSdf};
use crate::body::pose_scoring::{BodyPointSets, Candidate, PoseScore};
use crate::scene::SdfGrid;
use crate::scene::bps::BasisPoints;
use crate::scene::sdf_sample::SdfSample;

/// Runs the kernels on the GPU if it can, on the CPU if it must.
pub struct Compute {
    /// Taken (set to `None`) at the first device fault: a lost or broken device stays broken.
    gpu: Mutex<Option<Arc<GpuContext>>>,
    /// What retired the GPU, for the user to be told.
    fault: Mutex<Option<String>>,
}

/// An SDF grid ready for [`Compute`]: the grid for the twins, its upload when there is a GPU.
pub struct PreparedSdf<'g> {
    grid: &'g SdfGrid,
    gpu: Option<GpuSdf>,
}

impl PreparedSdf<'_> {
    pub fn grid(&self) -> &SdfGrid {
        self.grid
    }

    pub fn on_gpu(&self) -> bool {
        self.gpu.is_some()
    }
}

/// BPS basis points ready for [`Compute`].
pub struct PreparedBasis<'b> {
    basis: &'b BasisPoints,
    gpu: Option<GpuBasis>,
}

impl PreparedBasis<'_> {
    pub fn basis(&self) -> &BasisPoints {
        self.basis
    }

    pub fn on_gpu(&self) -> bool {
        self.gpu.is_some()
    }
}

impl Compute {
    /// The CPU twins only.
    pub fn cpu_only() -> Compute {
        Compute { gpu: Mutex::new(None), fault: Mutex::new(None) }
    }

    /// The GPU in `ctx` when it can run compute shaders (not WebGL2), else the CPU twins.
    pub fn with_gpu(ctx: GpuContext) -> Compute {
        if !ctx.supports_compute() {
            log::info!("{} has no compute shaders; kernels run on the CPU", ctx.describe());
            return Compute::cpu_only();
        }
        Compute { gpu: Mutex::new(Some(Arc::new(ctx))), fault: Mutex::new(None) }
    }

    /// The GPU in use, if any.
    pub fn gpu(&self) -> Option<Arc<GpuContext>> {
        self.gpu.lock().unwrap_or_else(PoisonError::into_inner).clone()
    }

    /// `"GPU: llvmpipe (LLVM 15.0.7, 256 bits) / Vulkan"` or `"CPU"`.
    pub fn backend_name(&self) -> String {
        match self.gpu() {
            Some(ctx) => format!("GPU: {}", ctx.describe()),
            None => "CPU".to_owned(),
        }
    }

    /// Uploads `grid` once for all later calls; stays CPU-only if the upload fails.
    pub async fn prepare_sdf<'g>(&self, grid: &'g SdfGrid) -> PreparedSdf<'g> {
        let gpu = match self.gpu() {
            Some(ctx) => self.settle("SDF upload", GpuSdf::new(&ctx, grid).await),
            None => None,
        };
        PreparedSdf { grid, gpu }
    }

    /// Uploads `basis` once for all later calls; stays CPU-only if the upload fails.
    pub async fn prepare_basis<'b>(&self, basis: &'b BasisPoints) -> PreparedBasis<'b> {
        let gpu = match self.gpu() {
            Some(ctx) => self.settle("BPS basis upload", GpuBasis::new(&ctx, basis).await),
            None => None,
        };
        PreparedBasis { basis, gpu }
    }

    /// See [`crate::scene::sdf_sample::cpu`].
    pub async fn sdf_sample(&self, sdf: &PreparedSdf<'_>, points: &[Vec3]) -> Vec<SdfSample> {
        if let (Some(ctx), Some(gpu_sdf)) = (self.gpu(), &sdf.gpu) {
            if let Some(samples) = self.settle("sdf_sample", sdf_sample::gpu(&ctx, gpu_sdf, points).await) {
                return samples;
            }
        }
        crate::scene::sdf_sample::cpu(sdf.grid, points)
    }

    /// See [`crate::scene::bps::cpu`].
    pub async fn bps(&self, sdf: &PreparedSdf<'_>, basis: &PreparedBasis<'_>, centres: &[Vec3]) -> Vec<f32> {
        if let (Some(ctx), Some(gpu_sdf), Some(gpu_basis)) = (self.gpu(), &sdf.gpu, &basis.gpu) {
            if let Some(features) = self.settle("bps", bps::gpu(&ctx, gpu_sdf, gpu_basis, centres).await) {
                return features;
            }
        }
        crate::scene::bps::cpu(sdf.grid, basis.basis, centres)
    }

    /// See [`crate::body::pose_scoring::cpu`] (which panics on malformed sets).
    pub async fn pose_scores(
        &self,
        sdf: &PreparedSdf<'_>,
        sets: &BodyPointSets,
        candidates: &[Candidate],
    ) -> Vec<PoseScore> {
        if let (Some(ctx), Some(gpu_sdf)) = (self.gpu(), &sdf.gpu) {
            let result = pose_scoring::gpu(&ctx, gpu_sdf, sets, candidates).await;
            if let Some(scores) = self.settle("pose_scoring", result) {
                return scores;
            }
        }
        crate::body::pose_scoring::cpu(sdf.grid, sets, candidates)
    }

    /// The GPU result, or `None` so the caller runs the twin. A device fault also retires the GPU
    /// for good, warning once; an input the GPU cannot take only sends this call to the CPU.
    /// Why the GPU was retired, once it has been (a lost device, a failed dispatch).
    pub fn fault(&self) -> Option<String> {
        self.fault.lock().unwrap_or_else(PoisonError::into_inner).clone()
    }

    fn settle<T>(&self, what: &str, result: Result<T, GpuError>) -> Option<T> {
        match result {
            Ok(value) => Some(value),
            Err(e) if e.is_device_fault() => {
                if let Some(ctx) = self.gpu.lock().unwrap_or_else(PoisonError::into_inner).take() {
                    let why =
                        format!("GPU compute failed in {what} on {}: {e}; using the CPU from now on", ctx.describe());
                    log::warn!("{why}");
                    *self.fault.lock().unwrap_or_else(PoisonError::into_inner) = Some(why);
                }
                None
            }
            Err(e) => {
                log::info!("{what} runs on the CPU: {e}");
                None
            }
        }
    }
}

impl Default for Compute {
    fn default() -> Self {
        Compute::cpu_only()
    }
}
