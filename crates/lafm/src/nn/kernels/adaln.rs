//! DiT's adaLN modulation of a plain LayerNorm as one op (issue 18): y = x̂ ⊙ (1 + scale) + shift
//! with x̂ = (x − mean) / sqrt(var + eps) over the last dim of x [B, N, D] and per-item shift,
//! scale [B, D], instead of the norm, `scale + 1`, two unsqueezes, two broadcasts, a product and a sum.

use candle_core::backend::BackendStorage;
use candle_core::{CpuStorage, CustomOp3, Layout, Result, Shape, Storage, Tensor, bail};
use rayon::prelude::*;

use super::{Real, data, norm_stats};

struct AdaLn(f64);

/// The backward of [`AdaLn`] on (x, shift, scale) and the output gradient: [dx | dshift | dscale].
struct AdaLnBwd {
    eps: f64,
    g: Tensor,
}

/// Rows of a [B, D] argument (a view with unit stride along D, e.g. a chunk of the adaLN output).
fn rows<'a, T: Real>(s: &'a CpuStorage, l: &Layout, b: usize, d: usize) -> Result<impl Fn(usize) -> &'a [T] + Sync> {
    let Some(data) = T::slice(s) else { bail!("adaln: unsupported dtype {:?}", s.dtype()) };
    if l.dims() != [b, d] || (d > 1 && l.stride()[1] != 1) {
        bail!("adaln: shift/scale {:?} (strides {:?}) for {b} items of {d}", l.dims(), l.stride());
    }
    let (start, sb) = (l.start_offset(), l.stride()[0]);
    Ok(move |i: usize| &data[start + i * sb..][..d])
}

fn adaln_impl<T: Real>(
    op: &AdaLn,
    xs: &CpuStorage,
    xl: &Layout,
    ss: &CpuStorage,
    sl: &Layout,
    cs: &CpuStorage,
    cl: &Layout,
) -> Result<(CpuStorage, Shape)> {
    let (b, n, d) = xl.shape().dims3()?;
    let (x, shift, scale) = (data::<T>(xs, xl, "adaln")?, rows::<T>(ss, sl, b, d)?, rows::<T>(cs, cl, b, d)?);
    let mut y = vec![T::default(); x.len()];
    y.par_chunks_mut((n * d).max(1)).zip(x.par_chunks((n * d).max(1))).enumerate().for_each(|(i, (yb, xb))| {
        let (sh, sc) = (shift(i), scale(i));
        for (yr, xr) in yb.chunks_mut(d.max(1)).zip(xb.chunks(d.max(1))) {
            let (mean, rstd) = norm_stats(xr, op.0);
            for (((o, &v), &s), &c) in yr.iter_mut().zip(xr).zip(sh).zip(sc) {
                *o = T::f((v.d() - mean) * rstd * (1.0 + c.d()) + s.d());
            }
        }
    });
    Ok((T::store(y), Shape::from((b, n, d))))
}

/// dshift = Σ_n g, dscale = Σ_n g ⊙ x̂, dx = the LayerNorm backward of g ⊙ (1 + scale).
fn adaln_bwd_impl<T: Real>(
    op: &AdaLnBwd,
    xs: &CpuStorage,
    xl: &Layout,
    _ss: &CpuStorage,
    _sl: &Layout,
    cs: &CpuStorage,
    cl: &Layout,
) -> Result<(CpuStorage, Shape)> {
    let (b, n, d) = xl.shape().dims3()?;
    let (x, scale) = (data::<T>(xs, xl, "adaln bwd")?, rows::<T>(cs, cl, b, d)?);
    let (gs, gl) = op.g.storage_and_layout();
    let Storage::Cpu(gs) = &*gs else { bail!("adaln: CPU tensors only") };
    let g = data::<T>(gs, gl, "adaln bwd")?;
    if gl.dims() != xl.dims() {
        bail!("adaln bwd: gradient {:?} for output {:?}", gl.dims(), xl.dims());
    }
    let mut all = vec![T::default(); b * (n + 2) * d];
    let (dx, rest) = all.split_at_mut(b * n * d);
    let (dshift, dscale) = rest.split_at_mut(b * d);
    let (c, r) = ((n * d).max(1), d.max(1));
    dx.par_chunks_mut(c).zip(dshift.par_chunks_mut(r).zip(dscale.par_chunks_mut(r))).enumerate().for_each(|(i, (dxb, (dsh, dsc)))| {
        let sc = scale(i);
        let at = i * n * d;
        for (t, dxr) in dxb.chunks_mut(r).enumerate() {
            let (xr, gr) = (&x[at + t * d..][..d], &g[at + t * d..][..d]);
            let (mean, rstd) = norm_stats(xr, op.eps);
            let (mut gm, mut gy) = (0.0, 0.0);
            for ((((&xv, &gv), &c), s), k) in xr.iter().zip(gr).zip(sc).zip(dsh.iter_mut()).zip(dsc.iter_mut()) {
                let (xh, gv) = ((xv.d() - mean) * rstd, gv.d());
                *s = T::f(s.d() + gv);
                *k = T::f(k.d() + gv * xh);
                let gs = gv * (1.0 + c.d());
                gm += gs;
                gy += gs * xh;
            }
            let (gm, gy) = (gm / d as f64, gy / d as f64);
            for (((o, &xv), &gv), &c) in dxr.iter_mut().zip(xr).zip(gr).zip(sc) {
                let xh = (xv.d() - mean) * rstd;
                *o = T::f(rstd * (gv.d() * (1.0 + c.d()) - gm - xh * gy));
            }
        }
    });
    Ok((T::store(all), Shape::from(b * (n + 2) * d)))
}

impl CustomOp3 for AdaLn {
    op3_fwd!("adaln", |op, s1, l1, s2, l2, s3, l3| adaln_impl(op, s1, l1, s2, l2, s3, l3));

    fn bwd(
        &self,
        x: &Tensor,
        shift: &Tensor,
        scale: &Tensor,
        _res: &Tensor,
        g: &Tensor,
    ) -> Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let all = x.apply_op3_no_bwd(shift, scale, &AdaLnBwd { eps: self.0, g: g.contiguous()? })?;
        let (nx, ns) = (x.elem_count(), shift.elem_count());
        let part = |at: usize, t: &Tensor| all.narrow(0, at, t.elem_count())?.reshape(t.dims());
        Ok((Some(part(0, x)?), Some(part(nx, shift)?), Some(part(nx + ns, scale)?)))
    }
}

impl CustomOp3 for AdaLnBwd {
    op3_fwd!("adaln-bwd", |op, s1, l1, s2, l2, s3, l3| adaln_bwd_impl(op, s1, l1, s2, l2, s3, l3));
}

/// `(x − mean) / sqrt(var + eps) ⊙ (1 + scale) + shift` over the last dim of x [B, N, D], shift
/// and scale [B, D] (CPU only; see [`crate::nn::LayerNorm::modulated`]).
pub fn adaln(x: &Tensor, shift: &Tensor, scale: &Tensor, eps: f64) -> Result<Tensor> {
    let unit = |t: &Tensor| if t.rank() == 2 && t.stride()[1] == 1 { Ok(t.clone()) } else { t.contiguous() };
    x.contiguous()?.apply_op3(&unit(shift)?, &unit(scale)?, AdaLn(eps))
}
