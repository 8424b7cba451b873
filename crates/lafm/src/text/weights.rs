//! Named tensors of a Hugging Face checkpoint for the frozen text encoders (BERT, ModernBERT).

use std::collections::HashMap;
use std::path::Path;

use candle_core::{DType, Device, Tensor};

use crate::nn::{LayerNorm, Linear};

/// Looks tensors up by name (with or without `prefix`: `bert.`, `model.`), collecting every problem.
pub(super) struct Weights {
    map: HashMap<String, Tensor>,
    prefix: &'static str,
    problems: Vec<String>,
}

impl Weights {
    pub(super) fn new(map: HashMap<String, Tensor>, prefix: &'static str) -> Self {
        Self { map, prefix, problems: Vec::new() }
    }

    /// Fails with every problem met, naming the weights `file` and the `config` it was read against.
    pub(super) fn finish(&self, file: &Path, config: &Path) -> anyhow::Result<()> {
        if !self.problems.is_empty() {
            anyhow::bail!("{}: does not match {}: {}", file.display(), config.display(), self.problems.join("; "));
        }
        Ok(())
    }

    pub(super) fn get(&mut self, name: &str, shape: &[usize]) -> Tensor {
        let found = self.map.get(name).or_else(|| self.map.get(&format!("{}{name}", self.prefix)));
        match found {
            Some(t) if t.dims() == shape => return t.to_dtype(DType::F32).unwrap_or_else(|_| t.clone()),
            Some(t) => self.problems.push(format!("{name}: shape {:?} in file, config expects {shape:?}", t.dims())),
            None => self.problems.push(format!("missing key {name}")),
        }
        Tensor::zeros(shape, DType::F32, &Device::Cpu).expect("zeros")
    }

    pub(super) fn linear(&mut self, name: &str, inp: usize, out: usize, bias: bool) -> Linear {
        let weight = self.get(&format!("{name}.weight"), &[out, inp]);
        Linear::from_parts(weight, bias.then(|| self.get(&format!("{name}.bias"), &[out])))
    }

    pub(super) fn norm(&mut self, name: &str, dim: usize, eps: f64, bias: bool) -> LayerNorm {
        let weight = Some(self.get(&format!("{name}.weight"), &[dim]));
        LayerNorm { weight, bias: bias.then(|| self.get(&format!("{name}.bias"), &[dim])), eps }
    }
}
