//! `nn.BatchNorm2d` in training mode as one op: per-channel batch statistics over (B, H, W),
//! y = (x − mean) rstd w + b. Backward: dx = w rstd (g − mean(g) − x̂ mean(g x̂)), dw = Σ g x̂,
//! db = Σ g, the two sums in one pass and dx in a second.

use std::sync::{Arc, Mutex};

use candle_core::backend::BackendStorage;
use candle_core::{CpuStorage, CustomOp3, Layout, Result, Shape, Tensor, bail};
use rayon::prelude::*;

use super::{Real, data};

/// [B, C, H·W] of the input and each channel's (mean, 1 / sqrt(var + eps)).
#[derive(Clone)]
struct Stats {
    b: usize,
    c: usize,
    hw: usize,
    mean: Arc<Vec<f64>>,
    rstd: Arc<Vec<f64>>,
}

struct BatchNorm(Stats);
/// dx from (x, g, w); leaves (Σ g, Σ g x̂) per channel in `sums` for dw and db.
struct BatchNormBwd(Stats, Arc<Mutex<Vec<[f64; 2]>>>);

/// Each channel's (mean, biased variance) of x [B, C, H·W], two passes in f64.
fn channel_stats<T: Real>(x: &[T], b: usize, c: usize, hw: usize) -> Vec<(f64, f64)> {
    (0..c)
        .into_par_iter()
        .map(|ch| {
            let planes = || (0..b).flat_map(move |bi| x[(bi * c + ch) * hw..][..hw].iter().map(|v| v.d()));
            let n = (b * hw) as f64;
            let mean = planes().sum::<f64>() / n;
            (mean, planes().map(|v| (v - mean).powi(2)).sum::<f64>() / n)
        })
        .collect()
}

fn forward_impl<T: Real>(
    xs: &CpuStorage,
    xl: &Layout,
    ws: &CpuStorage,
    wl: &Layout,
    bs: &CpuStorage,
    bl: &Layout,
    st: &Stats,
) -> Result<(CpuStorage, Shape)> {
    let (x, w, bias) = (data::<T>(xs, xl, "batch_norm")?, data::<T>(ws, wl, "batch_norm")?, data::<T>(bs, bl, "batch_norm")?);
    let mut y = vec![T::default(); x.len()];
    y.par_chunks_mut(st.hw).zip(x.par_chunks(st.hw)).enumerate().for_each(|(plane, (yp, xp))| {
        let ch = plane % st.c;
        let (mean, scale, shift) = (st.mean[ch], st.rstd[ch] * w[ch].d(), bias[ch].d());
        for (o, &v) in yp.iter_mut().zip(xp) {
            *o = T::f((v.d() - mean) * scale + shift);
        }
    });
    Ok((T::store(y), xl.shape().clone()))
}

fn backward_impl<T: Real>(
    xs: &CpuStorage,
    xl: &Layout,
    gs: &CpuStorage,
    gl: &Layout,
    ws: &CpuStorage,
    wl: &Layout,
    op: &BatchNormBwd,
) -> Result<(CpuStorage, Shape)> {
    let (x, g, w) = (data::<T>(xs, xl, "batch_norm bwd")?, data::<T>(gs, gl, "batch_norm bwd")?, data::<T>(ws, wl, "batch_norm bwd")?);
    let st = &op.0;
    let sums: Vec<[f64; 2]> = (0..st.c)
        .into_par_iter()
        .map(|ch| {
            let (mut sg, mut sgx) = (0.0, 0.0);
            for bi in 0..st.b {
                let at = (bi * st.c + ch) * st.hw;
                for (&xv, &gv) in x[at..at + st.hw].iter().zip(&g[at..at + st.hw]) {
                    sg += gv.d();
                    sgx += gv.d() * (xv.d() - st.mean[ch]) * st.rstd[ch];
                }
            }
            [sg, sgx]
        })
        .collect();
    let n = (st.b * st.hw) as f64;
    let mut dx = vec![T::default(); x.len()];
    dx.par_chunks_mut(st.hw).zip(x.par_chunks(st.hw).zip(g.par_chunks(st.hw))).enumerate().for_each(|(plane, (dp, (xp, gp)))| {
        let ch = plane % st.c;
        let (mean, rstd, [sg, sgx]) = (st.mean[ch], st.rstd[ch], sums[ch]);
        let k = w[ch].d() * rstd;
        for ((d, &xv), &gv) in dp.iter_mut().zip(xp).zip(gp) {
            *d = T::f(k * (gv.d() - sg / n - (xv.d() - mean) * rstd * sgx / n));
        }
    });
    *op.1.lock().expect("batch_norm sums") = sums;
    Ok((T::store(dx), xl.shape().clone()))
}

impl CustomOp3 for BatchNorm {
    op3_fwd!("batch-norm", |op, s1, l1, s2, l2, s3, l3| forward_impl(s1, l1, s2, l2, s3, l3, &op.0));

    fn bwd(
        &self,
        x: &Tensor,
        w: &Tensor,
        _b: &Tensor,
        _res: &Tensor,
        g: &Tensor,
    ) -> Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let sums = Arc::new(Mutex::new(Vec::new()));
        let dx = x.apply_op3_no_bwd(&g.contiguous()?, w, &BatchNormBwd(self.0.clone(), sums.clone()))?;
        let sums = std::mem::take(&mut *sums.lock().expect("batch_norm sums"));
        let col = |i: usize| Tensor::from_iter(sums.iter().map(|s| s[i]), w.device())?.to_dtype(w.dtype());
        Ok((Some(dx), Some(col(1)?), Some(col(0)?)))
    }
}

impl CustomOp3 for BatchNormBwd {
    op3_fwd!("batch-norm-bwd", |op, s1, l1, s2, l2, s3, l3| backward_impl(s1, l1, s2, l2, s3, l3, op));
}

/// Training-mode BatchNorm of x [B, C, H, W] with weight and bias [C] (CPU tensors; see
/// [`crate::nn::BatchNorm2d`]): the output and each channel's batch mean and biased variance.
pub fn batch_norm_train(x: &Tensor, w: &Tensor, b: &Tensor, eps: f64) -> Result<(Tensor, Vec<f64>, Vec<f64>)> {
    let (bsz, c, h, wd) = x.dims4()?;
    if w.dims() != [c] || b.dims() != [c] {
        bail!("batch_norm: weight {:?} and bias {:?} do not fit input {:?}", w.dims(), b.dims(), x.dims());
    }
    let x = x.contiguous()?;
    let (mean, var): (Vec<f64>, Vec<f64>) = {
        let (s, l) = x.storage_and_layout();
        let candle_core::Storage::Cpu(s) = &*s else { bail!("batch_norm: not a CPU tensor") };
        let stats = match s {
            CpuStorage::F32(_) => channel_stats(data::<f32>(s, l, "batch_norm")?, bsz, c, h * wd),
            CpuStorage::F64(_) => channel_stats(data::<f64>(s, l, "batch_norm")?, bsz, c, h * wd),
            other => bail!("batch_norm: unsupported dtype {:?}", other.dtype()),
        };
        stats.into_iter().unzip()
    };
    let rstd = var.iter().map(|v| 1.0 / (v + eps).sqrt()).collect();
    let st = Stats { b: bsz, c, hw: h * wd, mean: Arc::new(mean.clone()), rstd: Arc::new(rstd) };
    Ok((x.apply_op3(&w.contiguous()?, &b.contiguous()?, BatchNorm(st))?, mean, var))
}
