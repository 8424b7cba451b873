//! DiT decoder (paper §3.3; Peebles & Xie): H action tokens + positional embedding; tau enters via
//! adaLN-Zero; each block is self-attention, cross-attention to the encoder memory, MLP.
//! Parameter names follow the DiT reference (`t_embedder.mlp.0`, `adaLN_modulation.1`, `final_layer`).

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use candle_core::{D, Result, Tensor};

use crate::nn::{Builder, Ctx, Init, KeysValues, LayerNorm, Linear, Mask, Mlp, MultiheadAttention, timestep_embedding};
use crate::policy::ModelConfig;

/// tau in [0, 1] is scaled to DiT's timestep range before the sinusoidal features.
const TAU_SCALE: f64 = 1000.0;
const MAX_PERIOD: f64 = 10000.0;

pub struct DitBlock {
    pub attn: MultiheadAttention,
    pub cross_attn: MultiheadAttention,
    pub mlp: Mlp,
    /// SiLU → Linear(d, 9d), zero-initialised: shift/scale/gate for the three sub-layers.
    pub ada: Linear,
    pub norm: LayerNorm,
    pub dropout: f64,
}

impl DitBlock {
    fn new(b: &mut Builder, cfg: &ModelConfig) -> Result<Self> {
        let d = cfg.d_model;
        Ok(Self {
            attn: MultiheadAttention::new(&mut b.pp("attn"), d, cfg.heads, cfg.dropout)?,
            cross_attn: MultiheadAttention::new(&mut b.pp("cross_attn"), d, cfg.heads, cfg.dropout)?,
            mlp: Mlp::new(&mut b.pp("mlp"), ["fc1", "fc2"], d, cfg.ff_dim, cfg.dropout)?,
            ada: Linear::new(&mut b.pp("adaLN_modulation.1"), d, 9 * d, Init::Zero)?,
            norm: LayerNorm::plain(1e-6),
            dropout: cfg.dropout,
        })
    }

    /// shift / scale / gate of the three sub-layers from the conditioning c [B, d].
    fn modulation(&self, c_silu: &Tensor) -> Result<Vec<Tensor>> {
        self.ada.forward(c_silu)?.chunk(9, D::Minus1)
    }

    fn forward(&self, x: &Tensor, m: &[Tensor], memory: &KeysValues, ctx: &mut Ctx) -> Result<Tensor> {
        let gate = |g: &Tensor, y: Tensor| y.broadcast_mul(&g.unsqueeze(1)?);
        let h = self.attn.self_attn(&self.norm.modulated(x, &m[0], &m[1])?, Mask::None, ctx)?;
        let x = (x + gate(&m[2], crate::nn::dropout(&h, self.dropout, ctx)?)?)?;
        let h = self.cross_attn.cross_attn_kv(&self.norm.modulated(&x, &m[3], &m[4])?, memory, ctx)?;
        let x = (&x + gate(&m[5], crate::nn::dropout(&h, self.dropout, ctx)?)?)?;
        let h = self.mlp.forward(&self.norm.modulated(&x, &m[6], &m[7])?, ctx)?;
        &x + gate(&m[8], crate::nn::dropout(&h, self.dropout, ctx)?)?
    }
}

pub struct Dit {
    pub action_in: Linear,
    pub pos_embed: Tensor,
    pub t_mlp: [Linear; 2],
    pub time_embed_dim: usize,
    pub blocks: Vec<DitBlock>,
    pub final_ada: Linear,
    pub final_norm: LayerNorm,
    pub final_linear: Linear,
    /// An inference model's adaLN modulation rows per tau (they depend on tau alone, and the Euler
    /// grid repeats): one [1, 9d] chunk list per block and the final layer's, keyed by tau's bits.
    ada_cache: Mutex<HashMap<u32, Arc<Modulation>>>,
}

/// Every block's nine [1, d] adaLN chunks and the final layer's two, at one tau.
struct Modulation {
    blocks: Vec<Vec<Tensor>>,
    last: Vec<Tensor>,
}

impl Dit {
    pub fn new(b: &mut Builder, cfg: &ModelConfig, action_dim: usize) -> Result<Self> {
        let d = cfg.d_model;
        let action_in = Linear::new(&mut b.pp("action_in"), action_dim, d, Init::Default)?;
        let pos_embed = b.normal("pos_embed", &[1, cfg.horizon, d], 0.02)?;
        let t_mlp = [
            Linear::new(&mut b.pp("t_embedder.mlp.0"), cfg.time_embed_dim, d, Init::Default)?,
            Linear::new(&mut b.pp("t_embedder.mlp.2"), d, d, Init::Default)?,
        ];
        let blocks = (0..cfg.dec_layers).map(|i| DitBlock::new(&mut b.pp(format!("blocks.{i}")), cfg)).collect::<Result<Vec<_>>>()?;
        let mut fb = b.pp("final_layer");
        let final_ada = Linear::new(&mut fb.pp("adaLN_modulation.1"), d, 2 * d, Init::Zero)?;
        let final_linear = Linear::new(&mut fb.pp("linear"), d, action_dim, Init::Zero)?;
        Ok(Self {
            action_in,
            pos_embed,
            t_mlp,
            time_embed_dim: cfg.time_embed_dim,
            blocks,
            final_ada,
            final_norm: LayerNorm::plain(1e-6),
            final_linear,
            ada_cache: Mutex::default(),
        })
    }

    /// The conditioning of tau [B] (sinusoidal features → MLP), through SiLU.
    fn conditioning(&self, tau: &Tensor) -> Result<Tensor> {
        let t = timestep_embedding(&(tau * TAU_SCALE)?, self.time_embed_dim, MAX_PERIOD)?;
        self.t_mlp[1].forward(&self.t_mlp[0].forward(&t)?.silu()?)?.silu()
    }

    /// The adaLN chunks for `tau` [B]: from the cache when the model is frozen and every item
    /// shares one tau (the sampler's Euler steps), else computed (training: per-item tau).
    fn modulation(&self, tau: &Tensor) -> Result<Arc<Modulation>> {
        let compute = |tau: &Tensor| -> Result<Modulation> {
            let c = self.conditioning(tau)?;
            let blocks = self.blocks.iter().map(|b| b.modulation(&c)).collect::<Result<Vec<_>>>()?;
            Ok(Modulation { blocks, last: self.final_ada.forward(&c)?.chunk(2, D::Minus1)? })
        };
        let b = tau.dim(0)?;
        let frozen = !self.final_ada.weight.is_variable() && tau.device().is_cpu();
        let values = if frozen && b > 0 { tau.to_dtype(candle_core::DType::F32)?.to_vec1::<f32>()? } else { Vec::new() };
        if values.is_empty() || values.iter().any(|&v| v.to_bits() != values[0].to_bits()) {
            return Ok(Arc::new(compute(tau)?));
        }
        let key = values[0].to_bits();
        let cached = self.ada_cache.lock().expect("ada cache lock").get(&key).cloned();
        let one = match cached {
            Some(m) => m,
            None => {
                let m = Arc::new(compute(&tau.narrow(0, 0, 1)?)?);
                self.ada_cache.lock().expect("ada cache lock").insert(key, m.clone());
                m
            }
        };
        if b == 1 {
            return Ok(one);
        }
        let expand = |v: &[Tensor]| v.iter().map(|t| t.broadcast_as((b, t.dim(1)?))?.contiguous()).collect::<Result<Vec<_>>>();
        let blocks = one.blocks.iter().map(|v| expand(v)).collect::<Result<Vec<_>>>()?;
        Ok(Arc::new(Modulation { blocks, last: expand(&one.last)? }))
    }

    /// Velocity v_theta(A^tau, o, tau): x [B, H, A], tau [B], memory [B, M, d] → [B, H, A].
    pub fn forward(&self, x: &Tensor, tau: &Tensor, memory: &Tensor, ctx: &mut Ctx) -> Result<Tensor> {
        self.forward_kv(x, tau, &self.memory_kv(memory)?, ctx)
    }

    /// Each block's cross-attention keys and values of the memory: sampling computes them once per
    /// chunk, not once per Euler step (they do not depend on tau).
    pub fn memory_kv(&self, memory: &Tensor) -> Result<Vec<KeysValues>> {
        self.blocks.iter().map(|b| b.cross_attn.memory_kv(memory)).collect()
    }

    /// [`Self::forward`] with the memory's keys and values from [`Self::memory_kv`].
    pub fn forward_kv(&self, x: &Tensor, tau: &Tensor, memory: &[KeysValues], ctx: &mut Ctx) -> Result<Tensor> {
        let m = self.modulation(tau)?;
        let mut h = self.action_in.forward(x)?.broadcast_add(&self.pos_embed)?;
        for ((block, kv), mb) in self.blocks.iter().zip(memory).zip(&m.blocks) {
            h = block.forward(&h, mb, kv, ctx)?;
        }
        self.final_linear.forward(&self.final_norm.modulated(&h, &m.last[0], &m.last[1])?)
    }
}
