//! What a policy training step is (Eq. 8), for the engine in [`crate::train::engine`]: the batch
//! is collated with the cached task embeddings, the noise (zeta, tau) drawn from each item's stream,
//! the means taken over the step's global batch.

use std::path::Path;
use std::sync::Arc;

use anyhow::Context;
use candle_core::{Device, Tensor};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::checkpoint::{KIND, Meta, read_meta};
use super::priors::{CodeMoments, code_moments};
use super::{Config, Means, Policy, PriorFit, PriorInit};
use crate::data::{self, Batch, Dataset, Sample, Split, loader};
use crate::nn::VarStore;
use crate::text;
use crate::train::dist;
use crate::train::engine::{self, Objective, Outcome, Parts, RunOptions, Shard};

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
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub priors: Option<PriorMetrics>,
}

/// Whether a LAFM run's priors collapse (issue 34), over the codes the argmax selected since the
/// previous log line: r_k = mean over dimensions of sigma_k / the code's action std in the
/// labelled training data.
#[derive(Serialize)]
pub struct PriorMetrics {
    pub sigma_ratio_median: Option<f64>,
    pub sigma_ratio_min: Option<f64>,
    /// Mean ||mu_k|| over the selected codes.
    pub mu_norm_mean: Option<f64>,
    /// Fraction of the argmax selections per code.
    pub code_usage: Vec<f64>,
}

/// A step's loss terms (global batch): total, fm, ce, kl, CE accuracy.
struct StepLosses {
    total: f32,
    fm: f32,
    ce: Option<f32>,
    kl: Option<f32>,
    accuracy: Option<f32>,
}

pub struct PolicyTrainer {
    cfg: Config,
    parts: Parts<Vec<Sample>, Meta>,
    policy: Policy,
    text_table: Tensor,
    device: Device,
    /// The last step's loss terms over the global batch.
    last: Option<StepLosses>,
    /// LAFM: the per-code moments of the training actions, and argmax selections per code since the last log line.
    moments: Option<CodeMoments>,
    usage: Vec<u64>,
    /// Which of ce, kl, accuracy the method's loss has.
    terms: (bool, bool, bool),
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
                spec.num_labels.with_context(|| format!("method {} needs latent-action labels; {} has none (label it with `lafm lam label`, or name its label column with data.label_column)", cfg.method.cli_name(), cfg.dataset))?;
            anyhow::ensure!(n <= cfg.model.num_codes, "dataset labels go up to {n} but model.num_codes is {}", cfg.model.num_codes);
        }
        let text_enc = text::build(&cfg.model.text)?;
        // Rank 0 keeps the cache and hands its table to the other ranks (one embedding for all).
        let comm = dist::world()?.comm(&device)?;
        let cache = (comm.rank == 0).then(|| cfg.model.text.cache.clone().unwrap_or_else(|| out.join("text_cache.json")));
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        let mut text_table = text::embed_tasks(text_enc.as_ref(), &spec.tasks, cache.as_deref(), &device)?;
        if comm.size > 1 {
            let mut v = text_table.flatten_all()?.to_vec1::<f32>()?;
            comm.broadcast_f32("the task embeddings", &mut v)?;
            text_table = Tensor::from_vec(v, text_table.dims(), &device)?;
        }
        let mut vs = VarStore::default();
        let policy = Policy::new(&mut vs, cfg.method, &cfg.model, &spec, cfg.train.seed, &device)?;
        let meta = Meta { kind: KIND.into(), config: cfg.clone(), spec };
        let (examples, load) = (dataset.len(), loader::samples(dataset.clone()));
        let workers = (cfg.data.workers, cfg.data.prefetch);
        let parts = Parts { what: "training", train: cfg.train.clone(), meta, vars: vs, examples, load, workers };
        let moments = policy
            .priors
            .as_ref()
            .map(|p| code_moments(dataset.as_ref(), cfg.model.num_codes, p.shape, "method lafm"))
            .transpose()
            .with_context(|| format!("{}: the per-code action statistics of the labelled data", cfg.dataset))?;
        let usage = vec![0; cfg.model.num_codes];
        Ok(Self { cfg: cfg.clone(), parts, policy, text_table, device, last: None, moments, usage, terms: (false, false, false) })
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
        let (Some(_), Some(m)) = (&self.policy.priors, &self.moments) else { return Ok(()) };
        let model = &self.cfg.model;
        let set = |name: &str, values: Vec<f32>| -> anyhow::Result<()> {
            let t =
                self.parts.vars.get(name).or_else(|| self.parts.vars.get_buffer(name)).with_context(|| format!("lafm registers {name}"))?;
            Ok(t.set(&Tensor::from_vec(values, t.dims(), &self.device)?)?)
        };
        // Per (code, dimension) f(i), or `unseen` for the codes without training frames.
        let fill = |f: &dyn Fn(usize) -> f32, unseen: f32| -> Vec<f32> {
            (0..model.num_codes * m.dim).map(|i| if m.seen(i / m.dim) { f(i) } else { unseen }).collect()
        };
        if model.prior_fit == PriorFit::Moments {
            set("priors.mu.weight", fill(&|i| m.mean[i], 0.0))?;
            set("priors.log_sigma.weight", fill(&|i| m.std[i].max(super::priors::MOMENTS_MIN_STD).ln(), 0.0))?;
        } else if model.prior_init == PriorInit::CodeMean {
            set("priors.mu.weight", fill(&|i| m.mean[i], 0.0))?;
        }
        if let Some(f) = model.sigma_floor {
            set("priors.sigma_floor", fill(&|i| f as f32 * m.std[i], 0.0))?;
        }
        Ok(())
    }

    /// Unpadded (item, step) pairs: the flow loss's denominator.
    fn counts(&self, samples: &Vec<Sample>) -> anyhow::Result<Vec<f64>> {
        Ok(vec![samples.iter().map(|s| s.action_is_pad.iter().filter(|p| !**p).count() as f64).sum()])
    }

    /// Values summed over the step: total, fm, ce, kl, accuracy (0 when absent), argmax picks per code.
    fn loss(&mut self, samples: Vec<Sample>, shard: &mut Shard) -> anyhow::Result<(Tensor, Vec<f64>)> {
        let spec = &self.parts.meta.spec;
        let batch = Batch::collate(&samples, spec, &self.text_table, &self.device)?;
        let noise = self.policy.train_noise(&mut shard.noise, &self.device)?;
        let means = Means { items: shard.global_items as f64, valid_steps: shard.counts[0] };
        let losses = self.policy.loss(&batch, &noise, &means, &mut shard.ctx())?;
        let value = |t: &Option<Tensor>| t.as_ref().map(|t| t.to_scalar::<f32>()).transpose();
        let (ce, kl) = (value(&losses.ce)?, value(&losses.kl)?);
        self.terms = (ce.is_some(), kl.is_some(), losses.accuracy.is_some());
        let mut stats = vec![losses.total.to_scalar::<f32>()?, losses.fm.to_scalar::<f32>()?, ce.unwrap_or(0.0), kl.unwrap_or(0.0)];
        stats.push(losses.accuracy.unwrap_or(0.0));
        let mut stats: Vec<f64> = stats.into_iter().map(f64::from).collect();
        let mut picks = vec![0.0; self.usage.len()];
        for &k in losses.pred.iter().flatten() {
            picks[k as usize] += 1.0;
        }
        stats.extend(picks);
        Ok((losses.total, stats))
    }

    fn after_step(&mut self, _step: usize, _grad_norm: f64, stats: &[f64], _rng: &mut ChaCha8Rng) -> anyhow::Result<()> {
        let (ce, kl, acc) = self.terms;
        let v = |i: usize| stats[i] as f32;
        self.last = Some(StepLosses { total: v(0), fm: v(1), ce: ce.then(|| v(2)), kl: kl.then(|| v(3)), accuracy: acc.then(|| v(4)) });
        for (u, &n) in self.usage.iter_mut().zip(&stats[5..]) {
            *u += n as u64;
        }
        Ok(())
    }

    fn metrics(&mut self, step: usize, lr: f64, grad_norm: f64, samples_per_s: f64) -> anyhow::Result<(String, String)> {
        let l = self.last.as_ref().context("metrics before the first step")?;
        let m = Metrics {
            step,
            loss: l.total,
            fm: l.fm,
            ce: l.ce,
            kl: l.kl,
            ce_accuracy: l.accuracy,
            grad_norm,
            lr,
            samples_per_s,
            priors: self.prior_metrics()?,
        };
        let loss = l.total;
        self.usage.iter_mut().for_each(|u| *u = 0);
        Ok((serde_json::to_string(&m)?, format!("loss {loss:.4}")))
    }
}

impl PolicyTrainer {
    fn prior_metrics(&self) -> anyhow::Result<Option<PriorMetrics>> {
        let (Some(p), Some(m)) = (&self.policy.priors, &self.moments) else { return Ok(None) };
        let sigma = p.log_sigma_table()?.exp()?.to_vec2::<f32>()?;
        let mu = p.mu.weight.to_vec2::<f32>()?;
        let total = self.usage.iter().sum::<u64>().max(1) as f64;
        let used: Vec<usize> = (0..self.usage.len()).filter(|&k| self.usage[k] > 0 && m.seen(k)).collect();
        let mut ratio: Vec<f64> = used
            .iter()
            .map(|&k| {
                let r = (0..m.dim).filter(|&d| m.std[k * m.dim + d] > 0.0).map(|d| (sigma[k][d] / m.std[k * m.dim + d]) as f64);
                let (s, n) = r.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
                s / n.max(1) as f64
            })
            .collect();
        ratio.sort_by(f64::total_cmp);
        let norms: Vec<f64> = used.iter().map(|&k| mu[k].iter().map(|&x| (x as f64).powi(2)).sum::<f64>().sqrt()).collect();
        Ok(Some(PriorMetrics {
            sigma_ratio_median: (!ratio.is_empty()).then(|| (ratio[(ratio.len() - 1) / 2] + ratio[ratio.len() / 2]) / 2.0),
            sigma_ratio_min: ratio.first().copied(),
            mu_norm_mean: (!norms.is_empty()).then(|| norms.iter().sum::<f64>() / norms.len() as f64),
            code_usage: self.usage.iter().map(|&u| u as f64 / total).collect(),
        }))
    }
}
