//! `lafm bench gemm`: GFLOP/s of the matrix products one training step of a preset runs (ResNet18's
//! im2col convolutions and the transformers' linears, each forward, input-gradient and
//! weight-gradient product), on the kernel the fused ops call; `bench/torch_gemm.py` times
//! `torch.matmul` on the same list (issue 18: "is gemm itself the limit?").

use std::fmt;
use std::time::Instant;

use candle_core::{Device, Tensor};
use serde::Serialize;

use super::{Stats, threads};
use crate::policy::Config;

/// One product `[m, k] @ [k, n]`, run `count` times per training step.
#[derive(Serialize, Clone)]
pub struct Product {
    pub name: String,
    pub m: usize,
    pub k: usize,
    pub n: usize,
    pub count: usize,
    /// With the process's kernel choice ([`crate::nn::isa`]).
    pub median_s: f64,
    /// On an AVX-512 host: the same product with every product forced to AVX2, and to AVX-512.
    pub avx2_s: Option<f64>,
    pub avx512_s: Option<f64>,
}

#[derive(Serialize)]
pub struct GemmReport {
    pub preset: String,
    pub batch_size: usize,
    pub threads: usize,
    /// The kernel choice and, with `auto`, the crossover measurement behind it.
    pub isa: Option<crate::nn::isa::Choice>,
    pub products: Vec<Product>,
}

/// Forward `x w`, input gradient `g wᵀ` and weight gradient `xᵀ g` of a `[rows, inp] → [rows, out]` map.
fn triple(name: &str, rows: usize, inp: usize, out: usize, count: usize) -> [Product; 3] {
    let p =
        |suffix: &str, m, k, n| Product { name: format!("{name} {suffix}"), m, k, n, count, median_s: 0.0, avx2_s: None, avx512_s: None };
    [p("fwd", rows, inp, out), p("dx", rows, out, inp), p("dw", inp, rows, out)]
}

/// The step's products: ResNet18 at the preset's image size on `batch` images per camera (one
/// camera, as `bench train`), then the encoder's and decoder's linears.
pub fn products(cfg: &Config, batch: usize) -> Vec<Product> {
    let m = &cfg.model;
    let s = m.backbone.image_size / 4; // after the stem's stride-2 conv and max pool
    let mut v = Vec::new();
    v.extend(triple("conv1 7x7", batch * (2 * s) * (2 * s), 3 * 49, 64, 1));
    // (spatial side, input channels, output channels) of each ResNet stage.
    for (i, (side, cin, cout)) in [(s, 64, 64), (s / 2, 64, 128), (s / 4, 128, 256), (s / 8, 256, 512)].into_iter().enumerate() {
        let rows = batch * side * side;
        v.extend(triple(&format!("layer{} 3x3 first", i + 1), rows, cin * 9, cout, 1));
        v.extend(triple(&format!("layer{} 3x3", i + 1), rows, cout * 9, cout, 3));
        if cin != cout {
            v.extend(triple(&format!("layer{} downsample", i + 1), rows, cin, cout, 1));
        }
    }
    let (d, ff) = (m.d_model, m.ff_dim);
    let enc = batch * (3 + (m.backbone.image_size / 32).pow(2));
    let dec = batch * m.horizon;
    v.extend(triple("encoder qkv+out", enc, d, d, 4 * m.enc_layers));
    v.extend(triple("encoder ff up", enc, d, ff, m.enc_layers));
    v.extend(triple("encoder ff down", enc, ff, d, m.enc_layers));
    v.extend(triple("decoder attn", dec, d, d, 6 * m.dec_layers));
    v.extend(triple("decoder cross k,v", enc, d, d, 2 * m.dec_layers));
    v.extend(triple("decoder ff up", dec, d, ff, m.dec_layers));
    v.extend(triple("decoder ff down", dec, ff, d, m.dec_layers));
    v
}

pub fn gemm(cfg: &Config, batch: usize, iterations: usize) -> anyhow::Result<GemmReport> {
    anyhow::ensure!(iterations > 0, "--iterations must be >= 1");
    use gemm_common::isa::{Mode, mode, set_mode};
    let isa = crate::nn::isa::ensure().clone().map_err(anyhow::Error::msg)?;
    let mut products = products(cfg, batch);
    let chosen = mode();
    for p in &mut products {
        let a = Tensor::randn(0f32, 1f32, (p.m, p.k), &Device::Cpu)?;
        let b = Tensor::randn(0f32, 1f32, (p.k, p.n), &Device::Cpu)?;
        let time = || -> candle_core::Result<f64> {
            a.matmul(&b)?;
            let t = (0..iterations)
                .map(|_| {
                    let t0 = Instant::now();
                    a.matmul(&b)?;
                    Ok(t0.elapsed().as_secs_f64())
                })
                .collect::<candle_core::Result<Vec<_>>>()?;
            Ok(Stats::new(t).median())
        };
        p.median_s = time()?;
        if crate::nn::isa::has_avx512() {
            set_mode(Mode::Avx2);
            p.avx2_s = Some(time()?);
            set_mode(Mode::Avx512);
            p.avx512_s = Some(time()?);
            set_mode(chosen);
        }
    }
    Ok(GemmReport { preset: cfg.preset.clone(), batch_size: batch, threads: threads(), isa: Some(isa), products })
}

/// Total seconds per step and GFLOP/s over all products.
pub fn totals(products: &[Product]) -> (f64, f64) {
    let s: f64 = products.iter().map(|p| p.median_s * p.count as f64).sum();
    let flop: f64 = products.iter().map(|p| 2.0 * (p.m * p.k * p.n * p.count) as f64).sum();
    (s, flop / s / 1e9)
}

impl fmt::Display for GemmReport {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        writeln!(f, "bench gemm preset={} batch={} threads={} (candle matmul on gemm)", self.preset, self.batch_size, self.threads)?;
        if let Some(c) = &self.isa {
            writeln!(f, "  kernels: {}", crate::nn::isa::describe())?;
            for (layout, m) in ["weight as stored", "weight pre-transposed"].iter().zip(&c.measured) {
                for (side, a, b) in m {
                    writeln!(
                        f,
                        "    probe, linear 512 -> 512, {layout}, {side:>3} rows: AVX2 {a:.3} ms, AVX-512 {b:.3} ms (AVX2 / AVX-512 {:.2})",
                        a / b
                    )?;
                }
            }
        }
        for p in &self.products {
            let gflops = 2.0 * (p.m * p.k * p.n) as f64 / p.median_s / 1e9;
            let per_kernel = match (p.avx2_s, p.avx512_s) {
                (Some(a), Some(b)) => format!("  AVX2 {:>8.3} ms  AVX-512 {:>8.3} ms", a * 1e3, b * 1e3),
                _ => String::new(),
            };
            writeln!(
                f,
                "  {:<26} {:>6} x {:>5} x {:>5}  x{:<3} {:>8.3} ms  {gflops:6.1} GFLOP/s{per_kernel}",
                p.name,
                p.m,
                p.k,
                p.n,
                p.count,
                p.median_s * 1e3
            )?;
        }
        let (s, gflops) = totals(&self.products);
        write!(f, "  total per step {s:.3} s, {gflops:.1} GFLOP/s")
    }
}
