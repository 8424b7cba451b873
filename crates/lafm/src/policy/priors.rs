//! Prior library (paper §2.2, §3.3): K = C Gaussians N(mu_k, diag sigma_k^2) stored as two
//! embedding tables E_mu, E_logsigma, both zero-initialised so every prior starts as N(0, I).
//! With `learn_sigma = false` there is no E_logsigma: sigma_k = 1 and only mu_k is learned.

use candle_core::{Result, Tensor};

use crate::data::Dataset;
use crate::nn::{Builder, Embedding};
use crate::policy::PriorShape;

pub struct PriorLibrary {
    pub mu: Embedding,
    pub log_sigma: Option<Embedding>,
    pub shape: PriorShape,
    pub horizon: usize,
    pub action_dim: usize,
}

impl PriorLibrary {
    pub fn new(b: &mut Builder, codes: usize, shape: PriorShape, learn_sigma: bool, horizon: usize, action_dim: usize) -> Result<Self> {
        let dim = match shape {
            PriorShape::Action => action_dim,
            PriorShape::Chunk => horizon * action_dim,
        };
        let mu = Embedding { weight: b.pp("mu").constant("weight", &[codes, dim], 0.0)? };
        let log_sigma =
            learn_sigma.then(|| b.pp("log_sigma").constant("weight", &[codes, dim], 0.0).map(|weight| Embedding { weight })).transpose()?;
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
        if let Some(ls) = &self.log_sigma { mu + self.rows(ls, k)?.exp()?.mul(zeta)? } else { mu + zeta }
    }

    /// log sigma per code, [C, D] (zeros when sigma is fixed at 1).
    pub fn log_sigma_table(&self) -> Result<Tensor> {
        if let Some(ls) = &self.log_sigma { Ok(ls.weight.clone()) } else { self.mu.weight.zeros_like() }
    }

    /// Closed-form KL(N(mu_k, sigma_k^2) || N(0, I)) per code, [C] (Eq. 7, inner term).
    pub fn kl_per_code(&self) -> Result<Tensor> {
        let mu2 = self.mu.weight.sqr()?;
        let terms = match &self.log_sigma {
            Some(ls) => ((mu2 + (&ls.weight * 2.0)?.exp()?)? - (&ls.weight * 2.0)?)?.affine(1.0, -1.0)?,
            None => mu2,
        };
        terms.sum(1)? * 0.5
    }

    /// R_KL = E_{k ~ softmax(logits)} KL_k, averaged over the batch (Eq. 7).
    pub fn kl(&self, probs: &Tensor) -> Result<Tensor> {
        probs.broadcast_mul(&self.kl_per_code()?.unsqueeze(0)?)?.sum(1)?.mean_all()
    }
}

/// Per-code mean of the valid (unpadded) normalised actions of `data`, [C x D] row-major: per
/// action dimension (`Action`) or per chunk element (`Chunk`); codes without frames stay zero.
pub fn code_means(data: &dyn Dataset, codes: usize, shape: PriorShape, horizon: usize, action_dim: usize) -> anyhow::Result<Vec<f32>> {
    let dim = match shape {
        PriorShape::Action => action_dim,
        PriorShape::Chunk => horizon * action_dim,
    };
    let (mut sum, mut n) = (vec![0f64; codes * dim], vec![0f64; codes * dim]);
    for i in 0..data.len() {
        let t = data.target(i)?;
        let k = t
            .latent_action
            .ok_or_else(|| anyhow::anyhow!("model.prior_init = code_mean needs latent-action labels; sample {i} has none"))?
            as usize;
        anyhow::ensure!(k < codes, "label {k} of sample {i} is not below model.num_codes = {codes}");
        for (j, &x) in t.actions.iter().enumerate() {
            if !t.action_is_pad[j / action_dim] {
                let d = k * dim + if shape == PriorShape::Action { j % action_dim } else { j };
                sum[d] += x as f64;
                n[d] += 1.0;
            }
        }
    }
    Ok(sum.iter().zip(&n).map(|(s, &n)| if n > 0.0 { (s / n) as f32 } else { 0.0 }).collect())
}
