// Step 3, the quantize pass: one full-screen triangle that reads the scene target once and writes
// the output. Lit pixels get the brightness of their band, (min+t1)/2, (t1+t2)/2 or (t2+max)/2,
// with the hue kept by scaling the colour by new/old brightness (colour bands), or multiply the
// albedo by the banded lighting term (shading bands). Unlit and background pixels pass through.

struct Params {
    // x: t1, y: t2 (fractions of the range), z: 1 = shading bands
    t: vec4<f32>,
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
