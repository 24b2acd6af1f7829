// skinning: linear blend skinning of one rest mesh for many characters.
// One thread per (character, vertex); the output is character-major, 6 floats per vertex (position,
// normal), tightly packed so the same buffer binds as a vertex buffer (stride 24).
// Twin: src/gpu/kernels/skinning.rs (body::skin_cpu per character).

struct Params {
    vertex_count: u32,
    joint_count: u32,
    character_count: u32,
    _pad: u32,
}

// 64 bytes, the layout of the Rust GpuRestVertex.
struct RestVertex {
    position: vec4<f32>,
    normal: vec4<f32>,
    joints: vec4<u32>,
    weights: vec4<f32>,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> rest: array<RestVertex>;
// joint_count skin matrices (world * inverse bind) per character.
@group(0) @binding(2) var<storage, read> skins: array<mat4x4<f32>>;
@group(0) @binding(3) var<storage, read_write> skinned: array<f32>;

@compute @workgroup_size(64)
fn main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lane: u32,
) {
    let i = (wg.y * groups.x + wg.x) * 64u + lane;
    if i >= params.vertex_count * params.character_count {
        return;
    }
    let c = i / params.vertex_count;
    let r = rest[i % params.vertex_count];
    var p = vec3<f32>(0.0);
    var n = vec3<f32>(0.0);
    // Same sums in the same order as the twin; influences naming a joint beyond the skin are skipped.
    for (var k = 0u; k < 4u; k++) {
        let j = r.joints[k];
        if j < params.joint_count {
            let m = skins[c * params.joint_count + j];
            p += r.weights[k] * (m * vec4<f32>(r.position.xyz, 1.0)).xyz;
            n += r.weights[k] * (m * vec4<f32>(r.normal.xyz, 0.0)).xyz;
        }
    }
    let len = length(n);
    if len > 0.0 {
        n = n / len;
    }
    let o = 6u * i;
    skinned[o] = p.x;
    skinned[o + 1u] = p.y;
    skinned[o + 2u] = p.z;
    skinned[o + 3u] = n.x;
    skinned[o + 4u] = n.y;
    skinned[o + 5u] = n.z;
}
