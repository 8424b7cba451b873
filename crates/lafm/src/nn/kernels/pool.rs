//! `nn.MaxPool2d` as one op: each output takes the first maximum of its window in row-major order
//! (NaN wins, as in torch), padding counts as -inf; the backward sends the gradient to that cell.

use candle_core::backend::BackendStorage;
use candle_core::{CpuStorage, CustomOp1, CustomOp2, Layout, Result, Shape, Tensor, bail};
use rayon::prelude::*;

use super::{Real, data};

/// Kernel, stride, padding and the input's [B·C, H, W].
#[derive(Clone, Copy)]
struct Pool {
    k: usize,
    s: usize,
    p: usize,
    planes: usize,
    h: usize,
    w: usize,
}

impl Pool {
    fn out(&self, len: usize) -> usize {
        (len + 2 * self.p - self.k) / self.s + 1
    }

    /// Index within the plane of the first maximum of output (oy, ox)'s window.
    fn argmax<T: Real>(&self, plane: &[T], oy: usize, ox: usize) -> usize {
        let (mut best, mut at) = (None::<T>, 0);
        for ky in 0..self.k {
            let Some(iy) = (oy * self.s + ky).checked_sub(self.p).filter(|&y| y < self.h) else { continue };
            for kx in 0..self.k {
                let Some(ix) = (ox * self.s + kx).checked_sub(self.p).filter(|&x| x < self.w) else { continue };
                let v = plane[iy * self.w + ix];
                let nan = v.partial_cmp(&v).is_none();
                if best.is_none_or(|b| nan || v > b) {
                    (best, at) = (Some(v), iy * self.w + ix);
                    if nan {
                        return at;
                    }
                }
            }
        }
        at
    }
}

struct MaxPool(Pool);
struct MaxPoolBwd(Pool);

fn max_pool_impl<T: Real>(s: &CpuStorage, l: &Layout, p: Pool) -> Result<(CpuStorage, Shape)> {
    let x = data::<T>(s, l, "max_pool2d")?;
    let (ho, wo) = (p.out(p.h), p.out(p.w));
    let mut y = vec![T::default(); p.planes * ho * wo];
    y.par_chunks_mut(ho * wo).zip(x.par_chunks(p.h * p.w)).for_each(|(yp, xp)| {
        for (i, o) in yp.iter_mut().enumerate() {
            *o = xp[p.argmax(xp, i / wo, i % wo)];
        }
    });
    let mut dims = l.dims().to_vec();
    dims[2..].copy_from_slice(&[ho, wo]);
    Ok((T::store(y), Shape::from(dims)))
}

fn max_pool_bwd_impl<T: Real>(xs: &CpuStorage, xl: &Layout, gs: &CpuStorage, gl: &Layout, p: Pool) -> Result<(CpuStorage, Shape)> {
    let (x, g) = (data::<T>(xs, xl, "max_pool2d bwd")?, data::<T>(gs, gl, "max_pool2d bwd")?);
    let (ho, wo) = (p.out(p.h), p.out(p.w));
    let mut dx = vec![T::default(); x.len()];
    dx.par_chunks_mut(p.h * p.w).zip(x.par_chunks(p.h * p.w).zip(g.par_chunks(ho * wo))).for_each(|(dp, (xp, gp))| {
        for (i, &gv) in gp.iter().enumerate() {
            dp[p.argmax(xp, i / wo, i % wo)] += gv;
        }
    });
    Ok((T::store(dx), xl.shape().clone()))
}

op1!(MaxPool, "max-pool2d", |s, l, op| max_pool_impl(s, l, op.0), |arg, _res, grad, op| arg
    .apply_op2_no_bwd(&grad.contiguous()?, &MaxPoolBwd(op.0))?);

op2!(MaxPoolBwd, "max-pool2d-bwd", |s1, l1, s2, l2, op| max_pool_bwd_impl(s1, l1, s2, l2, op.0));

/// `nn.MaxPool2d(k, stride s, padding p)` of x [B, C, H, W] (CPU tensors; see [`crate::nn::max_pool2d`]).
pub fn max_pool2d(x: &Tensor, k: usize, s: usize, p: usize) -> Result<Tensor> {
    let (b, c, h, w) = x.dims4()?;
    if s == 0 || h + 2 * p < k || w + 2 * p < k || 2 * p > k {
        bail!("max_pool2d: kernel {k} stride {s} padding {p} does not fit {:?}", x.dims());
    }
    x.contiguous()?.apply_op1(MaxPool(Pool { k, s, p, planes: b * c, h, w }))
}
