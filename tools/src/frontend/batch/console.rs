//! How a batch shows itself on stderr: on a terminal a progress bar (files done and total,
//! triangles per second, ETA, the current file) with warnings printed above it; off a terminal
//! one plain line per file; with `-q` nothing but the errors at the end.

use super::{FileReport, Job, Progress, Report, Status};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// How much to print.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Verbosity {
    /// Errors only (`-q`).
    Quiet,
    /// A line per file (or the bar), warnings.
    Normal,
    /// Also the notes (`-v`).
    Verbose,
}

/// The console view of a batch.
pub struct Console {
    verbosity: Verbosity,
    bar: Option<ProgressBar>,
    total: usize,
    triangles: AtomicUsize,
    start: Instant,
    current: Mutex<Vec<String>>,
}

impl Console {
    /// A view of a batch of `total` files; `terminal` says whether stderr is a terminal (the bar
    /// is shown there for more than one file).
    pub fn new(total: usize, verbosity: Verbosity, terminal: bool) -> Console {
        let bar = (terminal && total > 1 && verbosity > Verbosity::Quiet).then(|| {
            let bar =
                ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
            let style = ProgressStyle::with_template(
                "{bar:28.cyan/blue} {pos}/{len} files  {msg}  ETA {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
            bar.set_style(style);
            bar
        });
        Console {
            verbosity,
            bar,
            total,
            triangles: AtomicUsize::new(0),
            start: Instant::now(),
            current: Mutex::new(Vec::new()),
        }
    }

    /// Print a line to stderr, above the bar when there is one.
    fn line(&self, text: &str) {
        match &self.bar {
            Some(bar) => bar.println(text),
            None => eprintln!("{text}"),
        }
    }

    fn message(&self) {
        let Some(bar) = &self.bar else { return };
        let seconds = self.start.elapsed().as_secs_f64().max(1e-3);
        let rate = self.triangles.load(Ordering::Relaxed) as f64 / seconds;
        let current = self
            .current
            .lock()
            .map(|c| c.first().cloned().unwrap_or_default())
            .unwrap_or_default();
        bar.set_message(format!("{:.2} M triangles/s  {current}", rate / 1e6));
    }

    /// Finish the bar and print the failures (one line each) and, for more than one file, the
    /// totals. Errors are printed even with `-q`.
    pub fn finish(&self, report: &Report) {
        if let Some(bar) = &self.bar {
            // The totals below say what the bar said; a finished bar would share their line.
            bar.finish_and_clear();
        }
        for f in report.failures() {
            eprintln!("celhull: error: {}", f.error.as_deref().unwrap_or("failed"));
        }
        let s = &report.summary;
        if self.total > 1 && (self.verbosity > Verbosity::Quiet || s.failed > 0) {
            let seconds = s.ms / 1e3;
            let mut line = format!(
                "celhull: {} files: {} baked, {} up to date, {} failed in {:.2} s",
                s.files, s.baked, s.up_to_date, s.failed, seconds
            );
            if s.triangles_in > 0 {
                line += &format!(
                    " ({:.2} M triangles/s)",
                    s.triangles_in as f64 / seconds.max(1e-6) / 1e6
                );
            }
            eprintln!("{line}");
        }
    }
}

/// The plain line for a finished file.
pub fn file_line(r: &FileReport) -> String {
    match r.status {
        Status::Baked => format!(
            "{} -> {}: {} hulls on {} meshes ({} triangles, {} vertices), width {:.6}",
            r.input,
            r.output,
            r.hulls.unwrap_or(0),
            r.meshes.unwrap_or(0),
            r.triangles_added.unwrap_or(0),
            r.vertices_added.unwrap_or(0),
            r.width.unwrap_or(0.0)
        ),
        Status::UpToDate => format!("{} -> {}: up to date", r.input, r.output),
        Status::Failed => format!("{} -> {}: failed", r.input, r.output),
    }
}

impl Progress for Console {
    fn started(&self, job: &Job) {
        if let Ok(mut c) = self.current.lock() {
            c.push(job.input.display().to_string());
        }
        self.message();
    }

    fn finished(&self, job: &Job, r: &FileReport) {
        if let Ok(mut c) = self.current.lock() {
            let name = job.input.display().to_string();
            if let Some(i) = c.iter().position(|n| *n == name) {
                c.remove(i);
            }
        }
        self.triangles
            .fetch_add(r.triangles_in.unwrap_or(0), Ordering::Relaxed);
        if self.verbosity >= Verbosity::Verbose {
            for note in &r.notes {
                self.line(&format!("note: {note}"));
            }
        }
        if self.verbosity >= Verbosity::Normal {
            for w in &r.warnings {
                self.line(&format!("warning: {}: {w}", r.input));
            }
            // Failures are listed at the end; a bar replaces the per-file lines unless -v.
            if r.status != Status::Failed
                && (self.bar.is_none() || self.verbosity >= Verbosity::Verbose)
            {
                self.line(&file_line(r));
            }
        }
        if let Some(bar) = &self.bar {
            bar.inc(1);
        }
        self.message();
    }
}
