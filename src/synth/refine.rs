//! The motion post-optimisation of supplement 1.3: feet on the floor and not sliding while in contact,
//! no scene penetration, smoothness; Adam, 100 iterations, learning rate 1e-2.
//!
//! The variables are a per-frame correction of the root translation and heading (the body moves
//! rigidly with them, so every term has an exact gradient from the SDF's gradient); joint rotations
//! are left to the networks. Planted feet are then pinned by the same two-bone IK foot lock the
//! retargeting uses, which removes the residual sliding the rigid correction cannot; the soles are
//! lifted out of the floor ([`super::soles`]) and the hands out of the furniture ([`super::hands`]).

use glam::{Quat, Vec3};
use serde::Serialize;

use super::limbs;
use crate::body::{BodyModel, BodyPart, Pose};
use crate::motion::{feet, ik};
use crate::scene::SceneAnalysis;

#[derive(Clone, Debug)]
pub struct RefineOptions {
    pub iterations: usize,
    pub lr: f32,
    /// Weight of the penetration term. Measured on the default scene's 20 programs (non-collision w/
    /// opt): 10 gave 0.9947 (bodies left 2-3 cm in door jambs and sofas), 100 0.9955, 300 0.9963 with
    /// no other figure worse, 1000 0.9970 but root speed jumps of 0.74 m/s (real clips: 0.54).
    pub penetration: f32,
    pub foot_floor: f32,
    pub foot_slide: f32,
    pub smooth: f32,
    /// Weight of the resting frames' (sitting, lying and the way into and out of them) contact with
    /// the surface under them: the lowest of the pelvis, back, thigh and head points over an upward
    /// surface within [`NEAR`] is brought down onto it. An entry clip warped onto the anchor carries
    /// the clip's own height over its surface, which left bodies 2-5 cm over a bed or seat.
    pub rest: f32,
    pub anchor: f32,
}

impl Default for RefineOptions {
    fn default() -> Self {
        RefineOptions {
            iterations: 100,
            lr: 1e-2,
            penetration: 300.0,
            foot_floor: 10.0,
            foot_slide: 10.0,
            smooth: 100.0,
            rest: 30.0,
            anchor: 100.0,
        }
    }
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct RefineReport {
    /// Objective per iteration (before each step).
    pub losses: Vec<f32>,
    pub iterations: usize,
}

impl RefineReport {
    /// With the report of another stretch of the same motion: the objectives summed per iteration.
    pub fn add(&mut self, other: RefineReport) {
        if self.losses.is_empty() {
            *self = other;
            return;
        }
        for (a, b) in self.losses.iter_mut().zip(&other.losses) {
            *a += b;
        }
    }
}

/// Per frame: body points in the body frame (root over the origin, heading removed) and labels.
struct Frame {
    local: Vec<(Vec3, u32)>,
    /// Indices into `local` of the foot points, with their side.
    feet: Vec<(usize, usize)>,
    base: Vec3,
    heading: f32,
    /// Largest horizontal distance of a point from the root: how far a heading change moves a point.
    reach: f32,
}

/// Only points that may penetrate are sampled: those within [`NEAR`] of a surface when the set was
/// taken. The trilinear SDF changes by at most sqrt(3) per metre, so a point farther than that stays
/// outside while its frame moves less than [`NEAR`] / 2, and the set is retaken then: the objective is
/// exact, not an approximation.
const NEAR: f32 = 0.1;

struct Near {
    /// The frame's correction (dx, dy, dz, dheading) when the set was taken.
    at: [f32; 4],
    points: Vec<u32>,
}

impl Frame {
    fn world(&self, q: Vec3, x: &[f32]) -> Vec3 {
        Quat::from_rotation_y(self.heading + x[3]) * q + self.base + Vec3::new(x[0], x[1], x[2])
    }

    /// An upper bound on how far any point moved between corrections `a` and `b`.
    fn moved(&self, a: &[f32], b: &[f32]) -> f32 {
        Vec3::new(a[0] - b[0], a[1] - b[1], a[2] - b[2]).length() + (a[3] - b[3]).abs() * self.reach
    }

    fn near(&self, analysis: &SceneAnalysis, x: &[f32]) -> Near {
        let points = (0..self.local.len() as u32)
            .filter(|&i| analysis.sdf.sample(self.world(self.local[i as usize].0, x)) < NEAR)
            .collect();
        Near { at: [x[0], x[1], x[2], x[3]], points }
    }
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

/// What a body rests on a seat or bed with.
const RESTING: [u32; 5] = [
    BodyPart::Pelvis as u32,
    BodyPart::Back as u32,
    BodyPart::LeftThigh as u32,
    BodyPart::RightThigh as u32,
    BodyPart::Head as u32,
];

/// Gap (m) left between a resting body and its surface: the SDF's own blur at 5 cm voxels.
const REST_GAP: f32 = 0.005;

/// SDF gradient's least upward component for a surface to count as under the body.
const UNDER: f32 = 0.7;

/// One frame's own terms (penetration, feet on the floor) and its foot centroids for sliding.
struct FrameTerms {
    value: f32,
    grad: [f32; 4],
    foot_centre: [Vec3; 2],
    /// d foot_centre / d heading.
    foot_turn: [Vec3; 2],
}

fn frame_terms(
    analysis: &SceneAnalysis,
    f: &Frame,
    near: &Near,
    contact: [bool; 2],
    resting: bool,
    o: &RefineOptions,
    x: &[f32],
) -> FrameTerms {
    let mut t = FrameTerms { value: 0.0, grad: [0.0; 4], foot_centre: [Vec3::ZERO; 2], foot_turn: [Vec3::ZERO; 2] };
    let (s, c) = (f.heading + x[3]).sin_cos();
    let turn = |q: Vec3| Vec3::new(-q.x * s + q.z * c, 0.0, -q.x * c - q.z * s);
    let points = f.local.len().max(1) as f32;
    // (gap, d gap / d dy) of the lowest resting point over a surface under it.
    let mut rest = (f32::INFINITY, 0.0);
    for &i in &near.points {
        let (q, part) = f.local[i as usize];
        let p = f.world(q, x);
        let sd = analysis.sdf.sample(p);
        if resting && sd > 0.0 && sd < rest.0 && RESTING.contains(&part) {
            let up = analysis.sdf.gradient(p).y;
            if up > UNDER {
                rest = (sd, up);
            }
        }
        if sd < 0.0 {
            let dp_dh = turn(q);
            let grad = analysis.sdf.gradient(p);
            let k = o.penetration * 2.0 * sd / points;
            t.value += o.penetration * sd * sd / points;
            t.grad[0] += k * grad.x;
            t.grad[1] += k * grad.y;
            t.grad[2] += k * grad.z;
            t.grad[3] += k * grad.dot(dp_dh);
        }
    }
    if rest.0 > REST_GAP && rest.0 < NEAR {
        let e = rest.0 - REST_GAP;
        t.value += o.rest * e * e;
        t.grad[1] += o.rest * 2.0 * e * rest.1;
    }
    let mut lowest = [f32::INFINITY; 2];
    let mut count = [0usize; 2];
    for &(i, side) in &f.feet {
        let q = f.local[i].0;
        let p = f.world(q, x);
        lowest[side] = lowest[side].min(p.y);
        t.foot_centre[side] += p;
        t.foot_turn[side] += turn(q);
        count[side] += 1;
    }
    for side in 0..2 {
        t.foot_centre[side] /= count[side].max(1) as f32;
        t.foot_turn[side] /= count[side].max(1) as f32;
        if contact[side] && lowest[side].is_finite() {
            let e = lowest[side] - analysis.floor.height;
            t.value += o.foot_floor * e * e;
            t.grad[1] += o.foot_floor * 2.0 * e;
        }
    }
    t
}

/// Objective and gradient over `x` = per frame (dx, dy, dz, dheading). Retakes the near-point set of
/// every frame that has moved too far since it was taken.
fn objective(
    analysis: &SceneAnalysis,
    frames: &[Frame],
    near: &mut [Near],
    contacts: &[[bool; 2]],
    resting: &[bool],
    o: &RefineOptions,
    x: &[f32],
) -> (f32, Vec<f32>) {
    let n = frames.len();
    let terms = crate::par::map_range(n, |t| {
        let (f, xt) = (&frames[t], &x[4 * t..4 * t + 4]);
        let fresh = (f.moved(xt, &near[t].at) >= 0.5 * NEAR).then(|| f.near(analysis, xt));
        let rests = resting.get(t).copied().unwrap_or(false);
        let terms = frame_terms(analysis, f, fresh.as_ref().unwrap_or(&near[t]), contacts[t], rests, o, xt);
        (terms, fresh)
    });
    let mut value = 0.0;
    let mut g = vec![0.0f32; x.len()];
    let mut feet = Vec::with_capacity(n);
    for (t, (terms, fresh)) in terms.into_iter().enumerate() {
        value += terms.value;
        g[4 * t..4 * t + 4].copy_from_slice(&terms.grad);
        feet.push((terms.foot_centre, terms.foot_turn));
        if let Some(fresh) = fresh {
            near[t] = fresh;
        }
    }
    for t in 0..n.saturating_sub(1) {
        for side in 0..2 {
            if contacts[t][side] && contacts[t + 1][side] {
                let mut d = feet[t + 1].0[side] - feet[t].0[side];
                d.y = 0.0;
                value += o.foot_slide * d.length_squared();
                for (k, sign) in [(t + 1, 1.0), (t, -1.0)] {
                    let k2 = sign * o.foot_slide * 2.0;
                    g[4 * k] += k2 * d.x;
                    g[4 * k + 2] += k2 * d.z;
                    g[4 * k + 3] += k2 * d.dot(feet[k].1[side]);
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

/// The anchored frames' term: `weight` times their squared corrections.
fn hold_anchors(value: &mut f32, g: &mut [f32], anchored: &[bool], weight: f32, x: &[f32]) {
    for (t, _) in anchored.iter().enumerate().filter(|(_, a)| **a) {
        for k in 4 * t..(4 * t + 4).min(x.len()) {
            *value += weight * x[k] * x[k];
            g[k] += 2.0 * weight * x[k];
        }
    }
}

fn frame(model: &BodyModel, pose: &Pose) -> Frame {
    let local = model.point_set(pose);
    let feet = local
        .iter()
        .enumerate()
        .filter_map(|(i, (_, label))| FEET.iter().position(|l| l == label).map(|side| (i, side)))
        .collect();
    let reach = local.iter().map(|(q, _)| q.x.hypot(q.z)).fold(0.0, f32::max);
    Frame { local, feet, base: Vec3::new(pose.root.x, 0.0, pose.root.z), heading: pose.heading(), reach }
}

/// Refines `poses` in place (root translation and heading per frame, then the foot lock). `resting`
/// marks the frames that rest on a seat or bed (shorter than `poses`: the rest do not). `stop` is
/// polled every iteration: when it says so, `poses` stay as they were and the result is `None`.
#[allow(clippy::too_many_arguments)]
pub fn refine(
    model: &BodyModel,
    analysis: &SceneAnalysis,
    poses: &mut [Pose],
    contacts: &[[bool; 2]],
    anchored: &[bool],
    resting: &[bool],
    o: &RefineOptions,
    stop: &dyn Fn() -> bool,
) -> Option<RefineReport> {
    if poses.is_empty() {
        return Some(RefineReport::default());
    }
    let frames: Vec<Frame> = crate::par::map(poses, |p| frame(model, p));
    let mut x = vec![0.0f32; 4 * poses.len()];
    let mut near: Vec<Near> = crate::par::map_range(frames.len(), |t| frames[t].near(analysis, &x[4 * t..4 * t + 4]));
    let mut adam = Adam { m: vec![0.0; x.len()], v: vec![0.0; x.len()], t: 0 };
    let mut losses = Vec::with_capacity(o.iterations + 1);
    for _ in 0..o.iterations {
        if stop() {
            return None;
        }
        let (mut value, mut g) = objective(analysis, &frames, &mut near, contacts, resting, o, &x);
        hold_anchors(&mut value, &mut g, anchored, o.anchor, &x);
        losses.push(value);
        adam.step(&mut x, &g, o.lr);
    }
    let (mut last, mut g) = objective(analysis, &frames, &mut near, contacts, resting, o, &x);
    hold_anchors(&mut last, &mut g, anchored, o.anchor, &x);
    losses.push(last);
    let skel = &model.skeleton;
    let all_corrected = |x: &[f32]| -> Vec<Pose> {
        crate::par::map_range(poses.len(), |t| corrected(&poses[t], frames[t].heading, &x[4 * t..4 * t + 4]))
    };
    let through_before: Vec<bool> =
        crate::par::map(poses, |p| crate::eval::judge::bone_through(analysis, skel, p).is_some());
    let after = all_corrected(&x);
    let newly: Vec<bool> = crate::par::map_range(poses.len(), |t| {
        !through_before[t] && crate::eval::judge::bone_through(analysis, skel, &after[t]).is_some()
    });
    keep_clear(&mut x, &newly);
    let out = if newly.contains(&true) { all_corrected(&x) } else { after };
    poses.clone_from_slice(&out);
    // A leg the foot lock turns through furniture keeps its pose from before it: a seated foot pinned
    // to where it stood bent the shin into the chair's rail (the living room, 19 frames of a sit).
    let before = poses.to_vec();
    let tracks = feet::on_floor(skel, poses, analysis.floor.height);
    ik::lock_feet(skel, poses, &tracks, 3, ik::Knees::Facing);
    super::soles::lift_soles(model, poses, analysis.floor.height);
    keep_limbs_clear(poses, &before, |p, leg| limbs::leg_through(analysis, skel, p, leg), limbs::with_leg);
    // An arm the hands pass would move through furniture keeps its pose from before it: pushed out
    // of a bed frame's side rail along the distance field, a lying body's hanging hand turned its
    // elbow into the hollow mattress above (14 of 255 lies on the bench rooms, right before it).
    let before = poses.to_vec();
    super::hands::hands_out(model, &analysis.sdf, poses);
    keep_limbs_clear(poses, &before, |p, arm| limbs::arm_through(analysis, skel, p, arm), limbs::with_arm);
    Some(RefineReport { losses, iterations: o.iterations })
}

/// Per frame, each of the two limbs a pass moved (`with(pose, from, limb)` poses it as `from` does)
/// through furniture (`through`), clear in `before`, keeps its pose from `before`.
fn keep_limbs_clear(
    poses: &mut [Pose],
    before: &[Pose],
    through: impl Fn(&Pose, usize) -> bool,
    with: fn(&Pose, &Pose, usize) -> Pose,
) {
    for (pose, was) in poses.iter_mut().zip(before) {
        for limb in 0..2 {
            // Most frames' limbs are untouched by the pass: no ray casts for them.
            let moved = with(was, pose, limb).rotations != was.rotations;
            if moved && through(pose, limb) && !through(was, limb) {
                *pose = with(pose, was, limb);
            }
        }
    }
}

/// `pose` moved by a frame's correction `x` (dx, dy, dz, dheading), its heading `heading` before it.
fn corrected(pose: &Pose, heading: f32, x: &[f32]) -> Pose {
    let turned = pose.with_heading(heading + x[3]);
    Pose { root: pose.root + Vec3::new(x[0], x[1], x[2]), rotations: turned.rotations }
}

/// Frames on either side over which a frame's correction is let back in ([`keep_clear`]).
const CLEAR_EASE: usize = 10;

/// Takes the correction off the frames it put a bone through furniture that was clear before
/// (`newly`), easing it back in over [`CLEAR_EASE`] frames either side: the distance field sees a hollow
/// model (a mattress over an open frame) only as its shell, and pushed out of the bed's rail, a
/// lying-down thigh went up through the mattress (the bedroom, 35 frames of 11,956).
fn keep_clear(x: &mut [f32], newly: &[bool]) {
    let n = newly.len();
    let mut share = vec![1.0f32; n];
    for s in (0..n).filter(|&s| newly[s]) {
        for (t, w) in
            share.iter_mut().enumerate().take((s + CLEAR_EASE).min(n - 1) + 1).skip(s.saturating_sub(CLEAR_EASE))
        {
            *w = w.min(crate::motion::smoothstep(t.abs_diff(s) as f32 / CLEAR_EASE as f32));
        }
    }
    for (t, w) in share.into_iter().enumerate() {
        x[4 * t..4 * t + 4].iter_mut().for_each(|v| *v *= w);
    }
}

#[cfg(test)]
mod tests {
    use std::sync::{Arc, OnceLock};

    use super::*;
    use crate::scene::{AnalysisOptions, analysis, procedural};

    fn scene() -> &'static SceneAnalysis {
        static A: OnceLock<SceneAnalysis> = OnceLock::new();
        A.get_or_init(|| {
            let scene = Arc::new(procedural::default_scene());
            analysis::analyse(scene, AnalysisOptions::default(), |_| {}, || false).unwrap()
        })
    }

    /// A walk-like strip of frames that starts inside the sofa.
    fn into_sofa(model: &BodyModel, a: &SceneAnalysis) -> Vec<Pose> {
        let sofa = a.objects.iter().find(|o| o.name == "sofa_1").unwrap().bounds.center();
        (0..12)
            .map(|t| {
                let mut p = Pose::rest(&model.skeleton).rotate_about_y(0.3);
                p.root = Vec3::new(sofa.x + 0.05 * t as f32, p.root.y + a.floor.height, sofa.z);
                p
            })
            .collect()
    }

    #[test]
    fn a_frame_the_correction_put_through_furniture_keeps_none_of_it_and_its_neighbours_ease_back_in() {
        let n = 40;
        let mut x = vec![0.1f32; 4 * n];
        let newly: Vec<bool> = (0..n).map(|t| t == 20).collect();
        keep_clear(&mut x, &newly);
        assert_eq!(&x[80..84], &[0.0; 4], "the frame put through keeps its correction");
        let share = |t: usize| x[4 * t] / 0.1;
        assert!((1..CLEAR_EASE).all(|d| share(20 - d) < share(20 - d - 1) && share(20 + d) < share(20 + d + 1)));
        assert!((0..n).filter(|t| t.abs_diff(20) >= CLEAR_EASE).all(|t| share(t) == 1.0), "frames far off changed");
    }

    /// A pass swings the left leg forward into the bed beside the body (through its mattress) and
    /// bends the right knee a little (clear): only the left leg gets its pose back.
    #[test]
    fn a_leg_a_pass_moved_through_furniture_keeps_its_pose_from_before_it() {
        let a = scene();
        let model = BodyModel::canonical();
        let skel = &model.skeleton;
        let bed = a.objects.iter().find(|o| o.name == "bed_1").unwrap();
        let lying = bed.surfaces.iter().find(|s| s.kind == crate::scene::affordance::SurfaceKind::Lying).unwrap();
        // Beside the bed's long side, facing it.
        let across = glam::Vec2::new(-lying.rect.axis.y, lying.rect.axis.x);
        let side = glam::Vec2::new(lying.center.x, lying.center.z) + across * (lying.rect.size.y / 2.0 + 0.4);
        let mut before = Pose::rest(skel).rotate_about_y((-across.x).atan2(-across.y));
        before.root = Vec3::new(side.x, before.root.y + a.floor.height, side.y);
        let mut after = before.clone();
        let (left_hip, right_knee) = (crate::body::Joint::LeftUpLeg as usize, crate::body::Joint::RightLeg as usize);
        after.rotations[left_hip] *= Quat::from_rotation_x(-0.9);
        after.rotations[right_knee] *= Quat::from_rotation_x(0.15);
        let through = |p: &Pose, leg: usize| limbs::leg_through(a, skel, p, leg);
        assert!(!through(&before, 0) && !through(&before, 1), "the standing legs are through the bed");
        assert!(through(&after, 0) && !through(&after, 1), "the swung leg is not through the bed, or the bent one is");
        let mut poses = vec![after.clone()];
        keep_limbs_clear(&mut poses, std::slice::from_ref(&before), through, limbs::with_leg);
        assert_eq!(poses[0].rotations[left_hip], before.rotations[left_hip], "the leg through the bed stayed");
        assert_eq!(poses[0].rotations[right_knee], after.rotations[right_knee], "the clear bent leg was put back");
    }

    #[test]
    fn near_point_culling_does_not_change_the_objective() {
        let (model, a) = (BodyModel::canonical(), scene());
        let poses = into_sofa(model, a);
        let frames: Vec<Frame> = poses.iter().map(|p| frame(model, p)).collect();
        let contacts = vec![[true, false]; poses.len()];
        let o = RefineOptions::default();
        let every = |f: &Frame| Near { at: [0.0; 4], points: (0..f.local.len() as u32).collect() };
        // Corrections large enough that some frames must retake their sets.
        let x: Vec<f32> = (0..4 * poses.len()).map(|i| 0.04 * ((i * 7 % 11) as f32 - 5.0)).collect();
        let mut culled: Vec<Near> = frames.iter().map(|f| f.near(a, &[0.0; 4])).collect();
        let mut all: Vec<Near> = frames.iter().map(every).collect();
        let resting = vec![true; poses.len()];
        let (v0, g0) = objective(a, &frames, &mut culled, &contacts, &resting, &o, &x);
        let (v1, g1) = objective(a, &frames, &mut all, &contacts, &resting, &o, &x);
        assert!(v0 > 0.0);
        assert!((v0 - v1).abs() <= 1e-5 * v1.abs(), "{v0} vs {v1}");
        for (a, b) in g0.iter().zip(&g1) {
            assert!((a - b).abs() <= 1e-4 * (1.0 + b.abs()), "{a} vs {b}");
        }
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let (model, a) = (BodyModel::canonical(), scene());
        let poses = into_sofa(model, a);
        let frames: Vec<Frame> = poses.iter().map(|p| frame(model, p)).collect();
        let contacts = vec![[true, true]; poses.len()];
        // The penetration term's gradient is the SDF's half-voxel central difference, a smoothed
        // derivative of the trilinear samples by design; at the default weight that term dominates
        // and differs from finite differences by up to 30 %. At this weight the test sees every term.
        let o = RefineOptions { penetration: 10.0, ..RefineOptions::default() };
        let mut near: Vec<Near> = frames.iter().map(|f| f.near(a, &[0.0; 4])).collect();
        let x: Vec<f32> = (0..4 * poses.len()).map(|i| 0.01 * ((i * 5 % 7) as f32 - 3.0)).collect();
        let (_, g) = objective(a, &frames, &mut near, &contacts, &[], &o, &x);
        for i in [1usize, 4, 10, 19, 26] {
            let h = 1e-3;
            let (mut up, mut down) = (x.clone(), x.clone());
            up[i] += h;
            down[i] -= h;
            let fd = (objective(a, &frames, &mut near, &contacts, &[], &o, &up).0
                - objective(a, &frames, &mut near, &contacts, &[], &o, &down).0)
                / (2.0 * h);
            assert!((fd - g[i]).abs() <= 0.05 * (fd.abs() + g[i].abs()) + 1e-3, "x[{i}]: {fd} vs {}", g[i]);
        }
    }

    #[test]
    fn refine_lifts_a_body_sunk_into_the_floor() {
        let (model, a) = (BodyModel::canonical(), scene());
        // In the open, 8 cm too low.
        let open = a.walkable.open_spot_near(a.walkable.cell_center(0, 0), 1.0).unwrap();
        let mut poses: Vec<Pose> = into_sofa(model, a)
            .into_iter()
            .map(|mut p| {
                p.root = Vec3::new(open.x, p.root.y - 0.08, open.z);
                p
            })
            .collect();
        let lowest = |poses: &[Pose]| -> f32 {
            let joints = poses.iter().flat_map(|p| model.skeleton.joint_positions(p));
            joints.map(|j| j.y).fold(f32::INFINITY, f32::min)
        };
        let before = lowest(&poses);
        let contacts = vec![[true, true]; poses.len()];
        let unrefined = poses.clone();
        let calls = std::cell::Cell::new(0);
        let stopped = refine(model, a, &mut poses, &contacts, &[], &[], &RefineOptions::default(), &|| {
            calls.set(calls.get() + 1);
            calls.get() > 5
        });
        assert!(stopped.is_none() && poses == unrefined, "a stop leaves the motion as it was");
        let report = refine(model, a, &mut poses, &contacts, &[], &[], &RefineOptions::default(), &|| false).unwrap();
        assert!(report.losses.last().unwrap() < &(0.2 * report.losses[0]), "{:?}", report.losses);
        assert!(lowest(&poses) > before + 0.05, "lowest joint {before} -> {}", lowest(&poses));
    }

    #[test]
    fn refine_lays_a_body_hovering_over_the_bed_down_on_it() {
        let (model, a) = (BodyModel::canonical(), scene());
        let bed = a.objects.iter().find(|o| o.name == "bed_1").unwrap();
        let top = bed.surfaces.iter().find(|s| s.kind == crate::scene::affordance::SurfaceKind::Lying).unwrap().height;
        let centre = bed.bounds.center();
        // On its back, 4 cm over the mattress.
        let mut lying = Pose::rest(&model.skeleton);
        lying.rotations[0] = Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2) * lying.rotations[0];
        lying.root = Vec3::new(centre.x, 0.0, centre.z);
        let resting_y = |p: &Pose| {
            let points = model.point_set(p).into_iter().filter(|(_, part)| RESTING.contains(part));
            points.map(|(q, _)| q.y).fold(f32::INFINITY, f32::min)
        };
        lying.root.y += top + 0.04 - resting_y(&lying);
        let mut poses = vec![lying; 10];
        let contacts = vec![[false, false]; poses.len()];
        let resting = vec![true; poses.len()];
        let o = RefineOptions::default();
        refine(model, a, &mut poses, &contacts, &[], &resting, &o, &|| false).unwrap();
        let gap = resting_y(&poses[5]) - top;
        assert!(gap < 0.015, "{gap} m over the bed");
        assert!(gap > -0.03, "{gap} m into the bed");
        // Not resting, it stays where it was.
        let mut free = vec![poses[0].clone(); 10];
        free.iter_mut().for_each(|p| p.root.y += 0.04 - gap);
        let before = free[5].root.y;
        refine(model, a, &mut free, &contacts, &[], &[], &o, &|| false).unwrap();
        assert!((free[5].root.y - before).abs() < 0.01, "moved {}", free[5].root.y - before);
    }
}
