//! Training engine: seeded data order and noise, AdamW + warm-up/cosine + clipping, JSONL metrics,
//! a progress bar, atomic checkpoints, resume, Ctrl-C and NaN handling.

pub mod checkpoint;
pub mod optim;

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, bail};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::config::Config;
use crate::data::{self, Batch, Split};
use crate::nn::{Ctx, VarStore};
use crate::policy::{Noise, Policy};
use crate::text;
use checkpoint::{Meta, SamplerState, State};
use optim::AdamW;

/// Epoch-wise shuffled order, reproducible from (seed, epoch).
pub struct Sampler {
    seed: u64,
    len: usize,
    pub state: SamplerState,
    order: Vec<usize>,
}

impl Sampler {
    pub fn new(seed: u64, len: usize, state: SamplerState) -> Self {
        let mut s = Self { seed, len, state, order: Vec::new() };
        s.shuffle();
        s
    }

    fn shuffle(&mut self) {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed ^ 0xda7a_0000u64.wrapping_add(self.state.epoch));
        self.order = (0..self.len).collect();
        self.order.shuffle(&mut rng);
    }

    pub fn next_batch(&mut self, n: usize) -> Vec<usize> {
        (0..n)
            .map(|_| {
                if self.state.cursor == self.len {
                    self.state.epoch += 1;
                    self.state.cursor = 0;
                    self.shuffle();
                }
                self.state.cursor += 1;
                self.order[self.state.cursor - 1]
            })
            .collect()
    }
}

/// One line of `metrics.jsonl`.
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

/// How a run ended.
#[derive(Debug, PartialEq)]
pub enum Outcome {
    Finished { step: usize },
    Interrupted { step: usize },
}

/// Where to write and whether to continue an existing run.
pub struct RunOptions<'a> {
    pub out: PathBuf,
    pub resume: bool,
    pub show_progress: bool,
    /// Set (by Ctrl-C) to stop after the current step with a checkpoint.
    pub interrupt: &'a AtomicBool,
}

/// Drops the lines of `metrics.jsonl` after step `upto` (a resumed run rewrites them).
pub fn trim_metrics(path: &Path, upto: usize) -> anyhow::Result<()> {
    if !path.exists() {
        return Ok(());
    }
    let text = fs::read_to_string(path)?;
    let kept: String = text
        .lines()
        .filter(|l| serde_json::from_str::<serde_json::Value>(l).ok().and_then(|v| v["step"].as_u64()).is_some_and(|s| s as usize <= upto))
        .map(|l| format!("{l}\n"))
        .collect();
    fs::write(path, kept)?;
    Ok(())
}

/// Trains `cfg` into `opts.out` (or continues the run there when `opts.resume`).
pub fn run(cfg: &Config, opts: &RunOptions) -> anyhow::Result<Outcome> {
    let device = crate::config::device(&cfg.train.device)?;
    let out = &opts.out;
    let ckpt_dir = if opts.resume { Some(checkpoint::locate(out)?) } else { None };
    if ckpt_dir.is_none() && checkpoint::locate(out).is_ok() {
        bail!("{} already holds a training run; pass --resume {} to continue it, or choose another --out", out.display(), out.display());
    }
    fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;

    let dataset: std::sync::Arc<dyn data::Dataset> =
        data::open(&cfg.dataset, Split::Train, cfg.model.backbone.image_size, cfg.model.horizon, &cfg.data)?.into();
    let spec = dataset.spec().clone();
    if cfg.method.has_classifier() {
        let n = spec.num_labels.with_context(|| format!("method {:?} needs latent-action labels; {} has none", cfg.method, cfg.dataset))?;
        anyhow::ensure!(n <= cfg.model.num_codes, "dataset labels go up to {n} but model.num_codes is {}", cfg.model.num_codes);
    }
    let text_enc = text::build(&cfg.model.text)?;
    let cache = cfg.model.text.cache.clone().unwrap_or_else(|| out.join("text_cache.json"));
    let text_table = text::embed_tasks(text_enc.as_ref(), &spec.tasks, Some(&cache), &device)?;

    let mut vs = VarStore::default();
    let policy = Policy::new(&mut vs, cfg.method, &cfg.model, &spec, cfg.train.seed, &device)?;
    let mut opt = AdamW::new(&cfg.train);
    let meta = Meta { kind: checkpoint::KIND.into(), config: cfg.clone(), spec: spec.clone() };
    let mut state = State { step: 0, rng: ChaCha8Rng::seed_from_u64(cfg.train.seed.wrapping_add(1)), sampler: SamplerState::default() };
    let metrics_path = out.join("metrics.jsonl");
    if let Some(dir) = &ckpt_dir {
        let saved = checkpoint::read_meta(dir)?;
        anyhow::ensure!(
            saved.config.model == cfg.model && saved.config.method == cfg.method && saved.spec == spec,
            "{}: the checkpoint's model, method or dataset differ from this run's configuration",
            dir.display()
        );
        vs.load(&dir.join("model.safetensors"))?;
        state = checkpoint::read_state(dir)?;
        let opt_path = dir.join("optimizer.safetensors");
        let tensors = crate::nn::read_safetensors(&opt_path)?;
        opt.load_state(state.step, tensors, &vs).with_context(|| format!("{}", opt_path.display()))?;
        trim_metrics(&metrics_path, state.step)?;
        eprintln!("resuming {} from step {}", out.display(), state.step);
    } else {
        crate::policy::encoder::load_pretrained(&vs, &cfg.model.backbone, spec.cameras.len())?;
        if let (Some(p), crate::config::PriorInit::CodeMean) = (&policy.priors, cfg.model.prior_init) {
            let m = cfg.model.num_codes;
            let means = crate::policy::priors::code_means(dataset.as_ref(), m, p.shape, p.horizon, p.action_dim)?;
            let mu = vs.get("priors.mu.weight").expect("lafm registers its prior means");
            mu.set(&candle_core::Tensor::from_vec(means, mu.dims(), &device)?)?;
        }
    }
    fs::write(out.join("config.json"), serde_json::to_string_pretty(&meta)?)?;
    let mut metrics = fs::OpenOptions::new().create(true).append(true).open(&metrics_path)?;

    let steps = cfg.train.steps;
    let bar = if opts.show_progress { indicatif::ProgressBar::new(steps as u64) } else { indicatif::ProgressBar::hidden() };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} steps ({per_sec}, eta {eta}) {msg}")
            .expect("valid template"),
    );
    bar.set_position(state.step as u64);
    let bs = cfg.train.batch_size;
    let sampler = Sampler::new(cfg.train.seed, dataset.len(), state.sampler);
    let mut loader = data::loader::Loader::new(dataset.clone(), sampler, bs, cfg.data.workers, cfg.data.prefetch);
    let (h, a) = (spec.horizon, spec.action_dim);
    let mut window = (Instant::now(), 0usize);
    while state.step < steps {
        let (samples, sampler_state) = loader.next_batch()?;
        let batch = Batch::collate(&samples, &spec, &text_table, &device)?;
        let noise = Noise::draw(&mut state.rng, bs, h, a, &device)?;
        let mut ctx = Ctx { train: true, rng: &mut state.rng };
        let losses = policy.loss(&batch, &noise, &mut ctx)?;
        let loss = losses.total.to_scalar::<f32>()?;
        let grads = losses.total.backward()?;
        let (grad_norm, scale) = optim::clip_factor(&vs, &grads, cfg.train.grad_clip)?;
        if !loss.is_finite() || !grad_norm.is_finite() {
            bar.abandon();
            bail!(
                "training diverged at step {}: loss {loss}, gradient norm {grad_norm}; stopped without saving. \
                 The last good checkpoint (if any) is in {}. Lower train.lr or raise train.warmup_steps.",
                state.step + 1,
                out.join("checkpoint").display()
            );
        }
        let lr = optim::lr_at(&cfg.train, state.step);
        opt.step(&vs, &grads, lr, scale)?;
        state.step += 1;
        state.sampler = sampler_state;
        window.1 += bs;
        bar.inc(1);
        if state.step % cfg.train.log_every == 0 || state.step == steps {
            let scalar = |t: &Option<candle_core::Tensor>| t.as_ref().map(|t| t.to_scalar::<f32>()).transpose();
            let m = Metrics {
                step: state.step,
                loss,
                fm: losses.fm.to_scalar::<f32>()?,
                ce: scalar(&losses.ce)?,
                kl: scalar(&losses.kl)?,
                ce_accuracy: losses.accuracy,
                grad_norm,
                lr,
                samples_per_s: window.1 as f64 / window.0.elapsed().as_secs_f64(),
            };
            writeln!(metrics, "{}", serde_json::to_string(&m)?)?;
            bar.set_message(format!("loss {loss:.4}"));
            window = (Instant::now(), 0);
        }
        let interrupted = opts.interrupt.load(Ordering::SeqCst);
        if state.step % cfg.train.checkpoint_every == 0 || state.step == steps || interrupted {
            checkpoint::save(out, &meta, &vs, &opt, &state)?;
        }
        if interrupted && state.step < steps {
            bar.abandon_with_message("interrupted");
            return Ok(Outcome::Interrupted { step: state.step });
        }
    }
    bar.finish_with_message("done");
    Ok(Outcome::Finished { step: state.step })
}
