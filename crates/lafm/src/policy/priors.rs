//! Prior library (paper §2.2, §3.3): K = C Gaussians N(mu_k, diag sigma_k^2) stored as two
//! embedding tables E_mu, E_logsigma, both zero-initialised so every prior starts as N(0, I).

use candle_core::{Result, Tensor};

use crate::config::PriorShape;
use crate::nn::{Builder, Embedding};

pub struct PriorLibrary {
    pub mu: Embedding,
    pub log_sigma: Embedding,
    pub shape: PriorShape,
    pub horizon: usize,
    pub action_dim: usize,
}

impl PriorLibrary {
    pub fn new(b: &mut Builder, codes: usize, shape: PriorShape, horizon: usize, action_dim: usize) -> Result<Self> {
        let dim = match shape {
            PriorShape::Action => action_dim,
            PriorShape::Chunk => horizon * action_dim,
        };
        let mu = Embedding { weight: b.pp("mu").constant("weight", &[codes, dim], 0.0)? };
        let log_sigma = Embedding { weight: b.pp("log_sigma").constant("weight", &[codes, dim], 0.0)? };
        Ok(Self { mu, log_sigma, shape, horizon, action_dim })
    }

    /// Per-item [B, H, A] view of a table row (a prior of shape A broadcasts over the H steps).
    fn rows(&self, table: &Embedding, k: &Tensor) -> Result<Tensor> {
        let r = table.forward(k)?;
        let b = r.dim(0)?;
        match self.shape {
            PriorShape::Action => r.unsqueeze(1)?.broadcast_as((b, self.horizon, self.action_dim))?.contiguous(),
            PriorShape::Chunk => r.reshape((b, self.horizon, self.action_dim)),
        }
    }

    /// eps_k = mu_k + sigma_k ⊙ zeta for the selected codes `k` [B] and zeta ~ N(0, I) [B, H, A].
    pub fn sample(&self, k: &Tensor, zeta: &Tensor) -> Result<Tensor> {
        let mu = self.rows(&self.mu, k)?;
        let sigma = self.rows(&self.log_sigma, k)?.exp()?;
        mu + sigma.mul(zeta)?
    }

    /// Closed-form KL(N(mu_k, sigma_k^2) || N(0, I)) per code, [C] (Eq. 7, inner term).
    pub fn kl_per_code(&self) -> Result<Tensor> {
        let mu = &self.mu.weight;
        let ls = &self.log_sigma.weight;
        let terms = ((mu.sqr()? + (ls * 2.0)?.exp()?)? - (ls * 2.0)?)?.affine(1.0, -1.0)?;
        terms.sum(1)? * 0.5
    }

    /// R_KL = E_{k ~ softmax(logits)} KL_k, averaged over the batch (Eq. 7).
    pub fn kl(&self, probs: &Tensor) -> Result<Tensor> {
        probs.broadcast_mul(&self.kl_per_code()?.unsqueeze(0)?)?.sum(1)?.mean_all()
    }
}
