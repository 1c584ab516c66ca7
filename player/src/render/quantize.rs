//! Step 3 of the frame, the quantize pass: three brightness bands, reading the scene target once.

use std::collections::HashMap;

/// The quantize pass: a full-screen draw (one pipeline per output format), or, where the
/// output takes storage writes, a compute dispatch (exact) or the fused reduce+quantize dispatch
/// (fast mode, previous frame's min/max).
pub struct QuantizePass {
    module: wgpu::ShaderModule,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    pipelines: HashMap<wgpu::TextureFormat, wgpu::RenderPipeline>,
    compute_layout: wgpu::BindGroupLayout,
    cs_quantize: wgpu::ComputePipeline,
    cs_fused: wgpu::ComputePipeline,
}

/// Pixels per compute thread along each axis, and threads per workgroup along each axis.
const BLOCK: u32 = 4;
const WORKGROUP: u32 = 8;

/// What the compute variants read and write.
pub struct ComputeBinding<'a> {
    /// The scene target, sRGB view (decoded on load).
    pub scene: &'a wgpu::TextureView,
    /// The scene target, raw Rgba8Unorm view (bytes copied as they are).
    pub scene_raw: &'a wgpu::TextureView,
    /// min/max to quantize with.
    pub minmax: &'a wgpu::Buffer,
    /// min/max to accumulate into (fused mode; another buffer than `minmax`).
    pub next_minmax: &'a wgpu::Buffer,
    /// Band thresholds and mode.
    pub params: &'a wgpu::Buffer,
    /// Rgba8Unorm storage view of the output.
    pub output: &'a wgpu::TextureView,
    /// sRGB render view of the output (cleared to the background outside the rectangle).
    pub output_view: &'a wgpu::TextureView,
}

/// Clears `view` to the background colour (what lies outside the drawn rectangle).
fn clear_background(encoder: &mut wgpu::CommandEncoder, view: &wgpu::TextureView) {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("background"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(super::BACKGROUND),
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
}

impl QuantizePass {
    /// Builds the shader and layouts.
    pub fn new(device: &wgpu::Device) -> QuantizePass {
        let module = device.create_shader_module(wgpu::include_wgsl!("quantize.wgsl"));
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("quantize"),
            entries: &[
                super::texture_entry(0, wgpu::ShaderStages::FRAGMENT, false),
                super::storage_entry(1, wgpu::ShaderStages::FRAGMENT, true),
                super::uniform_entry(2, wgpu::ShaderStages::FRAGMENT),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("quantize"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let compute_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("quantize compute"),
            entries: &[
                super::texture_entry(0, wgpu::ShaderStages::COMPUTE, false),
                super::storage_entry(1, wgpu::ShaderStages::COMPUTE, true),
                super::uniform_entry(2, wgpu::ShaderStages::COMPUTE),
                super::texture_entry(3, wgpu::ShaderStages::COMPUTE, false),
                wgpu::BindGroupLayoutEntry {
                    binding: 4,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format: wgpu::TextureFormat::Rgba8Unorm,
                        view_dimension: wgpu::TextureViewDimension::D2,
                    },
                    count: None,
                },
                super::storage_entry(5, wgpu::ShaderStages::COMPUTE, false),
            ],
        });
        let cpl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("quantize compute"),
            bind_group_layouts: &[Some(&compute_layout)],
            immediate_size: 0,
        });
        let cs = |name| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(name),
                layout: Some(&cpl),
                module: &module,
                entry_point: Some(name),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let cs_quantize = cs("cs_quantize");
        let cs_fused = cs("cs_fused");
        QuantizePass {
            module,
            layout,
            pipeline_layout,
            pipelines: HashMap::new(),
            compute_layout,
            cs_quantize,
            cs_fused,
        }
    }

    /// Records the compute variant over `rect` (also in the params buffer; the rest of the
    /// output is cleared to the background): `fused` also measures this frame's min/max into
    /// `next_minmax` (cleared here) while quantizing with `minmax`.
    pub fn record_compute(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        b: &ComputeBinding<'_>,
        fused: bool,
        rect: super::scene::Rect,
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("quantize compute"),
            layout: &self.compute_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(b.scene),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: b.minmax.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: b.params.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: wgpu::BindingResource::TextureView(b.scene_raw),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::TextureView(b.output),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: b.next_minmax.as_entire_binding(),
                },
            ],
        });
        if fused {
            encoder.clear_buffer(b.next_minmax, 0, None);
        }
        let (width, height) = rect.size();
        let dims = b.output.texture().size();
        if rect != super::scene::Rect::full((dims.width, dims.height)) {
            clear_background(encoder, b.output_view);
        }
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(if fused { "reduce+quantize" } else { "quantize" }),
            timestamp_writes: timestamps,
        });
        pass.set_pipeline(if fused {
            &self.cs_fused
        } else {
            &self.cs_quantize
        });
        pass.set_bind_group(0, &bind, &[]);
        let per_group = WORKGROUP * BLOCK;
        if !rect.is_empty() {
            pass.dispatch_workgroups(width.div_ceil(per_group), height.div_ceil(per_group), 1);
        }
    }

    /// A bind group reading `scene`, the measured `minmax` and the band `params`.
    pub fn bind(
        &self,
        device: &wgpu::Device,
        scene: &wgpu::TextureView,
        minmax: &wgpu::Buffer,
        params: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        super::scene_and_buffers(device, "quantize", &self.layout, scene, minmax, params)
    }

    /// Records the pass writing `output`: the full-screen triangle, scissored to `rect`, over
    /// the background clear (no clear when `rect` is the whole target).
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        bind: &wgpu::BindGroup,
        output: &wgpu::TextureView,
        format: wgpu::TextureFormat,
        rect: super::scene::Rect,
        timestamps: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        let full = {
            let s = output.texture().size();
            (s.width, s.height)
        };
        let (module, pl) = (&self.module, &self.pipeline_layout);
        let pipeline = self.pipelines.entry(format).or_insert_with(|| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("quantize"),
                layout: Some(pl),
                vertex: wgpu::VertexState {
                    module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: Default::default(),
                depth_stencil: None,
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(format.into())],
                }),
                multiview_mask: None,
                cache: None,
            })
        });
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("quantize"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: output,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: if rect == super::scene::Rect::full(full) {
                        // SAFETY: the full-screen triangle writes every pixel before the store.
                        wgpu::LoadOp::DontCare(unsafe { wgpu::LoadOpDontCare::enabled() })
                    } else {
                        wgpu::LoadOp::Clear(super::BACKGROUND)
                    },
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: timestamps,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        if rect.is_empty() {
            return;
        }
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, bind, &[]);
        let (w, h) = rect.size();
        pass.set_scissor_rect(rect.x0, rect.y0, w, h);
        pass.draw(0..3, 0..1);
    }
}
