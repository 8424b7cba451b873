//! NSVQ, noise-substitution vector quantisation (Vali & Bäckström 2022; SPEC §3): the nearest code
//! k* = argmin_k ‖x − e_k‖²; in training x̂ = x + (‖x − e_k*‖ / ‖v‖)·v, v ~ N(0, I), so the codebook
//! learns through the residual norm without a straight-through estimator or commitment loss; at
//! inference x̂ = e_k*. Codes unused for a while are revived as perturbed copies of live codes.

use candle_core::{D, Result, Tensor, Var};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::nn::{Builder, Ctx};

pub struct Nsvq {
    /// `codebook` [C, D].
    pub codebook: Tensor,
    /// Buffer `usage` [C]: in how many batches since the last dead-code check each code was picked.
    pub usage: Var,
    pub num_codes: usize,
    pub dim: usize,
}

impl Nsvq {
    pub fn new(b: &mut Builder, num_codes: usize, dim: usize) -> Result<Self> {
        let codebook = b.normal("codebook", &[num_codes, dim], 1.0 / (dim as f64).sqrt())?;
        let usage = b.buffer_constant("usage", &[num_codes], 0.0)?;
        Ok(Self { codebook, usage, num_codes, dim })
    }

    /// Nearest code of each row of `x` [B, D] (no gradient).
    pub fn nearest(&self, x: &Tensor) -> Result<Vec<u32>> {
        let x = x.detach();
        let e = self.codebook.detach();
        let dist = x.sqr()?.sum_keepdim(1)?.broadcast_sub(&(x.matmul(&e.t()?)? * 2.0)?)?.broadcast_add(&e.sqr()?.sum(1)?.unsqueeze(0)?)?;
        dist.argmin(D::Minus1)?.to_vec1::<u32>()
    }

    /// (x̂, k*): noise substitution in training, the code itself otherwise.
    pub fn forward(&self, x: &Tensor, ctx: &mut Ctx) -> Result<(Tensor, Vec<u32>)> {
        let idx = self.nearest(x)?;
        let ids = Tensor::new(idx.as_slice(), x.device())?;
        let e = self.codebook.index_select(&ids, 0)?;
        if !ctx.train {
            return Ok((e, idx));
        }
        // +eps keeps the norm's gradient finite when x sits exactly on a code.
        let residual = (x - &e)?.sqr()?.sum_keepdim(1)?.affine(1.0, 1e-12)?.sqrt()?;
        let v = ctx.noise()?.randn(&x.dims()[1..], x.device())?.to_dtype(x.dtype())?;
        let v_norm = v.sqr()?.sum_keepdim(1)?.sqrt()?;
        let x_hat = (x + v.broadcast_mul(&residual.broadcast_div(&v_norm)?)?)?;
        Ok((x_hat, idx))
    }

    /// Counts one batch in which the codes `idx` were picked.
    pub fn record(&self, idx: &[u32]) -> Result<()> {
        let mut usage = self.usage.as_tensor().to_vec1::<f32>()?;
        let mut seen = vec![false; self.num_codes];
        for &k in idx {
            seen[k as usize] = true;
        }
        for (u, s) in usage.iter_mut().zip(seen) {
            *u += s as u8 as f32;
        }
        self.usage.set(&Tensor::from_vec(usage, self.num_codes, self.usage.device())?)
    }

    /// Replaces every code picked in fewer than `threshold * batches` of the last `batches`
    /// batches by a live code (drawn in proportion to its use) plus Gaussian noise of `noise`
    /// times that code's RMS; resets the counters. Returns the revived code indices.
    pub fn replace_dead(&self, codebook: &Var, batches: usize, threshold: f64, noise: f64, rng: &mut ChaCha8Rng) -> Result<Vec<usize>> {
        let usage = self.usage.as_tensor().to_vec1::<f32>()?;
        let min = threshold * batches as f64;
        let dead: Vec<usize> = (0..self.num_codes).filter(|&k| (usage[k] as f64) < min).collect();
        let live_total: f64 = (0..self.num_codes).filter(|k| !dead.contains(k)).map(|k| usage[k] as f64).sum();
        self.usage.set(&self.usage.as_tensor().zeros_like()?)?;
        if dead.is_empty() || live_total <= 0.0 {
            return Ok(Vec::new());
        }
        let mut rows = codebook.as_tensor().to_vec2::<f32>()?;
        for &k in &dead {
            let mut pick = rng.random::<f64>() * live_total;
            let mut src = 0;
            for j in (0..self.num_codes).filter(|j| !dead.contains(j)) {
                src = j;
                pick -= usage[j] as f64;
                if pick < 0.0 {
                    break;
                }
            }
            let rms = (rows[src].iter().map(|v| v * v).sum::<f32>() / self.dim as f32).sqrt();
            rows[k] = rows[src].iter().map(|v| v + noise as f32 * rms * rng.sample::<f32, _>(StandardNormal)).collect();
        }
        let flat: Vec<f32> = rows.into_iter().flatten().collect();
        codebook.set(&Tensor::from_vec(flat, (self.num_codes, self.dim), codebook.device())?.to_dtype(codebook.dtype())?)?;
        Ok(dead)
    }
}

/// Fraction of codes used and perplexity exp(H) of the code histogram `counts`.
pub fn usage_stats(counts: &[usize]) -> (f64, f64) {
    let total: usize = counts.iter().sum();
    if total == 0 {
        return (0.0, 0.0);
    }
    let used = counts.iter().filter(|&&c| c > 0).count() as f64 / counts.len() as f64;
    let h: f64 = counts
        .iter()
        .filter(|&&c| c > 0)
        .map(|&c| {
            let p = c as f64 / total as f64;
            -p * p.ln()
        })
        .sum();
    (used, h.exp())
}
