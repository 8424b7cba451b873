//! `lafm lam train`: MSE of the predicted o_{t+T}, on frame pairs T = round(fps · 1 s) apart
//! (clamped at episode ends) mixed from one or more datasets, trained by the engine in
//! [`crate::train::engine`] (AdamW, warm-up + cosine, clipping, seeded order, checkpoints, resume).

use std::path::Path;
use std::sync::Arc;

use candle_core::{Device, Tensor};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

use super::model::patchify;
use super::nsvq::usage_stats;
use super::{KIND, Lam, LamConfig, Meta, Source, open_frames};
use crate::data::FrameSource;
use crate::data::loader::LoadFn;
use crate::nn::VarStore;
use crate::train::engine::{self, Objective, Outcome, Parts, RunOptions, Shard};

/// One training pair: frames `from` and `to` of source `source`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pair {
    pub source: usize,
    pub from: usize,
    pub to: usize,
}

/// Every frame t of every episode paired with min(t + T, last frame of its episode).
/// Fails when no episode is longer than T (no pair would show a full T of motion).
pub fn pairs(name: &str, src: &dyn FrameSource, offset: usize, source: usize) -> anyhow::Result<Vec<Pair>> {
    let episodes = src.episodes();
    anyhow::ensure!(!episodes.is_empty(), "dataset {name}: no episodes");
    let longest = episodes.iter().map(|r| r.len()).max().unwrap_or(0);
    anyhow::ensure!(
        longest > offset,
        "dataset {name}: every episode is shorter than the pair offset T = {offset} frames (longest episode: {longest} frames at {} fps); \
         lower pairs.seconds or set pairs.frames",
        src.fps()
    );
    Ok(episodes.iter().flat_map(|r| r.clone().map(move |t| Pair { source, from: t, to: (t + offset).min(r.end - 1) })).collect())
}

/// A batch of pairs as patch tensors x0, x1 [B, P, p·p·3], plus the copy-last-frame MSE.
pub fn load_batch(
    sources: &[&dyn FrameSource],
    pairs: &[Pair],
    size: usize,
    patch: usize,
    device: &Device,
) -> anyhow::Result<(Tensor, Tensor, f32)> {
    let frames = pairs
        .par_iter()
        .map(|p| {
            let s = sources[p.source];
            Ok((patchify(&s.frame(p.from, size)?, size, patch), patchify(&s.frame(p.to, size)?, size, patch)))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let (n, np, pix) = (pairs.len(), (size / patch).pow(2), patch * patch * 3);
    let copy =
        frames.iter().map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f32>()).sum::<f32>() / (n * np * pix) as f32;
    let (x0, x1): (Vec<Vec<f32>>, Vec<Vec<f32>>) = frames.into_iter().unzip();
    let x0 = Tensor::from_vec(x0.concat(), (n, np, pix), device)?;
    let x1 = Tensor::from_vec(x1.concat(), (n, np, pix), device)?;
    Ok((x0, x1, copy))
}

/// One line of the LAM's `metrics.jsonl` (means over the steps since the previous line).
#[derive(Serialize)]
pub struct Metrics {
    pub step: usize,
    pub mse: f32,
    /// MSE of predicting o_{t+T} = o_t.
    pub copy_mse: f32,
    /// Fraction of the codebook picked at least once since the previous line.
    pub codebook_usage: f64,
    pub perplexity: f64,
    /// Codes revived by dead-code replacement since the previous line.
    pub replaced: usize,
    pub grad_norm: f64,
    pub lr: f64,
    pub samples_per_s: f64,
}

/// Opened frame sources and all their pairs.
pub type Opened = (Vec<Box<dyn FrameSource>>, Vec<Pair>);

/// The training sources with their pair offsets.
pub fn open_sources(cfg: &LamConfig, sources: &[Source]) -> anyhow::Result<Opened> {
    anyhow::ensure!(!sources.is_empty(), "no dataset given");
    let mut frames = Vec::new();
    let mut all = Vec::new();
    for (i, s) in sources.iter().enumerate() {
        let src = open_frames(&s.dataset, &s.camera)?;
        all.extend(pairs(&s.dataset, src.as_ref(), cfg.pairs.offset(src.fps()), i)?);
        frames.push(src);
    }
    Ok((frames, all))
}

/// What a LAM training step is: MSE of the decoded o_{t+T}, then NSVQ's usage record and
/// dead-code replacement (SPEC §3) after the update.
pub struct LamTrainer {
    cfg: LamConfig,
    parts: Parts<Batch, Meta>,
    lam: Lam,
    window: Window,
}

impl LamTrainer {
    pub fn new(cfg: &LamConfig, sources: &[Source]) -> anyhow::Result<Self> {
        let device = crate::train::device(&cfg.train.device)?;
        let (frames, pairs) = open_sources(cfg, sources)?;
        let mut vs = VarStore::default();
        let lam = Lam::new(&mut vs, &cfg.model, cfg.train.seed, &device)?;
        let meta = Meta { kind: KIND.into(), config: cfg.clone(), sources: sources.to_vec() };
        let (examples, pairs) = (pairs.len(), Arc::new(pairs));
        let (size, patch) = (cfg.model.image_size, cfg.model.patch_size);
        let load: LoadFn<Batch> = Arc::new(move |idx: &[usize]| {
            let refs: Vec<&dyn FrameSource> = frames.iter().map(|f| f.as_ref()).collect();
            let batch: Vec<Pair> = idx.iter().map(|&i| pairs[i]).collect();
            load_batch(&refs, &batch, size, patch, &device)
        });
        let parts = Parts { what: "LAM training", train: cfg.train.clone(), meta, vars: vs, examples, load, workers: (1, 2) };
        Ok(Self { cfg: cfg.clone(), parts, lam, window: Window::new(cfg.model.num_codes) })
    }
}

/// Trains `cfg` on `sources` into `opts.out` (or continues the run there when `opts.resume`).
pub fn run(cfg: &LamConfig, sources: &[Source], opts: &RunOptions) -> anyhow::Result<Outcome> {
    engine::check_out(&opts.out, opts.resume)?;
    engine::fit(&mut LamTrainer::new(cfg, sources)?, opts)
}

/// Patches of o_t and o_{t+T} [B, P, p·p·3] and the batch's copy-last-frame MSE.
type Batch = (Tensor, Tensor, f32);

impl Objective for LamTrainer {
    type Batch = Batch;
    type Meta = Meta;

    fn parts(&self) -> &Parts<Batch, Meta> {
        &self.parts
    }

    fn check_resume(&self, dir: &Path) -> anyhow::Result<()> {
        let (saved, cfg) = (super::read_meta(dir)?, &self.cfg);
        anyhow::ensure!(
            saved.config.model == cfg.model
                && saved.config.vq == cfg.vq
                && saved.config.pairs == cfg.pairs
                && saved.sources == self.parts.meta.sources,
            "{}: the checkpoint's model, codebook schedule, pairs or datasets differ from this run's",
            dir.display()
        );
        Ok(())
    }

    /// Values summed over the step: MSE, copy-last-frame MSE, picks per code.
    fn loss(&mut self, (x0, x1, copy): Self::Batch, shard: &mut Shard) -> anyhow::Result<(Tensor, Vec<f64>)> {
        let o = self.lam.forward(&x0, &x1, &mut shard.ctx())?;
        let loss = ((&o.pred - &x1)?.sqr()?.mean_all()? * shard.share())?;
        let mut stats = vec![f64::from(loss.to_scalar::<f32>()?), f64::from(copy) * shard.share()];
        let mut picks = vec![0.0; self.cfg.model.num_codes];
        for k in o.codes {
            picks[k as usize] += 1.0;
        }
        stats.extend(picks);
        Ok((loss, stats))
    }

    fn after_step(&mut self, step: usize, grad_norm: f64, stats: &[f64], rng: &mut ChaCha8Rng) -> anyhow::Result<()> {
        let (mse, copy, picks) = (stats[0] as f32, stats[1] as f32, &stats[2..]);
        let vq = &self.cfg.vq;
        let codes: Vec<u32> = (0..picks.len()).filter(|&k| picks[k] > 0.0).map(|k| k as u32).collect();
        self.lam.vq.record(&codes)?;
        if step.is_multiple_of(vq.replace_every) && step <= (vq.replace_until * self.cfg.train.steps as f64) as usize {
            self.window.replaced +=
                self.lam.vq.replace_dead(&self.lam.codebook_var, vq.replace_every, vq.dead_threshold, vq.replace_noise, rng)?.len();
        }
        self.window.add(mse, copy, grad_norm, picks);
        Ok(())
    }

    fn metrics(&mut self, step: usize, lr: f64, _grad_norm: f64, samples_per_s: f64) -> anyhow::Result<(String, String)> {
        let m = self.window.metrics(step, lr, samples_per_s);
        self.window = Window::new(self.cfg.model.num_codes);
        Ok((serde_json::to_string(&m)?, format!("mse {:.5} (copy {:.5}) ppl {:.1}", m.mse, m.copy_mse, m.perplexity)))
    }
}

/// Running sums between two metrics lines.
struct Window {
    steps: usize,
    mse: f64,
    copy: f64,
    grad_norm: f64,
    counts: Vec<usize>,
    replaced: usize,
}

impl Window {
    fn new(codes: usize) -> Self {
        Self { steps: 0, mse: 0.0, copy: 0.0, grad_norm: 0.0, counts: vec![0; codes], replaced: 0 }
    }

    /// One step: its MSE, copy MSE, gradient norm and picks per code.
    fn add(&mut self, mse: f32, copy: f32, grad_norm: f64, picks: &[f64]) {
        self.steps += 1;
        self.mse += mse as f64;
        self.copy += copy as f64;
        self.grad_norm += grad_norm;
        for (c, &n) in self.counts.iter_mut().zip(picks) {
            *c += n as usize;
        }
    }

    fn metrics(&self, step: usize, lr: f64, samples_per_s: f64) -> Metrics {
        let n = self.steps.max(1) as f64;
        let (codebook_usage, perplexity) = usage_stats(&self.counts);
        Metrics {
            step,
            mse: (self.mse / n) as f32,
            copy_mse: (self.copy / n) as f32,
            codebook_usage,
            perplexity,
            replaced: self.replaced,
            grad_norm: self.grad_norm / n,
            lr,
            samples_per_s,
        }
    }
}
