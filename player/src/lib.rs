//! celhull-player: renders glTF (baked by celhull or not) with the three-band pass, headless or in
//! a window, and measures what the method costs.

pub mod bench;
pub mod camera;
pub mod cli;
pub mod error;
pub mod gpu;
pub mod model;
pub mod render;
pub mod synth;
pub mod window;

use std::path::Path;

use glam::Vec3;

pub use error::{Error, Result};
pub use render::{Bands, Settings};

/// Default view direction (target to eye): a little from the right and above.
pub const DEFAULT_VIEW: Vec3 = Vec3::new(0.4, 0.3, 1.0);

/// Renders `model` offscreen, framed from direction `view`; returns sRGB RGBA8 pixels.
pub fn render_model(
    gpu: &gpu::Gpu,
    model: &model::Model,
    size: (u32, u32),
    view: Vec3,
    settings: &Settings,
) -> Result<Vec<u8>> {
    let cam = camera::Camera::framing(model.bounds, view);
    // The full-screen-draw quantize is the faster one on lavapipe; the fast mode needs the
    // storage output for its fused compute pass.
    render_model_with(gpu, model, size, &cam, settings, settings.previous_minmax)
}

/// Renders `model` (in its rest pose) offscreen from `cam`; `compute` picks the compute
/// quantize (else the full-screen draw).
pub fn render_model_with(
    gpu: &gpu::Gpu,
    model: &model::Model,
    size: (u32, u32),
    cam: &camera::Camera,
    settings: &Settings,
    compute: bool,
) -> Result<Vec<u8>> {
    Shots::new(gpu, model, size)?.render(gpu, cam, settings, compute)
}

/// Offscreen shots of one model: the renderer (and its pipelines) made once, posed and
/// rendered as often as needed.
pub struct Shots {
    out: render::Offscreen,
    renderer: render::Renderer,
}

impl Shots {
    /// A renderer for `model` at `size`, in the rest pose.
    pub fn new(gpu: &gpu::Gpu, model: &model::Model, size: (u32, u32)) -> Result<Shots> {
        Ok(Shots {
            out: render::Offscreen::new(&gpu.device, size),
            renderer: render::Renderer::new(&gpu.device, &gpu.queue, model, size)?,
        })
    }

    /// Poses the model at time `t` of `animation` (the rest pose for `None`).
    pub fn pose(&mut self, gpu: &gpu::Gpu, model: &model::Model, animation: Option<usize>, t: f32) {
        let posed = model.pose(animation, t);
        self.renderer.set_pose(&gpu.queue, model, &posed);
    }

    /// Renders from `cam`; returns sRGB RGBA8 pixels. `compute` picks the compute quantize.
    pub fn render(
        &mut self,
        gpu: &gpu::Gpu,
        cam: &camera::Camera,
        settings: &Settings,
        compute: bool,
    ) -> Result<Vec<u8>> {
        // The fast mode needs a previous frame; render one first.
        let frames = if settings.previous_minmax { 2 } else { 1 };
        for _ in 0..frames {
            let mut enc = gpu.device.create_command_encoder(&Default::default());
            self.renderer.render(
                &gpu.device,
                &gpu.queue,
                &mut enc,
                &self.out.output(compute),
                cam,
                settings,
                None,
            );
            gpu.queue.submit([enc.finish()]);
        }
        self.out.read(&gpu.device, &gpu.queue)
    }
}

/// Writes RGBA8 pixels as a PNG.
pub fn write_png(path: &Path, rgba: &[u8], (w, h): (u32, u32)) -> Result<()> {
    image::save_buffer(path, rgba, w, h, image::ExtendedColorType::Rgba8)
        .map_err(|e| Error::file(path, format!("cannot write PNG: {e}")))
}
