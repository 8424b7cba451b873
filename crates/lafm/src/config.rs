//! Run configuration: serde structs, presets `tiny` and `paper` (paper Table 4), TOML files and
//! `key=value` overrides.

use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};

/// Which policy to train (paper §2, §3.3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Latent-action-selected learned priors (Eq. 8).
    Lafm,
    /// Plain flow matching from N(0, I) (Eq. 1).
    Fm,
    /// FM plus the latent-action classifier whose predicted code conditions the decoder.
    FmLac,
}

impl Method {
    pub fn has_classifier(self) -> bool {
        self != Method::Fm
    }
}

/// Shape of each learned prior: one per action dimension (broadcast over H), or one per chunk element.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PriorShape {
    Action,
    Chunk,
}

/// Which code selects the prior (lafm) or conditions the decoder (fm_lac) in training.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CodeTrain {
    /// The classifier's argmax (paper §2.3).
    #[default]
    Argmax,
    /// The LAM label (teacher forcing).
    Label,
}

/// Which code selects the prior or conditions the decoder at inference.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum CodeInfer {
    /// The classifier's argmax (paper §2.3).
    #[default]
    Argmax,
    /// A code drawn from the classifier's softmax.
    Sample,
}

/// Initial prior means mu_k.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PriorInit {
    /// Zero: every prior starts as N(0, I) (paper §2.3).
    #[default]
    Zero,
    /// The mean normalised action (prior_shape = action) or chunk (= chunk) of the training frames
    /// labelled k; codes without frames stay at zero. Not in the paper.
    CodeMean,
}

/// How ResNet18's BatchNorm layers behave in training.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BatchNormMode {
    /// Batch statistics in training (running statistics updated), running statistics in eval.
    #[default]
    Batch,
    /// Running statistics and affine parameters fixed (torchvision `FrozenBatchNorm2d`).
    Frozen,
}

/// The image backbone, the same for every camera (each camera has its own copy).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BackboneConfig {
    /// `conv_stem`: strided 3x3 convolutions + GELU; `resnet18`: torchvision ResNet18 without
    /// `fc` (paper App. C). Each cell of the last feature map is a token.
    pub kind: String,
    /// conv_stem only: output channels of each stride-2 convolution. resnet18 ignores it (its
    /// widths are fixed at 64-128-256-512).
    #[serde(default)]
    pub channels: Vec<usize>,
    pub image_size: usize,
    /// resnet18 only: torchvision weights (`.pth` state dict or `.safetensors`) loaded when a
    /// run starts; without it the backbone is randomly initialised (with a warning).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights: Option<std::path::PathBuf>,
    /// resnet18 only.
    #[serde(default)]
    pub batch_norm: BatchNormMode,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    pub d_model: usize,
    pub ff_dim: usize,
    pub enc_layers: usize,
    pub dec_layers: usize,
    pub heads: usize,
    pub dropout: f64,
    /// Action chunk length H.
    pub horizon: usize,
    /// Number of latent-action codes C = number of priors K.
    pub num_codes: usize,
    pub prior_shape: PriorShape,
    /// Learn sigma_k (paper) or keep it at 1 and learn mu_k only.
    #[serde(default = "yes")]
    pub learn_sigma: bool,
    #[serde(default)]
    pub prior_init: PriorInit,
    #[serde(default)]
    pub code_train: CodeTrain,
    #[serde(default)]
    pub code_infer: CodeInfer,
    /// Width of the sinusoidal tau features fed to the DiT's timestep MLP.
    pub time_embed_dim: usize,
    pub backbone: BackboneConfig,
    /// Frozen text encoder whose cached task embeddings feed the text token.
    pub text: crate::text::TextConfig,
    /// lambda1 (CE) and lambda2 (KL) of Eq. 8.
    pub lambda_ce: f64,
    pub lambda_kl: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    pub steps: usize,
    pub batch_size: usize,
    pub lr: f64,
    pub weight_decay: f64,
    pub warmup_steps: usize,
    pub betas: [f64; 2],
    pub eps: f64,
    /// Global-norm gradient clipping threshold (0 disables).
    pub grad_clip: f64,
    /// Learning-rate multiplier for the prior tables (`priors.*`); 1 is the paper's single lr.
    #[serde(default = "one")]
    pub prior_lr_scale: f64,
    pub log_every: usize,
    pub checkpoint_every: usize,
    pub seed: u64,
    /// `cpu`, `cuda` or `cuda:N` (see [`device`]).
    #[serde(default = "cpu")]
    pub device: String,
}

/// How a LeRobot dataset folder becomes samples (ignored by `synthetic:*` datasets).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DataConfig {
    /// Camera features in token order; empty: every camera of the dataset.
    pub cameras: Vec<String>,
    pub state_key: String,
    pub action_key: String,
    /// Normalisation of state and actions with the dataset statistics.
    pub norm: crate::data::NormMode,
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
    #[serde(default)]
    pub drop_clamped_pairs: bool,
}

impl Default for DataConfig {
    fn default() -> Self {
        Self {
            cameras: Vec::new(),
            state_key: "observation.state".into(),
            action_key: "action".into(),
            norm: crate::data::NormMode::MeanStd,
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

/// Everything a run needs; stored as `config.json` in every checkpoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    pub preset: String,
    pub method: Method,
    pub dataset: String,
    pub model: ModelConfig,
    pub train: TrainConfig,
    #[serde(default)]
    pub data: DataConfig,
}

fn one() -> f64 {
    1.0
}

fn yes() -> bool {
    true
}

fn cpu() -> String {
    "cpu".into()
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

pub const PRESETS: [&str; 2] = ["tiny", "paper"];

/// The preset as TOML text, so files and overrides merge over it key by key.
pub fn preset_toml(name: &str) -> anyhow::Result<&'static str> {
    match name {
        "tiny" => Ok(TINY),
        "paper" => Ok(PAPER),
        _ => bail!("unknown preset '{name}' (known: {})", PRESETS.join(", ")),
    }
}

const TINY: &str = r#"
preset = "tiny"
method = "lafm"
dataset = "synthetic:modes"
[model]
d_model = 64
ff_dim = 128
enc_layers = 2
dec_layers = 2
heads = 4
dropout = 0.0
horizon = 10
num_codes = 8
prior_shape = "action"
learn_sigma = true
prior_init = "zero"
code_train = "argmax"
code_infer = "argmax"
time_embed_dim = 64
lambda_ce = 1e-3
lambda_kl = 1e-3
[model.backbone]
kind = "conv_stem"
channels = [16, 32, 64]
image_size = 32
[model.text]
kind = "hash"
dim = 32
[train]
steps = 1500
batch_size = 64
lr = 1e-3
weight_decay = 1e-2
warmup_steps = 100
betas = [0.9, 0.999]
eps = 1e-8
grad_clip = 1.0
# 1500 steps instead of 200k: the prior tables take 3x the lr so they can specialise in budget.
prior_lr_scale = 3.0
log_every = 50
checkpoint_every = 500
seed = 0
device = "cpu"
[data]
cameras = []
state_key = "observation.state"
action_key = "action"
norm = "mean_std"
label_column = "latent_action"
crop_scale = 1.0
val_fraction = 0.1
workers = 2
prefetch = 4
cache_mb = 1024
drop_clamped_pairs = false
"#;

/// Paper Table 4 with App. C's ResNet18. Table 4 names no policy image size: 128x128 is LIBERO's
/// dataset image size (SPEC §5) and the LAM's (Table 3), giving (128/32)^2 = 16 tokens per camera. Set `model.backbone.weights` to torchvision's
/// `resnet18-f37072fd.pth` for the ImageNet initialisation. The text encoder stays `hash` until a
/// model folder is given (`model.text.kind="bert"`, `model.text.path`, `model.text.dim`).
const PAPER: &str = r#"
preset = "paper"
method = "lafm"
dataset = "synthetic:modes"
[model]
d_model = 512
ff_dim = 3200
enc_layers = 8
dec_layers = 8
heads = 8
dropout = 0.1
horizon = 10
num_codes = 512
prior_shape = "action"
learn_sigma = true
prior_init = "zero"
code_train = "argmax"
code_infer = "argmax"
time_embed_dim = 256
lambda_ce = 1e-3
lambda_kl = 1e-3
[model.backbone]
kind = "resnet18"
image_size = 128
[model.text]
kind = "hash"
dim = 768
[train]
steps = 200000
batch_size = 448
lr = 8e-5
weight_decay = 1e-2
warmup_steps = 10000
betas = [0.9, 0.999]
eps = 1e-8
grad_clip = 1.0
prior_lr_scale = 1.0
log_every = 100
checkpoint_every = 5000
seed = 0
device = "cpu"
[data]
cameras = []
state_key = "observation.state"
action_key = "action"
norm = "mean_std"
label_column = "latent_action"
crop_scale = 1.0
val_fraction = 0.1
workers = 2
prefetch = 4
cache_mb = 1024
drop_clamped_pairs = false
"#;

impl Config {
    /// Preset, then an optional TOML file, then `key.path=value` overrides; validated.
    pub fn resolve(preset: &str, file: Option<&std::path::Path>, overrides: &[String]) -> anyhow::Result<Self> {
        let mut value: toml::Value = toml::from_str(preset_toml(preset)?).expect("built-in preset parses");
        if let Some(path) = file {
            let text = std::fs::read_to_string(path).with_context(|| format!("reading config {}", path.display()))?;
            let user: toml::Value = toml::from_str(&text).with_context(|| format!("{}: not valid TOML", path.display()))?;
            merge(&mut value, user);
        }
        for o in overrides {
            apply_override(&mut value, o)?;
        }
        let cfg: Config = value.try_into().context("invalid configuration")?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Rejects values the model or trainer cannot run with, naming the field.
    pub fn validate(&self) -> anyhow::Result<()> {
        let m = &self.model;
        let t = &self.train;
        let mut bad = Vec::new();
        let mut check = |ok: bool, msg: String| {
            if !ok {
                bad.push(msg)
            }
        };
        check(device_name_ok(&t.device), format!("train.device must be cpu, cuda or cuda:N, got {:?}", t.device));
        check(
            m.d_model > 0 && m.heads > 0 && m.d_model % m.heads == 0,
            format!("model.d_model ({}) must be a positive multiple of model.heads ({})", m.d_model, m.heads),
        );
        check(m.ff_dim > 0, "model.ff_dim must be > 0".into());
        check(m.dec_layers > 0, "model.dec_layers must be > 0".into());
        check((0.0..1.0).contains(&m.dropout), format!("model.dropout must be in [0, 1), got {}", m.dropout));
        check(m.horizon > 0, "model.horizon must be > 0".into());
        check(m.num_codes > 0, "model.num_codes must be > 0".into());
        check(m.time_embed_dim >= 2 && m.time_embed_dim % 2 == 0, "model.time_embed_dim must be even and >= 2".into());
        check(m.lambda_ce >= 0.0 && m.lambda_kl >= 0.0, "model.lambda_ce and model.lambda_kl must be >= 0".into());
        let bb = &m.backbone;
        match bb.kind.as_str() {
            "conv_stem" => {
                check(!bb.channels.is_empty(), "model.backbone.channels must not be empty for conv_stem".into());
                let down = 1usize << bb.channels.len().min(16);
                check(
                    bb.image_size >= down && bb.image_size % down == 0,
                    format!("model.backbone.image_size ({}) must be a multiple of 2^len(channels) = {down}", bb.image_size),
                );
                check(bb.weights.is_none(), "model.backbone.weights applies to resnet18 only".into());
            }
            "resnet18" => check(
                bb.image_size >= 32 && bb.image_size % 32 == 0,
                format!("model.backbone.image_size ({}) must be a multiple of 32 for resnet18", bb.image_size),
            ),
            other => check(false, format!("model.backbone.kind '{other}' is not available (known: conv_stem, resnet18)")),
        }
        check(t.steps > 0, "train.steps must be > 0".into());
        check(t.batch_size > 0, "train.batch_size must be > 0".into());
        check(t.lr > 0.0 && t.lr.is_finite(), format!("train.lr must be a positive number, got {}", t.lr));
        check(t.weight_decay >= 0.0, "train.weight_decay must be >= 0".into());
        check(t.betas.iter().all(|b| (0.0..1.0).contains(b)), "train.betas must be in [0, 1)".into());
        check(t.eps > 0.0, "train.eps must be > 0".into());
        check(t.grad_clip >= 0.0, "train.grad_clip must be >= 0".into());
        check(t.prior_lr_scale > 0.0 && t.prior_lr_scale.is_finite(), "train.prior_lr_scale must be > 0".into());
        check(t.log_every > 0, "train.log_every must be > 0".into());
        check(t.checkpoint_every > 0, "train.checkpoint_every must be > 0".into());
        let d = &self.data;
        check(d.crop_scale > 0.0 && d.crop_scale <= 1.0, format!("data.crop_scale must be in (0, 1], got {}", d.crop_scale));
        check((0.0..1.0).contains(&d.val_fraction), format!("data.val_fraction must be in [0, 1), got {}", d.val_fraction));
        check(d.prefetch > 0, "data.prefetch must be > 0".into());
        if !bad.is_empty() {
            bail!("invalid configuration: {}", bad.join("; "));
        }
        Ok(())
    }
}

pub(crate) fn merge(base: &mut toml::Value, over: toml::Value) {
    match (base, over) {
        (toml::Value::Table(b), toml::Value::Table(o)) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

/// Keys a preset may leave out that an override can still set.
const OPTIONAL_KEYS: [&str; 7] = [
    "model.backbone.channels",
    "model.backbone.weights",
    "model.backbone.batch_norm",
    "model.text.path",
    "model.text.pooling",
    "model.text.normalize",
    "model.text.cache",
];

/// `model.d_model=128`: the value is parsed as TOML (numbers, booleans, arrays) or taken as a string.
pub(crate) fn apply_override(value: &mut toml::Value, spec: &str) -> anyhow::Result<()> {
    let (path, raw) = spec.split_once('=').with_context(|| format!("override '{spec}' is not KEY=VALUE"))?;
    let parsed: toml::Value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()));
    let mut slot = value;
    let keys: Vec<&str> = path.split('.').collect();
    for (i, key) in keys.iter().enumerate() {
        let table = slot.as_table_mut().with_context(|| format!("override '{spec}': '{key}' is not a table"))?;
        if !table.contains_key(*key) && i + 1 == keys.len() && OPTIONAL_KEYS.contains(&path) {
            table.insert(key.to_string(), toml::Value::Boolean(false));
        }
        if !table.contains_key(*key) {
            bail!("override '{spec}': unknown key '{}'", keys[..=i].join("."));
        }
        slot = table.get_mut(*key).unwrap();
    }
    *slot = parsed;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_resolve_and_overrides_apply() {
        let c = Config::resolve("tiny", None, &["model.d_model=32".into(), "method=fm".into()]).unwrap();
        assert_eq!(c.model.d_model, 32);
        assert_eq!(c.method, Method::Fm);
        let p = Config::resolve("paper", None, &[]).unwrap();
        assert_eq!((p.model.d_model, p.model.ff_dim, p.train.batch_size), (512, 3200, 448));
        assert_eq!((p.model.backbone.kind.as_str(), p.model.backbone.image_size), ("resnet18", 128));
        let w =
            Config::resolve("paper", None, &["model.backbone.weights=/w/resnet18.pth".into(), "model.backbone.batch_norm=frozen".into()])
                .unwrap();
        assert_eq!(w.model.backbone.weights.as_deref(), Some(std::path::Path::new("/w/resnet18.pth")));
        assert_eq!(w.model.backbone.batch_norm, BatchNormMode::Frozen);
    }

    #[test]
    fn backbone_rules_are_named() {
        let e = Config::resolve("paper", None, &["model.backbone.image_size=100".into()]).unwrap_err();
        assert!(format!("{e:#}").contains("multiple of 32 for resnet18"), "{e:#}");
        let e = Config::resolve("tiny", None, &["model.backbone.weights=x.pth".into()]).unwrap_err();
        assert!(format!("{e:#}").contains("model.backbone.weights applies to resnet18 only"), "{e:#}");
        let e = Config::resolve("paper", None, &["model.backbone.kind=conv_stem".into()]).unwrap_err();
        assert!(format!("{e:#}").contains("model.backbone.channels must not be empty for conv_stem"), "{e:#}");
        let e = Config::resolve("tiny", None, &["model.backbone.kind=vit".into()]).unwrap_err();
        assert!(format!("{e:#}").contains("'vit' is not available"), "{e:#}");
    }

    #[test]
    fn bad_values_are_named() {
        let e = Config::resolve("tiny", None, &["model.heads=5".into()]).unwrap_err();
        assert!(format!("{e:#}").contains("model.heads"), "{e:#}");
        let e = Config::resolve("tiny", None, &["model.nope=1".into()]).unwrap_err();
        assert!(format!("{e:#}").contains("unknown key 'model.nope'"), "{e:#}");
        let e = Config::resolve("huge", None, &[]).unwrap_err();
        assert!(format!("{e:#}").contains("unknown preset 'huge'"), "{e:#}");
        let e = Config::resolve("tiny", None, &["train.lr=-1".into()]).unwrap_err();
        assert!(format!("{e:#}").contains("train.lr"), "{e:#}");
    }
}
