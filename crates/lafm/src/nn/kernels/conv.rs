//! 2-D convolution (dilation 1, groups 1) as one op with its own backward: the image unfolded
//! kernel-offset-major (colsᵀ [C·k·k, B·Ho·Wo], so each output row is a contiguous run of an input
//! row), one gemm with the weight, and the result laid out as [B, O, Ho, Wo]. Backward:
//! dW = gᵀ cols, dcolsᵀ = Wᵀ gᵀ folded back onto the image; colsᵀ is rebuilt from x, not kept.

use candle_core::backend::BackendStorage;
use candle_core::{CpuStorage, CustomOp2, Layout, Result, Shape, Tensor, bail};
use rayon::prelude::*;

use super::{Real, View, data, mm_par};

/// Geometry of a square-kernel convolution on [B, C, H, W].
#[derive(Clone, Copy)]
struct Geom {
    b: usize,
    c: usize,
    h: usize,
    w: usize,
    k: usize,
    stride: usize,
    pad: usize,
    ho: usize,
    wo: usize,
}

impl Geom {
    /// Rows of colsᵀ: (c, ky, kx).
    fn rows(&self) -> usize {
        self.c * self.k * self.k
    }

    /// Columns of colsᵀ: (b, oy, ox).
    fn cols(&self) -> usize {
        self.b * self.ho * self.wo
    }

    /// The input row of output row `oy` at kernel row `ky`, if inside the image.
    fn iy(&self, oy: usize, ky: usize) -> Option<usize> {
        (oy * self.stride + ky).checked_sub(self.pad).filter(|&y| y < self.h)
    }

    /// The output columns `ox` whose input column `ox·stride + kx − pad` is inside the image.
    fn ox_range(&self, kx: usize) -> std::ops::Range<usize> {
        let lo = self.pad.saturating_sub(kx).div_ceil(self.stride);
        let hi = if self.w + self.pad > kx { ((self.w + self.pad - kx - 1) / self.stride + 1).min(self.wo) } else { 0 };
        lo.min(hi)..hi
    }
}

/// [B, C, H, W] → colsᵀ [C·k·k, B·Ho·Wo], zero outside the image.
fn unfold<T: Real>(x: &[T], g: Geom) -> Vec<T> {
    let mut dst = vec![T::default(); g.rows() * g.cols()];
    dst.par_chunks_mut(g.cols()).enumerate().for_each(|(r, row)| {
        let (c, ky, kx) = (r / (g.k * g.k), r / g.k % g.k, r % g.k);
        let xs = g.ox_range(kx);
        if xs.is_empty() {
            return;
        }
        let ix0 = xs.start * g.stride + kx - g.pad;
        for bi in 0..g.b {
            for oy in 0..g.ho {
                let Some(iy) = g.iy(oy, ky) else { continue };
                let line = &x[((bi * g.c + c) * g.h + iy) * g.w..][..g.w];
                let out = &mut row[(bi * g.ho + oy) * g.wo..][..g.wo];
                if g.stride == 1 {
                    out[xs.clone()].copy_from_slice(&line[ix0..ix0 + xs.len()]);
                } else {
                    for (i, o) in out[xs.clone()].iter_mut().enumerate() {
                        *o = line[ix0 + i * g.stride];
                    }
                }
            }
        }
    });
    dst
}

/// The adjoint of [`unfold`]: adds colsᵀ back onto [B, C, H, W].
fn fold<T: Real>(cols: &[T], g: Geom) -> Vec<T> {
    let mut dst = vec![T::default(); g.b * g.c * g.h * g.w];
    dst.par_chunks_mut(g.h * g.w).enumerate().for_each(|(plane, img)| {
        let (bi, c) = (plane / g.c, plane % g.c);
        for ky in 0..g.k {
            for kx in 0..g.k {
                let row = &cols[((c * g.k + ky) * g.k + kx) * g.cols()..][..g.cols()];
                let xs = g.ox_range(kx);
                if xs.is_empty() {
                    continue;
                }
                let ix0 = xs.start * g.stride + kx - g.pad;
                for oy in 0..g.ho {
                    let Some(iy) = g.iy(oy, ky) else { continue };
                    let src = &row[(bi * g.ho + oy) * g.wo..][xs.clone()];
                    let line = &mut img[iy * g.w..][..g.w];
                    for (i, &v) in src.iter().enumerate() {
                        line[ix0 + i * g.stride] += v;
                    }
                }
            }
        }
    });
    dst
}

/// [O, B·P] ↔ [B, O, P] (P = Ho·Wo), in either direction.
fn swap_batch<T: Real>(src: &[T], b: usize, o: usize, p: usize, to_batch_major: bool) -> Vec<T> {
    let mut dst = vec![T::default(); src.len()];
    dst.par_chunks_mut(p.max(1)).enumerate().for_each(|(i, run)| {
        // Destination run i is (b, o) when batch-major, else (o, b).
        let (bi, oi) = if to_batch_major { (i / o, i % o) } else { (i % b, i / b) };
        let s = if to_batch_major { (oi * b + bi) * p } else { (bi * o + oi) * p };
        run.copy_from_slice(&src[s..s + p]);
    });
    dst
}

/// y [B, O, Ho, Wo] = conv(x, w).
struct Conv(Geom);
/// dx from (g, w).
struct ConvInputGrad(Geom);
/// dw from (x, g).
struct ConvWeightGrad(Geom);

fn conv_impl<T: Real>(xs: &CpuStorage, xl: &Layout, ws: &CpuStorage, wl: &Layout, g: Geom) -> Result<(CpuStorage, Shape)> {
    let (x, w) = (data::<T>(xs, xl, "conv2d")?, data::<T>(ws, wl, "conv2d")?);
    let (o, k, n) = (w.len() / g.rows(), g.rows(), g.cols());
    let cols = unfold(x, g);
    let mut yt = vec![T::default(); o * n];
    mm_par(o, n, k, &mut yt, View::dense(n, false), w, View::dense(k, false), &cols, View::dense(n, false));
    Ok((T::store(swap_batch(&yt, g.b, o, g.ho * g.wo, true)), Shape::from((g.b, o, g.ho, g.wo))))
}

fn input_grad_impl<T: Real>(gs: &CpuStorage, gl: &Layout, ws: &CpuStorage, wl: &Layout, g: Geom) -> Result<(CpuStorage, Shape)> {
    let (dy, w) = (data::<T>(gs, gl, "conv2d bwd")?, data::<T>(ws, wl, "conv2d bwd")?);
    let (o, k, n) = (w.len() / g.rows(), g.rows(), g.cols());
    let gt = swap_batch(dy, g.b, o, g.ho * g.wo, false);
    let mut dcols = vec![T::default(); k * n];
    mm_par(k, n, o, &mut dcols, View::dense(n, false), w, View::dense(k, true), &gt, View::dense(n, false));
    Ok((T::store(fold(&dcols, g)), Shape::from((g.b, g.c, g.h, g.w))))
}

fn weight_grad_impl<T: Real>(xs: &CpuStorage, xl: &Layout, gs: &CpuStorage, gl: &Layout, g: Geom) -> Result<(CpuStorage, Shape)> {
    let (x, dy) = (data::<T>(xs, xl, "conv2d bwd")?, data::<T>(gs, gl, "conv2d bwd")?);
    let (k, n) = (g.rows(), g.cols());
    let o = dy.len() / n;
    let gt = swap_batch(dy, g.b, o, g.ho * g.wo, false);
    let cols = unfold(x, g);
    let mut dw = vec![T::default(); o * k];
    mm_par(o, k, n, &mut dw, View::dense(k, false), &gt, View::dense(n, false), &cols, View::dense(n, true));
    Ok((T::store(dw), Shape::from((o, g.c, g.k, g.k))))
}

impl CustomOp2 for Conv {
    op2_fwd!("conv2d", |op, s1, l1, s2, l2| conv_impl(s1, l1, s2, l2, op.0));

    fn bwd(&self, x: &Tensor, w: &Tensor, _res: &Tensor, g: &Tensor) -> Result<(Option<Tensor>, Option<Tensor>)> {
        let g = g.contiguous()?;
        // The image itself (the first layer's input) needs no gradient.
        let dx = if x.track_op() { Some(g.apply_op2_no_bwd(w, &ConvInputGrad(self.0))?) } else { None };
        Ok((dx, Some(x.apply_op2_no_bwd(&g, &ConvWeightGrad(self.0))?)))
    }
}

impl CustomOp2 for ConvInputGrad {
    op2_fwd!("conv2d-input-grad", |op, s1, l1, s2, l2| input_grad_impl(s1, l1, s2, l2, op.0));
}

impl CustomOp2 for ConvWeightGrad {
    op2_fwd!("conv2d-weight-grad", |op, s1, l1, s2, l2| weight_grad_impl(s1, l1, s2, l2, op.0));
}

/// 2-D convolution of x [B, C, H, W] with w [O, C, k, k] (CPU tensors; see [`crate::nn::Conv2d`]);
/// `bias` is added per output channel.
pub fn conv2d(x: &Tensor, w: &Tensor, bias: Option<&Tensor>, stride: usize, pad: usize) -> Result<Tensor> {
    let (b, c, h, wd) = x.dims4()?;
    let (o, wc, k, k2) = w.dims4()?;
    if wc != c || k != k2 || stride == 0 {
        bail!("conv2d: weight {:?} with stride {stride} does not fit input {:?}", w.dims(), x.dims());
    }
    if h + 2 * pad < k || wd + 2 * pad < k {
        bail!("conv2d: kernel {k} larger than padded input {:?}", x.dims());
    }
    let g = Geom { b, c, h, w: wd, k, stride, pad, ho: (h + 2 * pad - k) / stride + 1, wo: (wd + 2 * pad - k) / stride + 1 };
    let y = x.contiguous()?.apply_op2(&w.contiguous()?, Conv(g))?;
    match bias {
        Some(bias) => &y + super::expand(&bias.reshape((1, o, 1, 1))?, y.dims())?,
        None => Ok(y),
    }
}
