// Deformation of one vertex, shared by the pose pass (compute) and the scene pass's
// vertex-shader variant; POSE_GROUP is replaced by the bind group index.
//
//   position = skin * (base + sum of weight_t * position delta_t)
//   normal   = cofactor(skin) * (base normal + sum of weight_t * normal delta_t), normalized
//
// where skin = sum over every JOINTS_n/WEIGHTS_n set of weight * joint matrix (joint world
// times inverse bind). Skinned outputs are in world space; unskinned ones stay in the node's
// space (the scene pass applies the node's world matrix).

struct Params {
    count: u32,     // vertices
    sets: u32,      // JOINTS_n/WEIGHTS_n sets; 0: not skinned
    stride: u32,    // floats per morph target in `deltas`: 3 * count, or 6 * count with normals
    normals: u32,   // 1: the primitive has normals to pose
};

// The active morph targets (non-zero weight) of this frame, as (target index, weight).
struct Morph {
    count: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
    list: array<vec2<f32>>,
};

@group(POSE_GROUP) @binding(0) var<uniform> params: Params;
@group(POSE_GROUP) @binding(1) var<storage, read> base: array<f32>;        // positions (3 per vertex), then normals
@group(POSE_GROUP) @binding(2) var<storage, read> influences: array<u32>;  // per vertex and set: 4 joints, 4 weights (f32 bits)
@group(POSE_GROUP) @binding(3) var<storage, read> deltas: array<f32>;      // per target: position deltas, then normal deltas
@group(POSE_GROUP) @binding(4) var<storage, read> joints: array<mat4x4<f32>>;
@group(POSE_GROUP) @binding(5) var<storage, read> morph: Morph;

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

fn deform(v: u32) -> Deformed {
    let n = params.count;
    var p = base3(3u * v);
    var nrm = vec3<f32>(0.0);
    if params.normals != 0u {
        nrm = base3(3u * (n + v));
    }
    for (var k = 0u; k < morph.count; k++) {
        let t = morph.list[k];
        let at = u32(t.x) * params.stride;
        p += t.y * delta3(at + 3u * v);
        if params.stride > 3u * n && params.normals != 0u {
            nrm += t.y * delta3(at + 3u * (n + v));
        }
    }
    if params.sets > 0u {
        var m = mat4x4<f32>(vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0));
        for (var s = 0u; s < params.sets; s++) {
            let at = 8u * (v * params.sets + s);
            for (var c = 0u; c < 4u; c++) {
                let w = bitcast<f32>(influences[at + 4u + c]);
                if w != 0.0 {
                    m += joints[influences[at + c]] * w;
                }
            }
        }
        p = (m * vec4<f32>(p, 1.0)).xyz;
        // The cofactor matrix is the inverse transpose times the determinant: it carries
        // normals through any skin matrix; the sign keeps them pointing out under mirroring.
        let a = m[0].xyz;
        let b = m[1].xyz;
        let c = m[2].xyz;
        let cof = mat3x3<f32>(cross(b, c), cross(c, a), cross(a, b));
        nrm = cof * nrm * sign(dot(a, cross(b, c)));
    }
    var d: Deformed;
    d.pos = p;
    d.nrm = nrm;
    return d;
}
