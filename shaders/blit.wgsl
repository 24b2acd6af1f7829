// Copies the offscreen 3D viewport into egui's render pass. The viewport holds sRGB-encoded bytes
// in a Unorm texture; an sRGB egui target needs them decoded first so the hardware re-encodes them.

@group(0) @binding(0) var source: texture_2d<f32>;
@group(0) @binding(1) var source_sampler: sampler;
@group(0) @binding(2) var<uniform> decode_srgb: vec4<u32>;

struct Out {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> Out {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var o: Out;
    o.clip = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
    o.uv = uv;
    return o;
}

@fragment
fn fs_main(i: Out) -> @location(0) vec4<f32> {
    let c = textureSample(source, source_sampler, i.uv);
    if (decode_srgb.x == 1u) {
        let lo = c.rgb / 12.92;
        let hi = pow((c.rgb + 0.055) / 1.055, vec3<f32>(2.4));
        return vec4<f32>(select(hi, lo, c.rgb <= vec3<f32>(0.04045)), 1.0);
    }
    return vec4<f32>(c.rgb, 1.0);
}
