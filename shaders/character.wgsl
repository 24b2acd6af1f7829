// Lit pass of the skinned characters: the skinned body (position, normal; from the skinning kernel's
// output or the CPU twin's upload) and its per-vertex material colour, times one colour and highlight
// per character as instance data, lit
// like the room by common/lighting.wgsl. The body mesh is closed and wound counter-clockwise
// outwards, so the pipeline culls back faces and the normals need no flip.

#import common/lighting.wgsl

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
    // rgb: highlight colour, a: its strength (0 for none).
    @location(3) highlight: vec4<f32>,
    // The body's material colour (white for the mannequin, whose colour is the instance's).
    @location(4) tint: vec3<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
    @location(3) @interpolate(flat) highlight: vec4<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var o: VertexOut;
    o.clip = frame.view_proj * vec4<f32>(v.position, 1.0);
    o.world = v.position;
    o.normal = v.normal;
    o.color = vec4<f32>(v.color.rgb * v.tint, v.color.a);
    o.highlight = v.highlight;
    return o;
}

@fragment
fn fs_main(i: VertexOut) -> @location(0) vec4<f32> {
    // A zero normal (a vertex with no influences) would be NaN: light it as facing up.
    var n = vec3<f32>(0.0, 1.0, 0.0);
    if (dot(i.normal, i.normal) > 1e-12) {
        n = normalize(i.normal);
    }
    let h = clamp(i.highlight.a, 0.0, 1.0);
    let base = mix(i.color.rgb, i.highlight.rgb, 0.45 * h);
    let lit = lit_colour(base, i.world, n) + i.highlight.rgb * rim(i.world, n) * h;
    return vec4<f32>(linear_to_srgb(clamp(lit, vec3<f32>(0.0), vec3<f32>(1.0))), 1.0);
}
