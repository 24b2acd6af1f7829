//! The motion post-optimisation of supplement 1.3: feet on the floor and not sliding while in contact,
//! no scene penetration, smoothness; Adam, 100 iterations, learning rate 1e-2.
//!
//! The variables are a per-frame correction of the root translation and heading (the body moves
//! rigidly with them, so every term has an exact gradient from the SDF's gradient); joint rotations
//! are left to the networks. Planted feet are then pinned by the same two-bone IK foot lock the
//! retargeting uses, which removes the residual sliding the rigid correction cannot.

use glam::{Quat, Vec3};
use serde::Serialize;

use crate::body::{BodyModel, BodyPart, Pose};
use crate::motion::{feet, ik};
use crate::scene::SceneAnalysis;

#[derive(Clone, Debug)]
pub struct RefineOptions {
    pub iterations: usize,
    pub lr: f32,
    pub penetration: f32,
    pub foot_floor: f32,
    pub foot_slide: f32,
    pub smooth: f32,
}

impl Default for RefineOptions {
    fn default() -> Self {
        RefineOptions {
            iterations: 100,
            lr: 1e-2,
            penetration: 10.0,
            foot_floor: 10.0,
            foot_slide: 10.0,
            smooth: 100.0,
        }
    }
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct RefineReport {
    /// Objective per iteration (before each step).
    pub losses: Vec<f32>,
    pub iterations: usize,
}

/// Per frame: body points in the body frame (root over the origin, heading removed) and labels.
struct Frame {
    local: Vec<(Vec3, u32)>,
    base: Vec3,
    heading: f32,
}

struct Adam {
    m: Vec<f32>,
    v: Vec<f32>,
    t: i32,
}

impl Adam {
    fn step(&mut self, x: &mut [f32], g: &[f32], lr: f32) {
        let (b1, b2, eps) = (0.9f32, 0.999f32, 1e-8f32);
        self.t += 1;
        for i in 0..x.len() {
            self.m[i] = b1 * self.m[i] + (1.0 - b1) * g[i];
            self.v[i] = b2 * self.v[i] + (1.0 - b2) * g[i] * g[i];
            let mh = self.m[i] / (1.0 - b1.powi(self.t));
            let vh = self.v[i] / (1.0 - b2.powi(self.t));
            x[i] -= lr * mh / (vh.sqrt() + eps);
        }
    }
}

const FEET: [u32; 2] = [BodyPart::LeftFoot as u32, BodyPart::RightFoot as u32];

/// Objective and gradient over `x` = per frame (dx, dy, dz, dheading).
fn objective(
    analysis: &SceneAnalysis,
    frames: &[Frame],
    contacts: &[[bool; 2]],
    o: &RefineOptions,
    x: &[f32],
) -> (f32, Vec<f32>) {
    let n = frames.len();
    let floor = analysis.floor.height;
    let mut value = 0.0;
    let mut g = vec![0.0f32; x.len()];
    // Foot centroids per frame (for sliding) and their gradients are rigid: d/dx = identity.
    let mut foot_centre = vec![[Vec3::ZERO; 2]; n];
    for (t, f) in frames.iter().enumerate() {
        let d = Vec3::new(x[4 * t], x[4 * t + 1], x[4 * t + 2]);
        let h = f.heading + x[4 * t + 3];
        let r = Quat::from_rotation_y(h);
        let (s, c) = h.sin_cos();
        let points = f.local.len().max(1) as f32;
        let mut lowest = [f32::INFINITY; 2];
        let mut count = [0usize; 2];
        for (q, label) in &f.local {
            let p = r * *q + f.base + d;
            let dp_dh = Vec3::new(-q.x * s + q.z * c, 0.0, -q.x * c - q.z * s);
            let sd = analysis.sdf.sample(p);
            if sd < 0.0 {
                let grad = analysis.sdf.gradient(p);
                let k = o.penetration * 2.0 * sd / points;
                value += o.penetration * sd * sd / points;
                g[4 * t] += k * grad.x;
                g[4 * t + 1] += k * grad.y;
                g[4 * t + 2] += k * grad.z;
                g[4 * t + 3] += k * grad.dot(dp_dh);
            }
            if let Some(side) = FEET.iter().position(|l| l == label) {
                lowest[side] = lowest[side].min(p.y);
                foot_centre[t][side] += p;
                count[side] += 1;
            }
        }
        for side in 0..2 {
            foot_centre[t][side] /= count[side].max(1) as f32;
            if contacts[t][side] && lowest[side].is_finite() {
                let e = lowest[side] - floor;
                value += o.foot_floor * e * e;
                g[4 * t + 1] += o.foot_floor * 2.0 * e;
            }
        }
    }
    for t in 0..n.saturating_sub(1) {
        for side in 0..2 {
            if contacts[t][side] && contacts[t + 1][side] {
                let mut d = foot_centre[t + 1][side] - foot_centre[t][side];
                d.y = 0.0;
                value += o.foot_slide * d.length_squared();
                for (k, sign) in [(t + 1, 1.0), (t, -1.0)] {
                    g[4 * k] += sign * o.foot_slide * 2.0 * d.x;
                    g[4 * k + 2] += sign * o.foot_slide * 2.0 * d.z;
                }
            }
        }
    }
    // Smoothness: second differences of the corrections.
    for t in 1..n.saturating_sub(1) {
        for k in 0..4 {
            let a = x[4 * (t - 1) + k] - 2.0 * x[4 * t + k] + x[4 * (t + 1) + k];
            value += o.smooth * a * a;
            g[4 * (t - 1) + k] += o.smooth * 2.0 * a;
            g[4 * t + k] -= o.smooth * 4.0 * a;
            g[4 * (t + 1) + k] += o.smooth * 2.0 * a;
        }
    }
    (value, g)
}

/// Refines `poses` in place (root translation and heading per frame, then the foot lock).
pub fn refine(
    model: &BodyModel,
    analysis: &SceneAnalysis,
    poses: &mut [Pose],
    contacts: &[[bool; 2]],
    o: &RefineOptions,
) -> RefineReport {
    if poses.is_empty() {
        return RefineReport::default();
    }
    let frames: Vec<Frame> = poses
        .iter()
        .map(|p| Frame { local: model.point_set(p), base: Vec3::new(p.root.x, 0.0, p.root.z), heading: p.heading() })
        .collect();
    let mut x = vec![0.0f32; 4 * poses.len()];
    let mut adam = Adam { m: vec![0.0; x.len()], v: vec![0.0; x.len()], t: 0 };
    let mut losses = Vec::with_capacity(o.iterations + 1);
    for _ in 0..o.iterations {
        let (value, g) = objective(analysis, &frames, contacts, o, &x);
        losses.push(value);
        adam.step(&mut x, &g, o.lr);
    }
    losses.push(objective(analysis, &frames, contacts, o, &x).0);
    for (t, p) in poses.iter_mut().enumerate() {
        let turned = p.with_heading(frames[t].heading + x[4 * t + 3]);
        *p = Pose { root: p.root + Vec3::new(x[4 * t], x[4 * t + 1], x[4 * t + 2]), rotations: turned.rotations };
    }
    let skel = &model.skeleton;
    let tracks = feet::on_floor(skel, poses, analysis.floor.height);
    ik::lock_feet(skel, poses, &tracks, 3);
    RefineReport { losses, iterations: o.iterations }
}
