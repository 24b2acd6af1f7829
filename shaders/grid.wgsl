// Floor grid: a large quad at floor height with anti-aliased 1 m and 0.25 m lines that fade with
// distance, blended over the lit scene.

struct Grid {
    view_proj: mat4x4<f32>,
    center: vec4<f32>,   // xyz: centre on the floor, w: half extent
};

@group(0) @binding(0) var<uniform> grid: Grid;

struct Out {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> Out {
    let corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0));
    let c = corners[i];
    // Lifted 2 mm above the floor so it never fights with the floor's depth.
    let world = grid.center.xyz + vec3<f32>(c.x * grid.center.w, 0.002, c.y * grid.center.w);
    var o: Out;
    o.clip = grid.view_proj * vec4<f32>(world, 1.0);
    o.world = world;
    return o;
}

fn line(coord: vec2<f32>, spacing: f32) -> f32 {
    let g = coord / spacing;
    let w = fwidth(g);
    let d = abs(fract(g - 0.5) - 0.5) / max(w, vec2<f32>(1e-4));
    return 1.0 - min(min(d.x, d.y), 1.0);
}

@fragment
fn fs_main(i: Out) -> @location(0) vec4<f32> {
    let xz = i.world.xz;
    let major = line(xz, 1.0);
    let minor = line(xz, 0.25) * 0.35;
    let fade = 1.0 - smoothstep(0.6, 1.0, length(xz - grid.center.xz) / grid.center.w);
    let a = max(major, minor) * fade * 0.5;
    return vec4<f32>(0.08, 0.09, 0.1, a);
}
