//! Signed distance field on a regular voxel grid: the scene as the body sees it.
//!
//! Values are stored at voxel centres `origin + (i, j, k) * voxel`, x fastest. Negative is inside.
//! Sampling is trilinear; a point outside the grid takes the value at the nearest point of the grid
//! box plus its distance to that box (an upper bound that keeps the field continuous). The GPU kernel
//! `sdf_sample` and [`SdfGrid::sample`] implement exactly this rule.

use glam::{UVec3, Vec3};

#[derive(Clone, Debug)]
pub struct SdfGrid {
    /// Centre of voxel (0, 0, 0).
    pub origin: Vec3,
    /// Edge length of a voxel in metres.
    pub voxel: f32,
    pub dims: UVec3,
    /// `dims.x * dims.y * dims.z` values, index `x + dims.x * (y + dims.y * z)`.
    pub values: Vec<f32>,
}

impl SdfGrid {
    pub fn index(&self, x: u32, y: u32, z: u32) -> usize {
        (x + self.dims.x * (y + self.dims.y * z)) as usize
    }

    pub fn at(&self, x: u32, y: u32, z: u32) -> f32 {
        self.values[self.index(x, y, z)]
    }

    pub fn voxel_center(&self, x: u32, y: u32, z: u32) -> Vec3 {
        self.origin + Vec3::new(x as f32, y as f32, z as f32) * self.voxel
    }

    /// Far corner (centre of the last voxel).
    pub fn max_corner(&self) -> Vec3 {
        self.origin + (self.dims - UVec3::ONE).as_vec3() * self.voxel
    }

    /// Trilinear signed distance at `p`.
    pub fn sample(&self, p: Vec3) -> f32 {
        let q = p.clamp(self.origin, self.max_corner());
        let outside = (p - q).length();
        let g = (q - self.origin) / self.voxel;
        // `g` is never negative (q is clamped to the grid), so truncation is the floor: `floor()`
        // is a libm call here and was 7 % of a program's time, the sampling itself 47 %.
        let i0 = g.as_uvec3().min(self.dims.saturating_sub(UVec3::splat(2)));
        let f = (g - i0.as_vec3()).clamp(Vec3::ZERO, Vec3::ONE);
        let i1 = (i0 + UVec3::ONE).min(self.dims - UVec3::ONE);
        // The eight corners as one base index and a step per axis (0 where the grid is one voxel thick).
        let base = self.index(i0.x, i0.y, i0.z);
        let (sx, sy, sz) = (
            (i1.x - i0.x) as usize,
            ((i1.y - i0.y) * self.dims.x) as usize,
            ((i1.z - i0.z) * self.dims.x * self.dims.y) as usize,
        );
        let v = &self.values;
        let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
        let c00 = lerp(v[base], v[base + sx], f.x);
        let c10 = lerp(v[base + sy], v[base + sy + sx], f.x);
        let c01 = lerp(v[base + sz], v[base + sz + sx], f.x);
        let c11 = lerp(v[base + sz + sy], v[base + sz + sy + sx], f.x);
        lerp(lerp(c00, c10, f.y), lerp(c01, c11, f.y), f.z) + outside
    }

    /// Gradient of [`SdfGrid::sample`] by central differences of half a voxel.
    pub fn gradient(&self, p: Vec3) -> Vec3 {
        let h = 0.5 * self.voxel;
        let d = |e: Vec3| (self.sample(p + e) - self.sample(p - e)) / (2.0 * h);
        Vec3::new(d(Vec3::X * h), d(Vec3::Y * h), d(Vec3::Z * h))
    }
}
