//! Command line: argument parsing and dispatch (the binary only calls [`main`]).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use glam::Vec3;

use crate::camera::Camera;
use crate::{Bands, DEFAULT_VIEW, Error, Result, Settings, bench, gpu, model, synth};

const EXAMPLES: &str = "Examples:
  celhull-player model.outlined.glb                      open a window
  celhull-player model.glb --shot out.png --size 800x600  render offscreen to a PNG
  celhull-player model.glb --shot out.png --bands off     without the three bands
  celhull-player Fox.glb --shot t1.png --animation Walk --time 0.5   a pose of an animation
  celhull-player Fox.glb --shot a.png --outlines off      without the hull primitives
  celhull-player model.glb --shot a.png --line-px 3 --zoom 3   the line 3 px wide, from 3x as far
  celhull-player bench model.outlined.glb --size 300x300  plain vs cel frame rate
  celhull-player bench --preset method                   the method's own setting (1,024 triangles, 300x300)
  celhull-player bench Fox.glb --animation Walk          plain vs cel while the animation plays
  celhull-player bench --preset skinned                  a 100k-triangle skinned walker, walking
  celhull-player bench model.glb --line-px 3             also the line drawn 3 px wide, against the baked line
  celhull-player bench                                   every preset";

/// celhull-player: renders glTF with celhull outlines and the three-band pass.
#[derive(Parser, Debug)]
#[command(
    name = "celhull-player",
    version,
    args_conflicts_with_subcommands = true,
    after_help = EXAMPLES
)]
pub struct Cli {
    #[command(subcommand)]
    cmd: Option<Cmd>,
    #[command(flatten)]
    view: ViewArgs,
}

#[derive(Subcommand, Debug)]
enum Cmd {
    /// Measure plain (no hull, no bands) against cel (hull + bands) frames, offscreen.
    Bench(BenchArgs),
}

/// Band mode on the command line.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum BandsArg {
    /// No bands.
    Off,
    /// The method: band the final colour's brightness, keeping hue (default).
    Color,
    /// Band the lighting term before the albedo multiplies it (keeps texture detail).
    Shading,
}

impl From<BandsArg> for Bands {
    fn from(b: BandsArg) -> Bands {
        match b {
            BandsArg::Off => Bands::Off,
            BandsArg::Color => Bands::Color,
            BandsArg::Shading => Bands::Shading,
        }
    }
}

#[derive(Args, Debug)]
struct ViewArgs {
    /// A .gltf or .glb file.
    file: Option<PathBuf>,
    /// Render offscreen to this PNG instead of opening a window.
    #[arg(long)]
    shot: Option<PathBuf>,
    /// Output (or window) size, WxH.
    #[arg(long, value_parser = parse_size, default_value = "1280x720")]
    size: (u32, u32),
    /// View direction from the model's centre towards the eye, x,y,z.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    view: Option<Vec3>,
    /// Three-band mode.
    #[arg(long, value_enum, default_value = "color")]
    bands: BandsArg,
    /// Lower band threshold, as a fraction of the measured [min, max] brightness.
    #[arg(long, default_value_t = 1.0 / 3.0)]
    t1: f32,
    /// Upper band threshold, as a fraction of the measured [min, max] brightness.
    #[arg(long, default_value_t = 2.0 / 3.0)]
    t2: f32,
    /// Draw celhull's outline (hull) primitives (the window's O key).
    #[arg(long, value_enum, default_value = "on")]
    outlines: Switch,
    /// The same as --outlines off.
    #[arg(long, hide = true)]
    no_outline: bool,
    /// The animation to play (window) or pose (--shot): its name or index.
    #[arg(long)]
    animation: Option<String>,
    /// The time in the animation, in seconds, that --shot poses or the window starts from
    /// (the first animation unless --animation names one).
    #[arg(long, allow_hyphen_values = true)]
    time: Option<f32>,
    /// Band range: exact (this frame's min/max, the default) or previous (last frame's, with
    /// reduce and quantize fused into one pass; offscreen only, a window uses exact).
    #[arg(long, value_enum, default_value = "exact")]
    minmax: MinMaxArg,
    /// Draw the outline N pixels wide at every depth (the hull redrawn from its offsets on the
    /// GPU; 0: as baked). The window's L, `,` and `.` keys.
    #[arg(long, value_name = "N", default_value_t = 0.0)]
    line_px: f32,
    /// Camera distance as a factor of the framing distance (2: twice as far). The window's `-`
    /// and `=` keys.
    #[arg(long, value_name = "F", default_value_t = 1.0)]
    zoom: f32,
}

/// On or off.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Switch {
    /// On.
    On,
    /// Off.
    Off,
}

/// Where the band range comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MinMaxArg {
    /// This frame's exact min/max.
    Exact,
    /// The previous frame's min/max (fast mode).
    Previous,
}

#[derive(Args, Debug)]
struct BenchArgs {
    /// A .gltf or .glb file (baked by celhull for the cel numbers to include a hull).
    file: Option<PathBuf>,
    /// A built-in model: method (1,024 triangles at 300x300), 1m (1M triangles at 1920x1080)
    /// or skinned (a 100k-triangle skinned walker, walking, at 1280x720).
    #[arg(long)]
    preset: Vec<String>,
    /// Play this animation of FILE (name or index) while measuring.
    #[arg(long)]
    animation: Option<String>,
    /// Render size for FILE, WxH.
    #[arg(long, value_parser = parse_size, default_value = "300x300")]
    size: (u32, u32),
    /// Frames measured for each of plain and cel.
    #[arg(long, default_value_t = 300)]
    frames: u32,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Also measure cel with the outline drawn N pixels wide (`cel px`), against cel with the
    /// baked line, in the same run.
    #[arg(long, value_name = "N")]
    line_px: Option<f32>,
}

fn parse_size(s: &str) -> std::result::Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("expected WxH, got {s:?}"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|&n| (1..=16384).contains(&n))
            .ok_or_else(|| format!("bad size {s:?} (each side 1..16384)"))
    };
    Ok((p(w)?, p(h)?))
}

fn parse_vec3(s: &str) -> std::result::Result<Vec3, String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|c| c.trim().parse::<f32>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| format!("expected x,y,z, got {s:?}"))?;
    match v[..] {
        [x, y, z] if (x, y, z) != (0.0, 0.0, 0.0) && v.iter().all(|c| c.is_finite()) => {
            Ok(Vec3::new(x, y, z))
        }
        _ => Err(format!("expected a non-zero x,y,z, got {s:?}")),
    }
}

/// Runs the command line; returns the process exit code (0 ok, 1 bad input or failure, 2 usage).
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { 2 } else { 0 };
        }
    };
    match run(cli) {
        Ok(()) => 0,
        Err(Usage(m)) => {
            eprintln!("error: {m}\n\nFor more information, try '--help'.");
            2
        }
        Err(Failed(e)) => {
            eprintln!("error: {e}");
            1
        }
    }
}

enum Outcome {
    Usage(String),
    Failed(Error),
}
use Outcome::{Failed, Usage};

impl From<Error> for Outcome {
    fn from(e: Error) -> Self {
        Failed(e)
    }
}

fn run(cli: Cli) -> std::result::Result<(), Outcome> {
    if let Some(Cmd::Bench(b)) = cli.cmd {
        return run_bench(b).map_err(Failed);
    }
    let v = cli.view;
    let file = v
        .file
        .ok_or_else(|| Usage("a FILE to show is required".into()))?;
    if !(0.0..=1.0).contains(&v.t1) || !(0.0..=1.0).contains(&v.t2) || v.t1 > v.t2 {
        return Err(Usage("need 0 <= t1 <= t2 <= 1".into()));
    }
    if v.time.is_some_and(|t| !t.is_finite()) {
        return Err(Usage("--time must be a number of seconds".into()));
    }
    if !(v.line_px.is_finite() && (0.0..=1000.0).contains(&v.line_px)) {
        return Err(Usage(
            "--line-px must be a width in pixels, 0 to 1000".into(),
        ));
    }
    if !(v.zoom.is_finite() && (0.01..=1000.0).contains(&v.zoom)) {
        return Err(Usage("--zoom must be a factor from 0.01 to 1000".into()));
    }
    let settings = Settings {
        bands: v.bands.into(),
        t1: v.t1,
        t2: v.t2,
        hulls: v.outlines == Switch::On && !v.no_outline,
        previous_minmax: v.minmax == MinMaxArg::Previous,
        line_px: v.line_px,
    };
    let view = v.view.unwrap_or(DEFAULT_VIEW);
    let model = model::load(&file)?;
    let named = match &v.animation {
        Some(key) => Some(
            model
                .find_animation(key)
                .map_err(|e| Error::file(&file, e))?,
        ),
        None => None,
    };
    match v.shot {
        Some(out) => {
            let animation = match (named, v.time) {
                (Some(a), _) => Some(a),
                (None, Some(_)) if model.rig.animations.is_empty() => {
                    return Err(Failed(Error::file(
                        &file,
                        "has no animation to pose at --time",
                    )));
                }
                (None, Some(_)) => Some(0),
                (None, None) => None,
            };
            let gpu = gpu::Gpu::headless()?;
            // The camera frames the whole animation, so shots at different times line up.
            let cam = Camera::framing(model.animation_bounds(animation), view).zoomed(v.zoom);
            let mut shots =
                crate::Shots::new(&gpu, &model, v.size).map_err(|e| Error::file(&file, e))?;
            shots.pose(&gpu, &model, animation, v.time.unwrap_or(0.0));
            let px = shots.render(&gpu, &cam, &settings, settings.previous_minmax)?;
            crate::write_png(&out, &px, v.size)?;
            Ok(())
        }
        None => {
            let animation = named.or((!model.rig.animations.is_empty()).then_some(0));
            Ok(crate::window::run(
                model,
                file,
                settings,
                v.size,
                crate::window::Start {
                    view,
                    zoom: v.zoom,
                    animation,
                    time: v.time.unwrap_or(0.0),
                },
            )?)
        }
    }
}

fn run_bench(b: BenchArgs) -> Result<()> {
    // (name, model, size, animation played)
    type Job = (String, model::Model, (u32, u32), Option<usize>);
    let mut jobs: Vec<Job> = Vec::new();
    if let Some(f) = &b.file {
        let m = model::load(f)?;
        let animation = match &b.animation {
            Some(key) => Some(m.find_animation(key).map_err(|e| Error::file(f, e))?),
            None => None,
        };
        let name = match animation {
            Some(a) => format!("{} ({})", f.display(), m.animation_name(a)),
            None => f.display().to_string(),
        };
        jobs.push((name, m, b.size, animation));
    } else if b.animation.is_some() {
        return Err(Error::msg("--animation needs a FILE"));
    }
    let presets: Vec<String> = if b.file.is_none() && b.preset.is_empty() {
        synth::PRESETS.iter().map(|s| s.to_string()).collect()
    } else {
        b.preset.clone()
    };
    for name in &presets {
        if !b.json {
            eprintln!("building and baking preset {name} ...");
        }
        let p = synth::preset(name).ok_or_else(|| {
            Error::msg(format!(
                "unknown preset {name:?} (known: {})",
                synth::PRESETS.join(", ")
            ))
        })??;
        let m = model::from_document(&p.doc)?;
        jobs.push((
            format!("preset {}: {}", p.name, p.about),
            m,
            p.size,
            p.animation,
        ));
    }
    if b.frames == 0 {
        return Err(Error::msg("--frames must be at least 1"));
    }
    if b.line_px
        .is_some_and(|n| !(n.is_finite() && n > 0.0 && n <= 1000.0))
    {
        return Err(Error::msg("--line-px must be a width in pixels above 0"));
    }
    let gpu = gpu::Gpu::headless()?;
    let mut results = Vec::new();
    for (name, m, size, animation) in &jobs {
        if !b.json {
            eprintln!("benchmarking {name} at {}x{} ...", size.0, size.1);
        }
        results.push(bench::run(
            &gpu, m, name, *size, b.frames, *animation, b.line_px,
        )?);
    }
    if b.json {
        println!("{}", bench::to_json(&gpu, &results));
    } else {
        print!("{}", bench::table(&gpu, &results));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_and_views() {
        assert_eq!(parse_size("300x200"), Ok((300, 200)));
        assert!(parse_size("0x10").is_err());
        assert!(parse_size("abc").is_err());
        assert_eq!(parse_vec3("1,-2,3"), Ok(Vec3::new(1.0, -2.0, 3.0)));
        assert!(parse_vec3("0,0,0").is_err());
        assert!(parse_vec3("1,2").is_err());
    }
}
