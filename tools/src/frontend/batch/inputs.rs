//! Inputs of a batch: files, folders (read recursively) and globs (expanded by celhull itself,
//! since Windows shells do not), each with the path it takes under `--out-dir`.

use std::collections::BTreeSet;
use std::path::{Component, Path, PathBuf};

/// The extensions a folder or a glob picks up.
pub const MODEL_EXTENSIONS: &[&str] = &["gltf", "glb", "obj", "vrm"];

/// One input file and where it goes below `--out-dir`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Found {
    /// The file.
    pub path: PathBuf,
    /// Its path relative to the folder or glob it was found through (its name for a file).
    pub relative: PathBuf,
}

/// Whether `path` has one of the [`MODEL_EXTENSIONS`].
pub fn is_model(path: &Path) -> bool {
    MODEL_EXTENSIONS.contains(&crate::asset::read::extension(path).as_str())
}

/// Expand `args` in order (each folder's and glob's files sorted), leaving out files found
/// twice, hidden files and folders, and anything under `skip` (the output folder). A name
/// that is neither a file, a folder nor a glob is kept, so that its bake fails with the
/// reason. Errors: a bad glob, or a folder or glob with no model in it.
pub fn expand(args: &[String], skip: Option<&Path>) -> Result<Vec<Found>, String> {
    let skip = skip.and_then(|s| s.canonicalize().ok());
    let mut seen = BTreeSet::new();
    let mut found = Vec::new();
    for arg in args {
        let path = PathBuf::from(arg);
        let mut here = Vec::new();
        if path.is_dir() {
            walk(&path, &path, skip.as_deref(), &mut here);
            if here.is_empty() {
                return Err(format!(
                    "{arg}: a directory with no .gltf, .glb, .obj or .vrm file in it"
                ));
            }
        } else if !path.exists() && arg.contains(['*', '?', '[']) {
            let base = glob_base(arg);
            let matches = glob::glob_with(
                arg,
                glob::MatchOptions {
                    require_literal_separator: true,
                    ..Default::default()
                },
            )
            .map_err(|e| format!("{arg}: bad glob: {e}"))?;
            for m in matches.flatten() {
                if m.is_dir() {
                    walk(&m, &base, skip.as_deref(), &mut here);
                } else if is_model(&m) && !hidden(&m, &base) {
                    here.push(Found {
                        relative: relative_to(&m, &base),
                        path: m,
                    });
                }
            }
            if here.is_empty() {
                return Err(format!("{arg}: matches no .gltf, .glb, .obj or .vrm file"));
            }
            here.sort_by(|a, b| a.path.cmp(&b.path));
        } else {
            let name = path.file_name().map(PathBuf::from).unwrap_or_default();
            here.push(Found {
                path,
                relative: name,
            });
        }
        for f in here {
            // By absolute path, not canonical: no system calls per file (a file reached twice
            // through a symlink is baked twice, or refused if both would write one output).
            let id = std::path::absolute(&f.path).unwrap_or_else(|_| f.path.clone());
            if seen.insert(id) {
                found.push(f);
            }
        }
    }
    Ok(found)
}

/// The folders of a glob before its first component with a wildcard.
fn glob_base(pattern: &str) -> PathBuf {
    let mut base = PathBuf::new();
    for c in Path::new(pattern).components() {
        if c.as_os_str().to_string_lossy().contains(['*', '?', '[']) {
            break;
        }
        base.push(c);
    }
    if base.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        base
    }
}

fn relative_to(path: &Path, base: &Path) -> PathBuf {
    let stripped = path
        .strip_prefix(base)
        .or_else(|_| path.strip_prefix(base.strip_prefix("./").unwrap_or(base)))
        .map(Path::to_path_buf)
        .unwrap_or_else(|_| path.file_name().map(PathBuf::from).unwrap_or_default());
    // Never let a mirrored path climb out of the output folder.
    stripped
        .components()
        .filter(|c| matches!(c, Component::Normal(_)))
        .collect()
}

fn hidden(path: &Path, base: &Path) -> bool {
    relative_to(path, base)
        .components()
        .any(|c| c.as_os_str().to_string_lossy().starts_with('.'))
}

/// Every model file under `dir`, sorted by path (symlinked folders are not followed).
fn walk(dir: &Path, base: &Path, skip: Option<&Path>, out: &mut Vec<Found>) {
    let mut stack = vec![dir.to_path_buf()];
    let mut files = Vec::new();
    while let Some(d) = stack.pop() {
        // The output folder inside an input folder (not the input folder itself: outputs
        // there are refused as overwriting their inputs).
        if d != dir && skip.is_some_and(|s| d.canonicalize().is_ok_and(|c| c == s)) {
            continue;
        }
        for entry in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            if entry.file_name().to_string_lossy().starts_with('.') {
                continue;
            }
            let p = entry.path();
            match entry.file_type() {
                Ok(t) if t.is_dir() => stack.push(p),
                Ok(_) if is_model(&p) && p.is_file() => files.push(p),
                _ => {}
            }
        }
    }
    files.sort();
    out.extend(files.into_iter().map(|p| Found {
        relative: relative_to(&p, base),
        path: p,
    }));
}

/// Whether `a` and `b` are the same existing file (the same device and inode on Unix).
pub fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        matches!((std::fs::metadata(a), std::fs::metadata(b)), (Ok(x), Ok(y)) if x.dev() == y.dev() && x.ino() == y.ino())
    }
    #[cfg(not(unix))]
    {
        matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
    }
}

/// Where `found` goes under `out_dir`: the same relative path, `suffix` before the extension,
/// and `.glb` for inputs celhull cannot write back in their own format (OBJ).
pub fn output_path(found: &Found, out_dir: &Path, suffix: &str) -> PathBuf {
    let ext = crate::asset::read::extension(&found.path);
    let keeps_name = match ext.as_str() {
        "glb" | "gltf" | "vrm" => true,
        "obj" => false,
        // A tool's own name for GLB or glTF: kept when the content says which.
        _ => crate::asset::load::sniff(&found.path).is_ok_and(|c| {
            crate::asset::write::Format::for_output(&found.path, &found.path, c).is_some()
        }),
    };
    let ext = if keeps_name { ext } else { "glb".to_string() };
    let stem = found
        .relative
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = format!("{stem}{suffix}.{ext}");
    out_dir.join(found.relative.with_file_name(name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folders_globs_and_files_mirror_their_paths() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        for f in [
            "a.glb",
            "sub/b.gltf",
            "sub/deeper/c.obj",
            "sub/notes.txt",
            ".hidden/d.glb",
        ] {
            std::fs::create_dir_all(d.join(f).parent().unwrap()).unwrap();
            std::fs::write(d.join(f), "x").unwrap();
        }
        let s = |p: &Path| p.to_string_lossy().into_owned();
        let found = expand(&[s(d)], None).unwrap();
        let rel: Vec<_> = found.iter().map(|f| s(&f.relative)).collect();
        assert_eq!(rel, ["a.glb", "sub/b.gltf", "sub/deeper/c.obj"]);
        let globbed = expand(
            &[format!("{}/sub/**/*.obj", s(d)), s(&d.join("a.glb"))],
            None,
        )
        .unwrap();
        let rel: Vec<_> = globbed.iter().map(|f| s(&f.relative)).collect();
        assert_eq!(rel, ["deeper/c.obj", "a.glb"]);
        assert_eq!(
            output_path(&globbed[0], Path::new("out"), ".outlined"),
            Path::new("out/deeper/c.outlined.glb")
        );
        assert_eq!(
            output_path(&found[1], Path::new("out"), ""),
            Path::new("out/sub/b.gltf")
        );
        // Found twice: once; the output folder is skipped.
        let twice = expand(&[s(d), s(&d.join("a.glb"))], Some(&d.join("sub"))).unwrap();
        assert_eq!(twice.len(), 1);
        assert!(expand(&[format!("{}/*.fbx", s(d))], None).is_err());
        assert!(expand(&[format!("{}/[x", s(d))], None).is_err());
    }
}
