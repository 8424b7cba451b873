//! The flow policies (LAFM, FM, FM+LAC) as ONNX graphs: `policy.onnx` (raw observation and noise
//! to the un-normalised chunk: encoder once, the classifier's argmax, the prior or code embedding,
//! `steps` Euler steps of the DiT unrolled over one shared copy of its weights), `encoder.onnx`
//! (observation to decoder memory, code and source parameters) and `velocity.onnx` (one decoder
//! step: x, tau, memory to v). Paper §2.2–3.3; the same ops as `Policy::sample`.

use candle_core::{DType, Device, Tensor};
use onnx_protobuf::tensor_proto::DataType;

use super::graph::{Attr, Dim, Graph};
use super::layers::{self, linear};
use crate::data::{NormMode, Normalization};
use crate::policy::dit::Dit;
use crate::policy::{Method, Policy, PriorShape};

const B: Dim = Dim::Named("batch");
/// tau is scaled to DiT's timestep range before the sinusoidal features (policy::dit).
const TAU_SCALE: f32 = 1000.0;
const MAX_PERIOD: f64 = 10000.0;

/// The graph input names.
pub const STATE: &str = "observation.state";
pub const TEXT: &str = "text_embedding";
pub const NOISE: &str = "noise";

/// `x` normalised (`inverse`: un-normalised) with per-dimension statistics, as `FeatureStats` does.
pub(crate) fn normalise(g: &mut Graph, x: &str, n: &Normalization, action: bool, inverse: bool) -> anyhow::Result<String> {
    let s = if action { &n.action } else { &n.state };
    let dev = Device::Cpu;
    let v = |x: Vec<f32>| Tensor::new(x, &dev);
    let (scale, offset): (Vec<f32>, Vec<f32>) = match n.mode {
        NormMode::MeanStd => (s.std.iter().map(|d| d + 1e-8).collect(), s.mean.clone()),
        NormMode::MinMax => {
            let r: Vec<f32> = s.max.iter().zip(&s.min).map(|(a, b)| (a - b + 1e-8) / 2.0).collect();
            (r.clone(), s.min.iter().zip(&r).map(|(m, r)| m + r).collect())
        }
    };
    let (sc, off) = (g.constant(&v(scale)?)?, g.constant(&v(offset)?)?);
    Ok(if inverse {
        let y = g.mul(x, &sc);
        g.add(&y, &off)
    } else {
        let y = g.sub(x, &off);
        g.div(&y, &sc)
    })
}

/// The [B] int64 batch size of `x` as a 1-element tensor (for Expand).
fn batch_of(g: &mut Graph, x: &str) -> anyhow::Result<String> {
    let s = g.op("Shape", &[x], &[]);
    g.slice(&s, 0, 0, 1)
}

/// The encoder (paper §3.3) of the graph inputs: uint8 HWC images per camera, the raw state, the
/// text embedding; returns the memory [B, M, d].
fn encoder(g: &mut Graph, p: &Policy) -> anyhow::Result<String> {
    let e = &p.encoder;
    let spec = &p.spec;
    let d = p.cfg.d_model;
    let s = spec.image_size;
    let state = g.input(STATE, DataType::FLOAT, &[B, Dim::Fixed(spec.state_dim)]);
    let text = g.input(TEXT, DataType::FLOAT, &[B, Dim::Fixed(p.cfg.text.dim)]);
    let state = match &spec.norm {
        Some(n) => normalise(g, &state, n, false, false)?,
        None => state,
    };
    let b = batch_of(g, &state)?;
    let shape = g.ints(&[1, d as i64])?;
    let target = g.concat(&[&b, &shape], 0);
    let prompt = g.weight("encoder.prompt_token", &e.prompt_token)?;
    let mut tokens = vec![g.op("Expand", &[&prompt, &target], &[])];
    for (i, (enc, cam)) in e.image_encoders.iter().zip(&spec.cameras).enumerate() {
        let img = g.input(cam, DataType::UINT8, &[B, Dim::Fixed(s), Dim::Fixed(s), Dim::Fixed(3)]);
        let f = g.op("Cast", &[&img], &[("to", Attr::Int(DataType::FLOAT as i64))]);
        let f = g.mul_scalar(&f, 1.0 / 255.0)?;
        let f = g.transpose(&f, &[0, 3, 1, 2]);
        let name = format!("encoder.image_encoders.{i}");
        let feat = layers::backbone(g, &format!("{name}.backbone"), enc.backbone.as_ref(), &f)?;
        let cells = g.reshape(&feat, &[0, 0, -1])?;
        let cells = g.transpose(&cells, &[0, 2, 1]);
        tokens.push(linear(g, &format!("{name}.proj"), &enc.proj, &cells)?);
    }
    let t = linear(g, "encoder.text_proj", &e.text_proj, &text)?;
    tokens.push(g.unsqueeze(&t, &[1])?);
    let st = linear(g, "encoder.state_proj", &e.state_proj, &state)?;
    tokens.push(g.unsqueeze(&st, &[1])?);
    let refs: Vec<&str> = tokens.iter().map(String::as_str).collect();
    let x = g.concat(&refs, 1);
    let pos = g.weight("encoder.pos_embed", &e.pos_embed)?;
    let mut x = g.add(&x, &pos);
    for (i, l) in e.layers.iter().enumerate() {
        x = layers::encoder_layer(g, &format!("encoder.encoder.layers.{i}"), l, &x, d)?;
    }
    layers::layer_norm(g, "encoder.encoder.norm", &e.norm, &x, d)
}

/// What the encoder gives the decoder: memory (with fm_lac's code embedding), the argmax code
/// (int64 [B]) and, for lafm, the selected prior's mean and std [B, H, A].
struct Conditioned {
    memory: String,
    code: Option<String>,
    prior: Option<(String, String)>,
}

fn condition(g: &mut Graph, p: &Policy) -> anyhow::Result<Conditioned> {
    let memory = encoder(g, p)?;
    let Some(cls) = &p.classifier else { return Ok(Conditioned { memory, code: None, prior: None }) };
    let zero = g.constant(&Tensor::new(0i64, &Device::Cpu)?)?;
    let prompt = g.op("Gather", &[&memory, &zero], &[("axis", Attr::Int(1))]);
    let logits = linear(g, "classifier", cls, &prompt)?;
    let code = g.op("ArgMax", &[&logits], &[("axis", Attr::Int(-1)), ("keepdims", Attr::Int(0))]);
    let (h, a) = (p.spec.horizon as i64, p.spec.action_dim as i64);
    let mut prior = None;
    let mut memory = memory;
    if let Some(pr) = &p.priors {
        let rows = |g: &mut Graph, table: &str| -> anyhow::Result<String> {
            let r = g.gather(table, &code);
            match pr.shape {
                PriorShape::Action => g.unsqueeze(&r, &[1]),
                PriorShape::Chunk => g.reshape(&r, &[0, h, a]),
            }
        };
        let mu = g.weight("priors.mu.weight", &pr.mu.weight)?;
        // sigma per code as the checkpoint defines it (with the floor applied); 1 when not learned.
        let sigma = match pr.log_sigma_table()?.exp()? {
            s if pr.log_sigma.is_some() => g.weight("priors.sigma", &s)?,
            s => g.weight("priors.sigma", &s.ones_like()?)?,
        };
        let (m, s) = (rows(g, &mu)?, rows(g, &sigma)?);
        let shape = g.ints(&[1, h, a])?;
        let ones = g.op("ConstantOfShape", &[&shape], &[]);
        let ones = g.add_scalar(&ones, 1.0)?;
        prior = Some((g.mul(&m, &ones), g.mul(&s, &ones)));
    }
    if let Some(e) = &p.latent_embed {
        let table = g.weight("latent_embed.weight", &e.weight)?;
        let emb = g.gather(&table, &code);
        let emb = g.unsqueeze(&emb, &[1])?;
        memory = g.concat(&[&memory, &emb], 1);
    }
    Ok(Conditioned { memory, code: Some(code), prior })
}

/// Each block's cross-attention keys and values of `memory`.
fn memory_kv(g: &mut Graph, dit: &Dit, memory: &str) -> anyhow::Result<Vec<(String, String)>> {
    dit.blocks
        .iter()
        .enumerate()
        .map(|(i, b)| layers::keys_values(g, &format!("decoder.blocks.{i}.cross_attn"), &b.cross_attn, memory))
        .collect()
}

/// `x * (1 + scale) + shift` of a plain layer norm of x, shift/scale [B or 1, d].
fn modulated(g: &mut Graph, x: &str, shift: &str, scale: &str, d: usize) -> anyhow::Result<String> {
    let n = g.layer_norm(x, d, None, None, 1e-6)?;
    let sc = g.unsqueeze(scale, &[1])?;
    let sc = g.add_scalar(&sc, 1.0)?;
    let y = g.mul(&n, &sc);
    let sh = g.unsqueeze(shift, &[1])?;
    Ok(g.add(&y, &sh))
}

/// v_theta(x, tau, memory) (`Dit::forward_kv`); `tau` is [B] or [1].
fn velocity(g: &mut Graph, dit: &Dit, d: usize, x: &str, tau: &str, kv: &[(String, String)]) -> anyhow::Result<String> {
    let half = dit.time_embed_dim / 2;
    let freqs: Vec<f32> = (0..half).map(|i| (-(MAX_PERIOD.ln()) * i as f64 / half as f64).exp() as f32).collect();
    let freqs = g.weight("decoder.t_embedder.freqs", &Tensor::from_vec(freqs, (1, half), &Device::Cpu)?)?;
    let t = g.mul_scalar(tau, TAU_SCALE)?;
    let t = g.unsqueeze(&t, &[1])?;
    let args = g.mul(&t, &freqs);
    let (c, s) = (g.op("Cos", &[&args], &[]), g.op("Sin", &[&args], &[]));
    let temb = g.concat(&[&c, &s], 1);
    let h0 = linear(g, "decoder.t_embedder.mlp.0", &dit.t_mlp[0], &temb)?;
    let h0 = g.silu(&h0);
    let c = linear(g, "decoder.t_embedder.mlp.2", &dit.t_mlp[1], &h0)?;
    let cs = g.silu(&c);
    let h = linear(g, "decoder.action_in", &dit.action_in, x)?;
    let pos = g.weight("decoder.pos_embed", &dit.pos_embed)?;
    let mut h = g.add(&h, &pos);
    for (i, (block, kv)) in dit.blocks.iter().zip(kv).enumerate() {
        let n = format!("decoder.blocks.{i}");
        let m = linear(g, &format!("{n}.adaLN_modulation.1"), &block.ada, &cs)?;
        let m: Vec<String> = (0..9).map(|j| g.slice(&m, -1, j * d, d)).collect::<anyhow::Result<_>>()?;
        let gate = |g: &mut Graph, gt: &str, y: &str| -> anyhow::Result<String> {
            let gt = g.unsqueeze(gt, &[1])?;
            Ok(g.mul(y, &gt))
        };
        let a = modulated(g, &h, &m[0], &m[1], d)?;
        let a = layers::self_attn(g, &format!("{n}.attn"), &block.attn, &a)?;
        let a = gate(g, &m[2], &a)?;
        h = g.add(&h, &a);
        let c2 = modulated(g, &h, &m[3], &m[4], d)?;
        let c2 = layers::attend(g, &format!("{n}.cross_attn"), &block.cross_attn, &c2, kv)?;
        let c2 = gate(g, &m[5], &c2)?;
        h = g.add(&h, &c2);
        let f = modulated(g, &h, &m[6], &m[7], d)?;
        let f = layers::mlp(g, &n, ["mlp.fc1", "mlp.fc2"], &block.mlp, &f)?;
        let f = gate(g, &m[8], &f)?;
        h = g.add(&h, &f);
    }
    let m = linear(g, "decoder.final_layer.adaLN_modulation.1", &dit.final_ada, &cs)?;
    let (shift, scale) = (g.slice(&m, -1, 0, d)?, g.slice(&m, -1, d, d)?);
    let y = modulated(g, &h, &shift, &scale, d)?;
    linear(g, "decoder.final_layer.linear", &dit.final_linear, &y)
}

/// The three graphs of a flow policy, serialised: (policy.onnx, encoder.onnx, velocity.onnx).
pub fn graphs(p: &Policy, steps: usize, opset: i64) -> anyhow::Result<[Vec<u8>; 3]> {
    anyhow::ensure!(steps >= 1, "--steps must be >= 1");
    anyhow::ensure!(p.method != Method::Act, "ACT is exported by export::act");
    let (h, a, d) = (p.spec.horizon, p.spec.action_dim, p.cfg.d_model);
    let chunk = [B, Dim::Fixed(h), Dim::Fixed(a)];
    let doc = format!("lafm {} policy: {steps} Euler steps (paper Eq. 2), un-normalised actions", p.method.cli_name());

    let mut g = Graph::new("policy");
    let cond = condition(&mut g, p)?;
    let zeta = g.input(NOISE, DataType::FLOAT, &chunk);
    let mut x = match &cond.prior {
        Some((m, s)) => {
            let sz = g.mul(s, &zeta);
            g.add(m, &sz)
        }
        None => zeta,
    };
    let kv = memory_kv(&mut g, &p.decoder, &cond.memory)?;
    let dt = 1.0 / steps as f64;
    for i in 0..steps {
        let tau = g.scalar((i as f64 * dt) as f32)?;
        let v = velocity(&mut g, &p.decoder, d, &x, &tau, &kv)?;
        let v = g.mul_scalar(&v, dt as f32)?;
        x = g.add(&x, &v);
    }
    let actions = match &p.spec.norm {
        Some(n) => normalise(&mut g, &x, n, true, true)?,
        None => x,
    };
    g.output(&actions, "actions", DataType::FLOAT, &chunk);
    if let Some(c) = &cond.code {
        g.output(c, "latent_code", DataType::INT64, &[B]);
    }
    let policy = g.finish(opset, &doc, &[("steps", steps.to_string())])?;

    let mut g = Graph::new("encoder");
    let cond = condition(&mut g, p)?;
    let m = p.encoder.pos_embed.dim(1)? + usize::from(p.latent_embed.is_some());
    g.output(&cond.memory, "memory", DataType::FLOAT, &[B, Dim::Fixed(m), Dim::Fixed(d)]);
    if let Some(c) = &cond.code {
        g.output(c, "latent_code", DataType::INT64, &[B]);
    }
    if let Some((mu, sigma)) = &cond.prior {
        g.output(mu, "source_mean", DataType::FLOAT, &chunk);
        g.output(sigma, "source_std", DataType::FLOAT, &chunk);
    }
    let encoder = g.finish(opset, "lafm encoder: memory, code and the source N(mean, std^2) of the flow", &[])?;

    let mut g = Graph::new("velocity");
    let x = g.input("x", DataType::FLOAT, &chunk);
    let tau = g.input("tau", DataType::FLOAT, &[B]);
    let memory = g.input("memory", DataType::FLOAT, &[B, Dim::Fixed(m), Dim::Fixed(d)]);
    let kv = memory_kv(&mut g, &p.decoder, &memory)?;
    let v = velocity(&mut g, &p.decoder, d, &x, &tau, &kv)?;
    g.output(&v, "velocity", DataType::FLOAT, &chunk);
    let velocity = g.finish(opset, "lafm DiT decoder: one velocity evaluation v(x, tau, memory) in normalised units", &[])?;
    Ok([policy, encoder, velocity])
}

/// The inputs' dtype names for `policy.json`.
pub fn dtype_name(d: DType) -> &'static str {
    match d {
        DType::U8 => "uint8",
        DType::I64 | DType::U32 => "int64",
        _ => "float32",
    }
}
