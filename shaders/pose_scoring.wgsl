// pose_scoring: penetration and per-part contact of body point sets under rigid placements.
// One workgroup per candidate; lanes stride over the set's points, then reduce in shared memory.
// Twin: src/gpu/kernels/pose_scoring.rs.

#import common/sdf.wgsl

const LANES: u32 = 64u;
const PARTS: u32 = 12u;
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

// 60 bytes, the layout of the Rust PoseScore (PARTS = MAX_PARTS).
struct PoseScore {
    penetration_count: u32,
    penetration_depth: f32,
    max_depth: f32,
    contact: array<f32, 12>,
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
var<workgroup> w_contact: array<f32, 768>; // LANES * PARTS, lane-major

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
    var contact: array<f32, 12>;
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
