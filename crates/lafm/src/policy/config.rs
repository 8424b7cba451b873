//! The policy's configuration (paper Table 4): model, training and data sections, with the presets
//! `configs/policy/tiny.toml` and `configs/policy/paper.toml`.

use serde::{Deserialize, Serialize};

use crate::config::{Checks, Preset};
use crate::data::DataConfig;
use crate::text::TextConfig;
use crate::train::TrainConfig;

/// Which policy to train (paper §2, §3.3; ACT: App. "ACT", trained with its own configuration,
/// [`crate::policy::act::ActRunConfig`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Latent-action-selected learned priors (Eq. 8).
    Lafm,
    /// Plain flow matching from N(0, I) (Eq. 1).
    Fm,
    /// FM plus the latent-action classifier whose predicted code conditions the decoder.
    FmLac,
    /// The ACT baseline (Zhao et al. 2023), LeRobot's `ACTPolicy`.
    Act,
}

impl Method {
    pub fn has_classifier(self) -> bool {
        matches!(self, Method::Lafm | Method::FmLac)
    }

    /// The name on the command line (`--method lafm|fm|fm-lac|act`), as messages and plots say it.
    pub fn cli_name(self) -> &'static str {
        match self {
            Method::FmLac => "fm-lac",
            m => m.name(),
        }
    }

    /// The name in configs and run folders (`lafm`, `fm`, `fm_lac`).
    pub fn name(self) -> &'static str {
        match self {
            Method::Lafm => "lafm",
            Method::Fm => "fm",
            Method::FmLac => "fm_lac",
            Method::Act => "act",
        }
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
    /// A code drawn from the classifier's softmax, so the decoder meets the classifier's
    /// confusions in training (beyond the paper).
    Sample,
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

/// Where the priors' mu_k, sigma_k come from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PriorFit {
    /// Learned by the flow loss and the KL term (paper §2.2, Eq. 8).
    #[default]
    Learned,
    /// The per-code mean and std of the normalised training actions, from one pass over the
    /// labelled data before training; no gradient (a Gaussian ML fit with a stop-gradient, beyond
    /// the paper). R_KL is left out of the loss: nothing it regularises is learned.
    Moments,
}

/// The class probabilities the KL term R_KL (Eq. 7) is weighted with.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KlProbs {
    /// softmax(logits), with its gradient into the classifier (paper Eq. 7).
    #[default]
    Softmax,
    /// softmax(logits) detached: R_KL regularises the priors only (beyond the paper).
    Detached,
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

/// Which image backbone each camera gets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BackboneKind {
    /// Strided 3x3 convolutions + GELU (the `tiny` preset).
    ConvStem,
    /// torchvision ResNet18 without `fc` (paper App. C).
    Resnet18,
}

/// The image backbone, the same for every camera (each camera has its own copy).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BackboneConfig {
    /// Each cell of the last feature map is a token.
    pub kind: BackboneKind,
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
    #[serde(default = "crate::config::yes")]
    pub learn_sigma: bool,
    #[serde(default)]
    pub prior_init: PriorInit,
    #[serde(default)]
    pub prior_fit: PriorFit,
    /// Learned priors only: sigma_k >= f x the code's per-dimension std of the normalised training
    /// actions (beyond the paper); none: no floor.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_floor: Option<f64>,
    #[serde(default)]
    pub kl_probs: KlProbs,
    #[serde(default)]
    pub code_train: CodeTrain,
    #[serde(default)]
    pub code_infer: CodeInfer,
    /// Width of the sinusoidal tau features fed to the DiT's timestep MLP.
    pub time_embed_dim: usize,
    pub backbone: BackboneConfig,
    /// Frozen text encoder whose cached task embeddings feed the text token.
    pub text: TextConfig,
    /// lambda1 (CE) and lambda2 (KL) of Eq. 8.
    pub lambda_ce: f64,
    pub lambda_kl: f64,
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

impl Preset for Config {
    const WHAT: &'static str = "policy";
    const PRESETS: &'static [(&'static str, &'static str)] =
        &[("tiny", include_str!("../../configs/policy/tiny.toml")), ("paper", include_str!("../../configs/policy/paper.toml"))];
    const OPTIONAL_KEYS: &'static [&'static str] = &[
        "model.backbone.channels",
        "model.backbone.weights",
        "model.backbone.batch_norm",
        "model.text.path",
        "model.text.pooling",
        "model.text.normalize",
        "model.text.cache",
        "model.sigma_floor",
    ];

    fn base() -> toml::Table {
        let data = toml::Table::try_from(DataConfig::default()).expect("DataConfig serialises");
        toml::Table::from_iter([("data".to_string(), toml::Value::Table(data))])
    }

    fn validate(&self) -> anyhow::Result<()> {
        let m = &self.model;
        let mut c = Checks::default();
        c.check(self.method != Method::Act, "method act has its own configuration: lafm train --method act (configs/act/*.toml)");
        c.check(
            m.d_model > 0 && m.heads > 0 && m.d_model.is_multiple_of(m.heads),
            format!("model.d_model ({}) must be a positive multiple of model.heads ({})", m.d_model, m.heads),
        );
        c.check(m.ff_dim > 0, "model.ff_dim must be > 0");
        c.check(m.dec_layers > 0, "model.dec_layers must be > 0");
        c.check((0.0..1.0).contains(&m.dropout), format!("model.dropout must be in [0, 1), got {}", m.dropout));
        c.check(m.horizon > 0, "model.horizon must be > 0");
        c.check(m.num_codes > 0, "model.num_codes must be > 0");
        c.check(m.time_embed_dim >= 2 && m.time_embed_dim.is_multiple_of(2), "model.time_embed_dim must be even and >= 2");
        c.check(m.lambda_ce >= 0.0 && m.lambda_kl >= 0.0, "model.lambda_ce and model.lambda_kl must be >= 0");
        if let Some(f) = m.sigma_floor {
            c.check(f > 0.0 && f.is_finite(), format!("model.sigma_floor must be > 0, got {f}"));
            c.check(m.prior_fit == PriorFit::Learned, "model.sigma_floor applies to learned priors only (model.prior_fit = \"learned\")");
            c.check(m.learn_sigma, "model.sigma_floor needs model.learn_sigma = true");
        }
        c.check(
            m.prior_fit == PriorFit::Learned || m.prior_init == PriorInit::Zero,
            "model.prior_init applies to learned priors only (model.prior_fit = \"moments\" sets mu_k itself)",
        );
        let bb = &m.backbone;
        match bb.kind {
            BackboneKind::ConvStem => {
                c.check(!bb.channels.is_empty(), "model.backbone.channels must not be empty for conv_stem");
                let down = 1usize << bb.channels.len().min(16);
                c.check(
                    bb.image_size >= down && bb.image_size.is_multiple_of(down),
                    format!("model.backbone.image_size ({}) must be a multiple of 2^len(channels) = {down}", bb.image_size),
                );
                c.check(bb.weights.is_none(), "model.backbone.weights applies to resnet18 only");
            }
            BackboneKind::Resnet18 => c.check(
                bb.image_size >= 32 && bb.image_size.is_multiple_of(32),
                format!("model.backbone.image_size ({}) must be a multiple of 32 for resnet18", bb.image_size),
            ),
        }
        self.train.check(&mut c);
        self.data.check(&mut c);
        c.finish(Self::WHAT)
    }
}

impl Config {
    /// Preset, then an optional TOML file, then `key.path=value` overrides; validated.
    pub fn resolve(preset: &str, file: Option<&std::path::Path>, overrides: &[String]) -> anyhow::Result<Self> {
        crate::config::resolve(preset, file, overrides)
    }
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
        assert_eq!((p.model.backbone.kind, p.model.backbone.image_size), (BackboneKind::Resnet18, 128));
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
        assert!(format!("{e:#}").contains("unknown variant `vit`, expected `conv_stem` or `resnet18`"), "{e:#}");
    }

    #[test]
    fn bad_values_are_named() {
        let e = Config::resolve("tiny", None, &["model.heads=5".into()]).unwrap_err();
        assert!(format!("{e:#}").contains("model.heads"), "{e:#}");
        let e = Config::resolve("tiny", None, &["model.nope=1".into()]).unwrap_err();
        assert!(format!("{e:#}").contains("unknown key 'model.nope'"), "{e:#}");
        let e = Config::resolve("huge", None, &[]).unwrap_err();
        assert!(format!("{e:#}").contains("unknown policy preset 'huge' (known: tiny, paper)"), "{e:#}");
        let e = Config::resolve("tiny", None, &["train.lr=-1".into()]).unwrap_err();
        assert!(format!("{e:#}").contains("train.lr"), "{e:#}");
    }
}
