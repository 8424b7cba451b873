//! Our own layers, built from primitive candle ops only.
//!
//! candle-nn's fused softmax / layer-norm / rope silently cut the autograd graph (SPEC §6), so every
//! training-path op lives here and has a finite-difference test (`tests/gradcheck.rs`).
//! Parameter names follow PyTorch state-dict names (`in_proj_weight`, `linear1.weight`, ...).

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::OnceLock;

use anyhow::{Context, bail};
use candle_core::{D, DType, Device, Result, Tensor, Var};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

pub mod isa;
pub mod kernels;

thread_local! {
    static PRIMITIVE: std::cell::Cell<bool> = std::cell::Cell::new(std::env::var_os("LAFM_PRIMITIVE_OPS").is_some_and(|v| v == "1"));
}

/// Whether `device` takes our CPU kernels (`kernels`, AdamW's in-place update) rather than the
/// primitive candle ops CUDA runs. `LAFM_PRIMITIVE_OPS=1` or [`primitive_ops`] sends CPU down the
/// primitive path too, so the tests cover what CUDA executes.
pub fn fused(device: &Device) -> bool {
    let _ = isa::ensure();
    device.is_cpu() && !PRIMITIVE.with(|p| p.get())
}

/// Runs `f` with this thread's ops on the primitive path (see [`fused`]).
pub fn primitive_ops<T>(f: impl FnOnce() -> T) -> T {
    let before = PRIMITIVE.with(|p| p.replace(true));
    let out = f();
    PRIMITIVE.with(|p| p.set(before));
    out
}

/// `x + b` with `b` broadcast to `x`'s shape; on CPU through [`kernels::expand`], whose gradient
/// reduction is vectorised.
pub(crate) fn badd(x: &Tensor, b: &Tensor) -> Result<Tensor> {
    if fused(x.device()) { x + kernels::expand(b, x.dims())? } else { x.broadcast_add(b) }
}

/// `x * s` with `s` broadcast to `x`'s shape (see [`badd`]).
fn bmul(x: &Tensor, s: &Tensor) -> Result<Tensor> {
    if fused(x.device()) { x * kernels::expand(s, x.dims())? } else { x.broadcast_mul(s) }
}

/// Every tensor of a model, keyed by its PyTorch state-dict name: trainable parameters, and
/// buffers (BatchNorm running statistics) that are saved and loaded but get no gradient and no
/// optimizer update.
#[derive(Default)]
pub struct VarStore {
    vars: BTreeMap<String, Var>,
    buffers: BTreeMap<String, Var>,
    /// Inference only: models see their parameters as detached views of the same storage (loading
    /// still fills them), so a backward pass through the model computes no parameter gradients.
    frozen: bool,
}

impl VarStore {
    /// A store for inference models ([`VarStore::frozen`]).
    pub fn frozen() -> Self {
        Self { frozen: true, ..Self::default() }
    }

    pub fn insert(&mut self, name: String, var: Var) {
        assert!(!self.buffers.contains_key(&name), "parameter {name} registered twice");
        assert!(self.vars.insert(name.clone(), var).is_none(), "parameter {name} registered twice");
    }

    pub fn insert_buffer(&mut self, name: String, var: Var) {
        assert!(!self.vars.contains_key(&name), "buffer {name} registered twice");
        assert!(self.buffers.insert(name.clone(), var).is_none(), "buffer {name} registered twice");
    }

    /// The trainable parameters.
    pub fn iter(&self) -> impl Iterator<Item = (&String, &Var)> {
        self.vars.iter()
    }

    pub fn buffers(&self) -> impl Iterator<Item = (&String, &Var)> {
        self.buffers.iter()
    }

    pub fn get_buffer(&self, name: &str) -> Option<&Var> {
        self.buffers.get(name)
    }

    pub fn get(&self, name: &str) -> Option<&Var> {
        self.vars.get(name)
    }

    pub fn len(&self) -> usize {
        self.vars.len()
    }

    pub fn is_empty(&self) -> bool {
        self.vars.is_empty()
    }

    pub fn num_elements(&self) -> usize {
        self.vars.values().map(|v| v.elem_count()).sum()
    }

    /// Parameters and buffers, as saved in `model.safetensors`.
    pub fn tensors(&self) -> std::collections::HashMap<String, Tensor> {
        self.vars.iter().chain(&self.buffers).map(|(k, v)| (k.clone(), v.as_tensor().clone())).collect()
    }

    pub fn save(&self, path: &Path) -> anyhow::Result<()> {
        candle_core::safetensors::save(&self.tensors(), path).with_context(|| format!("writing {}", path.display()))
    }

    /// Loads every parameter from `path`; missing, unexpected or mis-shaped keys are one error.
    pub fn load(&self, path: &Path) -> anyhow::Result<()> {
        let file = path.display();
        let loaded =
            candle_core::safetensors::load(path, &Device::Cpu).with_context(|| format!("{file}: not a readable safetensors file"))?;
        self.assign(&loaded).with_context(|| format!("{file}: does not match this model"))
    }

    /// Copies `tensors` into the parameters and buffers, checking names and shapes first.
    pub fn assign(&self, tensors: &std::collections::HashMap<String, Tensor>) -> anyhow::Result<()> {
        self.assign_under("", tensors)
    }

    /// Like [`VarStore::assign`] for the entries under `prefix` (`image_encoders.0.backbone`), with
    /// names in `tensors` relative to it; every such entry must be given, nothing else.
    pub fn assign_under(&self, prefix: &str, tensors: &std::collections::HashMap<String, Tensor>) -> anyhow::Result<()> {
        let entries: BTreeMap<&str, &Var> = self
            .vars
            .iter()
            .chain(&self.buffers)
            .filter_map(|(k, v)| match prefix {
                "" => Some((k.as_str(), v)),
                p => k.strip_prefix(p).and_then(|r| r.strip_prefix('.')).map(|r| (r, v)),
            })
            .collect();
        let mut problems = Vec::new();
        for (name, var) in &entries {
            match tensors.get(*name) {
                None => problems.push(format!("missing key {name}")),
                Some(t) if t.dims() != var.dims() => {
                    problems.push(format!("{name}: shape {:?} in file, model expects {:?}", t.dims(), var.dims()))
                }
                Some(_) => {}
            }
        }
        let mut unexpected: Vec<&String> = tensors.keys().filter(|k| !entries.contains_key(k.as_str())).collect();
        unexpected.sort();
        problems.extend(unexpected.into_iter().map(|k| format!("unexpected key {k}")));
        if !problems.is_empty() {
            bail!("{}", problems.join("; "));
        }
        for (name, var) in entries {
            let t = tensors[name].to_dtype(var.dtype())?.to_device(var.device())?;
            var.set(&t)?;
        }
        Ok(())
    }
}

/// Creates parameters under a dotted name prefix, drawing initial values from a seeded RNG.
pub struct Builder<'a> {
    vs: &'a mut VarStore,
    rng: &'a mut ChaCha8Rng,
    prefix: String,
    pub device: Device,
    pub dtype: DType,
}

impl<'a> Builder<'a> {
    pub fn new(vs: &'a mut VarStore, rng: &'a mut ChaCha8Rng, device: Device, dtype: DType) -> Self {
        Self { vs, rng, prefix: String::new(), device, dtype }
    }

    /// A builder for the sub-module `name` (`encoder` → `encoder.layers.0` ...).
    pub fn pp<'b>(&'b mut self, name: impl std::fmt::Display) -> Builder<'b> {
        let prefix = if self.prefix.is_empty() { name.to_string() } else { format!("{}.{name}", self.prefix) };
        Builder { vs: self.vs, rng: self.rng, prefix, device: self.device.clone(), dtype: self.dtype }
    }

    fn register(&mut self, name: &str, values: Vec<f64>, shape: &[usize]) -> Result<Tensor> {
        let t = Tensor::from_vec(values, shape, &self.device)?.to_dtype(self.dtype)?;
        let var = Var::from_tensor(&t)?;
        let full = if self.prefix.is_empty() { name.to_string() } else { format!("{}.{name}", self.prefix) };
        let t = if self.vs.frozen { var.as_tensor().detach() } else { var.as_tensor().clone() };
        self.vs.insert(full, var);
        Ok(t)
    }

    pub fn uniform(&mut self, name: &str, shape: &[usize], bound: f64) -> Result<Tensor> {
        let n = shape.iter().product();
        let v = (0..n).map(|_| self.rng.random_range(-bound..bound)).collect();
        self.register(name, v, shape)
    }

    pub fn normal(&mut self, name: &str, shape: &[usize], std: f64) -> Result<Tensor> {
        let n = shape.iter().product();
        let v = (0..n).map(|_| std * self.rng.sample::<f64, _>(StandardNormal)).collect();
        self.register(name, v, shape)
    }

    pub fn constant(&mut self, name: &str, shape: &[usize], value: f64) -> Result<Tensor> {
        self.register(name, vec![value; shape.iter().product()], shape)
    }

    /// A non-trainable buffer holding `t` (BatchNorm statistics); update it with `Var::set`.
    pub fn buffer(&mut self, name: &str, t: Tensor) -> Result<Var> {
        let var = Var::from_tensor(&t)?;
        let full = if self.prefix.is_empty() { name.to_string() } else { format!("{}.{name}", self.prefix) };
        self.vs.insert_buffer(full, var.clone());
        Ok(var)
    }

    /// A buffer of the builder's dtype filled with `value`.
    pub fn buffer_constant(&mut self, name: &str, shape: &[usize], value: f64) -> Result<Var> {
        let t = (Tensor::ones(shape, self.dtype, &self.device)? * value)?;
        self.buffer(name, t)
    }
}

/// Runs `f` on a thread of rayon's pool, where candle, gemm and our kernels run their parallel
/// loops: each loop then starts on the pool instead of being handed over from an outside thread
/// (at 1 thread it runs inline). For compute only: `f` must not wait on other threads' rayon work.
pub fn on_pool<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    rayon::scope(|_| f())
}

/// Per-forward state: train/eval mode, the per-item noise streams that draw dropout masks (and
/// NSVQ's noise), and the cross-rank sums of a data-parallel run's SyncBN.
pub struct Ctx<'a> {
    pub train: bool,
    /// The batch's noise, one stream per item; None in eval mode, which draws none.
    pub noise: Option<&'a mut Streams>,
    /// Train-mode BatchNorm normalises with the statistics of the whole global batch, summed over
    /// the ranks (SyncBN, issue 38); None: this process's batch.
    pub sync: Option<&'a dyn CrossRank>,
}

impl<'a> Ctx<'a> {
    /// Eval mode: no dropout, no noise, running BatchNorm statistics.
    pub fn eval() -> Self {
        Self { train: false, noise: None, sync: None }
    }

    /// Train mode drawing from `noise` (one stream per item of the batch).
    pub fn train(noise: &'a mut Streams) -> Self {
        Self { train: true, noise: Some(noise), sync: None }
    }

    /// The noise streams, or an error for a draw in a forward without them.
    pub fn noise(&mut self) -> Result<&mut Streams> {
        self.noise.as_deref_mut().ok_or_else(|| candle_core::Error::Msg("a training forward needs noise streams (Ctx::train)".into()))
    }
}

/// Sums over the ranks of a data-parallel run, for the layers whose training forward needs the
/// whole global batch (SyncBN; `train::dist` implements it).
pub trait CrossRank: Sync {
    /// Number of ranks.
    fn ranks(&self) -> usize;
    /// `t` summed over the ranks (every rank gets the same sum), differentiable: its backward
    /// is the same sum of the ranks' gradients (the adjoint of an all-reduce).
    fn sum(&self, t: &Tensor) -> Result<Tensor>;
}

/// The noise of one training batch, one ChaCha8 stream per item: the stream of the item at index
/// `i` of global step `step`'s batch is stream `step << 32 | i` of the run seed's key, so any split
/// of a global batch over ranks and micro-batches draws the same noise (issue 38). Each item takes
/// its draws in the order the model makes them (chunk noise, tau, then dropout masks layer by layer).
pub struct Streams(Vec<ChaCha8Rng>);

impl Streams {
    /// Items `first..first + n` of step `step`'s global batch in the run seeded `seed`.
    pub fn new(seed: u64, step: usize, first: usize, n: usize) -> Self {
        use rand::SeedableRng;
        let key = ChaCha8Rng::seed_from_u64(seed ^ 0x6e6f_6973_655f_7374);
        Self(
            (first..first + n)
                .map(|i| {
                    let mut r = key.clone();
                    r.set_stream(((step as u64) << 32) | i as u64);
                    r
                })
                .collect(),
        )
    }

    /// Items in the batch.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// One value per item, `f` drawing from the item's stream.
    pub fn each<T>(&mut self, f: impl FnMut(&mut ChaCha8Rng) -> T) -> Vec<T> {
        self.0.iter_mut().map(f).collect()
    }

    /// Standard normals [items, ..shape], item i's from stream i.
    pub fn randn(&mut self, shape: &[usize], device: &Device) -> Result<Tensor> {
        let n: usize = shape.iter().product();
        let v: Vec<f32> = self.0.iter_mut().flat_map(|r| (0..n).map(|_| StandardNormal.sample(&mut *r)).collect::<Vec<f32>>()).collect();
        Tensor::from_vec(v, [&[self.0.len()], shape].concat(), device)
    }

    /// Fills `buf`, an item-major tensor's values (its leading dimension is the items, or items
    /// times a factor, as `[B * T, ...]`): equal parts, part i from stream i.
    fn fill(&mut self, buf: &mut [u32]) -> Result<()> {
        let n = self.0.len();
        if n == 0 || !buf.len().is_multiple_of(n) {
            candle_core::bail!("{} noise values do not split over the batch's {n} items", buf.len());
        }
        for (part, r) in buf.chunks_mut(buf.len() / n).zip(&mut self.0) {
            r.fill(part);
        }
        Ok(())
    }
}

/// Standard-normal tensor from our seeded RNG (candle's CPU RNG cannot be seeded).
pub fn randn(rng: &mut ChaCha8Rng, shape: &[usize], device: &Device) -> Result<Tensor> {
    let n: usize = shape.iter().product();
    let v: Vec<f32> = (0..n).map(|_| StandardNormal.sample(&mut *rng)).collect();
    Tensor::from_vec(v, shape, device)
}

/// Inverted dropout with a mask from the items' noise streams; identity in eval mode or when `p == 0`.
pub fn dropout(x: &Tensor, p: f64, ctx: &mut Ctx) -> Result<Tensor> {
    if !ctx.train || p == 0.0 {
        return Ok(x.clone());
    }
    let mask = Tensor::from_vec(dropout_mask(x.elem_count(), p, ctx)?, x.dims(), x.device())?.to_dtype(x.dtype())?;
    x.mul(&mask)
}

/// `n` inverted-dropout multipliers (0 with probability `p`, else 1 / (1 - p)) of an item-major
/// tensor from the items' streams: one bulk fill of 32-bit draws, each dropped below p·2³² (one
/// f64 draw per element was 3 % of a paper step on one thread, issue 18).
fn dropout_mask(n: usize, p: f64, ctx: &mut Ctx) -> Result<Vec<f32>> {
    let keep = (1.0 / (1.0 - p)) as f32;
    let threshold = (p * 4_294_967_296.0).round() as u64;
    let mut bits = vec![0u32; n];
    ctx.noise()?.fill(&mut bits)?;
    Ok(bits.into_iter().map(|b| if u64::from(b) < threshold { 0.0 } else { keep }).collect())
}

/// Softmax over the last dimension from exp/sum (the max shift is detached; softmax is shift-invariant).
pub fn softmax(x: &Tensor) -> Result<Tensor> {
    if fused(x.device()) && x.elem_count() > 0 {
        return kernels::softmax_last_dim(x);
    }
    let shifted = x.broadcast_sub(&x.max_keepdim(D::Minus1)?.detach())?;
    let e = shifted.exp()?;
    e.broadcast_div(&e.sum_keepdim(D::Minus1)?)
}

/// Exact (erf) GELU, torch's `F.gelu` default (the fused kernel on CPU).
pub fn gelu(x: &Tensor) -> Result<Tensor> {
    if fused(x.device()) { kernels::gelu(x) } else { x.gelu_erf() }
}

/// ReLU (the fused kernel on CPU).
pub fn relu(x: &Tensor) -> Result<Tensor> {
    if fused(x.device()) { kernels::relu(x) } else { x.relu() }
}

/// relu(a + b), the residual join of ResNet's `BasicBlock` (one fused op on CPU).
pub fn add_relu(a: &Tensor, b: &Tensor) -> Result<Tensor> {
    if fused(a.device()) { kernels::add_relu(a, b) } else { (a + b)?.relu() }
}

/// log-softmax over the last dimension.
pub fn log_softmax(x: &Tensor) -> Result<Tensor> {
    let shifted = x.broadcast_sub(&x.max_keepdim(D::Minus1)?.detach())?;
    let lse = shifted.exp()?.sum_keepdim(D::Minus1)?.log()?;
    shifted.broadcast_sub(&lse)
}

/// Mean cross-entropy of `logits` [B, C] against integer `labels` [B] (u32).
pub fn cross_entropy(logits: &Tensor, labels: &Tensor) -> Result<Tensor> {
    let lp = log_softmax(logits)?;
    let picked = lp.gather(&labels.unsqueeze(1)?, 1)?;
    picked.mean_all()?.neg()
}

/// `y = x W^T + b`, PyTorch `nn.Linear` layout (`weight` [out, in]).
#[derive(Clone)]
pub struct Linear {
    pub weight: Tensor,
    pub bias: Option<Tensor>,
    /// An inference model's `weight` transposed once, on first use (see [`frozen_t`]).
    pub weight_t: OnceLock<Tensor>,
}

/// The transpose [in, out] of a frozen weight (not a variable: an inference model's, whose values
/// are set before its first forward and never change), made once into `cache`; None for trainable
/// weights. Batch-1 inference streams it through gemm without packing it per call (issue 39).
fn frozen_t<'a>(w: &Tensor, cache: &'a OnceLock<Tensor>) -> Result<Option<&'a Tensor>> {
    if w.is_variable() || !fused(w.device()) {
        return Ok(None);
    }
    if cache.get().is_none() {
        let _ = cache.set(w.t()?.contiguous()?);
    }
    Ok(cache.get())
}

/// How a new layer's parameters start.
#[derive(Clone, Copy, PartialEq)]
pub enum Init {
    /// PyTorch's default: U(-1/sqrt(fan_in), 1/sqrt(fan_in)) for weight and bias.
    Default,
    /// All zeros (adaLN-Zero modulation, DiT final layer).
    Zero,
}

impl Linear {
    pub fn new(b: &mut Builder, inp: usize, out: usize, init: Init) -> Result<Self> {
        let bound = 1.0 / (inp as f64).sqrt();
        let (weight, bias) = match init {
            Init::Default => (b.uniform("weight", &[out, inp], bound)?, b.uniform("bias", &[out], bound)?),
            Init::Zero => (b.constant("weight", &[out, inp], 0.0)?, b.constant("bias", &[out], 0.0)?),
        };
        Ok(Self::from_parts(weight, Some(bias)))
    }

    pub fn from_parts(weight: Tensor, bias: Option<Tensor>) -> Self {
        Self { weight, bias, weight_t: OnceLock::new() }
    }

    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        match (frozen_t(&self.weight, &self.weight_t)?, &self.bias) {
            (Some(wt), Some(b)) => linear_t(x, wt, b),
            _ => linear(x, &self.weight, self.bias.as_ref()),
        }
    }
}

/// [`linear`] with the weight given transposed, `wt` [in, out] (CPU; see [`frozen_t`]).
fn linear_t(x: &Tensor, wt: &Tensor, b: &Tensor) -> Result<Tensor> {
    let dims = x.dims().to_vec();
    let inp = *dims.last().expect("linear input has no dims");
    let y = kernels::linear_t(&x.reshape((x.elem_count() / inp, inp))?, wt, b)?;
    let mut out = dims;
    *out.last_mut().unwrap() = wt.dim(1)?;
    y.reshape(out)
}

/// Applies weight [out, in] (and bias) to the last dimension of `x`.
pub fn linear(x: &Tensor, w: &Tensor, b: Option<&Tensor>) -> Result<Tensor> {
    let dims = x.dims().to_vec();
    let inp = *dims.last().expect("linear input has no dims");
    let rows = x.elem_count() / inp;
    let x2 = x.reshape((rows, inp))?;
    let y = match b {
        Some(b) if fused(x.device()) => kernels::linear(&x2, w, b)?,
        Some(b) => badd(&kernels::matmul_t(&x2, w)?, b)?,
        None => kernels::matmul_t(&x2, w)?,
    };
    let mut out = dims;
    *out.last_mut().unwrap() = w.dim(0)?;
    y.reshape(out)
}

/// Layer normalisation over the last dimension, with or without affine parameters.
#[derive(Clone)]
pub struct LayerNorm {
    pub weight: Option<Tensor>,
    pub bias: Option<Tensor>,
    pub eps: f64,
}

impl LayerNorm {
    pub fn new(b: &mut Builder, dim: usize, eps: f64) -> Result<Self> {
        Ok(Self { weight: Some(b.constant("weight", &[dim], 1.0)?), bias: Some(b.constant("bias", &[dim], 0.0)?), eps })
    }

    /// `elementwise_affine=False` (DiT's adaLN norms).
    pub fn plain(eps: f64) -> Self {
        Self { weight: None, bias: None, eps }
    }

    /// adaLN: this norm of x [B, N, D], then [`modulate`] by per-item shift and scale [B, D]; one
    /// fused op on CPU for a plain norm.
    pub fn modulated(&self, x: &Tensor, shift: &Tensor, scale: &Tensor) -> Result<Tensor> {
        if fused(x.device()) && self.weight.is_none() && self.bias.is_none() && x.elem_count() > 0 {
            return kernels::adaln(x, shift, scale, self.eps);
        }
        modulate(&self.forward(x)?, shift, scale)
    }

    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let y = if fused(x.device()) && x.elem_count() > 0 {
            kernels::normalize_last_dim(x, self.eps)?
        } else {
            let mean = x.mean_keepdim(D::Minus1)?;
            let xc = x.broadcast_sub(&mean)?;
            let var = xc.sqr()?.mean_keepdim(D::Minus1)?;
            xc.broadcast_div(&(var + self.eps)?.sqrt()?)?
        };
        let y = if let Some(w) = &self.weight { bmul(&y, w)? } else { y };
        if let Some(b) = &self.bias { badd(&y, b) } else { Ok(y) }
    }
}

/// Keys and values split into heads [B, heads, M, d / heads] (see [`MultiheadAttention::memory_kv`]).
pub struct KeysValues {
    k: Tensor,
    v: Tensor,
}

/// The keys a query may not see in [`MultiheadAttention`].
#[derive(Clone, Copy)]
pub enum Mask<'a> {
    None,
    /// torch's `key_padding_mask` [B, Nk]: 1.0 where a key is padding.
    Padding(&'a Tensor),
    /// Query i sees keys 0..=i.
    Causal,
}

/// Multi-head attention with PyTorch `nn.MultiheadAttention` parameters (packed `in_proj_weight`).
#[derive(Clone)]
pub struct MultiheadAttention {
    pub in_proj_weight: Tensor,
    pub in_proj_bias: Tensor,
    pub out_proj: Linear,
    pub heads: usize,
    pub dropout: f64,
    /// An inference model's transposed projection slices (q, k, v, k+v, q+k+v), made on first use.
    pub proj_t: [OnceLock<Tensor>; 5],
}

impl MultiheadAttention {
    pub fn new(b: &mut Builder, dim: usize, heads: usize, dropout: f64) -> Result<Self> {
        // torch: xavier_uniform_ on in_proj_weight, zero in_proj_bias and out_proj.bias.
        let bound = (6.0 / (dim + 3 * dim) as f64).sqrt();
        let in_proj_weight = b.uniform("in_proj_weight", &[3 * dim, dim], bound)?;
        let in_proj_bias = b.constant("in_proj_bias", &[3 * dim], 0.0)?;
        let mut ob = b.pp("out_proj");
        let out_proj =
            Linear::from_parts(ob.uniform("weight", &[dim, dim], 1.0 / (dim as f64).sqrt())?, Some(ob.constant("bias", &[dim], 0.0)?));
        Ok(Self { in_proj_weight, in_proj_bias, out_proj, heads, dropout, proj_t: Default::default() })
    }

    /// Projection `i` (0: q, 1: k, 2: v) of `x`, or of `n` of them at once.
    fn proj(&self, x: &Tensor, i: usize, n: usize) -> Result<Tensor> {
        let d = x.dim(D::Minus1)?;
        let (w, b) = (self.in_proj_weight.narrow(0, i * d, n * d)?, self.in_proj_bias.narrow(0, i * d, n * d)?);
        let slot = match (i, n) {
            (0, 1) => 0,
            (1, 1) => 1,
            (2, 1) => 2,
            (1, 2) => 3,
            _ => 4,
        };
        if !self.in_proj_weight.is_variable() && fused(x.device()) {
            if self.proj_t[slot].get().is_none() {
                let _ = self.proj_t[slot].set(w.t()?.contiguous()?);
            }
            return linear_t(x, self.proj_t[slot].get().expect("set above"), &b);
        }
        linear(x, &w, Some(&b))
    }

    /// Self-attention: one matmul for q, k and v.
    pub fn self_attn(&self, x: &Tensor, mask: Mask, ctx: &mut Ctx) -> Result<Tensor> {
        let d = x.dim(D::Minus1)?;
        let qkv = self.proj(x, 0, 3)?;
        self.attend(&qkv.narrow(D::Minus1, 0, d)?, &qkv.narrow(D::Minus1, d, d)?, &qkv.narrow(D::Minus1, 2 * d, d)?, mask, ctx)
    }

    /// Cross-attention: queries from `x`, keys and values from `memory`.
    pub fn cross_attn(&self, x: &Tensor, memory: &Tensor, ctx: &mut Ctx) -> Result<Tensor> {
        self.cross_attn_kv(x, &self.memory_kv(memory)?, ctx)
    }

    /// The keys and values of `memory`: the part of cross-attention that sampling computes once
    /// per chunk (they do not depend on the flow time).
    pub fn memory_kv(&self, memory: &Tensor) -> Result<KeysValues> {
        let d = memory.dim(D::Minus1)?;
        let kv = self.proj(memory, 1, 2)?;
        Ok(KeysValues { k: kv.narrow(D::Minus1, 0, d)?, v: kv.narrow(D::Minus1, d, d)? })
    }

    /// Cross-attention to keys and values from [`Self::memory_kv`].
    pub fn cross_attn_kv(&self, x: &Tensor, kv: &KeysValues, ctx: &mut Ctx) -> Result<Tensor> {
        self.attend(&self.proj(x, 0, 1)?, &kv.k, &kv.v, Mask::None, ctx)
    }

    /// torch's general `forward(query, key, value, key_padding_mask)`: separate inputs for the q, k
    /// and v projections (ACT adds positions to queries and keys, not values).
    pub fn forward(&self, query: &Tensor, key: &Tensor, value: &Tensor, mask: Mask, ctx: &mut Ctx) -> Result<Tensor> {
        self.attend(&self.proj(query, 0, 1)?, &self.proj(key, 1, 1)?, &self.proj(value, 2, 1)?, mask, ctx)
    }

    /// Scaled dot-product attention of projected q [B, Nq, D] to k, v [B, Nk, D], then `out_proj`:
    /// on CPU the fused [`kernels::attention`], elsewhere primitive ops on [B, heads, N, D / heads].
    fn attend(&self, q: &Tensor, k: &Tensor, v: &Tensor, mask: Mask, ctx: &mut Ctx) -> Result<Tensor> {
        let ((b, nq, d), nk, h) = (q.dims3()?, k.dim(1)?, self.heads);
        let drop = (ctx.train && self.dropout > 0.0).then(|| dropout_mask(b * h * nq * nk, self.dropout, ctx)).transpose()?;
        let o = if fused(q.device()) {
            let mask = match mask {
                Mask::None => kernels::KeyMask::None,
                Mask::Padding(m) => {
                    kernels::KeyMask::Padding(m.flatten_all()?.to_dtype(DType::F32)?.to_vec1::<f32>()?.iter().map(|&x| x != 0.0).collect())
                }
                Mask::Causal => kernels::KeyMask::Causal,
            };
            kernels::attention(q, k, v, h, mask, drop)?
        } else {
            let split = |x: &Tensor| x.reshape((b, x.dim(1)?, h, d / h))?.transpose(1, 2)?.contiguous();
            let mut scores = (split(q)?.matmul(&split(k)?.t()?)? * (1.0 / ((d / h) as f64).sqrt()))?;
            let hidden = match mask {
                Mask::None => None,
                Mask::Padding(m) => Some(m.ne(0.0)?.reshape((b, 1, 1, nk))?),
                Mask::Causal => Some(Tensor::from_vec((0..nq * nk).map(|i| u8::from(i % nk > i / nk)).collect(), (nq, nk), q.device())?),
            };
            if let Some(hidden) = hidden {
                let neg = Tensor::full(f32::NEG_INFINITY, (), q.device())?.to_dtype(q.dtype())?.broadcast_as(scores.shape())?;
                scores = hidden.broadcast_as(scores.shape())?.where_cond(&neg, &scores)?;
            }
            let mut p = softmax(&scores)?;
            if let Some(m) = drop {
                p = p.mul(&Tensor::from_vec(m, p.dims(), p.device())?.to_dtype(p.dtype())?)?;
            }
            p.matmul(&split(v)?)?.transpose(1, 2)?.reshape((b, nq, d))?
        };
        self.out_proj.forward(&o)
    }
}

/// `fc1 → GELU → dropout → fc2`.
#[derive(Clone)]
pub struct Mlp {
    pub fc1: Linear,
    pub fc2: Linear,
    pub dropout: f64,
}

impl Mlp {
    /// `names` are the two sub-module names (`linear1`/`linear2` in torch's encoder layer, `fc1`/`fc2` in DiT).
    pub fn new(b: &mut Builder, names: [&str; 2], dim: usize, hidden: usize, dropout: f64) -> Result<Self> {
        Ok(Self {
            fc1: Linear::new(&mut b.pp(names[0]), dim, hidden, Init::Default)?,
            fc2: Linear::new(&mut b.pp(names[1]), hidden, dim, Init::Default)?,
            dropout,
        })
    }

    pub fn forward(&self, x: &Tensor, ctx: &mut Ctx) -> Result<Tensor> {
        let h = self.fc1.forward(x)?;
        let h = gelu(&h)?;
        let h = dropout(&h, self.dropout, ctx)?;
        self.fc2.forward(&h)
    }
}

/// Pre-norm transformer encoder layer, parameter-compatible with
/// `torch.nn.TransformerEncoderLayer(norm_first=True, activation="gelu", batch_first=True)`.
#[derive(Clone)]
pub struct EncoderLayer {
    pub self_attn: MultiheadAttention,
    pub mlp: Mlp,
    pub norm1: LayerNorm,
    pub norm2: LayerNorm,
    pub dropout: f64,
}

impl EncoderLayer {
    pub fn new(b: &mut Builder, dim: usize, ff: usize, heads: usize, dropout: f64) -> Result<Self> {
        Ok(Self {
            self_attn: MultiheadAttention::new(&mut b.pp("self_attn"), dim, heads, dropout)?,
            mlp: Mlp::new(b, ["linear1", "linear2"], dim, ff, dropout)?,
            norm1: LayerNorm::new(&mut b.pp("norm1"), dim, 1e-5)?,
            norm2: LayerNorm::new(&mut b.pp("norm2"), dim, 1e-5)?,
            dropout,
        })
    }

    pub fn forward(&self, x: &Tensor, ctx: &mut Ctx) -> Result<Tensor> {
        let a = self.self_attn.self_attn(&self.norm1.forward(x)?, Mask::None, ctx)?;
        let x = (x + dropout(&a, self.dropout, ctx)?)?;
        let m = self.mlp.forward(&self.norm2.forward(&x)?, ctx)?;
        &x + dropout(&m, self.dropout, ctx)?
    }
}

/// DiT's sinusoidal timestep features: `[cos(t f), sin(t f)]`, `f_i = max_period^(-i/half)`.
pub fn timestep_embedding(t: &Tensor, dim: usize, max_period: f64) -> Result<Tensor> {
    let half = dim / 2;
    let freqs: Vec<f32> = (0..half).map(|i| (-(max_period.ln()) * i as f64 / half as f64).exp() as f32).collect();
    let freqs = Tensor::from_vec(freqs, (1, half), t.device())?.to_dtype(t.dtype())?;
    let args = t.unsqueeze(1)?.broadcast_mul(&freqs)?;
    Tensor::cat(&[args.cos()?, args.sin()?], 1)
}

/// adaLN modulation: `x * (1 + scale) + shift`, with per-item shift/scale [B, d] broadcast over tokens.
pub fn modulate(x: &Tensor, shift: &Tensor, scale: &Tensor) -> Result<Tensor> {
    badd(&bmul(x, &(scale.unsqueeze(1)? + 1.0)?)?, &shift.unsqueeze(1)?)
}

/// 2-D convolution with PyTorch `nn.Conv2d` layout (`weight` [out, in, k, k], `bias` [out]).
#[derive(Clone)]
pub struct Conv2d {
    pub weight: Tensor,
    pub bias: Option<Tensor>,
    pub stride: usize,
    pub padding: usize,
}

impl Conv2d {
    pub fn new(b: &mut Builder, inp: usize, out: usize, k: usize, stride: usize, padding: usize) -> Result<Self> {
        let bound = 1.0 / ((inp * k * k) as f64).sqrt();
        Ok(Self { weight: b.uniform("weight", &[out, inp, k, k], bound)?, bias: Some(b.uniform("bias", &[out], bound)?), stride, padding })
    }

    /// Bias-free, torchvision ResNet init: `kaiming_normal_(mode="fan_out", nonlinearity="relu")`.
    pub fn kaiming(b: &mut Builder, inp: usize, out: usize, k: usize, stride: usize, padding: usize) -> Result<Self> {
        let std = (2.0 / (out * k * k) as f64).sqrt();
        Ok(Self { weight: b.normal("weight", &[out, inp, k, k], std)?, bias: None, stride, padding })
    }

    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        if fused(x.device()) {
            return kernels::conv2d(x, &self.weight, self.bias.as_ref(), self.stride, self.padding);
        }
        let y = x.conv2d(&self.weight, self.padding, self.stride, 1, 1)?;
        if let Some(b) = &self.bias { y.broadcast_add(&b.reshape((1, b.elem_count(), 1, 1))?) } else { Ok(y) }
    }
}

/// `nn.BatchNorm2d` (eps 1e-5, momentum 0.1): `weight`, `bias`, buffers `running_mean`,
/// `running_var`, `num_batches_tracked`. Train mode normalises with the batch statistics and
/// updates the running ones (unbiased variance, as torch); eval mode uses the running ones.
/// Frozen: always the running statistics, never updated, and `weight`/`bias` are buffers too
/// (torchvision's `FrozenBatchNorm2d`).
#[derive(Clone)]
pub struct BatchNorm2d {
    pub weight: Tensor,
    pub bias: Tensor,
    pub running_mean: Var,
    pub running_var: Var,
    pub num_batches_tracked: Var,
    pub frozen: bool,
    pub eps: f64,
    pub momentum: f64,
}

impl BatchNorm2d {
    pub fn new(b: &mut Builder, channels: usize, frozen: bool) -> Result<Self> {
        let (weight, bias) = if frozen {
            (
                b.buffer_constant("weight", &[channels], 1.0)?.as_tensor().detach(),
                b.buffer_constant("bias", &[channels], 0.0)?.as_tensor().detach(),
            )
        } else {
            (b.constant("weight", &[channels], 1.0)?, b.constant("bias", &[channels], 0.0)?)
        };
        let running_mean = b.buffer_constant("running_mean", &[channels], 0.0)?;
        let running_var = b.buffer_constant("running_var", &[channels], 1.0)?;
        let num_batches_tracked = b.buffer("num_batches_tracked", Tensor::new(0i64, &b.device)?)?;
        Ok(Self { weight, bias, running_mean, running_var, num_batches_tracked, frozen, eps: 1e-5, momentum: 0.1 })
    }

    /// torchvision's `FrozenBatchNorm2d` exactly: `weight`, `bias`, `running_mean`, `running_var`
    /// buffers and no `num_batches_tracked` (LeRobot's ACT backbone state dict).
    pub fn frozen_torchvision(b: &mut Builder, channels: usize) -> Result<Self> {
        let weight = b.buffer_constant("weight", &[channels], 1.0)?.as_tensor().detach();
        let bias = b.buffer_constant("bias", &[channels], 0.0)?.as_tensor().detach();
        let running_mean = b.buffer_constant("running_mean", &[channels], 0.0)?;
        let running_var = b.buffer_constant("running_var", &[channels], 1.0)?;
        // Never read or updated when frozen; not part of the state dict.
        let num_batches_tracked = Var::from_tensor(&Tensor::new(0i64, &b.device)?)?;
        Ok(Self { weight, bias, running_mean, running_var, num_batches_tracked, frozen: true, eps: 1e-5, momentum: 0.1 })
    }

    pub fn forward(&self, x: &Tensor, ctx: &Ctx) -> Result<Tensor> {
        let c = x.dim(1)?;
        let per_channel = |t: &Tensor| t.reshape((1, c, 1, 1));
        let n = (x.elem_count() / c) as f64;
        let (xc, var) = if ctx.train && !self.frozen {
            if let Some(sync) = ctx.sync.filter(|s| s.ranks() > 1) {
                // SyncBN: the global batch's mean, then its biased variance, from the ranks' sums.
                let n = n * sync.ranks() as f64;
                let mean = (sync.sum(&x.sum_keepdim((0, 2, 3))?)? / n)?;
                let xc = x.broadcast_sub(&mean)?;
                let var = (sync.sum(&xc.sqr()?.sum_keepdim((0, 2, 3))?)? / n)?;
                self.track(&mean.detach().flatten_all()?, &var.detach().flatten_all()?, n)?;
                (xc, var)
            } else if fused(x.device()) {
                let (y, mean, var) = kernels::batch_norm_train(x, &self.weight, &self.bias, self.eps)?;
                let stat = |v: Vec<f64>| Tensor::new(v, x.device())?.to_dtype(x.dtype());
                self.track(&stat(mean)?, &stat(var)?, n)?;
                return Ok(y);
            } else {
                let mean = x.mean_keepdim((0, 2, 3))?;
                let xc = x.broadcast_sub(&mean)?;
                let var = xc.sqr()?.mean_keepdim((0, 2, 3))?;
                self.track(&mean.detach().flatten_all()?, &var.detach().flatten_all()?, n)?;
                (xc, var)
            }
        } else {
            let rm = per_channel(&self.running_mean.as_tensor().detach())?;
            (x.broadcast_sub(&rm)?, per_channel(&self.running_var.as_tensor().detach())?)
        };
        let scale = (per_channel(&self.weight)?.broadcast_div(&(var + self.eps)?.sqrt()?))?;
        badd(&bmul(&xc, &scale)?, &per_channel(&self.bias)?)
    }

    /// Running statistics after a training batch of `n` values per channel with these batch
    /// mean and biased variance (torch keeps the unbiased variance).
    fn track(&self, mean: &Tensor, var: &Tensor, n: f64) -> Result<()> {
        let m = self.momentum;
        let rm = ((self.running_mean.as_tensor() * (1.0 - m))? + (mean * m)?)?;
        let rv = ((self.running_var.as_tensor() * (1.0 - m))? + ((var * (n / (n - 1.0).max(1.0)))? * m)?)?;
        self.running_mean.set(&rm)?;
        self.running_var.set(&rv)?;
        let count = self.num_batches_tracked.as_tensor().to_scalar::<i64>()?;
        self.num_batches_tracked.set(&Tensor::new(count + 1, self.num_batches_tracked.device())?)
    }
}

/// `nn.MaxPool2d(k, stride s, padding p)`: one op on the CPU, elsewhere from shifted strided views
/// (candle's `max_pool2d` backward is wrong, SPEC §6). Padding is -inf; the gradient goes to the first maximum of each
/// window in row-major order, as in torch.
pub fn max_pool2d(x: &Tensor, k: usize, s: usize, p: usize) -> Result<Tensor> {
    if fused(x.device()) {
        return kernels::max_pool2d(x, k, s, p);
    }
    // Separable: columns first, then rows, keeps torch's row-major tie-break.
    max_pool_dim(&max_pool_dim(x, 3, k, s, p)?, 2, k, s, p)
}

fn max_pool_dim(x: &Tensor, dim: usize, k: usize, s: usize, p: usize) -> Result<Tensor> {
    let len = x.dim(dim)?;
    if len + 2 * p < k || 2 * p > k {
        candle_core::bail!("max_pool2d: kernel {k} padding {p} does not fit size {len}");
    }
    let out = (len + 2 * p - k) / s + 1;
    // Padded length rows * s, viewed as [rows, s]: offset d is rows d/s.., column d%s.
    let rows = out + (k - 1) / s;
    let total = rows * s;
    let pad = |n: usize| -> Result<Tensor> {
        let mut shape = x.dims().to_vec();
        shape[dim] = n;
        Tensor::full(f32::NEG_INFINITY, shape, x.device())?.to_dtype(x.dtype())
    };
    let mut parts = Vec::new();
    if p > 0 {
        parts.push(pad(p)?);
    }
    parts.push(x.narrow(dim, 0, len.min(total - p))?);
    if total > p + len {
        parts.push(pad(total - p - len)?);
    }
    let mut shape = x.dims().to_vec();
    shape[dim] = rows;
    shape.insert(dim + 1, s);
    let split = Tensor::cat(&parts, dim)?.reshape(shape)?;
    let views = (0..k).map(|d| split.narrow(dim, d / s, out)?.narrow(dim + 1, d % s, 1)?.squeeze(dim + 1)).collect::<Result<Vec<_>>>()?;
    let mut max = views[0].detach();
    for v in &views[1..] {
        max = max.maximum(&v.detach())?;
    }
    let zero = max.zeros_like()?;
    let mut taken = zero.ne(&zero)?;
    let mut y: Option<Tensor> = None;
    for v in &views {
        let hit = v.detach().eq(&max)?;
        let term = hit.gt(&taken)?.where_cond(v, &zero)?;
        taken = taken.maximum(&hit)?;
        y = Some(match y {
            None => term,
            Some(acc) => (acc + term)?,
        });
    }
    Ok(y.expect("kernel >= 1"))
}

/// Lookup table, PyTorch `nn.Embedding` layout (`weight` [num, dim]).
#[derive(Clone)]
pub struct Embedding {
    pub weight: Tensor,
}

impl Embedding {
    pub fn forward(&self, ids: &Tensor) -> Result<Tensor> {
        self.weight.index_select(ids, 0)
    }
}

/// Reads a saved safetensors file into a map (tests, fixtures, analyses).
pub fn read_safetensors(path: &Path) -> anyhow::Result<std::collections::HashMap<String, Tensor>> {
    candle_core::safetensors::load(path, &Device::Cpu).with_context(|| format!("reading {}", path.display()))
}

/// Reads a state dict from a PyTorch `.pth`/`.pt` (zip + pickle) or a `.safetensors` file.
pub fn read_state_dict(path: &Path) -> anyhow::Result<std::collections::HashMap<String, Tensor>> {
    let file = path.display();
    anyhow::ensure!(path.is_file(), "{file}: no such file");
    let is_safetensors = path.extension().is_some_and(|e| e == "safetensors");
    if is_safetensors {
        candle_core::safetensors::load(path, &Device::Cpu).with_context(|| format!("{file}: not a readable safetensors file"))
    } else {
        let all = candle_core::pickle::read_all(path).with_context(|| format!("{file}: not a readable PyTorch state dict"))?;
        anyhow::ensure!(!all.is_empty(), "{file}: holds no tensors (expected a state dict)");
        Ok(all.into_iter().collect())
    }
}
