//! AdamW with decoupled weight decay (Loshchilov & Hutter), linear warm-up + cosine decay, and
//! global-norm gradient clipping, matching `torch.optim.AdamW` and `clip_grad_norm_`.

use std::collections::{BTreeMap, HashMap};

use candle_core::backprop::GradStore;
use candle_core::{CpuStorage, DType, InplaceOp2, Layout, Result, Storage, Tensor, bail};
use rayon::prelude::*;

use crate::nn::VarStore;
use crate::train::Schedule;
use crate::train::TrainConfig;

/// Elements per rayon task of the fused CPU passes.
const CHUNK: usize = 1 << 14;

pub struct AdamW {
    /// First and second moment of each parameter, stacked as [2, ..shape].
    pub moments: BTreeMap<String, Tensor>,
    /// Number of updates applied so far.
    pub t: usize,
    betas: [f64; 2],
    eps: f64,
    weight_decay: f64,
    /// (parameter-name prefix, learning-rate multiplier) of the groups the model declares.
    groups: Vec<(String, f64)>,
}

impl AdamW {
    pub fn new(cfg: &TrainConfig, groups: Vec<(String, f64)>) -> Self {
        Self { moments: BTreeMap::new(), t: 0, betas: cfg.betas, eps: cfg.eps, weight_decay: cfg.weight_decay, groups }
    }

    /// One update with learning rate `lr`; each gradient is multiplied by `grad_scale` (clipping).
    /// Parameters without a gradient are skipped, as torch skips `grad is None`. On the CPU the
    /// moments and the parameter (f32) are updated in place in two fused passes.
    pub fn step(&mut self, vs: &VarStore, grads: &GradStore, lr: f64, grad_scale: f64) -> Result<()> {
        self.t += 1;
        let [b1, b2] = self.betas;
        let (c1, c2) = (1.0 - b1.powi(self.t as i32), 1.0 - b2.powi(self.t as i32));
        for (name, var) in vs.iter() {
            let Some(g) = grads.get(var.as_tensor()) else { continue };
            let lr = lr * self.groups.iter().find(|(prefix, _)| name.starts_with(prefix.as_str())).map_or(1.0, |g| g.1);
            let p = var.as_tensor();
            let mv = match self.moments.get(name) {
                Some(mv) => mv.clone(),
                None => Tensor::zeros([&[2], p.dims()].concat(), p.dtype(), p.device())?,
            };
            let update = Update { lr, decay: 1.0 - lr * self.weight_decay, c1, c2, eps: self.eps };
            if crate::nn::fused(p.device()) && p.dtype() == DType::F32 {
                mv.inplace_op2(&g.detach().contiguous()?, &Moments { b1, b2, scale: grad_scale })?;
                p.inplace_op2(&mv, &update)?;
                self.moments.insert(name.clone(), mv);
            } else {
                // Detached: otherwise each moment would keep the previous step's whole graph alive.
                let g = (g.detach() * grad_scale)?;
                let m = ((mv.get(0)? * b1)? + (&g * (1.0 - b1))?)?;
                let v = ((mv.get(1)? * b2)? + (g.sqr()? * (1.0 - b2))?)?;
                let denom = ((&v / c2)?.sqrt()? + self.eps)?;
                var.set(&((p * update.decay)? - (((&m / c1)? / denom)? * lr)?)?.detach())?;
                self.moments.insert(name.clone(), Tensor::stack(&[m, v], 0)?.detach());
            }
        }
        Ok(())
    }

    /// Moment tensors as `m.NAME` / `v.NAME` for the checkpoint.
    pub fn state(&self) -> Result<HashMap<String, Tensor>> {
        let mut out = HashMap::new();
        for (k, mv) in &self.moments {
            out.insert(format!("m.{k}"), mv.get(0)?.copy()?);
            out.insert(format!("v.{k}"), mv.get(1)?.copy()?);
        }
        Ok(out)
    }

    pub fn load_state(&mut self, t: usize, tensors: HashMap<String, Tensor>, vs: &VarStore) -> anyhow::Result<()> {
        self.t = t;
        let mut halves: BTreeMap<String, [Option<Tensor>; 2]> = BTreeMap::new();
        for (key, tensor) in tensors {
            let (kind, name) = key.split_once('.').ok_or_else(|| anyhow::anyhow!("optimizer state: bad key {key}"))?;
            let var = vs.get(name).ok_or_else(|| anyhow::anyhow!("optimizer state: {key} names no model parameter"))?;
            anyhow::ensure!(
                tensor.dims() == var.dims(),
                "optimizer state: {key} has shape {:?}, parameter has {:?}",
                tensor.dims(),
                var.dims()
            );
            let slot = match kind {
                "m" => 0,
                "v" => 1,
                _ => anyhow::bail!("optimizer state: bad key {key}"),
            };
            halves.entry(name.to_string()).or_default()[slot] = Some(tensor.to_device(var.device())?);
        }
        for (name, [m, v]) in halves {
            let (Some(m), Some(v)) = (m, v) else { anyhow::bail!("optimizer state: {name} lacks its m or v moment") };
            self.moments.insert(name, Tensor::stack(&[m, v], 0)?);
        }
        Ok(())
    }
}

/// Contiguous f32 data of a CPU storage, or an error naming `op`.
fn f32s<'a>(s: &'a CpuStorage, l: &Layout, op: &str) -> Result<&'a [f32]> {
    match (s, l.contiguous_offsets()) {
        (CpuStorage::F32(v), Some((a, b))) => Ok(&v[a..b]),
        _ => bail!("{op}: needs a contiguous f32 tensor"),
    }
}

fn f32s_mut<'a>(s: &'a mut CpuStorage, l: &Layout, op: &str) -> Result<&'a mut [f32]> {
    match (s, l.contiguous_offsets()) {
        (CpuStorage::F32(v), Some((a, b))) => Ok(&mut v[a..b]),
        _ => bail!("{op}: needs a contiguous f32 tensor"),
    }
}

/// m <- b1 m + (1 - b1) s g, v <- b2 v + (1 - b2) (s g)^2 on the stacked [2, ..] moments.
struct Moments {
    b1: f64,
    b2: f64,
    scale: f64,
}

impl InplaceOp2 for Moments {
    fn name(&self) -> &'static str {
        "adamw-moments"
    }

    fn cpu_fwd(&self, s1: &mut CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<()> {
        let g = f32s(s2, l2, self.name())?;
        let (m, v) = f32s_mut(s1, l1, self.name())?.split_at_mut(g.len());
        let (b1, b2, s) = (self.b1 as f32, self.b2 as f32, self.scale as f32);
        (m.par_chunks_mut(CHUNK), v.par_chunks_mut(CHUNK), g.par_chunks(CHUNK)).into_par_iter().for_each(|(m, v, g)| {
            for ((m, v), &g) in m.iter_mut().zip(v.iter_mut()).zip(g) {
                let g = g * s;
                *m = b1 * *m + (1.0 - b1) * g;
                *v = b2 * *v + (1.0 - b2) * g * g;
            }
        });
        Ok(())
    }
}

/// theta <- theta (1 - lr wd) - lr (m / c1) / (sqrt(v / c2) + eps).
struct Update {
    lr: f64,
    decay: f64,
    c1: f64,
    c2: f64,
    eps: f64,
}

impl InplaceOp2 for Update {
    fn name(&self) -> &'static str {
        "adamw-update"
    }

    fn cpu_fwd(&self, s1: &mut CpuStorage, l1: &Layout, s2: &CpuStorage, l2: &Layout) -> Result<()> {
        let p = f32s_mut(s1, l1, self.name())?;
        let (m, v) = f32s(s2, l2, self.name())?.split_at(p.len());
        let (lr, decay, c1, c2, eps) = (self.lr as f32, self.decay as f32, self.c1 as f32, self.c2 as f32, self.eps as f32);
        (p.par_chunks_mut(CHUNK), m.par_chunks(CHUNK), v.par_chunks(CHUNK)).into_par_iter().for_each(|(p, m, v)| {
            for ((p, &m), &v) in p.iter_mut().zip(m).zip(v) {
                *p = *p * decay - lr * (m / c1) / ((v / c2).sqrt() + eps);
            }
        });
        Ok(())
    }
}

/// Learning rate at 0-based `step`: linear warm-up to `lr`, then cosine decay to 0 at `steps` or constant.
pub fn lr_at(cfg: &TrainConfig, step: usize) -> f64 {
    if step < cfg.warmup_steps {
        return cfg.lr * (step + 1) as f64 / cfg.warmup_steps as f64;
    }
    if cfg.schedule == Schedule::Constant {
        return cfg.lr;
    }
    let span = cfg.steps.saturating_sub(cfg.warmup_steps).max(1) as f64;
    let progress = ((step - cfg.warmup_steps) as f64 / span).min(1.0);
    cfg.lr * 0.5 * (1.0 + (std::f64::consts::PI * progress).cos())
}

/// Global L2 norm of all gradients and the factor that clips it to `max_norm` (torch semantics).
pub fn clip_factor(vs: &VarStore, grads: &GradStore, max_norm: f64) -> Result<(f64, f64)> {
    let mut sq = 0f64;
    for (_, var) in vs.iter() {
        let Some(g) = grads.get(var.as_tensor()) else { continue };
        let (storage, layout) = g.storage_and_layout();
        sq += match (&*storage, layout.contiguous_offsets()) {
            (Storage::Cpu(CpuStorage::F32(v)), Some((a, b))) => {
                v[a..b].par_chunks(CHUNK).map(|c| c.iter().map(|&x| (x as f64) * (x as f64)).sum::<f64>()).sum::<f64>()
            }
            _ => {
                drop(storage);
                g.sqr()?.sum_all()?.to_dtype(DType::F64)?.to_scalar::<f64>()?
            }
        };
    }
    let norm = sq.sqrt();
    let scale = if max_norm > 0.0 { (max_norm / (norm + 1e-6)).min(1.0) } else { 1.0 };
    Ok((norm, scale))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::Config;

    #[test]
    fn schedule_warms_up_then_decays_to_zero() {
        let mut c = Config::resolve("tiny", None, &[]).unwrap().train;
        c.steps = 110;
        c.warmup_steps = 10;
        assert!((lr_at(&c, 0) - c.lr / 10.0).abs() < 1e-12);
        assert!((lr_at(&c, 9) - c.lr).abs() < 1e-12);
        assert!((lr_at(&c, 60) - c.lr * 0.5).abs() < 1e-9);
        assert!(lr_at(&c, 110) < 1e-12);
        c.schedule = Schedule::Constant;
        assert!((lr_at(&c, 4) - c.lr / 2.0).abs() < 1e-12);
        assert_eq!((lr_at(&c, 60), lr_at(&c, 110)), (c.lr, c.lr));
    }

    #[test]
    fn adamw_matches_hand_computed_update() {
        // One parameter, constant gradient 2: after one step theta = theta(1 - lr wd) - lr * sign(g).
        let mut c = Config::resolve("tiny", None, &[]).unwrap().train;
        c.weight_decay = 0.1;
        let mut vs = VarStore::default();
        let var = candle_core::Var::new(&[1.0f32, -3.0], &candle_core::Device::Cpu).unwrap();
        vs.insert("w".into(), var.clone());
        let loss = (var.as_tensor() * 2.0).unwrap().sum_all().unwrap();
        let grads = loss.backward().unwrap();
        let mut opt = AdamW::new(&c, Vec::new());
        opt.step(&vs, &grads, 0.01, 1.0).unwrap();
        let got = var.as_tensor().to_vec1::<f32>().unwrap();
        let want = [1.0 * (1.0 - 0.001) - 0.01, -3.0 * (1.0 - 0.001) - 0.01];
        for (g, w) in got.iter().zip(want) {
            assert!((g - w as f32).abs() < 1e-6, "{got:?} vs {want:?}");
        }
        // A declared parameter group takes its multiple of the learning rate.
        let groups = vec![("priors.".to_string(), 10.0)];
        let mut vs = VarStore::default();
        let prior = candle_core::Var::new(&[1.0f32], &candle_core::Device::Cpu).unwrap();
        vs.insert("priors.mu.weight".into(), prior.clone());
        let grads = (prior.as_tensor() * 2.0).unwrap().sum_all().unwrap().backward().unwrap();
        AdamW::new(&c, groups.clone()).step(&vs, &grads, 0.01, 1.0).unwrap();
        let got = prior.as_tensor().to_vec1::<f32>().unwrap()[0];
        assert!((got - (1.0 * (1.0 - 0.01) - 0.1)).abs() < 1e-6, "{got}");

        // A gradient that depends on the parameter (d/dw w^2 = 2w) carries autograd history;
        // the stored moments must not keep it (that leaked every step's graph).
        let grads = prior.as_tensor().sqr().unwrap().sum_all().unwrap().backward().unwrap();
        assert!(grads.get(prior.as_tensor()).unwrap().track_op(), "the test needs a tracked gradient");
        let mut opt = AdamW::new(&c, groups);
        opt.step(&vs, &grads, 0.01, 1.0).unwrap();
        assert!(opt.moments.values().all(|t| !t.track_op()));
    }

    #[test]
    fn fused_adamw_matches_scalar_reference_over_steps() {
        adamw_matches_scalar_reference();
    }

    #[test]
    fn tensor_adamw_matches_scalar_reference_over_steps() {
        crate::nn::primitive_ops(adamw_matches_scalar_reference); // the update CUDA runs
    }

    fn adamw_matches_scalar_reference() {
        // torch.optim.AdamW in f64 on 40 000 elements (several rayon chunks), clip scale 0.5.
        let c = Config::resolve("tiny", None, &[]).unwrap().train;
        let n = 40_000;
        let init: Vec<f32> = (0..n).map(|i| ((i * 7919 % 1000) as f32 / 500.0) - 1.0).collect();
        let var = candle_core::Var::new(init.as_slice(), &candle_core::Device::Cpu).unwrap();
        let mut vs = VarStore::default();
        vs.insert("w".into(), var.clone());
        let mut opt = AdamW::new(&c, Vec::new());
        let (mut p, mut m, mut v): (Vec<f64>, Vec<f64>, Vec<f64>) = (init.iter().map(|&x| x as f64).collect(), vec![0.0; n], vec![0.0; n]);
        let [b1, b2] = c.betas;
        for t in 1..=3 {
            // d/dw sum(w^3 / 3) = w^2: a gradient that differs per element and per step.
            let loss = (var.as_tensor().powf(3.0).unwrap() / 3.0).unwrap().sum_all().unwrap();
            let g = loss.backward().unwrap();
            let lr = 1e-2 * t as f64;
            opt.step(&vs, &g, lr, 0.5).unwrap();
            for i in 0..n {
                let gi = p[i] * p[i] * 0.5;
                m[i] = b1 * m[i] + (1.0 - b1) * gi;
                v[i] = b2 * v[i] + (1.0 - b2) * gi * gi;
                let (mh, vh) = (m[i] / (1.0 - b1.powi(t)), v[i] / (1.0 - b2.powi(t)));
                p[i] = p[i] * (1.0 - lr * c.weight_decay) - lr * mh / (vh.sqrt() + c.eps);
            }
        }
        let got = var.as_tensor().to_vec1::<f32>().unwrap();
        let worst = got.iter().zip(&p).map(|(&a, &b)| (a as f64 - b).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-5, "max |lafm - reference| = {worst}");
    }
}
