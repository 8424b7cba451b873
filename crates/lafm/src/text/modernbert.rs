//! Frozen ModernBERT (answerdotai/ModernBERT-base, the paper's text encoder) following Hugging Face
//! `transformers`' `ModernBertModel`: token embeddings + LayerNorm (no position table), pre-norm
//! layers with rotary attention that alternates global and local sliding-window attention, GeGLU
//! MLPs and a final LayerNorm. Tensor names as in HF checkpoints, with or without `model.`.
//! Plain tensors only (nothing here is trainable); built from primitive candle ops.

use std::path::Path;

use anyhow::bail;
use candle_core::{DType, Device, Tensor};
use serde::Deserialize;

use super::weights::Weights;
use crate::nn::{Embedding, LayerNorm, Linear, softmax};

/// `config.json` of a ModernBERT folder: both the hub's keys (`global_attn_every_n_layers`,
/// `global_rope_theta`, `local_rope_theta`) and newer transformers' (`layer_types`, `rope_parameters`).
#[derive(Deserialize)]
pub(super) struct ModernBertConfig {
    pub vocab_size: usize,
    pub hidden_size: usize,
    pub num_hidden_layers: usize,
    pub num_attention_heads: usize,
    pub intermediate_size: usize,
    pub max_position_embeddings: usize,
    #[serde(default = "default_eps")]
    norm_eps: f64,
    #[serde(default)]
    norm_bias: bool,
    #[serde(default)]
    attention_bias: bool,
    #[serde(default)]
    mlp_bias: bool,
    #[serde(default = "default_act")]
    hidden_activation: String,
    #[serde(default = "default_every")]
    global_attn_every_n_layers: usize,
    #[serde(default = "default_window")]
    local_attention: usize,
    #[serde(default)]
    global_rope_theta: Option<f64>,
    #[serde(default)]
    local_rope_theta: Option<f64>,
    #[serde(default)]
    layer_types: Option<Vec<String>>,
    #[serde(default)]
    rope_parameters: Option<serde_json::Value>,
    #[serde(default)]
    rope_scaling: Option<serde_json::Value>,
}

fn default_eps() -> f64 {
    1e-5
}
fn default_act() -> String {
    "gelu".into()
}
fn default_every() -> usize {
    3
}
fn default_window() -> usize {
    128
}

pub struct ModernBertLayer {
    /// `None` for layer 0 (HF uses `nn.Identity`: the embedding norm precedes it).
    pub attn_norm: Option<LayerNorm>,
    pub wqkv: Linear,
    pub attn_out: Linear,
    pub mlp_norm: LayerNorm,
    /// GeGLU input projection [2 * intermediate, hidden]: first half input, second half gate.
    pub wi: Linear,
    pub mlp_out: Linear,
    /// Sliding-window (local) attention rather than global.
    pub local: bool,
}

pub struct ModernBert {
    pub tok: Embedding,
    pub emb_norm: LayerNorm,
    pub layers: Vec<ModernBertLayer>,
    pub final_norm: LayerNorm,
    pub heads: usize,
    pub max_len: usize,
    /// Tokens attend to keys at distance <= `half_window` in local layers (`local_attention / 2`).
    pub half_window: usize,
    pub global_theta: f64,
    pub local_theta: f64,
}

impl ModernBertConfig {
    /// Checks the settings this implementation covers; returns (local per layer, global θ, local θ).
    pub(super) fn resolve(&self, file: &Path) -> anyhow::Result<(Vec<bool>, f64, f64)> {
        let f = file.display();
        anyhow::ensure!(
            self.num_attention_heads > 0 && self.hidden_size.is_multiple_of(self.num_attention_heads),
            "{f}: hidden_size must be a multiple of num_attention_heads"
        );
        anyhow::ensure!((self.hidden_size / self.num_attention_heads).is_multiple_of(2), "{f}: rotary embeddings need an even head size");
        anyhow::ensure!(
            self.hidden_activation == "gelu",
            "{f}: hidden_activation '{}' is not supported (known: gelu)",
            self.hidden_activation
        );
        anyhow::ensure!(self.rope_scaling.as_ref().is_none_or(|v| v.is_null()), "{f}: rope_scaling is not supported");
        let local = match &self.layer_types {
            Some(t) => {
                anyhow::ensure!(
                    t.len() == self.num_hidden_layers,
                    "{f}: layer_types has {} entries for {} layers",
                    t.len(),
                    self.num_hidden_layers
                );
                t.iter()
                    .map(|k| match k.as_str() {
                        "full_attention" => Ok(false),
                        "sliding_attention" => Ok(true),
                        o => bail!("{f}: layer type '{o}' is not supported (known: full_attention, sliding_attention)"),
                    })
                    .collect::<anyhow::Result<Vec<_>>>()?
            }
            None => {
                anyhow::ensure!(self.global_attn_every_n_layers > 0, "{f}: global_attn_every_n_layers must be > 0");
                (0..self.num_hidden_layers).map(|i| i % self.global_attn_every_n_layers != 0).collect()
            }
        };
        let theta = |kind: &str, legacy: Option<f64>, default: f64| -> anyhow::Result<f64> {
            let p = self.rope_parameters.as_ref().map(|r| &r[kind]).filter(|p| !p.is_null());
            if let Some(t) = p.and_then(|p| p["rope_type"].as_str()).filter(|t| *t != "default") {
                bail!("{f}: rope_type '{t}' for {kind} is not supported (known: default)");
            }
            Ok(p.and_then(|p| p["rope_theta"].as_f64()).or(legacy).unwrap_or(default))
        };
        Ok((
            local,
            theta("full_attention", self.global_rope_theta, 160_000.0)?,
            theta("sliding_attention", self.local_rope_theta, 10_000.0)?,
        ))
    }
}

impl ModernBert {
    pub(super) fn load(cfg: &ModernBertConfig, w: &mut Weights, file: &Path) -> anyhow::Result<Self> {
        let (local, global_theta, local_theta) = cfg.resolve(file)?;
        let (h, ff, eps) = (cfg.hidden_size, cfg.intermediate_size, cfg.norm_eps);
        let norm = |w: &mut Weights, name: &str| w.norm(name, h, eps, cfg.norm_bias);
        let tok = Embedding { weight: w.get("embeddings.tok_embeddings.weight", &[cfg.vocab_size, h]) };
        let emb_norm = norm(w, "embeddings.norm");
        let layers = (0..cfg.num_hidden_layers)
            .map(|i| {
                let p = format!("layers.{i}");
                ModernBertLayer {
                    attn_norm: (i > 0).then(|| norm(w, &format!("{p}.attn_norm"))),
                    wqkv: w.linear(&format!("{p}.attn.Wqkv"), h, 3 * h, cfg.attention_bias),
                    attn_out: w.linear(&format!("{p}.attn.Wo"), h, h, cfg.attention_bias),
                    mlp_norm: norm(w, &format!("{p}.mlp_norm")),
                    wi: w.linear(&format!("{p}.mlp.Wi"), h, 2 * ff, cfg.mlp_bias),
                    mlp_out: w.linear(&format!("{p}.mlp.Wo"), ff, h, cfg.mlp_bias),
                    local: local[i],
                }
            })
            .collect();
        let final_norm = norm(w, "final_norm");
        Ok(Self {
            tok,
            emb_norm,
            layers,
            final_norm,
            heads: cfg.num_attention_heads,
            max_len: cfg.max_position_embeddings,
            half_window: cfg.local_attention / 2,
            global_theta,
            local_theta,
        })
    }

    /// Every weight tensor (all plain tensors: the encoder is frozen).
    pub fn tensors(&self) -> Vec<&Tensor> {
        let mut v = vec![&self.tok.weight];
        let mut norms = vec![&self.emb_norm, &self.final_norm];
        for l in &self.layers {
            norms.extend(l.attn_norm.as_ref());
            norms.push(&l.mlp_norm);
            for x in [&l.wqkv, &l.attn_out, &l.wi, &l.mlp_out] {
                v.push(&x.weight);
                v.extend(x.bias.as_ref());
            }
        }
        v.extend(norms.into_iter().flat_map(|n| [n.weight.as_ref(), n.bias.as_ref()]).flatten());
        v
    }

    /// Rotary (cos, sin) tables [L, head_dim] for positions 0..l, HF's default RoPE (f32 like torch).
    pub(crate) fn rope(l: usize, hd: usize, theta: f64) -> candle_core::Result<(Tensor, Tensor)> {
        let inv: Vec<f32> = (0..hd / 2).map(|i| 1.0 / (theta as f32).powf((2 * i) as f32 / hd as f32)).collect();
        let (mut cos, mut sin) = (Vec::with_capacity(l * hd), Vec::with_capacity(l * hd));
        for p in 0..l {
            for _ in 0..2 {
                for f in &inv {
                    let a = p as f32 * f;
                    cos.push(a.cos());
                    sin.push(a.sin());
                }
            }
        }
        Ok((Tensor::from_vec(cos, (l, hd), &Device::Cpu)?, Tensor::from_vec(sin, (l, hd), &Device::Cpu)?))
    }

    /// `x * cos + rotate_half(x) * sin` for x [B, heads, L, hd].
    fn apply_rope(x: &Tensor, cos: &Tensor, sin: &Tensor) -> candle_core::Result<Tensor> {
        let hd = x.dim(3)?;
        let (x1, x2) = (x.narrow(3, 0, hd / 2)?, x.narrow(3, hd / 2, hd / 2)?);
        let rot = Tensor::cat(&[&x2.neg()?, &x1], 3)?;
        x.broadcast_mul(cos)? + rot.broadcast_mul(sin)?
    }

    /// Last hidden states [B, L, H] for token ids [B, L]; `mask` [B, L] is 1 for real tokens.
    pub fn forward(&self, ids: &Tensor, mask: &Tensor) -> candle_core::Result<Tensor> {
        let (b, l) = ids.dims2()?;
        let h = self.tok.weight.dim(1)?;
        let hd = h / self.heads;
        let mut x = self.emb_norm.forward(&self.tok.forward(&ids.flatten_all()?)?.reshape((b, l, h))?)?;
        // Additive key mask [B, 1, 1, L] (0 / -1e9), plus [1, 1, L, L] for the sliding window.
        let pad = ((mask.to_dtype(DType::F32)?.affine(-1.0, 1.0)? * -1e9)?).reshape((b, 1, 1, l))?;
        let window: Vec<f32> = (0..l * l).map(|k| if (k / l).abs_diff(k % l) <= self.half_window { 0.0 } else { -1e9 }).collect();
        let local_bias = pad.broadcast_add(&Tensor::from_vec(window, (1, 1, l, l), &Device::Cpu)?)?;
        let global = Self::rope(l, hd, self.global_theta)?;
        let local = Self::rope(l, hd, self.local_theta)?;
        for layer in &self.layers {
            let ((cos, sin), bias) = if layer.local { (&local, &local_bias) } else { (&global, &pad) };
            let a = if let Some(n) = &layer.attn_norm { n.forward(&x)? } else { x.clone() };
            let qkv = layer.wqkv.forward(&a)?.reshape((b, l, 3, self.heads, hd))?;
            let part = |i: usize| qkv.narrow(2, i, 1)?.squeeze(2)?.transpose(1, 2)?.contiguous();
            let q = Self::apply_rope(&part(0)?, cos, sin)?;
            let k = Self::apply_rope(&part(1)?, cos, sin)?;
            let v = part(2)?;
            let scores = (q.matmul(&k.t()?)? / (hd as f64).sqrt())?.broadcast_add(bias)?;
            let ctx = softmax(&scores)?.matmul(&v)?.transpose(1, 2)?.reshape((b, l, h))?;
            x = (&x + layer.attn_out.forward(&ctx)?)?;
            let gi = layer.wi.forward(&layer.mlp_norm.forward(&x)?)?;
            let ff = gi.dim(2)? / 2;
            let m = (gi.narrow(2, 0, ff)?.gelu_erf()? * gi.narrow(2, ff, ff)?)?;
            x = (&x + layer.mlp_out.forward(&m)?)?;
        }
        self.final_norm.forward(&x)
    }
}
