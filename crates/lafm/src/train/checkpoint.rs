//! Checkpoints: `model.safetensors` (PyTorch-style names), `optimizer.safetensors`, `config.json`,
//! `state.json` (step, RNG, data order, ranks). Written to a temp folder, then renamed into place.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use rand_chacha::ChaCha8Rng;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

pub use crate::data::sampler::SamplerState;
use crate::nn::VarStore;

/// `state.json`: everything that makes a resumed run continue bit-identically.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct State {
    pub step: usize,
    pub rng: ChaCha8Rng,
    pub sampler: SamplerState,
    /// Ranks the run trains on (issue 38: a resume needs the same number); 1 in older checkpoints.
    #[serde(default = "one_rank")]
    pub world: usize,
}

fn one_rank() -> usize {
    1
}

const CURRENT: &str = "checkpoint";
const PREVIOUS: &str = "checkpoint.old";
const TEMP: &str = ".checkpoint.tmp";

fn write_json(path: &Path, value: &impl Serialize) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

fn sync_dir(dir: &Path) -> anyhow::Result<()> {
    for entry in fs::read_dir(dir)? {
        fs::File::open(entry?.path())?.sync_all()?;
    }
    Ok(())
}

/// Writes `run/checkpoint` atomically: the previous one stays intact until the new one is complete.
pub fn save(run: &Path, meta: &impl Serialize, vs: &VarStore, opt: &super::optim::AdamW, state: &State) -> anyhow::Result<PathBuf> {
    let tmp = run.join(TEMP);
    if tmp.exists() {
        fs::remove_dir_all(&tmp)?;
    }
    fs::create_dir_all(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    vs.save(&tmp.join("model.safetensors"))?;
    let opt_state = opt.state()?;
    candle_core::safetensors::save(&opt_state, tmp.join("optimizer.safetensors"))?;
    write_json(&tmp.join("config.json"), meta)?;
    write_json(&tmp.join("state.json"), state)?;
    sync_dir(&tmp)?;
    let (cur, prev) = (run.join(CURRENT), run.join(PREVIOUS));
    if prev.exists() {
        fs::remove_dir_all(&prev)?;
    }
    if cur.exists() {
        fs::rename(&cur, &prev)?;
    }
    fs::rename(&tmp, &cur).with_context(|| format!("moving checkpoint into {}", cur.display()))?;
    if prev.exists() {
        fs::remove_dir_all(&prev)?;
    }
    Ok(cur)
}

/// The checkpoint folder for `path`: a checkpoint itself, or a run folder holding one.
pub fn locate(path: &Path) -> anyhow::Result<PathBuf> {
    for dir in [path.to_path_buf(), path.join(CURRENT), path.join(PREVIOUS)] {
        if dir.join("model.safetensors").is_file() {
            return Ok(dir);
        }
    }
    if !path.exists() {
        bail!("checkpoint {}: no such file or folder", path.display());
    }
    bail!("{}: no checkpoint here (expected model.safetensors in it or in {CURRENT}/)", path.display())
}

/// The `config.json` of checkpoint folder `dir`: its `kind` must be `want` (what: "a policy"), its
/// content a valid `M` by `check`.
pub fn read_meta<M: DeserializeOwned>(dir: &Path, want: &str, what: &str, check: impl Fn(&M) -> anyhow::Result<()>) -> anyhow::Result<M> {
    let (path, text, value) = read_config(dir)?;
    match value.get("kind").and_then(|k| k.as_str()) {
        Some(k) if k == want => {}
        Some(k) => bail!("{}: checkpoint kind '{k}' is not {what} ({want})", path.display()),
        None => bail!("{}: no checkpoint kind (expected '{want}')", path.display()),
    }
    let meta: M = serde_json::from_str(&text).with_context(|| format!("{}: not the config of {what}", path.display()))?;
    check(&meta).with_context(|| format!("{}", path.display()))?;
    Ok(meta)
}

/// The `kind` field of the `config.json` in checkpoint folder `dir` (None: the file has none).
pub fn read_kind(dir: &Path) -> anyhow::Result<Option<String>> {
    Ok(read_config(dir)?.2.get("kind").and_then(|k| k.as_str()).map(String::from))
}

/// The path, text and JSON value of the `config.json` in checkpoint folder `dir`.
fn read_config(dir: &Path) -> anyhow::Result<(PathBuf, String, serde_json::Value)> {
    let path = dir.join("config.json");
    let text = fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let value = serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
    Ok((path, text, value))
}

pub fn read_state(dir: &Path) -> anyhow::Result<State> {
    let path = dir.join("state.json");
    let text = fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: unreadable training state", path.display()))
}
