//! `text.onnx`: the frozen text encoder (BERT / MiniLM, ModernBERT) of a policy as one graph,
//! token ids and attention mask to the pooled (and, where configured, L2-normalised) embedding
//! the policy was trained with, so a new instruction needs only onnxruntime and `tokenizer.json`.

use candle_core::{Device, Tensor};
use onnx_protobuf::tensor_proto::DataType;

use super::graph::{Attr, Dim, Graph};
use super::layers::linear;
use crate::text::Pooling;
use crate::text::bert::{Bert, BertText, Encoder};
use crate::text::modernbert::ModernBert;

const B: Dim = Dim::Named("batch");
const L: Dim = Dim::Named("tokens");

fn layer_norm(g: &mut Graph, name: &str, n: &crate::nn::LayerNorm, x: &str, dim: usize) -> anyhow::Result<String> {
    super::layers::layer_norm(g, name, n, x, dim)
}

/// The sequence length L of ids [B, L] as an int64 scalar and as a 1-element tensor.
fn length(g: &mut Graph, ids: &str) -> anyhow::Result<(String, String)> {
    let shape = g.op("Shape", &[ids], &[]);
    let one = g.constant(&Tensor::new(1i64, &Device::Cpu)?)?;
    let scalar = g.op("Gather", &[&shape, &one], &[("axis", Attr::Int(0))]);
    let vec = g.slice(&shape, 0, 1, 1)?;
    Ok((scalar, vec))
}

/// [B, L, h] → [B, heads, L, h / heads].
fn split(g: &mut Graph, x: &str, heads: usize, hd: usize) -> anyhow::Result<String> {
    let r = g.reshape(x, &[0, 0, heads as i64, hd as i64])?;
    Ok(g.transpose(&r, &[0, 2, 1, 3]))
}

/// softmax(q k^T / sqrt(hd) + bias) v, heads merged back to [B, L, h].
fn attention(g: &mut Graph, q: &str, k: &str, v: &str, bias: &str, hd: usize, h: usize) -> anyhow::Result<String> {
    let kt = g.transpose(k, &[0, 1, 3, 2]);
    let s = g.matmul(q, &kt);
    let s = g.mul_scalar(&s, (1.0 / (hd as f64).sqrt()) as f32)?;
    let s = g.add(&s, bias);
    let p = g.softmax(&s);
    let o = g.matmul(&p, v);
    let o = g.transpose(&o, &[0, 2, 1, 3]);
    g.reshape(&o, &[0, 0, h as i64])
}

/// The additive key mask [B, 1, 1, L]: 0 for tokens, -1e9 for padding.
fn key_bias(g: &mut Graph, mask: &str) -> anyhow::Result<String> {
    let m = g.op("Cast", &[mask], &[("to", Attr::Int(DataType::FLOAT as i64))]);
    let inv = g.mul_scalar(&m, -1.0)?;
    let inv = g.add_scalar(&inv, 1.0)?;
    let b = g.mul_scalar(&inv, -1e9)?;
    g.reshape(&b, &[0, 1, 1, -1])
}

fn bert(g: &mut Graph, m: &Bert, ids: &str, mask: &str) -> anyhow::Result<String> {
    let h = m.word.weight.dim(1)?;
    let hd = h / m.heads;
    let word = g.weight("embeddings.word_embeddings.weight", &m.word.weight)?;
    let x = g.gather(&word, ids);
    let (len, _) = length(g, ids)?;
    let (zero, step) = (g.constant(&Tensor::new(0i64, &Device::Cpu)?)?, g.constant(&Tensor::new(1i64, &Device::Cpu)?)?);
    let positions = g.op("Range", &[&zero, &len, &step], &[]);
    let pos = g.weight("embeddings.position_embeddings.weight", &m.position.weight)?;
    let pos = g.gather(&pos, &positions);
    let typ = g.weight("embeddings.token_type_embeddings.weight", &m.token_type.weight)?;
    let typ = g.gather(&typ, &zero);
    let x = g.add(&x, &pos);
    let x = g.add(&x, &typ);
    let mut x = layer_norm(g, "embeddings.LayerNorm", &m.emb_norm, &x, h)?;
    let bias = key_bias(g, mask)?;
    for (i, l) in m.layers.iter().enumerate() {
        let p = format!("encoder.layer.{i}");
        let q = linear(g, &format!("{p}.attention.self.query"), &l.query, &x)?;
        let k = linear(g, &format!("{p}.attention.self.key"), &l.key, &x)?;
        let v = linear(g, &format!("{p}.attention.self.value"), &l.value, &x)?;
        let (q, k, v) = (split(g, &q, m.heads, hd)?, split(g, &k, m.heads, hd)?, split(g, &v, m.heads, hd)?);
        let ctx = attention(g, &q, &k, &v, &bias, hd, h)?;
        let a = linear(g, &format!("{p}.attention.output.dense"), &l.attn_out, &ctx)?;
        let a = g.add(&a, &x);
        x = layer_norm(g, &format!("{p}.attention.output.LayerNorm"), &l.attn_norm, &a, h)?;
        let f = linear(g, &format!("{p}.intermediate.dense"), &l.intermediate, &x)?;
        let f = g.gelu(&f)?;
        let f = linear(g, &format!("{p}.output.dense"), &l.output, &f)?;
        let f = g.add(&f, &x);
        x = layer_norm(g, &format!("{p}.output.LayerNorm"), &l.out_norm, &f, h)?;
    }
    Ok(x)
}

/// x * cos + rotate_half(x) * sin, the tables [L, hd] sliced from [max_len, hd] constants.
fn rope(g: &mut Graph, x: &str, cos: &str, sin: &str, hd: usize) -> anyhow::Result<String> {
    let x1 = g.slice(x, 3, 0, hd / 2)?;
    let x2 = g.slice(x, 3, hd / 2, hd / 2)?;
    let n2 = g.op("Neg", &[&x2], &[]);
    let rot = g.concat(&[&n2, &x1], 3);
    let a = g.mul(x, cos);
    let b = g.mul(&rot, sin);
    Ok(g.add(&a, &b))
}

fn modernbert(g: &mut Graph, m: &ModernBert, ids: &str, mask: &str) -> anyhow::Result<String> {
    let h = m.tok.weight.dim(1)?;
    let hd = h / m.heads;
    let tok = g.weight("embeddings.tok_embeddings.weight", &m.tok.weight)?;
    let x = g.gather(&tok, ids);
    let mut x = layer_norm(g, "embeddings.norm", &m.emb_norm, &x, h)?;
    let pad = key_bias(g, mask)?;
    let (len, lvec) = length(g, ids)?;
    // |i - j| <= half_window, else -1e9: the local layers' window on top of the padding mask.
    let (zero, step) = (g.constant(&Tensor::new(0i64, &Device::Cpu)?)?, g.constant(&Tensor::new(1i64, &Device::Cpu)?)?);
    let r = g.op("Range", &[&zero, &len, &step], &[]);
    let (ri, rj) = (g.unsqueeze(&r, &[1])?, g.unsqueeze(&r, &[0])?);
    let d = g.sub(&ri, &rj);
    let d = g.op("Abs", &[&d], &[]);
    let w = g.constant(&Tensor::new(m.half_window as i64, &Device::Cpu)?)?;
    let inside = g.op("LessOrEqual", &[&d, &w], &[]);
    let (z, neg) = (g.scalar(0.0)?, g.scalar(-1e9)?);
    let window = g.op("Where", &[&inside, &z, &neg], &[]);
    let local_bias = g.add(&pad, &window);
    let table = |g: &mut Graph, name: &str, theta: f64| -> anyhow::Result<(String, String)> {
        let (c, s) = ModernBert::rope(m.max_len, hd, theta)?;
        let (c, s) = (g.weight(&format!("rope.{name}.cos"), &c)?, g.weight(&format!("rope.{name}.sin"), &s)?);
        let start = g.ints(&[0])?;
        let axis = g.ints(&[0])?;
        Ok((g.op("Slice", &[&c, &start, &lvec, &axis], &[]), g.op("Slice", &[&s, &start, &lvec, &axis], &[])))
    };
    let global = table(g, "global", m.global_theta)?;
    let local = table(g, "local", m.local_theta)?;
    for (i, l) in m.layers.iter().enumerate() {
        let p = format!("layers.{i}");
        let ((cos, sin), bias) = if l.local { (&local, &local_bias) } else { (&global, &pad) };
        let a = match &l.attn_norm {
            Some(n) => layer_norm(g, &format!("{p}.attn_norm"), n, &x, h)?,
            None => x.clone(),
        };
        let qkv = linear(g, &format!("{p}.attn.Wqkv"), &l.wqkv, &a)?;
        let part = |g: &mut Graph, i: usize| -> anyhow::Result<String> {
            let t = g.slice(&qkv, -1, i * h, h)?;
            split(g, &t, m.heads, hd)
        };
        let (q, k, v) = (part(g, 0)?, part(g, 1)?, part(g, 2)?);
        let (q, k) = (rope(g, &q, cos, sin, hd)?, rope(g, &k, cos, sin, hd)?);
        let ctx = attention(g, &q, &k, &v, bias, hd, h)?;
        let o = linear(g, &format!("{p}.attn.Wo"), &l.attn_out, &ctx)?;
        x = g.add(&x, &o);
        let n = layer_norm(g, &format!("{p}.mlp_norm"), &l.mlp_norm, &x, h)?;
        let gi = linear(g, &format!("{p}.mlp.Wi"), &l.wi, &n)?;
        let ff = l.wi.weight.dim(0)? / 2;
        let (inp, gate) = (g.slice(&gi, -1, 0, ff)?, g.slice(&gi, -1, ff, ff)?);
        let inp = g.gelu(&inp)?;
        let mm = g.mul(&inp, &gate);
        let o = linear(g, &format!("{p}.mlp.Wo"), &l.mlp_out, &mm)?;
        x = g.add(&x, &o);
    }
    layer_norm(g, "final_norm", &m.final_norm, &x, h)
}

/// `text.onnx` of `t`: `input_ids` and `attention_mask` (int64 [batch, tokens], from
/// `tokenizer.json` with the model's special tokens) to `embedding` [batch, hidden].
pub fn graph(t: &BertText, opset: i64) -> anyhow::Result<Vec<u8>> {
    let mut g = Graph::new("text");
    let ids = g.input("input_ids", DataType::INT64, &[B, L]);
    let mask = g.input("attention_mask", DataType::INT64, &[B, L]);
    let hidden = match &t.model {
        Encoder::Bert(m) => bert(&mut g, m, &ids, &mask)?,
        Encoder::ModernBert(m) => modernbert(&mut g, m, &ids, &mask)?,
    };
    let pooled = match t.pooling {
        Pooling::Mean => {
            let m = g.op("Cast", &[&mask], &[("to", Attr::Int(DataType::FLOAT as i64))]);
            let m = g.unsqueeze(&m, &[2])?;
            let hm = g.mul(&hidden, &m);
            let axis = g.ints(&[1])?;
            let sum = g.op("ReduceSum", &[&hm, &axis], &[("keepdims", Attr::Int(0))]);
            let count = g.op("ReduceSum", &[&m, &axis], &[("keepdims", Attr::Int(0))]);
            let floor = g.scalar(1e-9)?;
            let count = g.op("Max", &[&count, &floor], &[]);
            g.div(&sum, &count)
        }
        Pooling::Cls => {
            let zero = g.constant(&Tensor::new(0i64, &Device::Cpu)?)?;
            g.op("Gather", &[&hidden, &zero], &[("axis", Attr::Int(1))])
        }
    };
    let out = if t.normalize {
        let sq = g.mul(&pooled, &pooled);
        let axis = g.ints(&[-1])?;
        let s = g.op("ReduceSum", &[&sq, &axis], &[("keepdims", Attr::Int(1))]);
        let n = g.op("Sqrt", &[&s], &[]);
        let floor = g.scalar(1e-12)?;
        let n = g.op("Max", &[&n, &floor], &[]);
        g.div(&pooled, &n)
    } else {
        pooled
    };
    g.output(&out, "embedding", DataType::FLOAT, &[B, Dim::Fixed(t.model.dim())]);
    g.finish(opset, "lafm frozen text encoder: token ids -> sentence embedding", &[("max_tokens", t.max_len.to_string())])
}
