//! Checkpoints: `model.safetensors` (PyTorch-style names), `optimizer.safetensors`, `config.json`,
//! `state.json` (step, RNG, data order). Written to a temp folder, then renamed into place.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use candle_core::{Device, Tensor};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::config::Config;
use crate::data::DatasetSpec;
use crate::nn::VarStore;
use crate::policy::Policy;
use crate::text;

pub const KIND: &str = "lafm-policy";

/// `config.json`: what is needed to rebuild the model without its dataset.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Meta {
    pub kind: String,
    pub config: Config,
    pub spec: DatasetSpec,
}

/// Position in the shuffled data order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SamplerState {
    pub epoch: u64,
    pub cursor: usize,
}

/// `state.json`: everything that makes a resumed run continue bit-identically.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct State {
    pub step: usize,
    pub rng: ChaCha8Rng,
    pub sampler: SamplerState,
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

pub fn read_meta(dir: &Path) -> anyhow::Result<Meta> {
    let path = dir.join("config.json");
    let text = fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    check_kind(&path, &text, KIND, "a policy")?;
    let meta: Meta = serde_json::from_str(&text).with_context(|| format!("{}: not a lafm policy config", path.display()))?;
    meta.config.validate().with_context(|| format!("{}", path.display()))?;
    Ok(meta)
}

/// Fails unless the `kind` field of the `config.json` text at `path` is `want` (what: "a policy").
pub fn check_kind(path: &Path, text: &str, want: &str, what: &str) -> anyhow::Result<()> {
    let value: serde_json::Value = serde_json::from_str(text).with_context(|| format!("{}: not JSON", path.display()))?;
    match value.get("kind").and_then(|k| k.as_str()) {
        Some(k) if k == want => Ok(()),
        Some(k) => bail!("{}: checkpoint kind '{k}' is not {what} ({want})", path.display()),
        None => bail!("{}: no checkpoint kind (expected '{want}')", path.display()),
    }
}

pub fn read_state(dir: &Path) -> anyhow::Result<State> {
    let path = dir.join("state.json");
    let text = fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: unreadable training state", path.display()))
}

/// A policy rebuilt from a checkpoint, with its task-embedding table.
pub struct Loaded {
    pub dir: PathBuf,
    pub meta: Meta,
    pub vs: VarStore,
    pub policy: Policy,
    pub text_table: Tensor,
}

pub fn load_policy(path: &Path, device: &Device) -> anyhow::Result<Loaded> {
    let dir = locate(path)?;
    let meta = read_meta(&dir)?;
    let mut vs = VarStore::default();
    let cfg = &meta.config;
    let policy = Policy::new(&mut vs, cfg.method, &cfg.model, &meta.spec, cfg.train.seed, device)?;
    vs.load(&dir.join("model.safetensors"))?;
    let enc = text::build(&cfg.model.text)?;
    // The run's cache (beside checkpoint/) unless the config names one.
    let run_cache = dir.parent().map(|run| run.join("text_cache.json")).filter(|p| p.is_file());
    let cache = cfg.model.text.cache.clone().or(run_cache);
    let text_table = text::embed_tasks(enc.as_ref(), &meta.spec.tasks, cache.as_deref(), device)?;
    Ok(Loaded { dir, meta, vs, policy, text_table })
}
