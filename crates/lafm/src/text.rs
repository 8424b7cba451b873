//! Frozen text encoders (paper App. C): task strings become one cached embedding each, so the
//! policy never runs a text model per step. `hash` is parameter-free; `bert` runs a pretrained
//! BERT-family model ([`bert`]: BERT, or ModernBERT ([`modernbert`]) when the folder's
//! `config.json` says `model_type: "modernbert"`) once per new task string, through an on-disk cache.

pub mod bert;
pub mod modernbert;
mod weights;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Context;
use candle_core::{Device, Tensor};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// Sentence pooling of a BERT's last hidden states.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Pooling {
    /// Mean over non-padding tokens.
    Mean,
    /// The `[CLS]` token.
    Cls,
}

/// Which frozen text encoder turns task strings into vectors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TextKind {
    /// A parameter-free bag-of-words embedding: each lower-cased word maps to a fixed Gaussian
    /// vector seeded by its FNV-1a hash; the sum is L2-normalised.
    Hash,
    /// The model folder at `path` (e.g. all-MiniLM-L6-v2, or a ModernBERT folder such as
    /// answerdotai/ModernBERT-base: its `config.json` `model_type` picks the network).
    Bert,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TextConfig {
    pub kind: TextKind,
    /// Embedding width; for `bert` it must equal the model's `hidden_size`.
    pub dim: usize,
    /// bert: Hugging Face folder (config.json, tokenizer.json, model.safetensors | pytorch_model.bin).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path: Option<PathBuf>,
    /// bert: default from the folder's sentence-transformers config, else mean.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pooling: Option<Pooling>,
    /// bert: L2-normalise; default: whether the folder's `modules.json` has a Normalize module.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normalize: Option<bool>,
    /// Embedding cache file; training defaults to `<run>/text_cache.json`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cache: Option<PathBuf>,
}

/// A frozen sentence encoder.
pub trait TextEncoder {
    fn dim(&self) -> usize;
    /// Names the model, its files and settings: the cache key next to the task string.
    fn identity(&self) -> String;
    fn embed(&self, texts: &[String]) -> anyhow::Result<Vec<Vec<f32>>>;
}

pub struct HashText {
    dim: usize,
}

pub(crate) fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

impl HashText {
    fn embed_one(&self, text: &str) -> Vec<f32> {
        let mut v = vec![0f32; self.dim];
        for word in text.split(|c: char| !c.is_alphanumeric()).filter(|w| !w.is_empty()) {
            let mut rng = ChaCha8Rng::seed_from_u64(fnv1a(word.to_lowercase().as_bytes()));
            for x in v.iter_mut() {
                *x += rng.sample::<f32, _>(StandardNormal);
            }
        }
        let norm = v.iter().map(|x| x * x).sum::<f32>().sqrt().max(1e-12);
        v.iter().map(|x| x / norm).collect()
    }
}

impl TextEncoder for HashText {
    fn dim(&self) -> usize {
        self.dim
    }

    fn identity(&self) -> String {
        format!("hash:{}", self.dim)
    }

    fn embed(&self, texts: &[String]) -> anyhow::Result<Vec<Vec<f32>>> {
        Ok(texts.iter().map(|t| self.embed_one(t)).collect())
    }
}

pub fn build(cfg: &TextConfig) -> anyhow::Result<Box<dyn TextEncoder>> {
    anyhow::ensure!(cfg.dim > 0, "model.text.dim must be > 0");
    match cfg.kind {
        TextKind::Hash => Ok(Box::new(HashText { dim: cfg.dim })),
        TextKind::Bert => {
            let path = cfg.path.as_ref().context("model.text.kind = \"bert\" needs model.text.path (a Hugging Face model folder)")?;
            let enc = bert::BertText::load(path, cfg.pooling, cfg.normalize)?;
            anyhow::ensure!(
                enc.dim() == cfg.dim,
                "model.text.dim ({}) does not match hidden_size {} in {}",
                cfg.dim,
                enc.dim(),
                path.join("config.json").display()
            );
            Ok(Box::new(enc))
        }
    }
}

/// `text_cache.json`: model identity → task string → embedding.
#[derive(Default, Serialize, Deserialize)]
struct Cache {
    models: BTreeMap<String, BTreeMap<String, Vec<f32>>>,
}

/// The embedding table [tasks, dim] for `tasks`. With `cache`, embeddings already there for this
/// encoder's identity are reused and only new task strings are embedded (and added to the file).
pub fn embed_tasks(enc: &dyn TextEncoder, tasks: &[String], cache: Option<&Path>, device: &Device) -> anyhow::Result<Tensor> {
    let id = enc.identity();
    let mut file = match cache {
        Some(p) if p.is_file() => {
            let text = std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            serde_json::from_str::<Cache>(&text)
                .with_context(|| format!("{}: not a lafm text cache (delete it to rebuild)", p.display()))?
        }
        _ => Cache::default(),
    };
    let known = file.models.entry(id.clone()).or_default();
    let mut new: Vec<String> = tasks.iter().filter(|t| !known.contains_key(*t)).cloned().collect();
    new.sort();
    new.dedup();
    if !new.is_empty() {
        for (t, e) in new.iter().zip(enc.embed(&new)?) {
            known.insert(t.clone(), e);
        }
    }
    let mut flat = Vec::with_capacity(tasks.len() * enc.dim());
    for t in tasks {
        let e = &known[t];
        anyhow::ensure!(e.len() == enc.dim(), "text cache: '{t}' has {} values, the encoder gives {}", e.len(), enc.dim());
        flat.extend_from_slice(e);
    }
    if let (Some(p), false) = (cache, new.is_empty()) {
        let tmp = p.with_extension("json.tmp");
        std::fs::write(&tmp, serde_json::to_string(&file)?).with_context(|| format!("writing {}", tmp.display()))?;
        std::fs::rename(&tmp, p).with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(Tensor::from_vec(flat, (tasks.len(), enc.dim()), device)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_text_is_deterministic_and_distinguishes_tasks() {
        let e = HashText { dim: 32 };
        let a = e.embed_one("Pick up the red block");
        assert_eq!(a, e.embed_one("pick up the red block"));
        let b = e.embed_one("open the drawer");
        let cos: f32 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!(cos < 0.9, "different tasks look identical: cos {cos}");
        assert!((a.iter().map(|x| x * x).sum::<f32>() - 1.0).abs() < 1e-5);
    }

    /// Counts calls, so the test sees which strings reach the encoder.
    struct Counting(HashText, std::cell::RefCell<Vec<String>>);

    impl TextEncoder for Counting {
        fn dim(&self) -> usize {
            self.0.dim
        }
        fn identity(&self) -> String {
            self.0.identity()
        }
        fn embed(&self, texts: &[String]) -> anyhow::Result<Vec<Vec<f32>>> {
            self.1.borrow_mut().extend(texts.iter().cloned());
            self.0.embed(texts)
        }
    }

    #[test]
    fn cache_embeds_each_task_once_and_is_keyed_by_model() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("text_cache.json");
        let enc = Counting(HashText { dim: 8 }, Default::default());
        let tasks: Vec<String> = ["open the drawer", "pick the cup", "open the drawer"].map(String::from).to_vec();
        let a = embed_tasks(&enc, &tasks, Some(&path), &Device::Cpu).unwrap();
        assert_eq!(enc.1.borrow().len(), 2, "duplicates embedded once");
        let b = embed_tasks(&enc, &tasks, Some(&path), &Device::Cpu).unwrap();
        assert_eq!(enc.1.borrow().len(), 2, "second call served from the cache file");
        assert_eq!(a.to_vec2::<f32>().unwrap(), b.to_vec2::<f32>().unwrap());
        let other = Counting(HashText { dim: 4 }, Default::default());
        embed_tasks(&other, &tasks[..1], Some(&path), &Device::Cpu).unwrap();
        assert_eq!(other.1.borrow().len(), 1, "another model identity misses the cache");
        std::fs::write(&path, "{").unwrap();
        let e = embed_tasks(&enc, &tasks, Some(&path), &Device::Cpu).unwrap_err();
        assert!(format!("{e:#}").contains("not a lafm text cache"), "{e:#}");
    }
}
