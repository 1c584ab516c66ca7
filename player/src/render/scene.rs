//! Step 1 of the frame, the scene pass: the model's primitives with glTF culling and materials.
//! Deforming draws (skins, morph targets) read the pose pass's outputs instead of their
//! primitive's vertices.

mod materials;
mod upload;

use std::collections::HashMap;

use glam::Mat4;

use super::pose::{PosePass, Stream};
use crate::model::{AlphaMode, Model, Posed};
use upload::{GpuPrim, instance};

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
    /// Lines in pixels: the width asked for (0: the baked line), the viewport height, the
    /// projection's y scale (`proj[1][1]`), unused.
    line: [f32; 4],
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
    /// A hull drawn with its line in pixels (its offsets rescaled in the vertex shader).
    px: bool,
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
    /// A hull's offsets (see [`HullLine`](crate::model::HullLine)): the pose pass's, or static.
    offsets: Option<Stream>,
    /// A hull's line: its baked world width and share of the viewport height (instance data).
    line: [f32; 4],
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

    /// The rectangle grown by `m` pixels on every side, within a target of `size` (an empty
    /// one stays empty).
    pub fn grown(self, m: u32, (w, h): (u32, u32)) -> Rect {
        if self.is_empty() {
            return self;
        }
        Rect {
            x0: self.x0.saturating_sub(m),
            y0: self.y0.saturating_sub(m),
            x1: (self.x1 + m).min(w),
            y1: (self.y1 + m).min(h),
        }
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
    /// The line width in pixels of this frame (0: hulls as baked), from [`ScenePass::update`].
    line_px: f32,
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
        let materials = materials::bind_groups(device, queue, model, &mat_layout);
        let gpu_prims = upload::prims(device, model);
        let (instances, draws) = upload::draws(model, pose, &gpu_prims);
        let (frame_buf, inst_buf, frame_bg) = upload::frame(device, &frame_layout, &instances);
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
            line_px: 0.0,
        };
        if model.draws.iter().any(|d| d.deforms(model)) {
            pass.update_pose(queue, model, &model.pose(None, 0.0));
        }
        pass
    }

    /// Places the draws as `posed` has them: node world matrices, and the screen-rectangle
    /// points and sort centres of deforming draws.
    pub fn update_pose(&mut self, queue: &wgpu::Queue, model: &Model, posed: &Posed) {
        let mut instances = vec![instance(Mat4::IDENTITY, [0.0; 4]); model.draws.len().max(1)];
        for d in &mut self.draws {
            let md = &model.draws[d.index];
            let p = &model.primitives[md.primitive];
            let world = posed.world[md.node];
            d.world = if d.skinned { Mat4::IDENTITY } else { world };
            instances[d.instance as usize] = instance(d.world, d.line);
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
    /// The pipeline that draws `key` into `format`, created on first use.
    fn pipeline(
        &mut self,
        device: &wgpu::Device,
        key: PipeKey,
        format: wgpu::TextureFormat,
    ) -> &wgpu::RenderPipeline {
        let (module, layout) = (&self.module, &self.layout);
        self.pipelines.entry((key, format)).or_insert_with(|| {
            let (vs, buffers) = vertex_stage(key);
            let fs = if key.flat {
                "fs_flat"
            } else if key.alpha == AlphaMode::Mask {
                "fs_mask"
            } else {
                "fs_main"
            };
            // Without NORMALs the fragment shader shades each posed triangle flat.
            let constants = [("FLAT_NORMALS", (!key.normals) as u32 as f64)];
            let blend = blend_state(key.alpha);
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

    /// Writes the per-frame uniforms; `line_px` is the width in pixels hull lines are drawn
    /// at (0: as baked, but for hulls whose material asks for a share of the screen) in a
    /// target `height` pixels tall.
    pub fn update(
        &mut self,
        queue: &wgpu::Queue,
        view: Mat4,
        proj: Mat4,
        mode: TargetMode,
        line_px: f32,
        height: u32,
    ) {
        self.line_px = line_px.max(0.0);
        // Key light from the upper left of the viewer, fixed to the camera so models always read.
        let light_view = glam::Vec3::new(-0.45, 0.6, 0.66).normalize();
        let light_world = view.inverse().transform_vector3(light_view).normalize();
        let u = FrameUniform {
            view_proj: (proj * view).to_cols_array_2d(),
            light_dir: [light_world.x, light_world.y, light_world.z, 0.0],
            params: [0.2, 0.8, mode as u32 as f32, 0.0],
            line: [self.line_px, height as f32, proj.y_axis.y, 0.0],
        };
        queue.write_buffer(&self.frame_buf, 0, bytemuck::bytes_of(&u));
    }

    /// The pipeline key `d` is drawn with this frame: a hull with offsets is drawn with its
    /// line in pixels when a width in pixels is asked for, or its material asks for a share of
    /// the screen.
    fn key_of(&self, d: &GpuDraw) -> PipeKey {
        PipeKey {
            px: d.hull && d.offsets.is_some() && (self.line_px > 0.0 || d.line[1] > 0.0),
            ..d.key
        }
    }

    /// Whether some hull is drawn with its line in pixels at `line_px` (the pose pass then
    /// poses the offsets too).
    pub fn pixel_lines(&self, line_px: f32) -> bool {
        self.draws
            .iter()
            .any(|d| d.hull && d.offsets.is_some() && (line_px > 0.0 || d.line[1] > 0.0))
    }

    /// The widest line in pixels drawn at `line_px` in a target `height` pixels tall (0 when
    /// none is drawn in pixels): how far past the body's rectangle a hull can reach.
    pub fn line_reach(&self, line_px: f32, height: u32) -> f32 {
        self.draws
            .iter()
            .filter(|d| d.hull && d.offsets.is_some())
            .map(|d| {
                if line_px > 0.0 {
                    line_px
                } else {
                    d.line[1] * height as f32
                }
            })
            .fold(0.0, f32::max)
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
        let keys: Vec<PipeKey> = self.draws.iter().map(|d| self.key_of(d)).collect();
        for &k in &keys {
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
        for (d, &key) in self.draws.iter().zip(&keys) {
            if d.hull && !hulls {
                continue;
            }
            let prim = &self.prims[d.prim];
            let Some(positions) = d.positions.as_ref().filter(|_| prim.count > 0) else {
                continue;
            };
            if current.map(|c| c.0) != Some(key) {
                pass.set_pipeline(&self.pipelines[&(key, format)]);
            }
            if current.map(|c| c.1) != Some(d.material) {
                pass.set_bind_group(1, &self.materials[d.material], &[]);
            }
            current = Some((key, d.material));
            pass.set_vertex_buffer(0, positions.slice());
            // The streams in the order `vertex_stage` lists them.
            let mut slot = 1;
            if !key.flat {
                if let (Some(n), true) = (&d.normals, key.normals) {
                    pass.set_vertex_buffer(slot, n.slice());
                    slot += 1;
                }
                pass.set_vertex_buffer(slot, prim.attrs.slice(..));
                slot += 1;
            }
            if let (true, Some(o)) = (key.px, &d.offsets) {
                pass.set_vertex_buffer(slot, o.slice());
            }
            pass.set_index_buffer(prim.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..prim.count, 0, d.instance..d.instance + 1);
        }
    }
}

/// Vertex stream of positions (location 0).
const POSITIONS: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: 12,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &wgpu::vertex_attr_array![0 => Float32x3],
};
/// Vertex stream of normals (location 1).
const NORMALS: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: 12,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &wgpu::vertex_attr_array![1 => Float32x3],
};
/// Vertex stream of a hull's offsets (location 4).
const OFFSETS: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: 12,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &wgpu::vertex_attr_array![4 => Float32x3],
};
/// Vertex stream of UVs and colours (locations 2 and 3).
const ATTRS: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: std::mem::size_of::<crate::model::VertexAttrs>() as u64,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &wgpu::vertex_attr_array![2 => Float32x2, 3 => Unorm8x4],
};

/// The vertex entry point of `key` and the vertex streams it reads.
fn vertex_stage(
    key: PipeKey,
) -> (
    &'static str,
    &'static [Option<wgpu::VertexBufferLayout<'static>>],
) {
    if key.px && key.flat {
        ("vs_flat_px", &[Some(POSITIONS), Some(OFFSETS)])
    } else if key.px {
        // Hulls have no normals: a cut-out hull's MASK material reads UVs.
        (
            "vs_no_normals_px",
            &[Some(POSITIONS), Some(ATTRS), Some(OFFSETS)],
        )
    } else if key.flat {
        ("vs_flat", &[Some(POSITIONS)])
    } else if key.normals {
        ("vs_main", &[Some(POSITIONS), Some(NORMALS), Some(ATTRS)])
    } else {
        ("vs_no_normals", &[Some(POSITIONS), Some(ATTRS)])
    }
}

/// How `alpha` blends into the target: not at all but for [`AlphaMode::Blend`].
fn blend_state(alpha: AlphaMode) -> Option<wgpu::BlendState> {
    (alpha == AlphaMode::Blend).then_some(wgpu::BlendState {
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
    })
}
