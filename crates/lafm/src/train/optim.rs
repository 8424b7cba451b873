//! AdamW with decoupled weight decay (Loshchilov & Hutter), linear warm-up + cosine decay, and
//! global-norm gradient clipping, matching `torch.optim.AdamW` and `clip_grad_norm_`.

use std::collections::{BTreeMap, HashMap};

use candle_core::backprop::GradStore;
use candle_core::{Result, Tensor};

use crate::config::TrainConfig;
use crate::nn::VarStore;

pub struct AdamW {
    pub m: BTreeMap<String, Tensor>,
    pub v: BTreeMap<String, Tensor>,
    /// Number of updates applied so far.
    pub t: usize,
    betas: [f64; 2],
    eps: f64,
    weight_decay: f64,
    prior_lr_scale: f64,
}

impl AdamW {
    pub fn new(cfg: &TrainConfig) -> Self {
        Self { m: BTreeMap::new(), v: BTreeMap::new(), t: 0, betas: cfg.betas, eps: cfg.eps, weight_decay: cfg.weight_decay, prior_lr_scale: cfg.prior_lr_scale }
    }

    /// One update with learning rate `lr`; each gradient is multiplied by `grad_scale` (clipping).
    /// Parameters without a gradient are skipped, as torch skips `grad is None`.
    pub fn step(&mut self, vs: &VarStore, grads: &GradStore, lr: f64, grad_scale: f64) -> Result<()> {
        self.t += 1;
        let [b1, b2] = self.betas;
        let c1 = 1.0 - b1.powi(self.t as i32);
        let c2 = 1.0 - b2.powi(self.t as i32);
        for (name, var) in vs.iter() {
            let Some(g) = grads.get(var.as_tensor()) else { continue };
            let lr = if name.starts_with("priors.") { lr * self.prior_lr_scale } else { lr };
            // Detached: otherwise each moment would keep the previous step's whole graph alive.
            let g = (g.detach() * grad_scale)?;
            let m = match self.m.get(name) {
                Some(m) => ((m * b1)? + (&g * (1.0 - b1))?)?,
                None => (&g * (1.0 - b1))?,
            };
            let v = match self.v.get(name) {
                Some(v) => ((v * b2)? + (g.sqr()? * (1.0 - b2))?)?,
                None => (g.sqr()? * (1.0 - b2))?,
            };
            let denom = ((&v / c2)?.sqrt()? + self.eps)?;
            let update = ((&m / c1)? / denom)?;
            let decayed = (var.as_tensor() * (1.0 - lr * self.weight_decay))?;
            var.set(&(decayed - (update * lr)?)?.detach())?;
            self.m.insert(name.clone(), m.detach());
            self.v.insert(name.clone(), v.detach());
        }
        Ok(())
    }

    /// Moment tensors as `m.NAME` / `v.NAME` for the checkpoint.
    pub fn state(&self) -> HashMap<String, Tensor> {
        let m = self.m.iter().map(|(k, t)| (format!("m.{k}"), t.clone()));
        m.chain(self.v.iter().map(|(k, t)| (format!("v.{k}"), t.clone()))).collect()
    }

    pub fn load_state(&mut self, t: usize, tensors: HashMap<String, Tensor>, vs: &VarStore) -> anyhow::Result<()> {
        self.t = t;
        for (key, tensor) in tensors {
            let (kind, name) = key.split_once('.').ok_or_else(|| anyhow::anyhow!("optimizer state: bad key {key}"))?;
            let var = vs.get(name).ok_or_else(|| anyhow::anyhow!("optimizer state: {key} names no model parameter"))?;
            anyhow::ensure!(tensor.dims() == var.dims(), "optimizer state: {key} has shape {:?}, parameter has {:?}", tensor.dims(), var.dims());
            match kind {
                "m" => self.m.insert(name.to_string(), tensor),
                "v" => self.v.insert(name.to_string(), tensor),
                _ => anyhow::bail!("optimizer state: bad key {key}"),
            };
        }
        Ok(())
    }
}

/// Learning rate at 0-based `step`: linear warm-up to `lr`, then cosine decay to 0 at `steps`.
pub fn lr_at(cfg: &TrainConfig, step: usize) -> f64 {
    if step < cfg.warmup_steps {
        return cfg.lr * (step + 1) as f64 / cfg.warmup_steps as f64;
    }
    let span = cfg.steps.saturating_sub(cfg.warmup_steps).max(1) as f64;
    let progress = ((step - cfg.warmup_steps) as f64 / span).min(1.0);
    cfg.lr * 0.5 * (1.0 + (std::f64::consts::PI * progress).cos())
}

/// Global L2 norm of all gradients and the factor that clips it to `max_norm` (torch semantics).
pub fn clip_factor(vs: &VarStore, grads: &GradStore, max_norm: f64) -> Result<(f64, f64)> {
    let mut sq = 0f64;
    for (_, var) in vs.iter() {
        if let Some(g) = grads.get(var.as_tensor()) {
            sq += g.sqr()?.sum_all()?.to_dtype(candle_core::DType::F64)?.to_scalar::<f64>()?;
        }
    }
    let norm = sq.sqrt();
    let scale = if max_norm > 0.0 { (max_norm / (norm + 1e-6)).min(1.0) } else { 1.0 };
    Ok((norm, scale))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    #[test]
    fn schedule_warms_up_then_decays_to_zero() {
        let mut c = Config::resolve("tiny", None, &[]).unwrap().train;
        c.steps = 110;
        c.warmup_steps = 10;
        assert!((lr_at(&c, 0) - c.lr / 10.0).abs() < 1e-12);
        assert!((lr_at(&c, 9) - c.lr).abs() < 1e-12);
        assert!((lr_at(&c, 60) - c.lr * 0.5).abs() < 1e-9);
        assert!(lr_at(&c, 110) < 1e-12);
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
        let mut opt = AdamW::new(&c);
        opt.step(&vs, &grads, 0.01, 1.0).unwrap();
        let got = var.as_tensor().to_vec1::<f32>().unwrap();
        let want = [1.0 * (1.0 - 0.001) - 0.01, -3.0 * (1.0 - 0.001) - 0.01];
        for (g, w) in got.iter().zip(want) {
            assert!((g - w as f32).abs() < 1e-6, "{got:?} vs {want:?}");
        }
        // The prior tables take prior_lr_scale times the learning rate.
        c.prior_lr_scale = 10.0;
        let mut vs = VarStore::default();
        let prior = candle_core::Var::new(&[1.0f32], &candle_core::Device::Cpu).unwrap();
        vs.insert("priors.mu.weight".into(), prior.clone());
        let grads = (prior.as_tensor() * 2.0).unwrap().sum_all().unwrap().backward().unwrap();
        AdamW::new(&c).step(&vs, &grads, 0.01, 1.0).unwrap();
        let got = prior.as_tensor().to_vec1::<f32>().unwrap()[0];
        assert!((got - (1.0 * (1.0 - 0.01) - 0.1)).abs() < 1e-6, "{got}");

        // A gradient that depends on the parameter (d/dw w^2 = 2w) carries autograd history;
        // the stored moments must not keep it (that leaked every step's graph).
        let grads = prior.as_tensor().sqr().unwrap().sum_all().unwrap().backward().unwrap();
        assert!(grads.get(prior.as_tensor()).unwrap().track_op(), "the test needs a tracked gradient");
        let mut opt = AdamW::new(&c);
        opt.step(&vs, &grads, 0.01, 1.0).unwrap();
        assert!(opt.m.values().chain(opt.v.values()).all(|t| !t.track_op()));
    }
}
