//! The latent action model's configuration (paper Table 3, App. B): model, codebook schedule, frame
//! pairs and training, with the presets `configs/lam/tiny.toml` and `configs/lam/paper.toml`.

use serde::{Deserialize, Serialize};

use crate::config::{Checks, Preset};
use crate::train::TrainConfig;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LamModelConfig {
    /// Square frame side the frames are resized to.
    pub image_size: usize,
    pub patch_size: usize,
    pub d_model: usize,
    pub ff_dim: usize,
    /// Spatial-temporal encoder blocks.
    pub enc_layers: usize,
    /// Decoder transformer layers.
    pub dec_layers: usize,
    pub heads: usize,
    pub dropout: f64,
    /// Width of the latent action vector and of the codes (not given in the paper).
    pub latent_dim: usize,
    /// Codebook size C (= number of priors K of the policy).
    pub num_codes: usize,
}

/// NSVQ dead-code replacement (SPEC §3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VqConfig {
    /// Check for dead codes every this many batches.
    pub replace_every: usize,
    /// A code used in fewer than this fraction of the batches since the last check is dead.
    pub dead_threshold: f64,
    /// Stop replacing after this fraction of `train.steps`.
    pub replace_until: f64,
    /// A revived code is a live code plus noise of this size relative to the live code's RMS.
    pub replace_noise: f64,
}

/// How far apart the two frames of a pair are.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairConfig {
    /// T = round(fps * seconds) frames (paper: one second).
    pub seconds: f64,
    /// A fixed T in frames for every dataset instead; 0 uses `seconds`.
    pub frames: usize,
}

impl PairConfig {
    /// T in frames for a dataset at `fps`.
    pub fn offset(&self, fps: f64) -> usize {
        if self.frames > 0 { self.frames } else { (fps * self.seconds).round().max(1.0) as usize }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LamConfig {
    pub preset: String,
    pub model: LamModelConfig,
    pub vq: VqConfig,
    pub pairs: PairConfig,
    pub train: TrainConfig,
}

impl Preset for LamConfig {
    const WHAT: &'static str = "LAM";
    const PRESETS: &'static [(&'static str, &'static str)] =
        &[("tiny", include_str!("../../configs/lam/tiny.toml")), ("paper", include_str!("../../configs/lam/paper.toml"))];

    fn validate(&self) -> anyhow::Result<()> {
        let (m, v) = (&self.model, &self.vq);
        let mut c = Checks::default();
        c.check(
            m.patch_size > 0 && m.image_size >= m.patch_size && m.image_size % m.patch_size == 0,
            format!("model.image_size ({}) must be a positive multiple of model.patch_size ({})", m.image_size, m.patch_size),
        );
        c.check(
            m.d_model > 0 && m.heads > 0 && m.d_model % m.heads == 0,
            format!("model.d_model ({}) must be a positive multiple of model.heads ({})", m.d_model, m.heads),
        );
        c.check(m.ff_dim > 0 && m.latent_dim > 0, "model.ff_dim and model.latent_dim must be > 0");
        c.check(m.enc_layers > 0 && m.dec_layers > 0, "model.enc_layers and model.dec_layers must be > 0");
        c.check((0.0..1.0).contains(&m.dropout), format!("model.dropout must be in [0, 1), got {}", m.dropout));
        c.check(m.num_codes >= 2, format!("model.num_codes must be >= 2, got {}", m.num_codes));
        c.check(v.replace_every > 0, "vq.replace_every must be > 0");
        c.check((0.0..=1.0).contains(&v.dead_threshold), "vq.dead_threshold must be in [0, 1]");
        c.check((0.0..=1.0).contains(&v.replace_until), "vq.replace_until must be in [0, 1]");
        c.check(v.replace_noise >= 0.0, "vq.replace_noise must be >= 0");
        c.check(self.pairs.frames > 0 || self.pairs.seconds > 0.0, "pairs.seconds must be > 0 (or pairs.frames >= 1)");
        self.train.check(&mut c);
        c.finish(Self::WHAT)
    }
}

impl LamConfig {
    /// Preset, then an optional TOML file, then `key.path=value` overrides; validated.
    pub fn resolve(preset: &str, file: Option<&std::path::Path>, overrides: &[String]) -> anyhow::Result<Self> {
        crate::config::resolve(preset, file, overrides)
    }
}
