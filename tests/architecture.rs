//! The layout the README's "Architecture" section promises, checked on the sources: the
//! library's root declares a handful of layer modules, every import between them points down
//! the layer table, no two modules of one layer import each other in a circle, and no source
//! file or function grows past the size a reader can hold (files: 700 lines before their tests;
//! functions: 80 lines, unless a comment says why it is long).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The library's layers, bottom first, each with the layers it may import.
const LAYERS: &[(&str, &[&str])] = &[
    ("error", &[]),
    ("asset", &["error"]),
    ("settings", &["error"]),
    ("hull", &["error", "asset", "settings"]),
    ("bake", &["error", "asset", "settings", "hull"]),
    ("frontend", &["error", "asset", "settings", "hull", "bake"]),
];

const MAX_ROOT_MODULES: usize = 12;
const MAX_FILE_LINES: usize = 700;
const MAX_FUNCTION_LINES: usize = 80;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tools/ has a parent")
        .to_path_buf()
}

fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let path = entry.expect("readable folder entry").path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

/// The module path of a file under `src` (`hull/cutout/mod.rs` -> ["hull", "cutout"]).
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).expect("file under src");
    let mut parts: Vec<String> = rel
        .with_extension("")
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

/// The source before its `#[cfg(test)]` module, with comments and the contents of string
/// and character literals blanked (lines kept), so that braces and paths are only code.
fn code_of(text: &str) -> String {
    let end = text
        .lines()
        .position(|l| l.starts_with("#[cfg(test)]"))
        .unwrap_or(usize::MAX);
    let head: Vec<&str> = text.lines().take(end).collect();
    blank_literals(&head.join("\n"))
}

fn blank_literals(src: &str) -> String {
    let b: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let next = b.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < b.len() && b[i] != '\n' {
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            i += 2;
            while i + 1 < b.len() && !(b[i] == '*' && b[i + 1] == '/') {
                if b[i] == '\n' {
                    out.push('\n');
                }
                i += 1;
            }
            i += 2;
        } else if c == 'r' && (next == Some('"') || next == Some('#')) && !ident_before(&b, i) {
            // Raw string: r"..." or r#"..."#.
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            j += 1;
            while j < b.len() {
                if b[j] == '"' && (0..hashes).all(|k| b.get(j + 1 + k) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                if b[j] == '\n' {
                    out.push('\n');
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c == '"' {
            i += 1;
            while i < b.len() && b[i] != '"' {
                if b[i] == '\\' {
                    i += 1;
                }
                if b.get(i) == Some(&'\n') {
                    out.push('\n');
                }
                i += 1;
            }
            out.push_str("\"\"");
            i += 1;
        } else if c == '\'' {
            // A character literal ('x', '\n', '\u{7f}'), not a lifetime ('a).
            let close = if next == Some('\\') {
                (i + 2..b.len().min(i + 12)).find(|&k| b[k] == '\'')
            } else {
                (b.get(i + 2) == Some(&'\'')).then_some(i + 2)
            };
            match close {
                Some(k) => {
                    out.push_str("' '");
                    i = k + 1;
                }
                None => {
                    out.push(c);
                    i += 1;
                }
            }
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

fn ident_before(b: &[char], i: usize) -> bool {
    i > 0 && (b[i - 1].is_alphanumeric() || b[i - 1] == '_')
}

/// Every `crate::a::b::...` path in `code`, with `use crate::a::{b, c::d}` groups expanded,
/// as lists of their lower-case segments.
fn crate_paths(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(at) = rest.find("crate::") {
        let before = &rest[..at];
        rest = &rest[at + "crate::".len()..];
        if before.ends_with(|c: char| c.is_alphanumeric() || c == '_') {
            continue;
        }
        expand(rest, Vec::new(), &mut out);
    }
    out
}

fn expand(text: &str, prefix: Vec<String>, out: &mut Vec<Vec<String>>) {
    let mut path = prefix;
    let mut t = text;
    loop {
        let len = t
            .find(|c: char| !(c.is_alphanumeric() || c == '_'))
            .unwrap_or(t.len());
        if len == 0 {
            break;
        }
        path.push(t[..len].to_string());
        t = &t[len..];
        if let Some(r) = t.strip_prefix("::") {
            t = r.trim_start();
            if let Some(group) = t.strip_prefix('{') {
                for item in split_group(group) {
                    expand(item.trim(), path.clone(), out);
                }
                return;
            }
        } else {
            break;
        }
    }
    out.push(path);
}

/// The top-level items of a `{...}` group (its text after the `{`).
fn split_group(group: &str) -> Vec<&str> {
    let mut items = Vec::new();
    let (mut depth, mut start) = (0usize, 0usize);
    for (i, c) in group.char_indices() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => {
                items.push(&group[start..i]);
                return items;
            }
            '}' => depth -= 1,
            ',' if depth == 0 => {
                items.push(&group[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    items
}

struct Library {
    src: PathBuf,
    /// Per file: its module path and its code (tests, comments and literals removed).
    files: Vec<(Vec<String>, PathBuf, String)>,
}

fn library() -> Library {
    let src = repo().join("tools/src");
    let files = rust_files(&src)
        .into_iter()
        .filter(|f| !f.starts_with(src.join("bin")) && !f.ends_with("main.rs"))
        .map(|f| {
            let text = std::fs::read_to_string(&f).expect("readable source");
            (module_of(&src, &f), f.clone(), code_of(&text))
        })
        .collect();
    Library { src, files }
}

/// The modules the library's root declares.
fn root_modules(lib: &Library) -> Vec<String> {
    let text = std::fs::read_to_string(lib.src.join("lib.rs")).expect("lib.rs");
    text.lines()
        .filter_map(|l| {
            let l = l.trim();
            let l = l.strip_prefix("pub ").unwrap_or(l);
            l.strip_prefix("mod ")?
                .strip_suffix(';')
                .map(str::to_string)
        })
        .collect()
}

#[test]
fn the_root_declares_only_the_layers() {
    let lib = library();
    let mut declared = root_modules(&lib);
    assert!(
        declared.len() <= MAX_ROOT_MODULES,
        "the crate root declares {} modules, more than {MAX_ROOT_MODULES}: {declared:?}",
        declared.len()
    );
    declared.sort();
    let mut layers: Vec<String> = LAYERS.iter().map(|(l, _)| l.to_string()).collect();
    layers.sort();
    assert_eq!(
        declared, layers,
        "the root's modules and the layer table of tests/architecture.rs (and the README's Architecture section) disagree"
    );
}

#[test]
fn imports_point_down_the_layers() {
    let lib = library();
    let allowed: BTreeMap<&str, &[&str]> = LAYERS.iter().copied().collect();
    let mut wrong = BTreeSet::new();
    for (module, file, code) in &lib.files {
        let Some(layer) = module.first() else {
            continue; // lib.rs: declarations and re-exports
        };
        let may = allowed
            .get(layer.as_str())
            .unwrap_or_else(|| panic!("{}: module {layer} is in no layer", file.display()));
        for path in crate_paths(code) {
            let target = &path[0];
            if target == layer {
                continue;
            }
            if !allowed.contains_key(target.as_str()) {
                // `crate::Document` and friends are the root's re-exports for users: inside
                // the library they would hide which layer is used.
                wrong.insert(format!(
                    "{}: crate::{} is not a layer (name the layer's own path)",
                    file.display(),
                    path.join("::")
                ));
            } else if !may.contains(&target.as_str()) {
                wrong.insert(format!(
                    "{}: {layer} imports crate::{}, a layer above it",
                    file.display(),
                    path.join("::")
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "imports against the layers:\n{}", {
        let v: Vec<String> = wrong.into_iter().collect();
        v.join("\n")
    });
}

/// The arrows between the modules one level inside each layer (`hull::offset` ->
/// `hull::emit`), from `crate::` and `super::` paths.
fn inner_arrows(lib: &Library) -> BTreeMap<String, BTreeSet<String>> {
    let mut arrows: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (module, _, code) in &lib.files {
        if module.len() < 2 {
            continue;
        }
        let me = format!("{}::{}", module[0], module[1]);
        let mut targets = crate_paths(code);
        // super:: from a file two or more levels deep names a sibling of its parent.
        let mut rest = code.as_str();
        while let Some(at) = rest.find("super::") {
            rest = &rest[at + "super::".len()..];
            let parent = if module.len() >= 2 {
                module[..module.len() - 1].to_vec()
            } else {
                Vec::new()
            };
            let mut found = Vec::new();
            expand(rest, parent, &mut found);
            targets.extend(found);
        }
        for path in targets {
            if path.len() >= 2 && path[0] == module[0] {
                let target = format!("{}::{}", path[0], path[1]);
                let is_module = path[1].chars().all(|c| c.is_lowercase() || c == '_');
                if target != me && is_module {
                    arrows.entry(me.clone()).or_default().insert(target);
                }
            }
        }
    }
    arrows
}

#[test]
fn no_circles_inside_a_layer() {
    let lib = library();
    let arrows = inner_arrows(&lib);
    // A module is in a circle when it can reach itself.
    let mut circles = Vec::new();
    for start in arrows.keys() {
        let mut seen = BTreeSet::new();
        let mut stack: Vec<&String> = arrows[start].iter().collect();
        while let Some(m) = stack.pop() {
            if m == start {
                circles.push(start.clone());
                break;
            }
            if seen.insert(m.clone())
                && let Some(next) = arrows.get(m)
            {
                stack.extend(next.iter());
            }
        }
    }
    assert!(
        circles.is_empty(),
        "modules in an import circle: {circles:?}\narrows: {arrows:#?}"
    );
}

/// The sources of every crate of the workspace (the library, the player, the Python binding).
fn sources_of_all_crates() -> Vec<PathBuf> {
    let root = repo();
    ["tools/src", "player/src", "tools/python/src"]
        .iter()
        .flat_map(|dir| rust_files(&root.join(dir)))
        .collect()
}

#[test]
fn no_source_file_is_over_700_lines_before_its_tests() {
    let mut long = Vec::new();
    for file in sources_of_all_crates() {
        let text = std::fs::read_to_string(&file).expect("readable source");
        let lines = text
            .lines()
            .position(|l| l.starts_with("#[cfg(test)]"))
            .unwrap_or_else(|| text.lines().count());
        if lines > MAX_FILE_LINES {
            long.push(format!("{}: {lines} lines", file.display()));
        }
    }
    assert!(
        long.is_empty(),
        "files over {MAX_FILE_LINES} lines before their tests (split them along their seams):\n{}",
        long.join("\n")
    );
}

/// Every function of `code` longer than `MAX_FUNCTION_LINES`: (first line, name, lines).
fn long_functions(code: &str) -> Vec<(usize, String, usize)> {
    let lines: Vec<&str> = code.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let Some(name) = fn_name(line) else {
            continue;
        };
        let (mut depth, mut opened) = (0i32, false);
        let mut end = None;
        'scan: for (j, l) in lines.iter().enumerate().skip(i) {
            for c in l.chars() {
                match c {
                    '{' => {
                        depth += 1;
                        opened = true;
                    }
                    '}' => depth -= 1,
                    ';' if !opened => break 'scan, // a declaration without a body
                    _ => {}
                }
                if opened && depth == 0 {
                    end = Some(j);
                    break 'scan;
                }
            }
        }
        if let Some(end) = end
            && end - i + 1 > MAX_FUNCTION_LINES
        {
            out.push((i, name, end - i + 1));
        }
    }
    out
}

fn fn_name(line: &str) -> Option<String> {
    let mut t = line.trim_start();
    for prefix in [
        "pub(crate) ",
        "pub(super) ",
        "pub ",
        "const ",
        "async ",
        "unsafe ",
    ] {
        t = t.strip_prefix(prefix).unwrap_or(t);
    }
    let rest = t.strip_prefix("fn ")?;
    let len = rest.find(|c: char| !(c.is_alphanumeric() || c == '_'))?;
    Some(rest[..len].to_string())
}

/// Whether the comments right above line `at` of `text` (doc or plain, attributes skipped),
/// or those that open its body, say why the function is long.
fn says_why_long(text: &[&str], at: usize) -> bool {
    let is_comment = |l: &&&str| l.trim_start().starts_with("//");
    let above = text[..at]
        .iter()
        .rev()
        .take_while(|l| is_comment(l) || l.trim_start().starts_with("#["));
    let body_start = (at..text.len())
        .find(|&i| text[i].trim_end().ends_with('{'))
        .map_or(text.len(), |i| i + 1);
    let opening = text[body_start.min(text.len())..]
        .iter()
        .take_while(is_comment);
    above.chain(opening).any(|l| {
        l.split(|c: char| !c.is_alphanumeric())
            .any(|w| w.eq_ignore_ascii_case("long"))
    })
}

#[test]
fn long_functions_say_why() {
    let mut unexplained = Vec::new();
    for file in sources_of_all_crates() {
        let text = std::fs::read_to_string(&file).expect("readable source");
        let raw: Vec<&str> = text.lines().collect();
        for (at, name, len) in long_functions(&code_of(&text)) {
            if !says_why_long(&raw, at) {
                unexplained.push(format!(
                    "{}:{}: fn {name}, {len} lines",
                    file.display(),
                    at + 1
                ));
            }
        }
    }
    assert!(
        unexplained.is_empty(),
        "functions over {MAX_FUNCTION_LINES} lines with no comment saying why they are long (split them into named steps, or say why):\n{}",
        unexplained.join("\n")
    );
}

#[test]
fn the_checks_see_what_they_check() {
    // The scanners themselves, on code whose answer is known, so that a broken scanner cannot
    // pass the checks above by seeing nothing.
    let code = code_of(
        "use crate::asset::{document::Document, uri};\nuse crate::hull::emit;\n// crate::bake in a comment\nlet s = \"crate::frontend\";\nlet c = '{';\n",
    );
    let paths: Vec<String> = crate_paths(&code).iter().map(|p| p.join("::")).collect();
    assert_eq!(
        paths,
        ["asset::document::Document", "asset::uri", "hull::emit"]
    );
    let body: String = (0..90).map(|_| "    x();\n").collect();
    let long = format!("fn short() {{ '}}'; }}\n/// Long because.\npub fn big() {{\n{body}}}\n");
    assert_eq!(
        long_functions(&code_of(&long)),
        [(2, "big".to_string(), 92)]
    );
    let raw: Vec<&str> = long.lines().collect();
    assert!(says_why_long(&raw, 2));
    assert!(!says_why_long(&raw, 0));
}
