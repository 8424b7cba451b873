//! The training engine (paper App. C's recipe, for any model): seeded data order with threaded
//! prefetch, AdamW + warm-up/cosine + global-norm clipping, JSONL metrics, a progress bar, atomic
//! checkpoints, resume, Ctrl-C and NaN handling, gradient accumulation and data parallelism over
//! ranks (issue 38, [`super::dist`]). A model only says what a step is, by implementing
//! [`Objective`] (the policy in `policy::train`, ACT in `policy::act::train`, the LAM in `lam::train`).
//!
//! A step's global batch (`train.batch_size` examples in the seeded order) is split into equal
//! contiguous parts, one per rank, each into `train.accumulate` micro-batches. Every item draws
//! its noise from the stream of its index in the global batch ([`Streams`]) and every mean
//! divides by the global batch's denominators ([`Shard`]), so the micro-batches' gradients,
//! summed over the ranks (the one synchronisation seam: bucketed all-reduces after the
//! backward), are the gradient one process computes on the whole batch; clipping and AdamW then
//! run identically on every rank. Only rank 0 writes the run folder.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, bail};
use candle_core::Tensor;
use candle_core::backprop::GradStore;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::checkpoint::{self, State};
use super::config::TrainConfig;
use super::dist::{self, Agreed, Comm};
use super::optim::{self, AdamW};
use crate::data::loader::{LoadFn, Loader};
use crate::data::sampler::{Sampler, SamplerState};
use crate::nn::{CrossRank, Ctx, Streams, VarStore, on_pool};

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
    /// Sums over `batch` of what the loss's masked means divide by (e.g. its unpadded steps); the
    /// engine adds them over the step's micro-batches and ranks into [`Shard::counts`]. Means over
    /// items or fixed sizes need none ([`Shard::share`]).
    fn counts(&self, _batch: &Self::Batch) -> anyhow::Result<Vec<f64>> {
        Ok(Vec::new())
    }
    /// This micro-batch's part of the step's loss (each mean over the global batch's denominators,
    /// so the parts of a global batch sum to its loss) and the host values the engine sums with it
    /// over micro-batches and ranks for [`Objective::after_step`] (loss terms, code counts).
    /// Noise and dropout come from `shard`'s per-item streams ([`Shard::ctx`]).
    fn loss(&mut self, batch: Self::Batch, shard: &mut Shard) -> anyhow::Result<(Tensor, Vec<f64>)>;
    /// After the optimizer update of step `step` (1-based): the step's summed values `stats` (the
    /// same on every rank); `rng` is the run's RNG (the same on every rank).
    fn after_step(&mut self, step: usize, grad_norm: f64, stats: &[f64], rng: &mut ChaCha8Rng) -> anyhow::Result<()>;
    /// One JSON line of `metrics.jsonl` for `step` (covering the steps since the previous line; the
    /// step's gradient norm) and the progress bar's message.
    fn metrics(&mut self, step: usize, lr: f64, grad_norm: f64, samples_per_s: f64) -> anyhow::Result<(String, String)>;
}

/// One [`Objective::loss`] call's part of the step: its micro-batch's items within the global batch.
pub struct Shard<'a> {
    /// Items of this micro-batch and of the step's global batch (`train.batch_size`).
    pub items: usize,
    pub global_items: usize,
    /// [`Objective::counts`] summed over the global batch.
    pub counts: Vec<f64>,
    /// One noise stream per item, by its index in the global batch.
    pub noise: Streams,
    /// SyncBN's cross-rank sums (None: one process, or `train.sync_batch_norm = false`).
    sync: Option<&'a dyn CrossRank>,
}

impl Shard<'_> {
    /// This micro-batch's fraction of the global batch's items: the factor that turns a mean over
    /// its items into its part of the global batch's mean.
    pub fn share(&self) -> f64 {
        self.items as f64 / self.global_items as f64
    }

    /// The training forward's context: the items' noise and SyncBN.
    pub fn ctx(&mut self) -> Ctx<'_> {
        Ctx { train: true, noise: Some(&mut self.noise), sync: self.sync }
    }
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

/// The optimizer and the run's state before its first step: fresh (after `init_fresh`) or the
/// checkpoint's (same number of ranks); rank 0 prepares the run folder.
fn start<O: Objective>(obj: &mut O, opts: &RunOptions, comm: &Comm, cfg: &TrainConfig) -> anyhow::Result<(AdamW, State)> {
    let out = &opts.out;
    check_out(out, opts.resume)?;
    let ckpt_dir = if opts.resume { Some(checkpoint::locate(out)?) } else { None };
    if comm.rank == 0 {
        fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    }
    let mut opt = AdamW::new(cfg, obj.lr_groups());
    let mut state =
        State { step: 0, rng: ChaCha8Rng::seed_from_u64(cfg.seed.wrapping_add(1)), sampler: SamplerState::default(), world: comm.size };
    match &ckpt_dir {
        Some(dir) => {
            obj.check_resume(dir)?;
            obj.parts().vars.load(&dir.join("model.safetensors"))?;
            state = checkpoint::read_state(dir)?;
            anyhow::ensure!(
                state.world == comm.size,
                "{}: the run was trained on {} rank(s) and resumes on {}; resume it with the same number of ranks (its data split and noise follow it)",
                dir.join("state.json").display(),
                state.world,
                comm.size
            );
            let opt_path = dir.join("optimizer.safetensors");
            opt.load_state(state.step, crate::nn::read_safetensors(&opt_path)?, &obj.parts().vars)
                .with_context(|| format!("{}", opt_path.display()))?;
            if comm.rank == 0 {
                trim_metrics(&out.join("metrics.jsonl"), state.step)?;
                eprintln!("resuming {} from step {}", out.display(), state.step);
            }
        }
        None => obj.init_fresh()?,
    }
    if comm.rank == 0 {
        fs::write(out.join("config.json"), serde_json::to_string_pretty(&obj.parts().meta)?)?;
    }
    Ok((opt, state))
}

/// `local`'s values summed over the ranks with [`Comm::agree`], its payload kept; a failure on any
/// rank fails every rank.
fn agree_on<T>(comm: &Comm, what: &str, local: anyhow::Result<(T, Vec<f64>)>) -> anyhow::Result<(T, Vec<f64>)> {
    match local {
        Ok((t, v)) => Ok((t, comm.agree(what, Ok(v))?)),
        Err(e) => Err(comm.agree(what, Err(e)).expect_err("a failed rank fails the agreement")),
    }
}

/// `a` += `b` elementwise (the values of the step's micro-batches); lengths must match.
fn add_into(a: &mut Vec<f64>, b: Vec<f64>) -> anyhow::Result<()> {
    if a.is_empty() {
        *a = b;
        return Ok(());
    }
    anyhow::ensure!(a.len() == b.len(), "a micro-batch gave {} values to sum, another {}", b.len(), a.len());
    a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
    Ok(())
}

/// The gradients of two micro-batches of one step, summed (`a` takes them).
fn add_grads(vs: &VarStore, a: &mut GradStore, b: GradStore) -> candle_core::Result<()> {
    for (_, var) in vs.iter() {
        let Some(g) = b.get(var.as_tensor()) else { continue };
        let sum = match a.get(var.as_tensor()) {
            Some(x) => (x.detach() + g.detach())?,
            None => g.detach(),
        };
        a.insert(var.as_tensor(), sum);
    }
    Ok(())
}

/// Trains `obj` into `opts.out`, or continues the run there when `opts.resume`; with several
/// ranks ([`dist::world`]) each trains its part of every global batch.
pub fn fit<O: Objective + Send>(obj: &mut O, opts: &RunOptions) -> anyhow::Result<Outcome> {
    let out = &opts.out;
    let cfg = obj.parts().train.clone();
    let device = obj.parts().vars.iter().next().map_or(candle_core::Device::Cpu, |(_, v)| v.device().clone());
    let comm = dist::world()?.comm(&device)?;
    let (lead, ranks, bs, steps) = (comm.rank == 0, comm.size, cfg.batch_size, cfg.steps);
    anyhow::ensure!(
        bs.is_multiple_of(ranks * cfg.accumulate),
        "train.batch_size ({bs}) must be a multiple of the number of ranks ({ranks}) times train.accumulate ({})",
        cfg.accumulate
    );
    let (local, micro) = (bs / ranks, bs / ranks / cfg.accumulate);
    if lead && let Some(w) = busy_warning() {
        eprintln!("warning: {w}");
    }
    let started = start(obj, opts, &comm, &cfg);
    let (mut opt, mut state) = match comm.size {
        1 => started?,
        _ => agree_on(&comm, "setting up the run", started.map(|s| (s, Vec::new())))?.0,
    };
    let sync = (ranks > 1 && cfg.sync_batch_norm).then_some(&comm as &dyn CrossRank);
    // Local batch-norm statistics make the buffers differ between ranks; only the parameters agree then.
    let buffers_agree = ranks == 1 || cfg.sync_batch_norm;
    if comm.is_parallel() {
        comm.check_same(state.step, &obj.parts().vars, buffers_agree)?;
    }
    let mut metrics = match lead {
        true => Some(fs::OpenOptions::new().create(true).append(true).open(out.join("metrics.jsonl"))?),
        false => None,
    };

    let bar = if opts.show_progress && lead { indicatif::ProgressBar::new(steps as u64) } else { indicatif::ProgressBar::hidden() };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} steps ({per_sec}, eta {eta}) {msg}")
            .expect("valid template"),
    );
    bar.set_position(state.step as u64);
    let p = obj.parts();
    let (load_one, first) = (p.load.clone(), comm.rank * local);
    let load: LoadFn<Vec<O::Batch>> = Arc::new(move |idx: &[usize]| idx[first..first + local].chunks(micro).map(|c| load_one(c)).collect());
    let mut loader = Loader::new(load, Sampler::new(cfg.seed, p.examples, state.sampler), bs, p.workers.0, p.workers.1);
    let bucket_bytes = (cfg.bucket_mb * 1e6) as usize;
    let mut window = (Instant::now(), 0usize);
    while state.step < steps {
        let step = state.step;
        let loaded = loader.next_batch().and_then(|(batches, sampler)| {
            let mut counts = Vec::new();
            for b in &batches {
                add_into(&mut counts, obj.counts(b)?)?;
            }
            Ok(((batches, sampler), counts))
        });
        let ((batches, sampler_state), counts) = agree_on(&comm, "loading the step's batch", loaded)?;
        let computed = on_pool(|| -> anyhow::Result<_> {
            let (mut grads, mut stats, mut value) = (None::<GradStore>, Vec::new(), 0f64);
            for (i, batch) in batches.into_iter().enumerate() {
                let noise = Streams::new(cfg.seed, step, first + i * micro, micro);
                let mut shard = Shard { items: micro, global_items: bs, counts: counts.clone(), noise, sync };
                let (loss, s) = obj.loss(batch, &mut shard)?;
                value += f64::from(loss.to_dtype(candle_core::DType::F32)?.to_scalar::<f32>()?);
                let g = loss.backward()?;
                match &mut grads {
                    None => grads = Some(g),
                    Some(a) => add_grads(&obj.parts().vars, a, g)?,
                }
                add_into(&mut stats, s)?;
            }
            let grads = grads.context("a step without micro-batches")?;
            // Summed over the ranks: interrupt, loss, which parameters have a gradient, the objective's values.
            let mut sums = vec![f64::from(u8::from(opts.interrupt.load(Ordering::SeqCst))), value];
            if comm.is_parallel() {
                sums.extend(obj.parts().vars.iter().map(|(_, v)| f64::from(u8::from(grads.get(v.as_tensor()).is_some()))));
            }
            sums.extend(stats);
            Ok((grads, sums))
        });
        let (mut grads, sums) = agree_on(&comm, "the step's forward and backward pass", computed)?;
        let vars = &obj.parts().vars;
        let n_present = if comm.is_parallel() { vars.iter().count() } else { 0 };
        let (interrupted, value) = (sums[0] > 0.0, sums[1] as f32);
        let present: Vec<bool> = sums[2..2 + n_present].iter().map(|&c| c > 0.0).collect();
        let stats = &sums[2 + n_present..];
        comm.sum_gradients(vars, &mut grads, &present, bucket_bytes)?;
        let (grad_norm, scale) = on_pool(|| optim::clip_factor(vars, &grads, cfg.grad_clip))?;
        if !value.is_finite() || !grad_norm.is_finite() {
            bar.abandon();
            return Err(Agreed(format!(
                "{} diverged at step {}: loss {value}, gradient norm {grad_norm}; stopped without saving. \
                 The last good checkpoint (if any) is in {}. Lower train.lr or raise train.warmup_steps.",
                obj.parts().what,
                step + 1,
                out.join("checkpoint").display()
            ))
            .into());
        }
        let lr = optim::lr_at(&cfg, step);
        on_pool(|| opt.step(vars, &grads, lr, scale))?;
        state.step += 1;
        obj.after_step(state.step, grad_norm, stats, &mut state.rng)?;
        state.sampler = sampler_state;
        window.1 += bs;
        bar.inc(1);
        if state.step.is_multiple_of(cfg.log_every) || state.step == steps {
            let (line, msg) = obj.metrics(state.step, lr, grad_norm, window.1 as f64 / window.0.elapsed().as_secs_f64())?;
            if let Some(m) = &mut metrics {
                writeln!(m, "{line}")?;
            }
            bar.set_message(msg);
            window = (Instant::now(), 0);
        }
        if comm.is_parallel() && (state.step.is_multiple_of(cfg.checksum_every) || state.step == steps) {
            comm.check_same(state.step, &obj.parts().vars, buffers_agree)?;
        }
        if lead && (state.step.is_multiple_of(cfg.checkpoint_every) || state.step == steps || interrupted) {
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
