//! Flow matching path and sampler (paper Eq. 1, 2; SPEC §1). Convention: tau = 0 noise, tau = 1 data.

use candle_core::{Result, Tensor};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Beta, Distribution};

/// tau = 0.999 * u, u ~ Beta(1, 1.5) (App. C: more weight on the noisy end).
pub fn sample_tau(rng: &mut ChaCha8Rng, n: usize) -> Vec<f32> {
    let beta = Beta::new(1.0f64, 1.5).expect("valid Beta parameters");
    (0..n).map(|_| (0.999 * beta.sample(rng)) as f32).collect()
}

/// A^tau = tau A + (1 - tau) eps and the target velocity u = A - eps, for tau [B].
pub fn interpolate(actions: &Tensor, eps: &Tensor, tau: &Tensor) -> Result<(Tensor, Tensor)> {
    let t = tau.reshape((tau.elem_count(), 1, 1))?;
    let x = (actions.broadcast_mul(&t)? + eps.broadcast_mul(&t.affine(-1.0, 1.0)?)?)?;
    Ok((x, (actions - eps)?))
}

/// Euler integration from tau = 0 to 1 in `steps` steps of the velocity field `v(x, tau)`.
/// Returns the final sample and, when `keep` is set, every intermediate A^tau (starting with eps).
pub fn euler(
    eps: &Tensor,
    steps: usize,
    keep: bool,
    mut v: impl FnMut(&Tensor, &Tensor) -> Result<Tensor>,
) -> Result<(Tensor, Vec<Tensor>)> {
    let b = eps.dim(0)?;
    let dt = 1.0 / steps as f64;
    let mut x = eps.clone();
    let mut path = if keep { vec![x.clone()] } else { Vec::new() };
    for i in 0..steps {
        let tau = Tensor::full((i as f64 * dt) as f32, b, eps.device())?.to_dtype(eps.dtype())?;
        x = (&x + (v(&x, &tau)? * dt)?)?;
        if keep {
            path.push(x.clone());
        }
    }
    Ok((x, path))
}
