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
    /// Micro-batches per step: the step's batch (on each rank, its part) is computed in this many
    /// parts whose gradients add up (issue 38); train.batch_size stays the global batch.
    #[serde(default = "one_usize")]
    pub accumulate: usize,
    /// With several ranks, train-mode BatchNorm normalises with the whole global batch's
    /// statistics (SyncBN); false: each rank's own (local) statistics, as asked for.
    #[serde(default = "crate::config::yes")]
    pub sync_batch_norm: bool,
    /// With several ranks, every this many steps (and at the end) the ranks compare a checksum of
    /// their parameters and stop with an error if they differ.
    #[serde(default = "hundred")]
    pub checksum_every: usize,
    /// Size of one gradient bucket of the cross-rank all-reduce (MB of f32 gradients).
    #[serde(default = "bucket_mb")]
    pub bucket_mb: f64,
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

fn one_usize() -> usize {
    1
}

fn hundred() -> usize {
    100
}

fn bucket_mb() -> f64 {
    25.0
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
        c.check(t.accumulate > 0, "train.accumulate must be > 0");
        c.check(
            t.batch_size.is_multiple_of(t.accumulate.max(1)),
            format!("train.batch_size ({}) must be a multiple of train.accumulate ({})", t.batch_size, t.accumulate),
        );
        c.check(t.checksum_every > 0, "train.checksum_every must be > 0");
        c.check(t.bucket_mb > 0.0 && t.bucket_mb.is_finite(), "train.bucket_mb must be > 0");
    }
}

/// Whether `name` is `cpu`, `cuda` or `cuda:N`.
pub fn device_name_ok(name: &str) -> bool {
    name == "cpu"
        || name.strip_prefix("cuda").is_some_and(|i| i.is_empty() || i.strip_prefix(':').is_some_and(|n| n.parse::<usize>().is_ok()))
}

/// `cpu`, `cuda` (GPU `dist::local_rank()`: 0 unless a launcher started several ranks on the machine)
/// or `cuda:N`; a CUDA device in a build without `--features cuda` is an error.
pub fn device(name: &str) -> anyhow::Result<candle_core::Device> {
    use candle_core::Device;
    let cuda = |i: usize| Device::new_cuda(i).map_err(|e| anyhow::anyhow!("device {name}: {e}"));
    match name {
        "cpu" => Ok(Device::Cpu),
        // One process per GPU: the rank's index on its machine picks it.
        "cuda" => cuda(super::dist::local_rank()),
        other => match other.strip_prefix("cuda:").and_then(|i| i.parse().ok()) {
            Some(i) => cuda(i),
            None => anyhow::bail!("device {other:?}: expected cpu, cuda or cuda:N"),
        },
    }
}
