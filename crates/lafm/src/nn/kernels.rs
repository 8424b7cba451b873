//! Fused CPU kernels with their own backward (candle `CustomOp`s), for the ops whose composition
//! from primitive ops dominated the training profile (issue 9): broadcasts (candle reduces their
//! gradient over non-last dims with two divisions per element), convolution (candle's conv
//! backward is a direct transposed convolution), softmax, layer norm, GELU, linear layers,
//! attention, adaLN and ReLU (issues 9, 18). Each op has a finite-difference test in
//! `tests/gradcheck.rs`. On other devices the callers in `nn` use the primitive-op compositions.

use candle_core::backend::BackendStorage;
use candle_core::{CpuStorage, CustomOp1, CustomOp2, CustomOp3, Layout, Result, Shape, Tensor, bail};
use rayon::prelude::*;

/// The float types the kernels run on (f32 for models, f64 for the gradient checks).
pub trait Real: Copy + Send + Sync + Default + PartialOrd + std::ops::AddAssign + 'static {
    fn f(v: f64) -> Self;
    fn d(self) -> f64;
    fn slice(s: &CpuStorage) -> Option<&[Self]>;
    fn store(v: Vec<Self>) -> CpuStorage;
    /// Exact (erf) GELU, x Φ(x).
    fn gelu(self) -> Self;
    /// Its derivative Φ(x) + x φ(x).
    fn gelu_grad(self) -> Self;
    /// e^x for x ≤ 0 (softmax after the max shift); NaN stays NaN.
    fn exp_nonpos(self) -> Self;
    fn add(self, o: Self) -> Self;
    fn mul(self, o: Self) -> Self;
}

macro_rules! real {
    ($t:ty, $variant:ident, $gelu:path, $gelu_grad:path, $exp:path) => {
        impl Real for $t {
            fn f(v: f64) -> Self {
                v as $t
            }
            fn d(self) -> f64 {
                self as f64
            }
            fn slice(s: &CpuStorage) -> Option<&[Self]> {
                match s {
                    CpuStorage::$variant(v) => Some(v),
                    _ => None,
                }
            }
            fn store(v: Vec<Self>) -> CpuStorage {
                CpuStorage::$variant(v)
            }
            #[inline(always)]
            fn gelu(self) -> Self {
                $gelu(self)
            }
            #[inline(always)]
            fn gelu_grad(self) -> Self {
                $gelu_grad(self)
            }
            #[inline(always)]
            fn exp_nonpos(self) -> Self {
                $exp(self)
            }
            fn add(self, o: Self) -> Self {
                self + o
            }
            fn mul(self, o: Self) -> Self {
                self * o
            }
        }
    };
}
real!(f32, F32, gelu_f32, gelu_grad_f32, exp_nonpos_f32);
real!(f64, F64, gelu_f64, gelu_grad_f64, f64::exp);

/// e^x for x ≤ 0 in f32 without a libm call, so that loops over it vectorise: Cephes' `expf`
/// (x = n ln2 + r, a degree-6 polynomial in r, 2^n from the exponent bits; ~1 ulp); 0 below
/// the smallest normal, NaN stays NaN.
#[inline(always)]
fn exp_nonpos_f32(x: f32) -> f32 {
    const LOW: f32 = -87.336_54; // ln(2^-126)
    const ROUND: f32 = 12_582_912.0; // 1.5 · 2^23: adding and subtracting it rounds to an integer
    let xc = if x < LOW { LOW } else { x };
    let n = (xc * std::f32::consts::LOG2_E + ROUND) - ROUND;
    let r = xc - n * 0.693_359_4 + n * 2.121_944_4e-4;
    let q = ((((1.987_569_1e-4 * r + 1.398_199_9e-3) * r + 8.333_452e-3) * r + 4.166_579_6e-2) * r + 0.166_666_65) * r + 0.5;
    let p = q * r * r + r + 1.0;
    let e = p * f32::from_bits(((n as i32 + 127) as u32) << 23);
    if x < LOW { 0.0 } else { e }
}

/// (erf(x), e^(−x²)) to f32 precision: Abramowitz & Stegun 7.1.26 (|error| ≤ 1.5e-7), whose
/// e^(−x²) is also GELU's density, on [`exp_nonpos_f32`].
#[inline(always)]
fn erf_exp_f32(x: f32) -> (f32, f32) {
    let a = x.abs();
    let t = 1.0 / (1.0 + 0.327_591_1 * a);
    let p = t * (0.254_829_6 + t * (-0.284_496_72 + t * (1.421_413_8 + t * (-1.453_152_1 + t * 1.061_405_4))));
    let e = exp_nonpos_f32(-a * a);
    ((1.0 - p * e).copysign(x), e)
}

#[inline(always)]
fn gelu_f32(x: f32) -> f32 {
    0.5 * x * (1.0 + erf_exp_f32(x * SQRT_HALF as f32).0)
}

#[inline(always)]
fn gelu_grad_f32(x: f32) -> f32 {
    let (erf, e) = erf_exp_f32(x * SQRT_HALF as f32);
    0.5 * (1.0 + erf) + x * INV_SQRT_2PI as f32 * e
}

fn gelu_f64(x: f64) -> f64 {
    0.5 * x * (1.0 + libm::erf(x * SQRT_HALF))
}

fn gelu_grad_f64(x: f64) -> f64 {
    0.5 * (1.0 + libm::erf(x * SQRT_HALF)) + x * INV_SQRT_2PI * (-0.5 * x * x).exp()
}

/// The contiguous data of an argument (the wrappers make every argument contiguous first).
fn data<'a, T: Real>(s: &'a CpuStorage, l: &Layout, op: &str) -> Result<&'a [T]> {
    let Some((a, b)) = l.contiguous_offsets() else { bail!("{op}: argument is not contiguous") };
    match T::slice(s) {
        Some(v) => Ok(&v[a..b]),
        None => bail!("{op}: unsupported dtype {:?}", s.dtype()),
    }
}

/// Runs `f::<f32>` or `f::<f64>` by the storage's dtype.
macro_rules! dispatch {
    ($s:expr, $op:expr, $f:ident ( $($arg:expr),* )) => {
        match $s {
            CpuStorage::F32(_) => $f::<f32>($($arg),*),
            CpuStorage::F64(_) => $f::<f64>($($arg),*),
            other => bail!("{}: unsupported dtype {:?}", $op, other.dtype()),
        }
    };
}

/// `impl CustomOp1`: the op's name, its forward on `(storage, layout, self)` dispatched by dtype,
/// and its gradient from `(arg, res, grad, self)`.
macro_rules! op1 {
    ($ty:ident, $name:literal, |$s:ident, $l:ident, $op:tt| $f:ident($($a:expr),*), |$arg:tt, $res:tt, $g:ident, $op2:tt| $bwd:expr) => {
        impl CustomOp1 for $ty {
            fn name(&self) -> &'static str {
                concat!("lafm-", $name)
            }
            fn cpu_fwd(&self, $s: &CpuStorage, $l: &Layout) -> Result<(CpuStorage, Shape)> {
                let $op = self;
                dispatch!($s, $name, $f($($a),*))
            }
            fn bwd(&self, $arg: &Tensor, $res: &Tensor, $g: &Tensor) -> Result<Option<Tensor>> {
                let $op2 = self;
                Ok(Some($bwd))
            }
        }
    };
}

/// The `name` and dtype-dispatched `cpu_fwd` of an `impl CustomOp2`, from `(self, storages, layouts)`.
macro_rules! op2_fwd {
    ($name:literal, |$op:tt, $s1:ident, $l1:ident, $s2:ident, $l2:ident| $f:ident($($a:expr),*)) => {
        fn name(&self) -> &'static str {
            concat!("lafm-", $name)
        }
        fn cpu_fwd(&self, $s1: &CpuStorage, $l1: &Layout, $s2: &CpuStorage, $l2: &Layout) -> Result<(CpuStorage, Shape)> {
            let $op = self;
            dispatch!($s1, $name, $f($($a),*))
        }
    };
}

/// `impl CustomOp2` for a gradient op (no gradient of its own): name and dtype-dispatched forward.
macro_rules! op2 {
    ($ty:ident, $name:literal, |$s1:ident, $l1:ident, $s2:ident, $l2:ident, $op:tt| $f:ident($($a:expr),*)) => {
        impl CustomOp2 for $ty {
            op2_fwd!($name, |$op, $s1, $l1, $s2, $l2| $f($($a),*));
        }
    };
}

/// The `name` and dtype-dispatched `cpu_fwd` of an `impl CustomOp3`, from `(self, storages, layouts)`.
macro_rules! op3_fwd {
    ($name:literal, |$op:tt, $s1:ident, $l1:ident, $s2:ident, $l2:ident, $s3:ident, $l3:ident| $f:ident($($a:expr),*)) => {
        fn name(&self) -> &'static str {
            concat!("lafm-", $name)
        }
        fn cpu_fwd(
            &self,
            $s1: &CpuStorage,
            $l1: &Layout,
            $s2: &CpuStorage,
            $l2: &Layout,
            $s3: &CpuStorage,
            $l3: &Layout,
        ) -> Result<(CpuStorage, Shape)> {
            let $op = self;
            dispatch!($s1, $name, $f($($a),*))
        }
    };
}

// ---------------------------------------------------------------------------------------------
// Broadcast (expand) and its adjoint (sum to a shape).

/// Dims of `small` broadcast against `big` (same rank after left-padding with 1), merged into runs
/// of (length, broadcast?) with size-1 dims dropped.
fn runs(small: &[usize], big: &[usize]) -> Result<Vec<(usize, bool)>> {
    if small.len() > big.len() {
        bail!("broadcast: {small:?} has more dims than {big:?}");
    }
    let pad = big.len() - small.len();
    let mut out: Vec<(usize, bool)> = Vec::new();
    for (i, &n) in big.iter().enumerate() {
        let s = if i < pad { 1 } else { small[i - pad] };
        if s != n && s != 1 {
            bail!("broadcast: {small:?} does not broadcast to {big:?}");
        }
        if n == 1 {
            continue;
        }
        let b = s == 1;
        match out.last_mut() {
            Some((len, lb)) if *lb == b => *len *= n,
            _ => out.push((n, b)),
        }
    }
    Ok(out)
}

/// Walks the runs: at the innermost level calls `leaf(big_offset, small_offset, len, broadcast)`.
fn walk(runs: &[(usize, bool)], big_off: usize, small_off: usize, leaf: &mut impl FnMut(usize, usize, usize, bool)) {
    let Some((&(len, b), rest)) = runs.split_first() else {
        leaf(big_off, small_off, 1, true);
        return;
    };
    if rest.is_empty() {
        leaf(big_off, small_off, len, b);
        return;
    }
    let big_inner: usize = rest.iter().map(|r| r.0).product();
    let small_inner: usize = rest.iter().filter(|r| !r.1).map(|r| r.0).product();
    for i in 0..len {
        walk(rest, big_off + i * big_inner, if b { small_off } else { small_off + i * small_inner }, leaf);
    }
}

fn expand_impl<T: Real>(s: &CpuStorage, l: &Layout, shape: &Shape) -> Result<(CpuStorage, Shape)> {
    let src = data::<T>(s, l, "expand")?;
    let r = runs(l.dims(), shape.dims())?;
    let mut dst = vec![T::default(); shape.elem_count()];
    walk(&r, 0, 0, &mut |bo, so, len, b| {
        if b {
            dst[bo..bo + len].fill(src[so]);
        } else {
            dst[bo..bo + len].copy_from_slice(&src[so..so + len]);
        }
    });
    Ok((T::store(dst), shape.clone()))
}

fn sum_to_impl<T: Real>(s: &CpuStorage, l: &Layout, shape: &Shape) -> Result<(CpuStorage, Shape)> {
    let src = data::<T>(s, l, "sum_to")?;
    let r = runs(shape.dims(), l.dims())?;
    let mut dst = vec![T::default(); shape.elem_count()];
    walk(&r, 0, 0, &mut |bo, so, len, b| {
        if b {
            let mut acc = T::default();
            for &v in &src[bo..bo + len] {
                acc += v;
            }
            dst[so] += acc;
        } else {
            for (d, &v) in dst[so..so + len].iter_mut().zip(&src[bo..bo + len]) {
                *d += v;
            }
        }
    });
    Ok((T::store(dst), shape.clone()))
}

/// `broadcast_as(shape)`, materialised; its gradient is [`SumTo`].
struct Expand(Shape);
/// Sums over the broadcast dims down to `shape`; its gradient is [`Expand`].
struct SumTo(Shape);

op1!(Expand, "expand", |s, l, op| expand_impl(s, l, &op.0), |arg, _res, grad, _| grad
    .contiguous()?
    .apply_op1(SumTo(arg.shape().clone()))?);

op1!(SumTo, "sum-to", |s, l, op| sum_to_impl(s, l, &op.0), |arg, _res, grad, _| grad
    .contiguous()?
    .apply_op1(Expand(arg.shape().clone()))?);

/// `x` broadcast to `shape` as a new contiguous tensor whose gradient is summed back with a
/// vectorised loop (candle's broadcast gradient divides twice per element).
pub fn expand(x: &Tensor, shape: &[usize]) -> Result<Tensor> {
    if x.dims() == shape {
        return Ok(x.clone());
    }
    if !super::fused(x.device()) {
        return x.broadcast_as(shape)?.contiguous();
    }
    x.contiguous()?.apply_op1(Expand(Shape::from(shape)))
}

/// Sums `x` over its broadcast dims down to `shape` (the adjoint of [`expand`]); differentiable.
pub fn sum_to(x: &Tensor, shape: &[usize]) -> Result<Tensor> {
    if x.dims() == shape {
        return Ok(x.clone());
    }
    if !super::fused(x.device()) {
        runs(shape, x.dims())?;
        let pad = x.rank() - shape.len();
        let dims: Vec<usize> = (0..x.rank()).filter(|&i| i < pad || shape[i - pad] == 1 && x.dims()[i] != 1).collect();
        return x.sum_keepdim(dims)?.reshape(shape);
    }
    x.contiguous()?.apply_op1(SumTo(Shape::from(shape)))
}

/// `x [rows, in] @ w[out, in]^T`. For up to 256 rows as `(w @ x^T)^T`: gemm then packs the small
/// operand instead of transposing the whole weight (2x faster at the DiT's 10 tokens, issue 9).
pub fn matmul_t(x: &Tensor, w: &Tensor) -> Result<Tensor> {
    if super::fused(x.device()) && x.dim(0)? <= 256 { w.matmul(&x.t()?)?.t()?.contiguous() } else { x.matmul(&w.t()?) }
}

/// `x [rows, in] @ w [out, in]ᵀ + b` in one op: gemm reads `w` through its strides (no transposed
/// copy) and starts from the bias rows. Backward: dx = g w, dw = gᵀ x, db = Σ_rows g.
struct LinearOp;

/// The same product with the weight given transposed, `wt [in, out]` contiguous (an inference
/// model's pre-transposed copy, [`crate::nn::Linear`]): gemm streams it without packing, which is
/// what batch-1 inference is bound by. Backward: dx = g wtᵀ, dwt = xᵀ g, db = Σ_rows g.
struct LinearTOp;

fn linear_impl<T: Real>(
    xs: &CpuStorage,
    xl: &Layout,
    ws: &CpuStorage,
    wl: &Layout,
    bs: &CpuStorage,
    bl: &Layout,
    transposed: bool,
) -> Result<(CpuStorage, Shape)> {
    let (x, w, b) = (data::<T>(xs, xl, "linear")?, data::<T>(ws, wl, "linear")?, data::<T>(bs, bl, "linear")?);
    let (rows, inp) = xl.shape().dims2()?;
    let (out, win) = if transposed {
        let (i, o) = wl.shape().dims2()?;
        (o, i)
    } else {
        wl.shape().dims2()?
    };
    if win != inp || b.len() != out {
        bail!("linear: x {:?}, w {:?}, b {:?} do not match", xl.dims(), wl.dims(), bl.dims());
    }
    let mut y: Vec<T> = Vec::with_capacity(rows * out);
    for _ in 0..rows {
        y.extend_from_slice(b);
    }
    let threads = candle_core::utils::get_num_threads();
    let par = if threads > 1 { gemm::Parallelism::Rayon(threads) } else { gemm::Parallelism::None };
    let (one, inp_s, out_s) = (T::f(1.0), inp as isize, out as isize);
    // (m, n, dst col/row strides, lhs, its strides, rhs, its strides) of dst = lhs · rhs.
    let (m, n, dcs, drs, l, lcs, lrs, r, rcs, rrs) = if transposed {
        // y [rows, out] = x [rows, in] · wt [in, out].
        (rows, out, 1, out_s, x, 1, inp_s, w, 1, out_s)
    } else if rows <= 256 {
        // yᵀ [out, rows] = w [out, in] · xᵀ [in, rows]: gemm packs the small operand (issue 9).
        (out, rows, out_s, 1, w, 1, inp_s, x, inp_s, 1)
    } else {
        (rows, out, 1, out_s, x, 1, inp_s, w, inp_s, 1)
    };
    // SAFETY: the m x k, k x n and m x n extents at these strides lie inside x, w and y.
    #[rustfmt::skip]
    unsafe { gemm::gemm(m, n, inp, y.as_mut_ptr(), dcs, drs, true, l.as_ptr(), lcs, lrs, r.as_ptr(), rcs, rrs, one, one, false, false, false, par) };
    Ok((T::store(y), Shape::from((rows, out))))
}

impl CustomOp3 for LinearOp {
    op3_fwd!("linear", |_, s1, l1, s2, l2, s3, l3| linear_impl(s1, l1, s2, l2, s3, l3, false));

    fn bwd(
        &self,
        x: &Tensor,
        w: &Tensor,
        _b: &Tensor,
        _res: &Tensor,
        g: &Tensor,
    ) -> Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        Ok((Some(g.matmul(w)?), Some(g.t()?.matmul(x)?), Some(sum_to(g, &[w.dim(0)?])?)))
    }
}

impl CustomOp3 for LinearTOp {
    op3_fwd!("linear-t", |_, s1, l1, s2, l2, s3, l3| linear_impl(s1, l1, s2, l2, s3, l3, true));

    fn bwd(
        &self,
        x: &Tensor,
        wt: &Tensor,
        _b: &Tensor,
        _res: &Tensor,
        g: &Tensor,
    ) -> Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        Ok((Some(g.matmul(&wt.t()?)?), Some(x.t()?.matmul(g)?), Some(sum_to(g, &[wt.dim(1)?])?)))
    }
}

/// `x [rows, in] @ w [out, in]ᵀ + b [out]` (CPU tensors; see [`crate::nn::linear`]).
pub fn linear(x: &Tensor, w: &Tensor, b: &Tensor) -> Result<Tensor> {
    x.contiguous()?.apply_op3(&w.contiguous()?, &b.contiguous()?, LinearOp)
}

/// `x [rows, in] @ wt [in, out] + b [out]` with the weight already transposed (CPU tensors).
pub fn linear_t(x: &Tensor, wt: &Tensor, b: &Tensor) -> Result<Tensor> {
    x.contiguous()?.apply_op3(&wt.contiguous()?, &b.contiguous()?, LinearTOp)
}

// ---------------------------------------------------------------------------------------------
// Row-wise softmax and layer norm over the last dimension, and GELU.

fn rows_of(l: &Layout) -> (usize, usize) {
    let n = *l.dims().last().unwrap_or(&1);
    (l.shape().elem_count() / n.max(1), n)
}

fn softmax_impl<T: Real>(s: &CpuStorage, l: &Layout) -> Result<(CpuStorage, Shape)> {
    let x = data::<T>(s, l, "softmax")?;
    let (_, n) = rows_of(l);
    let mut y = vec![T::default(); x.len()];
    y.par_chunks_mut(n.max(1) * 64).zip(x.par_chunks(n.max(1) * 64)).for_each(|(yc, xc)| {
        for (yr, xr) in yc.chunks_mut(n).zip(xc.chunks(n)) {
            let max = xr.iter().fold(f64::NEG_INFINITY, |m, v| m.max(v.d()));
            let mut sum = 0.0;
            for (o, &v) in yr.iter_mut().zip(xr) {
                let e = (v.d() - max).exp();
                sum += e;
                *o = T::f(e);
            }
            let inv = 1.0 / sum;
            for o in yr.iter_mut() {
                *o = T::f(o.d() * inv);
            }
        }
    });
    Ok((T::store(y), l.shape().clone()))
}

/// dx = y ⊙ (g − Σ g⊙y) per row.
fn softmax_bwd_impl<T: Real>(ys: &CpuStorage, yl: &Layout, gs: &CpuStorage, gl: &Layout) -> Result<(CpuStorage, Shape)> {
    let (y, g) = (data::<T>(ys, yl, "softmax bwd")?, data::<T>(gs, gl, "softmax bwd")?);
    let (_, n) = rows_of(yl);
    let mut dx = vec![T::default(); y.len()];
    dx.par_chunks_mut(n.max(1) * 64).zip(y.par_chunks(n.max(1) * 64).zip(g.par_chunks(n.max(1) * 64))).for_each(|(dc, (yc, gc))| {
        for ((dr, yr), gr) in dc.chunks_mut(n).zip(yc.chunks(n)).zip(gc.chunks(n)) {
            let dot: f64 = yr.iter().zip(gr).map(|(a, b)| a.d() * b.d()).sum();
            for ((d, &yv), &gv) in dr.iter_mut().zip(yr).zip(gr) {
                *d = T::f(yv.d() * (gv.d() - dot));
            }
        }
    });
    Ok((T::store(dx), yl.shape().clone()))
}

struct Softmax;
struct SoftmaxBwd;

op1!(Softmax, "softmax", |s, l, _| softmax_impl(s, l), |_arg, res, grad, _| res.apply_op2_no_bwd(&grad.contiguous()?, &SoftmaxBwd)?);

op2!(SoftmaxBwd, "softmax-bwd", |s1, l1, s2, l2, _| softmax_bwd_impl(s1, l1, s2, l2));

/// Softmax over the last dimension (CPU tensors only; see [`crate::nn::softmax`]).
pub fn softmax_last_dim(x: &Tensor) -> Result<Tensor> {
    x.contiguous()?.apply_op1(Softmax)
}

fn norm_stats<T: Real>(xr: &[T], eps: f64) -> (f64, f64) {
    let n = xr.len() as f64;
    let mean = xr.iter().map(|v| v.d()).sum::<f64>() / n;
    let var = xr.iter().map(|v| (v.d() - mean).powi(2)).sum::<f64>() / n;
    (mean, 1.0 / (var + eps).sqrt())
}

fn layer_norm_impl<T: Real>(s: &CpuStorage, l: &Layout, eps: f64) -> Result<(CpuStorage, Shape)> {
    let x = data::<T>(s, l, "layer_norm")?;
    let (_, n) = rows_of(l);
    let mut y = vec![T::default(); x.len()];
    y.par_chunks_mut(n.max(1) * 16).zip(x.par_chunks(n.max(1) * 16)).for_each(|(yc, xc)| {
        for (yr, xr) in yc.chunks_mut(n).zip(xc.chunks(n)) {
            let (mean, rstd) = norm_stats(xr, eps);
            for (o, &v) in yr.iter_mut().zip(xr) {
                *o = T::f((v.d() - mean) * rstd);
            }
        }
    });
    Ok((T::store(y), l.shape().clone()))
}

/// dx = rstd ⊙ (g − mean(g) − ŷ ⊙ mean(g ⊙ ŷ)) per row, ŷ recomputed from x.
fn layer_norm_bwd_impl<T: Real>(xs: &CpuStorage, xl: &Layout, gs: &CpuStorage, gl: &Layout, eps: f64) -> Result<(CpuStorage, Shape)> {
    let (x, g) = (data::<T>(xs, xl, "layer_norm bwd")?, data::<T>(gs, gl, "layer_norm bwd")?);
    let (_, n) = rows_of(xl);
    let c = n.max(1) * 16;
    let mut dx = vec![T::default(); x.len()];
    dx.par_chunks_mut(c).zip(x.par_chunks(c).zip(g.par_chunks(c))).for_each(|(dc, (xc, gc))| {
        for ((dr, xr), gr) in dc.chunks_mut(n).zip(xc.chunks(n)).zip(gc.chunks(n)) {
            let (mean, rstd) = norm_stats(xr, eps);
            let (mut gm, mut gy) = (0.0, 0.0);
            for (&xv, &gv) in xr.iter().zip(gr) {
                gm += gv.d();
                gy += gv.d() * (xv.d() - mean) * rstd;
            }
            let (gm, gy) = (gm / n as f64, gy / n as f64);
            for ((d, &xv), &gv) in dr.iter_mut().zip(xr).zip(gr) {
                *d = T::f(rstd * (gv.d() - gm - (xv.d() - mean) * rstd * gy));
            }
        }
    });
    Ok((T::store(dx), xl.shape().clone()))
}

struct LayerNormOp(f64);
struct LayerNormBwd(f64);

op1!(LayerNormOp, "layer-norm", |s, l, op| layer_norm_impl(s, l, op.0), |arg, _res, grad, op| arg
    .apply_op2_no_bwd(&grad.contiguous()?, &LayerNormBwd(op.0))?);

op2!(LayerNormBwd, "layer-norm-bwd", |s1, l1, s2, l2, op| layer_norm_bwd_impl(s1, l1, s2, l2, op.0));

/// `(x − mean) / sqrt(var + eps)` over the last dimension, without affine parameters (CPU only).
pub fn normalize_last_dim(x: &Tensor, eps: f64) -> Result<Tensor> {
    x.contiguous()?.apply_op1(LayerNormOp(eps))
}

const SQRT_HALF: f64 = std::f64::consts::FRAC_1_SQRT_2;
/// 1 / sqrt(2π).
const INV_SQRT_2PI: f64 = 0.398_942_280_401_432_7;

fn map_impl<T: Real>(s: &CpuStorage, l: &Layout, op: &str, f: impl Fn(T) -> T + Sync) -> Result<(CpuStorage, Shape)> {
    let x = data::<T>(s, l, op)?;
    let mut y = vec![T::default(); x.len()];
    y.par_chunks_mut(4096).zip(x.par_chunks(4096)).for_each(|(yc, xc)| {
        for (o, &v) in yc.iter_mut().zip(xc) {
            *o = f(v);
        }
    });
    Ok((T::store(y), l.shape().clone()))
}

/// `f(a, b)` elementwise over two tensors of one shape, in parallel chunks.
fn zip_map_impl<T: Real>(
    a_s: &CpuStorage,
    al: &Layout,
    bs: &CpuStorage,
    bl: &Layout,
    op: &str,
    f: impl Fn(T, T) -> T + Sync,
) -> Result<(CpuStorage, Shape)> {
    let (a, b) = (data::<T>(a_s, al, op)?, data::<T>(bs, bl, op)?);
    if al.dims() != bl.dims() {
        bail!("{op}: shapes {:?} and {:?} differ", al.dims(), bl.dims());
    }
    let mut y = vec![T::default(); a.len()];
    y.par_chunks_mut(4096).zip(a.par_chunks(4096).zip(b.par_chunks(4096))).for_each(|(yc, (ac, bc))| {
        for ((o, &u), &v) in yc.iter_mut().zip(ac).zip(bc) {
            *o = f(u, v);
        }
    });
    Ok((T::store(y), al.shape().clone()))
}

fn gelu_impl<T: Real>(s: &CpuStorage, l: &Layout) -> Result<(CpuStorage, Shape)> {
    map_impl::<T>(s, l, "gelu", T::gelu)
}

/// dx = g ⊙ (Φ(x) + x φ(x)).
fn gelu_bwd_impl<T: Real>(xs: &CpuStorage, xl: &Layout, gs: &CpuStorage, gl: &Layout) -> Result<(CpuStorage, Shape)> {
    zip_map_impl::<T>(xs, xl, gs, gl, "gelu bwd", |v, gv| gv.mul(v.gelu_grad()))
}

struct Gelu;
struct GeluBwd;

op1!(Gelu, "gelu", |s, l, _| gelu_impl(s, l), |arg, _res, grad, _| arg.apply_op2_no_bwd(&grad.contiguous()?, &GeluBwd)?);

op2!(GeluBwd, "gelu-bwd", |s1, l1, s2, l2, _| gelu_bwd_impl(s1, l1, s2, l2));

/// Exact (erf) GELU, as torch's `F.gelu` default (CPU only).
pub fn gelu(x: &Tensor) -> Result<Tensor> {
    x.contiguous()?.apply_op1(Gelu)
}

// ---------------------------------------------------------------------------------------------
// ReLU, alone and after a residual add (ResNet's BasicBlock): one pass forward (NaN stays NaN,
// as in torch), one backward.

/// dx = g ⊙ [y > 0] from the op's output y (torch's `threshold_backward`: 0 at x = 0).
fn relu_bwd_impl<T: Real>(ys: &CpuStorage, yl: &Layout, gs: &CpuStorage, gl: &Layout) -> Result<(CpuStorage, Shape)> {
    zip_map_impl::<T>(ys, yl, gs, gl, "relu bwd", |v, gv| if v > T::default() { gv } else { T::default() })
}

fn add_relu_impl<T: Real>(a_s: &CpuStorage, al: &Layout, bs: &CpuStorage, bl: &Layout) -> Result<(CpuStorage, Shape)> {
    zip_map_impl::<T>(a_s, al, bs, bl, "add-relu", |u, v| {
        let s = u.add(v);
        if s <= T::default() { T::default() } else { s }
    })
}

struct Relu;
struct AddRelu;
struct ReluBwd;

fn relu_impl<T: Real>(s: &CpuStorage, l: &Layout) -> Result<(CpuStorage, Shape)> {
    map_impl::<T>(s, l, "relu", |v| if v <= T::default() { T::default() } else { v })
}

op1!(Relu, "relu", |s, l, _| relu_impl(s, l), |_arg, res, grad, _| res.apply_op2_no_bwd(&grad.contiguous()?, &ReluBwd)?);

impl CustomOp2 for AddRelu {
    op2_fwd!("add-relu", |_, s1, l1, s2, l2| add_relu_impl(s1, l1, s2, l2));

    fn bwd(&self, _a: &Tensor, _b: &Tensor, res: &Tensor, g: &Tensor) -> Result<(Option<Tensor>, Option<Tensor>)> {
        let d = res.apply_op2_no_bwd(&g.contiguous()?, &ReluBwd)?;
        Ok((Some(d.clone()), Some(d)))
    }
}

op2!(ReluBwd, "relu-bwd", |s1, l1, s2, l2, _| relu_bwd_impl(s1, l1, s2, l2));

/// max(x, 0) (CPU only; see [`crate::nn::relu`]).
pub fn relu(x: &Tensor) -> Result<Tensor> {
    x.contiguous()?.apply_op1(Relu)
}

/// max(a + b, 0) for a and b of one shape (CPU only; see [`crate::nn::add_relu`]).
pub fn add_relu(a: &Tensor, b: &Tensor) -> Result<Tensor> {
    a.contiguous()?.apply_op2(&b.contiguous()?, AddRelu)
}

// ---------------------------------------------------------------------------------------------
// Strided matrix products on slices, for the ops that run gemm themselves.

/// A strided matrix inside a slice: offset, row stride, column stride.
#[derive(Clone, Copy)]
struct View {
    off: usize,
    rs: usize,
    cs: usize,
}

impl View {
    /// Row-major with rows of `n`, or its transpose.
    const fn dense(n: usize, transposed: bool) -> Self {
        if transposed { View { off: 0, rs: 1, cs: n } } else { View { off: 0, rs: n, cs: 1 } }
    }

    fn fits(self, r: usize, c: usize, len: usize) -> bool {
        r == 0 || c == 0 || self.off + (r - 1) * self.rs + (c - 1) * self.cs < len
    }
}

/// dst [m, n] = beta · lhs [m, k] · rhs [k, n] on views of slices (single-threaded gemm).
#[allow(clippy::too_many_arguments)]
fn mm<T: Real>(m: usize, n: usize, k: usize, dst: &mut [T], dv: View, lhs: &[T], lv: View, rhs: &[T], rv: View, beta: f64) {
    gemm_views(m, n, k, dst, dv, lhs, lv, rhs, rv, beta, gemm::Parallelism::None);
}

/// dst [m, n] = lhs [m, k] · rhs [k, n] on views of slices, gemm on candle's thread count.
#[allow(clippy::too_many_arguments)]
fn mm_par<T: Real>(m: usize, n: usize, k: usize, dst: &mut [T], dv: View, lhs: &[T], lv: View, rhs: &[T], rv: View) {
    let threads = candle_core::utils::get_num_threads();
    let par = if threads > 1 { gemm::Parallelism::Rayon(threads) } else { gemm::Parallelism::None };
    gemm_views(m, n, k, dst, dv, lhs, lv, rhs, rv, 1.0, par);
}

#[allow(clippy::too_many_arguments)]
fn gemm_views<T: Real>(
    m: usize,
    n: usize,
    k: usize,
    dst: &mut [T],
    dv: View,
    lhs: &[T],
    lv: View,
    rhs: &[T],
    rv: View,
    beta: f64,
    par: gemm::Parallelism,
) {
    assert!(dv.fits(m, n, dst.len()) && lv.fits(m, k, lhs.len()) && rv.fits(k, n, rhs.len()), "gemm: a view outside its buffer");
    if m == 0 || n == 0 {
        return;
    }
    let (one, s) = (T::f(1.0), |x: usize| x as isize);
    // SAFETY: `fits` keeps every element of the m x n, m x k and k x n views inside dst, lhs and rhs.
    #[rustfmt::skip]
    unsafe {
        gemm::gemm(m, n, k, dst.as_mut_ptr().add(dv.off), s(dv.cs), s(dv.rs), false, lhs.as_ptr().add(lv.off), s(lv.cs), s(lv.rs),
            rhs.as_ptr().add(rv.off), s(rv.cs), s(rv.rs), one, T::f(beta), false, false, false, par)
    };
}

mod adaln;
mod attention;
mod batchnorm;
mod conv;
mod pool;
pub use adaln::adaln;
pub use attention::{KeyMask, attention};
pub use batchnorm::batch_norm_train;
pub use conv::conv2d;
pub use pool::max_pool2d;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f32_exp_and_gelu_match_f64() {
        assert_eq!(exp_nonpos_f32(0.0), 1.0);
        assert_eq!(exp_nonpos_f32(f32::NEG_INFINITY), 0.0);
        assert_eq!(exp_nonpos_f32(-88.0), 0.0);
        assert!(exp_nonpos_f32(f32::NAN).is_nan() && gelu_f32(f32::NAN).is_nan() && gelu_grad_f32(f32::NAN).is_nan());
        for i in 0..=400_000 {
            let x = -87.3 * i as f32 / 400_000.0;
            let (got, want) = (exp_nonpos_f32(x) as f64, (x as f64).exp());
            assert!((got - want).abs() <= 3e-7 * want, "exp({x}) = {got}, want {want}");
        }
        for i in -100_000..=100_000 {
            let x = i as f32 / 10_000.0;
            let xd = x as f64;
            assert!((gelu_f32(x) as f64 - gelu_f64(xd)).abs() < 2e-6 * (1.0 + xd.abs()), "gelu({x})");
            assert!((gelu_grad_f32(x) as f64 - gelu_grad_f64(xd)).abs() < 1e-6, "gelu'({x})");
        }
    }
}
