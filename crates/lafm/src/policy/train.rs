//! What a policy training step is (Eq. 8), for the engine in [`crate::train::engine`]: the batch
//! is collated with the cached task embeddings, the noise (zeta, tau) drawn from the run's RNG.

use std::path::Path;
use std::sync::Arc;

use anyhow::Context;
use candle_core::{Device, Tensor};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::checkpoint::{KIND, Meta, read_meta};
use super::{Config, Losses, Noise, Policy, PriorInit};
use crate::data::{self, Batch, Dataset, Sample, Split, loader};
use crate::nn::{Ctx, VarStore};
use crate::text;
use crate::train::engine::{self, Objective, Outcome, Parts, RunOptions};

/// One line of `metrics.jsonl` (the values of the logged step).
#[derive(Serialize)]
pub struct Metrics {
    pub step: usize,
    pub loss: f32,
    pub fm: f32,
    pub ce: Option<f32>,
    pub kl: Option<f32>,
    pub ce_accuracy: Option<f32>,
    pub grad_norm: f64,
    pub lr: f64,
    pub samples_per_s: f64,
}

pub struct PolicyTrainer {
    cfg: Config,
    parts: Parts<Vec<Sample>, Meta>,
    policy: Policy,
    dataset: Arc<dyn Dataset>,
    text_table: Tensor,
    device: Device,
    /// The last step's loss terms (detached).
    last: Option<Losses>,
}

impl PolicyTrainer {
    /// The policy of `cfg` on its training split; task embeddings cached in `<out>/text_cache.json`.
    pub fn new(cfg: &Config, out: &Path) -> anyhow::Result<Self> {
        let device = crate::train::device(&cfg.train.device)?;
        let dataset: Arc<dyn Dataset> =
            data::open(&cfg.dataset, Split::Train, cfg.model.backbone.image_size, cfg.model.horizon, &cfg.data)?.into();
        let spec = dataset.spec().clone();
        if cfg.method.has_classifier() {
            let n =
                spec.num_labels.with_context(|| format!("method {:?} needs latent-action labels; {} has none", cfg.method, cfg.dataset))?;
            anyhow::ensure!(n <= cfg.model.num_codes, "dataset labels go up to {n} but model.num_codes is {}", cfg.model.num_codes);
        }
        let text_enc = text::build(&cfg.model.text)?;
        let cache = cfg.model.text.cache.clone().unwrap_or_else(|| out.join("text_cache.json"));
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        let text_table = text::embed_tasks(text_enc.as_ref(), &spec.tasks, Some(&cache), &device)?;
        let mut vs = VarStore::default();
        let policy = Policy::new(&mut vs, cfg.method, &cfg.model, &spec, cfg.train.seed, &device)?;
        let meta = Meta { kind: KIND.into(), config: cfg.clone(), spec };
        let (examples, load) = (dataset.len(), loader::samples(dataset.clone()));
        let workers = (cfg.data.workers, cfg.data.prefetch);
        let parts = Parts { what: "training", train: cfg.train.clone(), meta, vars: vs, examples, load, workers };
        Ok(Self { cfg: cfg.clone(), parts, policy, dataset, text_table, device, last: None })
    }
}

/// Trains `cfg` into `opts.out` (or continues the run there when `opts.resume`).
pub fn run(cfg: &Config, opts: &RunOptions) -> anyhow::Result<Outcome> {
    engine::check_out(&opts.out, opts.resume)?;
    engine::fit(&mut PolicyTrainer::new(cfg, &opts.out)?, opts)
}

impl Objective for PolicyTrainer {
    type Batch = Vec<Sample>;
    type Meta = Meta;

    fn parts(&self) -> &Parts<Vec<Sample>, Meta> {
        &self.parts
    }

    fn check_resume(&self, dir: &Path) -> anyhow::Result<()> {
        let saved = read_meta(dir)?;
        anyhow::ensure!(
            saved.config.model == self.cfg.model && saved.config.method == self.cfg.method && saved.spec == self.parts.meta.spec,
            "{}: the checkpoint's model, method or dataset differ from this run's configuration",
            dir.display()
        );
        Ok(())
    }

    fn lr_groups(&self) -> Vec<(String, f64)> {
        self.policy.lr_groups(&self.cfg.train)
    }

    fn init_fresh(&self) -> anyhow::Result<()> {
        super::backbone::load_pretrained(&self.parts.vars, &self.cfg.model.backbone, self.parts.meta.spec.cameras.len())?;
        if let (Some(p), PriorInit::CodeMean) = (&self.policy.priors, self.cfg.model.prior_init) {
            let means = super::priors::code_means(self.dataset.as_ref(), self.cfg.model.num_codes, p.shape, p.horizon, p.action_dim)?;
            let mu = self.parts.vars.get("priors.mu.weight").expect("lafm registers its prior means");
            mu.set(&Tensor::from_vec(means, mu.dims(), &self.device)?)?;
        }
        Ok(())
    }

    fn loss(&mut self, samples: Vec<Sample>, rng: &mut ChaCha8Rng) -> anyhow::Result<Tensor> {
        let spec = &self.parts.meta.spec;
        let batch = Batch::collate(&samples, spec, &self.text_table, &self.device)?;
        let noise = Noise::draw(rng, samples.len(), spec.horizon, spec.action_dim, &self.device)?;
        let losses = self.policy.loss(&batch, &noise, &mut Ctx { train: true, rng })?;
        let total = losses.total.clone();
        self.last = Some(losses.detach());
        Ok(total)
    }

    fn metrics(&mut self, step: usize, lr: f64, grad_norm: f64, samples_per_s: f64) -> anyhow::Result<(String, String)> {
        let l = self.last.as_ref().context("metrics before the first step")?;
        let scalar = |t: &Option<Tensor>| t.as_ref().map(|t| t.to_scalar::<f32>()).transpose();
        let loss = l.total.to_scalar::<f32>()?;
        let m = Metrics {
            step,
            loss,
            fm: l.fm.to_scalar::<f32>()?,
            ce: scalar(&l.ce)?,
            kl: scalar(&l.kl)?,
            ce_accuracy: l.accuracy,
            grad_norm,
            lr,
            samples_per_s,
        };
        Ok((serde_json::to_string(&m)?, format!("loss {loss:.4}")))
    }
}
