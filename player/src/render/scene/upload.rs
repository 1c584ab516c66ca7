//! GPU copies of the model for the scene pass: each primitive's buffers and bound points, each
//! draw's record and instance transform, and the frame's uniform and instance buffers.

use std::collections::HashMap;

use glam::Mat4;
use wgpu::util::DeviceExt;

use super::{FrameUniform, GpuDraw, PipeKey};
use crate::model::{AlphaMode, Model};
use crate::render::pose::{PosePass, Stream};

/// One draw's transforms in the instance buffer (scene.wgsl).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct InstanceData {
    model: [[f32; 4]; 4],
    normal: [[f32; 4]; 4],
    /// A hull's line (scene.wgsl `Instance.line`): its baked world width, its share of the
    /// viewport height (0: none), unused, unused.
    line: [f32; 4],
}

/// A primitive on the GPU.
pub(super) struct GpuPrim {
    /// Static vertex streams (absent when every draw of the primitive deforms).
    pub(super) positions: Option<Stream>,
    pub(super) normals: Option<Stream>,
    /// A hull's offsets (static, where some draw of it is rigid).
    pub(super) offsets: Option<Stream>,
    pub(super) attrs: wgpu::Buffer,
    pub(super) indices: wgpu::Buffer,
    pub(super) count: u32,
    /// Object-space points whose convex hull holds every vertex (see [`bound_points`]).
    pub(super) bound_points: Vec<glam::Vec3>,
}

/// Primitives with at most this many vertices bound themselves with their vertices.
const EXACT_BOUND_VERTICES: usize = 4096;
/// Cells per axis of the grid that bounds larger primitives.
const BOUND_GRID: usize = 16;

/// Points whose convex hull holds every vertex of `positions`, for the per-frame screen
/// rectangle: the vertices themselves for small primitives; for larger ones, the corners of the
/// bounding box of the vertices in each occupied cell of a 16^3 grid over the primitive's box
/// (some ten thousand points for a million vertices, at most a cell's size looser than exact),
/// unless that gives more points than vertices.
fn bound_points(positions: &[[f32; 3]]) -> Vec<glam::Vec3> {
    use glam::Vec3;
    if positions.len() <= EXACT_BOUND_VERTICES {
        return positions.iter().map(|p| Vec3::from(*p)).collect();
    }
    let (lo, hi) = crate::model::bounds_of(positions);
    let n = BOUND_GRID as f32;
    let scale = (hi - lo).max(Vec3::splat(1e-30)).recip() * n;
    let mut cells: HashMap<(usize, usize, usize), (Vec3, Vec3)> = HashMap::new();
    for p in positions {
        let p = Vec3::from(*p);
        let c = ((p - lo) * scale).clamp(Vec3::ZERO, Vec3::splat(n - 1.0));
        let e = cells
            .entry((c.x as usize, c.y as usize, c.z as usize))
            .or_insert((p, p));
        e.0 = e.0.min(p);
        e.1 = e.1.max(p);
    }
    if cells.len() * 8 >= positions.len() {
        return positions.iter().map(|p| Vec3::from(*p)).collect();
    }
    let mut out = Vec::with_capacity(cells.len() * 8);
    for (a, b) in cells.into_values() {
        for i in 0..8 {
            out.push(Vec3::new(
                if i & 1 == 0 { a.x } else { b.x },
                if i & 2 == 0 { a.y } else { b.y },
                if i & 4 == 0 { a.z } else { b.z },
            ));
        }
    }
    out
}

/// Uploads every primitive: static vertex streams where some draw of it is rigid, UVs and
/// colours, indices, and its bound points.
pub(super) fn prims(device: &wgpu::Device, model: &Model) -> Vec<GpuPrim> {
    let mut rigid_use = vec![false; model.primitives.len()];
    for d in &model.draws {
        rigid_use[d.primitive] |= !d.deforms(model);
    }
    model
        .primitives
        .iter()
        .zip(&rigid_use)
        .map(|(p, &rigid)| {
            let mk = |label, contents: &[u8], usage| {
                device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    // wgpu refuses empty buffers; a 4-byte dummy keeps empty primitives legal.
                    contents: if contents.is_empty() {
                        &[0; 4]
                    } else {
                        contents
                    },
                    usage,
                })
            };
            GpuPrim {
                positions: rigid.then(|| {
                    Stream::whole(mk(
                        "positions",
                        bytemuck::cast_slice(&p.positions),
                        wgpu::BufferUsages::VERTEX,
                    ))
                }),
                normals: p.normals.as_ref().filter(|_| rigid).map(|n| {
                    Stream::whole(mk(
                        "normals",
                        bytemuck::cast_slice(n),
                        wgpu::BufferUsages::VERTEX,
                    ))
                }),
                offsets: p
                    .line
                    .as_ref()
                    .filter(|l| rigid && !l.offsets.is_empty())
                    .map(|l| {
                        Stream::whole(mk(
                            "offsets",
                            bytemuck::cast_slice(&l.offsets),
                            wgpu::BufferUsages::VERTEX,
                        ))
                    }),
                attrs: mk(
                    "attrs",
                    bytemuck::cast_slice(&p.attrs),
                    wgpu::BufferUsages::VERTEX,
                ),
                indices: mk(
                    "indices",
                    bytemuck::cast_slice(&p.indices),
                    wgpu::BufferUsages::INDEX,
                ),
                count: p.indices.len() as u32,
                bound_points: bound_points(&p.positions),
            }
        })
        .collect()
}

/// One record per draw (pipeline key, material, vertex streams: its primitive's or the pose
/// pass's outputs) and its rest instance transform, in drawing order.
pub(super) fn draws(
    model: &Model,
    pose: &PosePass,
    gpu_prims: &[GpuPrim],
) -> (Vec<InstanceData>, Vec<GpuDraw>) {
    let mut instances = Vec::with_capacity(model.draws.len());
    let mut draws = Vec::with_capacity(model.draws.len());
    for (i, d) in model.draws.iter().enumerate() {
        let p = &model.primitives[d.primitive];
        let m = &model.materials[p.material];
        let flat = m.unlit
            && m.base_texture.is_none()
            && m.alpha_mode == AlphaMode::Opaque
            && p.attrs.iter().all(|a| a.color == [255; 4]);
        let skinned = d.skin.is_some();
        let line = p.line.as_ref().map_or([0.0; 4], |l| {
            [l.width, l.screen_width.unwrap_or(0.0), 0.0, 0.0]
        });
        instances.push(instance(
            if skinned { Mat4::IDENTITY } else { d.world },
            line,
        ));
        let with_offsets = p.line.as_ref().is_some_and(|l| !l.offsets.is_empty());
        let (positions, normals, offsets) = match pose.outputs(i) {
            // A hull's second posed stream holds its offsets (hulls have no normals).
            Some(o) if with_offsets => (Some(o.positions.clone()), None, o.normals.clone()),
            Some(o) => (Some(o.positions.clone()), o.normals.clone(), None),
            None => {
                let g = &gpu_prims[d.primitive];
                (g.positions.clone(), g.normals.clone(), g.offsets.clone())
            }
        };
        draws.push(GpuDraw {
            index: i,
            prim: d.primitive,
            material: p.material,
            instance: i as u32,
            key: PipeKey {
                flat,
                normals: p.normals.is_some(),
                cull: !m.double_sided,
                cw: d.mirrored,
                alpha: m.alpha_mode,
                px: false,
            },
            hull: p.hull,
            center: d.world.transform_point3((p.bounds.0 + p.bounds.1) * 0.5),
            world: d.world,
            positions,
            normals,
            offsets,
            line,
            skinned,
            points: None,
        });
    }
    // Opaque first, hulls after bodies (their fragments then fail the depth test early),
    // blended last.
    draws.sort_by_key(|d| (d.key.alpha == AlphaMode::Blend, d.hull, d.key.flat));
    if instances.is_empty() {
        instances.push(instance(Mat4::IDENTITY, [0.0; 4]));
    }
    (instances, draws)
}

/// The frame uniform buffer, the instance buffer holding `instances`, and their bind group.
pub(super) fn frame(
    device: &wgpu::Device,
    frame_layout: &wgpu::BindGroupLayout,
    instances: &[InstanceData],
) -> (wgpu::Buffer, wgpu::Buffer, wgpu::BindGroup) {
    let inst_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("instances"),
        contents: bytemuck::cast_slice(instances),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
    });
    let frame_buf = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("frame"),
        size: std::mem::size_of::<FrameUniform>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let frame_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("frame"),
        layout: frame_layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: frame_buf.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: inst_buf.as_entire_binding(),
            },
        ],
    });
    (frame_buf, inst_buf, frame_bg)
}

/// The instance data of a draw with world transform `world` (and a hull's `line`).
pub(super) fn instance(world: Mat4, line: [f32; 4]) -> InstanceData {
    InstanceData {
        model: world.to_cols_array_2d(),
        normal: world.inverse().transpose().to_cols_array_2d(),
        line,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bound_points_hold_every_vertex() {
        let small = crate::synth::torus(8, 8).positions;
        assert_eq!(bound_points(&small).len(), small.len());
        let big = crate::synth::torus_knot(300, 100).positions;
        assert!(big.len() > EXACT_BOUND_VERTICES);
        let pts = bound_points(&big);
        assert!(pts.len() < big.len(), "{} points", pts.len());
        // The points are box corners, 8 per occupied cell: every vertex lies in one of the boxes.
        let boxes: Vec<(glam::Vec3, glam::Vec3)> =
            pts.chunks_exact(8).map(|c| (c[0], c[7])).collect();
        for v in &big {
            let v = glam::Vec3::from(*v);
            assert!(
                boxes
                    .iter()
                    .any(|(a, b)| v.cmpge(*a).all() && v.cmple(*b).all()),
                "vertex {v} outside every box"
            );
        }
    }
}
