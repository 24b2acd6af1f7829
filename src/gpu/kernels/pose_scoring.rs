//! `pose_scoring`: body point sets scored against the scene SDF under many rigid placements.
//!
//! Each [`Candidate`] places one point set (body frame: root at the origin, facing +Z, heading 0)
//! in the world by `world = R_y(heading) * p + translation`, and gets a [`PoseScore`]: how many
//! points are inside geometry, how deep in total and at most, and per body part how close its
//! nearest point is to a surface (the contact term). On the GPU one workgroup scores one candidate.

use std::ops::Range;

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::gpu::context::GpuContext;
use crate::gpu::dispatch;
use crate::gpu::error::GpuError;
use crate::gpu::kernels::Kernel;
use crate::gpu::kernels::sdf_sample::GpuSdf;
use crate::scene::SdfGrid;

pub(crate) const SHADER: &str = include_str!("../../../shaders/pose_scoring.wgsl");

/// Body part labels are `0..MAX_PARTS`.
pub const MAX_PARTS: usize = 12;

/// [`PoseScore::contact`] of a part that has no points in the set.
pub const NO_CONTACT: f32 = f32::MAX;

/// Point sets in the body frame, concatenated: set `s` is `points[offsets[s]..offsets[s + 1]]`.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyPointSets {
    pub points: Vec<Vec3>,
    /// Part label (`< MAX_PARTS`) of each point.
    pub parts: Vec<u32>,
    /// Start of each set, plus the total at the end: `len = sets + 1`.
    pub offsets: Vec<u32>,
}

impl Default for BodyPointSets {
    fn default() -> Self {
        BodyPointSets { points: Vec::new(), parts: Vec::new(), offsets: vec![0] }
    }
}

impl BodyPointSets {
    /// Appends a set of `(point, part)` and returns its index.
    pub fn push_set(&mut self, points: impl IntoIterator<Item = (Vec3, u32)>) -> u32 {
        for (p, part) in points {
            self.points.push(p);
            self.parts.push(part);
        }
        self.offsets.push(self.points.len() as u32);
        (self.offsets.len() - 2) as u32
    }

    pub fn set_count(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Indices of set `s` into `points` and `parts`.
    pub fn range(&self, s: u32) -> Range<usize> {
        self.offsets[s as usize] as usize..self.offsets[s as usize + 1] as usize
    }

    /// Why these sets cannot be scored under `candidates`, if they cannot.
    pub fn check(&self, candidates: &[Candidate]) -> Result<(), String> {
        let n = self.points.len();
        if self.parts.len() != n {
            return Err(format!("{n} points but {} part labels", self.parts.len()));
        }
        if self.offsets.first() != Some(&0)
            || self.offsets.last() != Some(&(n as u32))
            || self.offsets.windows(2).any(|w| w[0] > w[1])
        {
            return Err(format!("offsets must rise from 0 to {n}"));
        }
        if let Some(part) = self.parts.iter().find(|&&p| p as usize >= MAX_PARTS) {
            return Err(format!("part label {part} is not below {MAX_PARTS}"));
        }
        if let Some(c) = candidates.iter().find(|c| c.set as usize >= self.set_count()) {
            return Err(format!("candidate names set {} of {}", c.set, self.set_count()));
        }
        Ok(())
    }
}

/// One placement of one point set.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Candidate {
    pub set: u32,
    /// Radians about +Y, right-handed: heading +pi/2 turns +Z (the facing) into +X.
    pub heading: f32,
    pub translation: [f32; 3],
}

impl Candidate {
    /// `R_y(heading) * p + translation`, as both the twin and the GPU compute it.
    pub fn world_point(&self, p: Vec3) -> Vec3 {
        let (sin, cos) = self.heading.sin_cos();
        rotate_y(p, sin, cos) + Vec3::from(self.translation)
    }
}

/// `Quat::from_rotation_y(angle) * p` from the angle's sine and cosine.
fn rotate_y(p: Vec3, sin: f32, cos: f32) -> Vec3 {
    Vec3::new(cos * p.x + sin * p.z, p.y, cos * p.z - sin * p.x)
}

/// What a candidate scores.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct PoseScore {
    /// Points with `sdf < 0`.
    pub penetration_count: u32,
    /// Sum of `-sdf` over those points (metres).
    pub penetration_depth: f32,
    /// Largest `-sdf`, 0 when nothing penetrates.
    pub max_depth: f32,
    /// Per part, the smallest `max(sdf, 0)` over its points; [`NO_CONTACT`] for parts without any.
    pub contact: [f32; MAX_PARTS],
}

impl PoseScore {
    /// The score of an empty set.
    pub const EMPTY: PoseScore =
        PoseScore { penetration_count: 0, penetration_depth: 0.0, max_depth: 0.0, contact: [NO_CONTACT; MAX_PARTS] };
}

/// CPU twin, parallel over candidates.
///
/// # Panics
/// When [`BodyPointSets::check`] rejects the input (the GPU version returns that as an error).
pub fn cpu(grid: &SdfGrid, sets: &BodyPointSets, candidates: &[Candidate]) -> Vec<PoseScore> {
    if let Err(e) = sets.check(candidates) {
        panic!("pose_scoring: {e}");
    }
    crate::par::map(candidates, |c| {
        let (sin, cos) = c.heading.sin_cos();
        let t = Vec3::from(c.translation);
        let mut score = PoseScore::EMPTY;
        for i in sets.range(c.set) {
            let d = grid.sample(rotate_y(sets.points[i], sin, cos) + t);
            if d < 0.0 {
                score.penetration_count += 1;
                score.penetration_depth += -d;
                score.max_depth = score.max_depth.max(-d);
            }
            let contact = &mut score.contact[sets.parts[i] as usize];
            *contact = contact.min(d.max(0.0));
        }
        score
    })
}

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

/// GPU version of [`cpu`]: one workgroup per candidate, candidates in chunks that fit the limits.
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

    #[test]
    fn shader_holds_max_parts() {
        assert!(SHADER.contains(&format!("const PARTS: u32 = {MAX_PARTS}u;")));
        assert!(SHADER.contains(&format!("array<f32, {MAX_PARTS}>")));
        assert!(SHADER.contains(&format!("array<f32, {}>", 64 * MAX_PARTS)));
        assert_eq!(SCORE_BYTES as usize, 12 + 4 * MAX_PARTS);
    }
}
