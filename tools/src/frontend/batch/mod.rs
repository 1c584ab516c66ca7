//! Batches: many files, one set of options per file (from code, or from a `celhull.toml` with
//! [`config::options_for`](crate::settings::config::options_for)), baked in parallel, each skipped when
//! its output is current, with a [`Report`] returned.
//!
//! Each output is a pure function of its input's bytes (and the files it refers to) and its
//! options, and is byte-identical to a single-file bake of the same file with the same
//! options, whatever the order of the files or the number of workers.
//!
//! Parallelism: a fixed set of worker threads take the next file from a shared counter, so at
//! most one file per worker is in memory; inside a file the meshes are built on rayon's pool as
//! in a single bake. (Files on rayon's pool would be simpler, but a worker waiting for its
//! meshes steals other files' jobs and starts a second file, so memory would not be bounded.)

mod cache;
pub mod console;
mod inputs;
mod report;

pub use cache::{
    Freshness, Key, KeyHasher, cache_key, cache_key_of_bytes, could_be_current, freshness,
    output_record, referenced_files,
};
pub use inputs::{Found, MODEL_EXTENSIONS, expand, is_model, output_path, same_file};
pub use report::{FileReport, Report, SCHEMA, SCHEMA_VERSION, Status, Summary};

use crate::asset::read::LoadOptions;
use crate::asset::write::SaveOptions;
use crate::asset::{document, load, write};
use crate::error::{Error, Result};
use crate::settings::options::BakeOptions;
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// One file to bake: where it is read, where it goes, and with what.
#[derive(Debug, Clone)]
pub struct Job {
    /// The input (.gltf, .glb, .obj, .vrm).
    pub input: PathBuf,
    /// The output (.glb or .gltf).
    pub output: PathBuf,
    /// Its options (with the config's layers for this file, if any).
    pub options: BakeOptions,
}

/// How a batch runs.
#[derive(Debug, Clone, Default)]
pub struct Settings {
    /// How inputs are read.
    pub load: LoadOptions,
    /// Outputs replace their inputs (no up-to-date skipping then: the input is the output).
    pub in_place: bool,
    /// Bake even when the output is current.
    pub force: bool,
    /// Files baked at once (0: one per core).
    pub workers: usize,
}

impl Settings {
    /// The number of workers for `files` files.
    pub fn workers_for(&self, files: usize) -> usize {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let wanted = if self.workers == 0 {
            cores
        } else {
            self.workers
        };
        wanted.clamp(1, files.max(1))
    }
}

/// Told about each file as a batch goes (from the worker threads).
pub trait Progress: Sync {
    /// A worker starts on `job`.
    fn started(&self, _job: &Job) {}
    /// A file is done (its report's `notes` are handed over here only: the batch's report
    /// does not keep them).
    fn finished(&self, _job: &Job, _report: &FileReport) {}
}

/// A [`Progress`] that shows nothing.
pub struct Quiet;

impl Progress for Quiet {}

/// The jobs of a batch into `out_dir`: `inputs` (files, folders, globs) expanded, each output
/// at the input's path below its folder or glob with `suffix` before the extension, and each
/// file's options: `base`, the `config`'s layers for it, then `command_line`. Errors: inputs
/// that name no model, and outputs that would overwrite an input or each other.
pub fn jobs(
    inputs: &[String],
    out_dir: &std::path::Path,
    suffix: &str,
    config: Option<&crate::settings::config::Config>,
    base: &BakeOptions,
    command_line: &crate::settings::options::OptionSet,
) -> std::result::Result<Vec<Job>, String> {
    let found = expand(inputs, Some(out_dir))?;
    let mut outputs = std::collections::BTreeMap::new();
    let mut jobs = Vec::new();
    for f in found {
        let output = output_path(&f, out_dir, suffix);
        if same_file(&f.path, &output) {
            return Err(format!(
                "{}: the output is the input; give another folder or a suffix",
                output.display()
            ));
        }
        if let Some(other) = outputs.insert(output.clone(), f.path.clone()) {
            return Err(format!(
                "{} and {} would both write {}",
                other.display(),
                f.path.display(),
                output.display()
            ));
        }
        let options = crate::settings::config::options_for(config, &f.path, base, command_line);
        jobs.push(Job {
            input: f.path,
            output,
            options,
        });
    }
    Ok(jobs)
}

/// Threads that sync and rename finished files into place. Syncing is waiting for the disk, and
/// concurrent syncs share the file system's journal commits (16 at once cost about what one
/// does), so the workers hand it off and go on with the next file.
const COMMITTERS: usize = 16;

/// Bake one file: skip it when its output is current (unless forced or in place), else load,
/// bake, record the cache key and save atomically. Never panics on bad input; a failure is in
/// the report.
pub fn bake_file(job: &Job, settings: &Settings) -> FileReport {
    let start = Instant::now();
    let (mut report, staged) = prepare(job, settings);
    if let Some(staged) = staged {
        commit(&mut report, staged);
    }
    report.ms = start.elapsed().as_secs_f64() * 1e3;
    report
}

/// Everything of [`bake_file`] but the sync and rename of its outputs.
fn prepare(job: &Job, settings: &Settings) -> (FileReport, Option<write::Staged>) {
    let mut report = FileReport::new(&job.input, &job.output);
    match bake_into(job, settings, &mut report) {
        Ok(staged) => (report, staged),
        Err(e) => {
            report.status = Status::Failed;
            report.error = Some(e.to_string());
            (report, None)
        }
    }
}

fn commit(report: &mut FileReport, staged: write::Staged) {
    let bytes = staged.bytes();
    match staged.commit() {
        Ok(_) => {
            report.status = Status::Baked;
            report.bytes_out = bytes;
        }
        Err(e) => {
            report.status = Status::Failed;
            report.error = Some(e.to_string());
        }
    }
}

fn bake_into(
    job: &Job,
    settings: &Settings,
    report: &mut FileReport,
) -> Result<Option<write::Staged>> {
    job.options
        .check()
        .map_err(|e| Error::input(&job.input, e))?;
    let (mut doc, key) = match load_unless_current(job, settings, report)? {
        Some(loaded) => loaded,
        None => return Ok(None),
    };
    bake_stamped(&mut doc, &job.options, &key, report)?;
    let staged = write::stage(
        &doc,
        &job.output,
        &SaveOptions {
            in_place: settings.in_place,
        },
    )?;
    Ok(Some(staged))
}

/// Bake `doc`, record `key` in it, and fill in what `report` says of a bake.
fn bake_stamped(
    doc: &mut document::Document,
    options: &BakeOptions,
    key: &Key,
    report: &mut FileReport,
) -> Result<()> {
    let baked = crate::bake::bake(doc, options)?;
    document::stamp(&mut doc.json, &key.cache_key, &key.options_digest);
    report.meshes = Some(baked.meshes);
    report.hulls = Some(baked.hulls);
    report.triangles_in = Some(baked.triangles);
    report.triangles_added = Some(baked.hull_triangles);
    report.vertices_added = Some(baked.hull_vertices);
    report.width = Some(f64::from(baked.width));
    report.warnings = baked.warnings;
    report.notes = baked.notes;
    if !baked.replaced.is_empty() {
        report.notes.push(format!(
            "replaced {} earlier hull primitives",
            baked.replaced.primitives + baked.replaced.meshes
        ));
    }
    Ok(())
}

/// Bake a model held in memory (glTF JSON, GLB, or OBJ when `name` ends in `.obj`) to GLB
/// bytes: the bytes [`bake_file`] writes for the file `name` holding `data` into a `.glb`
/// (the same cache key recorded), and its report (`output` empty, `bytes_out` the GLB's).
/// `name` anchors relative URIs and names the model in errors.
pub fn bake_bytes(
    data: &[u8],
    name: &std::path::Path,
    options: &BakeOptions,
    load: &LoadOptions,
) -> Result<(Vec<u8>, FileReport)> {
    let start = Instant::now();
    options.check().map_err(|e| Error::input(name, e))?;
    let key = cache_key_of_bytes(data, name, options, load);
    let mut report = FileReport::new(name, std::path::Path::new(""));
    report.bytes_in = key.bytes_in;
    report.options_digest = Some(key.options_digest.clone());
    report.cache_key = Some(key.cache_key.clone());
    let mut doc = load::from_bytes(data.to_vec(), name, load)?;
    bake_stamped(&mut doc, options, &key, &mut report)?;
    let glb = write::to_glb(&doc)?;
    report.status = Status::Baked;
    report.bytes_out = glb.len() as u64;
    report.ms = start.elapsed().as_secs_f64() * 1e3;
    Ok((glb, report))
}

/// The input loaded with its cache key, or `None` when the output is current (unless forced or
/// in place: then it is always loaded). The key's fields go into `report`.
///
/// An output that could be current (its bake record has this celhull's version and these
/// options) is checked first, which takes a read and a hash of the input; any other is stale
/// whatever the input holds, so the input is hashed as the load reads it, in one read.
fn load_unless_current(
    job: &Job,
    settings: &Settings,
    report: &mut FileReport,
) -> Result<Option<(document::Document, Key)>> {
    let check = !settings.force && !settings.in_place;
    if check && could_be_current(&job.output, &job.options.digest()) {
        let key = cache_key(&job.input, &job.options, &settings.load)?;
        keyed(report, &key);
        if freshness(&job.output, &key) == Freshness::Current {
            report.status = Status::UpToDate;
            report.width = output_record(&job.output).map(|(r, _)| r.width);
            return Ok(None);
        }
        let doc = load::load(&job.input, &settings.load)?;
        return Ok(Some((doc, key)));
    }
    let mut hashing = KeyHasher::new(&job.options);
    let loaded = load::load_observed(&job.input, &settings.load, &mut hashing);
    // A file that was read whole but does not load still gets its key in the report.
    let key = hashing
        .complete()
        .then(|| hashing.finish(&job.input, &settings.load));
    if let Some(key) = &key {
        keyed(report, key);
    }
    let doc = loaded?;
    let key = key.ok_or_else(|| Error::input(&job.input, "the file changed while it was read"))?;
    Ok(Some((doc, key)))
}

/// Put what `key` says about the input into its report.
fn keyed(report: &mut FileReport, key: &Key) {
    report.bytes_in = key.bytes_in;
    report.options_digest = Some(key.options_digest.clone());
    report.cache_key = Some(key.cache_key.clone());
}

/// Bake every job, `settings.workers` at a time, and report on each (in job order). A failed
/// file never stops the others.
pub fn run(jobs: &[Job], settings: &Settings, progress: &dyn Progress) -> Report {
    let start = Instant::now();
    let workers = settings.workers_for(jobs.len());
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<FileReport>>> = jobs.iter().map(|_| Mutex::new(None)).collect();
    let finish = |i: usize, mut report: FileReport, began: Instant| {
        report.ms = began.elapsed().as_secs_f64() * 1e3;
        progress.finished(&jobs[i], &report);
        // The notes are for `progress` (-v); kept for every file they would grow the batch's
        // memory with the number of files.
        report.notes = Vec::new();
        if let Ok(mut slot) = slots[i].lock() {
            *slot = Some(report);
        }
    };
    // Staged files waiting for a committer: a few per committer, so that a slow disk holds
    // the workers back instead of piling up open files.
    let (send, receive) =
        std::sync::mpsc::sync_channel::<(usize, FileReport, write::Staged, Instant)>(
            COMMITTERS * 2,
        );
    let receive = Mutex::new(receive);
    std::thread::scope(|scope| {
        for _ in 0..COMMITTERS.min(jobs.len()) {
            scope.spawn(|| {
                loop {
                    let next = receive.lock().ok().and_then(|r| r.recv().ok());
                    let Some((i, mut report, staged, began)) = next else {
                        break;
                    };
                    commit(&mut report, staged);
                    finish(i, report, began);
                }
            });
        }
        let workers: Vec<_> = (0..workers)
            .map(|_| {
                let send = send.clone();
                let (next, finish) = (&next, &finish);
                scope.spawn(move || {
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(job) = jobs.get(i) else { break };
                        progress.started(job);
                        let began = Instant::now();
                        match prepare_guarded(job, settings) {
                            (report, Some(staged)) => {
                                if let Err(back) = send.send((i, report, staged, began)) {
                                    let (i, mut report, staged, began) = back.0;
                                    commit(&mut report, staged);
                                    finish(i, report, began);
                                }
                            }
                            (report, None) => finish(i, report, began),
                        }
                    }
                })
            })
            .collect();
        drop(send);
        for w in workers {
            let _ = w.join();
        }
    });
    let files = collect_reports(slots, jobs);
    Report::new(files, start.elapsed().as_secs_f64() * 1e3, workers)
}

/// [`prepare`], with a panic turned into a failed file's report.
fn prepare_guarded(job: &Job, settings: &Settings) -> (FileReport, Option<write::Staged>) {
    // A panic is a bug of ours, but it must not take the other files down.
    std::panic::catch_unwind(|| prepare(job, settings)).unwrap_or_else(|_| {
        let mut r = FileReport::new(&job.input, &job.output);
        r.error = Some(format!(
            "{}: internal error (a bug in celhull; please report it)",
            job.input.display()
        ));
        (r, None)
    })
}

/// The reports in job order; a job whose slot stayed empty is reported as not baked.
fn collect_reports(slots: Vec<Mutex<Option<FileReport>>>, jobs: &[Job]) -> Vec<FileReport> {
    slots
        .into_iter()
        .zip(jobs)
        .map(|(slot, job)| {
            slot.into_inner().ok().flatten().unwrap_or_else(|| {
                let mut r = FileReport::new(&job.input, &job.output);
                r.error = Some(format!("{}: not baked", job.input.display()));
                r
            })
        })
        .collect()
}

/// Whether each job's output is current, without baking anything (`celhull check`). Jobs are
/// checked on `settings.workers` threads; the answers are in job order.
pub fn check(jobs: &[Job], settings: &Settings) -> Vec<Result<Freshness>> {
    let workers = settings.workers_for(jobs.len());
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<Result<Freshness>>>> =
        jobs.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(job) = jobs.get(i) else { break };
                    let answer = job
                        .options
                        .check()
                        .map_err(|e| Error::input(&job.input, e))
                        .and_then(|()| cache_key(&job.input, &job.options, &settings.load))
                        .map(|key| freshness(&job.output, &key));
                    if let Ok(mut slot) = slots[i].lock() {
                        *slot = Some(answer);
                    }
                }
            });
        }
    });
    slots
        .into_iter()
        .zip(jobs)
        .map(|(slot, job)| {
            slot.into_inner()
                .ok()
                .flatten()
                .unwrap_or_else(|| Err(Error::input(&job.input, "not checked")))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_bake_like_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("robot.glb");
        let glb = crate::frontend::samples::robot_document().to_glb().unwrap();
        std::fs::write(&input, &glb).unwrap();
        let options = BakeOptions::default();
        let job = Job {
            input: input.clone(),
            output: dir.path().join("out/robot.glb"),
            options: options.clone(),
        };
        let file = bake_file(&job, &Settings::default());
        assert_eq!(file.status, Status::Baked, "{:?}", file.error);
        let (bytes, report) = bake_bytes(&glb, &input, &options, &LoadOptions::default()).unwrap();
        assert_eq!(bytes, std::fs::read(&job.output).unwrap());
        assert_eq!(report.cache_key, file.cache_key);
        assert_eq!(report.hulls, file.hulls);
        let bad = bake_bytes(b"glTF\x02", &input, &options, &LoadOptions::default());
        assert!(
            bad.unwrap_err()
                .to_string()
                .starts_with(&input.display().to_string())
        );
    }

    #[test]
    fn file_reports_read_back_from_json() {
        let mut file =
            FileReport::new(std::path::Path::new("a.glb"), std::path::Path::new("b.glb"));
        file.status = Status::UpToDate;
        file.bytes_in = 7;
        let text = serde_json::to_string(&file).unwrap();
        let back: FileReport = serde_json::from_str(&text).unwrap();
        assert_eq!(serde_json::to_string(&back).unwrap(), text);
        let merged = Report::new(vec![back], 1.0, 2);
        assert_eq!((merged.summary.up_to_date, merged.summary.bytes_in), (1, 7));
    }
}
