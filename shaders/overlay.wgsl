// Overlay pass: flat-coloured lines and triangles (anchor discs, routes, the neural map, painted
// regions) drawn over the lit scene, depth-tested against it but not writing depth, alpha blended.
// Colours arrive in linear RGB like every other colour of the renderer and leave sRGB-encoded.

#import common/lighting.wgsl

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) color: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var o: VertexOut;
    o.clip = frame.view_proj * vec4<f32>(v.position, 1.0);
    o.color = v.color;
    return o;
}

@fragment
fn fs_main(i: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(linear_to_srgb(max(i.color.rgb, vec3<f32>(0.0))), i.color.a);
}
