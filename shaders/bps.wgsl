// bps: basis point set features |sdf(c + b * scale)| / scale for every (centre, basis point) pair.
// Twin: src/gpu/kernels/bps.rs.

#import common/sdf.wgsl

struct Params {
    basis_count: u32,
    centre_offset: u32,
    centre_count: u32,
    // Metres per normalised unit (BPS_SCALE).
    scale: f32,
}

@group(0) @binding(2) var<uniform> params: Params;
// xyz per point, unit ball.
@group(0) @binding(3) var<storage, read> basis: array<f32>;
// xyz per centre (all centres of the call; this chunk starts at centre_offset).
@group(0) @binding(4) var<storage, read> centres: array<f32>;
// Centre-major: features[c * basis_count + k] for the chunk's centre c.
@group(0) @binding(5) var<storage, read_write> features: array<f32>;

@compute @workgroup_size(64)
fn main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lane: u32,
) {
    let i = (wg.y * groups.x + wg.x) * 64u + lane;
    if i >= params.centre_count * params.basis_count {
        return;
    }
    let k = i % params.basis_count;
    let c = params.centre_offset + i / params.basis_count;
    let centre = vec3<f32>(centres[3u * c], centres[3u * c + 1u], centres[3u * c + 2u]);
    let b = vec3<f32>(basis[3u * k], basis[3u * k + 1u], basis[3u * k + 2u]);
    features[i] = abs(sdf_sample(centre + b * params.scale)) / params.scale;
}
