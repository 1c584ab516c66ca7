// Pose pass: morphs and skins the vertices of one primitive as one draw shows it, once per
// frame, into vertex buffers the scene pass then draws like any other (deform.wgsl, bound at
// group 0, does the work).

@group(0) @binding(6) var<storage, read_write> out_pos: array<f32>;
@group(0) @binding(7) var<storage, read_write> out_nrm: array<f32>;

@compute @workgroup_size(64)
fn pose(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let v = id.x + id.y * groups.x * 64u;
    if v >= params.count {
        return;
    }
    let d = deform(v);
    let p = d.pos;
    let nrm = d.nrm;
    out_pos[3u * v] = p.x;
    out_pos[3u * v + 1u] = p.y;
    out_pos[3u * v + 2u] = p.z;
    if params.normals != 0u {
        let l = length(nrm);
        let q = select(vec3<f32>(0.0, 0.0, 1.0), nrm / l, l > 0.0);
        out_nrm[3u * v] = q.x;
        out_nrm[3u * v + 1u] = q.y;
        out_nrm[3u * v + 2u] = q.z;
    }
}
