// The lit passes' shared frame: camera and light uniform, the shadow map, and the shading every lit
// surface gets (one directional light with 3x3 PCF shadows plus hemispheric ambient). Imported by
// scene.wgsl and character.wgsl (`#import common/lighting.wgsl`, see src/gpu/shader.rs) so the
// characters are lit exactly like the room.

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

// `base` lit by the sun (shadowed) and the sky/ground ambient at `world` with unit normal `n`.
fn lit_colour(base: vec3<f32>, world: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    let l = normalize(frame.light_dir.xyz);
    let diffuse = max(dot(n, l), 0.0) * shadow_factor(world, n);
    let ambient = mix(vec3<f32>(0.22, 0.2, 0.18), vec3<f32>(0.32, 0.34, 0.38), n.y * 0.5 + 0.5);
    return base * (ambient + vec3<f32>(1.0, 0.96, 0.9) * diffuse * 0.85);
}

// Rim term that makes a highlighted surface read against any background.
fn rim(world: vec3<f32>, n: vec3<f32>) -> f32 {
    let view = normalize(frame.camera_pos.xyz - world);
    return pow(1.0 - max(dot(n, view), 0.0), 3.0) * 0.6;
}
