//! The `celhull` command line: a thin layer over the library.

use celhull::{BakeOptions, ErrorKind, LoadOptions, OptionSet, SaveOptions, load};
use clap::{Args, CommandFactory, FromArgMatches, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[global_allocator]
static ALLOC: celhull::bench::CountingAlloc = celhull::bench::CountingAlloc;

const EXAMPLES: &str = "\
Examples:
  celhull bake model.glb -o model.outlined.glb
  celhull bake scene.gltf -o out/scene.gltf --width 0.01 --color '#1a1020'
  celhull bake character.glb -o c.glb --width-channel a --exclude-material 'Eye*'
  celhull bake model.obj -o model.glb --color auto
  celhull strip model.outlined.glb -o model.glb
  celhull inspect model.outlined.glb --json
  celhull bench --triangles 100000,1000000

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
    /// Add an outline hull to every triangle primitive (replacing earlier hulls).
    Bake(BakeArgs),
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

#[derive(Args)]
struct BakeArgs {
    /// Input .gltf, .glb or .obj.
    input: PathBuf,
    #[command(flatten)]
    output: Output,
    #[command(flatten)]
    options: OptionSet,
    /// Give no hull to materials whose name matches (repeatable; * and ? wildcards).
    #[arg(long, value_name = "GLOB")]
    exclude_material: Vec<String>,
    /// Give no hull to meshes whose name matches (repeatable).
    #[arg(long, value_name = "GLOB")]
    exclude_mesh: Vec<String>,
    /// Worker threads (default: all cores); the output is the same for any count.
    #[arg(long)]
    threads: Option<usize>,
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
    /// Triangle counts of the generated meshes, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [100_000usize, 1_000_000])]
    triangles: Vec<usize>,
    /// Timed runs per measurement (the median is reported).
    #[arg(long, default_value_t = 5)]
    runs: usize,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// The command line, with each bake setting's default (from `BakeOptions::default()`, the one
/// place defaults live) shown in `bake --help`.
fn command() -> clap::Command {
    Cli::command().mut_subcommand("bake", |mut bake| {
        for (id, default) in BakeOptions::defaults_for_help() {
            bake = bake.mut_arg(id, |arg| {
                let help = arg.get_help().map(|h| h.to_string()).unwrap_or_default();
                arg.help(format!("{help} [default: {default}]"))
            });
        }
        bake
    })
}

fn main() -> ExitCode {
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
    let result = match cli.command {
        Command::Bake(args) => bake(args, verbosity),
        Command::Strip(args) => strip(args, verbosity),
        Command::Inspect(args) => inspect(args),
        Command::Bench(args) => bench(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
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
    let container = celhull::load::sniff(input)?;
    if celhull::write::Format::for_output(&path, input, container).is_none() {
        return Err(Failure::Usage(format!(
            "{}: output must end in .glb, .vrm or .gltf",
            path.display()
        )));
    }
    let same = |a: &Path, b: &Path| matches!((a.canonicalize(), b.canonicalize()), (Ok(a), Ok(b)) if a == b);
    if !output.in_place && same(input, &path) {
        return Err(Failure::Usage(format!(
            "{}: the output is the input; pass --in-place to replace it",
            path.display()
        )));
    }
    Ok(path)
}

fn globs(patterns: &[String], flag: &str) -> Result<Vec<glob::Pattern>, Failure> {
    patterns
        .iter()
        .map(|p| glob::Pattern::new(p).map_err(|e| Failure::Usage(format!("{flag} {p:?}: {e}"))))
        .collect()
}

fn bake(args: BakeArgs, verbosity: u8) -> Result<(), Failure> {
    let out = output_path(&args.input, &args.output)?;
    if let Some(n) = args.threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| Failure::Usage(format!("--threads {n}: {e}")))?;
    }
    let options = BakeOptions {
        exclude_materials: globs(&args.exclude_material, "--exclude-material")?,
        exclude_meshes: globs(&args.exclude_mesh, "--exclude-mesh")?,
        ..BakeOptions::default().apply(&args.options)
    };
    options.check().map_err(Failure::Usage)?;
    let mut doc = load::load(
        &args.input,
        &LoadOptions {
            allow_external: args.output.allow_external,
        },
    )?;
    let report = celhull::bake(&mut doc, &options)?;
    doc.save(
        &out,
        &SaveOptions {
            in_place: args.output.in_place,
        },
    )?;
    if verbosity >= 2 {
        for note in &report.notes {
            eprintln!("note: {note}");
        }
        if !report.replaced.is_empty() {
            eprintln!(
                "note: replaced {} earlier hull primitives",
                report.replaced.primitives + report.replaced.meshes
            );
        }
    }
    if verbosity >= 1 {
        for warning in &report.warnings {
            eprintln!("warning: {}: {warning}", args.input.display());
        }
        eprintln!(
            "{} -> {}: {} hulls on {} meshes ({} triangles, {} vertices), width {:.6}",
            args.input.display(),
            out.display(),
            report.hulls,
            report.meshes,
            report.hull_triangles,
            report.hull_vertices,
            report.width
        );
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
    let summary = celhull::inspect::inspect(&doc)?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&summary).unwrap_or_default()
        );
    } else {
        print!("{}", celhull::inspect::to_text(&summary));
    }
    Ok(())
}

fn bench(args: BenchArgs) -> Result<(), Failure> {
    if args.runs == 0 || args.triangles.iter().any(|&t| t < 8) {
        return Err(Failure::Usage(
            "--runs must be at least 1 and --triangles at least 8".into(),
        ));
    }
    let rows = celhull::bench::run(&args.triangles, args.runs)?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&celhull::bench::to_json(&rows)).unwrap_or_default()
        );
    } else {
        print!("{}", celhull::bench::to_table(&rows));
    }
    Ok(())
}
