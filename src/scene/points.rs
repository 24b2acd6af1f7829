//! Scene surface point clouds: the scene context the Place Refiner's PointNet sees.

use glam::{Quat, Vec3};
use rand::Rng;

use super::Scene;

/// Points per context, and the horizontal radius they are taken from (metres).
pub use crate::contract::{CONTEXT_POINTS, CONTEXT_RADIUS};

/// Surface points of the scene, area-weighted, about `density` per m².
pub fn surface_points(scene: &Scene, density: f32, rng: &mut impl Rng) -> Vec<Vec3> {
    let mut out = Vec::new();
    for o in &scene.objects {
        for m in &o.meshes {
            for [a, b, c] in m.triangles() {
                let area = 0.5 * (b - a).cross(c - a).length();
                let expected = area * density;
                let n = expected.floor() as usize + (rng.random::<f32>() < expected.fract()) as usize;
                for _ in 0..n {
                    let (mut u, mut v) = (rng.random::<f32>(), rng.random::<f32>());
                    if u + v > 1.0 {
                        (u, v) = (1.0 - u, 1.0 - v);
                    }
                    out.push(a + (b - a) * u + (c - a) * v);
                }
            }
        }
    }
    out
}

/// [`CONTEXT_POINTS`] points of `cloud` within [`CONTEXT_RADIUS`] of `at` (horizontally) and below
/// 2.2 m, relative to `(at.x, floor, at.z)` and turned by `-heading` about +Y (0 keeps world axes);
/// drawn with repetition, zeros when none are near.
pub fn context(cloud: &[Vec3], at: Vec3, floor: f32, heading: f32, rng: &mut impl Rng) -> Vec<[f32; 3]> {
    context_within(cloud, at, floor, heading, CONTEXT_RADIUS, rng)
}

/// [`context`] from a disc of `radius` instead of [`CONTEXT_RADIUS`].
pub fn context_within(
    cloud: &[Vec3],
    at: Vec3,
    floor: f32,
    heading: f32,
    radius: f32,
    rng: &mut impl Rng,
) -> Vec<[f32; 3]> {
    let base = Vec3::new(at.x, floor, at.z);
    let turn = Quat::from_rotation_y(-heading);
    let near: Vec<Vec3> = cloud
        .iter()
        .map(|p| *p - base)
        .filter(|d| d.x * d.x + d.z * d.z < radius * radius && d.y < 2.2)
        .map(|d| turn * d)
        .collect();
    if near.is_empty() {
        return vec![[0.0; 3]; CONTEXT_POINTS];
    }
    (0..CONTEXT_POINTS).map(|_| near[rng.random_range(0..near.len())].to_array()).collect()
}
