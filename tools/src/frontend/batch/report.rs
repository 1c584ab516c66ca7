//! The batch report (`--report FILE`): JSON with a versioned schema, or a Markdown table.

use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// The report's schema name.
pub const SCHEMA: &str = "celhull-report";
/// The report's schema version: raised whenever a field changes meaning or goes away (new
/// fields may be added without raising it).
pub const SCHEMA_VERSION: u32 = 1;

/// What happened to one file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Baked and written.
    Baked,
    /// Its output's cache key matched: nothing done.
    UpToDate,
    /// It could not be read, baked or written (see `error`).
    Failed,
}

impl Status {
    /// The status as the report spells it.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Baked => "baked",
            Status::UpToDate => "up-to-date",
            Status::Failed => "failed",
        }
    }
}

/// One file of a batch (read back from JSON to merge the reports of batches run apart).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FileReport {
    /// The input, as given or found.
    pub input: String,
    /// The output.
    pub output: String,
    /// What happened.
    pub status: Status,
    /// Why it failed (one line naming the file), when it did.
    pub error: Option<String>,
    /// Meshes that got a hull (null when not baked).
    pub meshes: Option<usize>,
    /// Hull primitives added (null when not baked).
    pub hulls: Option<usize>,
    /// Triangles of the outlined body primitives (null when not baked).
    pub triangles_in: Option<usize>,
    /// Hull triangles added (null when not baked).
    pub triangles_added: Option<usize>,
    /// Hull vertices added (null when not baked).
    pub vertices_added: Option<usize>,
    /// The world-space outline width (from the output's record when up to date).
    pub width: Option<f64>,
    /// Bytes read: the input and the files it refers to.
    pub bytes_in: u64,
    /// Bytes written (0 when nothing was written).
    pub bytes_out: u64,
    /// Wall time for this file, in milliseconds.
    pub ms: f64,
    /// Warnings (also printed unless -q).
    pub warnings: Vec<String>,
    /// The digest of the effective options.
    pub options_digest: Option<String>,
    /// The cache key recorded in the output.
    pub cache_key: Option<String>,
    /// Details shown with -v (not in the report; a batch hands them to its progress only).
    #[serde(skip, default)]
    pub notes: Vec<String>,
}

impl FileReport {
    /// A report for `input` -> `output` with nothing done yet.
    pub fn new(input: &std::path::Path, output: &std::path::Path) -> FileReport {
        FileReport {
            input: input.display().to_string(),
            output: output.display().to_string(),
            status: Status::Failed,
            error: None,
            meshes: None,
            hulls: None,
            triangles_in: None,
            triangles_added: None,
            vertices_added: None,
            width: None,
            bytes_in: 0,
            bytes_out: 0,
            ms: 0.0,
            warnings: Vec::new(),
            options_digest: None,
            cache_key: None,
            notes: Vec::new(),
        }
    }
}

/// Totals over a batch.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Summary {
    /// Files in the batch.
    pub files: usize,
    /// Files baked.
    pub baked: usize,
    /// Files skipped as up to date.
    pub up_to_date: usize,
    /// Files that failed.
    pub failed: usize,
    /// Triangles of the outlined body primitives, over the baked files.
    pub triangles_in: usize,
    /// Hull triangles added.
    pub triangles_added: usize,
    /// Bytes read.
    pub bytes_in: u64,
    /// Bytes written.
    pub bytes_out: u64,
    /// Wall time of the whole batch, in milliseconds.
    pub ms: f64,
    /// Files baked at once.
    pub workers: usize,
    /// The peak heap of the process, in bytes, where the command line measured it.
    pub peak_heap_bytes: Option<u64>,
}

/// A batch's report.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Always [`SCHEMA`].
    pub schema: &'static str,
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The celhull version that ran the batch.
    pub celhull_version: &'static str,
    /// Totals.
    pub summary: Summary,
    /// One entry per input, in input order.
    pub files: Vec<FileReport>,
}

impl Report {
    /// A report over `files`, which took `ms` with `workers` files at once.
    pub fn new(files: Vec<FileReport>, ms: f64, workers: usize) -> Report {
        let mut summary = Summary {
            files: files.len(),
            ms,
            workers,
            ..Default::default()
        };
        for f in &files {
            match f.status {
                Status::Baked => summary.baked += 1,
                Status::UpToDate => summary.up_to_date += 1,
                Status::Failed => summary.failed += 1,
            }
            summary.triangles_in += f.triangles_in.unwrap_or(0);
            summary.triangles_added += f.triangles_added.unwrap_or(0);
            summary.bytes_in += f.bytes_in;
            summary.bytes_out += f.bytes_out;
        }
        Report {
            schema: SCHEMA,
            schema_version: SCHEMA_VERSION,
            celhull_version: env!("CARGO_PKG_VERSION"),
            summary,
            files,
        }
    }

    /// The files that failed.
    pub fn failures(&self) -> impl Iterator<Item = &FileReport> {
        self.files.iter().filter(|f| f.status == Status::Failed)
    }

    /// The report as pretty JSON.
    pub fn to_json(&self) -> String {
        let mut text = serde_json::to_string_pretty(self).unwrap_or_default();
        text.push('\n');
        text
    }

    /// The report as a Markdown table, with the totals under it.
    pub fn to_markdown(&self) -> String {
        let cell = |s: &str| s.replace('|', "\\|").replace(['\n', '\r'], " ");
        let num = |n: Option<usize>| n.map_or_else(|| "-".to_string(), |n| n.to_string());
        let ratio = |hull: Option<usize>, body: Option<usize>| match (hull, body) {
            (Some(h), Some(b)) if b > 0 => format!("{:.2}", h as f64 / b as f64),
            _ => "-".to_string(),
        };
        let mut out = String::from(
            "| input | output | status | meshes | hulls | triangles in | triangles added | hull / body | width | bytes in | bytes out | ms | warnings | error |\n\
             |---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---|\n",
        );
        for f in &self.files {
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1} | {} | {} |",
                cell(&f.input),
                cell(&f.output),
                f.status.as_str(),
                num(f.meshes),
                num(f.hulls),
                num(f.triangles_in),
                num(f.triangles_added),
                ratio(f.triangles_added, f.triangles_in),
                f.width
                    .map_or_else(|| "-".to_string(), |w| format!("{w:.6}")),
                f.bytes_in,
                f.bytes_out,
                f.ms,
                cell(&f.warnings.join("; ")),
                cell(f.error.as_deref().unwrap_or("")),
            );
        }
        let s = &self.summary;
        let _ = writeln!(
            out,
            "\n{} files: {} baked, {} up to date, {} failed; {} triangles in, {} added ({} hull / body); {:.0} ms with {} workers (celhull {}, report schema {} {}).",
            s.files,
            s.baked,
            s.up_to_date,
            s.failed,
            s.triangles_in,
            s.triangles_added,
            ratio(Some(s.triangles_added), Some(s.triangles_in)),
            s.ms,
            s.workers,
            self.celhull_version,
            self.schema,
            self.schema_version
        );
        out
    }
}
