//! `lafm train --method act`: ACT's run configuration (presets `configs/act/*.toml`) and its
//! training step (L1 + kl_weight · KL, App. "ACT") for the engine in [`crate::train::engine`].

use std::path::Path;
use std::sync::Arc;

use anyhow::Context;
use candle_core::{DType, Device, Tensor};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{Act, ActConfig};
use crate::config::{Checks, Preset};
use crate::data::{self, Batch, DataConfig, Dataset, DatasetSpec, Sample, Split, loader};
use crate::policy::Method;
use crate::train::TrainConfig;
use crate::train::checkpoint;
use crate::train::engine::{self, Objective, Outcome, Parts, RunOptions, Shard};

/// The `kind` of an ACT checkpoint's `config.json`.
pub const KIND: &str = "lafm-act";

/// Everything an ACT run needs; stored as `config.json` in every checkpoint. The `train` and
/// `data` sections are the LAFM policy's (LeRobot's `optimizer_lr` / `optimizer_weight_decay` are
/// `train.lr` / `train.weight_decay`; its backbone lr equals lr in the paper's table).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActRunConfig {
    pub preset: String,
    /// Always `act`: the checkpoint records its method as the LAFM policy's does.
    pub method: Method,
    pub dataset: String,
    pub model: ActModelConfig,
    pub train: TrainConfig,
    #[serde(default)]
    pub data: DataConfig,
}

/// ACT in LeRobot's names, plus the camera image size under the LAFM policy's key
/// (`model.backbone.image_size`), so that one override sets it for every method.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActModelConfig {
    #[serde(flatten)]
    pub act: ActConfig,
    pub backbone: ActBackbone,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActBackbone {
    /// Square camera images are resized to this side before ResNet18.
    pub image_size: usize,
}

impl Preset for ActRunConfig {
    const WHAT: &'static str = "ACT";
    const PRESETS: &'static [(&'static str, &'static str)] =
        &[("tiny", include_str!("../../../configs/act/tiny.toml")), ("paper", include_str!("../../../configs/act/paper.toml"))];
    const OPTIONAL_KEYS: &'static [&'static str] = &["model.pretrained_backbone_weights", "model.temporal_ensemble_coeff"];

    fn base() -> toml::Table {
        let data = toml::Table::try_from(DataConfig::default()).expect("DataConfig serialises");
        toml::Table::from_iter([("data".to_string(), toml::Value::Table(data))])
    }

    fn validate(&self) -> anyhow::Result<()> {
        let mut c = Checks::default();
        c.check(self.method == Method::Act, format!("method must be act in an ACT configuration, got {}", self.method.name()));
        if let Err(e) = self.model.act.validate() {
            c.check(false, format!("model: {e}"));
        }
        let s = self.model.backbone.image_size;
        c.check(s >= 32 && s.is_multiple_of(32), format!("model.backbone.image_size ({s}) must be a multiple of 32 for resnet18"));
        self.train.check(&mut c);
        self.data.check(&mut c);
        c.finish(Self::WHAT)
    }
}

impl ActRunConfig {
    /// Preset, then an optional TOML file, then `key.path=value` overrides; validated.
    pub fn resolve(preset: &str, file: Option<&Path>, overrides: &[String]) -> anyhow::Result<Self> {
        crate::config::resolve(preset, file, overrides)
    }
}

/// `config.json` of an ACT checkpoint.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ActMeta {
    pub kind: String,
    pub config: ActRunConfig,
    pub spec: DatasetSpec,
}

pub fn read_meta(dir: &Path) -> anyhow::Result<ActMeta> {
    checkpoint::read_meta(dir, KIND, "an ACT policy", |m: &ActMeta| m.config.validate())
}

/// One line of `metrics.jsonl` (the values of the logged step).
#[derive(Serialize)]
pub struct ActMetrics {
    pub step: usize,
    pub loss: f32,
    pub l1: f32,
    pub kl: f32,
    pub grad_norm: f64,
    pub lr: f64,
    pub samples_per_s: f64,
}

pub struct ActTrainer {
    parts: Parts<Vec<Sample>, ActMeta>,
    act: Act,
    /// ACT ignores the task text: a [tasks, 1] zero table for [`Batch::collate`].
    text_table: Tensor,
    device: Device,
    /// The last step's total, l1 and kl over the global batch.
    last: Option<[f32; 3]>,
}

impl ActTrainer {
    /// ACT of `cfg` on its dataset's training split.
    pub fn new(cfg: &ActRunConfig) -> anyhow::Result<Self> {
        let device = crate::train::device(&cfg.train.device)?;
        let act_cfg = &cfg.model.act;
        let dataset: Arc<dyn Dataset> =
            data::open(&cfg.dataset, Split::Train, cfg.model.backbone.image_size, act_cfg.chunk_size, &cfg.data)?.into();
        let spec = dataset.spec().clone();
        let text_table = Tensor::zeros((spec.tasks.len().max(1), 1), DType::F32, &device)?;
        let (vs, act) = super::build(act_cfg, &spec, &device, cfg.train.seed).with_context(|| format!("ACT on {}", cfg.dataset))?;
        let meta = ActMeta { kind: KIND.into(), config: cfg.clone(), spec };
        let (examples, load) = (dataset.len(), loader::samples(dataset));
        let workers = (cfg.data.workers, cfg.data.prefetch);
        let parts = Parts { what: "ACT training", train: cfg.train.clone(), meta, vars: vs, examples, load, workers };
        Ok(Self { parts, act, text_table, device, last: None })
    }
}

/// Trains `cfg` into `opts.out` (or continues the run there when `opts.resume`).
pub fn run(cfg: &ActRunConfig, opts: &RunOptions) -> anyhow::Result<Outcome> {
    engine::check_out(&opts.out, opts.resume)?;
    engine::fit(&mut ActTrainer::new(cfg)?, opts)
}

impl Objective for ActTrainer {
    type Batch = Vec<Sample>;
    type Meta = ActMeta;

    fn parts(&self) -> &Parts<Vec<Sample>, ActMeta> {
        &self.parts
    }

    fn check_resume(&self, dir: &Path) -> anyhow::Result<()> {
        let saved = read_meta(dir)?;
        let cfg = &self.parts.meta.config;
        anyhow::ensure!(
            saved.config.model == cfg.model && saved.config.dataset == cfg.dataset && saved.spec == self.parts.meta.spec,
            "{}: the checkpoint's model or dataset differ from this run's configuration",
            dir.display()
        );
        Ok(())
    }

    fn init_fresh(&self) -> anyhow::Result<()> {
        let weights = &self.parts.meta.config.model.act.pretrained_backbone_weights;
        weights.as_ref().map_or(Ok(()), |path| Act::load_backbone_weights(&self.parts.vars, path))
    }

    /// Values summed over the step: total, l1, kl.
    fn loss(&mut self, samples: Vec<Sample>, shard: &mut Shard) -> anyhow::Result<(Tensor, Vec<f64>)> {
        let batch = Batch::collate(&samples, &self.parts.meta.spec, &self.text_table, &self.device)?;
        let noise = self.act.draw_noise(&mut shard.noise, &self.device)?;
        let losses = self.act.loss(&batch, &noise, shard.share(), &mut shard.ctx())?;
        let stats =
            [&losses.total, &losses.l1, &losses.kl].iter().map(|t| Ok(f64::from(t.to_scalar::<f32>()?))).collect::<anyhow::Result<_>>()?;
        Ok((losses.total, stats))
    }

    fn after_step(&mut self, _step: usize, _grad_norm: f64, stats: &[f64], _rng: &mut ChaCha8Rng) -> anyhow::Result<()> {
        self.last = Some([stats[0] as f32, stats[1] as f32, stats[2] as f32]);
        Ok(())
    }

    fn metrics(&mut self, step: usize, lr: f64, grad_norm: f64, samples_per_s: f64) -> anyhow::Result<(String, String)> {
        let &[loss, l1, kl] = self.last.as_ref().context("metrics before the first step")?;
        let m = ActMetrics { step, loss, l1, kl, grad_norm, lr, samples_per_s };
        Ok((serde_json::to_string(&m)?, format!("loss {loss:.4}")))
    }
}
