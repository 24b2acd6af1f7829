//! Pose scoring on the CPU: body point sets against the scene SDF under many rigid placements, the
//! twin of the GPU kernel `gpu::kernels::pose_scoring` (`shaders/pose_scoring.wgsl`).
//!
//! Each [`Candidate`] places one point set (body frame: root at the origin, facing +Z, heading 0)
//! in the world by `world = R_y(heading) * p + translation`, and gets a [`PoseScore`]: how many
//! points are inside geometry, how deep in total and at most, and per body part how close its
//! nearest point is to a surface (the contact term).

use std::ops::Range;

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::scene::SdfGrid;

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

/// CPU twin of `gpu::kernels::pose_scoring::gpu`, parallel over candidates.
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
