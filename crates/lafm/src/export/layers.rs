//! The ONNX graphs of our `nn` layers and backbones, op for op as their `forward` computes them
//! (eval mode: no dropout, BatchNorm with running statistics). Weights are named by their
//! state-dict names, so a graph that uses a layer twice stores it once.

use anyhow::bail;
use candle_core::Tensor;

use super::graph::{Attr, Graph};
use crate::nn::{BatchNorm2d, Conv2d, EncoderLayer, LayerNorm, Linear, Mlp, MultiheadAttention};
use crate::policy::backbone::{ConvStem, ImageBackbone};
use crate::policy::resnet::{IMAGENET_MEAN, IMAGENET_STD, ResNet18};

/// `x W^T + b` over the last axis (the stored weight keeps torch's [out, in] layout; the transpose
/// is a constant onnxruntime folds).
pub fn linear(g: &mut Graph, name: &str, l: &Linear, x: &str) -> anyhow::Result<String> {
    let w = g.weight(&format!("{name}.weight"), &l.weight)?;
    let wt = g.transposed(&w);
    let y = g.matmul(x, &wt);
    Ok(match &l.bias {
        Some(b) => {
            let b = g.weight(&format!("{name}.bias"), b)?;
            g.add(&y, &b)
        }
        None => y,
    })
}

pub fn layer_norm(g: &mut Graph, name: &str, n: &LayerNorm, x: &str, dim: usize) -> anyhow::Result<String> {
    let (wn, bn) = (format!("{name}.weight"), format!("{name}.bias"));
    g.layer_norm(x, dim, n.weight.as_ref().map(|w| (wn.as_str(), w)), n.bias.as_ref().map(|b| (bn.as_str(), b)), n.eps)
}

/// Projection `i` (0 q, 1 k, 2 v) of the packed `in_proj_weight`.
fn proj(g: &mut Graph, name: &str, a: &MultiheadAttention, x: &str, i: usize) -> anyhow::Result<String> {
    let d = a.out_proj.weight.dim(0)?;
    let w = g.weight(&format!("{name}.in_proj_weight"), &a.in_proj_weight)?;
    let b = g.weight(&format!("{name}.in_proj_bias"), &a.in_proj_bias)?;
    let (ws, bs) = (g.sliced(&w, 0, i * d, d)?, g.sliced(&b, 0, i * d, d)?);
    let wt = g.transposed(&ws);
    let y = g.matmul(x, &wt);
    Ok(g.add(&y, &bs))
}

/// [B, N, d] → [B, heads, N, d / heads].
fn heads(g: &mut Graph, x: &str, h: usize, d: usize) -> anyhow::Result<String> {
    let r = g.reshape(x, &[0, 0, h as i64, (d / h) as i64])?;
    Ok(g.transpose(&r, &[0, 2, 1, 3]))
}

/// Keys and values of `memory`, split into heads (computed once per chunk for cross-attention).
pub fn keys_values(g: &mut Graph, name: &str, a: &MultiheadAttention, memory: &str) -> anyhow::Result<(String, String)> {
    kv_of(g, name, a, memory, memory)
}

/// Keys of `key` and values of `value`, split into heads (ACT adds positions to keys only).
pub fn kv_of(g: &mut Graph, name: &str, a: &MultiheadAttention, key: &str, value: &str) -> anyhow::Result<(String, String)> {
    let d = a.out_proj.weight.dim(0)?;
    let (k, v) = (proj(g, name, a, key, 1)?, proj(g, name, a, value, 2)?);
    Ok((heads(g, &k, a.heads, d)?, heads(g, &v, a.heads, d)?))
}

/// Scaled dot-product attention of `x`'s queries to `kv`, then `out_proj`.
pub fn attend(g: &mut Graph, name: &str, a: &MultiheadAttention, x: &str, kv: &(String, String)) -> anyhow::Result<String> {
    let d = a.out_proj.weight.dim(0)?;
    let q = proj(g, name, a, x, 0)?;
    let q = heads(g, &q, a.heads, d)?;
    let kt = g.transpose(&kv.0, &[0, 1, 3, 2]);
    let s = g.matmul(&q, &kt);
    let s = g.mul_scalar(&s, (1.0 / ((d / a.heads) as f64).sqrt()) as f32)?;
    let p = g.softmax(&s);
    let o = g.matmul(&p, &kv.1);
    let o = g.transpose(&o, &[0, 2, 1, 3]);
    let o = g.reshape(&o, &[0, 0, d as i64])?;
    linear(g, &format!("{name}.out_proj"), &a.out_proj, &o)
}

pub fn self_attn(g: &mut Graph, name: &str, a: &MultiheadAttention, x: &str) -> anyhow::Result<String> {
    let kv = keys_values(g, name, a, x)?;
    attend(g, name, a, x, &kv)
}

/// `fc1 → GELU → fc2` (names as the layer registers them).
pub fn mlp(g: &mut Graph, name: &str, names: [&str; 2], m: &Mlp, x: &str) -> anyhow::Result<String> {
    let h = linear(g, &format!("{name}.{}", names[0]), &m.fc1, x)?;
    let h = g.gelu(&h)?;
    linear(g, &format!("{name}.{}", names[1]), &m.fc2, &h)
}

/// Pre-norm transformer encoder layer ([`EncoderLayer::forward`]).
pub fn encoder_layer(g: &mut Graph, name: &str, l: &EncoderLayer, x: &str, d: usize) -> anyhow::Result<String> {
    let n1 = layer_norm(g, &format!("{name}.norm1"), &l.norm1, x, d)?;
    let a = self_attn(g, &format!("{name}.self_attn"), &l.self_attn, &n1)?;
    let x = g.add(x, &a);
    let n2 = layer_norm(g, &format!("{name}.norm2"), &l.norm2, &x, d)?;
    let m = mlp(g, name, ["linear1", "linear2"], &l.mlp, &n2)?;
    Ok(g.add(&x, &m))
}

pub fn conv(g: &mut Graph, name: &str, c: &Conv2d, x: &str) -> anyhow::Result<String> {
    let w = g.weight(&format!("{name}.weight"), &c.weight)?;
    let k = c.weight.dim(2)? as i64;
    let (s, p) = (c.stride as i64, c.padding as i64);
    let attrs = [("kernel_shape", Attr::Ints(vec![k, k])), ("strides", Attr::Ints(vec![s, s])), ("pads", Attr::Ints(vec![p, p, p, p]))];
    Ok(match &c.bias {
        Some(b) => {
            let b = g.weight(&format!("{name}.bias"), b)?;
            g.op("Conv", &[x, &w, &b], &attrs)
        }
        None => g.op("Conv", &[x, &w], &attrs),
    })
}

/// BatchNorm with its running statistics (eval; frozen BN computes the same).
pub fn batch_norm(g: &mut Graph, name: &str, bn: &BatchNorm2d, x: &str) -> anyhow::Result<String> {
    let w = g.weight(&format!("{name}.weight"), &bn.weight)?;
    let b = g.weight(&format!("{name}.bias"), &bn.bias)?;
    let m = g.weight(&format!("{name}.running_mean"), bn.running_mean.as_tensor())?;
    let v = g.weight(&format!("{name}.running_var"), bn.running_var.as_tensor())?;
    Ok(g.op("BatchNormalization", &[x, &w, &b, &m, &v], &[("epsilon", Attr::Float(bn.eps as f32))]))
}

/// `(x - mean) / std` per channel of an NCHW image.
pub fn channel_norm(g: &mut Graph, x: &str, mean: [f32; 3], std: [f32; 3]) -> anyhow::Result<String> {
    let dev = candle_core::Device::Cpu;
    let m = g.constant(&Tensor::new(&mean, &dev)?.reshape((1, 3, 1, 1))?)?;
    let s = g.constant(&Tensor::new(&std, &dev)?.reshape((1, 3, 1, 1))?)?;
    let c = g.sub(x, &m);
    Ok(g.div(&c, &s))
}

/// torchvision ResNet18 up to `layer4` of an already normalised NCHW input ([`ResNet18::features`]).
pub fn resnet_features(g: &mut Graph, name: &str, r: &ResNet18, x: &str) -> anyhow::Result<String> {
    let h = conv(g, &format!("{name}.conv1"), &r.conv1, x)?;
    let h = batch_norm(g, &format!("{name}.bn1"), &r.bn1, &h)?;
    let h = g.relu(&h);
    let pool = [("kernel_shape", Attr::Ints(vec![3, 3])), ("strides", Attr::Ints(vec![2, 2])), ("pads", Attr::Ints(vec![1, 1, 1, 1]))];
    let mut x = g.op("MaxPool", &[&h], &pool);
    for (l, blocks) in r.layers.iter().enumerate() {
        for (i, b) in blocks.iter().enumerate() {
            let n = format!("{name}.layer{}.{i}", l + 1);
            let h = conv(g, &format!("{n}.conv1"), &b.conv1, &x)?;
            let h = batch_norm(g, &format!("{n}.bn1"), &b.bn1, &h)?;
            let h = g.relu(&h);
            let h = conv(g, &format!("{n}.conv2"), &b.conv2, &h)?;
            let h = batch_norm(g, &format!("{n}.bn2"), &b.bn2, &h)?;
            let skip = match &b.downsample {
                Some((c, bn)) => {
                    let s = conv(g, &format!("{n}.downsample.0"), c, &x)?;
                    batch_norm(g, &format!("{n}.downsample.1"), bn, &s)?
                }
                None => x.clone(),
            };
            let sum = g.add(&h, &skip);
            x = g.relu(&sum);
        }
    }
    Ok(x)
}

/// A policy camera backbone of an NCHW [0, 1] image ([`ImageBackbone::forward`]).
pub fn backbone(g: &mut Graph, name: &str, b: &dyn ImageBackbone, x: &str) -> anyhow::Result<String> {
    if let Some(stem) = b.as_any().downcast_ref::<ConvStem>() {
        let mut h = g.add_scalar(x, -0.5)?;
        for (i, c) in stem.convs.iter().enumerate() {
            let y = conv(g, &format!("{name}.convs.{i}"), c, &h)?;
            h = g.gelu(&y)?;
        }
        return Ok(h);
    }
    if let Some(r) = b.as_any().downcast_ref::<ResNet18>() {
        let n = channel_norm(g, x, IMAGENET_MEAN.map(|v| v as f32), IMAGENET_STD.map(|v| v as f32))?;
        return resnet_features(g, name, r, &n);
    }
    bail!("{name}: this image backbone has no ONNX export")
}
