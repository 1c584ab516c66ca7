//! The frame: three visible steps, [`scene`], [`reduce`] and [`quantize`], after the
//! [`pose`] pre-pass that skins and morphs the deforming draws (when the model has any).
//!
//! With bands off the scene pass draws straight into the output. With bands on it draws into an
//! sRGB scene target whose alpha marks lit pixels (or holds the lighting term), the reduction
//! reads that target once to find the exact min/max brightness of the lit pixels of this frame,
//! and the quantize pass reads it once more and writes the output. Nothing is read back to the
//! CPU during a frame.

pub mod pose;
pub mod quantize;
pub mod reduce;
pub mod scene;

use crate::camera::Camera;
use crate::error::{Error, Result};
use crate::model::{Model, Posed};
use scene::TargetMode;

/// Format of the intermediate scene target (sRGB rgb; alpha = lit flag or lighting term).
pub const SCENE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// Format of offscreen outputs (shots, bench).
pub const OUTPUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// Background colour (linear); sRGB about (90, 95, 105).
pub const BACKGROUND: wgpu::Color = wgpu::Color {
    r: 0.1022,
    g: 0.1144,
    b: 0.1413,
    a: 1.0,
};

/// Which three-band mode is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bands {
    /// No bands: plain rendering.
    Off,
    /// The method: band the brightness of the final colour, keeping hue.
    Color,
    /// Band the lighting term before it multiplies the albedo (textures keep their detail).
    Shading,
}

/// Per-frame render settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Band mode.
    pub bands: Bands,
    /// Lower threshold as a fraction of [min, max].
    pub t1: f32,
    /// Upper threshold as a fraction of [min, max].
    pub t2: f32,
    /// Draw celhull hull primitives.
    pub hulls: bool,
    /// Fast mode: quantize with the previous frame's min/max, fusing reduce and quantize into
    /// one pass (needs a storage-capable output; otherwise the exact path runs).
    pub previous_minmax: bool,
    /// Draw every hull's line this many pixels wide at every depth (0: as baked; a hull
    /// whose material asks for a share of the screen height keeps that share).
    pub line_px: f32,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            bands: Bands::Color,
            t1: 1.0 / 3.0,
            t2: 2.0 / 3.0,
            hulls: true,
            previous_minmax: false,
            line_px: 0.0,
        }
    }
}

/// Timestamp slots per frame: begin/end for each of scene, reduce, quantize and pose.
pub const TIMESTAMPS_PER_FRAME: u32 = 8;

/// Where a frame goes.
#[derive(Clone, Copy)]
pub struct Output<'a> {
    /// View to render into (sRGB format for correct encoding).
    pub view: &'a wgpu::TextureView,
    /// Its format.
    pub format: wgpu::TextureFormat,
    /// An Rgba8Unorm storage view of the same texture, if it allows storage writes: the
    /// quantize step then runs as a compute dispatch, which is cheaper on CPU rasterizers.
    pub storage: Option<&'a wgpu::TextureView>,
}

/// Renders a loaded model with the three-step frame.
pub struct Renderer {
    /// Before the steps: skinning and morphing.
    pub pose: pose::PosePass,
    /// Step 1.
    pub scene: scene::ScenePass,
    reduce: reduce::ReducePass,
    quantize: quantize::QuantizePass,
    size: (u32, u32),
    scene_view: wgpu::TextureView,
    scene_raw: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    /// Two min/max slots: the exact path uses the first; the fast path alternates.
    minmax: [wgpu::Buffer; 2],
    params: wgpu::Buffer,
    reduce_bg: wgpu::BindGroup,
    quantize_bg: wgpu::BindGroup,
    frame: u64,
}

impl Renderer {
    /// Uploads `model` and allocates targets of `size`; an error when its skinning and morphing
    /// data is more than the device's storage buffers hold.
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        model: &Model,
        size: (u32, u32),
    ) -> Result<Renderer> {
        let pose = pose::PosePass::new(device, model)?;
        pose.update(queue, model, &model.pose(None, 0.0));
        let scene = scene::ScenePass::new(device, queue, model, &pose);
        let reduce = reduce::ReducePass::new(device);
        let quantize = quantize::QuantizePass::new(device);
        let minmax = [0, 1].map(|_| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("minmax"),
                size: 8,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        });
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("band params"),
            size: 32,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let (scene_view, scene_raw, depth_view) = targets(device, size);
        let reduce_bg = reduce.bind(device, &scene_view, &minmax[0], &params);
        let quantize_bg = quantize.bind(device, &scene_view, &minmax[0], &params);
        Ok(Renderer {
            pose,
            scene,
            reduce,
            quantize,
            size,
            scene_view,
            scene_raw,
            depth_view,
            minmax,
            params,
            reduce_bg,
            quantize_bg,
            frame: 0,
        })
    }

    /// Poses the model as `posed` has it (from [`Model::pose`]) for the frames that follow:
    /// joint matrices, morph weights and node transforms.
    pub fn set_pose(&mut self, queue: &wgpu::Queue, model: &Model, posed: &Posed) {
        self.pose.update(queue, model, posed);
        self.scene.update_pose(queue, model, posed);
    }

    /// Current target size.
    pub fn size(&self) -> (u32, u32) {
        self.size
    }

    /// The buffer holding the exact path's `[!bits(min), bits(max)]` (for diagnostics).
    pub fn minmax_buffer(&self) -> &wgpu::Buffer {
        &self.minmax[0]
    }

    /// Reallocates the targets for a new size.
    pub fn resize(&mut self, device: &wgpu::Device, size: (u32, u32)) {
        let size = (size.0.max(1), size.1.max(1));
        if size == self.size {
            return;
        }
        self.size = size;
        let (s, raw, d) = targets(device, size);
        self.scene_view = s;
        self.scene_raw = raw;
        self.depth_view = d;
        self.reduce_bg = self
            .reduce
            .bind(device, &self.scene_view, &self.minmax[0], &self.params);
        self.quantize_bg =
            self.quantize
                .bind(device, &self.scene_view, &self.minmax[0], &self.params);
    }

    /// Records one frame into `output`. `timestamps` gives a query set and the first of
    /// [`TIMESTAMPS_PER_FRAME`] slots to write (scene, reduce, quantize, pose; begin and end
    /// each).
    #[allow(clippy::too_many_arguments)]
    pub fn render(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        output: &Output<'_>,
        camera: &Camera,
        settings: &Settings,
        timestamps: Option<(&wgpu::QuerySet, u32)>,
    ) {
        self.record(
            device, queue, encoder, output, camera, settings, timestamps, true,
        );
    }

    /// [`Renderer::render`] without the pose pass (the posed vertices of the last frame that
    /// ran it are drawn): for profiling the pose pass in a submission of its own.
    #[allow(clippy::too_many_arguments)]
    pub fn render_steps(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        output: &Output<'_>,
        camera: &Camera,
        settings: &Settings,
        timestamps: Option<(&wgpu::QuerySet, u32)>,
    ) {
        self.record(
            device, queue, encoder, output, camera, settings, timestamps, false,
        );
    }

    #[allow(clippy::too_many_arguments)]
    fn record(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        output: &Output<'_>,
        camera: &Camera,
        settings: &Settings,
        timestamps: Option<(&wgpu::QuerySet, u32)>,
        pose: bool,
    ) {
        let aspect = self.size.0 as f32 / self.size.1 as f32;
        let mode = match settings.bands {
            Bands::Off => TargetMode::Final,
            Bands::Color => TargetMode::LitFlag,
            Bands::Shading => TargetMode::Shading,
        };
        let line_px = if settings.hulls {
            settings.line_px
        } else {
            0.0
        };
        self.scene.update(
            queue,
            camera.view(),
            camera.proj(aspect),
            mode,
            line_px,
            self.size.1,
        );
        self.scene.sort_blended(camera.eye());

        // Before the steps: skin and morph what deforms.
        if pose && !self.pose.is_empty() {
            self.pose.record(
                encoder,
                settings.hulls,
                self.pose_offsets(settings),
                compute_ts(timestamps, 3),
            );
        }

        // Step 1: the scene.
        if settings.bands == Bands::Off {
            self.scene.record(
                device,
                encoder,
                output.view,
                output.format,
                &self.depth_view,
                BACKGROUND,
                settings.hulls,
                render_ts(timestamps, 0),
            );
            return;
        }
        let rect = self.write_band_params(queue, camera, aspect, settings);
        let clear = wgpu::Color {
            a: 0.0,
            ..BACKGROUND
        };
        self.scene.record(
            device,
            encoder,
            &self.scene_view,
            SCENE_FORMAT,
            &self.depth_view,
            clear,
            settings.hulls,
            render_ts(timestamps, 0),
        );
        self.frame += 1;
        self.record_bands(device, encoder, output, settings, rect, timestamps);
    }

    /// Whether the pose pass poses hull offsets for `settings`: some hull's line is drawn in
    /// pixels.
    pub fn pose_offsets(&self, settings: &Settings) -> bool {
        settings.hulls && self.scene.pixel_lines(settings.line_px)
    }

    /// Writes the band parameters (thresholds, mode, and the rectangle of the target the drawn
    /// geometry can reach) for steps 2 and 3, and returns that rectangle.
    fn write_band_params(
        &self,
        queue: &wgpu::Queue,
        camera: &Camera,
        aspect: f32,
        settings: &Settings,
    ) -> scene::Rect {
        let t1 = settings.t1.clamp(0.0, 1.0);
        let t2 = settings.t2.clamp(t1, 1.0);
        let shading = (settings.bands == Bands::Shading) as u32 as f32;
        // Only the pixels the drawn geometry can reach need reducing and quantizing; the rest
        // is background, which the quantize pass clears to.
        let mut rect = self.scene.screen_rect(
            camera.proj(aspect) * camera.view(),
            self.size,
            settings.hulls,
        );
        // A line drawn in pixels reaches past what the baked hull covers: by up to twice its
        // width where a fold lengthened the offset.
        let reach = if settings.hulls {
            self.scene.line_reach(settings.line_px, self.size.1)
        } else {
            0.0
        };
        if reach > 0.0 {
            rect = rect.grown((2.0 * reach).ceil() as u32 + 1, self.size);
        }
        let mut p = [0u32; 8];
        p[..4].copy_from_slice(&[t1, t2, shading, 0.0f32].map(f32::to_bits));
        p[4..].copy_from_slice(&[rect.x0, rect.y0, rect.x1, rect.y1]);
        queue.write_buffer(&self.params, 0, bytemuck::cast_slice(&p));
        rect
    }

    /// Steps 2 and 3 after the scene pass: the exact min/max and the quantize, or in fast mode
    /// both fused into one compute pass.
    fn record_bands(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        output: &Output<'_>,
        settings: &Settings,
        rect: scene::Rect,
        timestamps: Option<(&wgpu::QuerySet, u32)>,
    ) {
        if let (true, Some(storage)) = (settings.previous_minmax, output.storage) {
            // Fast mode, steps 2+3 fused: quantize with last frame's min/max, measure this one's.
            let (prev, next) = if self.frame.is_multiple_of(2) {
                (1, 0)
            } else {
                (0, 1)
            };
            let b = quantize::ComputeBinding {
                scene: &self.scene_view,
                scene_raw: &self.scene_raw,
                minmax: &self.minmax[prev],
                next_minmax: &self.minmax[next],
                params: &self.params,
                output: storage,
                output_view: output.view,
            };
            self.quantize.record_compute(
                device,
                encoder,
                &b,
                true,
                rect,
                compute_ts(timestamps, 2),
            );
            return;
        }

        // Step 2: exact min/max over the lit pixels of this frame.
        self.reduce.record(
            encoder,
            &self.reduce_bg,
            &self.minmax[0],
            rect,
            compute_ts(timestamps, 1),
        );

        // Step 3: quantize into the output.
        match output.storage {
            Some(storage) => {
                let b = quantize::ComputeBinding {
                    scene: &self.scene_view,
                    scene_raw: &self.scene_raw,
                    minmax: &self.minmax[0],
                    next_minmax: &self.minmax[1],
                    params: &self.params,
                    output: storage,
                    output_view: output.view,
                };
                self.quantize.record_compute(
                    device,
                    encoder,
                    &b,
                    false,
                    rect,
                    compute_ts(timestamps, 2),
                );
            }
            None => self.quantize.record(
                device,
                encoder,
                &self.quantize_bg,
                output.view,
                output.format,
                rect,
                render_ts(timestamps, 2),
            ),
        }
    }
}

/// Render-pass timestamp writes for step `k`: slots `2k` and `2k + 1` after the frame's first.
fn render_ts(
    timestamps: Option<(&wgpu::QuerySet, u32)>,
    k: u32,
) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
    timestamps.map(|(q, base)| wgpu::RenderPassTimestampWrites {
        query_set: q,
        beginning_of_pass_write_index: Some(base + 2 * k),
        end_of_pass_write_index: Some(base + 2 * k + 1),
    })
}

/// Compute-pass timestamp writes for step `k`, as [`render_ts`].
fn compute_ts(
    timestamps: Option<(&wgpu::QuerySet, u32)>,
    k: u32,
) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
    timestamps.map(|(q, base)| wgpu::ComputePassTimestampWrites {
        query_set: q,
        beginning_of_pass_write_index: Some(base + 2 * k),
        end_of_pass_write_index: Some(base + 2 * k + 1),
    })
}

/// Scene target (sRGB view and raw view) and depth.
fn targets(
    device: &wgpu::Device,
    (w, h): (u32, u32),
) -> (wgpu::TextureView, wgpu::TextureView, wgpu::TextureView) {
    let size = wgpu::Extent3d {
        width: w,
        height: h,
        depth_or_array_layers: 1,
    };
    let scene = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("scene target"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: SCENE_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[wgpu::TextureFormat::Rgba8Unorm],
    });
    let depth = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("depth"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: scene::DEPTH_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let raw = scene.create_view(&wgpu::TextureViewDescriptor {
        format: Some(wgpu::TextureFormat::Rgba8Unorm),
        ..Default::default()
    });
    (
        scene.create_view(&Default::default()),
        raw,
        depth.create_view(&Default::default()),
    )
}

/// An offscreen output texture that can be read back.
pub struct Offscreen {
    /// The texture.
    pub texture: wgpu::Texture,
    /// Its sRGB view (render target).
    pub view: wgpu::TextureView,
    /// Its Rgba8Unorm view (storage writes by the compute quantize).
    pub storage: wgpu::TextureView,
    /// Size.
    pub size: (u32, u32),
}

impl Offscreen {
    /// A new [`OUTPUT_FORMAT`] texture.
    pub fn new(device: &wgpu::Device, size: (u32, u32)) -> Offscreen {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("output"),
            size: wgpu::Extent3d {
                width: size.0,
                height: size.1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[OUTPUT_FORMAT],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor {
            format: Some(OUTPUT_FORMAT),
            // sRGB views cannot be storage bindings: this one is only rendered into.
            usage: Some(wgpu::TextureUsages::RENDER_ATTACHMENT),
            ..Default::default()
        });
        let storage = texture.create_view(&Default::default());
        Offscreen {
            texture,
            view,
            storage,
            size,
        }
    }

    /// This texture as a frame [`Output`]; `compute` allows the compute quantize.
    pub fn output(&self, compute: bool) -> Output<'_> {
        Output {
            view: &self.view,
            format: OUTPUT_FORMAT,
            storage: compute.then_some(&self.storage),
        }
    }

    /// Reads the pixels back as tightly packed sRGB RGBA8 with alpha forced opaque.
    pub fn read(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Vec<u8>> {
        let (w, h) = self.size;
        let row = (w * 4).div_ceil(256) * 256;
        let buf = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: (row * h) as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut enc = device.create_command_encoder(&Default::default());
        enc.copy_texture_to_buffer(
            self.texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buf,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        queue.submit([enc.finish()]);
        let bytes = read_buffer(device, &buf)?;
        let mut out = Vec::with_capacity((w * h * 4) as usize);
        for y in 0..h as usize {
            let start = y * row as usize;
            out.extend_from_slice(&bytes[start..start + w as usize * 4]);
        }
        for px in out.chunks_exact_mut(4) {
            px[3] = 255;
        }
        Ok(out)
    }
}

/// Maps a MAP_READ buffer and copies it out (waits for the GPU).
pub fn read_buffer(device: &wgpu::Device, buf: &wgpu::Buffer) -> Result<Vec<u8>> {
    let (tx, rx) = std::sync::mpsc::channel();
    buf.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| Error::msg(format!("GPU wait failed: {e}")))?;
    rx.recv()
        .map_err(|_| Error::msg("GPU readback was dropped"))?
        .map_err(|e| Error::msg(format!("GPU readback failed: {e}")))?;
    let data = buf
        .get_mapped_range(..)
        .map_err(|e| Error::msg(format!("GPU readback failed: {e}")))?
        .to_vec();
    buf.unmap();
    Ok(data)
}

/// A bind group of `scene` at binding 0 and the buffers `a` and `b` at bindings 1 and 2: the
/// shape both compute steps (reduce, quantize) read.
pub(crate) fn scene_and_buffers(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    scene: &wgpu::TextureView,
    a: &wgpu::Buffer,
    b: &wgpu::Buffer,
) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(scene),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: a.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: b.as_entire_binding(),
            },
        ],
    })
}

/// A bind group layout entry for a 2D float texture.
pub(crate) fn texture_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    filterable: bool,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// A bind group layout entry for a uniform buffer.
pub(crate) fn uniform_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
) -> wgpu::BindGroupLayoutEntry {
    buffer_entry(binding, visibility, wgpu::BufferBindingType::Uniform)
}

/// A bind group layout entry for a storage buffer.
pub(crate) fn storage_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    read_only: bool,
) -> wgpu::BindGroupLayoutEntry {
    buffer_entry(
        binding,
        visibility,
        wgpu::BufferBindingType::Storage { read_only },
    )
}

fn buffer_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    ty: wgpu::BufferBindingType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}
