//! Bake options: the default and the check of every setting, in one place. The command line
//! and a `celhull.toml` fill [`OptionSet`]s (every field optional); each is a [`Layer`] laid over
//! the base values of [`BakeOptions`] (its defaults, or what code set) where it matches, the
//! later one winning. The bake asks [`BakeOptions::for_file`], [`BakeOptions::for_mesh`] and
//! [`BakeOptions::for_part`] what applies where, and each answer says which layer set what.
//!
//! Adding a setting: a field in [`OptionSet`] (the flag and the config key), one in
//! [`BakeOptions`] with its default, its line in [`BakeOptions::apply`] and, where it is read,
//! in [`MeshOptions`] or [`PartOptions`]. Config rules, provenance, the options digest and
//! `--dry-run` pick it up from there. A setting that applies to whole meshes or files (not to
//! one material) is also named in [`MESH_KEYS`] or [`FILE_KEYS`].

// The values are their own module; these are the paths the bake, the config, the CLI and users
// name them by.
pub use super::resolved::{MeshOptions, PartOptions, SetBy, Source};
pub use super::values::{
    AUTO_DARKEN, AlphaCutout, Channel, DEFAULT_HULL_BUDGET, DEFAULT_MAX_WIDTH_FRAC_OF_PART,
    DEFAULT_SIMPLIFY_HULL, DEFAULT_STRETCH_EDGES, DEFAULT_WIDTH_FRACTION, HullAs, OutlineColor,
    VrmOutline, Weighting, Width,
};
use serde::{Deserialize, Serialize, Serializer};
use serde_json::Value;
use std::fmt;

/// Everything `bake` can be asked to do, with its defaults (`BakeOptions::default()`).
///
/// The plain fields are the base values; [`layers`](BakeOptions::layers) are laid over them,
/// in order, for the meshes and materials each one matches (a `celhull.toml`'s defaults and
/// rules, then the command line). Serialized, it is what the options digest of the cache key
/// hashes (the layers without their sources).
#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "kebab-case")]
pub struct BakeOptions {
    /// Outline width.
    pub width: Width,
    /// Outline colour.
    pub color: OutlineColor,
    /// Where hull primitives go.
    pub hull_as: HullAs,
    /// Weld positions closer than this, in scene units (0: exact matches only).
    pub weld_epsilon: f32,
    /// How faces weigh in a vertex's outline direction.
    pub weighting: Weighting,
    /// Lines at open edges: the tilt of solids' directions at boundaries (1 = 45 degrees) and
    /// whether cards get a rim; 0 turns both off.
    pub stretch_edges: f32,
    /// Read this COLOR_0 channel as a per-vertex width factor (0 = no line there).
    pub width_channel: Option<Channel>,
    /// Give transparent materials (BLEND, and glass: KHR_materials_transmission, _volume,
    /// _diffuse_transmission) a hull too; by default they get none, since the hull would show
    /// through them.
    pub include_transparent: bool,
    /// What hulls of alpha-cutout (MASK) materials do with the cutout.
    pub alpha_cutout: AlphaCutout,
    /// The line on a connected part is at most this fraction of the part's thickness (0: no
    /// limit).
    pub max_width_frac_of_part: f32,
    /// VRM materials with MToon's own outline on: skipped, baked, or baked as MToon draws it.
    pub vrm_outline: VrmOutline,
    /// Simplify hulls where their surface moves by at most this share of the line width (0:
    /// off). Left out of the digest while off, so that outputs baked without it keep theirs.
    #[serde(skip_serializing_if = "is_off")]
    pub simplify_hull: f32,
    /// A hull with more than this many times its body's triangles is simplified (at
    /// [`BUDGET_ERROR`](super::values::BUDGET_ERROR) widths) towards it; 0: no budget. Left
    /// out of the digest at its default.
    #[serde(skip_serializing_if = "is_default_budget")]
    pub hull_budget: f32,
    /// Write `_OUTLINE_OFFSET` (the offset each hull vertex was given) on every hull primitive.
    // Serialized only when on, so that the options digest of every bake without it (and so its
    // cache key and bytes) stays what it was.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub offset_attribute: bool,
    /// Skip materials whose name matches one of these.
    #[serde(serialize_with = "patterns")]
    pub exclude_materials: Vec<glob::Pattern>,
    /// Skip meshes whose name matches one of these.
    #[serde(serialize_with = "patterns")]
    pub exclude_meshes: Vec<glob::Pattern>,
    /// Settings laid over these values where they match, later ones winning.
    pub layers: Vec<Layer>,
}

fn is_off(error: &f32) -> bool {
    *error == 0.0
}

fn is_default_budget(budget: &f32) -> bool {
    *budget == DEFAULT_HULL_BUDGET
}

fn patterns<S: Serializer>(list: &[glob::Pattern], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(list.iter().map(glob::Pattern::as_str))
}

/// Settings that apply to a whole mesh (the weld and the directions see all of its primitives
/// together): a rule that matches materials cannot set them.
pub const MESH_KEYS: &[&str] = &["weld-epsilon", "weighting", "width-channel"];
/// Settings that apply to a whole file: a rule that matches meshes or materials cannot set them.
pub const FILE_KEYS: &[&str] = &["hull-as", "offset-attribute"];

/// A set of settings laid over [`BakeOptions`]' base values for the meshes and materials it
/// matches (a config file's defaults, one of its rules, or the command line). Which files it
/// applies to was decided when the options for a file were put together.
#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "kebab-case")]
pub struct Layer {
    /// Where it comes from (not part of the options digest: moving a rule changes no output).
    #[serde(skip)]
    pub source: Source,
    /// Only meshes whose name matches one of these (any mesh when empty).
    #[serde(serialize_with = "patterns")]
    pub meshes: Vec<glob::Pattern>,
    /// Only primitives whose material's name matches one of these (any when empty).
    #[serde(serialize_with = "patterns")]
    pub materials: Vec<glob::Pattern>,
    /// `Some(true)`: what it matches gets no hull; `Some(false)` undoes an earlier exclusion.
    pub exclude: Option<bool>,
    /// The settings it gives.
    pub set: OptionSet,
}

impl Layer {
    /// A layer that applies everywhere.
    pub fn everywhere(source: Source, set: OptionSet) -> Layer {
        Layer {
            source,
            meshes: Vec::new(),
            materials: Vec::new(),
            exclude: None,
            set,
        }
    }

    /// Whether the layer applies at `at`.
    fn matches(&self, at: &Level) -> bool {
        let name_matches = |patterns: &[glob::Pattern], name: Option<Option<&str>>| match name {
            _ if patterns.is_empty() => true,
            // A selector never matches at a level above the one it selects.
            None => false,
            Some(n) => n.is_some_and(|n| patterns.iter().any(|p| p.matches(n))),
        };
        let (mesh, material) = match *at {
            Level::File => (None, None),
            Level::Mesh(m) => (Some(m), None),
            Level::Part(m, p) => (Some(m), Some(p)),
        };
        name_matches(&self.meshes, mesh) && name_matches(&self.materials, material)
    }
}

/// Where options are asked for.
#[derive(Debug, Clone, Copy)]
enum Level<'a> {
    File,
    Mesh(Option<&'a str>),
    Part(Option<&'a str>, Option<&'a str>),
}

impl Default for BakeOptions {
    fn default() -> Self {
        BakeOptions {
            width: Width::Fraction(DEFAULT_WIDTH_FRACTION),
            color: OutlineColor::Fixed([0.0; 3]),
            hull_as: HullAs::Primitive,
            weld_epsilon: 0.0,
            weighting: Weighting::Angle,
            stretch_edges: DEFAULT_STRETCH_EDGES,
            width_channel: None,
            include_transparent: false,
            alpha_cutout: AlphaCutout::Follow,
            max_width_frac_of_part: DEFAULT_MAX_WIDTH_FRAC_OF_PART,
            vrm_outline: VrmOutline::Skip,
            simplify_hull: DEFAULT_SIMPLIFY_HULL,
            hull_budget: DEFAULT_HULL_BUDGET,
            offset_attribute: false,
            exclude_materials: Vec::new(),
            exclude_meshes: Vec::new(),
            layers: Vec::new(),
        }
    }
}

/// Settings given one by one, any of them absent: what the command line sets. Merged over
/// [`BakeOptions`] by [`BakeOptions::apply`]; the field names are the flags' (and, in
/// kebab-case, the config keys').
#[derive(Debug, Clone, Default, PartialEq, clap::Args, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct OptionSet {
    /// Outline width in scene units (metres), in world space.
    #[arg(long, conflicts_with = "width_frac")]
    pub width: Option<f32>,
    /// Outline width as a fraction of the scene's bounding-box diagonal.
    #[arg(long)]
    pub width_frac: Option<f32>,
    /// Outline colour: #RRGGBB (sRGB), or `auto` for each body material's base colour, darkened.
    #[arg(long)]
    pub color: Option<OutlineColor>,
    /// Where hulls go: primitives of the body mesh, or a mesh of their own on a child node.
    #[arg(long, value_enum)]
    pub hull_as: Option<HullAs>,
    /// Weld positions closer than this, in scene units (world space, through the mesh's node
    /// scale); 0 welds exact matches only.
    #[arg(long)]
    pub weld_epsilon: Option<f32>,
    /// How faces weigh in a vertex's outline direction.
    #[arg(long, value_enum)]
    pub weighting: Option<Weighting>,
    /// Lines at open edges: tilt outline directions outward at the boundaries of solids (1 = 45
    /// degrees) and give cards (open sheets) a rim; 0 turns both off.
    #[arg(long)]
    pub stretch_edges: Option<f32>,
    /// Scale the width per vertex by this COLOR_0 channel (0 = no outline there).
    #[arg(long, value_enum)]
    pub width_channel: Option<Channel>,
    /// Also give a hull to transparent materials: BLEND, and glass (KHR_materials_transmission,
    /// _volume, _diffuse_transmission).
    #[arg(long, num_args = 0..=1, default_missing_value = "true", require_equals = true)]
    pub include_transparent: Option<bool>,
    /// Alpha cutouts (alphaMode MASK): `follow` cuts the hull where the body is cut and draws a
    /// card's line along its alpha contour; `ignore` gives an opaque hull.
    #[arg(long, value_enum)]
    pub alpha_cutout: Option<AlphaCutout>,
    /// Thin the line on small parts: on each connected part it is at most this fraction of the
    /// part's thickness (0 = no limit).
    #[arg(long, value_name = "F")]
    pub max_width_frac_of_part: Option<f32>,
    /// VRM materials whose MToon outline is on (VRM viewers draw it): `skip` gives them no
    /// hull, `bake` gives them celhull's, `follow` the outline MToon draws (its width mode,
    /// width, colour and width texture).
    #[arg(long, value_enum)]
    pub vrm_outline: Option<VrmOutline>,
    /// Simplify the hull where its surface moves by at most E widths (0.25 keeps the line
    /// between 0.75 and 1.25 widths); 0 turns it off.
    #[arg(long, value_name = "E")]
    #[serde(skip_serializing_if = "Option::is_none")]
    pub simplify_hull: Option<f32>,
    /// A hull with more than F times its body's triangles is simplified towards F times (at
    /// 0.25 widths, when --simplify-hull is off; default 1: no bigger than its body); 0 turns
    /// the budget off.
    #[arg(long, value_name = "F")]
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hull_budget: Option<f32>,
    /// Write `_OUTLINE_OFFSET` on every hull primitive (the offset each vertex was given, in
    /// the mesh's space), so that an engine can redraw the line at a constant pixel width.
    // Left out of the serialized set when absent, so that the options digest of every bake
    // without it stays what it was.
    #[arg(long, num_args = 0..=1, default_missing_value = "true", require_equals = true)]
    #[serde(skip_serializing_if = "Option::is_none")]
    pub offset_attribute: Option<bool>,
}

impl OptionSet {
    /// The config keys this set gives, in declaration order.
    pub fn keys(&self) -> Vec<String> {
        match serde_json::to_value(self) {
            Ok(Value::Object(map)) => map
                .into_iter()
                .filter(|(_, v)| !v.is_null())
                .map(|(k, _)| k)
                .collect(),
            _ => Vec::new(),
        }
    }

    /// A set with only `key` of this one (empty if it does not give it).
    pub fn only(&self, key: &str) -> OptionSet {
        let Ok(Value::Object(map)) = serde_json::to_value(self) else {
            return OptionSet::default();
        };
        let one: serde_json::Map<String, Value> =
            map.into_iter().filter(|(k, _)| k == key).collect();
        serde_json::from_value(Value::Object(one)).unwrap_or_default()
    }

    /// Whether it gives no setting at all.
    pub fn is_empty(&self) -> bool {
        self.keys().is_empty()
    }

    /// Every setting a set can give, in declaration order, read off its own flags (so that a
    /// new field is listed with no change elsewhere): for language bindings and help texts.
    pub fn settings() -> Vec<Setting> {
        let command = <OptionSet as clap::Args>::augment_args(clap::Command::new("options"));
        command
            .get_arguments()
            .map(|arg| Setting {
                key: arg.get_id().as_str().replace('_', "-"),
                help: arg.get_help().map(|h| h.to_string()).unwrap_or_default(),
                values: arg
                    .get_possible_values()
                    .iter()
                    .map(|v| v.get_name().to_string())
                    .collect(),
                conflicts: command
                    .get_arg_conflicts_with(arg)
                    .iter()
                    .map(|other| other.get_id().as_str().replace('_', "-"))
                    .collect(),
            })
            .collect()
    }

    /// A set from config keys and their values as JSON (a binding's keyword arguments), with
    /// the config's value types and the command line's conflicts; the error names the key.
    pub fn from_values(values: &[(String, Value)]) -> Result<OptionSet, BadSetting> {
        let table = OptionSet::settings();
        let mut map = serde_json::Map::new();
        for (key, value) in values {
            let Some(setting) = table.iter().find(|s| &s.key == key) else {
                return Err(BadSetting {
                    key: key.clone(),
                    kind: BadKind::Unknown,
                    message: format!(
                        "unknown setting; expected one of {}",
                        table
                            .iter()
                            .map(|s| s.key.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                });
            };
            let clash = |other: &Setting| {
                setting.conflicts.contains(&other.key) || other.conflicts.contains(key)
            };
            if let Some(other) = table
                .iter()
                .find(|other| map.contains_key(&other.key) && clash(other))
                .map(|other| &other.key)
            {
                return Err(BadSetting {
                    key: key.clone(),
                    kind: BadKind::Value,
                    message: format!("cannot be given with {other}; give one"),
                });
            }
            let one = serde_json::Map::from_iter([(key.clone(), value.clone())]);
            if let Err(e) = serde_json::from_value::<OptionSet>(Value::Object(one)) {
                let message = e.to_string();
                // serde words every type mismatch "invalid type: ..."; the rest are bad values
                // of the right type (an unknown variant, a colour that is not #RRGGBB).
                let kind = if message.starts_with("invalid type") {
                    BadKind::Type
                } else {
                    BadKind::Value
                };
                return Err(BadSetting {
                    key: key.clone(),
                    kind,
                    message,
                });
            }
            map.insert(key.clone(), value.clone());
        }
        serde_json::from_value(Value::Object(map)).map_err(|e| BadSetting {
            key: String::new(),
            kind: BadKind::Value,
            message: e.to_string(),
        })
    }
}

/// One setting of an [`OptionSet`], as [`OptionSet::settings`] lists it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Setting {
    /// Its config key (the flag without `--`), e.g. `width-frac`.
    pub key: String,
    /// Its flag's help text.
    pub help: String,
    /// The values it takes, when it takes one of a list.
    pub values: Vec<String>,
    /// The keys it cannot be given with.
    pub conflicts: Vec<String>,
}

/// What is wrong with a setting given to [`OptionSet::from_values`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BadKind {
    /// No setting has this key.
    Unknown,
    /// The value has the wrong type (a string for a number).
    Type,
    /// The value has the right type but is not one the setting takes.
    Value,
}

/// A setting [`OptionSet::from_values`] refused: its key, what is wrong, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BadSetting {
    /// The key as given.
    pub key: String,
    /// What is wrong.
    pub kind: BadKind,
    /// Why, in one line.
    pub message: String,
}

impl fmt::Display for BadSetting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.key, self.message)
    }
}

/// The setting of [`MeshOptions`] or [`PartOptions`] a config key sets (`width-frac` sets the
/// width).
fn target_key(key: &str) -> &str {
    match key {
        "width-frac" => "width",
        other => other,
    }
}

impl BakeOptions {
    /// These options with every setting `set` gives replaced.
    pub fn apply(mut self, set: &OptionSet) -> BakeOptions {
        if let Some(w) = set.width {
            self.width = Width::Absolute(w);
        } else if let Some(f) = set.width_frac {
            self.width = Width::Fraction(f);
        }
        if let Some(c) = set.color {
            self.color = c;
        }
        if let Some(h) = set.hull_as {
            self.hull_as = h;
        }
        if let Some(e) = set.weld_epsilon {
            self.weld_epsilon = e;
        }
        if let Some(w) = set.weighting {
            self.weighting = w;
        }
        if let Some(s) = set.stretch_edges {
            self.stretch_edges = s;
        }
        if let Some(c) = set.width_channel {
            self.width_channel = Some(c);
        }
        if let Some(t) = set.include_transparent {
            self.include_transparent = t;
        }
        if let Some(a) = set.alpha_cutout {
            self.alpha_cutout = a;
        }
        if let Some(f) = set.max_width_frac_of_part {
            self.max_width_frac_of_part = f;
        }
        if let Some(v) = set.vrm_outline {
            self.vrm_outline = v;
        }
        if let Some(e) = set.simplify_hull {
            self.simplify_hull = e;
        }
        if let Some(b) = set.hull_budget {
            self.hull_budget = b;
        }
        if let Some(o) = set.offset_attribute {
            self.offset_attribute = o;
        }
        self
    }

    /// Check every setting; the message names the setting as a flag.
    pub fn check(&self) -> Result<(), String> {
        match self.width {
            Width::Absolute(w) if !(w.is_finite() && w > 0.0) => {
                return Err(format!("--width {w}: the width must be a positive number"));
            }
            Width::Fraction(f) if !(f.is_finite() && f > 0.0) => {
                return Err(format!(
                    "--width-frac {f}: the width fraction must be a positive number"
                ));
            }
            _ => {}
        }
        if !(self.weld_epsilon.is_finite() && self.weld_epsilon >= 0.0) {
            return Err(format!(
                "--weld-epsilon {}: must be 0 or more",
                self.weld_epsilon
            ));
        }
        if !(self.stretch_edges.is_finite() && self.stretch_edges >= 0.0) {
            return Err(format!(
                "--stretch-edges {}: must be 0 or more",
                self.stretch_edges
            ));
        }
        let f = self.max_width_frac_of_part;
        if !(f.is_finite() && f >= 0.0) {
            return Err(format!(
                "--max-width-frac-of-part {f}: must be 0 (no limit) or more"
            ));
        }
        let e = self.simplify_hull;
        if !(e.is_finite() && (0.0..1.0).contains(&e)) {
            return Err(format!(
                "--simplify-hull {e}: must be 0 (off) or more, and below 1 (a whole width)"
            ));
        }
        let b = self.hull_budget;
        if !(b.is_finite() && b >= 0.0) {
            return Err(format!("--hull-budget {b}: must be 0 (no budget) or more"));
        }
        for layer in &self.layers {
            if layer.set.width.is_some() && layer.set.width_frac.is_some() {
                return Err(format!(
                    "{}: width and width-frac both given; give one",
                    layer.source
                ));
            }
            BakeOptions::default().apply(&layer.set).check()?;
        }
        Ok(())
    }

    /// These values with the layers that apply at `at` laid over them, which source set each
    /// setting, and the exclusion that applies, if any.
    fn resolve(&self, at: Level) -> (BakeOptions, SetBy, Option<String>) {
        let mut values = BakeOptions {
            layers: Vec::new(),
            ..self.clone()
        };
        let mut set_by = SetBy::new();
        let mut excluded = None;
        for layer in self.layers.iter().filter(|l| l.matches(&at)) {
            values = values.apply(&layer.set);
            for key in layer.set.keys() {
                set_by.insert(target_key(&key).to_string(), layer.source.clone());
            }
            if let Some(exclude) = layer.exclude {
                excluded = exclude.then(|| format!("excluded by {}", layer.source));
            }
        }
        (values, set_by, excluded)
    }

    /// The options that apply to the whole file (the hull placement, the width that the report
    /// gives): the base values with the layers that match every mesh and material, no layers.
    pub fn for_file(&self) -> BakeOptions {
        self.resolve(Level::File).0
    }

    /// Which source set each file-wide setting.
    pub fn file_set_by(&self) -> SetBy {
        self.resolve(Level::File).1
    }

    /// The default of each setting, as the command line spells it (for help texts).
    pub fn defaults_for_help() -> Vec<(&'static str, String)> {
        let d = BakeOptions::default();
        let width_frac = match d.width {
            Width::Fraction(f) => f.to_string(),
            Width::Absolute(_) => "none".into(),
        };
        vec![
            ("width_frac", width_frac),
            ("color", d.color.to_string()),
            ("hull_as", value_name(d.hull_as)),
            ("weld_epsilon", d.weld_epsilon.to_string()),
            ("weighting", value_name(d.weighting)),
            ("stretch_edges", d.stretch_edges.to_string()),
            ("include_transparent", d.include_transparent.to_string()),
            ("alpha_cutout", value_name(d.alpha_cutout)),
            (
                "max_width_frac_of_part",
                d.max_width_frac_of_part.to_string(),
            ),
            ("vrm_outline", value_name(d.vrm_outline)),
            ("simplify_hull", d.simplify_hull.to_string()),
            ("hull_budget", d.hull_budget.to_string()),
            ("offset_attribute", d.offset_attribute.to_string()),
        ]
    }

    /// What applies to the whole of mesh `mesh` (named `name`): the weld and the directions
    /// see all of its primitives together.
    pub fn for_mesh(&self, name: Option<&str>) -> MeshOptions {
        let (values, set_by, by_layer) = self.resolve(Level::Mesh(name));
        let excluded = name
            .and_then(|n| {
                self.exclude_meshes
                    .iter()
                    .find(|p| p.matches(n))
                    .map(|p| format!("excluded by --exclude-mesh {:?}", p.as_str()))
            })
            .or(by_layer);
        MeshOptions {
            excluded,
            weld_epsilon: values.weld_epsilon,
            weighting: values.weighting,
            width_channel: values.width_channel,
            set_by,
        }
    }

    /// What applies to a primitive of mesh `mesh` whose material is named `material`.
    pub fn for_part(&self, mesh: Option<&str>, material: Option<&str>) -> PartOptions {
        let (values, set_by, by_layer) = self.resolve(Level::Part(mesh, material));
        let excluded = material
            .and_then(|n| {
                self.exclude_materials
                    .iter()
                    .find(|p| p.matches(n))
                    .map(|p| format!("excluded by --exclude-material {:?}", p.as_str()))
            })
            .or(by_layer);
        PartOptions {
            excluded,
            width: values.width,
            color: values.color,
            stretch_edges: values.stretch_edges,
            include_transparent: values.include_transparent,
            alpha_cutout: values.alpha_cutout,
            max_width_frac_of_part: values.max_width_frac_of_part,
            vrm_outline: values.vrm_outline,
            simplify_hull: values.simplify_hull,
            hull_budget: values.hull_budget,
            set_by,
        }
    }

    /// A digest of everything these options ask for (base values and layers, not where they
    /// came from): part of the cache key.
    pub fn digest(&self) -> String {
        let json = serde_json::to_vec(self).unwrap_or_default();
        blake3::hash(&json).to_hex()[..32].to_string()
    }
}

fn value_name(v: impl clap::ValueEnum) -> String {
    v.to_possible_value()
        .map(|p| p.get_name().to_string())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_parse_and_print() {
        assert_eq!("auto".parse::<OutlineColor>(), Ok(OutlineColor::Auto));
        let c: OutlineColor = "#FF8000".parse().unwrap();
        assert_eq!(c.to_string(), "#FF8000");
        assert!("#FF80".parse::<OutlineColor>().is_err());
        assert!("red".parse::<OutlineColor>().is_err());
    }

    #[test]
    fn a_set_overrides_only_what_it_names() {
        let set = OptionSet {
            width: Some(0.02),
            stretch_edges: Some(0.0),
            ..Default::default()
        };
        let o = BakeOptions::default().apply(&set);
        assert_eq!(o.width, Width::Absolute(0.02));
        assert_eq!(o.stretch_edges, 0.0);
        assert_eq!(o.color, BakeOptions::default().color);
        assert!(o.check().is_ok());
        let bad = BakeOptions::default().apply(&OptionSet {
            width_frac: Some(-1.0),
            ..Default::default()
        });
        assert!(bad.check().unwrap_err().contains("--width-frac"));
    }

    #[test]
    fn the_settings_table_is_every_field() {
        let keys: Vec<String> = OptionSet::settings().into_iter().map(|s| s.key).collect();
        assert_eq!(keys.first().map(String::as_str), Some("width"));
        assert!(keys.contains(&"max-width-frac-of-part".to_string()));
        // every key round-trips through the config's serde names
        let all = OptionSet {
            width: Some(1.0),
            width_frac: Some(1.0),
            color: Some(OutlineColor::Auto),
            hull_as: Some(HullAs::Mesh),
            weld_epsilon: Some(0.0),
            weighting: Some(Weighting::Area),
            stretch_edges: Some(1.0),
            width_channel: Some(Channel::A),
            include_transparent: Some(true),
            alpha_cutout: Some(AlphaCutout::Ignore),
            max_width_frac_of_part: Some(0.5),
            vrm_outline: Some(VrmOutline::Bake),
            simplify_hull: Some(0.25),
            hull_budget: Some(1.0),
            offset_attribute: Some(true),
        };
        assert_eq!(all.keys(), keys);
        let hull_as = OptionSet::settings()
            .into_iter()
            .find(|s| s.key == "hull-as");
        assert_eq!(
            hull_as.map(|s| s.values),
            Some(vec!["primitive".into(), "mesh".into()])
        );
    }

    #[test]
    fn sets_from_values_name_what_is_wrong() {
        let set = OptionSet::from_values(&[
            ("width".into(), serde_json::json!(0.02)),
            ("hull-as".into(), serde_json::json!("mesh")),
            ("include-transparent".into(), serde_json::json!(true)),
        ])
        .unwrap();
        assert_eq!(set.width, Some(0.02));
        assert_eq!(set.hull_as, Some(HullAs::Mesh));
        assert_eq!(set.include_transparent, Some(true));
        let bad =
            |key: &str, value: Value| OptionSet::from_values(&[(key.into(), value)]).unwrap_err();
        assert_eq!(bad("widht", serde_json::json!(1)).kind, BadKind::Unknown);
        assert_eq!(bad("width", serde_json::json!("wide")).kind, BadKind::Type);
        let e = bad("hull-as", serde_json::json!("banana"));
        assert_eq!((e.kind, e.key.as_str()), (BadKind::Value, "hull-as"));
        assert_eq!(bad("color", serde_json::json!("red")).kind, BadKind::Value);
        let both = OptionSet::from_values(&[
            ("width".into(), serde_json::json!(0.02)),
            ("width-frac".into(), serde_json::json!(0.01)),
        ])
        .unwrap_err();
        assert_eq!(
            (both.kind, both.key.as_str()),
            (BadKind::Value, "width-frac")
        );
    }

    #[test]
    fn exclusions_say_which_pattern() {
        let o = BakeOptions {
            exclude_materials: vec![glob::Pattern::new("Eye*").unwrap()],
            ..Default::default()
        };
        let p = o.for_part(None, Some("EyeLeft"));
        assert!(p.excluded.unwrap().contains("Eye*"));
        assert!(o.for_part(None, Some("Skin")).excluded.is_none());
    }
}
