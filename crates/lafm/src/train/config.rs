//! The optimizer, schedule and run settings every trainer shares (paper Tables 3-4, App. C).

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    pub steps: usize,
    pub batch_size: usize,
    pub lr: f64,
    pub weight_decay: f64,
    pub warmup_steps: usize,
    /// The learning rate after warm-up.
    #[serde(default)]
    pub schedule: Schedule,
    pub betas: [f64; 2],
    pub eps: f64,
    /// Global-norm gradient clipping threshold (0 disables).
    pub grad_clip: f64,
    /// Learning-rate multiplier of the parameter group a policy declares as its priors; 1 is the
    /// paper's single lr (the LAM has no such group).
    #[serde(default = "one")]
    pub prior_lr_scale: f64,
    pub log_every: usize,
    pub checkpoint_every: usize,
    pub seed: u64,
    /// `cpu`, `cuda` or `cuda:N` (see [`device`]).
    #[serde(default = "cpu")]
    pub device: String,
}

/// The learning rate after the linear warm-up.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Schedule {
    /// Cosine decay to zero at `steps` (paper App. C).
    #[default]
    Cosine,
    /// `lr` throughout (ACT, LeRobot: no scheduler).
    Constant,
}

fn one() -> f64 {
    1.0
}

fn cpu() -> String {
    "cpu".into()
}

impl TrainConfig {
    /// Records a message naming each field the trainer cannot run with.
    pub fn check(&self, c: &mut crate::config::Checks) {
        let t = self;
        c.check(device_name_ok(&t.device), format!("train.device must be cpu, cuda or cuda:N, got {:?}", t.device));
        c.check(t.steps > 0, "train.steps must be > 0");
        c.check(t.batch_size > 0, "train.batch_size must be > 0");
        c.check(t.lr > 0.0 && t.lr.is_finite(), format!("train.lr must be a positive number, got {}", t.lr));
        c.check(t.weight_decay >= 0.0, "train.weight_decay must be >= 0");
        c.check(t.betas.iter().all(|b| (0.0..1.0).contains(b)), "train.betas must be in [0, 1)");
        c.check(t.eps > 0.0, "train.eps must be > 0");
        c.check(t.grad_clip >= 0.0, "train.grad_clip must be >= 0");
        c.check(t.prior_lr_scale > 0.0 && t.prior_lr_scale.is_finite(), "train.prior_lr_scale must be > 0");
        c.check(t.log_every > 0, "train.log_every must be > 0");
        c.check(t.checkpoint_every > 0, "train.checkpoint_every must be > 0");
    }
}

/// Whether `name` is `cpu`, `cuda` or `cuda:N`.
pub fn device_name_ok(name: &str) -> bool {
    name == "cpu"
        || name.strip_prefix("cuda").is_some_and(|i| i.is_empty() || i.strip_prefix(':').is_some_and(|n| n.parse::<usize>().is_ok()))
}

/// `cpu`, `cuda` or `cuda:N`; a CUDA device in a build without `--features cuda` is an error.
pub fn device(name: &str) -> anyhow::Result<candle_core::Device> {
    use candle_core::Device;
    let cuda = |i: usize| Device::new_cuda(i).map_err(|e| anyhow::anyhow!("device {name}: {e}"));
    match name {
        "cpu" => Ok(Device::Cpu),
        "cuda" => cuda(0),
        other => match other.strip_prefix("cuda:").and_then(|i| i.parse().ok()) {
            Some(i) => cuda(i),
            None => anyhow::bail!("device {other:?}: expected cpu, cuda or cuda:N"),
        },
    }
}
