//! `lafm lam train`: MSE of the predicted o_{t+T}, on frame pairs T = round(fps · 1 s) apart
//! (clamped at episode ends) mixed from one or more datasets, with the policy trainer's engine
//! (AdamW, warm-up + cosine, clipping, seeded order, checkpoints, resume, Ctrl-C, NaN stop).

use std::fs;
use std::io::Write;
use std::sync::atomic::Ordering;
use std::time::Instant;

use anyhow::{Context, bail};
use candle_core::{Device, Tensor};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

use super::model::patchify;
use super::nsvq::usage_stats;
use super::{KIND, Lam, LamConfig, Meta, Source, open_frames};
use crate::data::FrameSource;
use crate::nn::{Ctx, VarStore};
use crate::train::checkpoint::{self, SamplerState, State};
use crate::train::optim::{self, AdamW};
use crate::train::{Outcome, RunOptions, Sampler, trim_metrics};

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

/// Trains `cfg` on `sources` into `opts.out` (or continues the run there when `opts.resume`).
pub fn run(cfg: &LamConfig, sources: &[Source], opts: &RunOptions) -> anyhow::Result<Outcome> {
    let device = crate::config::device(&cfg.train.device)?;
    let out = &opts.out;
    let ckpt_dir = if opts.resume { Some(checkpoint::locate(out)?) } else { None };
    if ckpt_dir.is_none() && checkpoint::locate(out).is_ok() {
        bail!("{} already holds a training run; pass --resume {} to continue it, or choose another --out", out.display(), out.display());
    }
    let (frames, all_pairs) = open_sources(cfg, sources)?;
    fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;

    let mut vs = VarStore::default();
    let lam = Lam::new(&mut vs, &cfg.model, cfg.train.seed, &device)?;
    let mut opt = AdamW::new(&cfg.train);
    let meta = Meta { kind: KIND.into(), config: cfg.clone(), sources: sources.to_vec() };
    let mut state = State { step: 0, rng: ChaCha8Rng::seed_from_u64(cfg.train.seed.wrapping_add(1)), sampler: SamplerState::default() };
    let metrics_path = out.join("metrics.jsonl");
    if let Some(dir) = &ckpt_dir {
        let saved = super::read_meta(dir)?;
        anyhow::ensure!(
            saved.config.model == cfg.model && saved.config.vq == cfg.vq && saved.config.pairs == cfg.pairs && saved.sources == sources,
            "{}: the checkpoint's model, codebook schedule, pairs or datasets differ from this run's",
            dir.display()
        );
        vs.load(&dir.join("model.safetensors"))?;
        state = checkpoint::read_state(dir)?;
        let opt_path = dir.join("optimizer.safetensors");
        opt.load_state(state.step, crate::nn::read_safetensors(&opt_path)?, &vs).with_context(|| format!("{}", opt_path.display()))?;
        trim_metrics(&metrics_path, state.step)?;
        eprintln!("resuming {} from step {}", out.display(), state.step);
    }
    fs::write(out.join("config.json"), serde_json::to_string_pretty(&meta)?)?;
    let mut metrics = fs::OpenOptions::new().create(true).append(true).open(&metrics_path)?;

    let (steps, bs) = (cfg.train.steps, cfg.train.batch_size);
    let (size, patch) = (cfg.model.image_size, cfg.model.patch_size);
    let replace_until = (cfg.vq.replace_until * steps as f64) as usize;
    let bar = if opts.show_progress { indicatif::ProgressBar::new(steps as u64) } else { indicatif::ProgressBar::hidden() };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} steps ({per_sec}, eta {eta}) {msg}")
            .expect("valid template"),
    );
    bar.set_position(state.step as u64);
    let mut sampler = Sampler::new(cfg.train.seed, all_pairs.len(), state.sampler);
    let refs: Vec<&dyn FrameSource> = frames.iter().map(|f| f.as_ref()).collect();
    let mut window = Window::new(cfg.model.num_codes);
    while state.step < steps {
        let batch: Vec<Pair> = sampler.next_batch(bs).into_iter().map(|i| all_pairs[i]).collect();
        let (x0, x1, copy) = load_batch(&refs, &batch, size, patch, &device)?;
        let mut ctx = Ctx { train: true, rng: &mut state.rng };
        let o = lam.forward(&x0, &x1, &mut ctx)?;
        let loss = (&o.pred - &x1)?.sqr()?.mean_all()?;
        let mse = loss.to_scalar::<f32>()?;
        let grads = loss.backward()?;
        let (grad_norm, scale) = optim::clip_factor(&vs, &grads, cfg.train.grad_clip)?;
        if !mse.is_finite() || !grad_norm.is_finite() {
            bar.abandon();
            bail!(
                "LAM training diverged at step {}: MSE {mse}, gradient norm {grad_norm}; stopped without saving. \
                 The last good checkpoint (if any) is in {}. Lower train.lr or raise train.warmup_steps.",
                state.step + 1,
                out.join("checkpoint").display()
            );
        }
        let lr = optim::lr_at(&cfg.train, state.step);
        opt.step(&vs, &grads, lr, scale)?;
        lam.vq.record(&o.codes)?;
        state.step += 1;
        if state.step % cfg.vq.replace_every == 0 && state.step <= replace_until {
            window.replaced += lam
                .vq
                .replace_dead(&lam.codebook_var, cfg.vq.replace_every, cfg.vq.dead_threshold, cfg.vq.replace_noise, &mut state.rng)?
                .len();
        }
        state.sampler = sampler.state;
        window.add(mse, copy, grad_norm, &o.codes);
        bar.inc(1);
        if state.step % cfg.train.log_every == 0 || state.step == steps {
            let m = window.metrics(state.step, lr, bs);
            writeln!(metrics, "{}", serde_json::to_string(&m)?)?;
            bar.set_message(format!("mse {:.5} (copy {:.5}) ppl {:.1}", m.mse, m.copy_mse, m.perplexity));
            window = Window::new(cfg.model.num_codes);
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

/// Running sums between two metrics lines.
struct Window {
    start: Instant,
    steps: usize,
    mse: f64,
    copy: f64,
    grad_norm: f64,
    counts: Vec<usize>,
    replaced: usize,
}

impl Window {
    fn new(codes: usize) -> Self {
        Self { start: Instant::now(), steps: 0, mse: 0.0, copy: 0.0, grad_norm: 0.0, counts: vec![0; codes], replaced: 0 }
    }

    fn add(&mut self, mse: f32, copy: f32, grad_norm: f64, codes: &[u32]) {
        self.steps += 1;
        self.mse += mse as f64;
        self.copy += copy as f64;
        self.grad_norm += grad_norm;
        for &k in codes {
            self.counts[k as usize] += 1;
        }
    }

    fn metrics(&self, step: usize, lr: f64, bs: usize) -> Metrics {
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
            samples_per_s: (self.steps * bs) as f64 / self.start.elapsed().as_secs_f64(),
        }
    }
}
