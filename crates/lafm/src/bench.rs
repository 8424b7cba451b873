//! `lafm bench train|infer`: training steps/s and per-chunk inference latency on a preset's shapes.

use std::time::Instant;

use anyhow::Context;
use candle_core::Device;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::config::Config;
use crate::data::{self, Batch, Split};
use crate::nn::{Ctx, VarStore};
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

fn device_name(d: &Device) -> String {
    match d.location() {
        candle_core::DeviceLocation::Cpu => "cpu".into(),
        candle_core::DeviceLocation::Cuda { gpu_id } => format!("cuda:{gpu_id}"),
        candle_core::DeviceLocation::Metal { gpu_id } => format!("metal:{gpu_id}"),
    }
}

fn setup(cfg: &Config, batch: usize, device: &Device) -> anyhow::Result<(VarStore, Policy, Batch)> {
    let device = device.clone();
    let ds = data::open(&cfg.dataset, Split::Train, cfg.model.backbone.image_size, cfg.model.horizon, &cfg.data)?;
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

/// `lafm bench data`: the threaded loader over a LeRobot folder.
#[derive(Serialize)]
pub struct DataBenchReport {
    pub path: std::path::PathBuf,
    pub image_size: usize,
    pub cameras: usize,
    pub workers: usize,
    pub batch_size: usize,
    pub batches: usize,
    pub seconds: f64,
    pub samples_per_s: f64,
}

/// Samples/s of [`data::loader::Loader`] (frame decoding, resize, chunking, normalisation) in
/// shuffled order, timed from the loader's start (threads start cold, nothing prefetched).
pub fn data(
    path: &std::path::Path,
    size: usize,
    workers: usize,
    batch_size: usize,
    batches: usize,
    cache_mb: usize,
) -> anyhow::Result<DataBenchReport> {
    anyhow::ensure!(batches > 0 && batch_size > 0, "--batches and --batch-size must be >= 1");
    let cfg = crate::config::DataConfig { val_fraction: 0.0, workers, cache_mb, ..Default::default() };
    let name = path.to_str().with_context(|| format!("{}: not a UTF-8 path", path.display()))?;
    anyhow::ensure!(path.is_dir(), "{}: not a dataset folder", path.display());
    let ds: std::sync::Arc<dyn data::Dataset> = data::open(name, Split::Train, size, 10, &cfg)?.into();
    let cameras = ds.spec().cameras.len();
    let sampler = crate::train::Sampler::new(0, ds.len(), Default::default());
    let t0 = Instant::now();
    let mut loader = data::loader::Loader::new(ds, sampler, batch_size, workers, cfg.prefetch);
    for _ in 0..batches {
        loader.next_batch()?;
    }
    let seconds = t0.elapsed().as_secs_f64();
    Ok(DataBenchReport {
        path: path.to_path_buf(),
        image_size: size,
        cameras,
        workers,
        batch_size,
        batches,
        seconds,
        samples_per_s: (batches * batch_size) as f64 / seconds,
    })
}

/// ResNet18 features of one [1, 3, size, size] image in eval mode: (median, best) seconds.
pub fn resnet(size: usize, iterations: usize) -> anyhow::Result<(f64, f64)> {
    use crate::policy::encoder::ImageBackbone;
    anyhow::ensure!(size >= 32 && size % 32 == 0, "--size {size} must be a multiple of 32");
    anyhow::ensure!(iterations > 0, "--iterations must be >= 1");
    let mut vs = VarStore::default();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let net = crate::policy::resnet::ResNet18::new(
        &mut crate::nn::Builder::new(&mut vs, &mut rng, Device::Cpu, candle_core::DType::F32),
        size,
        false,
    )?;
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
        let noise = policy.draw_noise(&mut rng, 1, device)?;
        device.synchronize()?;
        let t0 = Instant::now();
        let out = policy.sample(&batch.obs, &noise, 10, false)?;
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

/// `lafm bench lam`: LAM training steps/s and labelling frames/s.
#[derive(Serialize)]
pub struct LamBenchReport {
    pub preset: String,
    pub parameters: usize,
    pub image_size: usize,
    pub batch_size: usize,
    pub iterations: usize,
    pub threads: usize,
    pub train_steps_per_s: f64,
    pub train_samples_per_s: f64,
    /// Frames labelled per second: frame loading, encoder, nearest code (batch `label_batch`).
    pub label_frames_per_s: f64,
    pub label_batch: usize,
}

/// Median over `iterations` (after one warm-up) of full LAM training steps and labelling batches
/// on `synthetic:moving` at the preset's shapes.
pub fn lam(cfg: &crate::lam::LamConfig, iterations: usize, label_batch: usize) -> anyhow::Result<LamBenchReport> {
    use crate::lam::{Lam, Source, train};
    anyhow::ensure!(iterations > 0, "--iterations must be >= 1");
    let device = Device::Cpu;
    let src = [Source { dataset: "synthetic:moving".into(), camera: crate::data::moving::CAMERA.into() }];
    let (frames, pairs) = train::open_sources(cfg, &src)?;
    let refs: Vec<&dyn crate::data::FrameSource> = frames.iter().map(|f| f.as_ref()).collect();
    let (size, patch, bs) = (cfg.model.image_size, cfg.model.patch_size, cfg.train.batch_size);
    let mut vs = VarStore::default();
    let model = Lam::new(&mut vs, &cfg.model, 0, &device)?;
    let mut opt = AdamW::new(&cfg.train);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let batch: Vec<_> = (0..bs).map(|i| pairs[i * 7 % pairs.len()]).collect();
    let (x0, x1, _) = train::load_batch(&refs, &batch, size, patch, &device)?;
    let mut times = Vec::new();
    for i in 0..=iterations {
        let t0 = Instant::now();
        let o = model.forward(&x0, &x1, &mut Ctx { train: true, rng: &mut rng })?;
        let loss = (&o.pred - &x1)?.sqr()?.mean_all()?;
        let grads = loss.backward()?;
        let (_, scale) = clip_factor(&vs, &grads, cfg.train.grad_clip)?;
        opt.step(&vs, &grads, cfg.train.lr, scale)?;
        model.vq.record(&o.codes)?;
        if i > 0 {
            times.push(t0.elapsed().as_secs_f64());
        }
    }
    let (train_median, _) = stats(&mut times);
    let label: Vec<_> = (0..label_batch).map(|i| pairs[i * 5 % pairs.len()]).collect();
    let mut times = Vec::new();
    for i in 0..=iterations {
        let t0 = Instant::now();
        let (x0, x1, _) = train::load_batch(&refs, &label, size, patch, &device)?;
        model.codes(&x0, &x1, &mut rng)?;
        if i > 0 {
            times.push(t0.elapsed().as_secs_f64());
        }
    }
    let (label_median, _) = stats(&mut times);
    Ok(LamBenchReport {
        preset: cfg.preset.clone(),
        parameters: vs.num_elements(),
        image_size: size,
        batch_size: bs,
        iterations,
        threads: candle_core::utils::get_num_threads(),
        train_steps_per_s: 1.0 / train_median,
        train_samples_per_s: bs as f64 / train_median,
        label_frames_per_s: label_batch as f64 / label_median,
        label_batch,
    })
}

/// `lafm bench serve`: round-trip latency over loopback through the websocket server vs the same
/// request answered in-process (`Model::act` on the decoded request); the difference is the protocol's cost.
#[derive(Serialize)]
pub struct ServeReport {
    pub preset: String,
    pub method: crate::config::Method,
    pub iterations: usize,
    pub request_bytes: usize,
    pub image_size: usize,
    pub in_process_p50_ms: f64,
    pub in_process_p99_ms: f64,
    pub round_trip_p50_ms: f64,
    pub round_trip_p99_ms: f64,
    /// round_trip_p50 - in_process_p50.
    pub overhead_p50_ms: f64,
    /// The server's own `server_timing.infer_ms` (decode + sampling) at p50; round trip minus it is transport.
    pub server_infer_p50_ms: f64,
    /// msgpack alone, in-process: pack the request, decode it, pack the reply, unpack it (p50).
    pub codec_p50_ms: f64,
    pub threads: usize,
}

fn field<'a>(v: &'a rmpv::Value, k: &str) -> Option<&'a rmpv::Value> {
    v.as_map()?.iter().find(|(key, _)| key.as_str() == Some(k)).map(|(_, v)| v)
}

fn infer_ms(reply: &rmpv::Value) -> Option<f64> {
    field(field(reply, "server_timing")?, "infer_ms")?.as_f64()
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// Alternates one in-process and one round-trip call per iteration so both see the same load.
pub fn serve(cfg: &Config, iterations: usize, request_size: Option<usize>) -> anyhow::Result<ServeReport> {
    use crate::serve::{Mapping, Model, RawImage, ServeConfig, ServerOptions, client, protocol};
    use std::sync::Arc;
    anyhow::ensure!(iterations >= 2, "--iterations must be >= 2");
    let (_vs, policy, batch) = setup(cfg, 1, &Device::Cpu)?;
    let spec = policy.spec.clone();
    let ds = data::open(&cfg.dataset, Split::Train, cfg.model.backbone.image_size, cfg.model.horizon, &cfg.data)?;
    let table = text::embed_tasks(text::build(&cfg.model.text)?.as_ref(), &spec.tasks, cfg.model.text.cache.as_deref(), &Device::Cpu)?;
    drop(batch);
    let sample = ds.get(0)?;
    let size = request_size.unwrap_or(spec.image_size);
    let s = spec.image_size;
    let images: Vec<RawImage> = sample
        .images
        .iter()
        .map(|chw| {
            let data = (0..size * size)
                .flat_map(|p| {
                    let (y, x) = (p / size * s / size, p % size * s / size);
                    (0..3).map(move |c| (chw[c * s * s + y * s + x] * 255.0).round().clamp(0.0, 255.0) as u8)
                })
                .collect();
            RawImage { height: size, width: size, data }
        })
        .collect();
    let serve_cfg = ServeConfig::preset(Mapping::Dataset, &spec)?;
    let model = Arc::new(Model::new(policy, &table, &cfg.model.text, serve_cfg, 10)?);
    let request = model.request(&images, &sample.state, &spec.tasks[0]);
    let bytes = protocol::pack(&request);
    let decoded = protocol::parse_request(&bytes, &model.serve, model.spec())?;
    let opts = ServerOptions { api_key: None, max_message_bytes: 64 << 20, workers: 1, seed: 0, verbose: false };
    let addr = crate::serve::spawn("127.0.0.1:0", model.clone(), opts)?;
    let mut c = client::Client::connect(&format!("ws://{addr}"))?;
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    for _ in 0..3 {
        c.infer(&request)?;
        model.act(&decoded, &mut rng)?;
    }
    let (mut local, mut remote, mut server, mut codec) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let h_a = [spec.horizon, spec.action_dim];
    let chunk = vec![0.5f32; spec.horizon * spec.action_dim];
    for _ in 0..iterations {
        let t0 = Instant::now();
        model.act(&decoded, &mut rng)?;
        local.push(t0.elapsed().as_secs_f64() * 1e3);
        let t0 = Instant::now();
        let reply = c.infer(&request)?;
        remote.push(t0.elapsed().as_secs_f64() * 1e3);
        client::actions(&reply)?;
        server.push(infer_ms(&reply).context("reply without server_timing.infer_ms")?);
        let t0 = Instant::now();
        let req = protocol::parse_request(&protocol::pack(&request), &model.serve, model.spec())?;
        let reply = protocol::str_map(vec![("actions", protocol::f32_array(&h_a, &chunk))]);
        client::actions(&protocol::unpack(&protocol::pack(&reply))?)?;
        codec.push(t0.elapsed().as_secs_f64() * 1e3);
        drop(req);
    }
    for v in [&mut local, &mut remote, &mut server, &mut codec] {
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    }
    let (l50, r50) = (percentile(&local, 0.5), percentile(&remote, 0.5));
    Ok(ServeReport {
        preset: cfg.preset.clone(),
        method: cfg.method,
        iterations,
        request_bytes: bytes.len(),
        image_size: size,
        in_process_p50_ms: l50,
        in_process_p99_ms: percentile(&local, 0.99),
        round_trip_p50_ms: r50,
        round_trip_p99_ms: percentile(&remote, 0.99),
        overhead_p50_ms: r50 - l50,
        server_infer_p50_ms: percentile(&server, 0.5),
        codec_p50_ms: percentile(&codec, 0.5),
        threads: candle_core::utils::get_num_threads(),
    })
}
