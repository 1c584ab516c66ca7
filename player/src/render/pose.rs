//! Before the three steps, the pose pass: skinning and morphing on the GPU. One compute dispatch
//! per deforming draw (skinned, or with morph targets) writes its posed positions and normals
//! into vertex buffers that the scene pass draws like a static primitive's. Per frame the CPU
//! only uploads joint matrices (per skinned node) and the active morph weights (per draw).
//!
//! A pre-pass rather than skinning in the scene's vertex shader: each vertex is posed exactly
//! once per frame however often the rasterizer shades it, the scene pass keeps one vertex path
//! for every draw, and the pass has a GPU time of its own (see the README for the measurements).

use std::collections::HashMap;

use glam::Mat4;
use wgpu::util::DeviceExt;

use crate::model::{Model, Posed};

/// Invocations per workgroup (pose.wgsl).
const WORKGROUP: u32 = 64;

/// Posed vertex streams of one draw.
pub struct Outputs {
    /// Positions (3 floats per vertex): world space for skins, node space otherwise.
    pub positions: wgpu::Buffer,
    /// Unit normals (3 floats per vertex), when the primitive has normals.
    pub normals: Option<wgpu::Buffer>,
}

struct PoseDraw {
    /// Index into [`Model::draws`].
    draw: usize,
    /// The same inputs for the scene's vertex-shader variant.
    vertex_bind: wgpu::BindGroup,
    hull: bool,
    groups: (u32, u32),
    bind: wgpu::BindGroup,
    /// This draw's active morph targets (none: no morph targets).
    morph: Option<wgpu::Buffer>,
}

/// The pose pass.
pub struct PosePass {
    pipeline: wgpu::ComputePipeline,
    vertex_layout: wgpu::BindGroupLayout,
    draws: Vec<PoseDraw>,
    outputs: HashMap<usize, Outputs>,
    /// Joint matrices per skinned node, with a draw that shows it.
    joints: Vec<(usize, wgpu::Buffer)>,
}

/// Storage that only depends on the primitive (shared by the draws that show it).
struct PrimBuffers {
    params: wgpu::Buffer,
    base: wgpu::Buffer,
    influences: wgpu::Buffer,
    deltas: wgpu::Buffer,
    targets: usize,
}

fn storage(device: &wgpu::Device, label: &str, contents: &[u8]) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        // wgpu refuses empty bindings: a small zero buffer stands in for absent data.
        contents: if contents.is_empty() {
            &[0; 16]
        } else {
            contents
        },
        usage: wgpu::BufferUsages::STORAGE,
    })
}

fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}

fn prim_buffers(device: &wgpu::Device, model: &Model, prim: usize) -> PrimBuffers {
    let p = &model.primitives[prim];
    let n = p.positions.len();
    let mut base: Vec<f32> = p.positions.as_flattened().to_vec();
    if let Some(normals) = &p.normals {
        base.extend_from_slice(normals.as_flattened());
    }
    let mut influences: Vec<u32> = Vec::new();
    let sets = p.skinning.as_ref().map_or(0, |s| s.sets);
    if let Some(s) = &p.skinning {
        influences.reserve(8 * s.joints.len());
        for (j, w) in s.joints.iter().zip(&s.weights) {
            influences.extend_from_slice(j);
            influences.extend(w.map(f32::to_bits));
        }
    }
    let target_normals = p.normals.is_some() && p.targets.iter().any(|t| t.normals.is_some());
    let stride = if target_normals { 6 * n } else { 3 * n };
    let mut deltas = vec![0f32; stride * p.targets.len()];
    for (t, target) in p.targets.iter().enumerate() {
        let at = t * stride;
        if let Some(d) = &target.positions {
            deltas[at..at + 3 * n].copy_from_slice(d.as_flattened());
        }
        if let (true, Some(d)) = (target_normals, &target.normals) {
            deltas[at + 3 * n..at + 6 * n].copy_from_slice(d.as_flattened());
        }
    }
    let params = [
        n as u32,
        sets as u32,
        stride as u32,
        p.normals.is_some() as u32,
    ];
    PrimBuffers {
        params: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("pose params"),
            contents: bytemuck::cast_slice(&params),
            usage: wgpu::BufferUsages::UNIFORM,
        }),
        base: storage(device, "pose base", bytemuck::cast_slice(&base)),
        influences: storage(device, "pose influences", bytemuck::cast_slice(&influences)),
        deltas: storage(device, "pose deltas", bytemuck::cast_slice(&deltas)),
        targets: p.targets.len(),
    }
}

impl PosePass {
    /// Uploads what posing needs for every deforming draw of `model` and allocates its outputs.
    pub fn new(device: &wgpu::Device, model: &Model) -> PosePass {
        use super::{storage_entry, uniform_entry};
        let c = wgpu::ShaderStages::COMPUTE;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("pose"),
            entries: &[
                uniform_entry(0, c),
                storage_entry(1, c, true),
                storage_entry(2, c, true),
                storage_entry(3, c, true),
                storage_entry(4, c, true),
                storage_entry(5, c, true),
                storage_entry(6, c, false),
                storage_entry(7, c, false),
            ],
        });
        let v = wgpu::ShaderStages::VERTEX;
        let vertex_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("deform (vertex)"),
            entries: &[
                uniform_entry(0, v),
                storage_entry(1, v, true),
                storage_entry(2, v, true),
                storage_entry(3, v, true),
                storage_entry(4, v, true),
                storage_entry(5, v, true),
            ],
        });
        let source = format!("{}\n{}", deform_source("0"), include_str!("pose.wgsl"));
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("pose.wgsl"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("pose"),
            layout: Some(
                &device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some("pose"),
                    bind_group_layouts: &[Some(&layout)],
                    immediate_size: 0,
                }),
            ),
            module: &module,
            entry_point: Some("pose"),
            compilation_options: Default::default(),
            cache: None,
        });
        let dummy = storage(device, "pose dummy", &[0; 64]);
        let no_morph = storage(device, "no morph", &[0; 24]);
        let mut prims: HashMap<usize, PrimBuffers> = HashMap::new();
        let mut joints: HashMap<usize, wgpu::Buffer> = HashMap::new();
        let mut joint_list = Vec::new();
        let mut draws = Vec::new();
        let mut outputs = HashMap::new();
        for (i, d) in model.draws.iter().enumerate() {
            let p = &model.primitives[d.primitive];
            if !d.deforms(model) || p.positions.is_empty() {
                continue;
            }
            let pb = prims
                .entry(d.primitive)
                .or_insert_with(|| prim_buffers(device, model, d.primitive));
            let joint_buf = d.skin.map(|s| {
                joints
                    .entry(d.node)
                    .or_insert_with(|| {
                        let n = model.rig.skins[s].joints.len().max(1);
                        let b = device.create_buffer(&wgpu::BufferDescriptor {
                            label: Some("joint matrices"),
                            size: 64 * n as u64,
                            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                            mapped_at_creation: false,
                        });
                        joint_list.push((i, b.clone()));
                        b
                    })
                    .clone()
            });
            let morph = (pb.targets > 0).then(|| {
                device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("morph weights"),
                    size: 16 + 8 * pb.targets as u64,
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                })
            });
            let n = p.positions.len() as u64;
            let out = |label| {
                device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size: 12 * n,
                    usage: wgpu::BufferUsages::STORAGE
                        | wgpu::BufferUsages::VERTEX
                        | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                })
            };
            let o = Outputs {
                positions: out("posed positions"),
                normals: p.normals.as_ref().map(|_| out("posed normals")),
            };
            let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("pose"),
                layout: &layout,
                entries: &[
                    entry(0, &pb.params),
                    entry(1, &pb.base),
                    entry(2, &pb.influences),
                    entry(3, &pb.deltas),
                    entry(4, joint_buf.as_ref().unwrap_or(&dummy)),
                    entry(5, morph.as_ref().unwrap_or(&no_morph)),
                    entry(6, &o.positions),
                    entry(7, o.normals.as_ref().unwrap_or(&o.positions)),
                ],
            });
            let vertex_bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("deform (vertex)"),
                layout: &vertex_layout,
                entries: &[
                    entry(0, &pb.params),
                    entry(1, &pb.base),
                    entry(2, &pb.influences),
                    entry(3, &pb.deltas),
                    entry(4, joint_buf.as_ref().unwrap_or(&dummy)),
                    entry(5, morph.as_ref().unwrap_or(&no_morph)),
                ],
            });
            let groups = (n as u32).div_ceil(WORKGROUP);
            let x = groups.min(65535);
            draws.push(PoseDraw {
                draw: i,
                vertex_bind,
                hull: p.hull,
                groups: (x, groups.div_ceil(x)),
                bind,
                morph,
            });
            outputs.insert(i, o);
        }
        PosePass {
            pipeline,
            vertex_layout,
            draws,
            outputs,
            joints: joint_list,
        }
    }

    /// The layout of [`PosePass::vertex_group`] (the scene's vertex-shader variant).
    pub fn vertex_layout(&self) -> &wgpu::BindGroupLayout {
        &self.vertex_layout
    }

    /// The deformation inputs of draw `draw` for skinning in the scene's vertex shader.
    pub fn vertex_group(&self, draw: usize) -> Option<&wgpu::BindGroup> {
        self.draws
            .iter()
            .find(|d| d.draw == draw)
            .map(|d| &d.vertex_bind)
    }

    /// No draw deforms: the pass records nothing.
    pub fn is_empty(&self) -> bool {
        self.draws.is_empty()
    }

    /// The posed streams of draw `draw` (an index into [`Model::draws`]), if it deforms.
    pub fn outputs(&self, draw: usize) -> Option<&Outputs> {
        self.outputs.get(&draw)
    }

    /// Uploads `posed`'s joint matrices and morph weights.
    pub fn update(&self, queue: &wgpu::Queue, model: &Model, posed: &Posed) {
        for (draw, buf) in &self.joints {
            if let Some(m) = model.joint_matrices(&model.draws[*draw], posed) {
                let cols: Vec<[f32; 16]> = m.iter().map(Mat4::to_cols_array).collect();
                queue.write_buffer(buf, 0, bytemuck::cast_slice(&cols));
            }
        }
        for pd in &self.draws {
            let Some(buf) = &pd.morph else { continue };
            let w = model.weights(&model.draws[pd.draw], posed);
            let active: Vec<[f32; 2]> = w
                .iter()
                .enumerate()
                .filter(|(_, w)| **w != 0.0)
                .map(|(t, w)| [t as f32, *w])
                .collect();
            let mut bytes = Vec::with_capacity(16 + 8 * active.len());
            bytes.extend_from_slice(&(active.len() as u32).to_le_bytes());
            bytes.extend_from_slice(&[0; 12]);
            bytes.extend_from_slice(bytemuck::cast_slice(&active));
            queue.write_buffer(buf, 0, &bytes);
        }
    }

    /// Records the pass (hull draws only when `hulls`).
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        hulls: bool,
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("pose"),
            timestamp_writes: timestamps,
        });
        pass.set_pipeline(&self.pipeline);
        for d in &self.draws {
            if d.hull && !hulls {
                continue;
            }
            pass.set_bind_group(0, &d.bind, &[]);
            pass.dispatch_workgroups(d.groups.0, d.groups.1, 1);
        }
    }
}

/// deform.wgsl with its bindings in bind group `group`.
pub fn deform_source(group: &str) -> String {
    include_str!("deform.wgsl").replace("POSE_GROUP", group)
}
