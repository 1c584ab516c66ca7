//! The `celhull` command line: a thin layer over the library.

use celhull::bake::{BakeOptions, HullAs, OutlineColor, Width};
use celhull::directions::Weighting;
use celhull::{ErrorKind, LoadOptions, SaveOptions, load};
use clap::{Args, Parser, Subcommand, ValueEnum};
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
    /// Outline width in scene units (metres), in world space.
    #[arg(long, conflicts_with = "width_frac")]
    width: Option<f32>,
    /// Outline width as a fraction of the scene's bounding-box diagonal [default: 0.005].
    #[arg(long)]
    width_frac: Option<f32>,
    /// Scale the width per vertex by this COLOR_0 channel (0 = no outline there).
    #[arg(long, value_enum)]
    width_channel: Option<Channel>,
    /// Outline colour: #RRGGBB (sRGB), or `auto` for each body material's base colour, darkened.
    #[arg(long, default_value = "#000000")]
    color: String,
    /// Where hulls go: primitives of the body mesh, or a mesh of their own on a child node.
    #[arg(long, value_enum, default_value_t = HullAsArg::Primitive)]
    hull_as: HullAsArg,
    /// Weld positions closer than this, in scene units (world space, through the mesh's node
    /// scale); 0 welds exact matches only.
    #[arg(long, default_value_t = 0.0)]
    weld_epsilon: f32,
    /// How faces weigh in a vertex's outline direction.
    #[arg(long, value_enum, default_value_t = WeightingArg::Angle)]
    weighting: WeightingArg,
    /// Lines at open edges: tilt outline directions outward at the boundaries of solids (1 = 45
    /// degrees) and give cards (open sheets) a rim; 0 turns both off.
    #[arg(long, default_value_t = celhull::bake::DEFAULT_STRETCH_EDGES)]
    stretch_edges: f32,
    /// Give no hull to materials whose name matches (repeatable; * and ? wildcards).
    #[arg(long, value_name = "GLOB")]
    exclude_material: Vec<String>,
    /// Give no hull to meshes whose name matches (repeatable).
    #[arg(long, value_name = "GLOB")]
    exclude_mesh: Vec<String>,
    /// Also give a hull to transparent (BLEND) materials.
    #[arg(long)]
    include_transparent: bool,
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

#[derive(Clone, Copy, ValueEnum)]
enum Channel {
    R,
    G,
    B,
    A,
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
enum HullAsArg {
    Primitive,
    Mesh,
}

#[derive(Clone, Copy, ValueEnum)]
enum WeightingArg {
    Angle,
    Area,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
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
    if celhull::write::Format::of(&path).is_none() {
        return Err(Failure::Usage(format!(
            "{}: output must end in .glb or .gltf",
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

fn parse_color(text: &str) -> Result<OutlineColor, Failure> {
    if text.eq_ignore_ascii_case("auto") {
        return Ok(OutlineColor::Auto);
    }
    let hex = text.strip_prefix('#').unwrap_or(text);
    let bad = || Failure::Usage(format!("--color {text:?}: expected #RRGGBB or auto"));
    if hex.len() != 6 || !hex.chars().all(|c| c.is_ascii_hexdigit()) {
        return Err(bad());
    }
    let byte = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).map_err(|_| bad());
    let srgb = [byte(0)?, byte(2)?, byte(4)?];
    Ok(OutlineColor::Fixed(
        srgb.map(|c| celhull::emit::srgb_to_linear(c as f32 / 255.0)),
    ))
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
    let width = match (args.width, args.width_frac) {
        (Some(w), _) => Width::Absolute(w),
        (None, Some(f)) => Width::Fraction(f),
        (None, None) => Width::Fraction(celhull::bake::DEFAULT_WIDTH_FRACTION),
    };
    if let Width::Absolute(w) | Width::Fraction(w) = width
        && !(w.is_finite() && w > 0.0)
    {
        return Err(Failure::Usage(format!(
            "the outline width must be a positive number, not {w}"
        )));
    }
    if !(args.stretch_edges.is_finite() && args.stretch_edges >= 0.0) {
        return Err(Failure::Usage("--stretch-edges must be 0 or more".into()));
    }
    let options = BakeOptions {
        width,
        color: parse_color(&args.color)?,
        hull_as: if args.hull_as == HullAsArg::Mesh {
            HullAs::Mesh
        } else {
            HullAs::Primitive
        },
        weld_epsilon: args.weld_epsilon,
        directions: celhull::directions::DirectionOptions {
            weighting: match args.weighting {
                WeightingArg::Angle => Weighting::Angle,
                WeightingArg::Area => Weighting::Area,
            },
            stretch_edges: args.stretch_edges,
        },
        selection: celhull::surface::Selection {
            exclude_materials: globs(&args.exclude_material, "--exclude-material")?,
            exclude_meshes: globs(&args.exclude_mesh, "--exclude-mesh")?,
            include_transparent: args.include_transparent,
            width_channel: args.width_channel.map(|c| c as usize),
        },
    };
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
