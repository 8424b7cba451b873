//! Frozen text encoders (paper App. C): task strings become one cached embedding each, so the
//! policy never runs a text model per step. Pretrained BERT/ModernBERT plug in here (issue 6).

use candle_core::{Device, Tensor};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// Which frozen text encoder turns task strings into vectors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TextConfig {
    /// `hash`: a parameter-free bag-of-words embedding (each lower-cased word maps to a fixed
    /// Gaussian vector seeded by its FNV-1a hash; the sum is L2-normalised).
    pub kind: String,
    pub dim: usize,
}

/// A frozen sentence encoder.
pub trait TextEncoder {
    fn dim(&self) -> usize;
    fn embed(&self, text: &str) -> Vec<f32>;
}

pub struct HashText {
    dim: usize,
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

impl TextEncoder for HashText {
    fn dim(&self) -> usize {
        self.dim
    }

    fn embed(&self, text: &str) -> Vec<f32> {
        let mut v = vec![0f32; self.dim];
        for word in text.split(|c: char| !c.is_alphanumeric()).filter(|w| !w.is_empty()) {
            let mut rng = ChaCha8Rng::seed_from_u64(fnv1a(word.to_lowercase().as_bytes()));
            for x in v.iter_mut() {
                let z: f32 = StandardNormal.sample(&mut rng);
                *x += z;
            }
        }
        let norm = v.iter().map(|x| x * x).sum::<f32>().sqrt().max(1e-12);
        v.iter().map(|x| x / norm).collect()
    }
}

pub fn build(cfg: &TextConfig) -> anyhow::Result<Box<dyn TextEncoder>> {
    anyhow::ensure!(cfg.dim > 0, "model.text.dim must be > 0");
    match cfg.kind.as_str() {
        "hash" => Ok(Box::new(HashText { dim: cfg.dim })),
        other => anyhow::bail!("model.text.kind '{other}' is not available (known: hash)"),
    }
}

/// The embedding table [tasks, dim] for `tasks`, computed once per run.
pub fn embed_tasks(enc: &dyn TextEncoder, tasks: &[String], device: &Device) -> candle_core::Result<Tensor> {
    let flat: Vec<f32> = tasks.iter().flat_map(|t| enc.embed(t)).collect();
    Tensor::from_vec(flat, (tasks.len(), enc.dim()), device)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_text_is_deterministic_and_distinguishes_tasks() {
        let e = HashText { dim: 32 };
        let a = e.embed("Pick up the red block");
        assert_eq!(a, e.embed("pick up the red block"));
        let b = e.embed("open the drawer");
        let cos: f32 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!(cos < 0.9, "different tasks look identical: cos {cos}");
        assert!((a.iter().map(|x| x * x).sum::<f32>() - 1.0).abs() < 1e-5);
    }
}
