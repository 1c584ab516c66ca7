// Pose pass: one dispatch a frame skins and morphs every deforming draw into one output
// buffer that the scene pass then draws from like any vertex buffer: positions of every draw
// first (3 floats a vertex), then their normals. Workgroups never straddle two draws: `table`
// gives each workgroup its draw.
//
//   position = skin * (base + sum of weight_t * position delta_t)
//   normal   = cofactor(skin) * (base normal + sum of weight_t * normal delta_t)
//   offset   = linear part of skin * (base offset + sum of weight_t * offset delta_t)
//
// A hull's second stream is its offsets (a line drawn in pixels): each vertex's offset from
// the body position it was pushed out from, posed as the bake made it (a displacement, so
// through the skin's linear part, and not normalized); posed only when `limit.offsets` is 1.
//
// where skin = sum over every JOINTS_n/WEIGHTS_n set of weight * joint matrix (joint world
// times inverse bind). Skinned results are in world space; unskinned ones stay in the node's
// space (the scene pass applies the node's world matrix). Every deforming draw's data lives in
// the same buffers, at the offsets its record gives.

struct DeformDraw {
    first_group: u32,   // its first workgroup in the pose dispatch
    count: u32,         // vertices
    out_at: u32,        // its first vertex in the pose pass's output
    sets: u32,          // JOINTS_n/WEIGHTS_n sets; 0: not skinned
    base_at: u32,       // in `base`: positions (3 floats a vertex), then normals
    normals: u32,       // the second stream: 0 none, 1 normals, 2 a hull's offsets
    infl_at: u32,       // in `influences`: per vertex and set, 4 joints then 4 weights (f32 bits)
    joint_at: u32,      // its skin's first matrix in `joints`
    delta_at: u32,      // in `deltas`: per target, position deltas then (if any) normal deltas
    stride: u32,        // floats per target: 3 * count, or 6 * count with normal deltas
    morph_at: u32,      // in `morph`: (active count, 0), then (target, weight) for each active one
    pad: u32,
};

@group(0) @binding(0) var<storage, read> draws: array<DeformDraw>;
@group(0) @binding(1) var<storage, read> base: array<f32>;
@group(0) @binding(2) var<storage, read> influences: array<u32>;
@group(0) @binding(3) var<storage, read> deltas: array<f32>;
@group(0) @binding(4) var<storage, read> joints: array<mat4x4<f32>>;
@group(0) @binding(5) var<storage, read> morph: array<vec2<f32>>;

fn base3(at: u32) -> vec3<f32> {
    return vec3<f32>(base[at], base[at + 1u], base[at + 2u]);
}

fn delta3(at: u32) -> vec3<f32> {
    return vec3<f32>(deltas[at], deltas[at + 1u], deltas[at + 2u]);
}

struct Deformed {
    pos: vec3<f32>,
    nrm: vec3<f32>,
};

fn deform(d: DeformDraw, v: u32) -> Deformed {
    let n = d.count;
    var p = base3(d.base_at + 3u * v);
    var nrm = vec3<f32>(0.0);
    let second = second_stream(d);
    if second {
        nrm = base3(d.base_at + 3u * (n + v));
    }
    let targets = u32(morph[d.morph_at].x);
    for (var k = 0u; k < targets; k++) {
        let t = morph[d.morph_at + 1u + k];
        let at = d.delta_at + u32(t.x) * d.stride;
        p += t.y * delta3(at + 3u * v);
        if d.stride > 3u * n && second {
            nrm += t.y * delta3(at + 3u * (n + v));
        }
    }
    if d.sets > 0u {
        var m = mat4x4<f32>(vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0));
        for (var s = 0u; s < d.sets; s++) {
            let at = d.infl_at + 8u * (v * d.sets + s);
            for (var c = 0u; c < 4u; c++) {
                let w = bitcast<f32>(influences[at + 4u + c]);
                if w != 0.0 {
                    m += joints[d.joint_at + influences[at + c]] * w;
                }
            }
        }
        p = (m * vec4<f32>(p, 1.0)).xyz;
        if d.normals == 2u {
            nrm = (m * vec4<f32>(nrm, 0.0)).xyz;
            var o: Deformed;
            o.pos = p;
            o.nrm = nrm;
            return o;
        }
        // The cofactor matrix is the inverse transpose times the determinant: it carries
        // normals through any skin matrix; the sign keeps them pointing out under mirroring.
        let a = m[0].xyz;
        let b = m[1].xyz;
        let c = m[2].xyz;
        let cof = mat3x3<f32>(cross(b, c), cross(c, a), cross(a, b));
        nrm = cof * nrm * sign(dot(a, cross(b, c)));
    }
    var r: Deformed;
    r.pos = p;
    r.nrm = nrm;
    return r;
}

struct Limit {
    groups: u32,    // workgroups to run: the bodies' alone, or every draw's with the hulls
    vertices: u32,  // vertices in the output (where the normals start)
    offsets: u32,   // 1: pose hulls' offsets too (a line drawn in pixels)
    pad1: u32,
};

// Whether draw `d` has a second stream to pose this frame.
fn second_stream(d: DeformDraw) -> bool {
    return d.normals == 1u || (d.normals == 2u && limit.offsets != 0u);
}

@group(0) @binding(6) var<storage, read> table: array<u32>;
@group(0) @binding(7) var<storage, read_write> out: array<f32>;
@group(0) @binding(8) var<uniform> limit: Limit;

@compute @workgroup_size(64)
fn pose(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
    @builtin(local_invocation_index) lane: u32,
) {
    let g = wid.x + wid.y * groups.x;
    if g >= limit.groups {
        return;
    }
    let d = draws[table[g]];
    let v = (g - d.first_group) * 64u + lane;
    if v >= d.count {
        return;
    }
    let r = deform(d, v);
    let o = 3u * (d.out_at + v);
    out[o] = r.pos.x;
    out[o + 1u] = r.pos.y;
    out[o + 2u] = r.pos.z;
    if d.normals == 2u && limit.offsets != 0u {
        let on = 3u * limit.vertices + o;
        out[on] = r.nrm.x;
        out[on + 1u] = r.nrm.y;
        out[on + 2u] = r.nrm.z;
    } else if d.normals == 1u {
        let l = length(r.nrm);
        let q = select(vec3<f32>(0.0, 0.0, 1.0), r.nrm / l, l > 0.0);
        let on = 3u * limit.vertices + o;
        out[on] = q.x;
        out[on + 1u] = q.y;
        out[on + 2u] = q.z;
    }
}
