//! Variants and plan files: a variant is a name, a preset and overrides; a plan file (TOML)
//! lists the variants of a sweep:
//!
//! ```toml
//! [[variant]]
//! name = "gentle-noise"
//! preset = "baseline"
//! set = { "learner.sensor_noise" = 0.05 }
//! ```

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use super::{presets, shown, ExperimentError};

/// A named variant: a preset with overrides by path.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    /// Names its run directories (`<sweep>/<name>/seed-<s>`) and its rows in `summary.csv`.
    pub name: String,
    pub preset: String,
    pub set: Vec<(String, serde_json::Value)>,
}

impl Variant {
    /// A built-in preset as a variant of its own name.
    pub fn preset(name: &str) -> Result<Variant, ExperimentError> {
        let p = presets::find(name)?;
        Ok(Variant { name: p.name.clone(), preset: p.name.clone(), set: Vec::new() })
    }
}

/// A plan file: the variants of a sweep, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanFile {
    pub variants: Vec<Variant>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileForm {
    variant: Vec<VariantForm>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct VariantForm {
    name: String,
    #[serde(default = "baseline")]
    preset: String,
    #[serde(default)]
    set: BTreeMap<String, toml::Value>,
}

fn baseline() -> String {
    "baseline".into()
}

/// Whether `name` may name a directory: letters, digits, `-`, `_`, `.`, not starting with `.`.
pub fn valid_name(name: &str) -> bool {
    !name.is_empty() && name.len() <= 64 && !name.starts_with('.') && name.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
}

impl PlanFile {
    /// Reads and checks a plan file (names, presets; the overrides are checked when the
    /// variants are built).
    pub fn load(path: &Path) -> Result<PlanFile, ExperimentError> {
        let fail = |message: String| ExperimentError::Plan { path: shown(&path.display().to_string()), message };
        let text = std::fs::read_to_string(path).map_err(|e| fail(e.to_string()))?;
        Self::parse(&text).map_err(|e| match e {
            ExperimentError::Plan { message, .. } => fail(message),
            other => fail(other.to_string()),
        })
    }

    /// Parses a plan file's text.
    pub fn parse(text: &str) -> Result<PlanFile, ExperimentError> {
        let fail = |message: String| ExperimentError::Plan { path: "<text>".into(), message };
        let form: FileForm = toml::from_str(text).map_err(|e| fail(e.message().replace('\n', " ")))?;
        if form.variant.is_empty() {
            return Err(fail("lists no [[variant]]".into()));
        }
        let mut variants: Vec<Variant> = Vec::new();
        for v in form.variant {
            if !valid_name(&v.name) {
                return Err(fail(format!("variant name {:?} must be letters, digits, '-', '_' or '.', at most 64", shown(&v.name))));
            }
            if variants.iter().any(|o| o.name == v.name) {
                return Err(fail(format!("variant {} is listed twice", v.name)));
            }
            presets::find(&v.preset).map_err(|e| fail(format!("variant {}: {e}", v.name)))?;
            let set = v.set.into_iter().map(|(k, val)| (k, serde_json::to_value(val).expect("TOML values are JSON values"))).collect();
            variants.push(Variant { name: v.name, preset: v.preset, set });
        }
        Ok(PlanFile { variants })
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Experiment, Scale};
    use super::*;

    #[test]
    fn a_plan_file_builds_its_variants() {
        let plan = PlanFile::parse(
            "[[variant]]\nname = \"gentle-noise\"\npreset = \"baseline\"\nset = { \"learner.sensor_noise\" = 0.05 }\n\n\
             [[variant]]\nname = \"six\"\npreset = \"six-modules\"\n",
        )
        .unwrap();
        assert_eq!(plan.variants.len(), 2);
        let e = Experiment::of_variant(&plan.variants[0], Scale::Quick).unwrap();
        assert_eq!((e.variant.as_str(), e.preset.as_str(), e.learner.sensor_noise), ("gentle-noise", "baseline", 0.05));
        let d = e.differences(&Experiment::baseline(Scale::Quick));
        assert_eq!(d.len(), 1);
        assert_eq!(Experiment::of_variant(&plan.variants[1], Scale::Quick).unwrap().learner.modules, 6);
    }

    #[test]
    fn bad_plan_files_are_named() {
        let err = |t: &str| PlanFile::parse(t).unwrap_err().to_string();
        assert!(err("").contains("variant"));
        assert!(err("[[variant]]\nname = \"a b\"\n").contains("must be letters"));
        assert!(err("[[variant]]\nname = \"a\"\n[[variant]]\nname = \"a\"\n").contains("listed twice"));
        assert!(err("[[variant]]\nname = \"a\"\npreset = \"nope\"\n").contains("unknown preset"));
        assert!(err("[[variant]]\nname = \"a\"\ncolour = 1\n").contains("unknown field"));
        let plan = PlanFile::parse("[[variant]]\nname = \"a\"\nset = { \"learner.nope\" = 1 }\n").unwrap();
        assert!(Experiment::of_variant(&plan.variants[0], Scale::Quick).unwrap_err().to_string().contains("no such parameter"));
    }
}
