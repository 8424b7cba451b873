//! ResNet18 image backbone (paper App. C: ImageNet-pretrained, fine-tuned) with torchvision's
//! parameter names, so `resnet18-*.pth` state dicts load 1:1. No `avgpool`/`fc`: the 512-channel
//! stride-32 feature map's cells are the encoder's image tokens (SPEC §2).

use std::path::Path;

use anyhow::Context;
use candle_core::{Result, Tensor};

use super::backbone::ImageBackbone;
use crate::nn::{BatchNorm2d, Builder, Conv2d, Ctx, VarStore, add_relu, max_pool2d, read_state_dict, relu};

/// ImageNet statistics applied to the [0, 1] input (torchvision's `ResNet18_Weights` transform).
pub const IMAGENET_MEAN: [f64; 3] = [0.485, 0.456, 0.406];
pub const IMAGENET_STD: [f64; 3] = [0.229, 0.224, 0.225];

/// Which BatchNorm the backbone uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BnKind {
    /// `nn.BatchNorm2d`: batch statistics in training.
    Batch,
    /// Running statistics, BN affine parameters as buffers, `num_batches_tracked` kept (lafm's
    /// `model.backbone.batch_norm = "frozen"`).
    Frozen,
    /// torchvision's `FrozenBatchNorm2d` (no `num_batches_tracked`), as in LeRobot's ACT.
    FrozenTorchvision,
}

impl BnKind {
    fn build(self, b: &mut Builder, channels: usize) -> Result<BatchNorm2d> {
        match self {
            BnKind::Batch => BatchNorm2d::new(b, channels, false),
            BnKind::Frozen => BatchNorm2d::new(b, channels, true),
            BnKind::FrozenTorchvision => BatchNorm2d::frozen_torchvision(b, channels),
        }
    }
}

/// torchvision `BasicBlock`: conv3x3 → BN → ReLU → conv3x3 → BN, + identity or `downsample`.
pub struct BasicBlock {
    pub(crate) conv1: Conv2d,
    pub(crate) bn1: BatchNorm2d,
    pub(crate) conv2: Conv2d,
    pub(crate) bn2: BatchNorm2d,
    pub(crate) downsample: Option<(Conv2d, BatchNorm2d)>,
}

impl BasicBlock {
    fn new(b: &mut Builder, inp: usize, out: usize, stride: usize, bn: BnKind) -> Result<Self> {
        let downsample = if stride != 1 || inp != out {
            let mut d = b.pp("downsample");
            Some((Conv2d::kaiming(&mut d.pp("0"), inp, out, 1, stride, 0)?, bn.build(&mut d.pp("1"), out)?))
        } else {
            None
        };
        Ok(Self {
            conv1: Conv2d::kaiming(&mut b.pp("conv1"), inp, out, 3, stride, 1)?,
            bn1: bn.build(&mut b.pp("bn1"), out)?,
            conv2: Conv2d::kaiming(&mut b.pp("conv2"), out, out, 3, 1, 1)?,
            bn2: bn.build(&mut b.pp("bn2"), out)?,
            downsample,
        })
    }

    fn forward(&self, x: &Tensor, ctx: &Ctx) -> Result<Tensor> {
        let h = relu(&self.bn1.forward(&self.conv1.forward(x)?, ctx)?)?;
        let h = self.bn2.forward(&self.conv2.forward(&h)?, ctx)?;
        let skip = match &self.downsample {
            Some((conv, bn)) => bn.forward(&conv.forward(x)?, ctx)?,
            None => x.clone(),
        };
        add_relu(&h, &skip)
    }
}

pub struct ResNet18 {
    pub(crate) conv1: Conv2d,
    pub(crate) bn1: BatchNorm2d,
    /// `layer1` .. `layer4`, two blocks each.
    pub(crate) layers: Vec<Vec<BasicBlock>>,
    mean: Tensor,
    std: Tensor,
    tokens: usize,
}

impl ResNet18 {
    /// Random torchvision init (kaiming-normal convs, BN weight 1 / bias 0); `image_size` % 32 == 0.
    pub fn new(b: &mut Builder, image_size: usize, frozen_bn: bool) -> Result<Self> {
        Self::with_bn(b, image_size, if frozen_bn { BnKind::Frozen } else { BnKind::Batch })
    }

    /// [`ResNet18::new`] with the BatchNorm variant spelled out.
    pub fn with_bn(b: &mut Builder, image_size: usize, bn: BnKind) -> Result<Self> {
        let conv1 = Conv2d::kaiming(&mut b.pp("conv1"), 3, 64, 7, 2, 3)?;
        let bn1 = bn.build(&mut b.pp("bn1"), 64)?;
        let mut layers = Vec::new();
        let mut inp = 64;
        for (i, out) in [64, 128, 256, 512].into_iter().enumerate() {
            let stride = if i == 0 { 1 } else { 2 };
            let mut lb = b.pp(format!("layer{}", i + 1));
            let blocks = vec![BasicBlock::new(&mut lb.pp("0"), inp, out, stride, bn)?, BasicBlock::new(&mut lb.pp("1"), out, out, 1, bn)?];
            layers.push(blocks);
            inp = out;
        }
        let stat = |v: [f64; 3]| Tensor::new(&v, &b.device)?.to_dtype(b.dtype)?.reshape((1, 3, 1, 1));
        let side = image_size / 32;
        Ok(Self { conv1, bn1, layers, mean: stat(IMAGENET_MEAN)?, std: stat(IMAGENET_STD)?, tokens: side * side })
    }
}

impl ResNet18 {
    /// `layer4`'s feature map [B, 512, S/32, S/32] of an already normalised input (torchvision's
    /// `IntermediateLayerGetter(..., {"layer4": ...})`).
    pub fn features(&self, x: &Tensor, ctx: &Ctx) -> Result<Tensor> {
        let x = relu(&self.bn1.forward(&self.conv1.forward(x)?, ctx)?)?;
        let mut x = max_pool2d(&x, 3, 2, 1)?;
        for block in self.layers.iter().flatten() {
            x = block.forward(&x, ctx)?;
        }
        Ok(x)
    }
}

impl ImageBackbone for ResNet18 {
    fn forward(&self, images: &Tensor, ctx: &mut Ctx) -> Result<Tensor> {
        self.features(&images.broadcast_sub(&self.mean)?.broadcast_div(&self.std)?, ctx)
    }

    fn out_channels(&self) -> usize {
        512
    }

    fn num_tokens(&self) -> usize {
        self.tokens
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

/// Loads torchvision ResNet18 weights into every backbone under `prefixes`
/// (`image_encoders.{i}.backbone`); `fc.*` in the file is ignored, anything else must match.
pub fn load_torchvision(vs: &VarStore, prefixes: &[String], path: &Path) -> anyhow::Result<()> {
    let mut sd = read_state_dict(path)?;
    sd.retain(|k, _| !k.starts_with("fc."));
    for prefix in prefixes {
        vs.assign_under(prefix, &sd)
            .with_context(|| format!("model.backbone.weights {}: not torchvision ResNet18 weights", path.display()))?;
    }
    Ok(())
}
