//! The built-in presets (SPEC §4.2), read from `presets.toml` (compiled in): each is a name,
//! one line about it, and the overrides that turn the baseline into it.

use std::collections::BTreeMap;
use std::sync::OnceLock;

use serde::Deserialize;

use super::ExperimentError;

/// A preset: the baseline with `set` applied.
#[derive(Clone, Debug, PartialEq)]
pub struct Preset {
    pub name: String,
    pub about: String,
    /// Overrides by path, in the file's order of keys (sorted: they touch distinct paths).
    pub set: Vec<(String, serde_json::Value)>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    about: String,
    #[serde(default)]
    set: BTreeMap<String, toml::Value>,
}

/// The source of the presets.
pub const PRESETS_TOML: &str = include_str!("presets.toml");

/// Every built-in preset, in the file's order (the baseline first).
pub fn all() -> &'static [Preset] {
    static PRESETS: OnceLock<Vec<Preset>> = OnceLock::new();
    PRESETS.get_or_init(|| {
        let table: toml::Table = toml::from_str(PRESETS_TOML).expect("presets.toml parses (tested)");
        let order: Vec<String> =
            PRESETS_TOML.lines().filter_map(|l| l.trim().strip_prefix('[').and_then(|l| l.strip_suffix(']')).map(String::from)).collect();
        order
            .iter()
            .map(|name| {
                let entry: Entry = table[name].clone().try_into().expect("a preset entry (tested)");
                let set = entry.set.into_iter().map(|(k, v)| (k, serde_json::to_value(v).expect("TOML values are JSON values"))).collect();
                Preset { name: name.clone(), about: entry.about, set }
            })
            .collect()
    })
}

/// The preset called `name`.
pub fn find(name: &str) -> Result<&'static Preset, ExperimentError> {
    all()
        .iter()
        .find(|p| p.name == name)
        .ok_or_else(|| ExperimentError::UnknownPreset { name: super::shown(name), known: names().join(", ") })
}

/// The presets' names.
pub fn names() -> Vec<&'static str> {
    all().iter().map(|p| p.name.as_str()).collect()
}

#[cfg(test)]
mod tests {
    use super::super::{Experiment, Scale};
    use super::*;

    #[test]
    fn every_preset_parses_and_builds_at_both_scales() {
        assert_eq!(all()[0].name, "baseline");
        for p in all() {
            for scale in [Scale::Quick, Scale::Paper] {
                let e = Experiment::preset(&p.name, scale).unwrap();
                assert_eq!((e.variant.as_str(), e.preset.as_str()), (p.name.as_str(), p.name.as_str()));
            }
        }
        assert!(find("nope").unwrap_err().to_string().contains("baseline, six-modules"));
    }

    #[test]
    fn twelve_composites_are_all_twelve() {
        let e = Experiment::preset("twelve-composites", Scale::Quick).unwrap();
        assert_eq!(e.composite, crate::tasks::all_composites());
    }
}
