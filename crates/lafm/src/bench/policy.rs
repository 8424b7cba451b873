//! `lafm bench train|infer`: training steps/s (with the forward / backward / optimizer split) and
//! per-chunk inference latency (encoder once + 10 Euler steps, batch 1) on a preset's shapes.

use std::fmt;
use std::time::Instant;

use candle_core::{Device, Tensor};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::{Stats, device_name, repeat, threads};
use crate::data::{self, Batch, DatasetSpec, Sample, Split};
use crate::nn::{Ctx, Streams, VarStore, randn};
use crate::policy::rtc::{self, RtcConfig, Schedule, prefix_weights, shift};
use crate::policy::{Config, Means, Method, ModelConfig, Policy};
use crate::text;
use crate::train::TrainConfig;
use crate::train::optim::{AdamW, clip_factor};

/// What both reports say about the benchmarked network; `model`, `train` and `shapes` are what a
/// counterpart implementation (bench/torch_policy.py) needs to build the same one.
#[derive(Serialize)]
pub struct Setup {
    pub preset: String,
    pub method: Method,
    pub parameters: usize,
    pub batch_size: usize,
    pub iterations: usize,
    pub threads: usize,
    pub device: String,
    pub model: ModelConfig,
    pub train: TrainConfig,
    pub shapes: Shapes,
}

/// Input shapes of the benchmarked batch.
#[derive(Serialize)]
pub struct Shapes {
    pub cameras: usize,
    pub image_size: usize,
    pub state_dim: usize,
    pub action_dim: usize,
    pub num_labels: usize,
}

#[derive(Serialize)]
pub struct TrainReport {
    #[serde(flatten)]
    pub setup: Setup,
    pub median_s: f64,
    pub min_s: f64,
    pub steps_per_s: f64,
    pub samples_per_s: f64,
    /// Median seconds of forward, backward, clipping + AdamW.
    pub phases_s: [f64; 3],
    /// Tensors in the loss's autograd graph (what the backward walks).
    pub graph_nodes: usize,
}

#[derive(Serialize)]
pub struct InferReport {
    #[serde(flatten)]
    pub setup: Setup,
    pub median_s: f64,
    pub min_s: f64,
    pub ms_per_chunk: f64,
    /// `--rtc`: the same chunk with real-time-chunking guidance (beta 5, s = 5, d = 2), through the
    /// decoder's vector-Jacobian product and with the identity Jacobian; medians.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rtc_ms_per_chunk: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rtc_identity_ms_per_chunk: Option<f64>,
    /// Bytes of weights one chunk reads: the encoder's once, the cross-attention keys/values once,
    /// the rest of the decoder (not its adaLN, cached per tau) once per Euler step.
    pub weight_bytes_per_chunk: f64,
    /// weight_bytes_per_chunk / the median chunk time, and this host's copy bandwidth (a 1 GiB
    /// buffer copied with the same threads, best of 5; read + write counted as in STREAM's copy).
    pub weight_gb_per_s: f64,
    pub copy_gb_per_s: f64,
}

/// The host's memory-copy bandwidth in GB/s (read + write), copying 1 GiB in parallel chunks.
pub fn copy_bandwidth() -> f64 {
    use rayon::prelude::*;
    let n = 1usize << 28;
    let src = vec![1f32; n];
    let mut dst = vec![0f32; n];
    let chunk = n / 64;
    (0..6)
        .map(|_| {
            let t0 = Instant::now();
            crate::nn::on_pool(|| dst.par_chunks_mut(chunk).zip(src.par_chunks(chunk)).for_each(|(d, s)| d.copy_from_slice(s)));
            2.0 * (n * 4) as f64 / t0.elapsed().as_secs_f64() / 1e9
        })
        .skip(1)
        .fold(0.0, f64::max)
}

/// The weight bytes one 10-step chunk reads (see [`InferReport::weight_bytes_per_chunk`]).
fn weight_bytes(vs: &VarStore, steps: usize) -> f64 {
    let (mut once, mut per_step) = (0usize, 0usize);
    for (name, v) in vs.iter() {
        let n = v.elem_count();
        if !name.starts_with("decoder.") {
            once += n;
        } else if name.contains("adaLN_modulation") || name.contains("t_embedder") {
            // computed once per tau and cached
        } else if name.contains("cross_attn.in_proj") {
            once += n * 2 / 3; // k, v of the memory once per chunk; q per step
            per_step += n / 3;
        } else {
            per_step += n;
        }
    }
    4.0 * (once + steps * per_step) as f64
}

/// The first `n` samples (cycled) of the configured dataset, its spec and task embeddings.
pub(super) fn samples(cfg: &Config, n: usize, device: &Device) -> anyhow::Result<(DatasetSpec, Tensor, Vec<Sample>)> {
    let ds = data::open(&cfg.dataset, Split::Train, cfg.model.backbone.image_size, cfg.model.horizon, &cfg.data)?;
    let spec = ds.spec().clone();
    let table = text::embed_tasks(text::build(&cfg.model.text)?.as_ref(), &spec.tasks, cfg.model.text.cache.as_deref(), device)?;
    let samples = (0..n).map(|i| ds.get(i % ds.len())).collect::<anyhow::Result<Vec<_>>>()?;
    Ok((spec, table, samples))
}

/// A freshly initialised policy (pretrained backbone weights loaded if configured) and one batch.
/// `frozen`: an inference model, whose parameters take no gradients ([`VarStore::frozen`]).
pub(super) fn setup(cfg: &Config, batch: usize, device: &Device, frozen: bool) -> anyhow::Result<(VarStore, Policy, Batch)> {
    let (spec, table, samples) = self::samples(cfg, batch, device)?;
    let b = Batch::collate(&samples, &spec, &table, device)?;
    let mut vs = if frozen { VarStore::frozen() } else { VarStore::default() };
    let policy = Policy::new(&mut vs, cfg.method, &cfg.model, &spec, cfg.train.seed, device)?;
    crate::policy::backbone::load_pretrained(&vs, &cfg.model.backbone, spec.cameras.len())?;
    Ok((vs, policy, b))
}

fn describe(cfg: &Config, policy: &Policy, vs: &VarStore, batch_size: usize, iterations: usize) -> Setup {
    Setup {
        preset: cfg.preset.clone(),
        method: cfg.method,
        parameters: vs.num_elements(),
        batch_size,
        iterations,
        threads: threads(),
        device: device_name(&vs.iter().next().map(|(_, v)| v.device().clone()).unwrap_or(Device::Cpu)),
        model: cfg.model.clone(),
        train: cfg.train.clone(),
        shapes: Shapes {
            cameras: policy.spec.cameras.len(),
            image_size: policy.spec.image_size,
            state_dim: policy.spec.state_dim,
            action_dim: policy.spec.action_dim,
            num_labels: policy.spec.num_labels.unwrap_or(cfg.model.num_codes),
        },
    }
}

/// Full training steps (forward, backward, clipping, AdamW) after one warm-up step.
pub fn train(cfg: &Config, iterations: usize, device: &Device) -> anyhow::Result<TrainReport> {
    let bs = cfg.train.batch_size;
    let (vs, policy, batch) = setup(cfg, bs, device, false)?;
    let mut opt = AdamW::new(&cfg.train, policy.lr_groups(&cfg.train));
    let means = Means::of(&batch)?;
    let mut step = 0;
    let runs = repeat(iterations, || {
        let t0 = Instant::now();
        let mut streams = Streams::new(0, step, 0, bs);
        step += 1;
        let noise = policy.train_noise(&mut streams, device)?;
        let (t1, t2) = crate::nn::on_pool(|| -> anyhow::Result<_> {
            let losses = policy.loss(&batch, &noise, &means, &mut Ctx::train(&mut streams))?;
            losses.total.to_scalar::<f32>()?;
            let t1 = Instant::now();
            let grads = losses.total.backward()?;
            let t2 = Instant::now();
            let (_, scale) = clip_factor(&vs, &grads, cfg.train.grad_clip)?;
            opt.step(&vs, &grads, cfg.train.lr, scale)?;
            device.synchronize()?;
            Ok((t1, t2))
        })?;
        Ok([t0.elapsed(), t1 - t0, t2 - t1, t2.elapsed()].map(|d| d.as_secs_f64()))
    })?;
    let total = Stats::new(runs.iter().map(|r| r[0]).collect());
    let phase = |i: usize| Stats::new(runs.iter().map(|r| r[i]).collect()).median();
    let mut streams = Streams::new(0, step, 0, bs);
    let noise = policy.train_noise(&mut streams, device)?;
    let graph_nodes = policy.loss(&batch, &noise, &means, &mut Ctx::train(&mut streams))?.total.sorted_nodes().len();
    Ok(TrainReport {
        setup: describe(cfg, &policy, &vs, bs, iterations),
        median_s: total.median(),
        min_s: total.min(),
        steps_per_s: 1.0 / total.median(),
        samples_per_s: bs as f64 / total.median(),
        phases_s: [phase(1), phase(2), phase(3)],
        graph_nodes,
    })
}

/// One chunk at batch 1: the encoder once, then 10 Euler steps of the decoder; with `rtc`, also
/// guided by a previous chunk (both Jacobian variants), each the median of `iterations`.
pub fn infer(cfg: &Config, iterations: usize, device: &Device, rtc: bool) -> anyhow::Result<InferReport> {
    let (vs, policy, batch) = setup(cfg, 1, device, true)?;
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut time = |guide: Option<bool>| -> anyhow::Result<Stats> {
        let prev = randn(&mut rng, &[1, policy.spec.horizon, policy.spec.action_dim], device)?;
        let times = repeat(iterations, || {
            let noise = policy.draw_noise(&mut rng, 1, device)?;
            device.synchronize()?;
            let t0 = Instant::now();
            match guide {
                None => drop(policy.sample(&batch.obs, &noise, 10, false)?.actions.to_vec3::<f32>()?),
                Some(jacobian) => {
                    let cond = policy.condition(&batch.obs, noise.code_u.as_deref(), None)?;
                    let eps = policy.source_of(&cond, &noise.zeta)?;
                    let cfg = RtcConfig { beta: 5.0, schedule: Schedule::Exp, jacobian, clip: None };
                    let w = prefix_weights(policy.spec.horizon, 5, 2, cfg.schedule);
                    let sigma = policy.source_std(&cond)?;
                    rtc::euler(&policy, &cond, &eps, 10, &rtc::Guide { y: &shift(&prev, 5)?, w: &w, sigma: sigma.as_ref() }, &cfg)?
                        .to_vec3::<f32>()?;
                }
            }
            Ok(t0.elapsed().as_secs_f64())
        })?;
        Ok(Stats::new(times))
    };
    let t = time(None)?;
    let (guided, identity) =
        if rtc { (Some(time(Some(true))?.median() * 1e3), Some(time(Some(false))?.median() * 1e3)) } else { (None, None) };
    Ok(InferReport {
        setup: describe(cfg, &policy, &vs, 1, iterations),
        median_s: t.median(),
        min_s: t.min(),
        ms_per_chunk: t.median() * 1e3,
        rtc_ms_per_chunk: guided,
        rtc_identity_ms_per_chunk: identity,
        weight_bytes_per_chunk: weight_bytes(&vs, 10),
        weight_gb_per_s: weight_bytes(&vs, 10) / t.median() / 1e9,
        copy_gb_per_s: copy_bandwidth(),
    })
}

impl fmt::Display for Setup {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "preset={} method={} params={}", self.preset, self.method.cli_name(), self.parameters)
    }
}

impl fmt::Display for TrainReport {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let s = &self.setup;
        write!(
            f,
            "bench train {s} batch={} device={} threads={}: {:.3} steps/s, {:.1} samples/s (median of {}, best {:.3} s; forward {:.3} s, backward {:.3} s, clip+AdamW {:.3} s; {} graph nodes)",
            s.batch_size,
            s.device,
            s.threads,
            self.steps_per_s,
            self.samples_per_s,
            s.iterations,
            self.min_s,
            self.phases_s[0],
            self.phases_s[1],
            self.phases_s[2],
            self.graph_nodes
        )
    }
}

impl fmt::Display for InferReport {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let s = &self.setup;
        write!(
            f,
            "bench infer {s} device={} threads={}: {:.2} ms per chunk (encoder once + 10 Euler steps, batch 1; median of {}, best {:.2} ms); weights read {:.0} MB per chunk at {:.1} GB/s, host copy bandwidth {:.1} GB/s ({:.0} %)",
            s.device,
            s.threads,
            self.ms_per_chunk,
            s.iterations,
            self.min_s * 1e3,
            self.weight_bytes_per_chunk / 1e6,
            self.weight_gb_per_s,
            self.copy_gb_per_s,
            100.0 * self.weight_gb_per_s / self.copy_gb_per_s
        )?;
        if let (Some(g), Some(i)) = (self.rtc_ms_per_chunk, self.rtc_identity_ms_per_chunk) {
            write!(
                f,
                "\n  with real-time chunking guidance: {g:.2} ms ({:.2}x) through the decoder's vector-Jacobian product, {i:.2} ms ({:.2}x) with the identity Jacobian",
                g / self.ms_per_chunk,
                i / self.ms_per_chunk
            )?;
        }
        Ok(())
    }
}
