//! `celhull bench --batch`: a build pipeline's day. Generates many GLBs in nested folders and
//! measures, in one run and through the real command line: one batch call, a shell loop of
//! single-file `celhull bake` calls over the same files (what users of one-file-per-call tools
//! write), and a second batch call with nothing changed. Also checks that the batch's outputs
//! are byte-identical to the single-file ones.

use crate::error::{Context, Error, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// One measured run.
#[derive(Debug, Clone)]
pub struct Run {
    /// What was run.
    pub name: &'static str,
    /// The command, as a user would type it.
    pub command: String,
    /// Wall time in seconds (process start included).
    pub seconds: f64,
    /// CPU time (user + system) of the process and its descendants, in seconds: the measure
    /// that other work on a shared machine does not inflate.
    pub cpu_seconds: f64,
    /// Files it handled.
    pub files: usize,
    /// Peak resident memory of the process (the largest single process for the loop), bytes.
    pub peak_rss: u64,
    /// Peak heap counted by the batch call's allocator (from its report), bytes.
    pub peak_heap: Option<u64>,
}

/// The whole measurement.
#[derive(Debug, Clone)]
pub struct BatchBench {
    /// The three runs: batch, loop, no-change batch.
    pub runs: Vec<Run>,
    /// Triangles per file (about).
    pub triangles: usize,
    /// The largest input, bytes.
    pub largest_file: u64,
    /// All inputs, bytes.
    pub total_bytes: u64,
    /// Files baked at once by the batch.
    pub workers: usize,
    /// Whether every batch output equals the single-file output, byte for byte.
    pub identical: bool,
}

/// Generate `files` GLBs of about `triangles` triangles (varied a little, so that they differ)
/// in nested folders under `dir`; returns their paths.
fn generate(dir: &Path, files: usize, triangles: usize) -> Result<Vec<PathBuf>> {
    let mut paths = Vec::with_capacity(files);
    for i in 0..files {
        let path = dir.join(format!(
            "set{:02}/group{}/knot{i:04}.glb",
            i / 100,
            (i / 10) % 10
        ));
        let doc = crate::frontend::samples::torus_knot_document(
            triangles + (i % 8) * 40,
            &format!("knot{i}"),
        );
        let bytes = doc.to_glb()?;
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).output_err(parent, "cannot create folder")?;
        }
        std::fs::write(&path, &bytes).output_err(&path, "cannot write")?;
        paths.push(path);
    }
    Ok(paths)
}

/// Run `command`, returning its wall time, CPU time and peak RSS (its own, or its largest
/// descendant's).
pub(super) fn timed(command: &mut Command) -> Result<(f64, f64, u64)> {
    let start = Instant::now();
    let child = command
        .spawn()
        .map_err(|e| Error::output(Path::new("celhull"), format!("cannot run: {e}")))?;
    let (ok, cpu, rss) = wait(child)?;
    let seconds = start.elapsed().as_secs_f64();
    if !ok {
        return Err(Error::output(
            Path::new("celhull"),
            format!("{command:?} failed"),
        ));
    }
    Ok((seconds, cpu, rss))
}

#[cfg(unix)]
fn wait(child: std::process::Child) -> Result<(bool, f64, u64)> {
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: an all-zero rusage is a valid value, and wait4 writes only into the two
    // out-parameters we own; the child is ours and has not been waited for.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    if r != pid {
        return Err(Error::output(Path::new("celhull"), "wait4 failed"));
    }
    let ok = libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0;
    let time = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    let cpu = time(usage.ru_utime) + time(usage.ru_stime);
    // ru_maxrss is in KiB on Linux: the largest of the child and its waited-for descendants.
    Ok((ok, cpu, usage.ru_maxrss as u64 * 1024))
}

#[cfg(not(unix))]
fn wait(mut child: std::process::Child) -> Result<(bool, f64, u64)> {
    let status = child
        .wait()
        .map_err(|e| Error::output(Path::new("celhull"), format!("cannot wait: {e}")))?;
    Ok((status.success(), 0.0, 0))
}

fn same_tree(a: &Path, b: &Path, files: &[PathBuf], input: &Path) -> bool {
    files.iter().all(|f| {
        let rel = f.strip_prefix(input).unwrap_or(f);
        matches!((std::fs::read(a.join(rel)), std::fs::read(b.join(rel))), (Ok(x), Ok(y)) if x == y)
    })
}

/// Generate the files and measure the three runs with the `celhull` binary at `exe`.
pub fn run(
    exe: &Path,
    files: usize,
    triangles: usize,
    workers: Option<usize>,
) -> Result<BatchBench> {
    let tmp = tempfile::tempdir().output_err(Path::new("."), "cannot create a temporary folder")?;
    let input = tmp.path().join("in");
    let paths = generate(&input, files, triangles)?;
    let sizes: Vec<u64> = paths
        .iter()
        .filter_map(|p| std::fs::metadata(p).ok().map(|m| m.len()))
        .collect();
    let batch_out = tmp.path().join("batch");
    let loop_out = tmp.path().join("loop");
    let report = tmp.path().join("report.json");
    let threads: Vec<String> = workers
        .map(|w| vec!["--threads".into(), w.to_string()])
        .unwrap_or_default();
    let batch_cmd = || {
        let mut c = Command::new(exe);
        c.arg("bake")
            .arg(&input)
            .arg("--out-dir")
            .arg(&batch_out)
            .args(["-q", "--no-config", "--report"])
            .arg(&report)
            .args(&threads);
        c
    };
    let mut runs = Vec::new();

    runs.push(measure(
        "batch",
        "celhull bake in/ --out-dir batch/ -q",
        &mut batch_cmd(),
        files,
        Some(&report),
    )?);
    let workers = summary_field(&report, "workers").unwrap_or(0) as usize;

    // The loop a user of a one-file-per-call tool writes, run by a real shell.
    let script = r#"find "$1" -name '*.glb' | sort | while read -r f; do "$2" bake "$f" -o "$3/${f#"$1"/}" -q --no-config || exit 1; done"#;
    runs.push(measure(
        "shell loop of single bakes",
        "for f in in/**/*.glb; do celhull bake $f -o loop/${f#in/} -q; done",
        Command::new("sh")
            .args(["-c", script, "sh"])
            .arg(&input)
            .arg(exe)
            .arg(&loop_out),
        files,
        None,
    )?);

    runs.push(measure(
        "batch, nothing changed",
        "celhull bake in/ --out-dir batch/ -q (again)",
        &mut batch_cmd(),
        files,
        Some(&report),
    )?);
    let identical = same_tree(&batch_out, &loop_out, &paths, &input);
    Ok(BatchBench {
        runs,
        triangles,
        largest_file: sizes.iter().copied().max().unwrap_or(0),
        total_bytes: sizes.iter().sum(),
        workers,
        identical,
    })
}

/// Run and time `command` (shown to users as `shown`) over `files` files; the peak heap comes
/// from the batch report it writes at `report`, if it writes one.
fn measure(
    name: &'static str,
    shown: &str,
    command: &mut Command,
    files: usize,
    report: Option<&Path>,
) -> Result<Run> {
    let (seconds, cpu_seconds, rss) = timed(command)?;
    Ok(Run {
        name,
        command: shown.into(),
        seconds,
        cpu_seconds,
        files,
        peak_rss: rss,
        peak_heap: report.and_then(|r| summary_field(r, "peak_heap_bytes")),
    })
}

/// A number in the `summary` of the batch report at `report`, if it is there.
fn summary_field(report: &Path, key: &str) -> Option<u64> {
    let text = std::fs::read_to_string(report).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v["summary"][key].as_u64()
}

/// The measurement as a Markdown table with the goals under it.
pub fn to_table(b: &BatchBench) -> String {
    let mib = |x: u64| x as f64 / (1024.0 * 1024.0);
    let mut out = String::from(
        "| run | files | wall | CPU (user+sys) | files/s (wall) | peak RSS | peak heap |\n|---|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in &b.runs {
        let _ = writeln!(
            out,
            "| {} | {} | {:.2} s | {:.2} s | {:.0} | {:.1} MiB | {} |",
            r.name,
            r.files,
            r.seconds,
            r.cpu_seconds,
            r.files as f64 / r.seconds,
            mib(r.peak_rss),
            r.peak_heap
                .map_or_else(|| "-".to_string(), |h| format!("{:.1} MiB", mib(h)))
        );
    }
    let files = b.runs.first().map_or(0, |r| r.files);
    let _ = writeln!(
        out,
        "\n{files} GLBs of about {} triangles ({:.1} MiB in all, largest {:.1} KiB), {} workers; batch outputs byte-identical to single-file bakes: {}.",
        b.triangles,
        mib(b.total_bytes),
        b.largest_file as f64 / 1024.0,
        b.workers,
        if b.identical { "yes" } else { "NO" }
    );
    let batch = &b.runs[0];
    let again = &b.runs[2];
    let bound = 4 * b.largest_file * b.workers.max(1) as u64;
    let peak = batch.peak_heap.unwrap_or(batch.peak_rss);
    // What the batch holds whatever the files' size (jobs, reports): the no-change run's peak.
    let bookkeeping = again.peak_heap.unwrap_or(0);
    let verdict = |ok: bool| if ok { "met" } else { "NOT met" };
    let _ = writeln!(
        out,
        "Goals: batch < 3 s: {:.2} s wall ({:.2} s CPU), {}; no-change run < 0.3 s: {:.3} s wall ({:.3} s CPU), {}; peak heap < 4 x largest file x workers ({:.2} MiB): {:.2} MiB, {} ({:.2} MiB of it is the batch's bookkeeping for {files} files, the no-change run's peak; {:.2} MiB above it; peak RSS, with the binary and allocator, {:.1} MiB). The loop takes {:.1}x the batch's wall time.",
        batch.seconds,
        batch.cpu_seconds,
        verdict(batch.seconds < 3.0),
        again.seconds,
        again.cpu_seconds,
        verdict(again.seconds < 0.3),
        mib(bound),
        mib(peak),
        verdict(peak < bound),
        mib(bookkeeping),
        mib(peak.saturating_sub(bookkeeping)),
        mib(batch.peak_rss),
        b.runs[1].seconds / batch.seconds
    );
    out
}
