//! `celhull bench --cutout SIZE`: what following an alpha cutout costs. Bakes a generated
//! MASK quad with a SIZE x SIZE texture through the real command line, alternating the default
//! bake with the same bake under `--alpha-cutout ignore`, in the same run.

use super::batch::timed;
use super::median;
use crate::error::{Context, Result};
use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

/// The measurement.
#[derive(Debug, Clone)]
pub struct CutoutBench {
    /// The texture's side, in texels.
    pub size: u32,
    /// The input GLB's size, bytes.
    pub file_bytes: u64,
    /// Median wall time of `celhull bake` (process start included), seconds: following the
    /// cutout, and ignoring it.
    pub follow: f64,
    /// See `follow`.
    pub ignore: f64,
    /// The output's size, bytes, following the cutout.
    pub output_bytes: u64,
    /// Timed runs of each.
    pub runs: usize,
}

/// Generate the quad (`samples::art::mask_quad`) and time `runs` bakes of each kind with the
/// binary `exe`, alternating, after one untimed round of each (at least one timed run).
pub fn run(exe: &Path, size: u32, runs: usize) -> Result<CutoutBench> {
    let dir = tempfile::tempdir().output_err(Path::new("."), "cannot create a temporary folder")?;
    let input = dir.path().join(format!("mask-quad-{size}.glb"));
    let bytes = crate::frontend::samples::art::mask_quad(size).to_glb()?;
    crate::asset::write::atomic_write(&input, &bytes)?;
    let output = dir.path().join("out.glb");
    let bake = |extra: &[&str]| {
        let mut c = Command::new(exe);
        c.arg("bake").arg(&input).arg("-o").arg(&output);
        c.args(["--force", "-q"]).args(extra);
        timed(&mut c)
    };
    let (mut follow, mut ignore, mut output_bytes) = (Vec::new(), Vec::new(), 0);
    let runs = runs.max(1);
    for round in 0..=runs {
        let (tf, _, _) = bake(&[])?;
        output_bytes = std::fs::metadata(&output).map_or(0, |m| m.len());
        let (ti, _, _) = bake(&["--alpha-cutout", "ignore"])?;
        if round > 0 {
            follow.push(tf);
            ignore.push(ti);
        }
    }
    Ok(CutoutBench {
        size,
        file_bytes: bytes.len() as u64,
        follow: median(follow),
        ignore: median(ignore),
        output_bytes,
        runs,
    })
}

/// The measurement as a Markdown table.
pub fn to_table(b: &CutoutBench) -> String {
    let mut out = String::from(
        "| MASK quad | input | output | bake (follow) | bake (--alpha-cutout ignore) | follow / ignore |\n|---|---:|---:|---:|---:|---:|\n",
    );
    let _ = writeln!(
        out,
        "| {0}x{0} texels | {1:.1} KiB | {2:.1} KiB | {3:.1} ms | {4:.1} ms | {5:.1}x |",
        b.size,
        b.file_bytes as f64 / 1024.0,
        b.output_bytes as f64 / 1024.0,
        b.follow * 1e3,
        b.ignore * 1e3,
        b.follow / b.ignore.max(1e-9),
    );
    let _ = writeln!(
        out,
        "\nWhole `celhull bake` processes, medians of {} alternating runs each.",
        b.runs
    );
    out
}
