// Pose pass: one dispatch a frame skins and morphs every deforming draw (deform.wgsl, bound at
// group 0, does the work) into one output buffer that the scene pass then draws from like any
// vertex buffer: positions of every draw first (3 floats a vertex), then their normals.
// Workgroups never straddle two draws: `table` gives each workgroup its draw.

struct Limit {
    groups: u32,    // workgroups to run: the bodies' alone, or every draw's with the hulls
    vertices: u32,  // vertices in the output (where the normals start)
    pad0: u32,
    pad1: u32,
};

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
    if d.normals != 0u {
        let l = length(r.nrm);
        let q = select(vec3<f32>(0.0, 0.0, 1.0), r.nrm / l, l > 0.0);
        let on = 3u * limit.vertices + o;
        out[on] = q.x;
        out[on + 1u] = q.y;
        out[on + 2u] = q.z;
    }
}
