//! Plain vs cel frame rate, measured offscreen in one run on one device.
//!
//! Plain = hull primitives not drawn, bands off (the scene pass straight into the output).
//! Cel = hulls drawn, colour bands on, exact min/max of this frame (scene, reduce, quantize).
//! Cel fast = the same with the previous frame's min/max (scene, fused reduce+quantize).
//! Cel px (with `--line-px N`) = cel with every hull's line redrawn N pixels wide from its
//! offsets in the vertex shader, against cel with the baked line in the same run.
//! The modes alternate frame by frame so that load from elsewhere on the machine hits all alike.
//! Each frame is submitted and waited for, so a frame time is the whole latency of one frame.
//! GPU time per pass comes from separate profiled frames (timestamp queries change the timing
//! they measure on lavapipe, so the frames counted for fps carry none).
//! With an animation, round `i` of frames shows time `i / 30` s of it (looping), every mode
//! the same pose; each frame computes its pose on the CPU, uploads it and runs the pose pass
//! (skinning and morphing on the GPU) before its three steps.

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
const MAX_TIMED_FRAMES: u32 = 4096 / TIMESTAMPS_PER_FRAME;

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
    /// Cel frames (exact min/max, the default).
    pub cel: Stats,
    /// Cel frames in the fast mode (previous frame's min/max).
    pub cel_fast: Stats,
    /// Median GPU time of the plain scene pass, ms.
    pub gpu_plain_ms: Option<f64>,
    /// Median GPU time of the cel passes (scene, reduce, quantize), ms.
    pub gpu_cel_ms: Option<[f64; 3]>,
    /// Median GPU time of the fast cel passes (scene, fused reduce+quantize), ms.
    pub gpu_fast_ms: Option<[f64; 2]>,
    /// The animation played, if any.
    pub animation: Option<String>,
    /// Vertices skinned and morphed per cel frame (hulls included).
    pub deformed: (usize, usize),
    /// Median GPU time of the pose pass (skinning and morphing) in plain and cel frames, ms.
    pub gpu_pose_ms: Option<[f64; 2]>,
    /// With `--line-px N`: N, cel frames with the line N pixels wide, and the median GPU time
    /// of their scene pass and pose pass (ms).
    pub line_px: Option<LinePx>,
}

/// The pixel-line mode of one bench row.
#[derive(Clone, Debug)]
pub struct LinePx {
    /// The width in pixels.
    pub px: f32,
    /// Its cel frames.
    pub cel: Stats,
    /// Median GPU time of its scene pass, ms.
    pub gpu_scene_ms: Option<f64>,
    /// Median GPU time of its pose pass, ms.
    pub gpu_pose_ms: Option<f64>,
}

impl BenchResult {
    /// fps cel / fps plain.
    pub fn ratio(&self) -> f64 {
        self.cel.fps / self.plain.fps
    }

    /// fps cel fast / fps plain.
    pub fn ratio_fast(&self) -> f64 {
        self.cel_fast.fps / self.plain.fps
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

/// Seconds of animation between two rounds of frames.
pub const ANIMATION_STEP: f32 = 1.0 / 30.0;

/// Benchmarks `model` at `size` for `frames` frames of each mode, playing `animation`; with
/// `line_px`, also cel with the line that many pixels wide.
pub fn run(
    gpu: &Gpu,
    model: &Model,
    name: &str,
    size: (u32, u32),
    frames: u32,
    animation: Option<usize>,
    line_px: Option<f32>,
) -> Result<BenchResult> {
    // Long because the schedule (rounds, modes in turn, profiled rounds) reads best in one place.
    let dev = &gpu.device;
    let out = Offscreen::new(dev, size);
    let mut r = Renderer::new(dev, &gpu.queue, model, size)?;
    let cam = Camera::framing(model.animation_bounds(animation), crate::DEFAULT_VIEW);
    let end = animation
        .and_then(|a| model.rig.animations.get(a))
        .map_or(0.0, |a| a.end);
    let mut modes = modes().to_vec();
    if let Some(px) = line_px {
        modes.push(Settings {
            line_px: px,
            ..modes[1]
        });
    }
    let timed = frames.min(MAX_TIMED_FRAMES);
    let timers: Option<Vec<Timer>> = gpu
        .timestamps
        .then(|| modes.iter().map(|_| Timer::new(dev, timed)).collect());
    let mut times = vec![Vec::new(); modes.len()];
    let mut pose_ms: Vec<Vec<f64>> = vec![Vec::new(); modes.len()];
    // Each measured round (every mode once, untimed) is followed by a profiled round with
    // timestamp queries, which is not counted in the frame times: on lavapipe the queries make
    // every pass wait for the one before, which costs more with more passes.
    for i in 0..WARMUP + frames {
        let f = i.checked_sub(WARMUP);
        let profiled = match (&timers, f) {
            (Some(t), Some(f)) if f < timed => Some((t, f * TIMESTAMPS_PER_FRAME)),
            _ => None,
        };
        for ts_round in [false, true] {
            if ts_round && profiled.is_none() {
                continue;
            }
            // Rotate which mode goes first so that none always follows another.
            for j in 0..modes.len() {
                let m = (i as usize + j) % modes.len();
                let ts = profiled
                    .filter(|_| ts_round)
                    .map(|(t, slot)| (&t[m].set, slot));
                let start = Instant::now();
                if animation.is_some() {
                    let t = if end > 0.0 {
                        (i as f32 * ANIMATION_STEP) % end
                    } else {
                        0.0
                    };
                    r.set_pose(&gpu.queue, model, &model.pose(animation, t));
                }
                frame(gpu, &mut r, &out, &cam, &modes[m], ts, &mut pose_ms[m])?;
                if f.is_some() && !ts_round {
                    times[m].push(start.elapsed().as_secs_f64() * 1000.0);
                }
            }
        }
    }
    let (mut gpu_plain_ms, mut gpu_cel_ms, mut gpu_fast_ms) = (None, None, None);
    let mut gpu_pose_ms = None;
    if let Some(t) = &timers {
        let p = t[0].medians(gpu, 1)?;
        let c = t[1].medians(gpu, 3)?;
        let f = t[2].medians(gpu, 3)?;
        gpu_plain_ms = Some(p[0]);
        gpu_cel_ms = Some([c[0], c[1], c[2]]);
        gpu_fast_ms = Some([f[0], f[2]]);
        let pose: [f64; 2] = [median(&mut pose_ms[0]), median(&mut pose_ms[1])];
        gpu_pose_ms = (!r.pose.is_empty()).then_some(pose);
    }
    let line = line_px.map(|px| -> Result<LinePx> {
        let scene = match &timers {
            Some(t) => Some(t[3].medians(gpu, 1)?[0]),
            None => None,
        };
        Ok(LinePx {
            px,
            cel: stats(&times[3]),
            gpu_scene_ms: scene,
            gpu_pose_ms: (timers.is_some() && !r.pose.is_empty()).then(|| median(&mut pose_ms[3])),
        })
    });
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
        cel_fast: stats(&times[2]),
        gpu_plain_ms,
        gpu_cel_ms,
        gpu_fast_ms,
        animation: animation.map(|a| model.animation_name(a)),
        deformed: model.deformed_vertices(),
        gpu_pose_ms,
        line_px: line.transpose()?,
    })
}

/// Records one frame of `settings` into `out`, submits it and waits for it. A profiled frame
/// (`ts`) runs the pose pass in a submission of its own, its wall time pushed onto `pose_ms`.
fn frame(
    gpu: &Gpu,
    r: &mut Renderer,
    out: &Offscreen,
    cam: &Camera,
    settings: &Settings,
    ts: Option<(&wgpu::QuerySet, u32)>,
    pose_ms: &mut Vec<f64>,
) -> Result<()> {
    let dev = &gpu.device;
    let mut enc = dev.create_command_encoder(&Default::default());
    // Exact cel uses the full-screen-draw quantize (faster on lavapipe than the
    // compute one); the fast mode needs the storage output for its fused pass.
    let output = out.output(settings.previous_minmax);
    match ts {
        // The pose pass is profiled by the wall time of a submission of its own,
        // waited for: on lavapipe its timestamps read near zero whenever they are
        // resolved later than right after it (they agree with wall time when the
        // same command buffer resolves them at once).
        Some(_) if !r.pose.is_empty() => {
            let pose_start = Instant::now();
            let mut pe = dev.create_command_encoder(&Default::default());
            r.pose
                .record(&mut pe, settings.hulls, r.pose_offsets(settings), None);
            gpu.queue.submit([pe.finish()]);
            dev.poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| Error::msg(format!("GPU wait failed: {e}")))?;
            pose_ms.push(pose_start.elapsed().as_secs_f64() * 1000.0);
            r.render_steps(dev, &gpu.queue, &mut enc, &output, cam, settings, ts);
        }
        _ => r.render(dev, &gpu.queue, &mut enc, &output, cam, settings, ts),
    }
    gpu.queue.submit([enc.finish()]);
    dev.poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| Error::msg(format!("GPU wait failed: {e}")))?;
    Ok(())
}

/// The measured modes: plain, cel, cel fast.
fn modes() -> [Settings; 3] {
    let base = Settings::default();
    let plain = Settings {
        bands: Bands::Off,
        hulls: false,
        ..base
    };
    let cel = base;
    let fast = Settings {
        previous_minmax: true,
        ..base
    };
    [plain, cel, fast]
}

/// The method-style table (markdown), plus a second table of GPU time per pass.
pub fn table(gpu: &Gpu, rows: &[BenchResult]) -> String {
    let mut s = format!("device: {}\n\n", gpu.describe());
    s += "| model | polygons | vertices | resolution | fps plain | fps cel | ratio | fps cel fast | ratio fast | frame ms plain (median / p95) | frame ms cel | frame ms cel fast |\n";
    s += "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    s += &format!(
        "| reference (2001 hardware) | 1,024 | | 300x300 | {:.1} | {:.1} | {:.2} | | | | | |\n",
        REFERENCE.0,
        REFERENCE.1,
        REFERENCE.1 / REFERENCE.0
    );
    let ms = |st: &Stats| format!("{:.2} / {:.2}", st.median_ms, st.p95_ms);
    for r in rows {
        s += &format!(
            "| {} | {} (+{} hull) | {} | {}x{} | {:.1} | {:.1} | {:.2} | {:.1} | {:.2} | {} | {} | {} |\n",
            r.name,
            r.polygons,
            r.hull_polygons,
            r.vertices,
            r.size.0,
            r.size.1,
            r.plain.fps,
            r.cel.fps,
            r.ratio(),
            r.cel_fast.fps,
            r.ratio_fast(),
            ms(&r.plain),
            ms(&r.cel),
            ms(&r.cel_fast),
        );
    }
    s += "\nGPU time per pass (timestamp queries, median ms; pose = skinning and morphing):\n\n";
    s += "| model | skinned / morphed vertices | plain: pose | plain: scene | cel: pose | cel: scene | cel: reduce | cel: quantize | fast: scene | fast: reduce+quantize |\n";
    s += "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for r in rows {
        let (pp, cp) = match r.gpu_pose_ms {
            Some([p, c]) => (format!("{p:.2}"), format!("{c:.2}")),
            None => ("-".into(), "-".into()),
        };
        let deformed = format!("{} / {}", r.deformed.0, r.deformed.1);
        match (r.gpu_plain_ms, r.gpu_cel_ms, r.gpu_fast_ms) {
            (Some(p), Some([a, b, c]), Some([d, e])) => {
                s += &format!(
                    "| {} | {deformed} | {pp} | {p:.2} | {cp} | {a:.2} | {b:.2} | {c:.2} | {d:.2} | {e:.2} |\n",
                    r.name
                )
            }
            _ => {
                s += &format!(
                    "| {} | {deformed} | n/a | n/a | n/a | n/a | n/a | n/a | n/a | n/a |\n",
                    r.name
                )
            }
        }
    }
    if rows.iter().any(|r| r.line_px.is_some()) {
        s += "\nThe line in pixels (`--line-px`): cel with the line redrawn N px wide from the hull's offsets, against cel with the baked line, in the same run:\n\n";
        s += "| model | line px | fps cel (baked line) | fps cel (px line) | px / baked | GPU ms scene, baked / px | GPU ms pose, baked / px |\n";
        s += "|---|---:|---:|---:|---:|---:|---:|\n";
        let ms = |m: Option<f64>| m.map_or("-".to_string(), |m| format!("{m:.2}"));
        for r in rows {
            let Some(l) = &r.line_px else { continue };
            s += &format!(
                "| {} | {} | {:.1} | {:.1} | {:.2} | {} / {} | {} / {} |\n",
                r.name,
                l.px,
                r.cel.fps,
                l.cel.fps,
                l.cel.fps / r.cel.fps,
                ms(r.gpu_cel_ms.map(|c| c[0])),
                ms(l.gpu_scene_ms),
                ms(r.gpu_pose_ms.map(|p| p[1])),
                ms(l.gpu_pose_ms),
            );
        }
    }
    s
}

/// The results as JSON.
pub fn to_json(gpu: &Gpu, rows: &[BenchResult]) -> String {
    let st = |s: &Stats| json!({"fps": s.fps, "median_ms": s.median_ms, "p95_ms": s.p95_ms});
    let line = |r: &BenchResult| {
        r.line_px.as_ref().map(|l| {
            json!({"px": l.px, "cel": st(&l.cel), "ratio_to_cel": l.cel.fps / r.cel.fps,
                   "gpu_ms": {"scene": l.gpu_scene_ms, "pose": l.gpu_pose_ms}})
        })
    };
    let mut v = json!({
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
            "cel_fast": st(&r.cel_fast),
            "ratio": r.ratio(),
            "ratio_fast": r.ratio_fast(),
            "animation": r.animation,
            "skinned_vertices": r.deformed.0,
            "morphed_vertices": r.deformed.1,
            "gpu_ms": {
                "plain_pose": r.gpu_pose_ms.map(|p| p[0]),
                "cel_pose": r.gpu_pose_ms.map(|p| p[1]),
                "plain_scene": r.gpu_plain_ms,
                "cel_scene": r.gpu_cel_ms.map(|c| c[0]),
                "cel_reduce": r.gpu_cel_ms.map(|c| c[1]),
                "cel_quantize": r.gpu_cel_ms.map(|c| c[2]),
                "fast_scene": r.gpu_fast_ms.map(|c| c[0]),
                "fast_reduce_quantize": r.gpu_fast_ms.map(|c| c[1]),
            },
        })).collect::<Vec<_>>(),
    });
    // Only rows measured with `--line-px` carry the pixel line.
    if let Some(list) = v["results"].as_array_mut() {
        for (entry, r) in list.iter_mut().zip(rows) {
            if let Some(l) = line(r) {
                entry["line_px"] = l;
            }
        }
    }
    serde_json::to_string_pretty(&v).unwrap_or_default()
}
