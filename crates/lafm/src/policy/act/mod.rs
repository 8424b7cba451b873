//! ACT, the Action Chunking Transformer (Zhao et al. 2023), the paper's baseline (App. "ACT",
//! Table "ACT model and training hyperparameters"), as LeRobot's `ACTPolicy` implements it:
//!
//! - CVAE encoder (training): a transformer over [CLS, proprio, a_t..a_{t+H-1}] (fixed 1-D sine
//!   positions, padded steps masked as keys); CLS → (μ, 2 log σ) of the latent z (32-d),
//!   z = μ + σ ⊙ ζ with the caller's ζ ~ N(0, I). At inference z = 0.
//! - Transformer encoder over [z, proprio, ResNet18 layer4 cells per camera] (learned 1-D
//!   positions for z and proprio, 2-D sine positions for the cells); decoder with H learned
//!   queries cross-attending to it; a linear action head.
//! - Loss: L1 on the un-padded steps (mean over all B·H·A entries, as LeRobot) + kl_weight · KL,
//!   KL = mean_b Σ_d −½ (1 + 2 log σ − μ² − σ²).
//!
//! Parameter and buffer names are LeRobot's `ACTPolicy` state-dict names (`model.encoder.layers.0
//! .self_attn.in_proj_weight`, `model.backbone.layer1.0.conv1.weight`, ...), so LeRobot
//! checkpoints load ([`load_lerobot`]). Text is ignored, as in LeRobot.

pub mod ensemble;
pub mod lerobot;
mod onnx;
pub mod train;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail, ensure};
use candle_core::{D, DType, Device, Result, Tensor, Var};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

pub use ensemble::TemporalEnsembler;
pub use lerobot::load_lerobot;
pub use train::{ActRunConfig, ActTrainer};

use super::resnet::{BnKind, IMAGENET_MEAN, IMAGENET_STD, ResNet18};
use crate::data::{Batch, DatasetSpec, Observation};
use crate::nn::{self, Builder, Ctx, Init, LayerNorm, Linear, Mask, MultiheadAttention, Streams, VarStore, dropout, read_state_dict};

/// Feed-forward activation (LeRobot `feedforward_activation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    Relu,
    Gelu,
}

/// Per-channel image normalisation `(x − mean) / (std + 1e-8)` of a [0, 1] camera image.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageStats {
    pub mean: [f32; 3],
    pub std: [f32; 3],
}

impl ImageStats {
    /// LeRobot's default for ACT (`dataset.use_imagenet_stats = true`).
    pub fn imagenet() -> Self {
        Self { mean: IMAGENET_MEAN.map(|v| v as f32), std: IMAGENET_STD.map(|v| v as f32) }
    }

    /// No normalisation (LeRobot `VISUAL: IDENTITY`).
    pub fn identity() -> Self {
        Self { mean: [0.0; 3], std: [1.0; 3] }
    }
}

/// ACT's configuration, field names as LeRobot's `ACTConfig` (`configuration_act.py`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActConfig {
    /// H: actions predicted per observation (must equal the dataset spec's horizon).
    pub chunk_size: usize,
    pub dim_model: usize,
    pub n_heads: usize,
    pub dim_feedforward: usize,
    pub feedforward_activation: Activation,
    pub n_encoder_layers: usize,
    /// LeRobot's default is 1: the original code ran only the first of its 7 decoder layers.
    pub n_decoder_layers: usize,
    /// Pre-norm transformer blocks (LeRobot's default and the original ACT: post-norm).
    pub pre_norm: bool,
    /// The CVAE encoder; without it z = 0 in training too and the loss is L1 alone.
    pub use_vae: bool,
    pub latent_dim: usize,
    pub n_vae_encoder_layers: usize,
    pub dropout: f64,
    pub kl_weight: f64,
    /// Serve-time temporal ensembling coefficient (ACT uses 0.01); None: execute chunks as predicted.
    pub temporal_ensemble_coeff: Option<f64>,
    /// torchvision ResNet18 weights (`resnet18-f37072fd.pth` or `.safetensors`) loaded into the
    /// backbone when training starts ([`Act::load_backbone_weights`]); None: random init.
    pub pretrained_backbone_weights: Option<PathBuf>,
    /// Image normalisation per camera feature; a camera not listed uses ImageNet statistics.
    #[serde(default)]
    pub image_stats: BTreeMap<String, ImageStats>,
}

/// Batch size and steps a preset trains with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrainPreset {
    pub batch_size: usize,
    pub steps: usize,
}

impl ActConfig {
    /// The model and training length of preset `configs/act/NAME.toml` ([`ActRunConfig`]):
    /// `tiny` (CPU scale, chunk 10 as the LAFM tiny preset) or `paper` (the paper's ACT table).
    pub fn preset(name: &str) -> anyhow::Result<(Self, TrainPreset)> {
        let run = ActRunConfig::resolve(name, None, &[])?;
        Ok((run.model.act, TrainPreset { batch_size: run.train.batch_size, steps: run.train.steps }))
    }

    /// Every inconsistency, as one error naming the fields.
    pub fn validate(&self) -> anyhow::Result<()> {
        let mut c = crate::config::Checks::default();
        c.check(self.chunk_size > 0, "chunk_size must be > 0");
        c.check(self.latent_dim > 0, "latent_dim must be > 0");
        c.check(
            self.n_heads > 0 && self.dim_model.is_multiple_of(self.n_heads),
            format!("dim_model ({}) must be a multiple of n_heads ({})", self.dim_model, self.n_heads),
        );
        c.check(
            self.dim_model > 0 && self.dim_model.is_multiple_of(4),
            format!("dim_model ({}) must be a multiple of 4 (2-D sine positions)", self.dim_model),
        );
        c.check(self.dim_feedforward > 0, "dim_feedforward must be > 0");
        c.check(self.n_encoder_layers > 0, "n_encoder_layers must be > 0");
        c.check(self.n_decoder_layers > 0, "n_decoder_layers must be > 0");
        c.check(!self.use_vae || self.n_vae_encoder_layers > 0, "n_vae_encoder_layers must be > 0 with use_vae");
        c.check((0.0..1.0).contains(&self.dropout), format!("dropout ({}) must be in [0, 1)", self.dropout));
        c.check(self.kl_weight >= 0.0 && self.kl_weight.is_finite(), format!("kl_weight ({}) must be finite and >= 0", self.kl_weight));
        if let Some(t) = self.temporal_ensemble_coeff {
            c.check(t.is_finite(), format!("temporal_ensemble_coeff ({t}) must be finite"));
        }
        for (cam, s) in &self.image_stats {
            c.check(s.std.iter().all(|&v| v > 0.0), format!("image_stats.{cam}.std must be > 0"));
        }
        c.finish_with("ACT config")
    }

    fn image_stats_of(&self, camera: &str) -> ImageStats {
        self.image_stats.get(camera).cloned().unwrap_or_else(ImageStats::imagenet)
    }
}

/// Xavier-uniform bound for a [out, in] weight (LeRobot re-initialises the encoder and decoder
/// matrices with `xavier_uniform_`).
fn xavier(out: usize, inp: usize) -> f64 {
    (6.0 / (out + inp) as f64).sqrt()
}

/// `nn.Linear(inp, out)` with a Xavier-uniform weight and torch's default bias.
fn xavier_linear(b: &mut Builder, inp: usize, out: usize) -> Result<Linear> {
    let weight = b.uniform("weight", &[out, inp], xavier(out, inp))?;
    let bias = b.uniform("bias", &[out], 1.0 / (inp as f64).sqrt())?;
    Ok(Linear::from_parts(weight, Some(bias)))
}

/// `nn.MultiheadAttention` after LeRobot's Xavier pass (in_proj and out_proj weights).
fn xavier_attention(b: &mut Builder, d: usize, heads: usize, p: f64) -> Result<MultiheadAttention> {
    let in_proj_weight = b.uniform("in_proj_weight", &[3 * d, d], xavier(3 * d, d))?;
    let in_proj_bias = b.constant("in_proj_bias", &[3 * d], 0.0)?;
    let mut ob = b.pp("out_proj");
    let out_proj = Linear::from_parts(ob.uniform("weight", &[d, d], xavier(d, d))?, Some(ob.constant("bias", &[d], 0.0)?));
    Ok(MultiheadAttention { in_proj_weight, in_proj_bias, out_proj, heads, dropout: p, proj_t: Default::default() })
}

/// One residual sub-block `x + dropout(f(norm(x)))` with `pre_norm`, else post-norm
/// `norm(x + dropout(f(x)))`.
fn residual(
    x: &Tensor,
    norm: &LayerNorm,
    pre_norm: bool,
    p: f64,
    ctx: &mut Ctx,
    f: impl FnOnce(&Tensor, &mut Ctx) -> Result<Tensor>,
) -> Result<Tensor> {
    let y = f(&if pre_norm { norm.forward(x)? } else { x.clone() }, ctx)?;
    let x = (x + dropout(&y, p, ctx)?)?;
    if pre_norm { Ok(x) } else { norm.forward(&x) }
}

/// The feed-forward part shared by encoder and decoder layers: `linear2(dropout(act(linear1(x))))`.
struct FeedForward {
    linear1: Linear,
    linear2: Linear,
    activation: Activation,
    dropout: f64,
}

impl FeedForward {
    fn new(b: &mut Builder, cfg: &ActConfig, xavier_init: bool) -> Result<Self> {
        let (d, ff) = (cfg.dim_model, cfg.dim_feedforward);
        let make = |b: &mut Builder, name: &str, i, o| {
            if xavier_init { xavier_linear(&mut b.pp(name), i, o) } else { Linear::new(&mut b.pp(name), i, o, Init::Default) }
        };
        Ok(Self {
            linear1: make(b, "linear1", d, ff)?,
            linear2: make(b, "linear2", ff, d)?,
            activation: cfg.feedforward_activation,
            dropout: cfg.dropout,
        })
    }

    fn forward(&self, x: &Tensor, ctx: &mut Ctx) -> Result<Tensor> {
        let h = self.linear1.forward(x)?;
        let h = match self.activation {
            Activation::Relu => nn::relu(&h)?,
            Activation::Gelu => nn::gelu(&h)?,
        };
        self.linear2.forward(&dropout(&h, self.dropout, ctx)?)
    }
}

/// LeRobot `ACTEncoderLayer`: self-attention (positions on queries and keys) and feed-forward,
/// post-norm unless `pre_norm`.
struct EncoderLayer {
    self_attn: MultiheadAttention,
    ff: FeedForward,
    norm1: LayerNorm,
    norm2: LayerNorm,
    pre_norm: bool,
    dropout: f64,
}

impl EncoderLayer {
    fn new(b: &mut Builder, cfg: &ActConfig, xavier_init: bool) -> Result<Self> {
        let d = cfg.dim_model;
        let self_attn = if xavier_init {
            xavier_attention(&mut b.pp("self_attn"), d, cfg.n_heads, cfg.dropout)?
        } else {
            MultiheadAttention::new(&mut b.pp("self_attn"), d, cfg.n_heads, cfg.dropout)?
        };
        Ok(Self {
            self_attn,
            ff: FeedForward::new(b, cfg, xavier_init)?,
            norm1: LayerNorm::new(&mut b.pp("norm1"), d, 1e-5)?,
            norm2: LayerNorm::new(&mut b.pp("norm2"), d, 1e-5)?,
            pre_norm: cfg.pre_norm,
            dropout: cfg.dropout,
        })
    }

    fn forward(&self, x: &Tensor, pos: &Tensor, mask: Mask, ctx: &mut Ctx) -> Result<Tensor> {
        let (pre, p) = (self.pre_norm, self.dropout);
        let x = residual(x, &self.norm1, pre, p, ctx, |x, ctx| {
            let qk = nn::badd(x, pos)?;
            self.self_attn.forward(&qk, &qk, x, mask, ctx)
        })?;
        residual(&x, &self.norm2, pre, p, ctx, |x, ctx| self.ff.forward(x, ctx))
    }
}

/// LeRobot `ACTEncoder`: the layers, then a LayerNorm only with `pre_norm` (`nn.Identity` otherwise).
struct Encoder {
    layers: Vec<EncoderLayer>,
    norm: Option<LayerNorm>,
}

impl Encoder {
    fn new(b: &mut Builder, cfg: &ActConfig, layers: usize, xavier_init: bool) -> Result<Self> {
        let layers = (0..layers).map(|i| EncoderLayer::new(&mut b.pp(format!("layers.{i}")), cfg, xavier_init)).collect::<Result<_>>()?;
        let norm = if cfg.pre_norm { Some(LayerNorm::new(&mut b.pp("norm"), cfg.dim_model, 1e-5)?) } else { None };
        Ok(Self { layers, norm })
    }

    fn forward(&self, x: &Tensor, pos: &Tensor, mask: Mask, ctx: &mut Ctx) -> Result<Tensor> {
        let mut x = x.clone();
        for layer in &self.layers {
            x = layer.forward(&x, pos, mask, ctx)?;
        }
        if let Some(n) = &self.norm { n.forward(&x) } else { Ok(x) }
    }
}

/// LeRobot `ACTDecoderLayer`: self-attention over the queries, cross-attention to the encoder
/// output (positions on queries and keys), feed-forward.
struct DecoderLayer {
    self_attn: MultiheadAttention,
    multihead_attn: MultiheadAttention,
    ff: FeedForward,
    norm1: LayerNorm,
    norm2: LayerNorm,
    norm3: LayerNorm,
    pre_norm: bool,
    dropout: f64,
}

impl DecoderLayer {
    fn new(b: &mut Builder, cfg: &ActConfig) -> Result<Self> {
        let d = cfg.dim_model;
        Ok(Self {
            self_attn: xavier_attention(&mut b.pp("self_attn"), d, cfg.n_heads, cfg.dropout)?,
            multihead_attn: xavier_attention(&mut b.pp("multihead_attn"), d, cfg.n_heads, cfg.dropout)?,
            ff: FeedForward::new(b, cfg, true)?,
            norm1: LayerNorm::new(&mut b.pp("norm1"), d, 1e-5)?,
            norm2: LayerNorm::new(&mut b.pp("norm2"), d, 1e-5)?,
            norm3: LayerNorm::new(&mut b.pp("norm3"), d, 1e-5)?,
            pre_norm: cfg.pre_norm,
            dropout: cfg.dropout,
        })
    }

    fn forward(&self, x: &Tensor, memory: &Tensor, query_pos: &Tensor, memory_pos: &Tensor, ctx: &mut Ctx) -> Result<Tensor> {
        let (pre, p) = (self.pre_norm, self.dropout);
        let x = residual(x, &self.norm1, pre, p, ctx, |x, ctx| {
            let qk = nn::badd(x, query_pos)?;
            self.self_attn.forward(&qk, &qk, x, Mask::None, ctx)
        })?;
        let x = residual(&x, &self.norm2, pre, p, ctx, |x, ctx| {
            self.multihead_attn.forward(&nn::badd(x, query_pos)?, &nn::badd(memory, memory_pos)?, memory, Mask::None, ctx)
        })?;
        residual(&x, &self.norm3, pre, p, ctx, |x, ctx| self.ff.forward(x, ctx))
    }
}

/// The CVAE encoder and its projections (`model.vae_encoder*`).
struct VaeEncoder {
    encoder: Encoder,
    cls_embed: Tensor,
    robot_state_input_proj: Linear,
    action_input_proj: Linear,
    latent_output_proj: Linear,
    /// `vae_encoder_pos_enc` [1, 2 + H, d], a buffer (fixed 1-D sine table).
    pos_enc: Var,
}

/// ACT's model output: the chunk and, with the CVAE, the latent's posterior parameters.
pub struct ActOutput {
    /// [B, H, A], normalised action space.
    pub actions: Tensor,
    /// [B, latent_dim] μ and 2 log σ (LeRobot's `log_sigma_x2`); None without the CVAE.
    pub mu: Option<Tensor>,
    pub log_sigma_x2: Option<Tensor>,
}

/// The loss terms of one batch: `total = l1 + kl_weight · kl`.
pub struct ActLosses {
    pub total: Tensor,
    pub l1: Tensor,
    pub kl: Tensor,
}

pub struct Act {
    pub cfg: ActConfig,
    pub spec: DatasetSpec,
    vae: Option<VaeEncoder>,
    backbone: ResNet18,
    /// Per camera: mean and std + 1e-8, [1, 3, 1, 1].
    image_norm: Vec<(Tensor, Tensor)>,
    encoder: Encoder,
    decoder: Vec<DecoderLayer>,
    decoder_norm: LayerNorm,
    encoder_robot_state_input_proj: Linear,
    encoder_latent_input_proj: Linear,
    /// 1x1 convolution weight [d, 512, 1, 1] and bias [d].
    encoder_img_feat_input_proj: (Tensor, Tensor),
    encoder_1d_feature_pos_embed: Tensor,
    decoder_pos_embed: Tensor,
    action_head: Linear,
}

/// LeRobot `create_sinusoidal_pos_embedding`: [n, d] with sin at even and cos at odd columns of
/// pos / 10000^(2⌊j/2⌋/d), computed in f64 as numpy does.
pub fn sinusoidal_1d(n: usize, d: usize) -> Vec<f32> {
    let mut out = Vec::with_capacity(n * d);
    for pos in 0..n {
        for j in 0..d {
            let angle = pos as f64 / 10000f64.powf((2 * (j / 2)) as f64 / d as f64);
            out.push(if j % 2 == 0 { angle.sin() } else { angle.cos() } as f32);
        }
    }
    out
}

/// LeRobot `ACTSinusoidalPositionEmbedding2d(d / 2)` of an h x w feature map, as [h·w, d] rows in
/// (h w) order: the first d/2 columns encode the row, the rest the column; positions (i + 1) /
/// (h + 1e-6) · 2π, frequencies 10000^(2⌊k/2⌋/(d/2)), sin at even and cos at odd k (float32, as torch).
pub fn sinusoidal_2d(h: usize, w: usize, d: usize) -> Vec<f32> {
    let half = d / 2;
    let two_pi = 2.0 * std::f32::consts::PI;
    let inv: Vec<f32> = (0..half).map(|k| 10000f32.powf((2 * (k / 2)) as f32 / half as f32)).collect();
    let enc = |v: f32, out: &mut Vec<f32>| {
        for (k, f) in inv.iter().enumerate() {
            let a = v / f;
            out.push(if k % 2 == 0 { a.sin() } else { a.cos() });
        }
    };
    let mut out = Vec::with_capacity(h * w * d);
    for i in 0..h {
        for j in 0..w {
            enc((i + 1) as f32 / (h as f32 + 1e-6) * two_pi, &mut out);
            enc((j + 1) as f32 / (w as f32 + 1e-6) * two_pi, &mut out);
        }
    }
    out
}

impl Act {
    /// Builds ACT for `spec` (cameras, state and action dims; `spec.horizon` must be `chunk_size`)
    /// under `b`'s prefix; parameters register as `model.*`, LeRobot's names.
    pub fn new(b: &mut Builder, cfg: &ActConfig, spec: &DatasetSpec) -> anyhow::Result<Self> {
        cfg.validate()?;
        ensure!(spec.horizon == cfg.chunk_size, "ACT chunk_size ({}) differs from the data horizon ({})", cfg.chunk_size, spec.horizon);
        ensure!(!spec.cameras.is_empty(), "ACT needs at least one camera (the dataset spec has none)");
        ensure!(
            spec.state_dim > 0 && spec.action_dim > 0,
            "ACT needs a state and an action feature (state_dim {}, action_dim {})",
            spec.state_dim,
            spec.action_dim
        );
        if let Some(unknown) = cfg.image_stats.keys().find(|k| !spec.cameras.contains(k)) {
            bail!("image_stats names camera '{unknown}', which is not one of the dataset's cameras {:?}", spec.cameras);
        }
        let (d, h, l) = (cfg.dim_model, cfg.chunk_size, cfg.latent_dim);
        let mut m = b.pp("model");
        let vae = if cfg.use_vae {
            let encoder = Encoder::new(&mut m.pp("vae_encoder"), cfg, cfg.n_vae_encoder_layers, false)?;
            let cls_embed = m.pp("vae_encoder_cls_embed").normal("weight", &[1, d], 1.0)?;
            let robot_state_input_proj = Linear::new(&mut m.pp("vae_encoder_robot_state_input_proj"), spec.state_dim, d, Init::Default)?;
            let action_input_proj = Linear::new(&mut m.pp("vae_encoder_action_input_proj"), spec.action_dim, d, Init::Default)?;
            let latent_output_proj = Linear::new(&mut m.pp("vae_encoder_latent_output_proj"), d, 2 * l, Init::Default)?;
            let table = Tensor::from_vec(sinusoidal_1d(2 + h, d), (1, 2 + h, d), &m.device)?.to_dtype(m.dtype)?;
            let pos_enc = m.buffer("vae_encoder_pos_enc", table)?;
            Some(VaeEncoder { encoder, cls_embed, robot_state_input_proj, action_input_proj, latent_output_proj, pos_enc })
        } else {
            None
        };
        let backbone = ResNet18::with_bn(&mut m.pp("backbone"), spec.image_size, BnKind::FrozenTorchvision)?;
        let encoder = Encoder::new(&mut m.pp("encoder"), cfg, cfg.n_encoder_layers, true)?;
        let mut db = m.pp("decoder");
        let decoder =
            (0..cfg.n_decoder_layers).map(|i| DecoderLayer::new(&mut db.pp(format!("layers.{i}")), cfg)).collect::<Result<Vec<_>>>()?;
        let decoder_norm = LayerNorm::new(&mut db.pp("norm"), d, 1e-5)?;
        let encoder_robot_state_input_proj = Linear::new(&mut m.pp("encoder_robot_state_input_proj"), spec.state_dim, d, Init::Default)?;
        let encoder_latent_input_proj = Linear::new(&mut m.pp("encoder_latent_input_proj"), l, d, Init::Default)?;
        let conv = nn::Conv2d::new(&mut m.pp("encoder_img_feat_input_proj"), 512, d, 1, 1, 0)?;
        let encoder_img_feat_input_proj = (conv.weight, conv.bias.expect("Conv2d::new has a bias"));
        let encoder_1d_feature_pos_embed = m.pp("encoder_1d_feature_pos_embed").normal("weight", &[2, d], 1.0)?;
        let decoder_pos_embed = m.pp("decoder_pos_embed").normal("weight", &[h, d], 1.0)?;
        let action_head = Linear::new(&mut m.pp("action_head"), d, spec.action_dim, Init::Default)?;
        let image_norm = spec
            .cameras
            .iter()
            .map(|cam| {
                let s = cfg.image_stats_of(cam);
                let t = |v: [f32; 3]| Tensor::new(&v, &m.device)?.to_dtype(m.dtype)?.reshape((1, 3, 1, 1));
                Ok((t(s.mean)?, t(s.std.map(|v| v + 1e-8))?))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            cfg: cfg.clone(),
            spec: spec.clone(),
            vae,
            backbone,
            image_norm,
            encoder,
            decoder,
            decoder_norm,
            encoder_robot_state_input_proj,
            encoder_latent_input_proj,
            encoder_img_feat_input_proj,
            encoder_1d_feature_pos_embed,
            decoder_pos_embed,
            action_head,
        })
    }

    /// Loads torchvision ResNet18 weights into `model.backbone` (`fc.*` ignored, and the
    /// `num_batches_tracked` counters that `FrozenBatchNorm2d` drops too); any other mismatch is
    /// one error.
    pub fn load_backbone_weights(vs: &VarStore, path: &Path) -> anyhow::Result<()> {
        let mut sd = read_state_dict(path)?;
        sd.retain(|k, _| !k.starts_with("fc.") && !k.ends_with(".num_batches_tracked"));
        vs.assign_under("model.backbone", &sd)
            .with_context(|| format!("pretrained_backbone_weights {}: not torchvision ResNet18 weights", path.display()))
    }

    /// Standard-normal CVAE sample ζ [B, latent_dim] for [`Act::loss`], item i's from stream i.
    pub fn draw_noise(&self, streams: &mut Streams, device: &Device) -> Result<Tensor> {
        streams.randn(&[self.cfg.latent_dim], device)
    }

    /// Training forward: z from the CVAE posterior, z = μ + exp(½ · 2 log σ) ⊙ `noise` (as the
    /// original ACT, also for validation batches: the posterior whenever actions are given; `ctx`
    /// only switches dropout); z = 0 without the CVAE (`noise` unused).
    pub fn forward(&self, batch: &Batch, noise: &Tensor, ctx: &mut Ctx) -> Result<ActOutput> {
        let bsz = batch.obs.state.dim(0)?;
        let Some(vae) = &self.vae else {
            let z = Tensor::zeros((bsz, self.cfg.latent_dim), batch.obs.state.dtype(), batch.obs.state.device())?;
            return Ok(ActOutput { actions: self.decode(&batch.obs, &z, ctx)?, mu: None, log_sigma_x2: None });
        };
        let (d, l) = (self.cfg.dim_model, self.cfg.latent_dim);
        if noise.dims() != [bsz, l] {
            candle_core::bail!("ACT noise has shape {:?}, expected [{bsz}, {l}] (batch, latent_dim)", noise.dims());
        }
        let cls = vae.cls_embed.unsqueeze(0)?.broadcast_as((bsz, 1, d))?;
        let state = vae.robot_state_input_proj.forward(&batch.obs.state)?.unsqueeze(1)?;
        let actions = vae.action_input_proj.forward(&batch.actions)?;
        let x = Tensor::cat(&[cls, state, actions], 1)?;
        let pad = batch.action_is_pad.to_dtype(x.dtype())?;
        let mask = Tensor::cat(&[Tensor::zeros((bsz, 2), pad.dtype(), pad.device())?, pad], 1)?;
        let pos = vae.pos_enc.as_tensor().detach();
        let out = vae.encoder.forward(&x, &pos, Mask::Padding(&mask), ctx)?;
        let params = vae.latent_output_proj.forward(&out.narrow(1, 0, 1)?.squeeze(1)?)?;
        let mu = params.narrow(1, 0, l)?;
        let log_sigma_x2 = params.narrow(1, l, l)?;
        let z = (&mu + (&log_sigma_x2 / 2.0)?.exp()?.mul(noise)?)?;
        Ok(ActOutput { actions: self.decode(&batch.obs, &z, ctx)?, mu: Some(mu), log_sigma_x2: Some(log_sigma_x2) })
    }

    /// L1 over the un-padded steps (masked entries count in the mean's denominator, as in LeRobot)
    /// plus `kl_weight` times the KL of the posterior to N(0, I) (zero without the CVAE). Both are
    /// means over items; `share` is this batch's fraction of the global batch's items (1 for a
    /// whole batch), so the parts of a global batch sum to its loss.
    pub fn loss(&self, batch: &Batch, noise: &Tensor, share: f64, ctx: &mut Ctx) -> Result<ActLosses> {
        let out = self.forward(batch, noise, ctx)?;
        let keep = (1.0 - batch.action_is_pad.to_dtype(out.actions.dtype())?)?.unsqueeze(2)?;
        let l1 = ((&out.actions - &batch.actions)?.abs()?.broadcast_mul(&keep)?.mean_all()? * share)?;
        let kl = match (&out.mu, &out.log_sigma_x2) {
            (Some(mu), Some(lv)) => {
                let per_dim = ((lv + 1.0)? - mu.sqr()? - lv.exp()?)?;
                (per_dim.sum(D::Minus1)?.mean_all()? * (-0.5 * share))?
            }
            _ => l1.zeros_like()?,
        };
        let total = (&l1 + (&kl * self.cfg.kl_weight)?)?;
        Ok(ActLosses { total, l1, kl })
    }

    /// The action chunk [B, H, A] (normalised space) with z = 0, in eval mode.
    pub fn sample(&self, obs: &Observation) -> Result<Tensor> {
        let mut ctx = Ctx::eval();
        let bsz = obs.state.dim(0)?;
        let z = Tensor::zeros((bsz, self.cfg.latent_dim), obs.state.dtype(), obs.state.device())?;
        self.decode(obs, &z, &mut ctx)
    }

    /// Transformer encoder over [z, proprio, image cells] and decoder with the H learned queries.
    fn decode(&self, obs: &Observation, z: &Tensor, ctx: &mut Ctx) -> Result<Tensor> {
        let bsz = obs.state.dim(0)?;
        let d = self.cfg.dim_model;
        if obs.images.len() != self.image_norm.len() {
            candle_core::bail!("ACT expects {} camera images, got {}", self.image_norm.len(), obs.images.len());
        }
        let mut tokens = vec![
            self.encoder_latent_input_proj.forward(z)?.unsqueeze(1)?,
            self.encoder_robot_state_input_proj.forward(&obs.state)?.unsqueeze(1)?,
        ];
        let mut pos = vec![self.encoder_1d_feature_pos_embed.unsqueeze(0)?];
        let (w, bias) = &self.encoder_img_feat_input_proj;
        let w = w.reshape((d, 512))?;
        for (img, (mean, std)) in obs.images.iter().zip(&self.image_norm) {
            let x = img.broadcast_sub(mean)?.broadcast_div(std)?;
            let f = self.backbone.features(&x, ctx)?;
            let (_, c, fh, fw) = f.dims4()?;
            let cells = f.reshape((bsz, c, fh * fw))?.transpose(1, 2)?;
            tokens.push(nn::linear(&cells, &w, Some(bias))?);
            let table = Tensor::from_vec(sinusoidal_2d(fh, fw, d), (1, fh * fw, d), f.device())?.to_dtype(f.dtype())?;
            pos.push(table);
        }
        let x = Tensor::cat(&tokens, 1)?;
        let pos = Tensor::cat(&pos, 1)?;
        let memory = self.encoder.forward(&x, &pos, Mask::None, ctx)?;
        let query_pos = self.decoder_pos_embed.unsqueeze(0)?;
        let mut y = Tensor::zeros((bsz, self.cfg.chunk_size, d), x.dtype(), x.device())?;
        for layer in &self.decoder {
            y = layer.forward(&y, &memory, &query_pos, &pos, ctx)?;
        }
        self.action_head.forward(&self.decoder_norm.forward(&y)?)
    }
}

/// An ACT ready for inference: a lafm ACT checkpoint ([`load`]) or a LeRobot one ([`load_lerobot`]),
/// with the dataset spec (cameras, dims, horizon, normalisation statistics) it was trained with.
pub struct LoadedAct {
    pub dir: PathBuf,
    /// The lafm run's configuration (dataset, `data` section); None for a LeRobot checkpoint.
    pub run: Option<ActRunConfig>,
    pub cfg: ActConfig,
    pub spec: DatasetSpec,
    pub vs: VarStore,
    pub act: Act,
}

/// The ACT of lafm checkpoint folder `path` (a checkpoint, or a run folder holding one).
pub fn load(path: &Path, device: &Device) -> anyhow::Result<LoadedAct> {
    let dir = crate::train::checkpoint::locate(path)?;
    let meta = train::read_meta(&dir)?;
    let cfg = meta.config.model.act.clone();
    let (vs, act) = build(&cfg, &meta.spec, device, meta.config.train.seed)?;
    vs.load(&dir.join("model.safetensors"))?;
    Ok(LoadedAct { dir, run: Some(meta.config), cfg, spec: meta.spec, vs, act })
}

/// A fresh ACT in its own store (CPU or `device`, f32), seeded.
pub fn build(cfg: &ActConfig, spec: &DatasetSpec, device: &Device, seed: u64) -> anyhow::Result<(VarStore, Act)> {
    let mut vs = VarStore::default();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let act = Act::new(&mut Builder::new(&mut vs, &mut rng, device.clone(), DType::F32), cfg, spec)?;
    Ok((vs, act))
}
