//! Policy encoder (paper §3.3, Fig. 3): [prompt token] + image tokens per camera + text token +
//! proprio token, projected to d, through a bidirectional transformer.

use candle_core::{Result, Tensor};

use super::resnet::{self, ResNet18};
use crate::config::{BackboneConfig, BatchNormMode, ModelConfig};
use crate::data::{DatasetSpec, Observation};
use crate::nn::{Builder, Conv2d, Ctx, EncoderLayer, Init, LayerNorm, Linear, VarStore};

/// An image feature extractor whose last feature map's spatial cells become encoder tokens
/// ([`ConvStem`], [`ResNet18`]).
pub trait ImageBackbone: Send + Sync {
    /// [B, 3, S, S] in [0, 1] → [B, channels, h, w].
    fn forward(&self, images: &Tensor, ctx: &mut Ctx) -> Result<Tensor>;
    fn out_channels(&self) -> usize;
    /// h * w for the configured input size.
    fn num_tokens(&self) -> usize;
}

/// `tiny` backbone: 3x3 stride-2 convolutions with GELU (`convs.{i}`).
pub struct ConvStem {
    convs: Vec<Conv2d>,
    tokens: usize,
}

impl ConvStem {
    pub fn new(b: &mut Builder, cfg: &BackboneConfig) -> Result<Self> {
        let mut convs = Vec::new();
        let mut inp = 3;
        for (i, &out) in cfg.channels.iter().enumerate() {
            convs.push(Conv2d::new(&mut b.pp(format!("convs.{i}")), inp, out, 3, 2, 1)?);
            inp = out;
        }
        let side = cfg.image_size >> cfg.channels.len();
        Ok(Self { convs, tokens: side * side })
    }
}

impl ImageBackbone for ConvStem {
    fn forward(&self, images: &Tensor, _ctx: &mut Ctx) -> Result<Tensor> {
        let mut x = (images - 0.5)?;
        for c in &self.convs {
            x = c.forward(&x)?.gelu_erf()?;
        }
        Ok(x)
    }

    fn out_channels(&self) -> usize {
        self.convs.last().map(|c| c.weight.dims()[0]).unwrap_or(3)
    }

    fn num_tokens(&self) -> usize {
        self.tokens
    }
}

/// The configured backbone for one camera, registered under `b`'s prefix.
pub fn backbone(b: &mut Builder, cfg: &BackboneConfig) -> Result<Box<dyn ImageBackbone>> {
    Ok(match cfg.kind.as_str() {
        "conv_stem" => Box::new(ConvStem::new(b, cfg)?),
        "resnet18" => Box::new(ResNet18::new(b, cfg.image_size, cfg.batch_norm == BatchNormMode::Frozen)?),
        other => candle_core::bail!("model.backbone.kind '{other}' is not available (known: conv_stem, resnet18)"),
    })
}

/// Loads `model.backbone.weights` into every camera's backbone when a run starts; a resnet18
/// without weights stays randomly initialised and says so.
pub fn load_pretrained(vs: &VarStore, cfg: &BackboneConfig, cameras: usize) -> anyhow::Result<()> {
    let prefixes: Vec<String> = (0..cameras).map(|i| format!("image_encoders.{i}.backbone")).collect();
    match (&cfg.weights, cfg.kind.as_str()) {
        (Some(path), _) => resnet::load_torchvision(vs, &prefixes, path),
        (None, "resnet18") => {
            eprintln!("warning: model.backbone.weights is not set: ResNet18 starts from random weights, not ImageNet");
            Ok(())
        }
        (None, _) => Ok(()),
    }
}

/// One camera: backbone + projection of each feature cell to d (`image_encoders.{i}`).
pub struct ImageEncoder {
    pub backbone: Box<dyn ImageBackbone>,
    pub proj: Linear,
}

pub struct Encoder {
    pub prompt_token: Tensor,
    pub image_encoders: Vec<ImageEncoder>,
    pub text_proj: Linear,
    pub state_proj: Linear,
    pub pos_embed: Tensor,
    pub layers: Vec<EncoderLayer>,
    pub norm: LayerNorm,
}

/// Encoder output: the token memory the decoder cross-attends to; token 0 is the prompt token.
pub struct Encoded {
    pub memory: Tensor,
}

impl Encoded {
    /// The prompt token's final state [B, d] (input of the latent-action classifier).
    pub fn prompt(&self) -> Result<Tensor> {
        self.memory.narrow(1, 0, 1)?.squeeze(1)
    }
}

impl Encoder {
    pub fn new(b: &mut Builder, cfg: &ModelConfig, spec: &DatasetSpec) -> Result<Self> {
        let d = cfg.d_model;
        let prompt_token = b.normal("prompt_token", &[1, 1, d], 0.02)?;
        let mut image_encoders = Vec::new();
        for i in 0..spec.cameras.len() {
            let mut ib = b.pp(format!("image_encoders.{i}"));
            let backbone = backbone(&mut ib.pp("backbone"), &cfg.backbone)?;
            let proj = Linear::new(&mut ib.pp("proj"), backbone.out_channels(), d, Init::Default)?;
            image_encoders.push(ImageEncoder { backbone, proj });
        }
        let text_proj = Linear::new(&mut b.pp("text_proj"), cfg.text.dim, d, Init::Default)?;
        let state_proj = Linear::new(&mut b.pp("state_proj"), spec.state_dim, d, Init::Default)?;
        let tokens = 3 + image_encoders.iter().map(|e| e.backbone.num_tokens()).sum::<usize>();
        let pos_embed = b.normal("pos_embed", &[1, tokens, d], 0.02)?;
        let mut eb = b.pp("encoder");
        let layers = (0..cfg.enc_layers)
            .map(|i| EncoderLayer::new(&mut eb.pp(format!("layers.{i}")), d, cfg.ff_dim, cfg.heads, cfg.dropout))
            .collect::<Result<Vec<_>>>()?;
        let norm = LayerNorm::new(&mut eb.pp("norm"), d, 1e-5)?;
        Ok(Self { prompt_token, image_encoders, text_proj, state_proj, pos_embed, layers, norm })
    }

    pub fn forward(&self, obs: &Observation, ctx: &mut Ctx) -> Result<Encoded> {
        let bsz = obs.state.dim(0)?;
        let d = self.prompt_token.dim(2)?;
        let mut tokens = vec![self.prompt_token.broadcast_as((bsz, 1, d))?];
        for (enc, img) in self.image_encoders.iter().zip(&obs.images) {
            let f = enc.backbone.forward(img, ctx)?;
            let (b, c, h, w) = f.dims4()?;
            let cells = f.reshape((b, c, h * w))?.transpose(1, 2)?;
            tokens.push(enc.proj.forward(&cells)?);
        }
        tokens.push(self.text_proj.forward(&obs.text)?.unsqueeze(1)?);
        tokens.push(self.state_proj.forward(&obs.state)?.unsqueeze(1)?);
        let mut x = Tensor::cat(&tokens, 1)?.broadcast_add(&self.pos_embed)?;
        for layer in &self.layers {
            x = layer.forward(&x, ctx)?;
        }
        Ok(Encoded { memory: self.norm.forward(&x)? })
    }
}
