//! The LAM network (App. B): ST-transformer encoder (Genie) → pooled latent → NSVQ → transformer
//! decoder over o_t's patches conditioned on the quantised latent → pixels of o_{t+T}.

use candle_core::{DType, Device, Result, Tensor, Var};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::LamModelConfig;
use super::nsvq::Nsvq;
use crate::nn::{Builder, Ctx, EncoderLayer, Init, LayerNorm, Linear, Mask, Mlp, MultiheadAttention, VarStore, dropout};

/// Frames [N, 3, S, S] (flattened CHW rows) → patches [N, P, p·p·3], patch-major, channel last.
pub fn patchify(chw: &[f32], size: usize, patch: usize) -> Vec<f32> {
    patch_order(size, patch).map(|i| chw[i]).collect()
}

/// Inverse of [`patchify`] for one frame.
pub fn unpatchify(patches: &[f32], size: usize, patch: usize) -> Vec<f32> {
    let mut out = vec![0.0; 3 * size * size];
    for (&v, i) in patches.iter().zip(patch_order(size, patch)) {
        out[i] = v;
    }
    out
}

/// The CHW index of each element of one frame's patches, in [`patchify`]'s order.
fn patch_order(size: usize, patch: usize) -> impl Iterator<Item = usize> {
    let g = size / patch;
    (0..g * g).flat_map(move |cell| {
        let (py, px) = (cell / g, cell % g);
        (0..patch * patch * 3).map(move |i| {
            let (y, x, c) = (i / (patch * 3), i / 3 % patch, i % 3);
            (c * size + py * patch + y) * size + px * patch + x
        })
    })
}

/// Spatial attention within each frame, causal temporal attention across frames at each patch
/// position, MLP; pre-norm residuals.
pub struct StBlock {
    norm1: LayerNorm,
    spatial_attn: MultiheadAttention,
    norm2: LayerNorm,
    temporal_attn: MultiheadAttention,
    norm3: LayerNorm,
    mlp: Mlp,
    dropout: f64,
}

impl StBlock {
    fn new(b: &mut Builder, c: &LamModelConfig) -> Result<Self> {
        let d = c.d_model;
        Ok(Self {
            norm1: LayerNorm::new(&mut b.pp("norm1"), d, 1e-5)?,
            spatial_attn: MultiheadAttention::new(&mut b.pp("spatial_attn"), d, c.heads, c.dropout)?,
            norm2: LayerNorm::new(&mut b.pp("norm2"), d, 1e-5)?,
            temporal_attn: MultiheadAttention::new(&mut b.pp("temporal_attn"), d, c.heads, c.dropout)?,
            norm3: LayerNorm::new(&mut b.pp("norm3"), d, 1e-5)?,
            mlp: Mlp::new(b, ["linear1", "linear2"], d, c.ff_dim, c.dropout)?,
            dropout: c.dropout,
        })
    }

    /// `x` [B, T, P, d].
    fn forward(&self, x: &Tensor, ctx: &mut Ctx) -> Result<Tensor> {
        let (b, t, p, d) = x.dims4()?;
        let h = self.norm1.forward(x)?.reshape((b * t, p, d))?;
        let a = self.spatial_attn.self_attn(&h, Mask::None, ctx)?.reshape((b, t, p, d))?;
        let x = (x + dropout(&a, self.dropout, ctx)?)?;
        let h = self.norm2.forward(&x)?.transpose(1, 2)?.contiguous()?.reshape((b * p, t, d))?;
        let a = self.temporal_attn.self_attn(&h, Mask::Causal, ctx)?.reshape((b, p, t, d))?.transpose(1, 2)?.contiguous()?;
        let x = (x + dropout(&a, self.dropout, ctx)?)?;
        let m = self.mlp.forward(&self.norm3.forward(&x)?, ctx)?;
        &x + dropout(&m, self.dropout, ctx)?
    }
}

/// What one forward pass gives.
pub struct Output {
    /// Predicted o_{t+T} patches [B, P, p·p·3].
    pub pred: Tensor,
    /// Picked code of each item.
    pub codes: Vec<u32>,
}

pub struct Lam {
    pub cfg: LamModelConfig,
    enc_patch: Linear,
    enc_pos: Tensor,
    enc_time: Tensor,
    blocks: Vec<StBlock>,
    enc_norm: LayerNorm,
    to_latent: Linear,
    pub vq: Nsvq,
    /// The codebook's variable (dead-code replacement writes it).
    pub codebook_var: Var,
    dec_patch: Linear,
    dec_pos: Tensor,
    action_proj: Linear,
    dec_layers: Vec<EncoderLayer>,
    dec_norm: LayerNorm,
    head: Linear,
}

impl Lam {
    pub fn new(vs: &mut VarStore, c: &LamModelConfig, seed: u64, device: &Device) -> Result<Self> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut b = Builder::new(vs, &mut rng, device.clone(), DType::F32);
        let (d, p) = (c.d_model, c.patch_size);
        let patches = (c.image_size / p).pow(2);
        let pix = p * p * 3;
        let mut e = b.pp("encoder");
        let enc_patch = Linear::new(&mut e.pp("patch_embed"), pix, d, Init::Default)?;
        let enc_pos = e.normal("pos_embed", &[patches, d], 0.02)?;
        let enc_time = e.normal("time_embed", &[2, d], 0.02)?;
        let blocks = (0..c.enc_layers).map(|i| StBlock::new(&mut e.pp(format!("blocks.{i}")), c)).collect::<Result<_>>()?;
        let enc_norm = LayerNorm::new(&mut e.pp("norm"), d, 1e-5)?;
        let to_latent = Linear::new(&mut e.pp("to_latent"), d, c.latent_dim, Init::Default)?;
        let vq = Nsvq::new(&mut b.pp("vq"), c.num_codes, c.latent_dim)?;
        let mut dc = b.pp("decoder");
        let dec_patch = Linear::new(&mut dc.pp("patch_embed"), pix, d, Init::Default)?;
        let dec_pos = dc.normal("pos_embed", &[patches, d], 0.02)?;
        let action_proj = Linear::new(&mut dc.pp("action_proj"), c.latent_dim, d, Init::Default)?;
        let dec_layers = (0..c.dec_layers)
            .map(|i| EncoderLayer::new(&mut dc.pp(format!("layers.{i}")), d, c.ff_dim, c.heads, c.dropout))
            .collect::<Result<_>>()?;
        let dec_norm = LayerNorm::new(&mut dc.pp("norm"), d, 1e-5)?;
        // Small initial output: the prediction starts near the copy of o_t.
        let mut hb = dc.pp("head");
        let head = Linear::from_parts(hb.normal("weight", &[pix, d], 0.01 / (d as f64).sqrt())?, Some(hb.constant("bias", &[pix], 0.0)?));
        let codebook_var = vs.get("vq.codebook").expect("just registered").clone();
        Ok(Self {
            cfg: c.clone(),
            enc_patch,
            enc_pos,
            enc_time,
            blocks,
            enc_norm,
            to_latent,
            vq,
            codebook_var,
            dec_patch,
            dec_pos,
            action_proj,
            dec_layers,
            dec_norm,
            head,
        })
    }

    /// The continuous latent action [B, latent_dim] of patches `x0`, `x1` [B, P, p·p·3]: the
    /// second frame's tokens (which see both frames) after the ST blocks, mean-pooled.
    pub fn encode(&self, x0: &Tensor, x1: &Tensor, ctx: &mut Ctx) -> Result<Tensor> {
        let x = Tensor::stack(&[x0, x1], 1)?;
        let d = self.cfg.d_model;
        let mut h = self
            .enc_patch
            .forward(&x)?
            .broadcast_add(&self.enc_pos.unsqueeze(0)?.unsqueeze(0)?)?
            .broadcast_add(&self.enc_time.reshape((1, 2, 1, d))?)?;
        for blk in &self.blocks {
            h = blk.forward(&h, ctx)?;
        }
        let last = self.enc_norm.forward(&h.narrow(1, 1, 1)?.squeeze(1)?)?;
        self.to_latent.forward(&last.mean(1)?)
    }

    /// Predicted patches of o_{t+T} from o_t's patches `x0` and quantised latents `z` [B, latent_dim].
    pub fn decode(&self, x0: &Tensor, z: &Tensor, ctx: &mut Ctx) -> Result<Tensor> {
        let cond = self.action_proj.forward(z)?.unsqueeze(1)?;
        let mut h = self.dec_patch.forward(x0)?.broadcast_add(&self.dec_pos.unsqueeze(0)?)?.broadcast_add(&cond)?;
        for layer in &self.dec_layers {
            h = layer.forward(&h, ctx)?;
        }
        // The head predicts the change over o_t's patch.
        x0 + self.head.forward(&self.dec_norm.forward(&h)?)?
    }

    pub fn forward(&self, x0: &Tensor, x1: &Tensor, ctx: &mut Ctx) -> Result<Output> {
        let z = self.encode(x0, x1, ctx)?;
        let (z_hat, codes) = self.vq.forward(&z, ctx)?;
        Ok(Output { pred: self.decode(x0, &z_hat, ctx)?, codes })
    }

    /// The code picked for each pair (inference: eval mode, deterministic).
    pub fn codes(&self, x0: &Tensor, x1: &Tensor) -> Result<Vec<u32>> {
        let z = self.encode(x0, x1, &mut Ctx::eval())?;
        self.vq.nearest(&z)
    }

    /// o_t decoded with code `k` for every item of `x0`.
    pub fn decode_code(&self, x0: &Tensor, k: u32) -> Result<Tensor> {
        let n = x0.dim(0)?;
        let ids = Tensor::new(vec![k; n].as_slice(), x0.device())?;
        let z = self.vq.codebook.index_select(&ids, 0)?;
        self.decode(x0, &z, &mut Ctx::eval())
    }
}
