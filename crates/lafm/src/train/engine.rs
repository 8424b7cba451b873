//! The training engine (paper App. C's recipe, for any model): seeded data order with threaded
//! prefetch, AdamW + warm-up/cosine + global-norm clipping, JSONL metrics, a progress bar, atomic
//! checkpoints, resume, Ctrl-C and NaN handling. A model only says what a step is, by implementing
//! [`Objective`] (the policy in `policy::train`, the LAM in `lam::train`).

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, bail};
use candle_core::Tensor;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::checkpoint::{self, State};
use super::config::TrainConfig;
use super::optim::{self, AdamW};
use crate::data::loader::{LoadFn, Loader};
use crate::data::sampler::{Sampler, SamplerState};
use crate::nn::{VarStore, on_pool};

/// What every run hands the engine besides its step: settings, checkpoint metadata, parameters, data.
pub struct Parts<B, M> {
    /// "training", "LAM training": how messages name the run.
    pub what: &'static str,
    pub train: TrainConfig,
    /// The checkpoint's `config.json`: what rebuilds the model without its data.
    pub meta: M,
    pub vars: VarStore,
    /// Examples the sampler shuffles, and the function the loader threads build batches with.
    pub examples: usize,
    pub load: LoadFn<B>,
    /// Loader threads and batches queued ahead (0 threads: load on the training thread).
    pub workers: (usize, usize),
}

/// What a model tells the engine about its training.
pub trait Objective {
    /// What the loader threads build from a list of example indices.
    type Batch: Send + 'static;
    /// The checkpoint's `config.json`.
    type Meta: Serialize;

    fn parts(&self) -> &Parts<Self::Batch, Self::Meta>;
    /// Fails unless the checkpoint in `dir` holds this run's model and data.
    fn check_resume(&self, dir: &Path) -> anyhow::Result<()>;
    /// Parameter groups with their own learning-rate multiplier: (parameter-name prefix, scale).
    fn lr_groups(&self) -> Vec<(String, f64)> {
        Vec::new()
    }
    /// What a fresh run (not a resumed one) loads over the initialisation: pretrained weights, ...
    fn init_fresh(&self) -> anyhow::Result<()> {
        Ok(())
    }
    /// The scalar loss of one step; `rng` is the run's RNG (noise, dropout).
    fn loss(&mut self, batch: Self::Batch, rng: &mut ChaCha8Rng) -> anyhow::Result<Tensor>;
    /// After the optimizer update of step `step` (1-based).
    fn after_step(&mut self, _step: usize, _grad_norm: f64, _rng: &mut ChaCha8Rng) -> anyhow::Result<()> {
        Ok(())
    }
    /// One JSON line of `metrics.jsonl` for `step` (covering the steps since the previous line; the
    /// step's gradient norm) and the progress bar's message.
    fn metrics(&mut self, step: usize, lr: f64, grad_norm: f64, samples_per_s: f64) -> anyhow::Result<(String, String)>;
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

/// Fails when `out` already holds a run and `resume` is not set (runs are never overwritten), or
/// when `resume` is set and `out` holds no checkpoint.
pub fn check_out(out: &Path, resume: bool) -> anyhow::Result<()> {
    match resume {
        true => checkpoint::locate(out).map(|_| ()),
        false if checkpoint::locate(out).is_ok() => {
            bail!("{} already holds a training run; pass --resume {} to continue it, or choose another --out", out.display(), out.display())
        }
        false => Ok(()),
    }
}

/// A warning when other processes keep the cores busy: candle's CPU thread pool spin-waits at
/// every op, so with N > 1 threads on a loaded machine each op waits for a descheduled worker
/// (tiny training 5x slower with 2 threads than with 1 beside two busy processes, issue 18).
/// Idle cores are measured from /proc/stat over 200 ms.
pub fn busy_warning() -> Option<String> {
    let threads = candle_core::utils::get_num_threads();
    if threads < 2 {
        return None;
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (idle0, total0) = cpu_times()?;
    std::thread::sleep(std::time::Duration::from_millis(200));
    let (idle1, total1) = cpu_times()?;
    let idle = cores as f64 * (idle1 - idle0) / (total1 - total0).max(1.0);
    busy(threads, idle).then(|| {
        format!(
            "other processes keep the cores busy ({idle:.1} of {cores} idle) and candle's {threads} threads spin-wait for each \
             other: this can run several times slower than RAYON_NUM_THREADS=1 (or the number of idle cores)"
        )
    })
}

/// (idle + iowait, user..steal) jiffies of all CPUs from /proc/stat's first line.
fn cpu_times() -> Option<(f64, f64)> {
    let stat = fs::read_to_string("/proc/stat").ok()?;
    let v: Vec<f64> = stat.lines().next()?.split_whitespace().skip(1).take(8).filter_map(|x| x.parse().ok()).collect();
    Some((v.get(3)? + v.get(4)?, v.iter().sum()))
}

/// Whether fewer cores are idle than `threads` want (half a core of slack).
fn busy(threads: usize, idle_cores: f64) -> bool {
    threads > 1 && idle_cores < threads as f64 - 0.5
}

/// Trains `obj` into `opts.out`, or continues the run there when `opts.resume`.
pub fn fit<O: Objective + Send>(obj: &mut O, opts: &RunOptions) -> anyhow::Result<Outcome> {
    let out = &opts.out;
    check_out(out, opts.resume)?;
    if let Some(w) = busy_warning() {
        eprintln!("warning: {w}");
    }
    let ckpt_dir = if opts.resume { Some(checkpoint::locate(out)?) } else { None };
    fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let cfg = obj.parts().train.clone();
    let mut opt = AdamW::new(&cfg, obj.lr_groups());
    let mut state = State { step: 0, rng: ChaCha8Rng::seed_from_u64(cfg.seed.wrapping_add(1)), sampler: SamplerState::default() };
    let metrics_path = out.join("metrics.jsonl");
    match &ckpt_dir {
        Some(dir) => {
            obj.check_resume(dir)?;
            obj.parts().vars.load(&dir.join("model.safetensors"))?;
            state = checkpoint::read_state(dir)?;
            let opt_path = dir.join("optimizer.safetensors");
            opt.load_state(state.step, crate::nn::read_safetensors(&opt_path)?, &obj.parts().vars)
                .with_context(|| format!("{}", opt_path.display()))?;
            trim_metrics(&metrics_path, state.step)?;
            eprintln!("resuming {} from step {}", out.display(), state.step);
        }
        None => obj.init_fresh()?,
    }
    fs::write(out.join("config.json"), serde_json::to_string_pretty(&obj.parts().meta)?)?;
    let mut metrics = fs::OpenOptions::new().create(true).append(true).open(&metrics_path)?;

    let (steps, bs) = (cfg.steps, cfg.batch_size);
    let bar = if opts.show_progress { indicatif::ProgressBar::new(steps as u64) } else { indicatif::ProgressBar::hidden() };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} steps ({per_sec}, eta {eta}) {msg}")
            .expect("valid template"),
    );
    bar.set_position(state.step as u64);
    let p = obj.parts();
    let mut loader = Loader::new(p.load.clone(), Sampler::new(cfg.seed, p.examples, state.sampler), bs, p.workers.0, p.workers.1);
    let mut window = (Instant::now(), 0usize);
    while state.step < steps {
        let (batch, sampler_state) = loader.next_batch()?;
        let (value, grads, grad_norm, scale) = on_pool(|| -> anyhow::Result<_> {
            let loss = obj.loss(batch, &mut state.rng)?;
            let value = loss.to_dtype(candle_core::DType::F32)?.to_scalar::<f32>()?;
            let grads = loss.backward()?;
            let (grad_norm, scale) = optim::clip_factor(&obj.parts().vars, &grads, cfg.grad_clip)?;
            Ok((value, grads, grad_norm, scale))
        })?;
        if !value.is_finite() || !grad_norm.is_finite() {
            bar.abandon();
            bail!(
                "{} diverged at step {}: loss {value}, gradient norm {grad_norm}; stopped without saving. \
                 The last good checkpoint (if any) is in {}. Lower train.lr or raise train.warmup_steps.",
                obj.parts().what,
                state.step + 1,
                out.join("checkpoint").display()
            );
        }
        let lr = optim::lr_at(&cfg, state.step);
        let vars = &obj.parts().vars;
        on_pool(|| opt.step(vars, &grads, lr, scale))?;
        state.step += 1;
        obj.after_step(state.step, grad_norm, &mut state.rng)?;
        state.sampler = sampler_state;
        window.1 += bs;
        bar.inc(1);
        if state.step.is_multiple_of(cfg.log_every) || state.step == steps {
            let (line, msg) = obj.metrics(state.step, lr, grad_norm, window.1 as f64 / window.0.elapsed().as_secs_f64())?;
            writeln!(metrics, "{line}")?;
            bar.set_message(msg);
            window = (Instant::now(), 0);
        }
        let interrupted = opts.interrupt.load(Ordering::SeqCst);
        if state.step.is_multiple_of(cfg.checkpoint_every) || state.step == steps || interrupted {
            checkpoint::save(out, &obj.parts().meta, &obj.parts().vars, &opt, &state)?;
        }
        if interrupted && state.step < steps {
            bar.abandon_with_message("interrupted");
            return Ok(Outcome::Interrupted { step: state.step });
        }
    }
    bar.finish_with_message("done");
    Ok(Outcome::Finished { step: state.step })
}

#[cfg(test)]
mod tests {
    #[test]
    fn busy_means_fewer_idle_cores_than_threads() {
        assert!(super::busy(2, 0.2) && super::busy(4, 3.4));
        assert!(!super::busy(2, 1.9) && !super::busy(1, 0.0) && !super::busy(4, 3.6));
    }
}
