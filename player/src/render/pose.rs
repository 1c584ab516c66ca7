//! Before the three steps, the pose pass: skinning and morphing on the GPU. One compute dispatch
//! a frame poses every deforming draw (skinned, or with morph targets) into one output buffer,
//! whose slices the scene pass then draws like a static primitive's vertex buffers. Per frame
//! the CPU only uploads the joint matrices of every skinned node and each draw's non-zero morph
//! weights (two buffer writes).
//!
//! A pre-pass rather than skinning in the scene's vertex shader: each vertex is posed once a
//! frame however often the rasterizer shades it, the scene pass keeps one vertex path for every
//! draw, and it measured faster on big characters and the same on small ones. One dispatch for
//! all draws, because on lavapipe every dispatch costs milliseconds of its own on a loaded
//! machine. (The README has the measurements.)

use std::collections::HashMap;

use glam::Mat4;
use wgpu::util::DeviceExt;

use crate::error::{Error, Result};
use crate::model::{Model, Posed, Primitive};

/// Invocations per workgroup (pose.wgsl).
const WORKGROUP: u32 = 64;

/// A vertex stream: a range of a buffer.
#[derive(Clone, Debug)]
pub struct Stream {
    /// The buffer.
    pub buffer: wgpu::Buffer,
    /// The range's first byte.
    pub offset: u64,
    /// Its length in bytes.
    pub size: u64,
}

impl Stream {
    /// The whole of `buffer`.
    pub fn whole(buffer: wgpu::Buffer) -> Stream {
        let size = buffer.size();
        Stream {
            buffer,
            offset: 0,
            size,
        }
    }

    /// The slice to bind.
    pub fn slice(&self) -> wgpu::BufferSlice<'_> {
        self.buffer.slice(self.offset..self.offset + self.size)
    }
}

/// Posed vertex streams of one draw.
#[derive(Clone, Debug)]
pub struct Outputs {
    /// Positions (3 floats per vertex): world space for skins, node space otherwise.
    pub positions: Stream,
    /// Unit normals (3 floats per vertex), when the primitive has normals; for a hull with
    /// a line (see [`HullLine`](crate::model::HullLine)), its offsets, posed like directions
    /// (through the skin's linear part, not normalized), when the pass is asked for them.
    pub normals: Option<Stream>,
}

/// `Record::normals`: what a record's second stream holds.
const SECOND_NONE: u32 = 0;
const SECOND_NORMALS: u32 = 1;
const SECOND_OFFSETS: u32 = 2;

/// One deforming draw's record (pose.wgsl's `DeformDraw`).
#[repr(C)]
#[derive(Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
struct Record {
    first_group: u32,
    count: u32,
    out_at: u32,
    sets: u32,
    base_at: u32,
    normals: u32,
    infl_at: u32,
    joint_at: u32,
    delta_at: u32,
    stride: u32,
    morph_at: u32,
    pad: u32,
}

/// Where a primitive's data starts in the shared buffers.
#[derive(Clone, Copy)]
struct PrimAt {
    base_at: u32,
    infl_at: u32,
    delta_at: u32,
    stride: u32,
}

/// The pose pass.
pub struct PosePass {
    pipeline: wgpu::ComputePipeline,
    /// With hulls and their offsets, with hulls, and bodies only.
    bind: [wgpu::BindGroup; 3],
    groups: [u32; 3],
    outputs: HashMap<usize, Outputs>,
    joints: wgpu::Buffer,
    /// Per skinned node, in `joints` order: a draw that shows it.
    joint_draws: Vec<usize>,
    morph: wgpu::Buffer,
    /// Per morphing draw, in `morph` order: the draw and its slot count (1 + targets).
    morph_draws: Vec<(usize, usize)>,
}

fn storage(
    device: &wgpu::Device,
    label: &str,
    contents: &[u8],
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        // wgpu refuses empty bindings: a small zero buffer stands in for absent data.
        contents: if contents.is_empty() {
            &[0; 64]
        } else {
            contents
        },
        usage: wgpu::BufferUsages::STORAGE | usage,
    })
}

fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}

fn to_u32(n: usize, what: &str) -> Result<u32> {
    u32::try_from(n).map_err(|_| Error::msg(format!("too much {what} to pose on the GPU")))
}

impl PosePass {
    /// Uploads what posing needs for every deforming draw of `model` and allocates its outputs;
    /// an error when that is more than the device's storage buffers hold.
    pub fn new(device: &wgpu::Device, model: &Model) -> Result<PosePass> {
        let k = Packed::new(model)?;
        let any_normals = k.records.iter().any(|(_, r)| r.normals != 0);
        let out_floats = 3 * k.vertices * if any_normals { 2 } else { 1 };
        k.check_limits(device, out_floats)?;
        let total_vertices = to_u32(k.vertices, "vertices")?;
        let (layout, pipeline) = pipeline(device);

        let none = wgpu::BufferUsages::empty();
        let dst = wgpu::BufferUsages::COPY_DST;
        let record_list: Vec<Record> = k.records.iter().map(|(_, r)| *r).collect();
        let draws_buf = storage(
            device,
            "pose draws",
            bytemuck::cast_slice(&record_list),
            none,
        );
        let base_buf = storage(device, "pose base", bytemuck::cast_slice(&k.base), none);
        let infl_buf = storage(
            device,
            "pose influences",
            bytemuck::cast_slice(&k.influences),
            none,
        );
        let delta_buf = storage(device, "pose deltas", bytemuck::cast_slice(&k.deltas), none);
        let joints = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("joint matrices"),
            size: 64 * k.joint_count.max(1) as u64,
            usage: wgpu::BufferUsages::STORAGE | dst,
            mapped_at_creation: false,
        });
        let morph = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("morph weights"),
            size: 8 * k.morph_slots.max(2) as u64,
            usage: wgpu::BufferUsages::STORAGE | dst,
            mapped_at_creation: false,
        });
        let table_buf = storage(device, "pose table", bytemuck::cast_slice(&k.table), none);
        let out = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("posed vertices"),
            size: (4 * out_floats as u64).max(64),
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::VERTEX
                | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let groups = [
            k.table.len() as u32,
            k.table.len() as u32,
            k.body_groups as u32,
        ];
        let buffers = [
            &draws_buf, &base_buf, &infl_buf, &delta_buf, &joints, &morph, &table_buf, &out,
        ];
        let bind = [0, 1, 2].map(|v| {
            // The third word: whether hull offsets are posed (a line in pixels).
            let limit = [groups[v], total_vertices, u32::from(v == 0), 0];
            bind_group(device, &layout, buffers, limit)
        });
        Ok(PosePass {
            pipeline,
            bind,
            groups,
            outputs: k.outputs(&out),
            joints,
            joint_draws: k.joint_draws,
            morph,
            morph_draws: k.morph_draws,
        })
    }

    /// No draw deforms: the pass records nothing.
    pub fn is_empty(&self) -> bool {
        self.outputs.is_empty()
    }

    /// The posed streams of draw `draw` (an index into [`Model::draws`]), if it deforms.
    pub fn outputs(&self, draw: usize) -> Option<&Outputs> {
        self.outputs.get(&draw)
    }

    /// Uploads `posed`'s joint matrices and morph weights.
    pub fn update(&self, queue: &wgpu::Queue, model: &Model, posed: &Posed) {
        if !self.joint_draws.is_empty() {
            let mut cols: Vec<[f32; 16]> = Vec::new();
            for &d in &self.joint_draws {
                if let Some(m) = model.joint_matrices(&model.draws[d], posed) {
                    cols.extend(m.iter().map(Mat4::to_cols_array));
                }
            }
            queue.write_buffer(&self.joints, 0, bytemuck::cast_slice(&cols));
        }
        if !self.morph_draws.is_empty() {
            let mut slots: Vec<[f32; 2]> = Vec::new();
            for &(d, n) in &self.morph_draws {
                let start = slots.len();
                slots.resize(start + n, [0.0; 2]);
                let w = model.weights(&model.draws[d], posed);
                let mut active = 0;
                for (t, w) in w.iter().enumerate().filter(|(_, w)| **w != 0.0) {
                    active += 1;
                    slots[start + active] = [t as f32, *w];
                }
                slots[start] = [active as f32, 0.0];
            }
            queue.write_buffer(&self.morph, 0, bytemuck::cast_slice(&slots));
        }
    }

    /// Records the pass (hull draws only when `hulls`, their offsets too when `offsets`: a
    /// line drawn in pixels).
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        hulls: bool,
        offsets: bool,
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let k = match (hulls, offsets) {
            (true, true) => 0,
            (true, false) => 1,
            (false, _) => 2,
        };
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("pose"),
            timestamp_writes: timestamps,
        });
        let groups = self.groups[k];
        if groups == 0 {
            return;
        }
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind[k], &[]);
        let x = groups.min(65535);
        pass.dispatch_workgroups(x, groups.div_ceil(x), 1);
    }
}

/// The pose pass's layout: the contents of its shared buffers and one record per deforming
/// draw, in dispatch order.
#[derive(Default)]
struct Packed {
    /// Rest positions, then normals, of every deforming primitive.
    base: Vec<f32>,
    /// Joint indices and weight bits of every influence.
    influences: Vec<u32>,
    /// Morph target deltas.
    deltas: Vec<f32>,
    /// Where each primitive's data starts.
    prims: HashMap<usize, PrimAt>,
    /// The first joint matrix of each skinned node.
    joint_at: HashMap<usize, u32>,
    joint_count: usize,
    /// Per skinned node, in joint matrix order: a draw that shows it.
    joint_draws: Vec<usize>,
    morph_slots: usize,
    /// Per morphing draw, in morph weight order: the draw and its slot count (1 + targets).
    morph_draws: Vec<(usize, usize)>,
    /// The draw and its record, in dispatch order.
    records: Vec<(usize, Record)>,
    /// Per workgroup, its record.
    table: Vec<u32>,
    /// Posed vertices of all records.
    vertices: usize,
    /// Workgroups of the bodies (the hulls' follow).
    body_groups: usize,
}

impl Packed {
    /// Lays out every deforming draw of `model` that has vertices.
    fn new(model: &Model) -> Result<Packed> {
        // Bodies first, then hulls: a frame without outlines runs the first part alone.
        let mut order: Vec<usize> = (0..model.draws.len())
            .filter(|&i| {
                let d = &model.draws[i];
                d.deforms(model) && !model.primitives[d.primitive].positions.is_empty()
            })
            .collect();
        order.sort_by_key(|&i| model.primitives[model.draws[i].primitive].hull);
        let mut k = Packed::default();
        for &i in &order {
            k.push_draw(model, i)?;
        }
        Ok(k)
    }

    /// Adds draw `i`: its primitive's data (once per primitive), joint and morph slots, its
    /// record and workgroups.
    fn push_draw(&mut self, model: &Model, i: usize) -> Result<()> {
        let d = &model.draws[i];
        let p = &model.primitives[d.primitive];
        let n = p.positions.len();
        let at = match self.prims.get(&d.primitive) {
            Some(&at) => at,
            None => {
                let at = self.push_prim(p)?;
                self.prims.insert(d.primitive, at);
                at
            }
        };
        let joints_of_node = match d.skin {
            Some(s) => *self.joint_at.entry(d.node).or_insert_with(|| {
                let first = self.joint_count;
                self.joint_count += model.rig.skins[s].joints.len();
                self.joint_draws.push(i);
                first as u32
            }),
            None => 0,
        };
        let morph_at = self.morph_slots;
        if !p.targets.is_empty() {
            self.morph_slots += 1 + p.targets.len();
            self.morph_draws.push((i, 1 + p.targets.len()));
        }
        let groups = n.div_ceil(WORKGROUP as usize);
        let record = Record {
            first_group: to_u32(self.table.len(), "vertices")?,
            count: to_u32(n, "vertices")?,
            out_at: to_u32(self.vertices, "vertices")?,
            sets: p.skinning.as_ref().map_or(0, |s| s.sets) as u32,
            base_at: at.base_at,
            normals: match second_stream(p) {
                None => SECOND_NONE,
                Some((_, false)) => SECOND_NORMALS,
                Some((_, true)) => SECOND_OFFSETS,
            },
            infl_at: at.infl_at,
            joint_at: joints_of_node,
            delta_at: at.delta_at,
            stride: at.stride,
            morph_at: to_u32(morph_at, "morph targets")?,
            pad: 0,
        };
        self.table
            .extend(std::iter::repeat_n(self.records.len() as u32, groups));
        if !p.hull {
            self.body_groups = self.table.len();
        }
        self.records.push((i, record));
        self.vertices += n;
        Ok(())
    }

    /// Appends primitive `p`'s rest vertices, influences and morph deltas.
    fn push_prim(&mut self, p: &Primitive) -> Result<PrimAt> {
        let n = p.positions.len();
        let (base, influences, deltas) = (&mut self.base, &mut self.influences, &mut self.deltas);
        let base_at = to_u32(base.len(), "vertex data")?;
        base.extend_from_slice(p.positions.as_flattened());
        let second = second_stream(p);
        if let Some((values, _)) = second {
            base.extend_from_slice(values.as_flattened());
        }
        let infl_at = to_u32(influences.len(), "skin data")?;
        if let Some(s) = &p.skinning {
            for (j, w) in s.joints.iter().zip(&s.weights) {
                influences.extend_from_slice(j);
                influences.extend(w.map(f32::to_bits));
            }
        }
        let offsets = second.map(|s| s.1);
        let second_deltas = |t| second_deltas(t, offsets);
        let target_normals = p.targets.iter().any(|t| second_deltas(t).is_some());
        let stride = if target_normals { 6 * n } else { 3 * n };
        let delta_at = to_u32(deltas.len(), "morph data")?;
        for target in &p.targets {
            let start = deltas.len();
            deltas.resize(start + stride, 0.0);
            if let Some(dp) = &target.positions {
                deltas[start..start + 3 * n].copy_from_slice(dp.as_flattened());
            }
            if let (true, Some(dn)) = (target_normals, second_deltas(target)) {
                deltas[start + 3 * n..start + 6 * n].copy_from_slice(dn.as_flattened());
            }
        }
        let at = PrimAt {
            base_at,
            infl_at,
            delta_at,
            stride: to_u32(stride, "morph data")?,
        };
        Ok(at)
    }

    /// An error unless everything fits the device's storage buffers, `out_floats` posed floats
    /// included.
    fn check_limits(&self, device: &wgpu::Device, out_floats: usize) -> Result<()> {
        let (base, influences, deltas) = (&self.base, &self.influences, &self.deltas);
        // Everything must fit the device's storage buffers (a validation error would panic).
        let limit = device.limits().max_storage_buffer_binding_size;
        let sizes = [
            ("vertex data", 4 * base.len() as u64),
            ("skin data", 4 * influences.len() as u64),
            ("morph targets", 4 * deltas.len() as u64),
            ("posed vertices", 4 * out_floats as u64),
        ];
        if let Some((what, size)) = sizes.iter().find(|(_, s)| *s > limit) {
            return Err(Error::msg(format!(
                "the model's {what} for GPU skinning and morphing ({} MiB) is over this GPU's storage buffer limit ({} MiB)",
                size >> 20,
                limit >> 20
            )));
        }
        Ok(())
    }

    /// Each record's posed streams: slices of `out`, positions first, then normals.
    fn outputs(&self, out: &wgpu::Buffer) -> HashMap<usize, Outputs> {
        let (records, vertices) = (&self.records, self.vertices);
        let mut outputs = HashMap::new();
        for (i, r) in records {
            let stream = |at: u64| Stream {
                buffer: out.clone(),
                offset: at,
                size: 12 * r.count as u64,
            };
            outputs.insert(
                *i,
                Outputs {
                    positions: stream(12 * r.out_at as u64),
                    normals: (r.normals != 0)
                        .then(|| stream(12 * (vertices as u64 + r.out_at as u64))),
                },
            );
        }
        outputs
    }
}

/// The pose pass's bind group: `buffers` at bindings 0 to 7 and a uniform of `limit` at 8.
fn bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    buffers: [&wgpu::Buffer; 8],
    limit: [u32; 4],
) -> wgpu::BindGroup {
    let limit = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("pose limit"),
        contents: bytemuck::cast_slice(&limit),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let mut entries: Vec<wgpu::BindGroupEntry> = buffers
        .iter()
        .enumerate()
        .map(|(b, buf)| entry(b as u32, buf))
        .collect();
    entries.push(entry(8, &limit));
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("pose"),
        layout,
        entries: &entries,
    })
}

/// A primitive's second posed stream: its normals, or a hull's offsets (`true`) when it has a
/// line to draw in pixels (hulls have no normals).
fn second_stream(p: &Primitive) -> Option<(&Vec<[f32; 3]>, bool)> {
    match (&p.normals, &p.line) {
        (Some(n), _) => Some((n, false)),
        (None, Some(l)) if !l.offsets.is_empty() => Some((&l.offsets, true)),
        _ => None,
    }
}

/// A target's deltas of the second stream: of the normals, or (`offsets` true) of a hull's
/// offsets.
fn second_deltas(t: &crate::model::MorphTarget, offsets: Option<bool>) -> Option<&Vec<[f32; 3]>> {
    match offsets {
        Some(true) => t.offsets.as_ref(),
        Some(false) => t.normals.as_ref(),
        None => None,
    }
}

/// The pose pass's bind group layout and compute pipeline.
fn pipeline(device: &wgpu::Device) -> (wgpu::BindGroupLayout, wgpu::ComputePipeline) {
    let c = wgpu::ShaderStages::COMPUTE;
    use super::{storage_entry, uniform_entry};
    let mut entries: Vec<_> = (0..7).map(|b| storage_entry(b, c, true)).collect();
    entries.extend([storage_entry(7, c, false), uniform_entry(8, c)]);
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("pose"),
        entries: &entries,
    });
    let module = device.create_shader_module(wgpu::include_wgsl!("pose.wgsl"));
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
    (layout, pipeline)
}
