//! `celhull bench`: bake time, triangles per second and peak memory on generated meshes,
//! against a plain load + save of the same file by the same code, in the same run ([`files`]:
//! the same on the models under a folder).

pub mod batch;
pub mod cutout;
pub mod files;

use crate::asset::document::Document;
use crate::asset::write::SaveOptions;
use crate::error::{Context, Result};
use serde_json::{Value, json};
use std::alloc::{GlobalAlloc, Layout, System};
use std::fmt::Write as _;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

/// The system allocator, counting live and peak heap bytes (install with `#[global_allocator]`).
pub struct CountingAlloc;

fn grew(by: usize) {
    let now = CURRENT.fetch_add(by, Ordering::Relaxed) + by;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

// SAFETY: every call is forwarded to `System` unchanged; only counters are updated.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        CURRENT.fetch_sub(layout.size(), Ordering::Relaxed);
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            if new_size >= layout.size() {
                grew(new_size - layout.size());
            } else {
                CURRENT.fetch_sub(layout.size() - new_size, Ordering::Relaxed);
            }
        }
        p
    }
}

/// Have glibc's malloc give every block of 1 MiB or more its own mapping, returned to the
/// system when freed. By default it raises that threshold to the largest block freed so far
/// (up to 32 MiB), and keeps the bake's freed arrays of several megabytes in its arenas, one
/// per worker thread: a 1M-triangle bake then peaked at 95 MiB resident instead of 77.
pub fn return_large_frees() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets a tuning parameter; call it first thing in `main`,
    // before any other thread exists.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 1 << 20);
    }
}

/// The peak heap of the process so far (or since the last measurement), in bytes; 0 when the
/// counting allocator is not installed.
pub fn peak_heap() -> usize {
    PEAK.load(Ordering::Relaxed)
}

/// Run `f` and return its result, wall time in seconds and peak heap growth in bytes (0 when
/// the counting allocator is not installed).
fn measure<T>(f: impl FnOnce() -> Result<T>) -> Result<(T, f64, usize)> {
    let base = CURRENT.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let start = Instant::now();
    let value = f()?;
    let seconds = start.elapsed().as_secs_f64();
    Ok((
        value,
        seconds,
        PEAK.load(Ordering::Relaxed).saturating_sub(base),
    ))
}

/// One line of the benchmark table.
#[derive(Debug, Clone)]
pub struct Row {
    /// Triangles in the generated mesh.
    pub triangles: usize,
    /// Vertices in it.
    pub vertices: usize,
    /// Size of the input GLB.
    pub file_bytes: usize,
    /// Median load + save time (s).
    pub load_save: f64,
    /// Median load + bake + save time (s).
    pub bake: f64,
    /// Peak heap of load + save (bytes).
    pub load_save_peak: usize,
    /// Peak heap of load + bake + save (bytes).
    pub bake_peak: usize,
    /// Threads rayon used.
    pub threads: usize,
    /// The `--simplify-hull` error the bake ran with (0: off).
    pub simplify_hull: f32,
    /// Hull triangles the bake added.
    pub hull_triangles: usize,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Generate each mesh and time `runs` plain load + save and `runs` load + bake + save, alternating;
/// with `simplify_hull`, also `runs` bakes with that `--simplify-hull` error, in the same
/// rounds (a row of its own).
pub fn run(triangle_counts: &[usize], runs: usize, simplify_hull: Option<f32>) -> Result<Vec<Row>> {
    let dir = tempfile::tempdir().output_err(
        std::path::Path::new("."),
        "cannot create a temporary folder",
    )?;
    let mut rows = Vec::new();
    for &triangles in triangle_counts {
        let input = dir.path().join(format!("knot-{triangles}.glb"));
        let doc = crate::frontend::samples::torus_knot_document(triangles, "knot");
        let typed = doc.typed()?;
        let (tris, vertices) = typed
            .meshes()
            .flat_map(|m| m.primitives())
            .map(|p| {
                (
                    p.indices().map_or(0, |a| a.count() / 3),
                    p.get(&gltf::Semantic::Positions).map_or(0, |a| a.count()),
                )
            })
            .fold((0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        let bytes = doc.to_glb()?;
        crate::asset::write::atomic_write(&input, &bytes)?;
        drop((doc, typed));
        let plain_out = dir.path().join("plain.glb");
        let baked_out = dir.path().join("baked.glb");
        let default = crate::settings::options::BakeOptions::default();
        let mut variants = vec![default.clone()];
        variants.extend(
            simplify_hull.map(|e| crate::settings::options::BakeOptions {
                simplify_hull: e,
                ..default
            }),
        );
        let (mut plain, mut plain_peak) = (Vec::new(), 0);
        let mut baked = vec![(Vec::new(), 0usize, 0usize); variants.len()];
        // One untimed round of each warms the page cache and the allocator.
        for round in 0..=runs {
            let (_, t, peak) = measure(|| {
                let doc = Document::load(&input)?;
                doc.save(&plain_out, &SaveOptions::default())
            })?;
            if round > 0 {
                plain.push(t);
                plain_peak = plain_peak.max(peak);
            }
            for (options, (times, peak, hull)) in variants.iter().zip(&mut baked) {
                let (report, tb, peak_b) = measure(|| {
                    let mut doc = Document::load(&input)?;
                    let report = crate::bake::bake(&mut doc, options)?;
                    doc.save(&baked_out, &SaveOptions::default())?;
                    Ok(report)
                })?;
                if round > 0 {
                    times.push(tb);
                    *peak = (*peak).max(peak_b);
                    *hull = report.hull_triangles;
                }
            }
        }
        let load_save = median(plain);
        for (options, (times, peak, hull)) in variants.iter().zip(baked) {
            rows.push(Row {
                triangles: tris,
                vertices,
                file_bytes: bytes.len(),
                load_save,
                bake: median(times),
                load_save_peak: plain_peak,
                bake_peak: peak,
                threads: rayon::current_num_threads(),
                simplify_hull: options.simplify_hull,
                hull_triangles: hull,
            });
        }
    }
    Ok(rows)
}

/// The rows as a Markdown table.
pub fn to_table(rows: &[Row]) -> String {
    let mut out = String::from(
        "| triangles | vertices | file | load+save | load+bake+save | bake / load+save | triangles/s (bake) | peak heap load+save | peak heap bake | bake peak / file | simplify-hull | hull / body |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let mib = |b: usize| b as f64 / (1024.0 * 1024.0);
    for r in rows {
        let _ = writeln!(
            out,
            "| {} | {} | {:.1} MiB | {:.1} ms | {:.1} ms | {:.2}x | {:.2} M | {:.1} MiB | {:.1} MiB | {:.2}x | {} | {:.2} |",
            r.triangles,
            r.vertices,
            mib(r.file_bytes),
            r.load_save * 1e3,
            r.bake * 1e3,
            r.bake / r.load_save,
            r.triangles as f64 / r.bake / 1e6,
            mib(r.load_save_peak),
            mib(r.bake_peak),
            r.bake_peak as f64 / r.file_bytes as f64,
            r.simplify_hull,
            r.hull_triangles as f64 / r.triangles.max(1) as f64
        );
    }
    let threads = rows.first().map_or(0, |r| r.threads);
    let _ = writeln!(
        out,
        "\n{threads} threads; medians of the timed runs; peak heap counted by celhull's allocator."
    );
    out
}

/// The rows as JSON.
pub fn to_json(rows: &[Row]) -> Value {
    Value::Array(
        rows.iter()
            .map(|r| {
                json!({
                    "triangles": r.triangles, "vertices": r.vertices, "file_bytes": r.file_bytes,
                    "load_save_s": r.load_save, "bake_s": r.bake, "ratio": r.bake / r.load_save,
                    "triangles_per_s": r.triangles as f64 / r.bake,
                    "load_save_peak_bytes": r.load_save_peak, "bake_peak_bytes": r.bake_peak,
                    "peak_over_file": r.bake_peak as f64 / r.file_bytes as f64, "threads": r.threads,
                    "simplify_hull": r.simplify_hull, "hull_triangles": r.hull_triangles,
                })
            })
            .collect(),
    )
}
