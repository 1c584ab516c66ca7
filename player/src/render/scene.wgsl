// Scene pass: draws the model. Lit materials get a directional key light plus ambient (Lambert);
// unlit materials (celhull outlines among them) get flat colour.
//
// frame.params.z selects what the colour target receives:
//   0: the final colour (bands off, drawn straight into the output)
//   1: the final colour, alpha = 1 for lit pixels and 0 for unlit ones (input of the colour bands)
//   2: the albedo, alpha = the lighting term for lit pixels and 0 for unlit ones (shading bands)
//
// Primitives without NORMAL are shaded flat (as glTF asks): FLAT_NORMALS takes each
// triangle's normal from the screen-space derivatives of its world position, so skinned and
// morphed triangles get the normal of their posed shape.

override FLAT_NORMALS: bool = false;

struct Frame {
    view_proj: mat4x4<f32>,
    light_dir: vec4<f32>,   // world-space direction towards the light
    params: vec4<f32>,      // x: ambient, y: key intensity, z: target mode
    line: vec4<f32>,        // x: line width in pixels (0: as baked), y: viewport height, z: proj[1][1]
};

struct Instance {
    model: mat4x4<f32>,
    normal: mat4x4<f32>,
    line: vec4<f32>,        // a hull's line: x its baked world width, y its share of the height (0: none)
};

struct Material {
    base_color: vec4<f32>,
    uv_row0: vec4<f32>,
    uv_row1: vec4<f32>,
    params: vec4<f32>,      // x: alpha cutoff, y: textured, z: unlit, w: blend
};

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> instances: array<Instance>;
@group(1) @binding(0) var<uniform> material: Material;
@group(1) @binding(1) var base_tex: texture_2d<f32>;
@group(1) @binding(2) var base_smp: sampler;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) color: vec4<f32>,
    @location(3) world: vec3<f32>,
};

@vertex
fn vs_main(
    @builtin(instance_index) inst: u32,
    @location(0) pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) color: vec4<f32>,
) -> VsOut {
    let i = instances[inst];
    var o = vs_common(i, pos, uv, color);
    o.normal = (i.normal * vec4<f32>(normal, 0.0)).xyz;
    return o;
}

@vertex
fn vs_no_normals(
    @builtin(instance_index) inst: u32,
    @location(0) pos: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) color: vec4<f32>,
) -> VsOut {
    return vs_common(instances[inst], pos, uv, color);
}

fn vs_common(i: Instance, pos: vec3<f32>, uv: vec2<f32>, color: vec4<f32>) -> VsOut {
    var o: VsOut;
    let world = i.model * vec4<f32>(pos, 1.0);
    o.clip = frame.view_proj * world;
    o.world = world.xyz;
    o.normal = vec3<f32>(0.0, 0.0, 1.0);
    let uvh = vec3<f32>(uv, 1.0);
    o.uv = vec2<f32>(dot(material.uv_row0.xyz, uvh), dot(material.uv_row1.xyz, uvh));
    o.color = color;
    return o;
}

fn albedo(v: VsOut) -> vec4<f32> {
    var c = material.base_color * v.color;
    if material.params.y > 0.5 {
        c = c * textureSample(base_tex, base_smp, v.uv);
    }
    return c;
}

// The face normal of flat-shaded primitives; taken first thing in every fragment entry point,
// while control flow is uniform (derivatives need it).
fn flat_normal(v: VsOut) -> vec3<f32> {
    if FLAT_NORMALS {
        // Right-handed world, y down on screen: this cross product faces the viewer, so it is
        // already the normal of the side that is seen.
        return cross(dpdy(v.world), dpdx(v.world));
    }
    return vec3<f32>(0.0);
}

fn shade(v: VsOut, front: bool, c: vec4<f32>, flat_n: vec3<f32>) -> vec4<f32> {
    let mode = frame.params.z;
    let blend = material.params.w > 0.5;
    if material.params.z > 0.5 {
        // Unlit: flat colour; marked unlit (alpha 0) for the bands unless blended.
        return vec4<f32>(c.rgb, select(select(0.0, 1.0, mode < 0.5), c.a, blend));
    }
    var n = normalize(v.normal);
    if FLAT_NORMALS {
        n = normalize(flat_n);
    } else if !front {
        n = -n; // double-sided back faces are lit from their own side
    }
    let light = frame.params.x + frame.params.y * max(dot(n, frame.light_dir.xyz), 0.0);
    if mode > 1.5 {
        return vec4<f32>(c.rgb, select(clamp(light, 1.0 / 255.0, 1.0), c.a, blend));
    }
    return vec4<f32>(c.rgb * light, select(1.0, c.a, blend));
}

@fragment
fn fs_main(v: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let flat_n = flat_normal(v);
    return shade(v, front, albedo(v), flat_n);
}

// A separate entry point, because the mere presence of `discard` turns off early depth testing.
@fragment
fn fs_mask(v: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let flat_n = flat_normal(v);
    let c = albedo(v);
    if c.a < material.params.x {
        discard;
    }
    return shade(v, front, vec4<f32>(c.rgb, 1.0), flat_n);
}

// Position-only path for flat unlit untextured materials (celhull hulls): no attribute stream.
@vertex
fn vs_flat(@builtin(instance_index) inst: u32, @location(0) pos: vec3<f32>) -> @builtin(position) vec4<f32> {
    return frame.view_proj * (instances[inst].model * vec4<f32>(pos, 1.0));
}

@fragment
fn fs_flat() -> @location(0) vec4<f32> {
    let mode = frame.params.z;
    return vec4<f32>(material.base_color.rgb, select(0.0, 1.0, mode < 0.5));
}

// A hull's line in pixels (`--line-px`, or a material's share of the screen height): the hull
// vertex is moved from its body position (its position less its offset) along its offset by
// the world length that `px` pixels have at the body position's depth, times the vertex's
// share of the baked width (folds, thinned parts and width factors keep their proportions).
// At the silhouette, where the offset is across the view, that is `px` pixels on screen at
// every distance. A vertex without an offset (a rim's inner edge) stays where it is.
fn line_px_position(inst: u32, pos: vec3<f32>, offset: vec3<f32>) -> vec4<f32> {
    let i = instances[inst];
    let world = (i.model * vec4<f32>(pos, 1.0)).xyz;
    let o = (i.model * vec4<f32>(offset, 0.0)).xyz;
    let baked = i.line.x;
    let px = select(i.line.y * frame.line.y, frame.line.x, frame.line.x > 0.0);
    if baked <= 0.0 || px <= 0.0 || dot(o, o) == 0.0 {
        return frame.view_proj * vec4<f32>(world, 1.0);
    }
    let body = world - o;
    let clip = frame.view_proj * vec4<f32>(body, 1.0);
    // World units per pixel at view depth w: the viewport's height spans 2 w / proj[1][1].
    let per_px = 2.0 * max(clip.w, 0.0) / (frame.line.z * frame.line.y);
    return frame.view_proj * vec4<f32>(body + o * (px * per_px / baked), 1.0);
}

@vertex
fn vs_flat_px(
    @builtin(instance_index) inst: u32,
    @location(0) pos: vec3<f32>,
    @location(4) offset: vec3<f32>,
) -> @builtin(position) vec4<f32> {
    return line_px_position(inst, pos, offset);
}

@vertex
fn vs_no_normals_px(
    @builtin(instance_index) inst: u32,
    @location(0) pos: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) color: vec4<f32>,
    @location(4) offset: vec3<f32>,
) -> VsOut {
    var o = vs_common(instances[inst], pos, uv, color);
    o.clip = line_px_position(inst, pos, offset);
    return o;
}
