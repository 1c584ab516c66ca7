//! A short, seeded, bounded mutation pass over every model of assets/ and the corpus (the
//! long coverage-guided campaign is tools/fuzz.sh): each mutated file is loaded, baked and
//! written in-process, and some go through the command line too. A panic, a hang (over 10 s,
//! or ten times the original's own bake where that is longer: a debug build on a loaded
//! machine bakes the 2k cut-out images slowly), a partial output or an error of more than one
//! line fails the test; crashers found by the
//! campaign are replayed by tests/fuzz_regressions.rs.

mod common;

use common::*;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

/// A mutant that takes longer than this (or ten times its original's bake) hangs.
const HANG: Duration = Duration::from_secs(10);
/// The longest an original model may take to bake in-process.
const ORIGINAL_LIMIT: Duration = Duration::from_secs(120);

/// xorshift64*: a fixed seed gives the same mutations on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
}

const INTERESTING: &[u8] = b"\x00\xff\x7f\x80\x01{}[]\"-9/,:e";
const NUMBERS: &[&str] = &[
    "4294967295",
    "-1",
    "1e39",
    "0",
    "999999999",
    "-0",
    "65535",
    "1e-45",
];

/// One mutation of `bytes` (text-aware where the bytes are text).
fn mutate(rng: &mut Rng, bytes: &[u8]) -> Vec<u8> {
    let mut out = bytes.to_vec();
    if out.is_empty() {
        return out;
    }
    // Near the start (headers, chunk lengths) a quarter of the time.
    let pos = |rng: &mut Rng, len: usize| {
        if rng.below(4) == 0 {
            rng.below(len.min(32))
        } else {
            rng.below(len)
        }
    };
    match rng.below(7) {
        0 => {
            for _ in 0..1 + rng.below(4) {
                let at = pos(rng, out.len());
                out[at] ^= 1 << rng.below(8);
            }
        }
        1 => {
            for _ in 0..1 + rng.below(4) {
                let at = pos(rng, out.len());
                out[at] = INTERESTING[rng.below(INTERESTING.len())];
            }
        }
        2 => {
            let at = rng.below(out.len());
            out.truncate(at);
        }
        3 => {
            let at = rng.below(out.len());
            let len = (1 + rng.below(64)).min(out.len() - at);
            out.drain(at..at + len);
        }
        4 => {
            let at = rng.below(out.len());
            let len = (1 + rng.below(64)).min(out.len() - at);
            let copy = out[at..at + len].to_vec();
            let to = rng.below(out.len());
            out.splice(to..to, copy);
        }
        _ => {
            // Replace a run of digits with an extreme number: counts, indices, offsets.
            let starts: Vec<usize> = (0..out.len())
                .filter(|&i| out[i].is_ascii_digit() && (i == 0 || !out[i - 1].is_ascii_digit()))
                .collect();
            if starts.is_empty() {
                return mutate(rng, bytes);
            }
            let at = starts[rng.below(starts.len())];
            let end = (at..out.len())
                .find(|&i| !out[i].is_ascii_digit())
                .unwrap_or(out.len());
            let n = NUMBERS[rng.below(NUMBERS.len())];
            out.splice(at..end, n.bytes());
        }
    }
    out
}

/// A GLB whose JSON chunk is mutated and whose lengths are fixed up again, so the mutation
/// reaches the glTF parser instead of the container check.
fn mutate_glb_json(rng: &mut Rng, bytes: &[u8]) -> Option<Vec<u8>> {
    let u32_at = |at: usize| -> Option<usize> {
        Some(u32::from_le_bytes(bytes.get(at..at + 4)?.try_into().ok()?) as usize)
    };
    let json_len = u32_at(12)?;
    let json = bytes.get(20..20 + json_len)?;
    let rest = bytes.get(20 + json_len..)?;
    let mut json = mutate(rng, json);
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let total = 20 + json.len() + rest.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(rest);
    Some(out)
}

/// Load, bake and write `path` in-process on a thread of its own: a panic or more than
/// `limit` is a failure; an error must be one line.
fn in_process(path: &Path, limit: Duration) -> Result<(), String> {
    let (tx, rx) = mpsc::channel();
    let file = path.to_path_buf();
    std::thread::spawn(move || {
        let result = std::panic::catch_unwind(|| -> Result<Option<String>, celhull::Error> {
            let mut doc = celhull::Document::load(&file)?;
            celhull::bake(&mut doc, &celhull::BakeOptions::default())?;
            let bytes = doc.to_glb()?;
            // What celhull writes it must read back (no NaN in an accessor's min, say).
            Ok(
                celhull::Document::from_slice(&bytes, Path::new("baked.glb"))
                    .err()
                    .map(|e| e.to_string()),
            )
        });
        let _ = tx.send(result);
    });
    match rx.recv_timeout(limit) {
        Err(_) => Err(format!("hangs (over {:.0} s)", limit.as_secs_f64())),
        Ok(Err(_)) => Err("panics".into()),
        Ok(Ok(Err(e))) if e.to_string().contains('\n') => Err(format!("a multi-line error: {e}")),
        Ok(Ok(Ok(Some(e)))) => Err(format!("wrote a file it cannot read back: {e}")),
        Ok(Ok(_)) => Ok(()),
    }
}

/// The command line on `path`: exit 0 with a readable output, or exit 1 with one line and no
/// output (not even a temporary file).
fn command_line(path: &Path, out_dir: &Path) -> Result<(), String> {
    let out = out_dir.join("out.glb");
    let _ = std::fs::remove_file(&out);
    let result = celhull(&[
        "bake",
        path.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-q",
    ]);
    let stderr = String::from_utf8_lossy(&result.stderr).into_owned();
    let leftovers: Vec<PathBuf> = std::fs::read_dir(out_dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with(".celhull-"))
        })
        .collect();
    if !leftovers.is_empty() {
        return Err(format!("left temporary files: {leftovers:?}"));
    }
    match result.status.code() {
        Some(0) => {
            let check = celhull(&["inspect", out.to_str().unwrap()]);
            if check.status.success() {
                Ok(())
            } else {
                Err("exit 0 but the output does not read back".into())
            }
        }
        Some(1) if stderr.lines().count() == 1 && !out.exists() => Ok(()),
        Some(1) if out.exists() => Err(format!("exit 1 but wrote {}", out.display())),
        Some(1) => Err(format!(
            "exit 1 with {} lines: {stderr}",
            stderr.lines().count()
        )),
        other => Err(format!("exit {other:?}: {stderr}")),
    }
}

#[test]
fn mutated_models_never_panic_hang_or_leave_partial_output() {
    let models = all_models();
    assert!(models.len() > 4, "no models to mutate");
    let mut failures = Vec::new();
    let mut cases = 0;
    for (m, model) in models.iter().enumerate() {
        let original = std::fs::read(model).unwrap();
        // The model's folder, copied, so that its buffers, images and MTL still resolve.
        let dir = tempfile::tempdir().unwrap();
        let out_dir = tempfile::tempdir().unwrap();
        if let Some(src) = model.parent() {
            for entry in std::fs::read_dir(src).unwrap().flatten() {
                if entry.path().is_file() {
                    std::fs::copy(entry.path(), dir.path().join(entry.file_name())).unwrap();
                }
            }
        }
        let target = dir.path().join(model.file_name().unwrap());
        // The original first: it must bake, and its time sets what a hang is for its mutants.
        std::fs::write(&target, &original).unwrap();
        let start = std::time::Instant::now();
        if let Err(e) = in_process(&target, ORIGINAL_LIMIT) {
            failures.push(format!("{}: the original fails: {e}", model.display()));
            continue;
        }
        let limit = HANG.max(start.elapsed() * 10);
        let big = original.len() > 1 << 20;
        let (in_proc, cli) = if big { (8, 2) } else { (48, 6) };
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15 ^ (m as u64 + 1));
        for k in 0..in_proc + cli {
            let mutated = if original.starts_with(b"glTF") && rng.below(2) == 0 {
                mutate_glb_json(&mut rng, &original).unwrap_or_else(|| mutate(&mut rng, &original))
            } else {
                mutate(&mut rng, &original)
            };
            std::fs::write(&target, &mutated).unwrap();
            let result = if k < in_proc {
                in_process(&target, limit)
            } else {
                command_line(&target, out_dir.path())
            };
            cases += 1;
            if let Err(e) = result {
                let keep =
                    std::env::temp_dir().join(format!("celhull-mutant-{}-{k}", label(model)));
                let _ = std::fs::write(&keep, &mutated);
                failures.push(format!(
                    "{} mutant {k} ({}): {e}",
                    model.display(),
                    keep.display()
                ));
            }
        }
    }
    eprintln!("{cases} mutants of {} models", models.len());
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
