// Lit scene pass: one directional light with a 3x3 PCF shadow map plus hemispheric ambient,
// per-vertex base colour, selection and hover highlight. Writes sRGB-encoded colour into an Unorm
// target so the same bytes go to the egui blit and to golden-image PNGs.

struct Frame {
    view_proj: mat4x4<f32>,
    light_view_proj: mat4x4<f32>,
    light_dir: vec4<f32>,      // xyz: direction towards the light
    camera_pos: vec4<f32>,
    selected: u32,
    hovered: u32,
    shadow_texel: f32,
    _pad: u32,
};

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var shadow_map: texture_depth_2d;
@group(0) @binding(2) var shadow_sampler: sampler_comparison;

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

fn shadow_factor(world: vec3<f32>, n: vec3<f32>) -> f32 {
    // Normal offset against acne on slanted faces.
    let p = frame.light_view_proj * vec4<f32>(world + n * 0.02, 1.0);
    let ndc = p.xyz / p.w;
    let uv = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
    if (uv.x < 0.0 || uv.x > 1.0 || uv.y < 0.0 || uv.y > 1.0 || ndc.z > 1.0) {
        return 1.0;
    }
    var sum = 0.0;
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let o = vec2<f32>(f32(dx), f32(dy)) * frame.shadow_texel;
            sum += textureSampleCompareLevel(shadow_map, shadow_sampler, uv + o, ndc.z - 0.002);
        }
    }
    return sum / 9.0;
}

fn linear_to_srgb(c: vec3<f32>) -> vec3<f32> {
    let lo = c * 12.92;
    let hi = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(hi, lo, c <= vec3<f32>(0.0031308));
}

@fragment
fn fs_main(i: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var n = normalize(i.normal);
    if (!front) { n = -n; }
    let l = normalize(frame.light_dir.xyz);
    let diffuse = max(dot(n, l), 0.0) * shadow_factor(i.world, n);
    let ambient = mix(vec3<f32>(0.22, 0.2, 0.18), vec3<f32>(0.32, 0.34, 0.38), n.y * 0.5 + 0.5);
    var base = i.color.rgb;
    if (i.object == frame.selected) {
        base = mix(base, vec3<f32>(1.0, 0.55, 0.1), 0.45);
    } else if (i.object == frame.hovered) {
        base = mix(base, vec3<f32>(1.0, 0.9, 0.5), 0.2);
    }
    let lit = base * (ambient + vec3<f32>(1.0, 0.96, 0.9) * diffuse * 0.85);
    // Rim light on the selection so it reads against any background.
    let view = normalize(frame.camera_pos.xyz - i.world);
    let rim = select(0.0, pow(1.0 - max(dot(n, view), 0.0), 3.0) * 0.6, i.object == frame.selected);
    return vec4<f32>(linear_to_srgb(clamp(lit + vec3<f32>(rim, rim * 0.6, 0.1 * rim), vec3<f32>(0.0), vec3<f32>(1.0))), 1.0);
}
