//! SDF queries at a batch of points: the sample type and the CPU twin of the `sdf_sample` kernel
//! (`gpu::kernels::sdf_sample`, `shaders/sdf_sample.wgsl`).

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::scene::SdfGrid;

/// Signed distance (metres, negative inside) and its gradient at one point.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct SdfSample {
    pub value: f32,
    pub gradient: [f32; 3],
}

/// CPU twin of `gpu::kernels::sdf_sample::gpu`: [`SdfGrid::sample`] and [`SdfGrid::gradient`] at every point, in parallel.
pub fn cpu(grid: &SdfGrid, points: &[Vec3]) -> Vec<SdfSample> {
    crate::par::map(points, |&p| SdfSample { value: grid.sample(p), gradient: grid.gradient(p).to_array() })
}
