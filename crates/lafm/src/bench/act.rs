//! `lafm bench act`: ACT's hot paths on random inputs of a preset's shapes: the training
//! forward + backward (CVAE posterior, L1 + KL) at a batch size, and one chunk at batch 1 (z = 0).

use std::time::Instant;

use candle_core::{DType, Device, Tensor};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::{Stats, repeat, threads};
use crate::data::{Batch, DatasetSpec, Observation};
use crate::nn::{Ctx, Streams, randn};
use crate::policy::act::{ActConfig, build};

#[derive(Serialize)]
pub struct ActBenchReport {
    pub preset: String,
    pub parameters: usize,
    pub image_size: usize,
    pub cameras: usize,
    pub batch_size: usize,
    pub iterations: usize,
    pub threads: usize,
    /// Median seconds of the loss forward, the backward, and one batch-1 chunk.
    pub forward_s: f64,
    pub backward_s: f64,
    pub sample_s: f64,
    pub train_samples_per_s: f64,
}

fn batch(spec: &DatasetSpec, b: usize, rng: &mut ChaCha8Rng, device: &Device) -> candle_core::Result<Batch> {
    let s = spec.image_size;
    let images = spec.cameras.iter().map(|_| Tensor::rand(0f32, 1f32, (b, 3, s, s), device)).collect::<candle_core::Result<_>>()?;
    Ok(Batch {
        obs: Observation { images, state: randn(rng, &[b, spec.state_dim], device)?, text: Tensor::zeros((b, 1), DType::F32, device)? },
        actions: randn(rng, &[b, spec.horizon, spec.action_dim], device)?,
        action_is_pad: Tensor::zeros((b, spec.horizon), DType::F32, device)?,
        latent_action: None,
    })
}

/// Times `iterations` training forward + backward passes and batch-1 chunks after one warm-up
/// each; MetaWorld shapes (39-d state, 4-d action).
pub fn run(
    preset: &str,
    image_size: usize,
    cameras: usize,
    batch_size: Option<usize>,
    iterations: usize,
    device: &Device,
) -> anyhow::Result<ActBenchReport> {
    let (cfg, train): (ActConfig, _) = ActConfig::preset(preset)?;
    let bs = batch_size.unwrap_or(train.batch_size);
    let spec = DatasetSpec {
        cameras: (0..cameras).map(|i| format!("observation.images.cam{i}")).collect(),
        image_size,
        state_dim: 39,
        action_dim: 4,
        horizon: cfg.chunk_size,
        tasks: Vec::new(),
        num_labels: None,
        norm: None,
    };
    let (vs, act) = build(&cfg, &spec, device, 0)?;
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let train_batch = batch(&spec, bs, &mut rng, device)?;
    let one = batch(&spec, 1, &mut rng, device)?;
    let mut step = 0;
    let runs = repeat(iterations, || {
        let mut streams = Streams::new(0, step, 0, bs);
        step += 1;
        let noise = act.draw_noise(&mut streams, device)?;
        let t0 = Instant::now();
        let losses = act.loss(&train_batch, &noise, 1.0, &mut Ctx::train(&mut streams))?;
        losses.total.to_dtype(DType::F32)?.to_scalar::<f32>()?;
        let t1 = Instant::now();
        losses.total.backward()?;
        device.synchronize()?;
        let t2 = Instant::now();
        act.sample(&one.obs)?.flatten_all()?.to_vec1::<f32>()?;
        Ok([t1 - t0, t2 - t1, t2.elapsed()].map(|d| d.as_secs_f64()))
    })?;
    let median = |i: usize| Stats::new(runs.iter().map(|r| r[i]).collect()).median();
    let (forward_s, backward_s, sample_s) = (median(0), median(1), median(2));
    Ok(ActBenchReport {
        preset: preset.to_string(),
        parameters: vs.num_elements(),
        image_size,
        cameras,
        batch_size: bs,
        iterations,
        threads: threads(),
        forward_s,
        backward_s,
        sample_s,
        train_samples_per_s: bs as f64 / (forward_s + backward_s),
    })
}

impl std::fmt::Display for ActBenchReport {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(
            f,
            "bench act preset={} params={} {}x{}x{} batch={} threads={}: forward {:.3} s + backward {:.3} s = {:.1} samples/s; chunk at batch 1 {:.1} ms (medians of {})",
            self.preset,
            self.parameters,
            self.cameras,
            self.image_size,
            self.image_size,
            self.batch_size,
            self.threads,
            self.forward_s,
            self.backward_s,
            self.train_samples_per_s,
            self.sample_s * 1e3,
            self.iterations
        )
    }
}
