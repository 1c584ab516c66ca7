//! A build step on the celhull library: bake every model under a folder into another with the
//! options of a `celhull.toml`, skip what is current, write the report, and fail the build when
//! a file failed. What a `build.rs`, an engine's asset processor or a game's tools would do.
//!
//! ```sh
//! cargo run -p celhull --example build_step -- assets build/outlined [celhull.toml]
//! ```

use celhull::frontend::batch::{self, Settings};
use celhull::settings::config::Config;
use celhull::{BakeOptions, OptionSet};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(input), Some(out)) = (args.first(), args.get(1)) else {
        eprintln!("usage: build_step INPUT_DIR OUT_DIR [CONFIG]");
        return ExitCode::from(2);
    };
    // The config named, else the one the command line would find (here or in a parent).
    let config_path = args
        .get(2)
        .map(PathBuf::from)
        .or_else(|| Config::find(Path::new(".")));
    let config = match config_path.as_deref().map(Config::load).transpose() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let out = PathBuf::from(out);
    let jobs = match batch::jobs(
        std::slice::from_ref(input),
        &out,
        "",
        config.as_ref(),
        &BakeOptions::default(),
        &OptionSet::default(),
    ) {
        Ok(jobs) => jobs,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let report = batch::run(&jobs, &Settings::default(), &batch::Quiet);
    let s = &report.summary;
    println!(
        "{} files: {} baked, {} up to date, {} failed",
        s.files, s.baked, s.up_to_date, s.failed
    );
    for f in report.failures() {
        eprintln!("error: {}", f.error.as_deref().unwrap_or("failed"));
    }
    if let Err(e) =
        celhull::asset::write::atomic_write(&out.join("report.json"), report.to_json().as_bytes())
    {
        eprintln!("{e}");
        return ExitCode::from(1);
    }
    if s.failed > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}
