//! The `celhull` command line: a thin layer over the library.

use celhull::asset::{load, read};
use celhull::frontend::batch::console::{Console, Verbosity};
use celhull::frontend::batch::{self, Freshness, Job, Settings};
use celhull::settings::config::{self, Config};
use celhull::{BakeOptions, ErrorKind, LoadOptions, OptionSet, SaveOptions};
use clap::{Args, CommandFactory, FromArgMatches, Parser, Subcommand, ValueEnum};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[global_allocator]
static ALLOC: celhull::frontend::bench::CountingAlloc = celhull::frontend::bench::CountingAlloc;

const EXAMPLES: &str = "\
Examples:
  celhull bake model.glb -o model.outlined.glb
  celhull bake scene.gltf -o out/scene.gltf --width 0.01 --color '#1a1020'
  celhull bake character.glb -o c.glb --width-channel a --exclude-material 'Eye*'
  celhull bake model.obj -o model.glb --color auto
  celhull bake assets/ 'props/**/*.gltf' --out-dir build/ --suffix .outlined --report r.json
  celhull check assets/ --out-dir build/        # exit 1 when an output is missing or stale
  celhull bake assets/ --out-dir build/ --dry-run -v   # the options per mesh and material
  celhull strip model.outlined.glb -o model.glb
  celhull inspect model.outlined.glb --json
  celhull bench --triangles 100000,1000000
  celhull bench assets/ --simplify-hull 0.25
  celhull bench --cutout 2048

Exit status: 0 ok, 1 bad input (or the output could not be written), 2 usage error.";

/// Bake inverted-hull cel outlines into glTF, GLB and OBJ assets, losslessly.
#[derive(Parser)]
#[command(name = "celhull", version, about, after_help = EXAMPLES)]
struct Cli {
    /// Print nothing but errors.
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    quiet: bool,
    /// Say what was skipped and why.
    #[arg(short, long, global = true)]
    verbose: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Add an outline hull to every triangle primitive (replacing earlier hulls), for one file or
    /// many (files, folders, globs), with a celhull.toml's options.
    Bake(BakeArgs),
    /// Exit 0 when every output of the same `bake` call exists and is current, 1 listing the
    /// missing and stale ones (a CI gate).
    Check(CheckArgs),
    /// Remove everything celhull added.
    Strip(StripArgs),
    /// Show meshes, primitives, triangles, materials, hulls and width.
    Inspect(InspectArgs),
    /// Measure bake time and memory on generated meshes against a plain load + save.
    Bench(BenchArgs),
}

#[derive(Args)]
struct Output {
    /// Output file (.glb, or .gltf with its .bin and images beside it).
    #[arg(short, long, required_unless_present = "in_place")]
    output: Option<PathBuf>,
    /// Replace the input file itself (atomically).
    #[arg(long, conflicts_with = "output")]
    in_place: bool,
    /// Allow buffer and image URIs outside the input's folder (absolute paths, `..`).
    #[arg(long)]
    allow_external: bool,
}

/// What `bake` and `check` take: the inputs, where their outputs go, and the options.
#[derive(Args)]
struct Targets {
    /// Inputs: .gltf, .glb, .obj or .vrm files, folders (read recursively) and globs (expanded
    /// by celhull: quote them).
    #[arg(required = true, value_name = "INPUT")]
    inputs: Vec<String>,
    /// Output file (.glb, or .gltf with its .bin and images beside it), for a single input.
    #[arg(short, long, conflicts_with_all = ["in_place", "out_dir"])]
    output: Option<PathBuf>,
    /// Write the outputs under DIR, mirroring the input tree (a folder's or a glob's files keep
    /// their paths below it).
    #[arg(long, value_name = "DIR", conflicts_with = "in_place")]
    out_dir: Option<PathBuf>,
    /// With --out-dir: insert S before each output's extension (e.g. `.outlined`).
    #[arg(long, value_name = "S", requires = "out_dir", default_value = "")]
    suffix: String,
    /// Replace each input itself (atomically; never skipped as up to date).
    #[arg(long)]
    in_place: bool,
    /// Allow buffer and image URIs outside the input's folder (absolute paths, `..`).
    #[arg(long)]
    allow_external: bool,
    /// Options from this config file [default: celhull.toml in the working folder or a parent].
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Read no config file.
    #[arg(long, conflicts_with = "config")]
    no_config: bool,
    #[command(flatten)]
    options: OptionSet,
    /// Give no hull to materials whose name matches (repeatable; * and ? wildcards).
    #[arg(long, value_name = "GLOB")]
    exclude_material: Vec<String>,
    /// Give no hull to meshes whose name matches (repeatable).
    #[arg(long, value_name = "GLOB")]
    exclude_mesh: Vec<String>,
    /// Worker threads, and files baked at once (default: all cores); the outputs are the same
    /// for any count.
    #[arg(long)]
    threads: Option<usize>,
}

#[derive(Args)]
struct BakeArgs {
    #[command(flatten)]
    targets: Targets,
    /// Bake even the outputs that are up to date.
    #[arg(long)]
    force: bool,
    /// Bake nothing: say what would be baked (with -v, the options of every mesh and material
    /// and what set each).
    #[arg(long)]
    dry_run: bool,
    /// Write a report of the batch to FILE.
    #[arg(long, value_name = "FILE")]
    report: Option<PathBuf>,
    /// The report's format.
    #[arg(long, value_enum, default_value_t = ReportFormat::Json, requires = "report")]
    report_format: ReportFormat,
}

#[derive(Args)]
struct CheckArgs {
    #[command(flatten)]
    targets: Targets,
}

/// Formats of `--report`.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ReportFormat {
    /// JSON (schema in the README).
    Json,
    /// A Markdown table.
    Md,
}

#[derive(Args)]
struct StripArgs {
    /// Input .gltf or .glb.
    input: PathBuf,
    #[command(flatten)]
    output: Output,
}

#[derive(Args)]
struct InspectArgs {
    /// Input .gltf, .glb or .obj.
    input: PathBuf,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Allow buffer and image URIs outside the input's folder.
    #[arg(long)]
    allow_external: bool,
}

#[derive(Args)]
struct BenchArgs {
    /// Bench the models under this folder instead, each against its I/O floor (a Markdown
    /// table: time, peak heap, hull/body triangles, bytes in and out).
    #[arg(conflicts_with_all = ["batch", "triangles", "json"])]
    dir: Option<PathBuf>,
    /// Triangle counts of the generated meshes, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [100_000usize, 1_000_000])]
    triangles: Vec<usize>,
    /// Timed runs per measurement (the median is reported).
    #[arg(long, default_value_t = 5)]
    runs: usize,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Measure a build pipeline instead: a batch call, a shell loop of single bakes and a
    /// no-change batch over generated GLBs in nested folders.
    #[arg(long)]
    batch: bool,
    /// With --batch: how many files.
    #[arg(long, default_value_t = 1000, requires = "batch")]
    files: usize,
    /// With --batch: triangles per file (about).
    #[arg(long, default_value_t = 10_000, requires = "batch")]
    file_triangles: usize,
    /// With --batch: files baked at once (default: all cores).
    #[arg(long, requires = "batch")]
    threads: Option<usize>,
    /// Also time bakes with this --simplify-hull error, in the same rounds (a row of its own).
    #[arg(long, value_name = "E", conflicts_with = "batch")]
    simplify_hull: Option<f32>,
    /// Bench a generated MASK quad with a SIZE x SIZE cut-out texture instead: whole bakes
    /// against the same bakes with --alpha-cutout ignore.
    #[arg(long, value_name = "SIZE", conflicts_with_all = ["dir", "batch", "simplify_hull"])]
    cutout: Option<u32>,
}

/// The command line, with each bake setting's default (from `BakeOptions::default()`, the one
/// place defaults live) shown in `bake --help`.
fn command() -> clap::Command {
    let with_defaults = |mut sub: clap::Command| {
        for (id, default) in BakeOptions::defaults_for_help() {
            sub = sub.mut_arg(id, |arg| {
                let help = arg.get_help().map(|h| h.to_string()).unwrap_or_default();
                arg.help(format!("{help} [default: {default}]"))
            });
        }
        sub
    };
    Cli::command()
        .mut_subcommand("bake", with_defaults)
        .mut_subcommand("check", with_defaults)
}

fn main() -> ExitCode {
    celhull::frontend::bench::return_large_frees();
    let cli = match Cli::from_arg_matches(&command().get_matches()) {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    let verbosity = if cli.quiet {
        0
    } else if cli.verbose {
        2
    } else {
        1
    };
    let level = match verbosity {
        0 => Verbosity::Quiet,
        1 => Verbosity::Normal,
        _ => Verbosity::Verbose,
    };
    let result = match cli.command {
        Command::Bake(args) => bake(args, level),
        Command::Check(args) => check(args, level),
        Command::Strip(args) => strip(args, verbosity),
        Command::Inspect(args) => inspect(args),
        Command::Bench(args) => bench(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Reported) => ExitCode::from(1),
        Err(Failure::Input(message)) => {
            eprintln!("celhull: error: {message}");
            ExitCode::from(1)
        }
        Err(Failure::Usage(message)) => {
            eprintln!("celhull: error: {message}");
            ExitCode::from(2)
        }
        Err(Failure::Run(e)) => {
            eprintln!("celhull: error: {e}");
            ExitCode::from(match e.kind {
                ErrorKind::BadInput | ErrorKind::Output => 1,
            })
        }
    }
}

enum Failure {
    Usage(String),
    Run(celhull::Error),
    /// An input that names nothing to bake (exit 1).
    Input(String),
    /// Some files failed; they were listed.
    Reported,
}

impl From<celhull::Error> for Failure {
    fn from(e: celhull::Error) -> Self {
        Failure::Run(e)
    }
}

/// The output path, checked for a supported extension before any work is done.
fn output_path(input: &Path, output: &Output) -> Result<PathBuf, Failure> {
    let path = if output.in_place {
        input.to_path_buf()
    } else {
        output.output.clone().unwrap_or_default()
    };
    let container = load::sniff(input)?;
    if celhull::asset::write::Format::for_output(&path, input, container).is_none() {
        return Err(Failure::Usage(format!(
            "{}: output must end in .glb, .vrm or .gltf",
            path.display()
        )));
    }
    if !output.in_place && batch::same_file(input, &path) {
        return Err(Failure::Usage(format!(
            "{}: the output is the input; pass --in-place to replace it",
            path.display()
        )));
    }
    Ok(path)
}

/// The jobs of a `bake` or `check` call: inputs expanded, outputs named, options for each file
/// (the config's layers for it, then the command line).
fn jobs(t: &Targets) -> Result<(Vec<Job>, Settings), Failure> {
    if let Some(n) = t.threads {
        if n == 0 {
            return Err(Failure::Usage("--threads 0: give at least 1".into()));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| Failure::Usage(format!("--threads {n}: {e}")))?;
    }
    let config_path = match (&t.config, t.no_config) {
        (Some(path), _) => Some(path.clone()),
        (None, true) => None,
        (None, false) => Config::find(Path::new("")),
    };
    let config = config_path
        .map(|p| Config::load(&p))
        .transpose()
        .map_err(|e| Failure::Usage(e.to_string()))?;
    // The command line's settings are checked once, before any file is read.
    let base = config::command_line_base(&t.options, &t.exclude_material, &t.exclude_mesh)
        .map_err(Failure::Usage)?;
    let found = batch::expand(&t.inputs, t.out_dir.as_deref()).map_err(Failure::Input)?;
    let single = found.len() == 1 && t.inputs.len() == 1;
    let mut jobs = Vec::new();
    for f in &found {
        let output = output_of(t, f, single)?;
        let options = config::options_for(config.as_ref(), &f.path, &base, &t.options);
        jobs.push(Job {
            input: f.path.clone(),
            output,
            options,
        });
    }
    check_distinct_outputs(&jobs)?;
    let settings = Settings {
        load: LoadOptions {
            allow_external: t.allow_external,
        },
        in_place: t.in_place,
        force: false,
        workers: t.threads.unwrap_or(0),
    };
    Ok((jobs, settings))
}

/// The output of found input `f` (`single`: the call names one file), checked: a format
/// celhull writes, and not the input itself unless in place.
fn output_of(t: &Targets, f: &batch::Found, single: bool) -> Result<PathBuf, Failure> {
    let output = if t.in_place {
        f.path.clone()
    } else if let Some(dir) = &t.out_dir {
        batch::output_path(f, dir, &t.suffix)
    } else if let Some(o) = &t.output {
        if !single {
            return Err(Failure::Usage(
                "-o takes a single input; use --out-dir DIR for many".into(),
            ));
        }
        o.clone()
    } else {
        return Err(Failure::Usage(
            "give -o FILE (one input), --out-dir DIR or --in-place".into(),
        ));
    };
    // The input's container decides what another extension means (a missing or
    // unreadable input fails when it is baked, with the reason).
    let plain = matches!(read::extension(&output).as_str(), "glb" | "gltf" | "vrm");
    if !plain
        && let Ok(container) = load::sniff(&f.path)
        && celhull::asset::write::Format::for_output(&output, &f.path, container).is_none()
    {
        return Err(Failure::Usage(format!(
            "{}: output must end in .glb, .vrm or .gltf",
            output.display()
        )));
    }
    if !t.in_place && batch::same_file(&f.path, &output) {
        return Err(Failure::Usage(format!(
            "{}: the output is the input; pass --in-place to replace it{}",
            output.display(),
            if t.out_dir.is_some() {
                ", or give another --out-dir or a --suffix"
            } else {
                ""
            }
        )));
    }
    Ok(output)
}

/// Refuse jobs of which two would write the same output.
fn check_distinct_outputs(jobs: &[Job]) -> Result<(), Failure> {
    let mut outputs = std::collections::BTreeMap::new();
    for j in jobs {
        if let Some(other) = outputs.insert(j.output.clone(), j.input.clone()) {
            return Err(Failure::Usage(format!(
                "{} and {} would both write {}",
                other.display(),
                j.input.display(),
                j.output.display()
            )));
        }
    }
    Ok(())
}

fn bake(args: BakeArgs, verbosity: Verbosity) -> Result<(), Failure> {
    let (jobs, mut settings) = jobs(&args.targets)?;
    settings.force = args.force;
    if args.dry_run {
        return dry_run(&jobs, &settings, verbosity);
    }
    let console = Console::new(jobs.len(), verbosity, std::io::stderr().is_terminal());
    let mut report = batch::run(&jobs, &settings, &console);
    report.summary.peak_heap_bytes = Some(celhull::frontend::bench::peak_heap() as u64);
    console.finish(&report);
    if let Some(path) = &args.report {
        let text = match args.report_format {
            ReportFormat::Json => report.to_json(),
            ReportFormat::Md => report.to_markdown(),
        };
        celhull::asset::write::atomic_write(path, text.as_bytes())?;
    }
    if report.summary.failed > 0 {
        return Err(Failure::Reported);
    }
    Ok(())
}

/// `--dry-run`: what each job would do, and with -v the options of every mesh and material.
fn dry_run(jobs: &[Job], settings: &Settings, verbosity: Verbosity) -> Result<(), Failure> {
    let mut failed = 0;
    for job in jobs {
        let fresh = batch::cache_key(&job.input, &job.options, &settings.load)
            .map(|key| batch::freshness(&job.output, &key));
        let what = match &fresh {
            Err(e) => {
                failed += 1;
                eprintln!("celhull: error: {e}");
                continue;
            }
            Ok(Freshness::Current) if !settings.force && !settings.in_place => {
                "up to date".to_string()
            }
            Ok(Freshness::Current) => "would bake (forced)".to_string(),
            Ok(Freshness::Missing(why) | Freshness::Stale(why)) => format!("would bake ({why})"),
        };
        println!(
            "{} -> {}: {what}",
            job.input.display(),
            job.output.display()
        );
        if verbosity < Verbosity::Verbose {
            continue;
        }
        let doc = match load::load(&job.input, &settings.load) {
            Ok(d) => d,
            Err(e) => {
                failed += 1;
                eprintln!("celhull: error: {e}");
                continue;
            }
        };
        let typed = match doc.typed() {
            Ok(t) => t,
            Err(e) => {
                failed += 1;
                eprintln!("celhull: error: {e}");
                continue;
            }
        };
        print!(
            "{}",
            celhull::settings::explain::explain_file(&job.options, &typed)
        );
    }
    if failed > 0 {
        return Err(Failure::Reported);
    }
    Ok(())
}

/// `celhull check`: every output present and current, or a list of what is not.
fn check(args: CheckArgs, verbosity: Verbosity) -> Result<(), Failure> {
    if args.targets.in_place {
        return Err(Failure::Usage(
            "check compares outputs with their inputs; with --in-place they are the same files"
                .into(),
        ));
    }
    let (jobs, settings) = jobs(&args.targets)?;
    let answers = batch::check(&jobs, &settings);
    let mut bad = 0;
    for (job, answer) in jobs.iter().zip(&answers) {
        let out = job.output.display();
        match answer {
            Ok(Freshness::Current) => {
                if verbosity >= Verbosity::Verbose {
                    println!("current: {out}");
                }
            }
            Ok(Freshness::Missing(why)) => {
                bad += 1;
                println!("missing: {out} ({why})");
            }
            Ok(Freshness::Stale(why)) => {
                bad += 1;
                println!("stale: {out} ({why})");
            }
            Err(e) => {
                bad += 1;
                println!("failed: {out} ({e})");
            }
        }
    }
    if verbosity >= Verbosity::Normal {
        if bad == 0 {
            eprintln!("celhull: {} outputs current", jobs.len());
        } else {
            eprintln!(
                "celhull: {bad} of {} outputs missing, stale or failed",
                jobs.len()
            );
        }
    }
    if bad > 0 {
        return Err(Failure::Reported);
    }
    Ok(())
}

fn strip(args: StripArgs, verbosity: u8) -> Result<(), Failure> {
    let out = output_path(&args.input, &args.output)?;
    let mut doc = load::load(
        &args.input,
        &LoadOptions {
            allow_external: args.output.allow_external,
        },
    )?;
    let report = celhull::strip(&mut doc)?;
    doc.save(
        &out,
        &SaveOptions {
            in_place: args.output.in_place,
        },
    )?;
    if verbosity >= 1 {
        eprintln!(
            "{} -> {}: removed {} hull primitives, {} hull meshes, {} outline materials, {} bytes",
            args.input.display(),
            out.display(),
            report.primitives,
            report.meshes,
            report.materials,
            report.bytes
        );
    }
    Ok(())
}

fn inspect(args: InspectArgs) -> Result<(), Failure> {
    let doc = load::load(
        &args.input,
        &LoadOptions {
            allow_external: args.allow_external,
        },
    )?;
    let summary = celhull::frontend::inspect::inspect(&doc)?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&summary).unwrap_or_default()
        );
    } else {
        print!("{}", celhull::frontend::inspect::to_text(&summary));
    }
    Ok(())
}

fn bench(args: BenchArgs) -> Result<(), Failure> {
    use celhull::frontend::bench;
    let exe = || {
        std::env::current_exe()
            .map_err(|e| Failure::Usage(format!("cannot find the celhull binary: {e}")))
    };
    if args.batch {
        if args.files == 0 || args.file_triangles < 8 {
            return Err(Failure::Usage(
                "--files must be at least 1 and --file-triangles at least 8".into(),
            ));
        }
        let result = bench::batch::run(&exe()?, args.files, args.file_triangles, args.threads)?;
        print!("{}", bench::batch::to_table(&result));
        return Ok(());
    }
    if let Some(size) = args.cutout {
        if !(1..=8192).contains(&size) || args.runs == 0 {
            return Err(Failure::Usage(
                "--cutout must be 1 to 8192 and --runs at least 1".into(),
            ));
        }
        print!(
            "{}",
            bench::cutout::to_table(&bench::cutout::run(&exe()?, size, args.runs)?)
        );
        return Ok(());
    }
    if args.runs == 0 || args.triangles.iter().any(|&t| t < 8) {
        return Err(Failure::Usage(
            "--runs must be at least 1 and --triangles at least 8".into(),
        ));
    }
    if let Some(e) = args.simplify_hull {
        let options = BakeOptions {
            simplify_hull: e,
            ..BakeOptions::default()
        };
        options.check().map_err(Failure::Usage)?;
    }
    if let Some(dir) = &args.dir {
        let rows = bench::files::run(dir, args.runs, args.simplify_hull)?;
        print!("{}", bench::files::to_table(&rows));
        return Ok(());
    }
    let rows = bench::run(&args.triangles, args.runs, args.simplify_hull)?;
    if args.json {
        let json = serde_json::to_string_pretty(&bench::to_json(&rows)).unwrap_or_default();
        println!("{json}");
    } else {
        print!("{}", bench::to_table(&rows));
    }
    Ok(())
}
