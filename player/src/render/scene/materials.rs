//! The scene pass's materials: sRGB textures of the model's images, one sampler per distinct
//! setting, and a bind group per material (its uniform, texture and sampler).

use std::collections::HashMap;

use wgpu::util::DeviceExt;

use crate::model::{AlphaMode, Material, Model, SamplerDesc, Wrap};

/// A material's uniform (scene.wgsl).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct MaterialUniform {
    base_color: [f32; 4],
    uv_row0: [f32; 4],
    uv_row1: [f32; 4],
    params: [f32; 4],
}

/// One bind group per material of `model`, in `mat_layout`'s shape.
pub(super) fn bind_groups(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    model: &Model,
    mat_layout: &wgpu::BindGroupLayout,
) -> Vec<wgpu::BindGroup> {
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
            .or_insert_with(|| sampler(device, d))
            .clone()
    };
    model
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
            bind_group(device, mat_layout, m, view, &smp, uv)
        })
        .collect()
}

/// A sampler with the settings `d`.
fn sampler(device: &wgpu::Device, d: SamplerDesc) -> wgpu::Sampler {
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
}

/// The bind group of material `m`: its uniform (with UV transform `uv`), `view` and `smp`.
fn bind_group(
    device: &wgpu::Device,
    mat_layout: &wgpu::BindGroupLayout,
    m: &Material,
    view: &wgpu::TextureView,
    smp: &wgpu::Sampler,
    uv: [[f32; 3]; 2],
) -> wgpu::BindGroup {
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
        layout: mat_layout,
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
                resource: wgpu::BindingResource::Sampler(smp),
            },
        ],
    })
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
