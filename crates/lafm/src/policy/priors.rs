//! Prior library (paper §2.2, §3.3): K = C Gaussians N(mu_k, diag sigma_k^2) stored as two
//! embedding tables E_mu, E_logsigma, both zero-initialised so every prior starts as N(0, I).
//! With `learn_sigma = false` there is no E_logsigma: sigma_k = 1 and only mu_k is learned.
//! Beyond the paper: `prior_fit = moments` holds both tables as buffers set from the per-code
//! moments of the training actions ([`code_moments`]); `sigma_floor` keeps a learned sigma_k above a
//! buffer `sigma_floor` = f x the code's action std.

use candle_core::{Result, Tensor};

use crate::data::Dataset;
use crate::nn::{Builder, Embedding, relu};
use crate::policy::{ModelConfig, PriorFit, PriorShape};

pub struct PriorLibrary {
    pub mu: Embedding,
    pub log_sigma: Option<Embedding>,
    /// [C, D] lower bound on sigma (`model.sigma_floor`).
    pub floor: Option<Tensor>,
    /// The tables are buffers (`prior_fit = moments`): used without a gradient.
    pub fitted: bool,
    pub shape: PriorShape,
    pub horizon: usize,
    pub action_dim: usize,
}

impl PriorLibrary {
    pub fn new(b: &mut Builder, cfg: &ModelConfig, action_dim: usize) -> Result<Self> {
        let (codes, shape, horizon) = (cfg.num_codes, cfg.prior_shape, cfg.horizon);
        let dim = match shape {
            PriorShape::Action => action_dim,
            PriorShape::Chunk => horizon * action_dim,
        };
        let fitted = cfg.prior_fit == PriorFit::Moments;
        let table = |b: &mut Builder, name: &str| -> Result<Embedding> {
            let mut b = b.pp(name);
            let weight = if fitted {
                b.buffer_constant("weight", &[codes, dim], 0.0)?.as_tensor().clone()
            } else {
                b.constant("weight", &[codes, dim], 0.0)?
            };
            Ok(Embedding { weight })
        };
        let mu = table(b, "mu")?;
        let log_sigma = (cfg.learn_sigma || fitted).then(|| table(b, "log_sigma")).transpose()?;
        let floor =
            cfg.sigma_floor.map(|_| b.buffer_constant("sigma_floor", &[codes, dim], 0.0).map(|v| v.as_tensor().clone())).transpose()?;
        Ok(Self { mu, log_sigma, floor, fitted, shape, horizon, action_dim })
    }

    /// A table as the graph sees it: detached when it is a fitted buffer.
    fn table(&self, t: &Tensor) -> Tensor {
        if self.fitted { t.detach() } else { t.clone() }
    }

    /// Per-item [B, H, A] view of the rows `k` of a [C, D] table (a prior of shape A broadcasts over the H steps).
    fn rows(&self, table: &Tensor, k: &Tensor) -> Result<Tensor> {
        let r = table.index_select(k, 0)?;
        let b = r.dim(0)?;
        match self.shape {
            PriorShape::Action => r.unsqueeze(1)?.broadcast_as((b, self.horizon, self.action_dim))?.contiguous(),
            PriorShape::Chunk => r.reshape((b, self.horizon, self.action_dim)),
        }
    }

    /// sigma per code, [C, D]: exp(log sigma), raised to the floor where one is set (floor +
    /// relu(exp(log sigma) - floor): no gradient into log sigma below it); None when sigma is 1.
    pub fn sigma(&self) -> Result<Option<Tensor>> {
        let Some(ls) = &self.log_sigma else { return Ok(None) };
        let s = self.table(&ls.weight).exp()?;
        Ok(Some(match &self.floor {
            Some(f) => (f + relu(&(s - f)?)?)?,
            None => s,
        }))
    }

    /// eps_k = mu_k + sigma_k ⊙ zeta for the selected codes `k` [B] and zeta ~ N(0, I) [B, H, A].
    pub fn sample(&self, k: &Tensor, zeta: &Tensor) -> Result<Tensor> {
        let mu = self.rows(&self.table(&self.mu.weight), k)?;
        match (&self.log_sigma, &self.floor) {
            (None, _) => mu + zeta,
            (Some(ls), None) => mu + self.rows(&self.table(&ls.weight), k)?.exp()?.mul(zeta)?,
            (Some(_), Some(_)) => mu + self.rows(&self.sigma()?.expect("log sigma is set"), k)?.mul(zeta)?,
        }
    }

    /// sigma of the selected codes `k` [B] as [B, H, A] (detached; None when sigma is fixed at 1).
    pub fn std_rows(&self, k: &Tensor) -> Result<Option<Tensor>> {
        if self.log_sigma.is_none() {
            return Ok(None);
        }
        Ok(Some(self.rows(&self.log_sigma_table()?.exp()?, k)?))
    }

    /// log sigma per code, [C, D] (zeros when sigma is fixed at 1), detached.
    pub fn log_sigma_table(&self) -> Result<Tensor> {
        match (&self.log_sigma, &self.floor) {
            (None, _) => self.mu.weight.zeros_like(),
            (Some(ls), None) => Ok(ls.weight.detach()),
            (Some(_), Some(_)) => self.sigma()?.expect("log sigma is set").detach().log(),
        }
    }

    /// Closed-form KL(N(mu_k, sigma_k^2) || N(0, I)) per code, [C] (Eq. 7, inner term).
    pub fn kl_per_code(&self) -> Result<Tensor> {
        let mu2 = self.table(&self.mu.weight).sqr()?;
        let log_sigma = match (&self.log_sigma, &self.floor) {
            (None, _) => None,
            (Some(ls), None) => Some(self.table(&ls.weight)),
            (Some(_), Some(_)) => Some(self.sigma()?.expect("log sigma is set").log()?),
        };
        let terms = match log_sigma {
            Some(ls) => ((mu2 + (&ls * 2.0)?.exp()?)? - (&ls * 2.0)?)?.affine(1.0, -1.0)?,
            None => mu2,
        };
        terms.sum(1)? * 0.5
    }

    /// R_KL = E_{k ~ probs} KL_k, averaged over the batch (Eq. 7).
    pub fn kl(&self, probs: &Tensor) -> Result<Tensor> {
        probs.broadcast_mul(&self.kl_per_code()?.unsqueeze(0)?)?.sum(1)?.mean_all()
    }
}

/// `prior_fit = moments`: the smallest sigma a fitted prior gets (a dimension constant within a
/// code would otherwise make a point source).
pub const MOMENTS_MIN_STD: f32 = 1e-2;

/// Per-code moments of the valid (unpadded) normalised training actions, [C x D] row-major each:
/// per action dimension (`Action`) or per chunk element (`Chunk`).
pub struct CodeMoments {
    pub dim: usize,
    pub mean: Vec<f32>,
    pub std: Vec<f32>,
    /// Valid action entries per (code, dimension).
    pub count: Vec<u64>,
}

impl CodeMoments {
    /// Code k's statistics were estimated from at least one entry.
    pub fn seen(&self, k: usize) -> bool {
        self.count[k * self.dim] > 0
    }
}

/// The per-code mean and (population) std of `data`'s normalised actions, one pass over its
/// targets; `what` names the setting that needs them in the error for an unlabelled sample.
pub fn code_moments(data: &dyn Dataset, codes: usize, shape: PriorShape, what: &str) -> anyhow::Result<CodeMoments> {
    let (horizon, action_dim) = (data.spec().horizon, data.spec().action_dim);
    let dim = match shape {
        PriorShape::Action => action_dim,
        PriorShape::Chunk => horizon * action_dim,
    };
    let (mut sum, mut sq, mut n) = (vec![0f64; codes * dim], vec![0f64; codes * dim], vec![0u64; codes * dim]);
    for i in 0..data.len() {
        let t = data.target(i)?;
        let k = t
            .latent_action
            .ok_or_else(|| anyhow::anyhow!("{what} needs latent-action labels (run `lafm lam label`); sample {i} has none"))?
            as usize;
        anyhow::ensure!(k < codes, "label {k} of sample {i} is not below model.num_codes = {codes}");
        for (j, &x) in t.actions.iter().enumerate() {
            if !t.action_is_pad[j / action_dim] {
                let d = k * dim + if shape == PriorShape::Action { j % action_dim } else { j };
                sum[d] += x as f64;
                sq[d] += (x as f64) * (x as f64);
                n[d] += 1;
            }
        }
    }
    let mean: Vec<f64> = sum.iter().zip(&n).map(|(s, &n)| if n > 0 { s / n as f64 } else { 0.0 }).collect();
    let std =
        sq.iter().zip(&n).zip(&mean).map(|((q, &n), m)| if n > 0 { (q / n as f64 - m * m).max(0.0).sqrt() as f32 } else { 0.0 }).collect();
    Ok(CodeMoments { dim, mean: mean.iter().map(|&m| m as f32).collect(), std, count: n })
}
