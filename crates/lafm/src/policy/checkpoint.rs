//! Policy checkpoints: `config.json` (kind `lafm-policy`, the run configuration and the dataset
//! spec), and the policy rebuilt from a checkpoint folder with its task-embedding table; and
//! [`Checkpoint`], any policy `eval-offline` and `serve` take (flow policies, ACT of lafm or LeRobot).

use std::path::{Path, PathBuf};

use candle_core::{Device, Tensor};
use serde::{Deserialize, Serialize};

use super::act::{self, LoadedAct};
use super::{Config, Method, Policy};
use crate::config::Preset;
use crate::data::DatasetSpec;
use crate::nn::VarStore;
use crate::text;
use crate::train::checkpoint;

pub const KIND: &str = "lafm-policy";

/// `config.json`: what is needed to rebuild the model without its dataset.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Meta {
    pub kind: String,
    pub config: Config,
    pub spec: DatasetSpec,
}

pub fn read_meta(dir: &Path) -> anyhow::Result<Meta> {
    checkpoint::read_meta(dir, KIND, "a policy", |m: &Meta| m.config.validate())
}

/// A policy rebuilt from a checkpoint, with its task-embedding table.
pub struct Loaded {
    pub dir: PathBuf,
    pub meta: Meta,
    pub vs: VarStore,
    pub policy: Policy,
    pub text_table: Tensor,
}

impl Policy {
    /// The policy in checkpoint folder `path` (a checkpoint, or a run folder holding one), for
    /// inference: its parameters get no gradients ([`VarStore::frozen`]).
    pub fn load(path: &Path, device: &Device) -> anyhow::Result<Loaded> {
        let dir = checkpoint::locate(path)?;
        let meta = read_meta(&dir)?;
        let mut vs = VarStore::frozen();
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
}

/// A policy checkpoint for inference: a lafm LAFM / FM / FM+LAC one, a lafm ACT one, or a LeRobot
/// ACT folder (`config.json` with `"type": "act"` beside `model.safetensors`).
pub enum Checkpoint {
    Flow(Loaded),
    Act(LoadedAct),
}

impl Checkpoint {
    /// The checkpoint in `path` (a checkpoint folder, or a lafm run folder holding one).
    pub fn load(path: &Path, device: &Device) -> anyhow::Result<Self> {
        let lerobot = path.join("config.json");
        if lerobot.is_file() && checkpoint::read_kind(path)?.is_none() {
            return Ok(Self::Act(act::load_lerobot(path, device)?));
        }
        let dir = checkpoint::locate(path)?;
        match checkpoint::read_kind(&dir)?.as_deref() {
            Some(act::train::KIND) => Ok(Self::Act(act::load(&dir, device)?)),
            _ => Ok(Self::Flow(Policy::load(&dir, device)?)),
        }
    }

    pub fn method(&self) -> Method {
        match self {
            Self::Flow(l) => l.meta.config.method,
            Self::Act(_) => Method::Act,
        }
    }

    pub fn dir(&self) -> &Path {
        match self {
            Self::Flow(l) => &l.dir,
            Self::Act(a) => &a.dir,
        }
    }
}
