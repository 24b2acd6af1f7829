// sdf_sample: trilinear signed distance and its central-difference gradient at a batch of points.
// Twin: src/gpu/kernels/sdf_sample.rs (SdfGrid::sample and SdfGrid::gradient).

#import common/sdf.wgsl

struct Params {
    count: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(2) var<uniform> params: Params;
// xyz per point: the bytes of a Rust &[Vec3].
@group(0) @binding(3) var<storage, read> points: array<f32>;
// (value, gradient.xyz) per point: the bytes of a Rust &[SdfSample].
@group(0) @binding(4) var<storage, read_write> samples: array<vec4<f32>>;

@compute @workgroup_size(64)
fn main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lane: u32,
) {
    // Dispatches wider than the per-dimension limit spill into y.
    let i = (wg.y * groups.x + wg.x) * 64u + lane;
    if i >= params.count {
        return;
    }
    let p = vec3<f32>(points[3u * i], points[3u * i + 1u], points[3u * i + 2u]);
    let h = 0.5 * sdf_info.voxel;
    let dx = vec3<f32>(h, 0.0, 0.0);
    let dy = vec3<f32>(0.0, h, 0.0);
    let dz = vec3<f32>(0.0, 0.0, h);
    let gradient = vec3<f32>(
        sdf_sample(p + dx) - sdf_sample(p - dx),
        sdf_sample(p + dy) - sdf_sample(p - dy),
        sdf_sample(p + dz) - sdf_sample(p - dz),
    ) / (2.0 * h);
    samples[i] = vec4<f32>(sdf_sample(p), gradient);
}
