//! Replays every crasher the fuzz campaign (tools/fuzz.sh) found, kept minimized under
//! tests/fuzz/<target>/, through what the fuzz target does: load, bake, write GLB, read it
//! back, strip and inspect. Each must now give a one-line error or a file celhull can read.

mod common;

use common::root;
use std::path::Path;

fn replay(target: &str, data: &[u8]) -> Result<(), String> {
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let one_line = |e: celhull::Error| {
        let text = e.to_string();
        if text.contains('\n') {
            Err(format!("a multi-line error: {text:?}"))
        } else {
            Ok(())
        }
    };
    let loaded = match target {
        "glb" => celhull::Document::from_slice(data, &dir.path().join("input.glb")),
        "gltf" => celhull::Document::from_slice(data, &dir.path().join("input.gltf")),
        _ => {
            let split = data.iter().position(|&b| b == 0).unwrap_or(data.len());
            celhull::asset::obj::import_with_mtl(
                &data[..split],
                data.get(split + 1..).unwrap_or(&[]),
                &dir.path().join("input.obj"),
                &Default::default(),
            )
        }
    };
    let mut doc = match loaded {
        Ok(d) => d,
        Err(e) => return one_line(e),
    };
    if let Err(e) = celhull::bake(&mut doc, &Default::default()) {
        return one_line(e);
    }
    let bytes = doc.to_glb().map_err(|e| e.to_string())?;
    let mut again = celhull::Document::from_slice(&bytes, Path::new("baked.glb"))
        .map_err(|e| format!("its own output does not read back: {e}"))?;
    celhull::strip(&mut again).map_err(|e| format!("its own output does not strip: {e}"))?;
    celhull::frontend::inspect::inspect(&again)
        .map_err(|e| format!("cannot inspect its output: {e}"))?;
    Ok(())
}

#[test]
fn every_kept_crasher_is_handled() {
    let mut count = 0;
    let mut failures = Vec::new();
    for target in ["glb", "gltf", "obj"] {
        let dir = root().join("tests/fuzz").join(target);
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.path())
            .collect();
        files.sort();
        for file in files {
            let data = std::fs::read(&file).unwrap();
            count += 1;
            let result = std::panic::catch_unwind(|| replay(target, &data))
                .unwrap_or_else(|_| Err("panics".into()));
            if let Err(e) = result {
                failures.push(format!("{}: {e}", file.display()));
            }
        }
    }
    assert!(count > 0, "no crashers kept under tests/fuzz/");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
