//! `lafm bench train|infer`: training steps/s and per-chunk inference latency on a preset's shapes.

use std::time::Instant;

use candle_core::Device;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::config::Config;
use crate::data::{self, Batch, Split};
use crate::nn::{Ctx, VarStore, randn};
use crate::policy::{Noise, Policy};
use crate::text;
use crate::train::optim::{AdamW, clip_factor};

#[derive(Serialize)]
pub struct BenchReport {
    pub what: String,
    pub preset: String,
    pub method: crate::config::Method,
    pub parameters: usize,
    pub batch_size: usize,
    pub iterations: usize,
    pub median_s: f64,
    pub min_s: f64,
    /// train: steps/s and samples/s at the median; infer: ms per chunk.
    pub steps_per_s: Option<f64>,
    pub samples_per_s: Option<f64>,
    pub ms_per_chunk: Option<f64>,
    pub threads: usize,
    /// train: median seconds of forward, backward, clipping + AdamW.
    pub phases_s: Option<[f64; 3]>,
    pub device: String,
    /// What a counterpart implementation (bench/torch_policy.py) needs to build the same network.
    pub model: crate::config::ModelConfig,
    pub train: crate::config::TrainConfig,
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

/// `cpu`, `cuda` or `cuda:N`; a CUDA device in a build without `--features cuda` is an error.
pub fn parse_device(name: &str) -> anyhow::Result<Device> {
    let cuda = |i: usize| Device::new_cuda(i).map_err(|e| anyhow::anyhow!("--device {name}: {e}"));
    match name {
        "cpu" => Ok(Device::Cpu),
        "cuda" => cuda(0),
        other => match other.strip_prefix("cuda:").and_then(|i| i.parse().ok()) {
            Some(i) => cuda(i),
            None => anyhow::bail!("--device {other}: expected cpu, cuda or cuda:N"),
        },
    }
}

fn device_name(d: &Device) -> String {
    match d.location() {
        candle_core::DeviceLocation::Cpu => "cpu".into(),
        candle_core::DeviceLocation::Cuda { gpu_id } => format!("cuda:{gpu_id}"),
        candle_core::DeviceLocation::Metal { gpu_id } => format!("metal:{gpu_id}"),
    }
}

fn setup(cfg: &Config, batch: usize, device: &Device) -> anyhow::Result<(VarStore, Policy, Batch)> {
    let device = device.clone();
    let ds = data::open(&cfg.dataset, Split::Train, cfg.model.backbone.image_size, cfg.model.horizon)?;
    let spec = ds.spec().clone();
    let table = text::embed_tasks(text::build(&cfg.model.text)?.as_ref(), &spec.tasks, cfg.model.text.cache.as_deref(), &device)?;
    let samples = (0..batch).map(|i| ds.get(i % ds.len())).collect::<anyhow::Result<Vec<_>>>()?;
    let b = Batch::collate(&samples, &spec, &table, &device)?;
    let mut vs = VarStore::default();
    let policy = Policy::new(&mut vs, cfg.method, &cfg.model, &spec, cfg.train.seed, &device)?;
    crate::policy::encoder::load_pretrained(&vs, &cfg.model.backbone, spec.cameras.len())?;
    Ok((vs, policy, b))
}

fn stats(times: &mut [f64]) -> (f64, f64) {
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    (times[times.len() / 2], times[0])
}

/// Full training steps (forward, backward, clipping, AdamW) after one warm-up step.
pub fn train(cfg: &Config, iterations: usize, device: &Device) -> anyhow::Result<BenchReport> {
    anyhow::ensure!(iterations > 0, "--iterations must be >= 1");
    let bs = cfg.train.batch_size;
    let (vs, policy, batch) = setup(cfg, bs, device)?;
    let mut opt = AdamW::new(&cfg.train);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let (mut times, mut phases) = (Vec::new(), [Vec::new(), Vec::new(), Vec::new()]);
    for i in 0..=iterations {
        let t0 = Instant::now();
        let noise = Noise::draw(&mut rng, bs, cfg.model.horizon, policy.spec.action_dim, device)?;
        let losses = policy.loss(&batch, &noise, &mut Ctx { train: true, rng: &mut rng })?;
        losses.total.to_scalar::<f32>()?;
        let t1 = Instant::now();
        let grads = losses.total.backward()?;
        let t2 = Instant::now();
        let (_, scale) = clip_factor(&vs, &grads, cfg.train.grad_clip)?;
        opt.step(&vs, &grads, cfg.train.lr, scale)?;
        device.synchronize()?;
        if i > 0 {
            times.push(t0.elapsed().as_secs_f64());
            phases[0].push((t1 - t0).as_secs_f64());
            phases[1].push((t2 - t1).as_secs_f64());
            phases[2].push(t2.elapsed().as_secs_f64());
        }
    }
    let (median, min) = stats(&mut times);
    let mut r = report("train", cfg, &policy, &vs, bs, iterations, median, min);
    r.phases_s = Some(phases.map(|mut p| stats(&mut p).0));
    Ok(r)
}

/// ResNet18 features of one [1, 3, size, size] image in eval mode: (median, best) seconds.
pub fn resnet(size: usize, iterations: usize) -> anyhow::Result<(f64, f64)> {
    use crate::policy::encoder::ImageBackbone;
    anyhow::ensure!(size >= 32 && size % 32 == 0, "--size {size} must be a multiple of 32");
    anyhow::ensure!(iterations > 0, "--iterations must be >= 1");
    let mut vs = VarStore::default();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let net = crate::policy::resnet::ResNet18::new(
        &mut crate::nn::Builder::new(&mut vs, &mut rng, Device::Cpu, candle_core::DType::F32), size, false)?;
    let x = candle_core::Tensor::rand(0f32, 1f32, (1, 3, size, size), &Device::Cpu)?;
    let mut times = Vec::new();
    for i in 0..=iterations {
        let t0 = Instant::now();
        net.forward(&x, &mut Ctx { train: false, rng: &mut rng })?.sum_all()?.to_scalar::<f32>()?;
        if i > 0 {
            times.push(t0.elapsed().as_secs_f64());
        }
    }
    Ok(stats(&mut times))
}

/// One chunk at batch 1: the encoder once, then 10 Euler steps of the decoder.
pub fn infer(cfg: &Config, iterations: usize, device: &Device) -> anyhow::Result<BenchReport> {
    anyhow::ensure!(iterations > 0, "--iterations must be >= 1");
    let (vs, policy, batch) = setup(cfg, 1, device)?;
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut times = Vec::new();
    for i in 0..=iterations {
        let zeta = randn(&mut rng, &[1, cfg.model.horizon, policy.spec.action_dim], device)?;
        device.synchronize()?;
        let t0 = Instant::now();
        let out = policy.sample(&batch.obs, &zeta, 10, false)?;
        out.actions.to_vec3::<f32>()?;
        if i > 0 {
            times.push(t0.elapsed().as_secs_f64());
        }
    }
    let (median, min) = stats(&mut times);
    Ok(report("infer", cfg, &policy, &vs, 1, iterations, median, min))
}

#[allow(clippy::too_many_arguments)]
fn report(what: &str, cfg: &Config, policy: &Policy, vs: &VarStore, bs: usize, iterations: usize, median: f64, min: f64) -> BenchReport {
    let train = what == "train";
    BenchReport {
        what: what.into(),
        preset: cfg.preset.clone(),
        method: cfg.method,
        parameters: vs.num_elements(),
        batch_size: bs,
        iterations,
        median_s: median,
        min_s: min,
        steps_per_s: train.then(|| 1.0 / median),
        samples_per_s: train.then(|| bs as f64 / median),
        ms_per_chunk: (!train).then(|| median * 1e3),
        threads: candle_core::utils::get_num_threads(),
        phases_s: None,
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
