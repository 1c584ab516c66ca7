//! Settings: what a bake is asked to do. [`values`] holds the values of the settings (the
//! width, the colour, the option enums); [`options`] holds every bake setting with its default
//! and its check, and lays the command line's and a config's [`OptionSet`](options::OptionSet)s
//! over them; [`resolved`] is what they come to for one mesh or primitive, and who set it;
//! [`config`] reads `celhull.toml`; [`color`] parses and converts outline colours.
//!
//! Plain data and parsing only: nothing here reads a model or imports the layers above.

pub mod color;
pub mod config;
pub mod explain;
pub mod options;
pub mod resolved;
pub mod values;
