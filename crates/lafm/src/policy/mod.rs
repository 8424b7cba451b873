//! The policy: encoder → latent-action classifier → prior → flow → DiT decoder → loss (paper §2–3).

pub mod act;
pub mod backbone;
pub mod checkpoint;
pub mod config;
pub mod dit;
pub mod encoder;
pub mod flow;
pub mod priors;
pub mod resnet;
pub mod rtc;
pub mod train;

use candle_core::{D, DType, Device, Result, Tensor};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::data::{Batch, DatasetSpec, Observation};
use crate::nn::{Builder, Ctx, Embedding, Init, Linear, Streams, VarStore, cross_entropy, randn, softmax};
pub use checkpoint::{Checkpoint, Loaded, Meta};
pub use config::*;
use dit::Dit;
use encoder::{Encoded, Encoder};
use priors::PriorLibrary;

pub struct Policy {
    pub method: Method,
    pub cfg: ModelConfig,
    pub spec: DatasetSpec,
    pub encoder: Encoder,
    /// Prompt-token state → C logits (lafm, fm_lac).
    pub classifier: Option<Linear>,
    /// Learned priors (lafm).
    pub priors: Option<PriorLibrary>,
    /// Embedding of the predicted code, appended to the decoder memory (fm_lac).
    pub latent_embed: Option<Embedding>,
    pub decoder: Dit,
}

/// The noise a training step draws: zeta ~ N(0, I) [B, H, A], tau [B] and, with
/// `code_train = sample`, one uniform per item for the code draw; each item's from its own stream.
pub struct Noise {
    pub zeta: Tensor,
    pub tau: Tensor,
    pub code_u: Option<Vec<f32>>,
}

impl Noise {
    pub fn draw(streams: &mut Streams, h: usize, a: usize, code_u: bool, device: &Device) -> Result<Self> {
        let zeta = streams.randn(&[h, a], device)?;
        let tau = streams.each(|r| flow::sample_tau(r, 1)[0]);
        let tau = Tensor::from_vec(tau, streams.len(), device)?;
        let code_u = code_u.then(|| streams.each(rand::Rng::random::<f32>));
        Ok(Self { zeta, tau, code_u })
    }
}

/// The denominators of the loss's means, over the step's whole global batch (issue 38): with them
/// the losses of the parts of a global batch (ranks, micro-batches) sum to the global batch's loss.
#[derive(Clone, Copy, Debug)]
pub struct Means {
    /// Items (CE and KL are means over items).
    pub items: f64,
    /// Unpadded (item, step) pairs (the flow loss is a mean over their entries).
    pub valid_steps: f64,
}

impl Means {
    /// The means of `batch` alone (one process, one batch).
    pub fn of(batch: &Batch) -> Result<Self> {
        let items = batch.action_is_pad.dim(0)? as f64;
        let pad = batch.action_is_pad.to_dtype(DType::F32)?.sum_all()?.to_scalar::<f32>()? as f64;
        Ok(Self { items, valid_steps: batch.action_is_pad.elem_count() as f64 - pad })
    }
}

/// The noise of one sampling call: zeta ~ N(0, I) [B, H, A] and, when codes are drawn from the
/// softmax, one uniform per item.
pub struct SampleNoise {
    pub zeta: Tensor,
    pub code_u: Option<Vec<f32>>,
}

/// Loss terms of Eq. 8 for one batch.
pub struct Losses {
    pub total: Tensor,
    pub fm: Tensor,
    pub ce: Option<Tensor>,
    pub kl: Option<Tensor>,
    /// Items whose argmax code equals the label, over [`Means::items`].
    pub accuracy: Option<f32>,
    /// The argmax code per item (lafm, fm_lac).
    pub pred: Option<Vec<u32>>,
}

impl Losses {
    /// The same values without their autograd graph (kept for the metrics line).
    pub fn detach(&self) -> Self {
        let d = |t: &Option<Tensor>| t.as_ref().map(Tensor::detach);
        let (total, fm, ce, kl) = (self.total.detach(), self.fm.detach(), d(&self.ce), d(&self.kl));
        Self { total, fm, ce, kl, accuracy: self.accuracy, pred: self.pred.clone() }
    }
}

/// The encoder's output for one sampling call ([`Policy::condition`]).
pub struct Condition {
    pub enc: Encoded,
    pub logits: Option<Tensor>,
    /// [B] u32: the code that selects the prior (lafm) or conditions the decoder (fm_lac).
    pub code: Option<Tensor>,
    /// Decoder memory [B, M, d] and each block's cross-attention keys and values of it.
    pub memory: Tensor,
    pub kv: Vec<crate::nn::KeysValues>,
}

/// One sampled chunk per item.
pub struct Sampled {
    pub actions: Tensor,
    /// The source sample eps the flow started from.
    pub eps: Tensor,
    /// Argmax code per item (lafm, fm_lac).
    pub code: Option<Vec<u32>>,
    /// Every A^tau along the Euler path, when asked for.
    pub path: Vec<Tensor>,
}

impl Policy {
    /// Builds a freshly initialised policy and registers its parameters in `vs`.
    pub fn new(vs: &mut VarStore, method: Method, cfg: &ModelConfig, spec: &DatasetSpec, seed: u64, device: &Device) -> Result<Self> {
        if method == Method::Act {
            candle_core::bail!("ACT is not a flow policy: build it with policy::act");
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut b = Builder::new(vs, &mut rng, device.clone(), DType::F32);
        let d = cfg.d_model;
        let encoder = Encoder::new(&mut b, cfg, spec)?;
        let classifier =
            method.has_classifier().then(|| Linear::new(&mut b.pp("classifier"), d, cfg.num_codes, Init::Default)).transpose()?;
        let priors = (method == Method::Lafm).then(|| PriorLibrary::new(&mut b.pp("priors"), cfg, spec.action_dim)).transpose()?;
        let latent_embed = (method == Method::FmLac)
            .then(|| b.pp("latent_embed").normal("weight", &[cfg.num_codes, d], 1.0).map(|weight| Embedding { weight }))
            .transpose()?;
        let decoder = Dit::new(&mut b.pp("decoder"), cfg, spec.action_dim)?;
        Ok(Self { method, cfg: cfg.clone(), spec: spec.clone(), encoder, classifier, priors, latent_embed, decoder })
    }

    /// Parameter groups with their own learning-rate multiplier: the prior tables (`priors.*`)
    /// take `train.prior_lr_scale` times the learning rate.
    pub fn lr_groups(&self, train: &crate::train::TrainConfig) -> Vec<(String, f64)> {
        self.priors.iter().map(|_| ("priors.".into(), train.prior_lr_scale)).collect()
    }

    fn logits(&self, enc: &Encoded) -> Result<Option<Tensor>> {
        self.classifier.as_ref().map(|c| c.forward(&enc.prompt()?)).transpose()
    }

    /// The source eps: the argmax code's prior for lafm, zeta itself (N(0, I)) otherwise.
    fn source(&self, code: Option<&Tensor>, zeta: &Tensor) -> Result<Tensor> {
        match (&self.priors, code) {
            (Some(p), Some(k)) => p.sample(k, zeta),
            _ => Ok(zeta.clone()),
        }
    }

    /// Decoder memory: encoder tokens, plus the predicted code's embedding for fm_lac.
    fn memory(&self, enc: &Encoded, code: Option<&Tensor>) -> Result<Tensor> {
        match (&self.latent_embed, code) {
            (Some(e), Some(k)) => Tensor::cat(&[enc.memory.clone(), e.forward(k)?.unsqueeze(1)?], 1),
            _ => Ok(enc.memory.clone()),
        }
    }

    /// L = L_AFM + lambda1 L_CE + lambda2 R_KL (Eq. 8); plain FM has only the first term. The prior
    /// (lafm) or the decoder's code (fm_lac) is the argmax code, the label (`code_train = label`) or
    /// a draw from the softmax (`code_train = sample`, with `noise.code_u`). Each mean divides by
    /// `means` (the global batch's), so the terms are this batch's share of them.
    pub fn loss(&self, batch: &Batch, noise: &Noise, means: &Means, ctx: &mut Ctx) -> Result<Losses> {
        let enc = self.encoder.forward(&batch.obs, ctx)?;
        let logits = self.logits(&enc)?;
        let no_labels = || {
            candle_core::Error::Msg(format!(
                "method {} needs latent-action labels; the dataset has none (run `lafm lam label`)",
                self.method.cli_name()
            ))
        };
        let labels = logits.as_ref().map(|_| batch.latent_action.as_ref().ok_or_else(no_labels)).transpose()?;
        let pred = logits.as_ref().map(|l| l.argmax(D::Minus1)).transpose()?;
        let code = match (self.cfg.code_train, &logits) {
            (CodeTrain::Argmax, _) => pred.clone(),
            (CodeTrain::Label, _) => labels.cloned(),
            (CodeTrain::Sample, Some(l)) => {
                let u = noise.code_u.as_deref().ok_or_else(|| candle_core::Error::Msg("code_train = sample needs Noise::code_u".into()))?;
                Some(self.infer_code(&l.detach(), Some(u))?)
            }
            (CodeTrain::Sample, None) => None,
        };
        let eps = self.source(code.as_ref(), &noise.zeta)?;
        let (x_tau, u) = flow::interpolate(&batch.actions, &eps, &noise.tau)?;
        let v = self.decoder.forward(&x_tau, &noise.tau, &self.memory(&enc, code.as_ref())?, ctx)?;
        // Masked mean over valid (item, step, dim) entries; CE, KL and accuracy are means over items.
        let valid = batch.action_is_pad.affine(-1.0, 1.0)?.unsqueeze(2)?;
        let a = batch.actions.dim(2)? as f64;
        let fm = ((v - u)?.sqr()?.broadcast_mul(&valid)?.sum_all()? / (means.valid_steps * a))?;
        let share = batch.actions.dim(0)? as f64 / means.items;
        let (mut total, mut ce, mut kl, mut accuracy) = (fm.clone(), None, None, None);
        if let (Some(logits), Some(labels), Some(pred)) = (&logits, labels, &pred) {
            let c = (cross_entropy(logits, labels)? * share)?;
            total = (total + (&c * self.cfg.lambda_ce)?)?;
            ce = Some(c);
            let correct = pred.eq(labels)?.to_dtype(DType::F32)?.sum_all()?.to_scalar::<f32>()?;
            accuracy = Some((correct as f64 / means.items) as f32);
            if let Some(p) = self.priors.as_ref().filter(|p| !p.fitted) {
                let probs = match self.cfg.kl_probs {
                    KlProbs::Softmax => softmax(logits)?,
                    KlProbs::Detached => softmax(logits)?.detach(),
                };
                let r = (p.kl(&probs)? * share)?;
                total = (total + (&r * self.cfg.lambda_kl)?)?;
                kl = Some(r);
            }
        }
        let pred = pred.map(|p| p.to_vec1::<u32>()).transpose()?;
        Ok(Losses { total, fm, ce, kl, accuracy, pred })
    }

    /// The noise one training step ([`Policy::loss`]) needs, one item per stream of `streams`.
    pub fn train_noise(&self, streams: &mut Streams, device: &Device) -> Result<Noise> {
        let code_u = self.classifier.is_some() && self.cfg.code_train == CodeTrain::Sample;
        Noise::draw(streams, self.spec.horizon, self.spec.action_dim, code_u, device)
    }

    /// The noise one [`Policy::sample`] call needs for `b` items: zeta ~ N(0, I), then one uniform
    /// per item when the code is drawn from the softmax (`code_infer = sample`).
    pub fn draw_noise(&self, rng: &mut ChaCha8Rng, b: usize, device: &Device) -> Result<SampleNoise> {
        let zeta = randn(rng, &[b, self.spec.horizon, self.spec.action_dim], device)?;
        let code_u = (self.classifier.is_some() && self.cfg.code_infer == CodeInfer::Sample)
            .then(|| (0..b).map(|_| rand::Rng::random::<f32>(rng)).collect());
        Ok(SampleNoise { zeta, code_u })
    }

    /// The code per item: argmax, or inverse-CDF draws from softmax(logits) with `u`.
    fn infer_code(&self, logits: &Tensor, u: Option<&[f32]>) -> Result<Tensor> {
        let Some(u) = u else { return logits.argmax(D::Minus1) };
        let probs = softmax(logits)?.to_dtype(DType::F32)?.to_vec2::<f32>()?;
        let codes: Vec<u32> = probs
            .iter()
            .zip(u)
            .map(|(p, &u)| {
                let mut acc = 0.0;
                p.iter()
                    .position(|&q| {
                        acc += q;
                        u < acc
                    })
                    .unwrap_or(p.len() - 1) as u32
            })
            .collect();
        Tensor::new(codes, logits.device())
    }

    /// The encoder's part of one sampling call (it runs once per chunk): the code (the classifier's
    /// choice, or `fixed` to steer by code, lafm and fm_lac) and the decoder memory with its keys
    /// and values.
    pub fn condition(&self, obs: &Observation, code_u: Option<&[f32]>, fixed: Option<&[u32]>) -> Result<Condition> {
        let enc = self.encoder.forward(obs, &mut Ctx::eval())?;
        let logits = self.logits(&enc)?;
        let code = match (&logits, fixed) {
            (Some(l), Some(k)) => {
                let c = l.dim(1)?;
                if let Some(bad) = k.iter().find(|&&k| k as usize >= c) {
                    candle_core::bail!("code {bad} is out of range: the policy has {c} codes (0..{})", c - 1)
                }
                Some(Tensor::new(k, l.device())?)
            }
            (Some(l), None) => Some(self.infer_code(l, code_u)?),
            (None, _) => None,
        };
        self.condition_with(enc, logits, code)
    }

    /// [`Policy::condition`] with the code replaced (lafm, fm_lac): the code-swap diagnostics.
    pub fn recondition(&self, cond: &Condition, code: &Tensor) -> Result<Condition> {
        self.condition_with(cond.enc.clone(), cond.logits.clone(), Some(code.clone()))
    }

    fn condition_with(&self, enc: Encoded, logits: Option<Tensor>, code: Option<Tensor>) -> Result<Condition> {
        let memory = self.memory(&enc, code.as_ref())?;
        let kv = self.decoder.memory_kv(&memory)?;
        Ok(Condition { enc, logits, code, memory, kv })
    }

    /// The source sample eps of `cond`'s code (lafm) or zeta itself (N(0, I)).
    pub fn source_of(&self, cond: &Condition, zeta: &Tensor) -> Result<Tensor> {
        self.source(cond.code.as_ref(), zeta)
    }

    /// The std of `cond`'s source per entry [B, H, A]: the selected prior's sigma (lafm), None for N(0, I).
    pub fn source_std(&self, cond: &Condition) -> Result<Option<Tensor>> {
        match (&self.priors, &cond.code) {
            (Some(p), Some(k)) => p.std_rows(k),
            _ => Ok(None),
        }
    }

    /// One decoder evaluation v_theta(x, o, tau) (eval mode).
    pub fn velocity(&self, cond: &Condition, x: &Tensor, tau: &Tensor) -> Result<Tensor> {
        self.decoder.forward_kv(x, tau, &cond.kv, &mut Ctx::eval())
    }

    /// Samples one chunk per item: the encoder runs once, then `steps` Euler steps of the decoder.
    pub fn sample(&self, obs: &Observation, noise: &SampleNoise, steps: usize, keep_path: bool) -> Result<Sampled> {
        self.sample_with(obs, noise, steps, keep_path, None)
    }

    /// [`Policy::sample`] with the code fixed per item (`fixed`; lafm, fm_lac) instead of the classifier's.
    pub fn sample_with(
        &self,
        obs: &Observation,
        noise: &SampleNoise,
        steps: usize,
        keep_path: bool,
        fixed: Option<&[u32]>,
    ) -> Result<Sampled> {
        let cond = self.condition(obs, noise.code_u.as_deref(), fixed)?;
        let eps = self.source_of(&cond, &noise.zeta)?;
        let (actions, path) = flow::euler(&eps, steps, keep_path, |x, tau| self.velocity(&cond, x, tau))?;
        let code = cond.code.map(|k| k.to_vec1::<u32>()).transpose()?;
        Ok(Sampled { actions, eps, code, path })
    }
}
