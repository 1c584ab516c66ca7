//! Every model of the shared corpus and of assets/ bakes, passes the Khronos validator, keeps
//! all of its JSON, strips back to the original, and bakes deterministically and idempotently.

mod common;

use common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};

struct Outcome {
    model: PathBuf,
    failures: Vec<String>,
}

fn check_model(model: &Path, tmp: &Path) -> (Outcome, Vec<PathBuf>) {
    let name = label(model);
    let mut failures = Vec::new();
    let out2 = tmp.join(format!("{name}.t2.glb"));
    let out1 = tmp.join(format!("{name}.t1.glb"));
    let again = tmp.join(format!("{name}.again.glb"));
    let stripped = tmp.join(format!("{name}.stripped.glb"));
    let gltf_dir = tmp.join(format!("{name}-gltf"));
    let gltf_a = gltf_dir.join("a.gltf");
    let gltf_b = gltf_dir.join("b").join("a.gltf");
    let m = model.to_str().unwrap();
    let run = |args: &[&str], failures: &mut Vec<String>| {
        let out = celhull(args);
        if !out.status.success() {
            failures.push(format!(
                "celhull {args:?}: {}",
                String::from_utf8_lossy(&out.stderr).trim()
            ));
        }
        out.status.success()
    };
    if !run(
        &[
            "bake",
            m,
            "-o",
            out2.to_str().unwrap(),
            "-q",
            "--threads",
            "2",
        ],
        &mut failures,
    ) {
        return (
            Outcome {
                model: model.into(),
                failures,
            },
            vec![],
        );
    }
    run(
        &[
            "bake",
            m,
            "-o",
            out1.to_str().unwrap(),
            "-q",
            "--threads",
            "1",
        ],
        &mut failures,
    );
    run(
        &[
            "bake",
            out2.to_str().unwrap(),
            "-o",
            again.to_str().unwrap(),
            "-q",
        ],
        &mut failures,
    );
    run(
        &[
            "strip",
            out2.to_str().unwrap(),
            "-o",
            stripped.to_str().unwrap(),
            "-q",
        ],
        &mut failures,
    );
    run(
        &["bake", m, "-o", gltf_a.to_str().unwrap(), "-q"],
        &mut failures,
    );
    run(
        &["bake", m, "-o", gltf_b.to_str().unwrap(), "-q"],
        &mut failures,
    );
    if !failures.is_empty() {
        return (
            Outcome {
                model: model.into(),
                failures,
            },
            vec![],
        );
    }

    let read = |p: &Path| std::fs::read(p).unwrap_or_default();
    if read(&out1) != read(&out2) {
        failures.push("output differs between 1 and 2 threads".into());
    }
    if read(&gltf_a) != read(&gltf_b)
        || read(&gltf_dir.join("a.bin")) != read(&gltf_dir.join("b/a.bin"))
    {
        failures.push(".gltf output is not deterministic".into());
    }

    let baked = read_gltf(&out2);
    // Baking the baked file replaces its hulls: the same content, and from then on the very
    // same bytes (the first bake of a .gltf lists the images it embeds after the hull views).
    // Apart from the cache key, which names the input's bytes: a baked file is another input.
    let keyless = |g: &Gltf| {
        let mut v = normalized(g);
        if let Some(Value::Object(record)) = v.pointer_mut("/extras/celhull") {
            record.remove("cacheKey");
        }
        v
    };
    if keyless(&read_gltf(&again)) != keyless(&baked) {
        let diffs = lost(&keyless(&baked), &keyless(&read_gltf(&again)));
        failures.push(format!(
            "baking the baked file does not give the same file: {diffs:?}"
        ));
    }
    let again2 = tmp.join(format!("{name}.again2.glb"));
    run(
        &[
            "bake",
            again.to_str().unwrap(),
            "-o",
            again2.to_str().unwrap(),
            "-q",
        ],
        &mut failures,
    );
    if without_cache_key(read(&again2)) != without_cache_key(read(&again)) {
        failures.push("re-baking a baked file does not reproduce its bytes".into());
    }
    let hulls: usize = baked.json["meshes"]
        .as_array()
        .into_iter()
        .flatten()
        .flat_map(|m| m["primitives"].as_array().cloned().unwrap_or_default())
        .filter(|p| role(p) == Some("hull"))
        .count();
    if hulls == 0 {
        failures.push("no hull primitive".into());
    }
    // What the output must keep: the input's JSON, or for OBJ the plain conversion.
    let original = if ext(model) == "obj" {
        let plain = tmp.join(format!("{name}.plain.glb"));
        run(
            &["strip", m, "-o", plain.to_str().unwrap(), "-q"],
            &mut failures,
        );
        read_gltf(&plain)
    } else {
        read_gltf(model)
    };
    let before = normalized(&original);
    for problem in lost(&before, &normalized(&baked)) {
        failures.push(format!("bake lost input JSON: {problem}"));
    }
    for problem in lost(&before, &normalized(&read_gltf(&gltf_a))) {
        failures.push(format!(".gltf bake lost input JSON: {problem}"));
    }
    let after_strip = normalized(&read_gltf(&stripped));
    if after_strip != before {
        let mut diffs = lost(&before, &after_strip);
        diffs.extend(
            lost(&after_strip, &before)
                .into_iter()
                .map(|d| format!("(reverse) {d}")),
        );
        failures.push(format!(
            "strip does not give back the original JSON: {diffs:?}"
        ));
    }
    let mut to_validate = vec![out2, gltf_a];
    if ext(model) != "obj" {
        to_validate.push(model.to_path_buf());
    }
    (
        Outcome {
            model: model.into(),
            failures,
        },
        to_validate,
    )
}

#[test]
fn every_model_bakes_validates_keeps_its_json_strips_back_and_is_deterministic() {
    let models = all_models();
    assert!(models.len() >= 3, "no models found");
    let tmp = tempfile::tempdir().unwrap();
    let queue = std::sync::Mutex::new(models.clone());
    let results = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let Some(model) = queue.lock().unwrap().pop() else {
                        break;
                    };
                    let r = check_model(&model, tmp.path());
                    results.lock().unwrap().push(r);
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap();
    results.sort_by(|a, b| a.0.model.cmp(&b.0.model));

    let files: Vec<PathBuf> = results.iter().flat_map(|r| r.1.clone()).collect();
    let reports = validate(&files);
    let report_of = |p: &Path| reports.iter().find(|r| Path::new(&r.file) == p);
    let mut failures = Vec::new();
    for (outcome, checked) in &results {
        let mut problems = outcome.failures.clone();
        if let [out, gltf_out, rest @ ..] = checked.as_slice() {
            let input = rest.first().and_then(|p| report_of(p));
            let allowed: Vec<String> = input.map(|r| r.problem_codes()).unwrap_or_default();
            for file in [out, gltf_out] {
                let Some(r) = report_of(file) else {
                    problems.push(format!("no validator report for {}", file.display()));
                    continue;
                };
                if r.errors > 0 && input.is_none_or(|i| i.errors == 0) {
                    problems.push(format!(
                        "{} has {} validator errors: {:?}",
                        file.display(),
                        r.errors,
                        r.messages
                    ));
                }
                for code in r.problem_codes() {
                    if !allowed.contains(&code) {
                        problems.push(format!(
                            "{}: new validator issue {code}: {:?}",
                            file.display(),
                            r.messages
                        ));
                    }
                }
            }
        }
        if !problems.is_empty() {
            failures.push(format!(
                "{}:\n    {}",
                outcome.model.display(),
                problems.join("\n    ")
            ));
        }
    }
    eprintln!("checked {} models", results.len());
    assert!(
        failures.is_empty(),
        "{} of {} models failed:\n{}",
        failures.len(),
        results.len(),
        failures.join("\n")
    );
}

#[test]
fn bundled_assets_are_what_the_generator_makes() {
    let tmp = tempfile::tempdir().unwrap();
    let written = celhull::frontend::samples::write_assets(tmp.path()).unwrap();
    let names = |dir: &Path| -> Vec<String> {
        let mut n: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        n.sort();
        n
    };
    assert_eq!(
        names(&root().join("assets")),
        names(tmp.path()),
        "assets/ holds exactly what the generator writes"
    );
    for path in written {
        let name = path.file_name().unwrap();
        let committed = std::fs::read(root().join("assets").join(name)).unwrap();
        let fresh = std::fs::read(&path).unwrap();
        assert!(
            committed == fresh,
            "assets/{} differs from the generator's output: run `cargo run -p celhull --bin celhull-samples`",
            name.to_string_lossy()
        );
    }
    // The generator's own glTF files are clean: no error or warning from the validator; but
    // for VRM 0.x's own extension name, `VRM`, which has no vendor prefix (a format every
    // VRM 0.x exporter writes, which the validator calls INVALID_EXTENSION_NAME_FORMAT).
    let gltf: Vec<PathBuf> = models_in(&root().join("assets"))
        .into_iter()
        .filter(|m| ext(m) != "obj")
        .collect();
    for (model, report) in gltf.iter().zip(validate(&gltf)) {
        let vrm0 = read_gltf(model).json["extensionsUsed"] == serde_json::json!(["VRM"]);
        let problems: Vec<String> = report
            .problem_codes()
            .into_iter()
            .filter(|c| !(vrm0 && c == "INVALID_EXTENSION_NAME_FORMAT"))
            .collect();
        assert!(
            problems.is_empty(),
            "{} is not clean glTF: {:?}",
            model.display(),
            report.messages
        );
    }
    let size: u64 = std::fs::read_dir(root().join("assets"))
        .unwrap()
        .flatten()
        .map(|e| e.metadata().unwrap().len())
        .sum();
    assert!(size < 1 << 20, "assets/ is {size} bytes, over 1 MiB");
}

#[test]
fn every_file_the_validator_accepts_bakes() {
    let mut models: Vec<PathBuf> = models_in(&root().join("assets"));
    if let Some(c) = corpus() {
        models.extend(models_in(&c));
    }
    models.retain(|m| ext(m) != "obj"); // the validator reads glTF, GLB and VRM
    let reports = validate(&models);
    let tmp = tempfile::tempdir().unwrap();
    let mut accepted = 0;
    let mut refused = Vec::new();
    for (model, report) in models.iter().zip(&reports) {
        if report.errors > 0 {
            continue;
        }
        accepted += 1;
        let out = tmp.path().join(format!("{}.glb", label(model)));
        let result = celhull(&[
            "bake",
            model.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "-q",
        ]);
        if !result.status.success() {
            refused.push(format!(
                "{}: {}",
                model.display(),
                String::from_utf8_lossy(&result.stderr).trim()
            ));
        }
    }
    eprintln!(
        "{accepted} of {} files are valid glTF; all of them must bake",
        models.len()
    );
    assert!(
        accepted >= models.len() / 2,
        "too few valid files: the check would say little"
    );
    assert!(
        refused.is_empty(),
        "valid glTF refused:\n{}",
        refused.join("\n")
    );
}

/// `bytes` with the hex digits of the bake record's cache key zeroed (same length).
fn without_cache_key(mut bytes: Vec<u8>) -> Vec<u8> {
    let tag = b"\"cacheKey\":\"";
    if let Some(at) = bytes.windows(tag.len()).position(|w| w == tag) {
        let start = at + tag.len();
        let end = (start + 64).min(bytes.len());
        bytes[start..end].fill(b'0');
    }
    bytes
}
