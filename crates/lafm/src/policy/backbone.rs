//! Image backbones (paper App. C): the feature extractor each camera gets, whose last feature
//! map's spatial cells become encoder tokens.

use candle_core::{Result, Tensor};

use super::resnet::{self, ResNet18};
use super::{BackboneConfig, BackboneKind, BatchNormMode};
use crate::nn::{Builder, Conv2d, Ctx, VarStore};

/// An image feature extractor whose last feature map's spatial cells become encoder tokens
/// ([`ConvStem`], [`ResNet18`]).
pub trait ImageBackbone: Send + Sync {
    /// [B, 3, S, S] in [0, 1] → [B, channels, h, w].
    fn forward(&self, images: &Tensor, ctx: &mut Ctx) -> Result<Tensor>;
    fn out_channels(&self) -> usize;
    /// h * w for the configured input size.
    fn num_tokens(&self) -> usize;
    /// The concrete backbone (the ONNX exporter writes each kind's graph).
    fn as_any(&self) -> &dyn std::any::Any;
}

/// `tiny` backbone: 3x3 stride-2 convolutions with GELU (`convs.{i}`).
pub struct ConvStem {
    pub(crate) convs: Vec<Conv2d>,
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
            x = crate::nn::gelu(&c.forward(&x)?)?;
        }
        Ok(x)
    }

    fn out_channels(&self) -> usize {
        self.convs.last().map(|c| c.weight.dims()[0]).unwrap_or(3)
    }

    fn num_tokens(&self) -> usize {
        self.tokens
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

/// The configured backbone for one camera, registered under `b`'s prefix.
pub fn backbone(b: &mut Builder, cfg: &BackboneConfig) -> Result<Box<dyn ImageBackbone>> {
    Ok(match cfg.kind {
        BackboneKind::ConvStem => Box::new(ConvStem::new(b, cfg)?),
        BackboneKind::Resnet18 => Box::new(ResNet18::new(b, cfg.image_size, cfg.batch_norm == BatchNormMode::Frozen)?),
    })
}

/// Loads `model.backbone.weights` into every camera's backbone when a run starts; a resnet18
/// without weights stays randomly initialised and says so.
pub fn load_pretrained(vs: &VarStore, cfg: &BackboneConfig, cameras: usize) -> anyhow::Result<()> {
    let prefixes: Vec<String> = (0..cameras).map(|i| format!("image_encoders.{i}.backbone")).collect();
    match (&cfg.weights, cfg.kind) {
        (Some(path), _) => resnet::load_torchvision(vs, &prefixes, path),
        (None, BackboneKind::Resnet18) => {
            eprintln!("warning: model.backbone.weights is not set: ResNet18 starts from random weights, not ImageNet");
            Ok(())
        }
        (None, _) => Ok(()),
    }
}
