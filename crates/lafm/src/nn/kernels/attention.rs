//! Multi-head scaled dot-product attention as one op with its own backward (issue 18): per head,
//! o = (softmax(q kᵀ / √dh, hidden keys at −∞) ⊙ drop) v on [B, N, D] inputs, instead of the head
//! split copies, two matmuls, scale, mask, softmax, dropout and head merge of the primitive path.
//! The products run on gemm through the inputs' strides; the backward reuses the probabilities.

use std::sync::{Arc, Mutex};

use candle_core::backend::BackendStorage;
use candle_core::{CpuStorage, CustomOp3, Layout, Result, Shape, Storage, Tensor, bail};
use rayon::prelude::*;

use super::{Real, View, mm};

/// The keys a query may not see.
#[derive(Clone, Debug)]
pub enum KeyMask {
    None,
    /// [B, Nk] row-major: true where a key is padding.
    Padding(Vec<bool>),
    /// Query i sees keys 0..=i.
    Causal,
}

impl KeyMask {
    fn hidden(&self, b: usize, nk: usize, i: usize, j: usize) -> bool {
        match self {
            KeyMask::None => false,
            KeyMask::Padding(p) => p[b * nk + j],
            KeyMask::Causal => j > i,
        }
    }
}

#[derive(Clone)]
struct Attention {
    heads: usize,
    mask: Arc<KeyMask>,
    /// [B, heads, Nq, Nk] multipliers of the probabilities (inverted dropout).
    drop: Option<Arc<Vec<f32>>>,
    /// The forward's probabilities [B, heads, Nq, Nk], taken by the backward.
    probs: Arc<Mutex<Option<CpuStorage>>>,
}

/// The backward of [`Attention`] on (q, k, v) and the output gradient `g`: [dq | dk | dv], flat.
struct AttentionBwd {
    fwd: Attention,
    g: Tensor,
}

/// A [B, N, D] argument (unit stride along D).
struct Rows<'a, T> {
    data: &'a [T],
    start: usize,
    sb: usize,
    sn: usize,
}

impl<'a, T: Real> Rows<'a, T> {
    fn new(s: &'a CpuStorage, l: &Layout) -> Result<Self> {
        let Some(data) = T::slice(s) else { bail!("attention: unsupported dtype {:?}", s.dtype()) };
        let (_, _, d) = l.shape().dims3()?;
        let st = l.stride();
        if d > 1 && st[2] != 1 {
            bail!("attention: the last dim of {:?} is strided", l.dims());
        }
        Ok(Self { data, start: l.start_offset(), sb: st[0], sn: st[1] })
    }

    /// Head `h` (columns h·dh..) of item `b` as an [N, dh] matrix, or its transpose.
    fn head(&self, b: usize, h: usize, dh: usize, transposed: bool) -> View {
        let off = self.start + b * self.sb + h * dh;
        if transposed { View { off, rs: 1, cs: self.sn } } else { View { off, rs: self.sn, cs: 1 } }
    }
}

impl Attention {
    /// (B, Nq, Nk, D, head dim) after checking the arguments against each other and the masks.
    fn dims(&self, ql: &Layout, kl: &Layout, vl: &Layout) -> Result<(usize, usize, usize, usize, usize)> {
        let ((b, nq, d), (kb, nk, kd)) = (ql.shape().dims3()?, kl.shape().dims3()?);
        if (kb, kd) != (b, d) || vl.dims() != kl.dims() || self.heads == 0 || !d.is_multiple_of(self.heads) {
            bail!("attention: q {:?}, k {:?}, v {:?} with {} heads do not match", ql.dims(), kl.dims(), vl.dims(), self.heads);
        }
        if let KeyMask::Padding(p) = self.mask.as_ref()
            && p.len() != b * nk
        {
            bail!("attention: a padding mask of {} entries for {b} x {nk} keys", p.len());
        }
        if self.drop.as_ref().is_some_and(|m| m.len() != b * self.heads * nq * nk) {
            bail!("attention: the dropout mask does not have {b} x {} x {nq} x {nk} entries", self.heads);
        }
        Ok((b, nq, nk, d, d / self.heads))
    }

    /// Softmax of the scaled, masked scores of head `h` of item `b` into `p` [Nq, Nk].
    fn probs<T: Real>(&self, q: &Rows<T>, k: &Rows<T>, (b, h): (usize, usize), (nq, nk, dh): (usize, usize, usize), p: &mut [T]) {
        let scale = 1.0 / (dh as f64).sqrt();
        mm(nq, nk, dh, p, View::dense(nk, false), q.data, q.head(b, h, dh, false), k.data, k.head(b, h, dh, true), scale);
        for (i, row) in p.chunks_mut(nk.max(1)).enumerate() {
            let mut max = f64::NEG_INFINITY;
            for (j, v) in row.iter_mut().enumerate() {
                if self.mask.hidden(b, nk, i, j) {
                    *v = T::f(f64::NEG_INFINITY);
                }
                max = max.max(v.d());
            }
            let shift = T::f(-max);
            let mut sum = 0.0;
            for v in row.iter_mut() {
                *v = v.add(shift).exp_nonpos();
                sum += v.d();
            }
            let inv = T::f(1.0 / sum);
            row.iter_mut().for_each(|v| *v = v.mul(inv));
        }
    }

    /// The dropout multipliers of head `h` of item `b` ([Nq, Nk] of them), if any.
    fn keep(&self, (b, h): (usize, usize), n: usize) -> Option<&[f32]> {
        self.drop.as_ref().map(|m| &m[(b * self.heads + h) * n..][..n])
    }
}

/// `p` ⊙ `keep` in `scratch`, or `p` itself without dropout.
fn dropped<'a, T: Real>(p: &'a [T], keep: Option<&[f32]>, scratch: &'a mut Vec<T>) -> &'a [T] {
    let Some(m) = keep else { return p };
    scratch.clear();
    scratch.extend(p.iter().zip(m).map(|(&v, &k)| v.mul(T::f(k as f64))));
    scratch
}

fn attention_impl<T: Real>(
    op: &Attention,
    qs: &CpuStorage,
    ql: &Layout,
    ks: &CpuStorage,
    kl: &Layout,
    vs: &CpuStorage,
    vl: &Layout,
) -> Result<(CpuStorage, Shape)> {
    let (bsz, nq, nk, d, dh) = op.dims(ql, kl, vl)?;
    let (q, k, v) = (Rows::<T>::new(qs, ql)?, Rows::<T>::new(ks, kl)?, Rows::<T>::new(vs, vl)?);
    let (mut out, mut probs) = (vec![T::default(); bsz * nq * d], vec![T::default(); bsz * op.heads * nq * nk]);
    let (oc, pc) = ((nq * d).max(1), (op.heads * nq * nk).max(1));
    out.par_chunks_mut(oc).zip(probs.par_chunks_mut(pc)).enumerate().for_each(|(b, (ob, pb))| {
        let mut scratch = Vec::new();
        for (h, p) in pb.chunks_mut((nq * nk).max(1)).enumerate() {
            op.probs(&q, &k, (b, h), (nq, nk, dh), p);
            let pd = dropped(p, op.keep((b, h), nq * nk), &mut scratch);
            mm(nq, dh, nk, ob, View { off: h * dh, rs: d, cs: 1 }, pd, View::dense(nk, false), v.data, v.head(b, h, dh, false), 1.0);
        }
    });
    if let Ok(mut c) = op.probs.lock() {
        *c = Some(T::store(probs));
    }
    Ok((T::store(out), Shape::from((bsz, nq, d))))
}

/// With P' = P ⊙ drop: dv = P'ᵀ g, dP = (g vᵀ) ⊙ drop, dS = P ⊙ (dP − rowsum(dP ⊙ P)) / √dh,
/// dq = dS k, dk = dSᵀ q.
fn attention_bwd_impl<T: Real>(
    op: &AttentionBwd,
    qs: &CpuStorage,
    ql: &Layout,
    ks: &CpuStorage,
    kl: &Layout,
    vs: &CpuStorage,
    vl: &Layout,
) -> Result<(CpuStorage, Shape)> {
    let a = &op.fwd;
    let (bsz, nq, nk, d, dh) = a.dims(ql, kl, vl)?;
    let (q, k, v) = (Rows::<T>::new(qs, ql)?, Rows::<T>::new(ks, kl)?, Rows::<T>::new(vs, vl)?);
    let (gs, gl) = op.g.storage_and_layout();
    let Storage::Cpu(gs) = &*gs else { bail!("attention: CPU tensors only") };
    if gl.dims() != ql.dims() {
        bail!("attention bwd: gradient {:?} for output {:?}", gl.dims(), ql.dims());
    }
    let g = Rows::<T>::new(gs, gl)?;
    let cached = a.probs.lock().ok().and_then(|mut c| c.take());
    let cached = cached.as_ref().and_then(T::slice).filter(|p| p.len() == bsz * a.heads * nq * nk);
    let (n, scale) = (nq * nk, 1.0 / (dh as f64).sqrt());
    let mut all = vec![T::default(); bsz * (nq + 2 * nk) * d];
    let (dq, rest) = all.split_at_mut(bsz * nq * d);
    let (dk, dv) = rest.split_at_mut(bsz * nk * d);
    let chunk = |rows: usize| (rows * d).max(1);
    let col = |h: usize| View { off: h * dh, rs: d, cs: 1 };
    dq.par_chunks_mut(chunk(nq)).zip(dk.par_chunks_mut(chunk(nk))).zip(dv.par_chunks_mut(chunk(nk))).enumerate().for_each(
        |(b, ((dqb, dkb), dvb))| {
            let (mut p, mut ds, mut scratch) = (vec![T::default(); n], vec![T::default(); n], Vec::new());
            for h in 0..a.heads {
                match cached {
                    Some(c) => p.copy_from_slice(&c[(b * a.heads + h) * n..][..n]),
                    None => a.probs(&q, &k, (b, h), (nq, nk, dh), &mut p),
                }
                let keep = a.keep((b, h), n);
                let gh = g.head(b, h, dh, false);
                mm(nk, dh, nq, dvb, col(h), dropped(&p, keep, &mut scratch), View::dense(nk, true), g.data, gh, 1.0);
                mm(nq, nk, dh, &mut ds, View::dense(nk, false), g.data, gh, v.data, v.head(b, h, dh, true), 1.0);
                if let Some(m) = keep {
                    ds.iter_mut().zip(m).for_each(|(x, &k)| *x = x.mul(T::f(k as f64)));
                }
                for (dsr, pr) in ds.chunks_mut(nk.max(1)).zip(p.chunks(nk.max(1))) {
                    let r: f64 = dsr.iter().zip(pr).map(|(x, y)| x.d() * y.d()).sum();
                    dsr.iter_mut().zip(pr).for_each(|(x, y)| *x = T::f(y.d() * (x.d() - r) * scale));
                }
                mm(nq, dh, nk, dqb, col(h), &ds, View::dense(nk, false), k.data, k.head(b, h, dh, false), 1.0);
                mm(nk, dh, nq, dkb, col(h), &ds, View::dense(nk, true), q.data, q.head(b, h, dh, false), 1.0);
            }
        },
    );
    Ok((T::store(all), Shape::from(bsz * (nq + 2 * nk) * d)))
}

impl CustomOp3 for Attention {
    op3_fwd!("attention", |op, s1, l1, s2, l2, s3, l3| attention_impl(op, s1, l1, s2, l2, s3, l3));

    fn bwd(
        &self,
        q: &Tensor,
        k: &Tensor,
        v: &Tensor,
        _res: &Tensor,
        g: &Tensor,
    ) -> Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let all = q.apply_op3_no_bwd(k, v, &AttentionBwd { fwd: self.clone(), g: g.contiguous()? })?;
        let (nq, nk) = (q.elem_count(), k.elem_count());
        let part = |at: usize, t: &Tensor| all.narrow(0, at, t.elem_count())?.reshape(t.dims());
        Ok((Some(part(0, q)?), Some(part(nq, k)?), Some(part(nq + nk, v)?)))
    }
}

impl CustomOp3 for AttentionBwd {
    op3_fwd!("attention-bwd", |op, s1, l1, s2, l2, s3, l3| attention_bwd_impl(op, s1, l1, s2, l2, s3, l3));
}

/// Attention of queries `q` [B, Nq, D] to keys `k` and values `v` [B, Nk, D] in `heads` groups of
/// D, `drop` ([B, heads, Nq, Nk]) multiplying the probabilities (CPU only; see
/// [`crate::nn::MultiheadAttention`]). Inputs may be views with a unit stride along D.
pub fn attention(q: &Tensor, k: &Tensor, v: &Tensor, heads: usize, mask: KeyMask, drop: Option<Vec<f32>>) -> Result<Tensor> {
    let unit = |t: &Tensor| if t.rank() == 3 && t.stride()[2] == 1 { Ok(t.clone()) } else { t.contiguous() };
    let op = Attention { heads, mask: Arc::new(mask), drop: drop.map(Arc::new), probs: Arc::default() };
    unit(q)?.apply_op3(&unit(k)?, &unit(v)?, op)
}
