// Step 3, the quantize pass: one full-screen triangle that reads the scene target once and writes
// the output. Lit pixels get the brightness of their band, (min+t1)/2, (t1+t2)/2 or (t2+max)/2,
// with the hue kept by scaling the colour by new/old brightness (colour bands), or multiply the
// albedo by the banded lighting term (shading bands). Unlit and background pixels pass through.

struct Params {
    // x: t1, y: t2 (fractions of the range), z: 1 = shading bands
    t: vec4<f32>,
    // the rectangle holding every drawn pixel: x0, y0, x1, y1 (exclusive)
    rect: vec4<u32>,
};

@group(0) @binding(0) var scene: texture_2d<f32>;
@group(0) @binding(1) var<storage, read> minmax: array<u32, 2>;
@group(0) @binding(2) var<uniform> params: Params;

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

/// The band value for brightness `b` given the measured range.
fn band(b: f32, lo: f32, hi: f32) -> f32 {
    let t1 = lo + (hi - lo) * params.t.x;
    let t2 = lo + (hi - lo) * params.t.y;
    if b < t1 {
        return (lo + t1) * 0.5;
    }
    if b < t2 {
        return (t1 + t2) * 0.5;
    }
    return (t2 + hi) * 0.5;
}

@fragment
fn fs_main(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let t = textureLoad(scene, vec2<u32>(pos.xy), 0);
    let inv_lo = minmax[0];
    if t.a == 0.0 || inv_lo == 0u {
        return vec4<f32>(t.rgb, 1.0);
    }
    let lo = bitcast<f32>(~inv_lo);
    let hi = bitcast<f32>(minmax[1]);
    if params.t.z > 0.5 {
        return vec4<f32>(t.rgb * band(t.a, lo, hi), 1.0);
    }
    let b = dot(t.rgb, vec3<f32>(0.2126, 0.7152, 0.0722));
    let scale = select(band(b, lo, hi) / b, 0.0, b <= 0.0);
    return vec4<f32>(t.rgb * scale, 1.0);
}

// ---- Compute variants, used when the output can be written as a storage texture (offscreen).
// On a CPU rasterizer a compute dispatch costs well under a full-screen draw. Each thread does a
// 4x4 block. The output is Rgba8Unorm holding sRGB bytes, so lit pixels are encoded here and
// unlit/background pixels are copied bit for bit from the raw (non-sRGB) view of the target.

@group(0) @binding(3) var scene_raw: texture_2d<f32>;
@group(0) @binding(4) var output: texture_storage_2d<rgba8unorm, write>;
@group(0) @binding(5) var<storage, read_write> next_minmax: array<atomic<u32>, 2>;

fn encode_srgb(c: vec3<f32>) -> vec3<f32> {
    let x = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
    return select(1.055 * pow(x, vec3<f32>(1.0 / 2.4)) - 0.055, x * 12.92, x <= vec3<f32>(0.0031308));
}

fn brightness(t: vec4<f32>) -> f32 {
    if params.t.z > 0.5 {
        return t.a;
    }
    return dot(t.rgb, vec3<f32>(0.2126, 0.7152, 0.0722));
}

/// Quantizes one pixel with the range [lo, hi] (or copies it when unlit or no range).
fn quantize_pixel(p: vec2<u32>, t: vec4<f32>, have: bool, lo: f32, hi: f32) {
    if t.a == 0.0 || !have {
        textureStore(output, p, vec4<f32>(textureLoad(scene_raw, p, 0).rgb, 1.0));
        return;
    }
    var c: vec3<f32>;
    if params.t.z > 0.5 {
        c = t.rgb * band(t.a, lo, hi);
    } else {
        let b = brightness(t);
        c = t.rgb * select(band(b, lo, hi) / b, 0.0, b <= 0.0);
    }
    textureStore(output, p, vec4<f32>(encode_srgb(c), 1.0));
}

@compute @workgroup_size(8, 8, 1)
fn cs_quantize(@builtin(global_invocation_id) gid: vec3<u32>) {
    let dims = min(textureDimensions(scene), params.rect.zw);
    let inv_lo = minmax[0];
    let lo = bitcast<f32>(~inv_lo);
    let hi = bitcast<f32>(minmax[1]);
    for (var y = 0u; y < 4u; y++) {
        for (var x = 0u; x < 4u; x++) {
            let p = params.rect.xy + gid.xy * 4u + vec2<u32>(x, y);
            if p.x < dims.x && p.y < dims.y {
                quantize_pixel(p, textureLoad(scene, p, 0), inv_lo != 0u, lo, hi);
            }
        }
    }
}

var<workgroup> wg_min: atomic<u32>;
var<workgroup> wg_max: atomic<u32>;

// The fast mode: quantize with the previous frame's min/max while measuring this frame's, so the
// scene target is read once. Exact for a still camera; one frame late when the view changes.
@compute @workgroup_size(8, 8, 1)
fn cs_fused(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) li: u32) {
    let dims = min(textureDimensions(scene), params.rect.zw);
    let inv_lo = minmax[0];
    let lo = bitcast<f32>(~inv_lo);
    let hi = bitcast<f32>(minmax[1]);
    var my_lo = 3.0e38;
    var my_hi = -1.0;
    for (var y = 0u; y < 4u; y++) {
        for (var x = 0u; x < 4u; x++) {
            let p = params.rect.xy + gid.xy * 4u + vec2<u32>(x, y);
            if p.x < dims.x && p.y < dims.y {
                let t = textureLoad(scene, p, 0);
                if t.a > 0.0 {
                    let b = brightness(t);
                    my_lo = min(my_lo, b);
                    my_hi = max(my_hi, b);
                }
                quantize_pixel(p, t, inv_lo != 0u, lo, hi);
            }
        }
    }
    if my_hi >= 0.0 {
        atomicMax(&wg_min, ~bitcast<u32>(my_lo));
        atomicMax(&wg_max, bitcast<u32>(my_hi));
    }
    workgroupBarrier();
    if li == 0u {
        let m = atomicLoad(&wg_min);
        if m != 0u {
            atomicMax(&next_minmax[0], m);
            atomicMax(&next_minmax[1], atomicLoad(&wg_max));
        }
    }
}

