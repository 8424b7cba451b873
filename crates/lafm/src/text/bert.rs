//! Frozen BERT-family sentence encoder (paper App. C) from a local Hugging Face folder:
//! `config.json`, `tokenizer.json`, `model.safetensors` or `pytorch_model.bin`, and optionally
//! sentence-transformers' `modules.json` / `1_Pooling/config.json` / `sentence_bert_config.json`.
//! `config.json`'s `model_type` picks the network: `bert` (here) or `modernbert` ([`super::modernbert`]).
//! The weights are plain tensors, never `Var`s: nothing here is trainable.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use candle_core::{D, Device, Tensor};
use serde::Deserialize;

use super::modernbert::{ModernBert, ModernBertConfig};
use super::weights::Weights;
use super::{Pooling, TextEncoder, fnv1a};
use crate::nn::{Embedding, LayerNorm, Linear, read_state_dict, softmax};

#[derive(Deserialize)]
struct BertConfig {
    vocab_size: usize,
    #[serde(default = "one")]
    type_vocab_size: usize,
    hidden_size: usize,
    num_hidden_layers: usize,
    num_attention_heads: usize,
    intermediate_size: usize,
    max_position_embeddings: usize,
    layer_norm_eps: f64,
    #[serde(default = "default_act")]
    hidden_act: String,
    #[serde(default)]
    position_embedding_type: Option<String>,
}

fn one() -> usize {
    1
}

fn default_act() -> String {
    "gelu".into()
}

/// Post-norm encoder layer, Hugging Face `BertLayer` names.
pub struct BertLayer {
    pub query: Linear,
    pub key: Linear,
    pub value: Linear,
    pub attn_out: Linear,
    pub attn_norm: LayerNorm,
    pub intermediate: Linear,
    pub output: Linear,
    pub out_norm: LayerNorm,
}

pub struct Bert {
    pub word: Embedding,
    pub position: Embedding,
    pub token_type: Embedding,
    pub emb_norm: LayerNorm,
    pub layers: Vec<BertLayer>,
    pub heads: usize,
    pub max_len: usize,
}

impl Bert {
    fn load(dir: &Path, cfg: &BertConfig, weights: &Path) -> anyhow::Result<Self> {
        let map = read_state_dict(weights)?;
        let mut w = Weights::new(map, "bert.");
        let (h, ff, eps) = (cfg.hidden_size, cfg.intermediate_size, cfg.layer_norm_eps);
        let word = Embedding { weight: w.get("embeddings.word_embeddings.weight", &[cfg.vocab_size, h]) };
        let position = Embedding { weight: w.get("embeddings.position_embeddings.weight", &[cfg.max_position_embeddings, h]) };
        let token_type = Embedding { weight: w.get("embeddings.token_type_embeddings.weight", &[cfg.type_vocab_size, h]) };
        let emb_norm = w.norm("embeddings.LayerNorm", h, eps, true);
        let layers = (0..cfg.num_hidden_layers)
            .map(|i| {
                let p = format!("encoder.layer.{i}");
                BertLayer {
                    query: w.linear(&format!("{p}.attention.self.query"), h, h, true),
                    key: w.linear(&format!("{p}.attention.self.key"), h, h, true),
                    value: w.linear(&format!("{p}.attention.self.value"), h, h, true),
                    attn_out: w.linear(&format!("{p}.attention.output.dense"), h, h, true),
                    attn_norm: w.norm(&format!("{p}.attention.output.LayerNorm"), h, eps, true),
                    intermediate: w.linear(&format!("{p}.intermediate.dense"), h, ff, true),
                    output: w.linear(&format!("{p}.output.dense"), ff, h, true),
                    out_norm: w.norm(&format!("{p}.output.LayerNorm"), h, eps, true),
                }
            })
            .collect();
        w.finish(weights, &dir.join("config.json"))?;
        Ok(Self { word, position, token_type, emb_norm, layers, heads: cfg.num_attention_heads, max_len: cfg.max_position_embeddings })
    }

    /// Every weight tensor (all plain tensors: the encoder is frozen).
    pub fn tensors(&self) -> Vec<&Tensor> {
        let mut v = vec![&self.word.weight, &self.position.weight, &self.token_type.weight];
        let norms = std::iter::once(&self.emb_norm).chain(self.layers.iter().flat_map(|l| [&l.attn_norm, &l.out_norm]));
        v.extend(norms.flat_map(|n| [n.weight.as_ref(), n.bias.as_ref()]).flatten());
        for l in &self.layers {
            for x in [&l.query, &l.key, &l.value, &l.attn_out, &l.intermediate, &l.output] {
                v.push(&x.weight);
                v.extend(x.bias.as_ref());
            }
        }
        v
    }

    /// Last hidden states [B, L, H] for token ids [B, L]; `mask` [B, L] is 1 for real tokens.
    pub fn forward(&self, ids: &Tensor, mask: &Tensor) -> candle_core::Result<Tensor> {
        let (b, l) = ids.dims2()?;
        let h = self.word.weight.dim(1)?;
        let words = self.word.forward(&ids.flatten_all()?)?.reshape((b, l, h))?;
        let pos = self.position.weight.narrow(0, 0, l)?.unsqueeze(0)?;
        let typ = self.token_type.weight.narrow(0, 0, 1)?.unsqueeze(0)?;
        let mut x = self.emb_norm.forward(&words.broadcast_add(&pos)?.broadcast_add(&typ)?)?;
        // Additive key mask [B, 1, 1, L]: 0 for tokens, -1e9 for padding.
        let bias = ((mask.affine(-1.0, 1.0)? * -1e9)?).reshape((b, 1, 1, l))?;
        let hd = h / self.heads;
        let split = |t: Tensor| t.reshape((b, l, self.heads, hd))?.transpose(1, 2)?.contiguous();
        for layer in &self.layers {
            let q = split(layer.query.forward(&x)?)?;
            let k = split(layer.key.forward(&x)?)?;
            let v = split(layer.value.forward(&x)?)?;
            let scores = (q.matmul(&k.t()?)? / (hd as f64).sqrt())?.broadcast_add(&bias)?;
            let ctx = softmax(&scores)?.matmul(&v)?.transpose(1, 2)?.reshape((b, l, h))?;
            x = layer.attn_norm.forward(&(layer.attn_out.forward(&ctx)? + &x)?)?;
            let m = layer.output.forward(&layer.intermediate.forward(&x)?.gelu_erf()?)?;
            x = layer.out_norm.forward(&(m + &x)?)?;
        }
        Ok(x)
    }
}

/// The network behind a [`BertText`], by `config.json`'s `model_type`.
pub enum Encoder {
    Bert(Bert),
    ModernBert(ModernBert),
}

impl Encoder {
    /// Last hidden states [B, L, H] for token ids [B, L]; `mask` [B, L] is 1 for real tokens.
    pub fn forward(&self, ids: &Tensor, mask: &Tensor) -> candle_core::Result<Tensor> {
        match self {
            Self::Bert(m) => m.forward(ids, mask),
            Self::ModernBert(m) => m.forward(ids, mask),
        }
    }

    /// Every weight tensor (all plain tensors: the encoder is frozen).
    pub fn tensors(&self) -> Vec<&Tensor> {
        match self {
            Self::Bert(m) => m.tensors(),
            Self::ModernBert(m) => m.tensors(),
        }
    }

    pub fn dim(&self) -> usize {
        match self {
            Self::Bert(m) => m.word.weight.dim(1).unwrap_or(0),
            Self::ModernBert(m) => m.tok.weight.dim(1).unwrap_or(0),
        }
    }

    fn max_len(&self) -> usize {
        match self {
            Self::Bert(m) => m.max_len,
            Self::ModernBert(m) => m.max_len,
        }
    }
}

/// BERT / ModernBERT + tokenizer + pooling (+ L2 normalisation): one vector per string.
pub struct BertText {
    pub model: Encoder,
    tokenizer: tokenizers::Tokenizer,
    pub(crate) pooling: Pooling,
    pub(crate) normalize: bool,
    pub(crate) max_len: usize,
    identity: String,
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> anyhow::Result<T> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: unexpected contents", path.display()))
}

impl BertText {
    /// `pooling` / `normalize` default to the folder's sentence-transformers settings (mean, and
    /// normalised when `modules.json` lists a `Normalize` module), else mean and no normalisation.
    pub fn load(dir: &Path, pooling: Option<Pooling>, normalize: Option<bool>) -> anyhow::Result<Self> {
        anyhow::ensure!(dir.is_dir(), "model.text.path {}: no such folder", dir.display());
        let cfg_path = dir.join("config.json");
        let raw: serde_json::Value = read_json(&cfg_path)?;
        let model_type = raw["model_type"].as_str().unwrap_or("bert").to_string();
        let weights = || -> anyhow::Result<PathBuf> {
            ["model.safetensors", "pytorch_model.bin"]
                .iter()
                .map(|f| dir.join(f))
                .find(|p| p.is_file())
                .with_context(|| format!("{}: neither model.safetensors nor pytorch_model.bin", dir.display()))
        };
        let from_json = |what: &str| format!("{}: unexpected contents for model_type '{what}'", cfg_path.display());
        let (model, weights, config_max) = match model_type.as_str() {
            "bert" => {
                let cfg: BertConfig = serde_json::from_value(raw).with_context(|| from_json("bert"))?;
                if let Some(p) = cfg.position_embedding_type.as_deref().filter(|p| *p != "absolute") {
                    bail!("{}: position_embedding_type '{p}' is not supported (known: absolute)", cfg_path.display());
                }
                anyhow::ensure!(
                    cfg.hidden_act == "gelu",
                    "{}: hidden_act '{}' is not supported (known: gelu)",
                    cfg_path.display(),
                    cfg.hidden_act
                );
                anyhow::ensure!(
                    cfg.num_attention_heads > 0 && cfg.hidden_size.is_multiple_of(cfg.num_attention_heads),
                    "{}: hidden_size must be a multiple of num_attention_heads",
                    cfg_path.display()
                );
                let weights = weights()?;
                (Encoder::Bert(Bert::load(dir, &cfg, &weights)?), weights, cfg.max_position_embeddings)
            }
            "modernbert" => {
                let cfg: ModernBertConfig = serde_json::from_value(raw).with_context(|| from_json("modernbert"))?;
                cfg.resolve(&cfg_path)?;
                let weights = weights()?;
                let mut w = Weights::new(read_state_dict(&weights)?, "model.");
                let m = ModernBert::load(&cfg, &mut w, &cfg_path)?;
                w.finish(&weights, &cfg_path)?;
                (Encoder::ModernBert(m), weights, cfg.max_position_embeddings)
            }
            t => bail!("{}: model_type '{t}' is not supported (known: bert, modernbert)", cfg_path.display()),
        };
        let tok_path = dir.join("tokenizer.json");
        let mut tokenizer = tokenizers::Tokenizer::from_file(&tok_path)
            .map_err(|e| anyhow::anyhow!("{}: not a readable tokenizer: {e}", tok_path.display()))?;
        tokenizer.with_padding(None);
        let st_max = dir.join("sentence_bert_config.json");
        let max_len = if st_max.is_file() {
            let v: serde_json::Value = read_json(&st_max)?;
            v["max_seq_length"].as_u64().map(|m| m as usize).unwrap_or(config_max)
        } else {
            config_max
        }
        .min(config_max)
        .min(model.max_len());
        tokenizer
            .with_truncation(Some(tokenizers::TruncationParams { max_length: max_len, ..Default::default() }))
            .map_err(|e| anyhow::anyhow!("{}: {e}", tok_path.display()))?;
        let (st_pool, st_norm) = sentence_transformers_defaults(dir)?;
        let pooling = pooling.or(st_pool).unwrap_or(Pooling::Mean);
        let normalize = normalize.unwrap_or(st_norm);
        let meta = std::fs::metadata(&weights)?;
        let mtime = meta.modified().ok().and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok()).map(|d| d.as_secs()).unwrap_or(0);
        let mut bytes = std::fs::read(dir.join("config.json"))?;
        bytes.extend(std::fs::read(&tok_path)?);
        let identity = format!(
            "{model_type}:{:016x}:{}:{}:{mtime}:{pooling:?}:{}",
            fnv1a(&bytes),
            weights.file_name().unwrap_or_default().to_string_lossy(),
            meta.len(),
            if normalize { "l2" } else { "raw" }
        );
        Ok(Self { model, tokenizer, pooling, normalize, max_len, identity })
    }
}

/// (pooling, normalise) from `modules.json` and its Pooling module's `config.json`.
fn sentence_transformers_defaults(dir: &Path) -> anyhow::Result<(Option<Pooling>, bool)> {
    let modules = dir.join("modules.json");
    if !modules.is_file() {
        return Ok((None, false));
    }
    let list: Vec<serde_json::Value> = read_json(&modules)?;
    let kind = |m: &serde_json::Value| m["type"].as_str().unwrap_or_default().to_string();
    let normalize = list.iter().any(|m| kind(m).ends_with(".Normalize"));
    let mut pooling = None;
    if let Some(m) = list.iter().find(|m| kind(m).ends_with(".Pooling")) {
        let p: serde_json::Value = read_json(&dir.join(m["path"].as_str().unwrap_or_default()).join("config.json"))?;
        pooling = match (p["pooling_mode_mean_tokens"].as_bool(), p["pooling_mode_cls_token"].as_bool()) {
            (Some(true), _) => Some(Pooling::Mean),
            (_, Some(true)) => Some(Pooling::Cls),
            _ => bail!("{}: only mean or cls pooling is supported", modules.display()),
        };
    }
    Ok((pooling, normalize))
}

impl TextEncoder for BertText {
    fn dim(&self) -> usize {
        self.model.dim()
    }

    fn identity(&self) -> String {
        self.identity.clone()
    }

    fn embed(&self, texts: &[String]) -> anyhow::Result<Vec<Vec<f32>>> {
        if texts.is_empty() {
            return Ok(Vec::new());
        }
        let enc = self.tokenizer.encode_batch(texts.to_vec(), true).map_err(|e| anyhow::anyhow!("tokenizing: {e}"))?;
        let l = enc.iter().map(|e| e.get_ids().len()).max().unwrap_or(1).clamp(1, self.max_len);
        let (mut ids, mut mask) = (Vec::new(), Vec::new());
        for e in &enc {
            let n = e.get_ids().len().min(l);
            ids.extend(e.get_ids()[..n].iter().copied().chain(std::iter::repeat_n(0, l - n)));
            mask.extend(std::iter::repeat_n(1f32, n).chain(std::iter::repeat_n(0f32, l - n)));
        }
        let b = texts.len();
        let ids = Tensor::from_vec(ids, (b, l), &Device::Cpu)?;
        let mask = Tensor::from_vec(mask, (b, l), &Device::Cpu)?;
        let h = self.model.forward(&ids, &mask)?;
        let pooled = match self.pooling {
            Pooling::Mean => {
                let m = mask.unsqueeze(2)?;
                h.broadcast_mul(&m)?.sum(1)?.broadcast_div(&m.sum(1)?.clamp(1e-9, f64::MAX)?)?
            }
            Pooling::Cls => h.narrow(1, 0, 1)?.squeeze(1)?,
        };
        let out = if self.normalize {
            pooled.broadcast_div(&pooled.sqr()?.sum_keepdim(D::Minus1)?.sqrt()?.clamp(1e-12, f64::MAX)?)?
        } else {
            pooled
        };
        Ok(out.to_vec2::<f32>()?)
    }
}
