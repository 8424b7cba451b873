//! How a LeRobot dataset folder becomes samples (the `[data]` section; `synthetic:*` ignore it).

use serde::{Deserialize, Serialize};

use super::NormMode;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DataConfig {
    /// Camera features in token order; empty: every camera of the dataset.
    pub cameras: Vec<String>,
    pub state_key: String,
    pub action_key: String,
    /// Normalisation of state and actions with the dataset statistics.
    pub norm: NormMode,
    /// Per-frame int64 column holding the LAM's latent-action labels (used when present).
    pub label_column: String,
    /// Random-crop augmentation in training: side fraction of the crop (1 disables it).
    pub crop_scale: f64,
    /// Fraction of episodes held out for validation (episode-level split).
    pub val_fraction: f64,
    /// Loader threads (0: load on the training thread) and batches queued ahead.
    pub workers: usize,
    pub prefetch: usize,
    /// Decoded-frame cache, MiB.
    pub cache_mb: usize,
    /// Leave out of training the frames whose LAM pair was clamped at the episode end (t + T past
    /// its last frame; T from the labelled dataset's `meta/latent_action.json`).
    pub drop_clamped_pairs: bool,
}

impl Default for DataConfig {
    fn default() -> Self {
        Self {
            cameras: Vec::new(),
            state_key: "observation.state".into(),
            action_key: "action".into(),
            norm: NormMode::MeanStd,
            label_column: "latent_action".into(),
            crop_scale: 1.0,
            val_fraction: 0.1,
            workers: 2,
            prefetch: 4,
            cache_mb: 1024,
            drop_clamped_pairs: false,
        }
    }
}

impl DataConfig {
    pub fn check(&self, c: &mut crate::config::Checks) {
        c.check(self.crop_scale > 0.0 && self.crop_scale <= 1.0, format!("data.crop_scale must be in (0, 1], got {}", self.crop_scale));
        c.check((0.0..1.0).contains(&self.val_fraction), format!("data.val_fraction must be in [0, 1), got {}", self.val_fraction));
        c.check(self.prefetch > 0, "data.prefetch must be > 0");
    }
}
