// The scene SDF as the kernels see it: grid uniform, values, and exactly SdfGrid::sample.
// Imported by every kernel that samples the SDF (`#import common/sdf.wgsl`, see src/gpu/shader.rs).
struct SdfInfo {
    origin: vec3<f32>,
    voxel: f32,
    dims: vec3<u32>,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> sdf_info: SdfInfo;
@group(0) @binding(1) var<storage, read> sdf_values: array<f32>;

fn sdf_at(x: u32, y: u32, z: u32) -> f32 {
    let d = sdf_info.dims;
    return sdf_values[x + d.x * (y + d.y * z)];
}

// a + (b - a) t, not mix(): the same operation order as the Rust twin.
fn sdf_lerp(a: f32, b: f32, t: f32) -> f32 {
    return a + (b - a) * t;
}

// Exactly SdfGrid::sample: clamp into the grid box, interpolate there, add the distance to the box.
fn sdf_sample(p: vec3<f32>) -> f32 {
    let d = sdf_info.dims;
    let lo = sdf_info.origin;
    let hi = lo + vec3<f32>(d - vec3<u32>(1u)) * sdf_info.voxel;
    let q = clamp(p, lo, hi);
    let outside = length(p - q);
    let g = (q - lo) / sdf_info.voxel;
    // max(d, 2) - 2 is the twin's saturating_sub(2).
    let i0 = min(vec3<u32>(floor(g)), max(d, vec3<u32>(2u)) - vec3<u32>(2u));
    let f = clamp(g - vec3<f32>(i0), vec3<f32>(0.0), vec3<f32>(1.0));
    let i1 = min(i0 + vec3<u32>(1u), d - vec3<u32>(1u));
    let c00 = sdf_lerp(sdf_at(i0.x, i0.y, i0.z), sdf_at(i1.x, i0.y, i0.z), f.x);
    let c10 = sdf_lerp(sdf_at(i0.x, i1.y, i0.z), sdf_at(i1.x, i1.y, i0.z), f.x);
    let c01 = sdf_lerp(sdf_at(i0.x, i0.y, i1.z), sdf_at(i1.x, i0.y, i1.z), f.x);
    let c11 = sdf_lerp(sdf_at(i0.x, i1.y, i1.z), sdf_at(i1.x, i1.y, i1.z), f.x);
    return sdf_lerp(sdf_lerp(c00, c10, f.y), sdf_lerp(c01, c11, f.y), f.z) + outside;
}
