//! `lafm bench lam`: LAM training steps/s and labelling frames/s on `synthetic:moving` at the
//! preset's shapes (median over the iterations after one warm-up).

use std::fmt;
use std::time::Instant;

use candle_core::Device;
use serde::Serialize;

use super::{Stats, repeat, threads};
use crate::data::{FrameSource, moving};
use crate::lam::{Lam, LamConfig, Source, train};
use crate::nn::{Ctx, Streams, VarStore};
use crate::train::optim::{AdamW, clip_factor};

#[derive(Serialize)]
pub struct LamReport {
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

pub fn lam(cfg: &LamConfig, iterations: usize, label_batch: usize) -> anyhow::Result<LamReport> {
    let device = Device::Cpu;
    let src = [Source { dataset: "synthetic:moving".into(), camera: moving::CAMERA.into() }];
    let (frames, pairs) = train::open_sources(cfg, &src)?;
    let refs: Vec<&dyn FrameSource> = frames.iter().map(|f| f.as_ref()).collect();
    let (size, patch, bs) = (cfg.model.image_size, cfg.model.patch_size, cfg.train.batch_size);
    let mut vs = VarStore::default();
    let model = Lam::new(&mut vs, &cfg.model, 0, &device)?;
    let mut opt = AdamW::new(&cfg.train, Vec::new());
    let batch: Vec<_> = (0..bs).map(|i| pairs[i * 7 % pairs.len()]).collect();
    let (x0, x1, _) = train::load_batch(&refs, &batch, size, patch, &device)?;
    let mut step = 0;
    let train = Stats::new(repeat(iterations, || {
        let t0 = Instant::now();
        let mut streams = Streams::new(0, step, 0, bs);
        step += 1;
        crate::nn::on_pool(|| -> anyhow::Result<()> {
            let o = model.forward(&x0, &x1, &mut Ctx::train(&mut streams))?;
            let grads = (&o.pred - &x1)?.sqr()?.mean_all()?.backward()?;
            let (_, scale) = clip_factor(&vs, &grads, cfg.train.grad_clip)?;
            opt.step(&vs, &grads, cfg.train.lr, scale)?;
            Ok(model.vq.record(&o.codes)?)
        })?;
        Ok(t0.elapsed().as_secs_f64())
    })?);
    let label: Vec<_> = (0..label_batch).map(|i| pairs[i * 5 % pairs.len()]).collect();
    let labelling = Stats::new(repeat(iterations, || {
        let t0 = Instant::now();
        let (x0, x1, _) = train::load_batch(&refs, &label, size, patch, &device)?;
        model.codes(&x0, &x1)?;
        Ok(t0.elapsed().as_secs_f64())
    })?);
    Ok(LamReport {
        preset: cfg.preset.clone(),
        parameters: vs.num_elements(),
        image_size: size,
        batch_size: bs,
        iterations,
        threads: threads(),
        train_steps_per_s: 1.0 / train.median(),
        train_samples_per_s: bs as f64 / train.median(),
        label_frames_per_s: label_batch as f64 / labelling.median(),
        label_batch,
    })
}

impl fmt::Display for LamReport {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(
            f,
            "bench lam preset={} params={} image={} batch={} threads={}: {:.3} train steps/s ({:.1} samples/s), {:.1} labelling frames/s (batch {}; median of {})",
            self.preset,
            self.parameters,
            self.image_size,
            self.batch_size,
            self.threads,
            self.train_steps_per_s,
            self.train_samples_per_s,
            self.label_frames_per_s,
            self.label_batch,
            self.iterations
        )
    }
}
