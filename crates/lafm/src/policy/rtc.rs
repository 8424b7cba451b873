//! Real-time chunking (Black, Galliker, Levine 2025, "Real-Time Execution of Action Chunking Flow
//! Policies"; reference: kinetix `realtime_action`): the new chunk is sampled with guidance that
//! inpaints the actions the previous chunk has committed to, for any flow policy at inference time.
//! Convention as everywhere here: tau = 0 is the source, tau = 1 the data.

use candle_core::{Result, Tensor, Var};
use serde::{Deserialize, Serialize};

use super::{Condition, Policy};

/// How the prefix weights decay over the part of the previous chunk that is not committed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Schedule {
    /// W_i = c_i (e^{c_i} - 1) / (e - 1).
    Exp,
    /// W_i = c_i.
    Linear,
}

/// The guidance settings (`lafm serve --rtc`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RtcConfig {
    /// Largest guidance weight beta.
    pub beta: f64,
    pub schedule: Schedule,
    /// g = the vector-Jacobian product of A^1 with respect to A^tau applied to the error (the paper);
    /// false: g = the error itself (LeRobot's implementation, whose Jacobian is in effect the identity).
    pub jacobian: bool,
    /// Clamp of each entry of the guidance step w g (none: unclamped).
    pub clip: Option<f64>,
}

/// The prefix weights W [H] for a previous chunk of which `executed` (s) actions ran since it was
/// made, with `delay` (d) more running before the new chunk starts: 1 for i < d, decaying over
/// d <= i < H - s, 0 from H - s on. Needs d <= H - s.
pub fn prefix_weights(horizon: usize, executed: usize, delay: usize, schedule: Schedule) -> Vec<f32> {
    let (h, s, d) = (horizon as f64, executed as f64, delay as f64);
    (0..horizon)
        .map(|i| {
            let i = i as f64;
            if i < d {
                1.0
            } else if i < h - s {
                let c = (h - s - i) / (h - s - d + 1.0);
                (match schedule {
                    Schedule::Exp => c * (c.exp() - 1.0) / (std::f64::consts::E - 1.0),
                    Schedule::Linear => c,
                }) as f32
            } else {
                0.0
            }
        })
        .collect()
}

/// The previous chunk [B, H, A] advanced by `executed` steps: Y_i = prev_{i+s}, zero past its end.
pub fn shift(prev: &Tensor, executed: usize) -> Result<Tensor> {
    let (b, h, a) = prev.dims3()?;
    if executed == 0 {
        return Ok(prev.clone());
    }
    let kept = prev.narrow(1, executed.min(h), h - executed.min(h))?;
    Tensor::cat(&[kept, Tensor::zeros((b, executed.min(h), a), prev.dtype(), prev.device())?], 1)
}

/// The guidance weight of every entry at tau: min(beta, (1 - tau) / tau r^-2) with
/// r^-2 = (tau^2 + (1 - tau)^2 sigma^2) / ((1 - tau)^2 sigma^2), the inverse posterior variance of
/// A^1 given A^tau for a source of std sigma (1: N(0, I), as in the paper; a LAFM prior's sigma_k
/// otherwise); beta at tau = 0.
fn weight(tau: f64, beta: f64, sigma: Option<&Tensor>, like: &Tensor) -> Result<Tensor> {
    if tau <= 0.0 {
        return Tensor::full(beta as f32, like.dims(), like.device());
    }
    let one = 1.0 - tau;
    match sigma {
        None => {
            let r2 = (tau * tau + one * one) / (one * one);
            Tensor::full((beta.min(one / tau * r2)) as f32, like.dims(), like.device())
        }
        Some(s) => {
            let s2 = s.sqr()?.broadcast_as(like.dims())?;
            let r2 = (s2.affine(one * one, tau * tau)? / s2.affine(one * one, 0.0)?)?;
            r2.affine(one / tau, 0.0)?.clamp(f32::MIN, beta as f32)
        }
    }
}

/// One guidance correction g at A^tau = `x` (see [`RtcConfig::jacobian`]) and the velocity there:
/// e = (Y - A^1) W with A^1 = x + (1 - tau) v; g = e^T dA^1/dx through our own autograd (the
/// decoder's backward with respect to its input only: a loaded policy's parameters are frozen).
pub fn correction(p: &Policy, cond: &Condition, x: &Tensor, tau: f64, y: &Tensor, w: &Tensor, jacobian: bool) -> Result<(Tensor, Tensor)> {
    let t = Tensor::full(tau as f32, x.dim(0)?, x.device())?;
    if !jacobian {
        let v = p.velocity(cond, x, &t)?;
        let a1 = (x + (&v * (1.0 - tau))?)?;
        return Ok((v, (y - a1)?.broadcast_mul(w)?));
    }
    let xv = Var::from_tensor(x)?;
    let v = p.velocity(cond, xv.as_tensor(), &t)?;
    let a1 = (xv.as_tensor() + (&v * (1.0 - tau))?)?;
    let e = (y - &a1)?.broadcast_mul(w)?.detach();
    let grads = (a1 * &e)?.sum_all()?.backward()?;
    let g = match grads.get(xv.as_tensor()) {
        Some(g) => g.clone(),
        None => e.zeros_like()?,
    };
    Ok((v.detach(), g))
}

/// What guides one chunk: the previous chunk shifted by [`shift`] (`y`), the prefix weights [H]
/// ([`prefix_weights`]) and the source's std [B, H, A] (LAFM's prior; None for N(0, I)).
#[derive(Clone, Copy)]
pub struct Guide<'a> {
    pub y: &'a Tensor,
    pub w: &'a [f32],
    pub sigma: Option<&'a Tensor>,
}

/// Euler integration from `eps` in `steps` steps, guided by `guide`:
/// A^{tau+dt} = A^tau + dt v + dt w_tau g. With beta = 0 this is [`super::flow::euler`] bit for bit.
pub fn euler(p: &Policy, cond: &Condition, eps: &Tensor, steps: usize, guide: &Guide, cfg: &RtcConfig) -> Result<Tensor> {
    let Guide { y, w, sigma } = *guide;
    let (_, h, _) = eps.dims3()?;
    if w.len() != h {
        candle_core::bail!("rtc: {} prefix weights for a horizon of {h}", w.len())
    }
    let wt = Tensor::from_slice(w, (1, h, 1), eps.device())?;
    let dt = 1.0 / steps as f64;
    let mut x = eps.clone();
    for i in 0..steps {
        let tau = i as f64 * dt;
        let (v, g) = correction(p, cond, &x, tau, y, &wt, cfg.jacobian)?;
        let mut step = (weight(tau, cfg.beta, sigma, &x)? * g)?;
        if let Some(c) = cfg.clip {
            step = step.clamp(-c as f32, c as f32)?;
        }
        x = ((&x + (v * dt)?)? + (step * dt)?)?;
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefix_weights_follow_the_paper() {
        // H = 10, s = 5 executed, d = 2: ones before d, decay over [2, 5), zeros from H - s = 5.
        let w = prefix_weights(10, 5, 2, Schedule::Linear);
        assert_eq!(&w[..2], &[1.0, 1.0]);
        let c = |i: f64| ((10.0 - 5.0 - i) / (10.0 - 5.0 - 2.0 + 1.0)) as f32;
        assert_eq!(&w[2..5], &[c(2.0), c(3.0), c(4.0)]);
        assert!(w[5..].iter().all(|&x| x == 0.0));
        let e = prefix_weights(10, 5, 2, Schedule::Exp);
        let exp = |c: f32| c * (c.exp() - 1.0) / (std::f32::consts::E - 1.0);
        for i in 2..5 {
            assert!((e[i] - exp(w[i])).abs() < 1e-6);
            assert!(e[i] < w[i] && e[i] > 0.0, "exp decays faster than linear");
        }
        assert!(prefix_weights(10, 0, 0, Schedule::Exp).windows(2).all(|p| p[0] >= p[1]));
    }

    #[test]
    fn shift_drops_the_executed_actions() {
        let prev = Tensor::arange(0f32, 12.0, &candle_core::Device::Cpu).unwrap().reshape((1, 6, 2)).unwrap();
        let y = shift(&prev, 2).unwrap().to_vec3::<f32>().unwrap();
        assert_eq!(y[0][0], vec![4.0, 5.0]);
        assert_eq!(y[0][3], vec![10.0, 11.0]);
        assert_eq!(y[0][4], vec![0.0, 0.0]);
        assert_eq!(shift(&prev, 6).unwrap().sum_all().unwrap().to_scalar::<f32>().unwrap(), 0.0);
    }

    #[test]
    fn weight_is_beta_at_the_source_and_one_sigma_matches_the_standard_normal() {
        let like = Tensor::zeros((1, 2, 2), candle_core::DType::F32, &candle_core::Device::Cpu).unwrap();
        let at0 = weight(0.0, 5.0, None, &like).unwrap().to_vec3::<f32>().unwrap();
        assert_eq!(at0[0][0][0], 5.0);
        let ones = Tensor::ones((1, 2, 2), candle_core::DType::F32, &candle_core::Device::Cpu).unwrap();
        for tau in [0.1, 0.5, 0.9] {
            let a = weight(tau, 100.0, None, &like).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap();
            let b = weight(tau, 100.0, Some(&ones), &like).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap();
            let want = ((1.0 - tau) / tau * (tau * tau + (1.0 - tau) * (1.0 - tau)) / ((1.0 - tau) * (1.0 - tau))) as f32;
            assert!((a[0] - want).abs() < 1e-5 && (b[0] - want).abs() < 1e-5, "{tau}: {} {} {want}", a[0], b[0]);
        }
        // A narrow source (sigma 0.1) at tau 0.5: r^-2 = (0.25 + 0.0025) / 0.0025 = 101 (N(0, I): 2), capped at beta.
        let narrow = (ones * 0.1).unwrap();
        let n = weight(0.5, 1e9, Some(&narrow), &like).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap();
        assert!((n[0] - 101.0).abs() < 1e-3, "{}", n[0]);
        assert_eq!(weight(0.5, 3.0, Some(&narrow), &like).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap()[0], 3.0);
    }
}
