//! Step 2 of the frame, the reduction: min/max brightness of the lit pixels, on the GPU.

/// Pixels per thread along each axis (a thread reads a 4x4 block).
const PIXELS_PER_THREAD: u32 = 4;
/// Threads per workgroup along each axis.
const WORKGROUP: u32 = 8;

/// The reduction pass.
pub struct ReducePass {
    pipeline: wgpu::ComputePipeline,
    /// On a CPU device: workgroups for the row layout (`rows_main`), one per CPU thread.
    cpu_groups: Option<u32>,
    layout: wgpu::BindGroupLayout,
}

impl ReducePass {
    /// Builds the pipeline: the row layout on CPU devices (where each workgroup costs about a
    /// microsecond: the 4x4-block layout spends more on workgroups than on pixels), the block
    /// layout elsewhere.
    pub fn new(device: &wgpu::Device) -> ReducePass {
        let cpu_groups = (device.adapter_info().device_type == wgpu::DeviceType::Cpu).then(|| {
            std::thread::available_parallelism()
                .map_or(2, |n| n.get() as u32)
                .clamp(2, 64)
        });
        let module = device.create_shader_module(wgpu::include_wgsl!("reduce.wgsl"));
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("reduce"),
            entries: &[
                super::texture_entry(0, wgpu::ShaderStages::COMPUTE, false),
                super::storage_entry(1, wgpu::ShaderStages::COMPUTE, false),
                super::uniform_entry(2, wgpu::ShaderStages::COMPUTE),
            ],
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("reduce"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("reduce"),
            layout: Some(&pl),
            module: &module,
            entry_point: Some(if cpu_groups.is_some() {
                "rows_main"
            } else {
                "main"
            }),
            compilation_options: Default::default(),
            cache: None,
        });
        ReducePass {
            pipeline,
            cpu_groups,
            layout,
        }
    }

    /// A bind group reading `scene` and merging into `minmax`.
    pub fn bind(
        &self,
        device: &wgpu::Device,
        scene: &wgpu::TextureView,
        minmax: &wgpu::Buffer,
        params: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        super::scene_and_buffers(device, "reduce", &self.layout, scene, minmax, params)
    }

    /// Clears `minmax` and records the reduction over `rect` of the target (the same rectangle
    /// must be in the params buffer).
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        bind: &wgpu::BindGroup,
        minmax: &wgpu::Buffer,
        rect: super::scene::Rect,
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        encoder.clear_buffer(minmax, 0, None);
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("reduce"),
            timestamp_writes: timestamps,
        });
        if rect.is_empty() {
            return;
        }
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bind, &[]);
        let (width, height) = rect.size();
        if let Some(g) = self.cpu_groups {
            pass.dispatch_workgroups(g.min(height), 1, 1);
            return;
        }
        let per_group = WORKGROUP * PIXELS_PER_THREAD;
        pass.dispatch_workgroups(width.div_ceil(per_group), height.div_ceil(per_group), 1);
    }
}
