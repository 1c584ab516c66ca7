//! `celhull.toml`: settings for many files in one place. Top-level keys are defaults for every
//! file; each `[[rule]]` table sets options for the files (`files`, a path glob relative to the
//! config's folder), meshes (`meshes`) and materials (`materials`) it matches, or leaves them
//! without a hull (`exclude = true`). Later rules win, and command-line flags win over the file.
//! Every key is an [`OptionSet`] key (the bake flags without `--`), so a new bake setting is a
//! config key with no change here.
//!
//! ```toml
//! width-frac = 0.004          # defaults for every file
//!
//! [[rule]]
//! files = "**/props/**"
//! width = 0.01
//!
//! [[rule]]
//! materials = ["Eye*", "Mouth*"]
//! exclude = true
//! ```

use crate::settings::options::{BakeOptions, FILE_KEYS, Layer, MESH_KEYS, OptionSet, Source};
use serde::Deserialize;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// The config file's name, looked for in the working folder and its parents.
pub const FILE_NAME: &str = "celhull.toml";

/// Config files larger than this are refused before reading.
const MAX_CONFIG_SIZE: u64 = 16 << 20;

/// A parsed `celhull.toml`.
#[derive(Debug, Clone)]
pub struct Config {
    /// The file it was read from.
    pub path: PathBuf,
    /// The folder `files` globs are relative to (the file's own, absolute).
    pub dir: PathBuf,
    /// The top-level settings, if any.
    pub defaults: Option<Layer>,
    /// The `[[rule]]` tables, in file order.
    pub rules: Vec<Rule>,
}

/// One `[[rule]]` table.
#[derive(Debug, Clone)]
pub struct Rule {
    /// Only files whose path (relative to the config's folder) matches one of these; a pattern
    /// without `/` matches the file name in any folder (any file when empty).
    pub files: Vec<glob::Pattern>,
    /// What it sets where it matches (its mesh and material selectors, `exclude` and settings).
    pub layer: Layer,
}

/// A config error: the file, the place and the key, and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    /// The config file.
    pub file: PathBuf,
    /// 1-based line (0 when the error has no place, such as an unreadable file).
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// The key, when the error is about one.
    pub key: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file.display())?;
        if self.line > 0 {
            write!(f, ":{}:{}", self.line, self.column)?;
        }
        if let Some(key) = &self.key {
            write!(f, ": {key}")?;
        }
        write!(f, ": {}", self.message.replace(['\n', '\r'], " "))
    }
}

impl std::error::Error for ConfigError {}

/// Keys of a rule that select what it applies to, rather than set an option.
const SELECTORS: &[&str] = &["files", "meshes", "materials", "exclude"];

/// Path globs: `*` and `?` stay inside one folder name, `**` spans folders.
const PATH_MATCH: glob::MatchOptions = glob::MatchOptions {
    case_sensitive: true,
    require_literal_separator: true,
    require_literal_leading_dot: false,
};

impl Config {
    /// The `celhull.toml` in `start` or the nearest parent that has one (named relative to
    /// `start` when it is there, so that messages stay short).
    pub fn find(start: &Path) -> Option<PathBuf> {
        let here = start.join(FILE_NAME);
        if here.is_file() {
            return Some(here);
        }
        let start = std::path::absolute(if start.as_os_str().is_empty() {
            Path::new(".")
        } else {
            start
        })
        .ok()?;
        start
            .ancestors()
            .map(|d| d.join(FILE_NAME))
            .find(|p| p.is_file())
    }

    /// Read and check a config file.
    pub fn load(path: &Path) -> Result<Config, ConfigError> {
        let whole = |message: String| ConfigError {
            file: path.to_path_buf(),
            line: 0,
            column: 0,
            key: None,
            message,
        };
        let meta = std::fs::metadata(path).map_err(|e| whole(format!("cannot read: {e}")))?;
        if meta.len() > MAX_CONFIG_SIZE {
            return Err(whole(format!(
                "{} bytes is too large for a config",
                meta.len()
            )));
        }
        let text = std::fs::read_to_string(path).map_err(|e| whole(format!("cannot read: {e}")))?;
        Config::parse(&text, path)
    }

    /// Parse config text; `path` names it in errors and anchors `files` globs.
    pub fn parse(text: &str, path: &Path) -> Result<Config, ConfigError> {
        let at = |span: Range<usize>, key: Option<&str>, message: String| {
            error_at(text, path, span, key, message)
        };
        let root = DeTable::parse(text).map_err(|e| {
            at(
                e.span().unwrap_or(0..0),
                None,
                e.message().trim().to_string(),
            )
        })?;
        let dir = std::path::absolute(path)
            .ok()
            .and_then(|p| p.parent().map(Path::to_path_buf))
            .unwrap_or_default();
        let (defaults, rule_tables) = split_rules(root.get_ref(), &at)?;
        let defaults = match defaults.iter().map(|(k, _)| k.span().start).min() {
            None => None,
            Some(first) => {
                let set = settings(text, path, defaults, &[])?;
                Some(Layer::everywhere(
                    Source::ConfigDefaults {
                        file: path.to_path_buf(),
                        line: line_column(text, first).0,
                    },
                    set,
                ))
            }
        };
        let mut rules = Vec::new();
        for (i, (span, table)) in rule_tables.into_iter().enumerate() {
            rules.push(rule(text, path, i, span, table)?);
        }
        Ok(Config {
            path: path.to_path_buf(),
            dir,
            defaults,
            rules,
        })
    }

    /// The layers that apply to `input`, in order: the defaults, then every rule whose `files`
    /// match it.
    pub fn layers_for(&self, input: &Path) -> Vec<Layer> {
        let absolute = std::path::absolute(input).unwrap_or_else(|_| input.to_path_buf());
        let relative = absolute
            .strip_prefix(&self.dir)
            .map(Path::to_path_buf)
            .unwrap_or_else(|_| absolute.clone());
        let name = relative.file_name().map(PathBuf::from).unwrap_or_default();
        let matches = |p: &glob::Pattern| {
            let subject = if p.as_str().contains('/') {
                &relative
            } else {
                &name
            };
            p.matches_path_with(subject, PATH_MATCH)
        };
        self.defaults
            .iter()
            .cloned()
            .chain(
                self.rules
                    .iter()
                    .filter(|r| r.files.is_empty() || r.files.iter().any(matches))
                    .map(|r| r.layer.clone()),
            )
            .collect()
    }
}

/// The options for `input`: `base`, with the config's layers for it (if any) and then the
/// command line's settings laid over it.
pub fn options_for(
    config: Option<&Config>,
    input: &Path,
    base: &BakeOptions,
    command_line: &OptionSet,
) -> BakeOptions {
    let mut options = base.clone();
    if let Some(config) = config {
        options.layers.extend(config.layers_for(input));
    }
    if !command_line.is_empty() {
        options
            .layers
            .push(Layer::everywhere(Source::CommandLine, command_line.clone()));
    }
    options
}

/// The base options of a command line (or a binding's call): its exclusion globs, with its
/// settings checked once, before any file is read ([`options_for`] lays them over per file).
/// The error names the flag (`--exclude-material "[": ...`, `--width -1: ...`).
pub fn command_line_base(
    command_line: &OptionSet,
    exclude_materials: &[String],
    exclude_meshes: &[String],
) -> Result<BakeOptions, String> {
    let globs = |patterns: &[String], flag: &str| {
        patterns
            .iter()
            .map(|p| glob::Pattern::new(p).map_err(|e| format!("{flag} {p:?}: {e}")))
            .collect::<Result<Vec<_>, String>>()
    };
    let base = BakeOptions {
        exclude_materials: globs(exclude_materials, "--exclude-material")?,
        exclude_meshes: globs(exclude_meshes, "--exclude-mesh")?,
        ..BakeOptions::default()
    };
    options_for(None, Path::new(""), &base, command_line).check()?;
    Ok(base)
}

/// A config error at `span` of `text` (its start gives the line and column).
fn error_at(
    text: &str,
    path: &Path,
    span: Range<usize>,
    key: Option<&str>,
    message: String,
) -> ConfigError {
    let (line, column) = line_column(text, span.start);
    ConfigError {
        file: path.to_path_buf(),
        line,
        column,
        key: key.map(str::to_string),
        message,
    }
}

/// Split the root table into the top-level defaults and the `[[rule]]` tables (with their
/// places), in file order.
#[allow(clippy::type_complexity)]
fn split_rules<'i>(
    root: &DeTable<'i>,
    at: &impl Fn(Range<usize>, Option<&str>, String) -> ConfigError,
) -> Result<(DeTable<'i>, Vec<(Range<usize>, DeTable<'i>)>), ConfigError> {
    let mut defaults = DeTable::new();
    let mut rule_tables = Vec::new();
    for (key, value) in root.iter() {
        if key.get_ref() != "rule" {
            defaults.insert(key.clone(), value.clone());
            continue;
        }
        let DeValue::Array(list) = value.get_ref() else {
            return Err(at(
                value.span(),
                Some("rule"),
                "expected [[rule]] tables".into(),
            ));
        };
        for item in list.iter() {
            let DeValue::Table(table) = item.get_ref() else {
                return Err(at(
                    item.span(),
                    Some("rule"),
                    "expected [[rule]] tables".into(),
                ));
            };
            rule_tables.push((item.span(), table.clone()));
        }
    }
    Ok((defaults, rule_tables))
}

/// The `i`th `[[rule]]` table (its header at `span`): its selectors taken out and checked, the
/// rest its settings.
fn rule(
    text: &str,
    path: &Path,
    i: usize,
    span: Range<usize>,
    mut table: DeTable,
) -> Result<Rule, ConfigError> {
    let at = |span: Range<usize>, key: Option<&str>, message: String| {
        error_at(text, path, span, key, message)
    };
    let mut take = |name: &str| {
        let key = table.iter().find(|(k, _)| k.get_ref() == name)?.0.clone();
        table.remove(&key).map(|v| (key, v))
    };
    let files = take("files");
    let meshes = take("meshes");
    let materials = take("materials");
    let exclude = take("exclude");
    let header = line_column(text, span.start).0;
    let source = Source::Rule {
        file: path.to_path_buf(),
        index: i + 1,
        line: header,
    };
    let mut selected = Vec::new();
    let mut globs = |entry: Option<(Spanned<std::borrow::Cow<str>>, Spanned<DeValue>)>| {
        let Some((key, value)) = entry else {
            return Ok(Vec::new());
        };
        selected.push(key.get_ref().to_string());
        patterns(&value).map_err(|(span, m)| at(span, Some(key.get_ref()), m))
    };
    let files = globs(files)?;
    let meshes = globs(meshes)?;
    let materials = globs(materials)?;
    let exclude = match exclude {
        None => None,
        Some((_, value)) => Some(
            bool::deserialize(toml::de::ValueDeserializer::from(value.clone())).map_err(|e| {
                at(
                    value.span(),
                    Some("exclude"),
                    e.message().trim().to_string(),
                )
            })?,
        ),
    };
    let set = settings(text, path, table, &selected)?;
    Ok(Rule {
        files,
        layer: Layer {
            source,
            meshes,
            materials,
            exclude,
            set,
        },
    })
}

/// 1-based line and column of byte `at` in `text`.
fn line_column(text: &str, at: usize) -> (usize, usize) {
    let before = &text[..at.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// A glob or a list of globs.
fn patterns(value: &Spanned<DeValue>) -> Result<Vec<glob::Pattern>, (Range<usize>, String)> {
    let one = |v: &Spanned<DeValue>| match v.get_ref() {
        DeValue::String(s) => {
            glob::Pattern::new(s).map_err(|e| (v.span(), format!("bad glob {s:?}: {e}")))
        }
        other => Err((
            v.span(),
            format!(
                "expected a glob or a list of globs, found {}",
                other.type_str()
            ),
        )),
    };
    match value.get_ref() {
        DeValue::Array(list) => list.iter().map(one).collect(),
        _ => one(value).map(|p| vec![p]),
    }
}

/// The bake settings of a table (its selectors taken out), each checked, with errors at the key.
fn settings(
    text: &str,
    path: &Path,
    table: DeTable,
    selectors: &[String],
) -> Result<OptionSet, ConfigError> {
    let at = |span: Range<usize>, key: &str, message: String| {
        error_at(text, path, span, Some(key), message)
    };
    let keys: Vec<(String, Range<usize>, Range<usize>)> = table
        .iter()
        .map(|(k, v)| (k.get_ref().to_string(), k.span(), v.span()))
        .collect();
    let span = keys.iter().map(|k| k.1.start).min().unwrap_or(0)..text.len();
    let set = OptionSet::deserialize(toml::de::Deserializer::from(Spanned::new(span, table)))
        .map_err(|e| {
            let place = e.span().unwrap_or(0..0);
            // The key whose name or value holds the error's place.
            let key = keys
                .iter()
                .find(|(_, k, v)| k.contains(&place.start) || v.contains(&place.start))
                .map(|(name, _, _)| name.as_str());
            let mut message = e.message().trim().to_string();
            if message.starts_with("unknown field") {
                message.push_str(&format!(
                    "; a [[rule]] also takes {}",
                    SELECTORS
                        .iter()
                        .map(|s| format!("`{s}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
            match key {
                Some(key) => at(place, key, message),
                None => at(place, "", message),
            }
        })?;
    for (key, key_span, value_span) in &keys {
        check_key(&set, key, key_span, value_span, selectors, &at)?;
    }
    if set.width.is_some() && set.width_frac.is_some() {
        let place = keys
            .iter()
            .find(|k| k.0 == "width-frac")
            .map_or(0..0, |k| k.1.clone());
        return Err(at(
            place,
            "width-frac",
            "width and width-frac both given; give one".into(),
        ));
    }
    Ok(set)
}

/// Check one key of a table's settings: its value on its own, and that a rule with `meshes`
/// or `materials` (in `selectors`) does not set a key for whole files or meshes.
fn check_key(
    set: &OptionSet,
    key: &str,
    key_span: &Range<usize>,
    value_span: &Range<usize>,
    selectors: &[String],
    at: &impl Fn(Range<usize>, &str, String) -> ConfigError,
) -> Result<(), ConfigError> {
    let check = BakeOptions::default().apply(&set.only(key)).check();
    if let Err(message) = check {
        // The check names the flag and the value first ("--width -1: ..."): keep the reason.
        let reason = message
            .split_once(": ")
            .map_or(message.as_str(), |(_, r)| r);
        return Err(at(value_span.clone(), key, reason.to_string()));
    }
    let scope = if selectors.iter().any(|s| s == "materials") {
        Some((
            "materials",
            MESH_KEYS.iter().chain(FILE_KEYS).collect::<Vec<_>>(),
        ))
    } else if selectors.iter().any(|s| s == "meshes") {
        Some(("meshes", FILE_KEYS.iter().collect()))
    } else {
        None
    };
    if let Some((selector, whole)) = scope
        && whole.iter().any(|k| **k == key)
    {
        let what = if FILE_KEYS.contains(&key) {
            "whole files"
        } else {
            "whole meshes"
        };
        return Err(at(
            key_span.clone(),
            key,
            format!("applies to {what}; a rule with `{selector}` cannot set it"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Config, ConfigError> {
        Config::parse(text, Path::new("/p/celhull.toml"))
    }

    #[test]
    fn a_command_line_base_checks_its_settings_and_globs() {
        let set = OptionSet {
            width: Some(0.01),
            ..Default::default()
        };
        let base = command_line_base(&set, &["Eye*".into()], &[]).unwrap();
        assert_eq!(base.exclude_materials.len(), 1);
        assert!(
            base.layers.is_empty(),
            "the settings are laid over per file"
        );
        let bad = command_line_base(&set, &["[".into()], &[]).unwrap_err();
        assert!(bad.starts_with("--exclude-material \"[\""), "{bad}");
        let negative = OptionSet {
            width: Some(-1.0),
            ..Default::default()
        };
        let bad = command_line_base(&negative, &[], &[]).unwrap_err();
        assert!(bad.starts_with("--width -1"), "{bad}");
    }

    #[test]
    fn rules_match_files_meshes_and_materials_in_order() {
        let c = parse(
            "width-frac = 0.004\n\n[[rule]]\nfiles = \"**/props/**\"\nwidth = 0.01\n\n[[rule]]\nmaterials = \"Eye*\"\nexclude = true\n\n[[rule]]\nfiles = \"*.obj\"\nmeshes = [\"Body\"]\ncolor = \"#ff0000\"\n",
        )
        .unwrap();
        assert_eq!(c.rules.len(), 3);
        let prop = c.layers_for(Path::new("/p/a/props/chair.glb"));
        assert_eq!(prop.len(), 3, "defaults, the props rule and the eye rule");
        let o = BakeOptions {
            layers: prop,
            ..Default::default()
        };
        let part = o.for_part(Some("Chair"), Some("Wood"));
        assert_eq!(part.width, crate::settings::options::Width::Absolute(0.01));
        assert_eq!(
            part.set_by["width"].to_string(),
            "/p/celhull.toml:3 (rule 1)"
        );
        assert!(part.excluded.is_none());
        let eye = o.for_part(Some("Chair"), Some("EyeL"));
        assert!(eye.excluded.unwrap().contains("rule 2"));
        // The file-wide width stays the defaults' (rule 1 is file-wide too: it wins).
        assert_eq!(
            o.for_file().width,
            crate::settings::options::Width::Absolute(0.01)
        );
        let elsewhere = BakeOptions {
            layers: c.layers_for(Path::new("/p/chair.glb")),
            ..Default::default()
        };
        assert_eq!(
            elsewhere.for_file().width,
            crate::settings::options::Width::Fraction(0.004)
        );
        // A pattern without a slash matches the name in any folder; meshes select by name.
        let obj = BakeOptions {
            layers: c.layers_for(Path::new("/p/deep/x.obj")),
            ..Default::default()
        };
        assert_ne!(obj.for_part(Some("Body"), None).color, obj.for_file().color);
        assert_eq!(obj.for_part(Some("Arm"), None).color, obj.for_file().color);
    }

    #[test]
    fn later_rules_and_the_command_line_win() {
        let c = parse("[[rule]]\nwidth = 0.1\n[[rule]]\nwidth = 0.2\n").unwrap();
        let cli = OptionSet {
            width: Some(0.3),
            ..Default::default()
        };
        let file = options_for(
            Some(&c),
            Path::new("/p/a.glb"),
            &Default::default(),
            &Default::default(),
        );
        assert_eq!(
            file.for_file().width,
            crate::settings::options::Width::Absolute(0.2)
        );
        let both = options_for(Some(&c), Path::new("/p/a.glb"), &Default::default(), &cli);
        assert_eq!(
            both.for_part(None, None).width,
            crate::settings::options::Width::Absolute(0.3)
        );
        assert_eq!(
            both.for_part(None, None).set_by["width"],
            Source::CommandLine
        );
    }

    #[test]
    fn errors_name_the_line_and_the_key() {
        let e = parse("width = 0.1\n\n[[rule]]\nmaterials = \"Eye*\"\nwidht = 2\n").unwrap_err();
        assert_eq!((e.line, e.key.as_deref()), (5, Some("widht")), "{e}");
        assert!(e.message.contains("unknown field"), "{e}");
        let e = parse("[[rule]]\nwidth = -1\n").unwrap_err();
        assert_eq!((e.line, e.key.as_deref()), (2, Some("width")), "{e}");
        let e = parse("\n[[rule]]\nwidth = \"wide\"\n").unwrap_err();
        assert_eq!((e.line, e.key.as_deref()), (3, Some("width")), "{e}");
        let e = parse("[[rule]]\nfiles = \"[oops\"\n").unwrap_err();
        assert_eq!((e.line, e.key.as_deref()), (2, Some("files")), "{e}");
        assert!(e.message.contains("glob"), "{e}");
        let e = parse("[[rule]]\nmaterials = \"x\"\nweld-epsilon = 0.1\n").unwrap_err();
        assert_eq!((e.line, e.key.as_deref()), (3, Some("weld-epsilon")), "{e}");
        let e = parse("color = \"#12\"\n").unwrap_err();
        assert_eq!((e.line, e.key.as_deref()), (1, Some("color")), "{e}");
        let e = parse("width = \n").unwrap_err();
        assert_eq!(e.line, 1, "{e}");
        assert_eq!(e.to_string().split(':').nth(1), Some("1"), "{e}");
    }
}
