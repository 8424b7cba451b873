//! Policy encoder (paper §3.3, Fig. 3): [prompt token] + image tokens per camera + text token +
//! proprio token, projected to d, through a bidirectional transformer.

use candle_core::{Result, Tensor};

use super::ModelConfig;
use super::backbone::{ImageBackbone, backbone};
use crate::data::{DatasetSpec, Observation};
use crate::nn::{Builder, Ctx, EncoderLayer, Init, LayerNorm, Linear};

/// One camera: backbone + projection of each feature cell to d (`image_encoders.{i}`).
pub struct ImageEncoder {
    pub backbone: Box<dyn ImageBackbone>,
    pub proj: Linear,
}

pub struct Encoder {
    pub prompt_token: Tensor,
    pub image_encoders: Vec<ImageEncoder>,
    pub text_proj: Linear,
    pub state_proj: Linear,
    pub pos_embed: Tensor,
    pub layers: Vec<EncoderLayer>,
    pub norm: LayerNorm,
}

/// Encoder output: the token memory the decoder cross-attends to; token 0 is the prompt token.
#[derive(Clone)]
pub struct Encoded {
    pub memory: Tensor,
}

impl Encoded {
    /// The prompt token's final state [B, d] (input of the latent-action classifier).
    pub fn prompt(&self) -> Result<Tensor> {
        self.memory.narrow(1, 0, 1)?.squeeze(1)
    }
}

impl Encoder {
    pub fn new(b: &mut Builder, cfg: &ModelConfig, spec: &DatasetSpec) -> Result<Self> {
        let d = cfg.d_model;
        let prompt_token = b.normal("prompt_token", &[1, 1, d], 0.02)?;
        let mut image_encoders = Vec::new();
        for i in 0..spec.cameras.len() {
            let mut ib = b.pp(format!("image_encoders.{i}"));
            let backbone = backbone(&mut ib.pp("backbone"), &cfg.backbone)?;
            let proj = Linear::new(&mut ib.pp("proj"), backbone.out_channels(), d, Init::Default)?;
            image_encoders.push(ImageEncoder { backbone, proj });
        }
        let text_proj = Linear::new(&mut b.pp("text_proj"), cfg.text.dim, d, Init::Default)?;
        let state_proj = Linear::new(&mut b.pp("state_proj"), spec.state_dim, d, Init::Default)?;
        let tokens = 3 + image_encoders.iter().map(|e| e.backbone.num_tokens()).sum::<usize>();
        let pos_embed = b.normal("pos_embed", &[1, tokens, d], 0.02)?;
        let mut eb = b.pp("encoder");
        let layers = (0..cfg.enc_layers)
            .map(|i| EncoderLayer::new(&mut eb.pp(format!("layers.{i}")), d, cfg.ff_dim, cfg.heads, cfg.dropout))
            .collect::<Result<Vec<_>>>()?;
        let norm = LayerNorm::new(&mut eb.pp("norm"), d, 1e-5)?;
        Ok(Self { prompt_token, image_encoders, text_proj, state_proj, pos_embed, layers, norm })
    }

    pub fn forward(&self, obs: &Observation, ctx: &mut Ctx) -> Result<Encoded> {
        let bsz = obs.state.dim(0)?;
        let d = self.prompt_token.dim(2)?;
        let mut tokens = vec![self.prompt_token.broadcast_as((bsz, 1, d))?];
        for (enc, img) in self.image_encoders.iter().zip(&obs.images) {
            let f = enc.backbone.forward(img, ctx)?;
            let (b, c, h, w) = f.dims4()?;
            let cells = f.reshape((b, c, h * w))?.transpose(1, 2)?;
            tokens.push(enc.proj.forward(&cells)?);
        }
        tokens.push(self.text_proj.forward(&obs.text)?.unsqueeze(1)?);
        tokens.push(self.state_proj.forward(&obs.state)?.unsqueeze(1)?);
        let mut x = Tensor::cat(&tokens, 1)?.broadcast_add(&self.pos_embed)?;
        for layer in &self.layers {
            x = layer.forward(&x, ctx)?;
        }
        Ok(Encoded { memory: self.norm.forward(&x)? })
    }
}
