// Step 2, the reduction: exact min and max brightness over the lit pixels of the scene target,
// inside the rectangle that holds every drawn pixel (the rest is background). Brightness is
// never negative, so its f32 bits order like u32; the minimum is kept inverted (~bits) so that
// both slots start at zero (cleared with clear_buffer) and both merge with atomicMax.
//
// main (GPUs): each thread reads a 4x4 block once, the workgroup combines its 64 threads in
// workgroup memory, and one thread per workgroup merges into the global result.

struct Params {
    // x: t1, y: t2 (fractions of the range), z: 1 = shading bands (brightness is alpha)
    t: vec4<f32>,
    // the rectangle holding every drawn pixel: x0, y0, x1, y1 (exclusive)
    rect: vec4<u32>,
};

@group(0) @binding(0) var scene: texture_2d<f32>;
@group(0) @binding(1) var<storage, read_write> minmax: array<atomic<u32>, 2>;
@group(0) @binding(2) var<uniform> params: Params;

var<workgroup> wg_min: atomic<u32>;
var<workgroup> wg_max: atomic<u32>;

fn brightness(t: vec4<f32>) -> f32 {
    if params.t.z > 0.5 {
        return t.a;
    }
    // Rec. 709 luminance of the linear colour (the target is sRGB, loads decode it).
    return dot(t.rgb, vec3<f32>(0.2126, 0.7152, 0.0722));
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) li: u32) {
    let dims = min(textureDimensions(scene), params.rect.zw);
    var lo = 3.0e38;
    var hi = -1.0;
    let base = params.rect.xy + gid.xy * 4u;
    for (var y = 0u; y < 4u; y++) {
        for (var x = 0u; x < 4u; x++) {
            let p = base + vec2<u32>(x, y);
            if p.x < dims.x && p.y < dims.y {
                let t = textureLoad(scene, p, 0);
                if t.a > 0.0 {
                    let b = brightness(t);
                    lo = min(lo, b);
                    hi = max(hi, b);
                }
            }
        }
    }
    if hi >= 0.0 {
        atomicMax(&wg_min, ~bitcast<u32>(lo));
        atomicMax(&wg_max, bitcast<u32>(hi));
    }
    workgroupBarrier();
    if li == 0u {
        let m = atomicLoad(&wg_min);
        if m != 0u {
            atomicMax(&minmax[0], m);
            atomicMax(&minmax[1], atomicLoad(&wg_max));
        }
    }
}


// The layout for CPU rasterizers (lavapipe), where every workgroup carries a fixed cost of about
// a microsecond: as many workgroups as the CPU has threads, each taking a band of rows of the
// rectangle, one row per invocation (lanes step down the rows), no workgroup barrier; every
// invocation merges its own result with the two atomics.
@compute @workgroup_size(64, 1, 1)
fn rows_main(
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(num_workgroups) nw: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    let r = params.rect;
    let per = (r.w - r.y + nw.x - 1u) / nw.x;
    let ya = r.y + wg.x * per;
    let yb = min(ya + per, r.w);
    var lo = 3.0e38;
    var hi = -1.0;
    for (var y = ya + li; y < yb; y += 64u) {
        for (var x = r.x; x < r.z; x++) {
            let t = textureLoad(scene, vec2<u32>(x, y), 0);
            if t.a > 0.0 {
                let b = brightness(t);
                lo = min(lo, b);
                hi = max(hi, b);
            }
        }
    }
    if hi >= 0.0 {
        atomicMax(&minmax[0], ~bitcast<u32>(lo));
        atomicMax(&minmax[1], bitcast<u32>(hi));
    }
}
