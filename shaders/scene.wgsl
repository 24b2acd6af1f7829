// Lit scene pass: per-vertex base colour, selection and hover highlight, lit by common/lighting.wgsl.
// Writes sRGB-encoded colour into an Unorm target so the same bytes go to the egui blit and to
// golden-image PNGs.

#import common/lighting.wgsl

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
    @location(3) object: u32,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
    @location(3) @interpolate(flat) object: u32,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var o: VertexOut;
    o.clip = frame.view_proj * vec4<f32>(v.position, 1.0);
    o.world = v.position;
    o.normal = v.normal;
    o.color = v.color;
    o.object = v.object;
    return o;
}

@fragment
fn fs_main(i: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var n = normalize(i.normal);
    if (!front) { n = -n; }
    var base = i.color.rgb;
    if (i.object == frame.selected) {
        base = mix(base, vec3<f32>(1.0, 0.55, 0.1), 0.45);
    } else if (i.object == frame.hovered) {
        base = mix(base, vec3<f32>(1.0, 0.9, 0.5), 0.2);
    }
    let lit = lit_colour(base, i.world, n);
    let r = select(0.0, rim(i.world, n), i.object == frame.selected);
    return vec4<f32>(linear_to_srgb(clamp(lit + vec3<f32>(r, r * 0.6, 0.1 * r), vec3<f32>(0.0), vec3<f32>(1.0))), 1.0);
}
