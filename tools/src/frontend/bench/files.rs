//! `celhull bench DIR`: the bake of every model file under a folder, each against the I/O
//! floor of the same file (its bytes read and written back, synced) in the same rounds: time,
//! peak heap, hull and body triangles, bytes in and out.

use super::{measure, median};
use crate::error::{Context, Result};
use crate::frontend::batch::{self, Job, Settings};
use crate::settings::options::BakeOptions;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

/// One file's bake with one set of options.
#[derive(Debug, Clone)]
pub struct FileRow {
    /// The file, relative to the folder.
    pub file: String,
    /// The `--simplify-hull` error of the bake (0: off).
    pub simplify_hull: f32,
    /// Median seconds to read the file's bytes and write them to a new file, synced.
    pub floor: f64,
    /// Median seconds of the whole bake (load, bake, cache key, save, sync).
    pub bake: f64,
    /// Peak heap growth of the bake, in bytes.
    pub peak: usize,
    /// Triangles of the outlined body primitives.
    pub body_triangles: usize,
    /// Hull triangles the bake added.
    pub hull_triangles: usize,
    /// Bytes read (the file and what it refers to).
    pub bytes_in: u64,
    /// Bytes written.
    pub bytes_out: u64,
    /// Why the bake failed, when it did.
    pub error: Option<String>,
}

/// Bake every model under `dir` (sorted, as `bake DIR` finds them) `runs` times (after an
/// untimed round) with the default options and, with `simplify_hull`, with that error too,
/// alternating with the I/O floor of the same file.
pub fn run(dir: &Path, runs: usize, simplify_hull: Option<f32>) -> Result<Vec<FileRow>> {
    let arg = dir.display().to_string();
    let found = batch::expand(&[arg], None).input_err(dir, "cannot list the models")?;
    let tmp = tempfile::tempdir().output_err(dir, "cannot create a temporary folder")?;
    let default = BakeOptions::default();
    let mut variants = vec![default.clone()];
    variants.extend(simplify_hull.map(|e| BakeOptions {
        simplify_hull: e,
        ..default
    }));
    let settings = Settings {
        force: true,
        workers: 1,
        ..Settings::default()
    };
    let mut rows = Vec::new();
    for f in &found {
        let copy = tmp.path().join("copy");
        let mut floor = Vec::new();
        let mut baked = vec![(Vec::new(), 0usize, None); variants.len()];
        for round in 0..=runs {
            let (_, t, _) = measure(|| io_floor(&f.path, &copy))?;
            if round > 0 {
                floor.push(t);
            }
            for (options, (times, peak, last)) in variants.iter().zip(&mut baked) {
                let job = Job {
                    input: f.path.clone(),
                    output: tmp.path().join("out.glb"),
                    options: options.clone(),
                };
                let (report, t, p) = measure(|| Ok(batch::bake_file(&job, &settings)))?;
                if round > 0 {
                    times.push(t);
                    *peak = (*peak).max(p);
                }
                *last = Some(report);
            }
        }
        let floor = median(floor);
        for (options, (times, peak, last)) in variants.iter().zip(baked) {
            let Some(r) = last else { continue };
            rows.push(FileRow {
                file: f.relative.display().to_string(),
                simplify_hull: options.simplify_hull,
                floor,
                bake: median(times),
                peak,
                body_triangles: r.triangles_in.unwrap_or(0),
                hull_triangles: r.triangles_added.unwrap_or(0),
                bytes_in: r.bytes_in,
                bytes_out: r.bytes_out,
                error: r.error,
            });
        }
    }
    Ok(rows)
}

/// Read `input` and write its bytes to `copy`, synced: what any tool that writes the file
/// back pays.
fn io_floor(input: &Path, copy: &Path) -> Result<()> {
    let bytes = std::fs::read(input).output_err(input, "cannot read")?;
    let mut out = std::fs::File::create(copy).output_err(copy, "cannot write")?;
    out.write_all(&bytes).output_err(copy, "cannot write")?;
    out.sync_all().output_err(copy, "cannot sync")
}

/// The rows as a Markdown table, with the totals under it.
pub fn to_table(rows: &[FileRow]) -> String {
    let mut out = String::from(
        "| file | simplify-hull | body triangles | hull triangles | hull / body | bytes in | bytes out | I/O floor | bake | bake / floor | peak heap |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
    for r in rows {
        if let Some(e) = &r.error {
            let _ = writeln!(
                out,
                "| {} | {} | failed: {} | | | | | | | | |",
                r.file,
                r.simplify_hull,
                e.replace('|', "\\|")
            );
            continue;
        }
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {:.2} | {} | {} | {:.1} ms | {:.1} ms | {:.1}x | {:.1} MiB |",
            r.file,
            r.simplify_hull,
            r.body_triangles,
            r.hull_triangles,
            ratio(r.hull_triangles as f64, r.body_triangles as f64),
            r.bytes_in,
            r.bytes_out,
            r.floor * 1e3,
            r.bake * 1e3,
            ratio(r.bake, r.floor),
            r.peak as f64 / (1024.0 * 1024.0),
        );
    }
    let mut errors: Vec<f32> = rows.iter().map(|r| r.simplify_hull).collect();
    errors.sort_by(f32::total_cmp);
    errors.dedup();
    for e in errors {
        let set: Vec<&FileRow> = rows.iter().filter(|r| r.simplify_hull == e).collect();
        let body: usize = set.iter().map(|r| r.body_triangles).sum();
        let hull: usize = set.iter().map(|r| r.hull_triangles).sum();
        let (floor, bake): (f64, f64) = (
            set.iter().map(|r| r.floor).sum(),
            set.iter().map(|r| r.bake).sum(),
        );
        let _ = writeln!(
            out,
            "\nsimplify-hull {e}: {} files, {hull} hull triangles for {body} body triangles ({:.2}x); bake {:.0} ms against an I/O floor of {:.0} ms ({:.1}x).",
            set.len(),
            ratio(hull as f64, body as f64),
            bake * 1e3,
            floor * 1e3,
            ratio(bake, floor)
        );
    }
    out
}
