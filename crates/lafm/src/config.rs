//! Configuration files: a preset (TOML under `configs/`, built into the binary), then an optional
//! TOML file, then `key.path=value` overrides, merged key by key and validated. Each configuration
//! lives beside the module it configures (`policy::config`, `lam::config`, `data::config`,
//! `train::config`); this module is the one resolve they share.

use anyhow::{Context, bail};
use serde::de::DeserializeOwned;

/// A configuration with named presets.
pub trait Preset: DeserializeOwned {
    /// "policy", "LAM": how messages name it.
    const WHAT: &'static str;
    /// (name, TOML text) of each preset.
    const PRESETS: &'static [(&'static str, &'static str)];
    /// Keys a preset may leave out (unset `Option`s) that an override can still set.
    const OPTIONAL_KEYS: &'static [&'static str] = &[];
    /// Tables every preset starts from (sections with defaults the preset files leave out).
    fn base() -> toml::Table {
        toml::Table::new()
    }
    /// Rejects values the model or trainer cannot run with, naming the field.
    fn validate(&self) -> anyhow::Result<()>;
}

/// Preset `name`, then the TOML `file`, then `overrides`; validated.
pub fn resolve<T: Preset>(name: &str, file: Option<&std::path::Path>, overrides: &[String]) -> anyhow::Result<T> {
    let Some((_, text)) = T::PRESETS.iter().find(|(n, _)| *n == name) else {
        let known: Vec<&str> = T::PRESETS.iter().map(|(n, _)| *n).collect();
        bail!("unknown {} preset '{name}' (known: {})", T::WHAT, known.join(", "));
    };
    let mut value = toml::Value::Table(T::base());
    merge(&mut value, toml::from_str(text).expect("built-in preset parses"));
    if let Some(path) = file {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading config {}", path.display()))?;
        merge(&mut value, toml::from_str(&text).with_context(|| format!("{}: not valid TOML", path.display()))?);
    }
    for o in overrides {
        apply_override(&mut value, o, T::OPTIONAL_KEYS)?;
    }
    let cfg: T = value.try_into().with_context(|| format!("invalid {} configuration", T::WHAT))?;
    cfg.validate()?;
    Ok(cfg)
}

/// `#[serde(default = "crate::config::yes")]`: a flag that is on unless the file turns it off.
pub(crate) fn yes() -> bool {
    true
}

/// Collects the messages of failed checks and fails with all of them at once.
#[derive(Default)]
pub struct Checks(Vec<String>);

impl Checks {
    pub fn check(&mut self, ok: bool, msg: impl Into<String>) {
        if !ok {
            self.0.push(msg.into());
        }
    }

    pub fn finish(self, what: &str) -> anyhow::Result<()> {
        self.finish_with(&format!("invalid {what} configuration"))
    }

    /// Fails with `context: ` and every message, when a check failed.
    pub fn finish_with(self, context: &str) -> anyhow::Result<()> {
        if self.0.is_empty() { Ok(()) } else { bail!("{context}: {}", self.0.join("; ")) }
    }
}

fn merge(base: &mut toml::Value, over: toml::Value) {
    match (base, over) {
        (toml::Value::Table(b), toml::Value::Table(o)) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

/// `model.d_model=128`: the value is parsed as TOML (numbers, booleans, arrays) or taken as a string.
fn apply_override(value: &mut toml::Value, spec: &str, optional: &[&str]) -> anyhow::Result<()> {
    let (path, raw) = spec.split_once('=').with_context(|| format!("override '{spec}' is not KEY=VALUE"))?;
    let parsed: toml::Value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()));
    let mut slot = value;
    let keys: Vec<&str> = path.split('.').collect();
    for (i, key) in keys.iter().enumerate() {
        let table = slot.as_table_mut().with_context(|| format!("override '{spec}': '{key}' is not a table"))?;
        if !table.contains_key(*key) && i + 1 == keys.len() && optional.contains(&path) {
            table.insert(key.to_string(), toml::Value::Boolean(false));
        }
        if !table.contains_key(*key) {
            bail!("override '{spec}': unknown key '{}'", keys[..=i].join("."));
        }
        slot = table.get_mut(*key).unwrap();
    }
    *slot = parsed;
    Ok(())
}
