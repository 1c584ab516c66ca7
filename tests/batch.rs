//! celhull in a build pipeline: many inputs (folders, globs), `--out-dir` mirroring, a
//! `celhull.toml` with rules, `--dry-run -v`, failures that do not stop a batch, the report,
//! up-to-date skipping, `--force`, `celhull check`, the progress bar, and the Makefile recipe.

mod common;

use common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Run celhull in `dir` (where it looks for celhull.toml).
fn run_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_celhull"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("the celhull binary runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// `run_in` that must exit with `code`; returns (stdout, stderr).
fn expect(dir: &Path, args: &[&str], code: i32) -> (String, String) {
    let out = run_in(dir, args);
    let (o, e) = (text(&out.stdout), text(&out.stderr));
    assert_eq!(
        out.status.code(),
        Some(code),
        "celhull {args:?}: exit {:?}\nstdout: {o}\nstderr: {e}",
        out.status
    );
    assert!(!e.contains("panicked"), "{e}");
    (o, e)
}

/// A tree of models: props/robot.glb, chars/knot.glb, block.obj (+ .mtl) and scene/robot.gltf
/// (+ its .bin), with no celhull.toml anywhere above it that matters (each test passes
/// --no-config or writes its own).
fn tree(dir: &Path) -> PathBuf {
    let t = dir.join("tree");
    for (from, to) in [
        ("robot.glb", "props/robot.glb"),
        ("knot.glb", "chars/knot.glb"),
        ("block.obj", "block.obj"),
        ("block.mtl", "block.mtl"),
    ] {
        std::fs::create_dir_all(t.join(to).parent().unwrap()).unwrap();
        std::fs::copy(root().join("assets").join(from), t.join(to)).unwrap();
    }
    std::fs::create_dir_all(t.join("scene")).unwrap();
    celhull_ok(&[
        "strip",
        root().join("assets/robot.glb").to_str().unwrap(),
        "-o",
        t.join("scene/robot.gltf").to_str().unwrap(),
        "-q",
    ]);
    // Something the walk must leave alone.
    std::fs::write(t.join("README.txt"), "not a model").unwrap();
    t
}

fn files_under(dir: &Path) -> Vec<String> {
    let mut found = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                found.push(p.strip_prefix(dir).unwrap().to_string_lossy().into_owned());
            }
        }
    }
    found.sort();
    found
}

/// (body primitive index, width) of every hull primitive of mesh `m`.
fn hull_widths(g: &Gltf, m: usize) -> Vec<(u64, f64)> {
    g.json["meshes"][m]["primitives"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| role(p) == Some("hull"))
        .map(|p| {
            let mark = &p["extras"]["celhull"];
            (
                mark["body"].as_u64().unwrap(),
                mark["width"].as_f64().unwrap(),
            )
        })
        .collect()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-6
}

fn report(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

#[test]
fn folders_and_globs_mirror_into_out_dir_with_suffix_and_match_single_bakes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    tree(d);
    expect(
        d,
        &[
            "bake",
            "tree",
            "--out-dir",
            "out",
            "--suffix",
            ".outlined",
            "--no-config",
            "-q",
        ],
        0,
    );
    assert_eq!(
        files_under(&d.join("out")),
        [
            "block.outlined.glb",
            "chars/knot.outlined.glb",
            "props/robot.outlined.glb",
            "scene/robot.outlined.bin",
            "scene/robot.outlined.gltf",
        ]
    );
    // A glob, expanded by celhull: only what it matches, mirrored below its literal folder.
    expect(
        d,
        &[
            "bake",
            "tree/**/*.glb",
            "--out-dir",
            "globbed",
            "--no-config",
            "-q",
        ],
        0,
    );
    assert_eq!(
        files_under(&d.join("globbed")),
        ["chars/knot.glb", "props/robot.glb"]
    );
    // Every batch output is byte-identical to a single-file bake, whatever the order of the
    // inputs or the number of workers.
    expect(
        d,
        &[
            "bake",
            "tree/props/robot.glb",
            "tree/block.obj",
            "tree/chars/knot.glb",
            "tree/scene",
            "--out-dir",
            "reversed",
            "--threads",
            "1",
            "--no-config",
            "-q",
        ],
        0,
    );
    for (input, batch, other) in [
        (
            "tree/props/robot.glb",
            "out/props/robot.outlined.glb",
            "reversed/robot.glb",
        ),
        (
            "tree/chars/knot.glb",
            "out/chars/knot.outlined.glb",
            "reversed/knot.glb",
        ),
        (
            "tree/block.obj",
            "out/block.outlined.glb",
            "reversed/block.glb",
        ),
    ] {
        expect(
            d,
            &["bake", input, "-o", "single.glb", "--no-config", "-q"],
            0,
        );
        let single = std::fs::read(d.join("single.glb")).unwrap();
        assert!(
            std::fs::read(d.join(batch)).unwrap() == single,
            "{batch} differs from a single bake"
        );
        assert!(
            std::fs::read(d.join(other)).unwrap() == single,
            "{other} differs from a single bake"
        );
    }
    let g = read_gltf(&d.join("out/scene/robot.outlined.gltf"));
    assert_eq!(g.json["buffers"][0]["uri"], "robot.outlined.bin");
    assert_eq!(hull_widths(&g, 0).len() + hull_widths(&g, 1).len(), 4);
}

#[test]
fn usage_errors_of_batches() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    tree(d);
    // Outputs that would overwrite the inputs are refused before anything is read.
    let (_, e) = expect(d, &["bake", "tree", "--out-dir", "tree", "--no-config"], 2);
    assert!(e.contains("the output is the input"), "{e}");
    let (_, e) = expect(
        d,
        &[
            "bake",
            "tree/props/robot.glb",
            "tree/chars/knot.glb",
            "-o",
            "x.glb",
            "--no-config",
        ],
        2,
    );
    assert!(e.contains("--out-dir"), "{e}");
    let (_, e) = expect(
        d,
        &[
            "bake",
            "tree/props/robot.glb",
            "tree/chars/knot.glb",
            "--no-config",
        ],
        2,
    );
    assert!(e.contains("--out-dir"), "{e}");
    std::fs::copy(d.join("tree/props/robot.glb"), d.join("tree/block.glb")).unwrap();
    let (_, e) = expect(d, &["bake", "tree", "--out-dir", "out", "--no-config"], 2);
    assert!(e.contains("would both write"), "{e}");
    assert!(!d.join("out").exists());
    let (_, e) = expect(
        d,
        &["bake", "tree/*.fbx", "--out-dir", "out", "--no-config"],
        1,
    );
    assert!(e.contains("matches no"), "{e}");
    // check compares outputs with inputs: not the same files.
    let (_, e) = expect(d, &["check", "tree", "--in-place", "--no-config"], 2);
    assert!(e.contains("--in-place"), "{e}");
}

const RULES: &str = r#"# defaults for every file
width = 0.02

[[rule]]
files = "**/props/**"
width = 0.01

[[rule]]
meshes = "robot arm"
width = 0.005

[[rule]]
materials = "eye*"
exclude = true

[[rule]]
materials = "steel"
width = 0.003

[[rule]]
files = "props/*.glb"
materials = "steel"
width = 0.004
"#;

#[test]
fn config_rules_by_file_mesh_and_material_later_ones_and_the_command_line_win() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let t = tree(d);
    std::fs::write(t.join("celhull.toml"), RULES).unwrap();
    // Found in the working folder.
    expect(
        &t,
        &["bake", "props", "chars", "--out-dir", "../out", "-q"],
        0,
    );
    let robot = read_gltf(&d.join("out/robot.glb"));
    // robot body: steel (0), paint (1), eyes (2); robot arm: paint.
    let body = hull_widths(&robot, 0);
    assert_eq!(body.len(), 2, "the eyes are excluded: {body:?}");
    assert!(
        close(body[0].1, 0.004),
        "steel: the later steel rule wins: {body:?}"
    );
    assert!(close(body[1].1, 0.01), "paint: the props rule: {body:?}");
    let arm = hull_widths(&robot, 1);
    assert!(close(arm[0].1, 0.005), "the arm's mesh rule: {arm:?}");
    let knot = read_gltf(&d.join("out/knot.glb"));
    assert!(close(hull_widths(&knot, 0)[0].1, 0.02), "the defaults");
    // Found in a parent folder too.
    expect(
        &t.join("props"),
        &["bake", "robot.glb", "-o", "../../parent.glb", "-q"],
        0,
    );
    assert!(
        std::fs::read(d.join("parent.glb")).unwrap()
            == std::fs::read(d.join("out/robot.glb")).unwrap()
    );
    // Command-line flags win over every rule.
    expect(
        &t,
        &[
            "bake",
            "props",
            "--out-dir",
            "../cli",
            "--width",
            "0.05",
            "-q",
        ],
        0,
    );
    let robot = read_gltf(&d.join("cli/robot.glb"));
    let all: Vec<f64> = hull_widths(&robot, 0)
        .into_iter()
        .chain(hull_widths(&robot, 1))
        .map(|w| w.1)
        .collect();
    assert_eq!(all.len(), 3, "the exclusion still holds");
    assert!(all.iter().all(|&w| close(w, 0.05)), "{all:?}");
    // --config names another file; --no-config reads none.
    std::fs::write(d.join("thin.toml"), "width = 0.001\n").unwrap();
    expect(
        &t,
        &[
            "bake",
            "chars/knot.glb",
            "-o",
            "../thin.glb",
            "--config",
            "../thin.toml",
            "-q",
        ],
        0,
    );
    assert!(close(
        hull_widths(&read_gltf(&d.join("thin.glb")), 0)[0].1,
        0.001
    ));
    expect(
        &t,
        &[
            "bake",
            "props/robot.glb",
            "-o",
            "../none.glb",
            "--no-config",
            "-q",
        ],
        0,
    );
    assert_eq!(
        hull_widths(&read_gltf(&d.join("none.glb")), 0).len(),
        3,
        "no rule: the eyes get a hull"
    );
}

#[test]
fn config_errors_name_the_file_the_line_and_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    tree(d);
    for (config, line, key, words) in [
        (
            "width = 0.1\n\n[[rule]]\nwidht = 0.2\n",
            4,
            "widht",
            "unknown field",
        ),
        (
            "[[rule]]\nmaterials = \"Eye*\"\nwidth = -1\n",
            3,
            "width",
            "positive",
        ),
        (
            "\n\n[[rule]]\nfiles = \"props/[oops\"\nwidth = 0.1\n",
            4,
            "files",
            "glob",
        ),
        ("color = \"blue\"\n", 1, "color", "colour"),
        (
            "[[rule]]\nmaterials = \"x\"\nhull-as = \"mesh\"\n",
            3,
            "hull-as",
            "whole files",
        ),
        ("[[rule]]\nexclude = \"yes\"\n", 2, "exclude", "bool"),
    ] {
        std::fs::write(d.join("celhull.toml"), config).unwrap();
        let (_, e) = expect(d, &["bake", "tree", "--out-dir", "out"], 2);
        let lines: Vec<&str> = e.lines().collect();
        assert_eq!(lines.len(), 1, "{e}");
        assert!(
            lines[0].contains(&format!("celhull.toml:{line}:"))
                && lines[0].contains(&format!(": {key}:")),
            "expected line {line} and key {key}: {e}"
        );
        assert!(lines[0].contains(words), "expected {words:?}: {e}");
        assert!(!d.join("out").exists());
    }
}

#[test]
fn dry_run_prints_the_options_of_every_mesh_and_material_and_what_set_them() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let t = tree(d);
    std::fs::write(t.join("celhull.toml"), RULES).unwrap();
    let (plain, _) = expect(
        &t,
        &["bake", "props", "--out-dir", "../out", "--dry-run"],
        0,
    );
    assert_eq!(
        plain.trim(),
        "props/robot.glb -> ../out/robot.glb: would bake (no output)"
    );
    let (o, _) = expect(
        &t,
        &[
            "bake",
            "props",
            "--out-dir",
            "../out",
            "--dry-run",
            "-v",
            "--color",
            "#ff0000",
        ],
        0,
    );
    assert!(!d.join("out").exists(), "a dry run writes nothing");
    let section = |name: &str| -> String {
        let start = o.find(name).unwrap_or_else(|| panic!("no {name}:\n{o}"));
        o[start..]
            .lines()
            .skip(1)
            .take_while(|l| l.starts_with("      "))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let steel = section("material \"steel\"");
    assert!(
        steel.contains("width = 0.004 (absolute)  [")
            && steel.contains("celhull.toml:20 (rule 5)]"),
        "{steel}\n{o}"
    );
    assert!(steel.contains("color = #FF0000  [command line]"), "{steel}");
    assert!(steel.contains("stretch-edges = 1.0  [default]"), "{steel}");
    let paint = section("material \"paint\"");
    assert!(paint.contains("celhull.toml:4 (rule 1)]"), "{paint}");
    assert!(
        o.contains("material \"eyes\"\n      no hull: excluded by ")
            && o.contains("celhull.toml:12 (rule 3)"),
        "{o}"
    );
    assert!(
        o.contains("mesh \"robot arm\"\n    weld-epsilon = 0.0  [default]"),
        "{o}"
    );
    assert!(
        o.contains("    width = 0.01 (absolute)  ["),
        "file-wide width: {o}"
    );
}

#[test]
fn a_bad_file_does_not_stop_the_others_and_is_in_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let t = tree(d);
    let good = std::fs::read(t.join("props/robot.glb")).unwrap();
    std::fs::write(t.join("props/broken.glb"), &good[..good.len() / 2]).unwrap();
    let (_, e) = expect(
        d,
        &[
            "bake",
            "tree",
            "tree/missing.glb",
            "--out-dir",
            "out",
            "--report",
            "r.json",
            "--no-config",
        ],
        1,
    );
    assert!(
        e.contains("celhull: error: tree/props/broken.glb: truncated"),
        "{e}"
    );
    assert!(e.contains("missing.glb: cannot read"), "{e}");
    assert!(
        e.contains("6 files: 4 baked, 0 up to date, 2 failed"),
        "{e}"
    );
    assert_eq!(
        files_under(&d.join("out")),
        [
            "block.glb",
            "chars/knot.glb",
            "props/robot.glb",
            "scene/robot.bin",
            "scene/robot.gltf"
        ],
        "the others are baked, nothing partial is left"
    );
    let r = report(&d.join("r.json"));
    let broken = r["files"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["input"] == "tree/props/broken.glb")
        .unwrap();
    assert_eq!(broken["status"], "failed");
    assert!(broken["error"].as_str().unwrap().contains("truncated"));
    assert_eq!(r["summary"]["failed"], 2);
}

#[test]
fn the_report_has_its_schema_and_every_field() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let t = tree(d);
    expect(
        d,
        &[
            "bake",
            "tree/props",
            "tree/chars",
            "--out-dir",
            "out",
            "--report",
            "r.json",
            "--no-config",
            "-q",
        ],
        0,
    );
    let r = report(&d.join("r.json"));
    assert_eq!(r["schema"], "celhull-report");
    assert_eq!(r["schema_version"], 1);
    assert_eq!(r["celhull_version"], env!("CARGO_PKG_VERSION"));
    let s = &r["summary"];
    assert_eq!(
        (
            s["files"].as_u64(),
            s["baked"].as_u64(),
            s["up_to_date"].as_u64(),
            s["failed"].as_u64()
        ),
        (Some(2), Some(2), Some(0), Some(0))
    );
    let files = r["files"].as_array().unwrap();
    assert_eq!(files[0]["input"], "tree/props/robot.glb", "input order");
    let robot = &files[0];
    for key in [
        "input",
        "output",
        "status",
        "error",
        "meshes",
        "hulls",
        "triangles_in",
        "triangles_added",
        "width",
        "bytes_in",
        "bytes_out",
        "ms",
        "warnings",
        "options_digest",
        "cache_key",
    ] {
        assert!(robot.get(key).is_some(), "no {key} in {robot}");
    }
    assert_eq!(robot["output"], "out/robot.glb");
    assert_eq!(robot["status"], "baked");
    assert!(robot["error"].is_null());
    assert_eq!(
        (robot["meshes"].as_u64(), robot["hulls"].as_u64()),
        (Some(2), Some(4))
    );
    assert_eq!(
        (
            robot["triangles_in"].as_u64(),
            robot["triangles_added"].as_u64()
        ),
        (Some(108), Some(108))
    );
    assert_eq!(
        robot["bytes_in"].as_u64().unwrap(),
        std::fs::metadata(t.join("props/robot.glb")).unwrap().len()
    );
    assert_eq!(
        robot["bytes_out"].as_u64().unwrap(),
        std::fs::metadata(d.join("out/robot.glb")).unwrap().len()
    );
    assert_eq!(
        s["triangles_in"].as_u64().unwrap(),
        108 + files[1]["triangles_in"].as_u64().unwrap()
    );
    let baked = read_gltf(&d.join("out/robot.glb"));
    assert_eq!(
        robot["cache_key"],
        baked.json["extras"]["celhull"]["cacheKey"]
    );
    assert_eq!(
        robot["options_digest"],
        baked.json["extras"]["celhull"]["optionsDigest"]
    );
    assert_eq!(robot["cache_key"].as_str().unwrap().len(), 64);
    assert!(close(
        robot["width"].as_f64().unwrap(),
        baked.json["extras"]["celhull"]["width"].as_f64().unwrap()
    ));
    // Markdown: a table row per file.
    expect(
        d,
        &[
            "bake",
            "tree/props",
            "tree/chars",
            "--out-dir",
            "out",
            "--report",
            "r.md",
            "--report-format",
            "md",
            "--no-config",
            "-q",
        ],
        0,
    );
    let md = std::fs::read_to_string(d.join("r.md")).unwrap();
    assert!(md.starts_with("| input | output | status |"), "{md}");
    assert!(
        md.contains("| tree/props/robot.glb | out/robot.glb | up-to-date |"),
        "{md}"
    );
    assert!(
        md.contains("2 files: 0 baked, 2 up to date, 0 failed"),
        "{md}"
    );
}

#[test]
fn up_to_date_outputs_are_skipped_and_force_bakes_them_again() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let t = tree(d);
    let args = [
        "bake",
        "tree",
        "--out-dir",
        "out",
        "--no-config",
        "--report",
        "r.json",
    ];
    expect(d, &args, 0);
    let before = std::fs::metadata(d.join("out/props/robot.glb"))
        .unwrap()
        .modified()
        .unwrap();
    let bytes = std::fs::read(d.join("out/props/robot.glb")).unwrap();
    let (_, e) = expect(d, &args, 0);
    assert!(
        e.contains("tree/props/robot.glb -> out/props/robot.glb: up to date"),
        "{e}"
    );
    let r = report(&d.join("r.json"));
    assert!(
        r["files"]
            .as_array()
            .unwrap()
            .iter()
            .all(|f| f["status"] == "up-to-date"),
        "{r}"
    );
    assert_eq!(
        std::fs::metadata(d.join("out/props/robot.glb"))
            .unwrap()
            .modified()
            .unwrap(),
        before,
        "not rewritten"
    );
    // One input changes: only it is baked.
    std::fs::copy(root().join("assets/knot.glb"), t.join("props/robot.glb")).unwrap();
    expect(d, &args, 0);
    let r = report(&d.join("r.json"));
    let baked: Vec<&str> = r["files"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|f| f["status"] == "baked")
        .map(|f| f["input"].as_str().unwrap())
        .collect();
    assert_eq!(baked, ["tree/props/robot.glb"]);
    // A changed option re-bakes everything; --force re-bakes current outputs, to the same bytes.
    std::fs::copy(root().join("assets/robot.glb"), t.join("props/robot.glb")).unwrap();
    expect(d, &args, 0);
    assert!(std::fs::read(d.join("out/props/robot.glb")).unwrap() == bytes);
    let forced: Vec<&str> = args.iter().copied().chain(["--force"]).collect();
    expect(d, &forced, 0);
    let r = report(&d.join("r.json"));
    assert!(
        r["files"]
            .as_array()
            .unwrap()
            .iter()
            .all(|f| f["status"] == "baked"),
        "{r}"
    );
    assert!(
        std::fs::read(d.join("out/props/robot.glb")).unwrap() == bytes,
        "the same bytes"
    );
    let wider: Vec<&str> = args.iter().copied().chain(["--width", "0.3"]).collect();
    expect(d, &wider, 0);
    let r = report(&d.join("r.json"));
    assert_eq!(r["summary"]["baked"], 4);
    // A .gltf whose .bin went missing is not current.
    std::fs::remove_file(d.join("out/scene/robot.bin")).unwrap();
    let (_, e) = expect(d, &wider, 0);
    assert!(
        e.contains("tree/scene/robot.gltf -> out/scene/robot.gltf: 4 hulls"),
        "{e}"
    );
}

#[test]
fn check_passes_when_current_and_fails_after_an_input_or_an_option_changes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let t = tree(d);
    let (o, _) = expect(d, &["check", "tree", "--out-dir", "out", "--no-config"], 1);
    assert!(
        o.contains("missing: out/props/robot.glb (no output)"),
        "{o}"
    );
    expect(
        d,
        &["bake", "tree", "--out-dir", "out", "--no-config", "-q"],
        0,
    );
    let (o, e) = expect(d, &["check", "tree", "--out-dir", "out", "--no-config"], 0);
    assert!(o.is_empty() && e.contains("4 outputs current"), "{o}{e}");
    // An option changes.
    let (o, _) = expect(
        d,
        &[
            "check",
            "tree",
            "--out-dir",
            "out",
            "--no-config",
            "--color",
            "auto",
        ],
        1,
    );
    assert_eq!(o.lines().count(), 4, "{o}");
    assert!(
        o.contains("stale: out/chars/knot.glb (the options changed)"),
        "{o}"
    );
    // ... or through the config.
    std::fs::write(
        d.join("c.toml"),
        "[[rule]]\nfiles = \"**/chars/*\"\nwidth = 0.2\n",
    )
    .unwrap();
    let (o, _) = expect(
        d,
        &["check", "tree", "--out-dir", "out", "--config", "c.toml"],
        1,
    );
    assert_eq!(o.trim(), "stale: out/chars/knot.glb (the options changed)");
    // An input changes (and one referenced by the .gltf: its .bin).
    std::fs::copy(root().join("assets/robot.glb"), t.join("chars/knot.glb")).unwrap();
    let mut bin = std::fs::read(t.join("scene/robot.bin")).unwrap();
    bin[0] ^= 1;
    std::fs::write(t.join("scene/robot.bin"), bin).unwrap();
    let (o, e) = expect(d, &["check", "tree", "--out-dir", "out", "--no-config"], 1);
    assert!(
        o.contains("stale: out/chars/knot.glb (the input changed)"),
        "{o}"
    );
    assert!(
        o.contains("stale: out/scene/robot.gltf (the input changed)"),
        "{o}"
    );
    assert!(!o.contains("robot.glb"), "{o}");
    assert!(e.contains("2 of 4 outputs"), "{e}");
}

#[test]
fn progress_bar_on_a_terminal_plain_lines_off_it_and_quiet() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    tree(d);
    // Off a terminal: one plain line per file, and the totals.
    let (_, e) = expect(d, &["bake", "tree", "--out-dir", "plain", "--no-config"], 0);
    let lines: Vec<&str> = e.lines().collect();
    assert_eq!(lines.len(), 5, "{e}");
    assert!(
        lines.contains(&"tree/props/robot.glb -> plain/props/robot.glb: 4 hulls on 2 meshes (108 triangles, 72 vertices), width 0.014265"),
        "{e}"
    );
    assert!(
        lines[4].starts_with("celhull: 4 files: 4 baked, 0 up to date, 0 failed"),
        "{e}"
    );
    assert!(
        !e.contains("ETA") && !e.contains('\r') && !e.contains('\x1b'),
        "{e:?}"
    );
    let (_, quiet) = expect(
        d,
        &["bake", "tree", "--out-dir", "quiet", "--no-config", "-q"],
        0,
    );
    assert!(quiet.is_empty(), "{quiet}");
    // Under a pseudo-terminal (script): the bar, with files done and total, the rate and an ETA.
    if !tool_present("script") {
        return;
    }
    // A file with a warning (its MTL is missing): the warning goes above the bar.
    std::fs::create_dir_all(d.join("tree/a")).unwrap();
    std::fs::write(
        d.join("tree/a/warn.obj"),
        "mtllib nothere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let exe = env!("CARGO_BIN_EXE_celhull");
    let command = format!("'{exe}' bake tree --out-dir bar --no-config");
    let out = Command::new("script")
        .current_dir(d)
        .args(["-q", "-e", "-c", &command, "/dev/null"])
        .env("TERM", "xterm")
        .output()
        .unwrap();
    let screen = text(&out.stdout);
    assert!(out.status.success(), "{screen}");
    assert!(screen.contains("5/5 files"), "{screen:?}");
    let warning = screen
        .find("warning: tree/a/warn.obj: mtllib nothere.mtl")
        .unwrap_or_else(|| panic!("no warning: {screen:?}"));
    assert!(
        screen[..warning].ends_with("\x1b[1A") || screen[..warning].ends_with("\x1b[2K"),
        "the warning does not start where the bar was cleared: {:?}",
        &screen[warning.saturating_sub(40)..warning + 10]
    );

    assert!(
        screen.contains("triangles/s") && screen.contains("ETA"),
        "{screen:?}"
    );
    assert!(screen.contains("celhull: 5 files: 5 baked"), "{screen:?}");
    assert!(
        !screen.contains("-> bar/props/robot.glb: 4 hulls"),
        "per-file lines give way to the bar: {screen:?}"
    );
    assert_eq!(files_under(&d.join("bar")).len(), 6);
}

/// Whether `tool` is on the PATH: under CI its absence fails (run-all.sh installs it), else a
/// loud note.
fn tool_present(tool: &str) -> bool {
    let found = Command::new("sh")
        .args(["-c", &format!("command -v {tool}")])
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        let message =
            format!("\n*** {tool} NOT FOUND: its part of this test is NOT being run. ***\n");
        if std::env::var_os("CI").is_some() {
            panic!("{message}");
        }
        eprintln!("{message}");
    }
    found
}

#[test]
fn the_makefile_recipe_bakes_assets_rebakes_what_changed_and_check_gates() {
    if !tool_present("make") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let src = d.join("assets");
    std::fs::create_dir_all(&src).unwrap();
    for f in ["robot.glb", "knot.glb", "block.obj", "block.mtl"] {
        std::fs::copy(root().join("assets").join(f), src.join(f)).unwrap();
    }
    let makefile = root().join("tools/examples/pipeline/Makefile");
    let make = |extra: &[&str]| -> (bool, String) {
        let out = Command::new("make")
            .current_dir(d)
            .arg("-f")
            .arg(&makefile)
            .args([
                "SRC=assets",
                "OUT=out",
                &format!("CELHULL={}", env!("CARGO_BIN_EXE_celhull")),
            ])
            .args(extra)
            .output()
            .unwrap();
        (out.status.success(), text(&out.stdout) + &text(&out.stderr))
    };
    let (ok, log) = make(&["check"]);
    assert!(!ok && log.contains("missing: out/robot.glb"), "{log}");
    let (ok, log) = make(&["-j2"]);
    assert!(ok, "{log}");
    assert_eq!(
        files_under(&d.join("out")),
        ["block.glb", "knot.glb", "robot.glb"]
    );
    for (input, output) in [("robot.glb", "robot.glb"), ("block.obj", "block.glb")] {
        expect(
            d,
            &[
                "bake",
                &format!("assets/{input}"),
                "-o",
                "single.glb",
                "--no-config",
                "-q",
            ],
            0,
        );
        assert!(
            std::fs::read(d.join("out").join(output)).unwrap()
                == std::fs::read(d.join("single.glb")).unwrap()
        );
    }
    let (ok, log) = make(&["check"]);
    assert!(ok, "{log}");
    let (ok, log) = make(&["-j2"]);
    assert!(ok && !log.contains("bake"), "nothing to do: {log}");
    // A new time stamp on the same bytes: the recipe runs, celhull writes nothing.
    let baked = std::fs::read(d.join("out/knot.glb")).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(20));
    std::fs::write(
        src.join("knot.glb"),
        std::fs::read(src.join("knot.glb")).unwrap(),
    )
    .unwrap();
    let (ok, log) = make(&[]);
    assert!(ok && log.contains("bake assets/knot.glb"), "{log}");
    assert!(std::fs::read(d.join("out/knot.glb")).unwrap() == baked);
    let (ok, log) = make(&[]);
    assert!(ok && !log.contains("bake"), "settled: {log}");
    // Changed bytes: re-baked, and check fails until then.
    std::fs::copy(root().join("assets/robot.glb"), src.join("knot.glb")).unwrap();
    let (ok, log) = make(&["check"]);
    assert!(
        !ok && log.contains("stale: out/knot.glb (the input changed)"),
        "{log}"
    );
    let (ok, log) = make(&[]);
    assert!(
        ok && log.contains("bake assets/knot.glb") && !log.contains("bake assets/robot.glb"),
        "{log}"
    );
    assert!(make(&["check"]).0);
}
