// pose_scoring: penetration and per-part contact of body point sets under rigid placements.
// One workgroup per candidate; lanes stride over the set's points, then reduce in shared memory.
// Twin: src/gpu/kernels/pose_scoring.rs.

// BEGIN sdf_common: identical in every shader that samples the SDF (tests/wgsl_validate.rs checks).
struct SdfInfo {
    origin: vec3<f32>,
    voxel: f32,
    dims: vec3<u32>,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> sdf_info: SdfInfo;
@group(0) @binding(1) var<storage, read> sdf_values: array<f32>;

fn sdf_at(x: u32, y: u32, z: u32) -> f32 {
    let d = sdf_info.dims;
    return sdf_values[x + d.x * (y + d.y * z)];
}

// a + (b - a) t, not mix(): the same operation order as the Rust twin.
fn sdf_lerp(a: f32, b: f32, t: f32) -> f32 {
    return a + (b - a) * t;
}

// Exactly SdfGrid::sample: clamp into the grid box, interpolate there, add the distance to the box.
fn sdf_sample(p: vec3<f32>) -> f32 {
    let d = sdf_info.dims;
    let lo = sdf_info.origin;
    let hi = lo + vec3<f32>(d - vec3<u32>(1u)) * sdf_info.voxel;
    let q = clamp(p, lo, hi);
    let outside = length(p - q);
    let g = (q - lo) / sdf_info.voxel;
    // max(d, 2) - 2 is the twin's saturating_sub(2).
    let i0 = min(vec3<u32>(floor(g)), max(d, vec3<u32>(2u)) - vec3<u32>(2u));
    let f = clamp(g - vec3<f32>(i0), vec3<f32>(0.0), vec3<f32>(1.0));
    let i1 = min(i0 + vec3<u32>(1u), d - vec3<u32>(1u));
    let c00 = sdf_lerp(sdf_at(i0.x, i0.y, i0.z), sdf_at(i1.x, i0.y, i0.z), f.x);
    let c10 = sdf_lerp(sdf_at(i0.x, i1.y, i0.z), sdf_at(i1.x, i1.y, i0.z), f.x);
    let c01 = sdf_lerp(sdf_at(i0.x, i0.y, i1.z), sdf_at(i1.x, i0.y, i1.z), f.x);
    let c11 = sdf_lerp(sdf_at(i0.x, i1.y, i1.z), sdf_at(i1.x, i1.y, i1.z), f.x);
    return sdf_lerp(sdf_lerp(c00, c10, f.y), sdf_lerp(c01, c11, f.y), f.z) + outside;
}
// END sdf_common

const LANES: u32 = 64u;
const PARTS: u32 = 8u;
// f32::MAX, the twin's NO_CONTACT.
const NO_CONTACT: f32 = 0x1.fffffep+127f;

struct BodyPoint {
    p: vec3<f32>,
    part: u32,
}

// The set as a range of points, the heading as the CPU's sine and cosine.
struct Candidate {
    start: u32,
    end: u32,
    cos_h: f32,
    sin_h: f32,
    translation: vec3<f32>,
    _pad: u32,
}

// 44 bytes, the layout of the Rust PoseScore.
struct PoseScore {
    penetration_count: u32,
    penetration_depth: f32,
    max_depth: f32,
    contact: array<f32, 8>,
}

struct Params {
    count: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(2) var<uniform> params: Params;
@group(0) @binding(3) var<storage, read> points: array<BodyPoint>;
@group(0) @binding(4) var<storage, read> candidates: array<Candidate>;
@group(0) @binding(5) var<storage, read_write> scores: array<PoseScore>;

var<workgroup> w_count: array<u32, LANES>;
var<workgroup> w_depth: array<f32, LANES>;
var<workgroup> w_max: array<f32, LANES>;
var<workgroup> w_contact: array<f32, 512>; // LANES * PARTS, lane-major

@compute @workgroup_size(64)
fn main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lane: u32,
) {
    let id = wg.y * groups.x + wg.x;
    // No early return: every lane must reach the barriers below.
    let valid = id < params.count;

    var count = 0u;
    var depth = 0.0;
    var max_depth = 0.0;
    var contact: array<f32, 8>;
    for (var k = 0u; k < PARTS; k++) {
        contact[k] = NO_CONTACT;
    }
    if valid {
        let c = candidates[id];
        for (var i = c.start + lane; i < c.end; i += LANES) {
            let b = points[i];
            // R_y(heading) * p + t, as the twin's rotate_y.
            let w = vec3<f32>(c.cos_h * b.p.x + c.sin_h * b.p.z, b.p.y, c.cos_h * b.p.z - c.sin_h * b.p.x)
                + c.translation;
            let d = sdf_sample(w);
            if d < 0.0 {
                count += 1u;
                depth += -d;
                max_depth = max(max_depth, -d);
            }
            contact[b.part] = min(contact[b.part], max(d, 0.0));
        }
    }

    w_count[lane] = count;
    w_depth[lane] = depth;
    w_max[lane] = max_depth;
    for (var k = 0u; k < PARTS; k++) {
        w_contact[lane * PARTS + k] = contact[k];
    }
    workgroupBarrier();
    for (var stride = LANES / 2u; stride > 0u; stride /= 2u) {
        if lane < stride {
            let o = lane + stride;
            w_count[lane] += w_count[o];
            w_depth[lane] += w_depth[o];
            w_max[lane] = max(w_max[lane], w_max[o]);
            for (var k = 0u; k < PARTS; k++) {
                w_contact[lane * PARTS + k] = min(w_contact[lane * PARTS + k], w_contact[o * PARTS + k]);
            }
        }
        workgroupBarrier();
    }

    if valid && lane == 0u {
        var result: PoseScore;
        result.penetration_count = w_count[0];
        result.penetration_depth = w_depth[0];
        result.max_depth = w_max[0];
        for (var k = 0u; k < PARTS; k++) {
            result.contact[k] = w_contact[k];
        }
        scores[id] = result;
    }
}
