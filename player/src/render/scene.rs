//! Step 1 of the frame, the scene pass: the model's primitives with glTF culling and materials.
//! Deforming draws (skins, morph targets) read the pose pass's outputs instead of their
//! primitive's vertices.

use std::collections::HashMap;

use glam::Mat4;
use wgpu::util::DeviceExt;

use super::pose::{PosePass, Stream};
use crate::model::{AlphaMode, Model, Posed, SamplerDesc, Wrap};

/// Depth format of the scene pass.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// What the scene pass writes into its colour target (see scene.wgsl).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TargetMode {
    /// Final colour, straight into the output.
    Final = 0,
    /// Final colour with a lit flag in alpha (colour bands).
    LitFlag = 1,
    /// Albedo with the lighting term in alpha (shading bands).
    Shading = 2,
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct FrameUniform {
    view_proj: [[f32; 4]; 4],
    light_dir: [f32; 4],
    params: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct InstanceData {
    model: [[f32; 4]; 4],
    normal: [[f32; 4]; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct MaterialUniform {
    base_color: [f32; 4],
    uv_row0: [f32; 4],
    uv_row1: [f32; 4],
    params: [f32; 4],
}

/// How a draw is rasterized; one pipeline per distinct key and target format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
struct PipeKey {
    /// Position-only path (flat unlit untextured: celhull's hulls).
    flat: bool,
    /// The primitive has NORMALs (else flat shading from the posed triangles).
    normals: bool,
    cull: bool,
    cw: bool,
    alpha: AlphaMode,
}

struct GpuPrim {
    /// Static vertex streams (absent when every draw of the primitive deforms).
    positions: Option<Stream>,
    normals: Option<Stream>,
    attrs: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
    /// Object-space points whose convex hull holds every vertex (see [`bound_points`]).
    bound_points: Vec<glam::Vec3>,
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

struct GpuDraw {
    /// Index into [`Model::draws`].
    index: usize,
    prim: usize,
    material: usize,
    instance: u32,
    key: PipeKey,
    hull: bool,
    /// Depth of the draw's centre in view space, for sorting blended draws back to front.
    center: glam::Vec3,
    /// World transform (for the draw's screen rectangle).
    world: Mat4,
    /// Vertex streams: the primitive's, or the pose pass's outputs.
    positions: Option<Stream>,
    normals: Option<Stream>,
    /// Skinned: positions and normals are already in world space.
    skinned: bool,
    /// For deforming draws, world-space points whose convex hull holds the posed vertices
    /// (their screen rectangle); `None` for rigid draws.
    points: Option<Vec<glam::Vec3>>,
}

/// A pixel rectangle `[x0, x1) x [y0, y1)` of the target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    /// Left column.
    pub x0: u32,
    /// Top row.
    pub y0: u32,
    /// One past the right column.
    pub x1: u32,
    /// One past the bottom row.
    pub y1: u32,
}

impl Rect {
    /// The whole target.
    pub fn full((w, h): (u32, u32)) -> Rect {
        Rect {
            x0: 0,
            y0: 0,
            x1: w,
            y1: h,
        }
    }

    /// No pixel.
    pub const EMPTY: Rect = Rect {
        x0: 0,
        y0: 0,
        x1: 0,
        y1: 0,
    };

    /// Width and height.
    pub fn size(&self) -> (u32, u32) {
        (
            self.x1.saturating_sub(self.x0),
            self.y1.saturating_sub(self.y0),
        )
    }

    /// No pixel inside.
    pub fn is_empty(&self) -> bool {
        self.x1 <= self.x0 || self.y1 <= self.y0
    }
}

/// The scene pass: GPU copies of the model and the pipelines that draw it.
pub struct ScenePass {
    module: wgpu::ShaderModule,
    layout: wgpu::PipelineLayout,
    frame_buf: wgpu::Buffer,
    frame_bg: wgpu::BindGroup,
    materials: Vec<wgpu::BindGroup>,
    prims: Vec<GpuPrim>,
    draws: Vec<GpuDraw>,
    instances: wgpu::Buffer,
    pipelines: HashMap<(PipeKey, wgpu::TextureFormat), wgpu::RenderPipeline>,
}

impl ScenePass {
    /// Uploads `model` and prepares the pass; deforming draws read `pose`'s outputs.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        model: &Model,
        pose: &PosePass,
    ) -> ScenePass {
        let module = device.create_shader_module(wgpu::include_wgsl!("scene.wgsl"));
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene frame"),
            entries: &[
                super::uniform_entry(0, wgpu::ShaderStages::VERTEX_FRAGMENT),
                super::storage_entry(1, wgpu::ShaderStages::VERTEX, true),
            ],
        });
        let mat_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("scene material"),
            entries: &[
                super::uniform_entry(0, wgpu::ShaderStages::VERTEX_FRAGMENT),
                super::texture_entry(1, wgpu::ShaderStages::FRAGMENT, true),
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&frame_layout), Some(&mat_layout)],
            immediate_size: 0,
        });

        // Textures (sRGB, as glTF base colour is) and one sampler per distinct setting.
        let textures: Vec<wgpu::TextureView> = model
            .images
            .iter()
            .map(|img| texture_srgb(device, queue, img.width, img.height, &img.rgba))
            .collect();
        let white = texture_srgb(device, queue, 1, 1, &[255; 4]);
        let mut samplers: HashMap<SamplerDesc, wgpu::Sampler> = HashMap::new();
        let default_sampler = SamplerDesc {
            mag_linear: true,
            min_linear: true,
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::Repeat,
        };
        let mut sampler_for = |d: SamplerDesc| -> wgpu::Sampler {
            samplers
                .entry(d)
                .or_insert_with(|| {
                    let mode = |w| match w {
                        Wrap::Repeat => wgpu::AddressMode::Repeat,
                        Wrap::Mirror => wgpu::AddressMode::MirrorRepeat,
                        Wrap::Clamp => wgpu::AddressMode::ClampToEdge,
                    };
                    let filt = |l| {
                        if l {
                            wgpu::FilterMode::Linear
                        } else {
                            wgpu::FilterMode::Nearest
                        }
                    };
                    device.create_sampler(&wgpu::SamplerDescriptor {
                        label: Some("base colour"),
                        address_mode_u: mode(d.wrap_u),
                        address_mode_v: mode(d.wrap_v),
                        mag_filter: filt(d.mag_linear),
                        min_filter: filt(d.min_linear),
                        ..Default::default()
                    })
                })
                .clone()
        };
        let materials = model
            .materials
            .iter()
            .map(|m| {
                let (view, smp, uv) = match &m.base_texture {
                    Some(t) => {
                        let tex = &model.textures[t.texture];
                        (&textures[tex.image], sampler_for(tex.sampler), t.transform)
                    }
                    None => (
                        &white,
                        sampler_for(default_sampler),
                        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                    ),
                };
                let u = MaterialUniform {
                    base_color: m.base_color,
                    uv_row0: [uv[0][0], uv[0][1], uv[0][2], 0.0],
                    uv_row1: [uv[1][0], uv[1][1], uv[1][2], 0.0],
                    params: [
                        m.alpha_cutoff,
                        m.base_texture.is_some() as u32 as f32,
                        m.unlit as u32 as f32,
                        (m.alpha_mode == AlphaMode::Blend) as u32 as f32,
                    ],
                };
                let buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("material"),
                    contents: bytemuck::bytes_of(&u),
                    usage: wgpu::BufferUsages::UNIFORM,
                });
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("material"),
                    layout: &mat_layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: buf.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::TextureView(view),
                        },
                        wgpu::BindGroupEntry {
                            binding: 2,
                            resource: wgpu::BindingResource::Sampler(&smp),
                        },
                    ],
                })
            })
            .collect();

        let mut rigid_use = vec![false; model.primitives.len()];
        for d in &model.draws {
            rigid_use[d.primitive] |= !d.deforms(model);
        }
        let gpu_prims: Vec<GpuPrim> = model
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
            .collect();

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
            instances.push(instance(if skinned { Mat4::IDENTITY } else { d.world }));
            let (positions, normals) = match pose.outputs(i) {
                Some(o) => (Some(o.positions.clone()), o.normals.clone()),
                None => {
                    let g = &gpu_prims[d.primitive];
                    (g.positions.clone(), g.normals.clone())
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
                },
                hull: p.hull,
                center: d.world.transform_point3((p.bounds.0 + p.bounds.1) * 0.5),
                world: d.world,
                positions,
                normals,
                skinned,
                points: None,
            });
        }
        // Opaque first, hulls after bodies (their fragments then fail the depth test early),
        // blended last.
        draws.sort_by_key(|d| (d.key.alpha == AlphaMode::Blend, d.hull, d.key.flat));
        if instances.is_empty() {
            instances.push(instance(Mat4::IDENTITY));
        }
        let inst_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("instances"),
            contents: bytemuck::cast_slice(&instances),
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
            layout: &frame_layout,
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
        let mut pass = ScenePass {
            module,
            layout,
            frame_buf,
            frame_bg,
            materials,
            prims: gpu_prims,
            draws,
            instances: inst_buf,
            pipelines: HashMap::new(),
        };
        if model.draws.iter().any(|d| d.deforms(model)) {
            pass.update_pose(queue, model, &model.pose(None, 0.0));
        }
        pass
    }

    /// Places the draws as `posed` has them: node world matrices, and the screen-rectangle
    /// points and sort centres of deforming draws.
    pub fn update_pose(&mut self, queue: &wgpu::Queue, model: &Model, posed: &Posed) {
        let mut instances = vec![instance(Mat4::IDENTITY); model.draws.len().max(1)];
        for d in &mut self.draws {
            let md = &model.draws[d.index];
            let p = &model.primitives[md.primitive];
            let world = posed.world[md.node];
            d.world = if d.skinned { Mat4::IDENTITY } else { world };
            instances[d.instance as usize] = instance(d.world);
            if md.deforms(model) {
                let pts = model.hull_points(md, posed);
                let b = celhull::asset::scene::Bounds::of(&pts);
                d.center = if b.is_empty() {
                    world.transform_point3(glam::Vec3::ZERO)
                } else {
                    (b.min + b.max) * 0.5
                };
                d.points = Some(pts);
            } else {
                d.center = world.transform_point3((p.bounds.0 + p.bounds.1) * 0.5);
            }
        }
        queue.write_buffer(&self.instances, 0, bytemuck::cast_slice(&instances));
    }

    fn pipeline(
        &mut self,
        device: &wgpu::Device,
        key: PipeKey,
        format: wgpu::TextureFormat,
    ) -> &wgpu::RenderPipeline {
        let (module, layout) = (&self.module, &self.layout);
        self.pipelines.entry((key, format)).or_insert_with(|| {
            let pos = wgpu::VertexBufferLayout {
                array_stride: 12,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3],
            };
            let nrm = wgpu::VertexBufferLayout {
                array_stride: 12,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![1 => Float32x3],
            };
            let attrs = wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<crate::model::VertexAttrs>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![2 => Float32x2, 3 => Unorm8x4],
            };
            let with_normals = [Some(pos.clone()), Some(nrm), Some(attrs.clone())];
            let without_normals = [Some(pos.clone()), Some(attrs)];
            let only_pos = [Some(pos)];
            let (vs, buffers): (&str, &[Option<wgpu::VertexBufferLayout>]) = if key.flat {
                ("vs_flat", &only_pos)
            } else if key.normals {
                ("vs_main", &with_normals)
            } else {
                ("vs_no_normals", &without_normals)
            };
            let fs = if key.flat {
                "fs_flat"
            } else if key.alpha == AlphaMode::Mask {
                "fs_mask"
            } else {
                "fs_main"
            };
            // Without NORMALs the fragment shader shades each posed triangle flat.
            let constants = [("FLAT_NORMALS", (!key.normals) as u32 as f64)];
            let blend = (key.alpha == AlphaMode::Blend).then_some(wgpu::BlendState {
                color: wgpu::BlendComponent {
                    src_factor: wgpu::BlendFactor::SrcAlpha,
                    dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
                    operation: wgpu::BlendOperation::Add,
                },
                // Alpha holds the lit flag or lighting term of what lies behind: keep it.
                alpha: wgpu::BlendComponent {
                    src_factor: wgpu::BlendFactor::Zero,
                    dst_factor: wgpu::BlendFactor::One,
                    operation: wgpu::BlendOperation::Add,
                },
            });
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("scene"),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    // glTF: counter-clockwise is front, clockwise under a mirroring transform.
                    front_face: if key.cw {
                        wgpu::FrontFace::Cw
                    } else {
                        wgpu::FrontFace::Ccw
                    },
                    cull_mode: key.cull.then_some(wgpu::Face::Back),
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    // Blended surfaces test depth but do not hide what is behind them.
                    depth_write_enabled: Some(key.alpha != AlphaMode::Blend),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module,
                    entry_point: Some(fs),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: if key.flat { &[] } else { &constants },
                        ..Default::default()
                    },
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        })
    }

    /// Writes the per-frame uniforms.
    pub fn update(&self, queue: &wgpu::Queue, view: Mat4, proj: Mat4, mode: TargetMode) {
        // Key light from the upper left of the viewer, fixed to the camera so models always read.
        let light_view = glam::Vec3::new(-0.45, 0.6, 0.66).normalize();
        let light_world = view.inverse().transform_vector3(light_view).normalize();
        let u = FrameUniform {
            view_proj: (proj * view).to_cols_array_2d(),
            light_dir: [light_world.x, light_world.y, light_world.z, 0.0],
            params: [0.2, 0.8, mode as u32 as f32, 0.0],
        };
        queue.write_buffer(&self.frame_buf, 0, bytemuck::bytes_of(&u));
    }

    /// Sorts blended draws back to front for the eye at `eye`.
    pub fn sort_blended(&mut self, eye: glam::Vec3) {
        let start = self
            .draws
            .iter()
            .position(|d| d.key.alpha == AlphaMode::Blend)
            .unwrap_or(self.draws.len());
        self.draws[start..].sort_by(|a, b| {
            let da = (a.center - eye).length_squared();
            let db = (b.center - eye).length_squared();
            db.total_cmp(&da)
        });
    }

    /// A rectangle of the `size` target that holds every pixel the drawn primitives (hulls too
    /// when `hulls`) can cover under `view_proj`: the bounding box of each draw's projected
    /// bound points, widened by a pixel. Pixels outside it are background. The whole target
    /// when a point lies behind the eye.
    pub fn screen_rect(&self, view_proj: Mat4, (w, h): (u32, u32), hulls: bool) -> Rect {
        let (mut lo, mut hi) = (glam::Vec2::MAX, glam::Vec2::MIN);
        for d in &self.draws {
            let prim = &self.prims[d.prim];
            if (d.hull && !hulls) || prim.count == 0 {
                continue;
            }
            let (m, points) = match &d.points {
                Some(p) => (view_proj, p),
                None => (view_proj * d.world, &prim.bound_points),
            };
            for c in points {
                let q = m * c.extend(1.0);
                // Behind the eye (or not a number): the projection does not bound it.
                if q.w.is_nan() || q.w <= 1e-6 || !q.is_finite() {
                    return Rect::full((w, h));
                }
                let ndc = glam::Vec2::new(q.x, q.y) / q.w;
                lo = lo.min(ndc);
                hi = hi.max(ndc);
            }
        }
        if lo.x > hi.x {
            return Rect::EMPTY;
        }
        // NDC to pixels (y down), with a pixel of margin for rounding.
        let px = |v: f32, n: u32| ((v * 0.5 + 0.5) * n as f32).clamp(0.0, n as f32);
        let x0 = (px(lo.x, w).floor() as u32).saturating_sub(1);
        let x1 = (px(hi.x, w).ceil() as u32 + 1).min(w);
        let y0 = (px(-hi.y, h).floor() as u32).saturating_sub(1);
        let y1 = (px(-lo.y, h).ceil() as u32 + 1).min(h);
        Rect { x0, y0, x1, y1 }
    }

    /// Records the scene pass into `color` (cleared to `clear`) and `depth`.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        color: &wgpu::TextureView,
        format: wgpu::TextureFormat,
        depth: &wgpu::TextureView,
        clear: wgpu::Color,
        hulls: bool,
        timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        // Create missing pipelines before the pass borrows them.
        let keys: Vec<PipeKey> = self.draws.iter().map(|d| d.key).collect();
        for k in keys {
            self.pipeline(device, k, format);
        }
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: color,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(clear),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: timestamps,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.frame_bg, &[]);
        let mut current: Option<(PipeKey, usize)> = None;
        for d in &self.draws {
            if d.hull && !hulls {
                continue;
            }
            let prim = &self.prims[d.prim];
            let Some(positions) = d.positions.as_ref().filter(|_| prim.count > 0) else {
                continue;
            };
            if current.map(|c| c.0) != Some(d.key) {
                pass.set_pipeline(&self.pipelines[&(d.key, format)]);
            }
            if current.map(|c| c.1) != Some(d.material) {
                pass.set_bind_group(1, &self.materials[d.material], &[]);
            }
            current = Some((d.key, d.material));
            pass.set_vertex_buffer(0, positions.slice());
            if !d.key.flat {
                match &d.normals {
                    Some(n) => {
                        pass.set_vertex_buffer(1, n.slice());
                        pass.set_vertex_buffer(2, prim.attrs.slice(..));
                    }
                    None => pass.set_vertex_buffer(1, prim.attrs.slice(..)),
                }
            }
            pass.set_index_buffer(prim.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..prim.count, 0, d.instance..d.instance + 1);
        }
    }
}

fn instance(world: Mat4) -> InstanceData {
    InstanceData {
        model: world.to_cols_array_2d(),
        normal: world.inverse().transpose().to_cols_array_2d(),
    }
}

/// An sRGB texture holding `rgba`.
fn texture_srgb(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    width: u32,
    height: u32,
    rgba: &[u8],
) -> wgpu::TextureView {
    // Images beyond the device's limit would be a validation error (a panic): shrink them.
    let max = device.limits().max_texture_dimension_2d;
    let shrunk;
    let (width, height, rgba) = if width > max || height > max {
        let scale = max as f32 / width.max(height) as f32;
        let (w, h) = (
            ((width as f32 * scale) as u32).clamp(1, max),
            ((height as f32 * scale) as u32).clamp(1, max),
        );
        shrunk = image::RgbaImage::from_raw(width, height, rgba.to_vec())
            .map(|img| image::imageops::resize(&img, w, h, image::imageops::FilterType::Triangle))
            .map(|img| img.into_raw())
            .unwrap_or_else(|| vec![255; (w * h * 4) as usize]);
        (w, h, &shrunk[..])
    } else {
        (width, height, rgba)
    };
    let size = wgpu::Extent3d {
        width,
        height,
        depth_or_array_layers: 1,
    };
    let tex = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("base colour"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8UnormSrgb,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture: &tex,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        rgba,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(4 * width),
            rows_per_image: Some(height),
        },
        size,
    );
    tex.create_view(&Default::default())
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
