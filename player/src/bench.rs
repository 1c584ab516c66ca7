//! Plain vs cel frame rate, measured offscreen in one run on one device.
//!
//! Plain = hull primitives not drawn, bands off (the scene pass straight into the output).
//! Cel = hulls drawn, colour bands on (scene, reduce, quantize). The two alternate frame by frame
//! so that load from elsewhere on the machine hits both alike. Each frame is submitted and waited
//! for, so a frame time is the whole latency of one frame.

use std::time::Instant;

use serde_json::json;

use crate::camera::Camera;
use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::model::Model;
use crate::render::{self, Bands, Offscreen, Renderer, Settings, TIMESTAMPS_PER_FRAME};

/// The method's published figures (2001 hardware, 1,024 triangles at 300x300).
pub const REFERENCE: (f64, f64) = (64.8, 19.4);

/// Frames rendered before measuring (pipeline creation, caches).
const WARMUP: u32 = 5;
/// Frames with timestamp queries (query sets are capped at 4096 entries).
const MAX_TIMED_FRAMES: u32 = 600;

/// Frame-time statistics of one mode.
#[derive(Clone, Debug, PartialEq)]
pub struct Stats {
    /// Frames per second (frames / total time).
    pub fps: f64,
    /// Median frame time, ms.
    pub median_ms: f64,
    /// 95th percentile frame time, ms.
    pub p95_ms: f64,
}

/// One bench row.
#[derive(Clone, Debug)]
pub struct BenchResult {
    /// Model name.
    pub name: String,
    /// Body triangles (what plain draws).
    pub polygons: usize,
    /// Body vertices.
    pub vertices: usize,
    /// Hull triangles added by cel.
    pub hull_polygons: usize,
    /// Render size.
    pub size: (u32, u32),
    /// Frames per mode.
    pub frames: u32,
    /// Plain frames.
    pub plain: Stats,
    /// Cel frames.
    pub cel: Stats,
    /// Median GPU time of the plain scene pass, ms.
    pub gpu_plain_ms: Option<f64>,
    /// Median GPU time of the cel passes (scene, reduce, quantize), ms.
    pub gpu_cel_ms: Option<[f64; 3]>,
}

impl BenchResult {
    /// fps cel / fps plain.
    pub fn ratio(&self) -> f64 {
        self.cel.fps / self.plain.fps
    }
}

fn stats(times: &[f64]) -> Stats {
    let mut s = times.to_vec();
    s.sort_by(f64::total_cmp);
    let total: f64 = s.iter().sum();
    let at = |q: f64| s[((s.len() - 1) as f64 * q).round() as usize];
    Stats {
        fps: s.len() as f64 / (total / 1000.0),
        median_ms: at(0.5),
        p95_ms: at(0.95),
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

struct Timer {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    read: wgpu::Buffer,
    count: u32,
}

impl Timer {
    fn new(device: &wgpu::Device, frames: u32) -> Timer {
        let count = frames * TIMESTAMPS_PER_FRAME;
        let set = device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("bench timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count,
        });
        let mk = |usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamps"),
                size: count as u64 * 8,
                usage,
                mapped_at_creation: false,
            })
        };
        Timer {
            set,
            resolve: mk(wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC),
            read: mk(wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ),
            count,
        }
    }

    /// Median duration in ms of pass `k` over all frames.
    fn medians(&self, gpu: &Gpu, passes: u32) -> Result<Vec<f64>> {
        let mut enc = gpu.device.create_command_encoder(&Default::default());
        enc.resolve_query_set(&self.set, 0..self.count, &self.resolve, 0);
        enc.copy_buffer_to_buffer(&self.resolve, 0, &self.read, 0, self.count as u64 * 8);
        gpu.queue.submit([enc.finish()]);
        let bytes = render::read_buffer(&gpu.device, &self.read)?;
        let ticks: &[u64] = bytemuck::cast_slice(&bytes);
        let period = gpu.queue.get_timestamp_period() as f64;
        let frames = self.count / TIMESTAMPS_PER_FRAME;
        Ok((0..passes)
            .map(|k| {
                let mut d: Vec<f64> = (0..frames)
                    .map(|f| {
                        let i = (f * TIMESTAMPS_PER_FRAME + 2 * k) as usize;
                        ticks[i + 1].saturating_sub(ticks[i]) as f64 * period / 1e6
                    })
                    .collect();
                median(&mut d)
            })
            .collect())
    }
}

/// Benchmarks `model` at `size` for `frames` frames of each mode.
pub fn run(
    gpu: &Gpu,
    model: &Model,
    name: &str,
    size: (u32, u32),
    frames: u32,
) -> Result<BenchResult> {
    let dev = &gpu.device;
    let out = Offscreen::new(dev, size);
    let mut r = Renderer::new(dev, &gpu.queue, model, size);
    let cam = Camera::framing(model.bounds, crate::DEFAULT_VIEW);
    let plain = Settings {
        bands: Bands::Off,
        hulls: false,
        ..Settings::default()
    };
    let cel = Settings::default();
    let timed = frames.min(MAX_TIMED_FRAMES);
    let timers = gpu
        .timestamps
        .then(|| [Timer::new(dev, timed), Timer::new(dev, timed)]);
    let mut times = [Vec::new(), Vec::new()];
    for i in 0..WARMUP + frames {
        // Alternate which mode goes first so neither always follows the other.
        let order = if i % 2 == 0 { [0, 1] } else { [1, 0] };
        for m in order {
            let s = if m == 0 { &plain } else { &cel };
            let f = i.checked_sub(WARMUP);
            let ts = match (&timers, f) {
                (Some(t), Some(f)) if f < timed => Some((&t[m].set, f * TIMESTAMPS_PER_FRAME)),
                _ => None,
            };
            let start = Instant::now();
            let mut enc = dev.create_command_encoder(&Default::default());
            r.render(
                dev,
                &gpu.queue,
                &mut enc,
                &out.view,
                render::OUTPUT_FORMAT,
                &cam,
                s,
                ts,
            );
            gpu.queue.submit([enc.finish()]);
            dev.poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| Error::msg(format!("GPU wait failed: {e}")))?;
            if f.is_some() {
                times[m].push(start.elapsed().as_secs_f64() * 1000.0);
            }
        }
    }
    let (gpu_plain_ms, gpu_cel_ms) = match &timers {
        Some([tp, tc]) => {
            let p = tp.medians(gpu, 1)?;
            let c = tc.medians(gpu, 3)?;
            (Some(p[0]), Some([c[0], c[1], c[2]]))
        }
        None => (None, None),
    };
    let ((polygons, vertices), (hull_polygons, _)) = model.counts();
    Ok(BenchResult {
        name: name.to_string(),
        polygons,
        vertices,
        hull_polygons,
        size,
        frames,
        plain: stats(&times[0]),
        cel: stats(&times[1]),
        gpu_plain_ms,
        gpu_cel_ms,
    })
}

/// The method-style table (markdown).
pub fn table(gpu: &Gpu, rows: &[BenchResult]) -> String {
    let mut s = format!("device: {}\n\n", gpu.describe());
    s += "| model | polygons | vertices | resolution | fps plain | fps cel | ratio | plain median / p95 ms | cel median / p95 ms | GPU plain scene ms | GPU cel scene / reduce / quantize ms |\n";
    s += "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|\n";
    s += &format!(
        "| reference (2001 hardware) | 1,024 | | 300x300 | {:.1} | {:.1} | {:.2} | | | | |\n",
        REFERENCE.0,
        REFERENCE.1,
        REFERENCE.1 / REFERENCE.0
    );
    for r in rows {
        let gp = r.gpu_plain_ms.map_or("n/a".into(), |v| format!("{v:.2}"));
        let gc = r.gpu_cel_ms.map_or("n/a".into(), |[a, b, c]| {
            format!("{a:.2} / {b:.2} / {c:.2}")
        });
        s += &format!(
            "| {} | {} (+{} hull) | {} | {}x{} | {:.1} | {:.1} | {:.2} | {:.2} / {:.2} | {:.2} / {:.2} | {} | {} |\n",
            r.name,
            r.polygons,
            r.hull_polygons,
            r.vertices,
            r.size.0,
            r.size.1,
            r.plain.fps,
            r.cel.fps,
            r.ratio(),
            r.plain.median_ms,
            r.plain.p95_ms,
            r.cel.median_ms,
            r.cel.p95_ms,
            gp,
            gc
        );
    }
    s
}

/// The results as JSON.
pub fn to_json(gpu: &Gpu, rows: &[BenchResult]) -> String {
    let st = |s: &Stats| json!({"fps": s.fps, "median_ms": s.median_ms, "p95_ms": s.p95_ms});
    let v = json!({
        "device": gpu.describe(),
        "reference": {"polygons": 1024, "resolution": "300x300", "fps_plain": REFERENCE.0, "fps_cel": REFERENCE.1},
        "results": rows.iter().map(|r| json!({
            "model": r.name,
            "polygons": r.polygons,
            "vertices": r.vertices,
            "hull_polygons": r.hull_polygons,
            "width": r.size.0,
            "height": r.size.1,
            "frames": r.frames,
            "plain": st(&r.plain),
            "cel": st(&r.cel),
            "ratio": r.ratio(),
            "gpu_ms": {
                "plain_scene": r.gpu_plain_ms,
                "cel_scene": r.gpu_cel_ms.map(|c| c[0]),
                "cel_reduce": r.gpu_cel_ms.map(|c| c[1]),
                "cel_quantize": r.gpu_cel_ms.map(|c| c[2]),
            },
        })).collect::<Vec<_>>(),
    });
    serde_json::to_string_pretty(&v).unwrap_or_default()
}
