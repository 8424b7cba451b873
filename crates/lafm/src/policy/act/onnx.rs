//! ACT (LeRobot's `ACTPolicy`, lafm's or LeRobot's checkpoints) as one ONNX graph: raw images and
//! state to the un-normalised chunk at z = 0, as [`Act::sample`] computes it (eval mode).

use candle_core::{Device, Tensor};
use onnx_protobuf::tensor_proto::DataType;

use super::{Act, Activation, DecoderLayer, EncoderLayer, FeedForward, sinusoidal_2d};
use crate::export::graph::{Attr, Dim, Graph};
use crate::export::layers::{self, attend, kv_of, linear};
use crate::export::policy::{STATE, normalise};

const B: Dim = Dim::Named("batch");

fn feed_forward(g: &mut Graph, name: &str, f: &FeedForward, x: &str) -> anyhow::Result<String> {
    let h = linear(g, &format!("{name}.linear1"), &f.linear1, x)?;
    let h = match f.activation {
        Activation::Relu => g.relu(&h),
        Activation::Gelu => g.gelu(&h)?,
    };
    linear(g, &format!("{name}.linear2"), &f.linear2, &h)
}

/// `x + f(norm(x))` with pre-norm, else `norm(x + f(x))` (ACT's `residual`).
fn residual(
    g: &mut Graph,
    name: &str,
    norm: &crate::nn::LayerNorm,
    pre: bool,
    x: &str,
    d: usize,
    f: impl FnOnce(&mut Graph, &str) -> anyhow::Result<String>,
) -> anyhow::Result<String> {
    let inp = if pre { layers::layer_norm(g, name, norm, x, d)? } else { x.to_string() };
    let y = f(g, &inp)?;
    let s = g.add(x, &y);
    if pre { Ok(s) } else { layers::layer_norm(g, name, norm, &s, d) }
}

fn encoder_layer(g: &mut Graph, name: &str, l: &EncoderLayer, x: &str, pos: &str, d: usize) -> anyhow::Result<String> {
    let x = residual(g, &format!("{name}.norm1"), &l.norm1, l.pre_norm, x, d, |g, x| {
        let qk = g.add(x, pos);
        let kv = kv_of(g, &format!("{name}.self_attn"), &l.self_attn, &qk, x)?;
        attend(g, &format!("{name}.self_attn"), &l.self_attn, &qk, &kv)
    })?;
    residual(g, &format!("{name}.norm2"), &l.norm2, l.pre_norm, &x, d, |g, x| feed_forward(g, name, &l.ff, x))
}

/// `pos`: the queries' and the memory's positions.
fn decoder_layer(
    g: &mut Graph,
    name: &str,
    l: &DecoderLayer,
    x: &str,
    memory: &str,
    pos: (&str, &str),
    d: usize,
) -> anyhow::Result<String> {
    let (qpos, mpos) = pos;
    let x = residual(g, &format!("{name}.norm1"), &l.norm1, l.pre_norm, x, d, |g, x| {
        let qk = g.add(x, qpos);
        let kv = kv_of(g, &format!("{name}.self_attn"), &l.self_attn, &qk, x)?;
        attend(g, &format!("{name}.self_attn"), &l.self_attn, &qk, &kv)
    })?;
    let x = residual(g, &format!("{name}.norm2"), &l.norm2, l.pre_norm, &x, d, |g, x| {
        let q = g.add(x, qpos);
        let k = g.add(memory, mpos);
        let kv = kv_of(g, &format!("{name}.multihead_attn"), &l.multihead_attn, &k, memory)?;
        attend(g, &format!("{name}.multihead_attn"), &l.multihead_attn, &q, &kv)
    })?;
    residual(g, &format!("{name}.norm3"), &l.norm3, l.pre_norm, &x, d, |g, x| feed_forward(g, name, &l.ff, x))
}

impl Act {
    /// `policy.onnx` of this ACT: images (uint8 HWC per camera) and the raw state to actions.
    pub fn onnx(&self, opset: i64) -> anyhow::Result<Vec<u8>> {
        let (spec, d, h) = (&self.spec, self.cfg.dim_model, self.cfg.chunk_size);
        let s = spec.image_size;
        let dev = Device::Cpu;
        let mut g = Graph::new("act");
        let state = g.input(STATE, DataType::FLOAT, &[B, Dim::Fixed(spec.state_dim)]);
        let state = match &spec.norm {
            Some(n) => normalise(&mut g, &state, n, false, false)?,
            None => state,
        };
        let batch = g.op("Shape", &[&state], &[]);
        let batch = g.slice(&batch, 0, 0, 1)?;
        let row = g.ints(&[1, d as i64])?;
        let target = g.concat(&[&batch, &row], 0);
        // z = 0: the latent token is the projection's bias.
        let zb = g.weight(
            "model.encoder_latent_input_proj.bias",
            self.encoder_latent_input_proj.bias.as_ref().expect("Linear::new has a bias"),
        )?;
        let zb = g.reshape(&zb, &[1, 1, d as i64])?;
        let mut tokens = vec![g.op("Expand", &[&zb, &target], &[])];
        let st = linear(&mut g, "model.encoder_robot_state_input_proj", &self.encoder_robot_state_input_proj, &state)?;
        tokens.push(g.unsqueeze(&st, &[1])?);
        let pos1 = g.weight("model.encoder_1d_feature_pos_embed.weight", &self.encoder_1d_feature_pos_embed)?;
        let mut pos = vec![g.unsqueeze(&pos1, &[0])?];
        let (w, bias) = &self.encoder_img_feat_input_proj;
        let w = g.weight("model.encoder_img_feat_input_proj.weight", w)?;
        let w = g.reshape(&w, &[d as i64, 512])?;
        let wt = g.transpose(&w, &[1, 0]);
        let bias = g.weight("model.encoder_img_feat_input_proj.bias", bias)?;
        for (cam, (mean, std)) in spec.cameras.iter().zip(&self.image_norm) {
            let img = g.input(cam, DataType::UINT8, &[B, Dim::Fixed(s), Dim::Fixed(s), Dim::Fixed(3)]);
            let f = g.op("Cast", &[&img], &[("to", Attr::Int(DataType::FLOAT as i64))]);
            let f = g.mul_scalar(&f, 1.0 / 255.0)?;
            let f = g.transpose(&f, &[0, 3, 1, 2]);
            let (m, sd) = (g.constant(mean)?, g.constant(std)?);
            let f = g.sub(&f, &m);
            let f = g.div(&f, &sd);
            let feat = layers::resnet_features(&mut g, "model.backbone", &self.backbone, &f)?;
            let cells = g.reshape(&feat, &[0, 0, -1])?;
            let cells = g.transpose(&cells, &[0, 2, 1]);
            let t = g.matmul(&cells, &wt);
            tokens.push(g.add(&t, &bias));
            let side = s / 32;
            pos.push(g.constant(&Tensor::from_vec(sinusoidal_2d(side, side, d), (1, side * side, d), &dev)?)?);
        }
        let refs: Vec<&str> = tokens.iter().map(String::as_str).collect();
        let x = g.concat(&refs, 1);
        let prefs: Vec<&str> = pos.iter().map(String::as_str).collect();
        let pos = g.concat(&prefs, 1);
        let mut x = x;
        for (i, l) in self.encoder.layers.iter().enumerate() {
            x = encoder_layer(&mut g, &format!("model.encoder.layers.{i}"), l, &x, &pos, d)?;
        }
        if let Some(n) = &self.encoder.norm {
            x = layers::layer_norm(&mut g, "model.encoder.norm", n, &x, d)?;
        }
        let qpos = g.weight("model.decoder_pos_embed.weight", &self.decoder_pos_embed)?;
        let qpos = g.unsqueeze(&qpos, &[0])?;
        let shape = g.ints(&[h as i64, d as i64])?;
        let rows = g.concat(&[&batch, &shape], 0);
        let mut y = g.op("ConstantOfShape", &[&rows], &[]);
        for (i, l) in self.decoder.iter().enumerate() {
            y = decoder_layer(&mut g, &format!("model.decoder.layers.{i}"), l, &y, &x, (&qpos, &pos), d)?;
        }
        let y = layers::layer_norm(&mut g, "model.decoder.norm", &self.decoder_norm, &y, d)?;
        let a = linear(&mut g, "model.action_head", &self.action_head, &y)?;
        let a = match &spec.norm {
            Some(n) => normalise(&mut g, &a, n, true, true)?,
            None => a,
        };
        g.output(&a, "actions", DataType::FLOAT, &[B, Dim::Fixed(h), Dim::Fixed(spec.action_dim)]);
        g.finish(opset, "lafm ACT policy (z = 0): un-normalised actions", &[])
    }
}
