//! Finite-difference gradient checks, in f64, for every op of our `nn` layer and the policy parts.

use candle_core::{DType, Device, Result, Tensor, Var};
use lafm::nn::*;
use lafm::policy::{Config, ModelConfig, PriorShape};
use lafm::policy::{flow, priors::PriorLibrary};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const H: f64 = 1e-6;

fn rand_var(rng: &mut ChaCha8Rng, shape: &[usize]) -> Var {
    let n: usize = shape.iter().product();
    let v: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
    Var::from_tensor(&Tensor::from_vec(v, shape, &Device::Cpu).unwrap()).unwrap()
}

/// Compares autograd with central differences for up to 40 entries of each var, on our CPU
/// kernels and again on the primitive candle ops that CUDA runs ([`primitive_ops`]).
/// The scalar is `sum(f() * R)` with a fixed random R so that every output entry matters.
fn check(name: &str, vars: &[Var], f: impl Fn() -> Result<Tensor>) {
    check_once(name, vars, &f);
    primitive_ops(|| check_once(&format!("{name} (primitive ops)"), vars, &f));
    // The CPU kernels compute what the primitive ops compute.
    let fused = f().unwrap().flatten_all().unwrap().to_vec1::<f64>().unwrap();
    let plain = primitive_ops(|| f().unwrap().flatten_all().unwrap().to_vec1::<f64>().unwrap());
    let diff = fused.iter().zip(&plain).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(diff < 1e-9, "{name}: the CPU kernel and the primitive ops differ by {diff}");
}

fn check_once(name: &str, vars: &[Var], f: &impl Fn() -> Result<Tensor>) {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let out = f().unwrap();
    let r = Tensor::from_vec((0..out.elem_count()).map(|_| rng.random_range(-1.0..1.0)).collect::<Vec<f64>>(), out.dims(), &Device::Cpu)
        .unwrap();
    let scalar = || -> f64 { f().unwrap().mul(&r).unwrap().sum_all().unwrap().to_scalar::<f64>().unwrap() };
    let loss = out.mul(&r).unwrap().sum_all().unwrap();
    let grads = loss.backward().unwrap();
    for (vi, var) in vars.iter().enumerate() {
        let g = grads
            .get(var.as_tensor())
            .unwrap_or_else(|| panic!("{name}: input {vi} received no gradient (graph cut)"))
            .flatten_all()
            .unwrap()
            .to_vec1::<f64>()
            .unwrap();
        let base = var.as_tensor().flatten_all().unwrap().to_vec1::<f64>().unwrap();
        let picks: Vec<usize> =
            if base.len() <= 40 { (0..base.len()).collect() } else { (0..40).map(|_| rng.random_range(0..base.len())).collect() };
        for i in picks {
            let mut p = base.clone();
            p[i] += H;
            var.set(&Tensor::from_vec(p.clone(), var.dims(), &Device::Cpu).unwrap()).unwrap();
            let lp = scalar();
            p[i] -= 2.0 * H;
            var.set(&Tensor::from_vec(p, var.dims(), &Device::Cpu).unwrap()).unwrap();
            let lm = scalar();
            var.set(&Tensor::from_vec(base.clone(), var.dims(), &Device::Cpu).unwrap()).unwrap();
            let num = (lp - lm) / (2.0 * H);
            let err = (num - g[i]).abs() / num.abs().max(1.0);
            assert!(err < 1e-5, "{name}: input {vi}[{i}] autograd {} vs numeric {num} (rel err {err:e})", g[i]);
        }
    }
}

/// Builds layers in f64; returns the store so the test can list every parameter.
fn builder_run<T>(seed: u64, f: impl FnOnce(&mut Builder) -> Result<T>) -> (T, Vec<Var>) {
    let mut vs = VarStore::default();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let layer = f(&mut Builder::new(&mut vs, &mut rng, Device::Cpu, DType::F64)).unwrap();
    // Randomise zero/one-initialised parameters so no check runs at a degenerate point.
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 1);
    let vars: Vec<Var> = vs.iter().map(|(_, v)| v.clone()).collect();
    for v in &vars {
        let t = rand_var(&mut rng, v.dims());
        v.set(&(t.as_tensor() * 0.5).unwrap()).unwrap();
    }
    (layer, vars)
}

fn eval_ctx<R>(f: impl FnOnce(&mut Ctx) -> R) -> R {
    f(&mut Ctx::eval())
}

#[test]
fn linear() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let x = rand_var(&mut rng, &[2, 3, 5]);
    let (l, mut vars) = builder_run(1, |b| Linear::new(b, 5, 4, Init::Default));
    vars.push(x.clone());
    check("linear", &vars, || l.forward(x.as_tensor()));
}

#[test]
fn layer_norm_affine_and_plain() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let x = rand_var(&mut rng, &[3, 4, 6]);
    let (ln, mut vars) = builder_run(2, |b| LayerNorm::new(b, 6, 1e-5));
    vars.push(x.clone());
    check("layer_norm", &vars, || ln.forward(x.as_tensor()));
    check("layer_norm(plain)", std::slice::from_ref(&x), || LayerNorm::plain(1e-6).forward(x.as_tensor()));
}

#[test]
fn softmax_log_softmax_cross_entropy() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let x = rand_var(&mut rng, &[4, 7]);
    check("softmax", std::slice::from_ref(&x), || softmax(&(x.as_tensor() * 3.0)?));
    check("log_softmax", std::slice::from_ref(&x), || log_softmax(&(x.as_tensor() * 3.0)?));
    let labels = Tensor::new(&[0u32, 6, 3, 3], &Device::Cpu).unwrap();
    check("cross_entropy", std::slice::from_ref(&x), || cross_entropy(&(x.as_tensor() * 3.0)?, &labels));
}

#[test]
fn multihead_self_and_cross_attention() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let x = rand_var(&mut rng, &[2, 5, 8]);
    let m = rand_var(&mut rng, &[2, 3, 8]);
    let (attn, mut vars) = builder_run(4, |b| MultiheadAttention::new(b, 8, 2, 0.0));
    vars.push(x.clone());
    check("self_attn", &vars, || eval_ctx(|c| attn.self_attn(x.as_tensor(), Mask::None, c)));
    vars.push(m.clone());
    check("cross_attn", &vars, || eval_ctx(|c| attn.cross_attn(x.as_tensor(), m.as_tensor(), c)));
}

#[test]
fn multihead_attention_separate_inputs_and_key_padding_mask() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (q, k, v) = (rand_var(&mut rng, &[2, 3, 8]), rand_var(&mut rng, &[2, 5, 8]), rand_var(&mut rng, &[2, 5, 8]));
    // Item 0: keys 3 and 4 are padding; item 1: key 1.
    let mask = Tensor::new(&[[0f64, 0., 0., 1., 1.], [0., 1., 0., 0., 0.]], &Device::Cpu).unwrap();
    let (attn, mut vars) = builder_run(11, |b| MultiheadAttention::new(b, 8, 2, 0.0));
    vars.extend([q.clone(), k.clone(), v.clone()]);
    let run = |k: &Tensor, v: &Tensor| eval_ctx(|c| attn.forward(q.as_tensor(), k, v, Mask::Padding(&mask), c));
    check("attention(q, k, v, key_padding_mask)", &vars, || run(k.as_tensor(), v.as_tensor()));
    // Same inputs everywhere and no mask is self-attention.
    let x = q.as_tensor();
    let a = eval_ctx(|c| attn.forward(x, x, x, Mask::None, c)).unwrap();
    assert!(max_diff(&a, &eval_ctx(|c| attn.self_attn(x, Mask::None, c)).unwrap()) < 1e-12);
    // Padded keys and values do not change the output.
    let bump = Tensor::new(&[[0f64], [0.], [0.], [3.], [3.]], &Device::Cpu).unwrap().unsqueeze(0).unwrap();
    let zero = bump.zeros_like().unwrap();
    let bump = Tensor::cat(&[bump, zero], 0).unwrap().broadcast_as((2, 5, 8)).unwrap();
    let moved = run(&(k.as_tensor() + &bump).unwrap(), &(v.as_tensor() + &bump).unwrap()).unwrap();
    assert!(max_diff(&moved, &run(k.as_tensor(), v.as_tensor()).unwrap()) < 1e-12, "a padded key changed the output");
}

#[test]
fn attention_causal_mask_and_dropout() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let x = rand_var(&mut rng, &[2, 4, 8]);
    let (attn, mut vars) = builder_run(12, |b| MultiheadAttention::new(b, 8, 2, 0.3));
    vars.push(x.clone());
    // The same dropout mask each call: fresh noise streams inside the closure.
    check("self_attn(causal, dropout)", &vars, || {
        attn.self_attn(x.as_tensor(), Mask::Causal, &mut Ctx::train(&mut Streams::new(9, 0, 0, 2)))
    });
}

#[test]
fn adaln_modulated_layer_norm() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let (x, m) = (rand_var(&mut rng, &[2, 3, 6]), rand_var(&mut rng, &[2, 12]));
    // shift and scale as chunks of one [B, 2D] tensor, as DiT's adaLN linear gives them.
    check("layer_norm(plain).modulated", &[x.clone(), m.clone()], || {
        LayerNorm::plain(1e-6).modulated(x.as_tensor(), &m.as_tensor().narrow(1, 0, 6)?, &m.as_tensor().narrow(1, 6, 6)?)
    });
}

#[test]
fn gelu_mlp_and_encoder_layer() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let x = rand_var(&mut rng, &[2, 4, 8]);
    let (mlp, mut vars) = builder_run(5, |b| Mlp::new(b, ["fc1", "fc2"], 8, 16, 0.0));
    vars.push(x.clone());
    check("mlp", &vars, || eval_ctx(|c| mlp.forward(x.as_tensor(), c)));
    let (layer, mut vars) = builder_run(6, |b| EncoderLayer::new(b, 8, 16, 2, 0.0));
    vars.push(x.clone());
    check("encoder_layer", &vars, || eval_ctx(|c| layer.forward(x.as_tensor(), c)));
}

#[test]
fn dropout_is_differentiable_and_scaled() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let x = rand_var(&mut rng, &[4, 50]);
    // The same mask each call: fresh noise streams inside the closure.
    check("dropout", std::slice::from_ref(&x), || dropout(x.as_tensor(), 0.3, &mut Ctx::train(&mut Streams::new(9, 0, 0, 4))));
    let ones = Tensor::ones((200, 200), DType::F64, &Device::Cpu).unwrap();
    let y = dropout(&ones, 0.3, &mut Ctx::train(&mut Streams::new(9, 0, 0, 200))).unwrap();
    let mean = y.mean_all().unwrap().to_scalar::<f64>().unwrap();
    assert!((mean - 1.0).abs() < 0.03, "inverted dropout keeps the mean: {mean}");
    let zeros = y.eq(0.0).unwrap().to_dtype(DType::F64).unwrap().mean_all().unwrap().to_scalar::<f64>().unwrap();
    assert!((zeros - 0.3).abs() < 0.02, "drop rate {zeros}");
}

#[test]
fn timestep_embedding_and_modulate() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let t = rand_var(&mut rng, &[3]);
    check("timestep_embedding", std::slice::from_ref(&t), || timestep_embedding(&(t.as_tensor() * 3.0)?, 8, 100.0));
    let x = rand_var(&mut rng, &[3, 4, 6]);
    let shift = rand_var(&mut rng, &[3, 6]);
    let scale = rand_var(&mut rng, &[3, 6]);
    check("modulate", &[x.clone(), shift.clone(), scale.clone()], || modulate(x.as_tensor(), shift.as_tensor(), scale.as_tensor()));
}

#[test]
fn conv2d_and_embedding() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let x = rand_var(&mut rng, &[2, 3, 8, 8]);
    let (conv, mut vars) = builder_run(8, |b| Conv2d::new(b, 3, 4, 3, 2, 1));
    vars.push(x.clone());
    check("conv2d", &vars, || conv.forward(x.as_tensor()));
    let w = rand_var(&mut rng, &[5, 3]);
    let ids = Tensor::new(&[4u32, 0, 4], &Device::Cpu).unwrap();
    check("embedding", std::slice::from_ref(&w), || Embedding { weight: w.as_tensor().clone() }.forward(&ids));
}

/// A model configuration with `codes` priors over a horizon of 3 (the tiny preset otherwise).
fn prior_cfg(codes: usize, shape: PriorShape, learn_sigma: bool, extra: &[&str]) -> ModelConfig {
    // Learned priors (the paper's) unless `extra` says otherwise: the presets fit them (prior_fit = moments).
    let mut o = vec!["model.prior_fit=\"learned\"".to_string(), format!("model.num_codes={codes}"), "model.horizon=3".into()];
    o.push(format!("model.learn_sigma={learn_sigma}"));
    o.push(format!("model.prior_shape=\"{}\"", if shape == PriorShape::Action { "action" } else { "chunk" }));
    o.extend(extra.iter().map(|s| s.to_string()));
    Config::resolve("tiny", None, &o).unwrap().model
}

#[test]
fn prior_sampling_and_kl() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for (shape, learn_sigma) in [(PriorShape::Action, true), (PriorShape::Chunk, true), (PriorShape::Action, false)] {
        let (p, vars) = builder_run(9, |b| PriorLibrary::new(b, &prior_cfg(5, shape, learn_sigma, &[]), 2));
        assert_eq!(vars.len(), if learn_sigma { 2 } else { 1 });
        let zeta = rand_var(&mut rng, &[4, 3, 2]);
        let k = Tensor::new(&[1u32, 4, 1, 0], &Device::Cpu).unwrap();
        let mut all = vars.clone();
        all.push(zeta.clone());
        check("prior sample", &all, || p.sample(&k, zeta.as_tensor()));
        let logits = rand_var(&mut rng, &[4, 5]);
        let mut all = vars.clone();
        all.push(logits.clone());
        check("prior kl", &all, || p.kl(&softmax(logits.as_tensor())?));
    }
}

/// `model.sigma_floor`: sigma = max(exp(log sigma), floor); log sigma gets the gradient where it
/// is above the floor and none below it, the floor (a buffer) none at all.
#[test]
fn prior_sigma_floor() {
    let (p, vars) = builder_run(12, |b| PriorLibrary::new(b, &prior_cfg(3, PriorShape::Action, true, &["model.sigma_floor=0.5"]), 2));
    assert_eq!(vars.len(), 2, "the floor is a buffer, not a parameter");
    // log sigma in [-0.5, 0.5] (builder_run); the floor 1.0 in code 0 binds everywhere, 0.1 in code 1 nowhere,
    // code 2 half and half.
    let floor = Tensor::new(&[[1.0f64, 1.0], [0.1, 0.1], [0.1, 2.0]], &Device::Cpu).unwrap();
    let p = PriorLibrary { floor: Some(floor), ..p };
    let sigma = p.sigma().unwrap().unwrap().to_vec2::<f64>().unwrap();
    let ls = p.log_sigma.as_ref().unwrap().weight.to_vec2::<f64>().unwrap();
    assert_eq!(sigma[0], vec![1.0, 1.0]);
    assert!((sigma[1][0] - ls[1][0].exp()).abs() < 1e-12 && sigma[2][1] == 2.0);
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let zeta = rand_var(&mut rng, &[6, 3, 2]);
    let k = Tensor::new(&[0u32, 1, 2, 2, 1, 0], &Device::Cpu).unwrap();
    let mut all = vars.clone();
    all.push(zeta.clone());
    check("prior sample, floored", &all, || p.sample(&k, zeta.as_tensor()));
    check("prior kl, floored", &vars, || p.kl(&Tensor::full(1.0f64 / 3.0, (2, 3), &Device::Cpu)?));
    let g = p.sample(&k, zeta.as_tensor()).unwrap().sum_all().unwrap().backward().unwrap();
    let gls = g.get(&p.log_sigma.as_ref().unwrap().weight).unwrap().to_vec2::<f64>().unwrap();
    assert_eq!((gls[0][0], gls[0][1], gls[2][1]), (0.0, 0.0, 0.0), "no gradient below the floor");
    assert!(gls[1][0] != 0.0 && gls[2][0] != 0.0, "a gradient above it");
}

/// `model.prior_fit = moments`: the tables are buffers, and no gradient reaches them.
#[test]
fn prior_moments_are_buffers() {
    let (p, vars) = builder_run(14, |b| PriorLibrary::new(b, &prior_cfg(3, PriorShape::Action, true, &["model.prior_fit=\"moments\""]), 2));
    assert!(vars.is_empty() && p.fitted);
    let zeta = rand_var(&mut ChaCha8Rng::seed_from_u64(15), &[2, 3, 2]);
    let k = Tensor::new(&[2u32, 0], &Device::Cpu).unwrap();
    let g = p.sample(&k, zeta.as_tensor()).unwrap().sum_all().unwrap().backward().unwrap();
    assert!(g.get(&p.mu.weight).is_none() && g.get(&p.log_sigma.as_ref().unwrap().weight).is_none());
    assert!(g.get(zeta.as_tensor()).is_some());
}

#[test]
fn flow_interpolation() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let a = rand_var(&mut rng, &[3, 2, 2]);
    let eps = rand_var(&mut rng, &[3, 2, 2]);
    let tau = Tensor::new(&[0.0f64, 0.5, 0.999], &Device::Cpu).unwrap();
    check("interpolate x", &[a.clone(), eps.clone()], || Ok(flow::interpolate(a.as_tensor(), eps.as_tensor(), &tau)?.0));
    check("interpolate u", &[a.clone(), eps.clone()], || Ok(flow::interpolate(a.as_tensor(), eps.as_tensor(), &tau)?.1));
}

#[test]
fn tau_follows_scaled_beta() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let t = flow::sample_tau(&mut rng, 200_000);
    let mean = t.iter().map(|&x| x as f64).sum::<f64>() / t.len() as f64;
    // E[Beta(1, 1.5)] = 1 / 2.5 = 0.4, scaled by 0.999.
    assert!((mean - 0.3996).abs() < 0.003, "mean {mean}");
    assert!(t.iter().all(|&x| (0.0..=0.999).contains(&x)));
    let below = t.iter().filter(|&&x| x < 0.5 * 0.999).count() as f64 / t.len() as f64;
    // P(u < 0.5) = 1 - 0.5^1.5.
    assert!((below - (1.0 - 0.5f64.powf(1.5))).abs() < 0.005, "P(u<0.5) {below}");
}

#[test]
fn euler_integrates_a_constant_field_exactly() {
    let eps = Tensor::zeros((2, 3, 1), DType::F64, &Device::Cpu).unwrap();
    for steps in [1, 2, 10] {
        let (x, path) = flow::euler(&eps, steps, true, |x, _| x.ones_like()?.affine(2.0, 0.0)).unwrap();
        assert_eq!(path.len(), steps + 1);
        let v = x.flatten_all().unwrap().to_vec1::<f64>().unwrap();
        assert!(v.iter().all(|&e| (e - 2.0).abs() < 1e-12), "{steps} steps: {v:?}");
    }
}

#[test]
fn batch_norm_train_eval_and_frozen() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let x = rand_var(&mut rng, &[3, 4, 3, 2]);
    let (bn, mut vars) = builder_run(13, |b| BatchNorm2d::new(b, 4, false));
    vars.push(x.clone());
    let run = |train: bool| match train {
        true => bn.forward(x.as_tensor(), &Ctx::train(&mut Streams::new(0, 0, 0, 3))),
        false => bn.forward(x.as_tensor(), &Ctx::eval()),
    };
    check("batch_norm(train)", &vars, || run(true));
    // Eval uses the running statistics: make the variance positive first.
    bn.running_var.set(&(bn.running_var.as_tensor().abs().unwrap() + 0.5).unwrap()).unwrap();
    check("batch_norm(eval)", &vars, || run(false));
    let (frozen, _) = builder_run(14, |b| BatchNorm2d::new(b, 4, true));
    frozen.running_var.set(&(frozen.running_var.as_tensor().abs().unwrap() + 0.5).unwrap()).unwrap();
    check("batch_norm(frozen)", std::slice::from_ref(&x), || frozen.forward(x.as_tensor(), &Ctx::train(&mut Streams::new(0, 0, 0, 3))));
}

#[test]
fn batch_norm_running_statistics_follow_torch() {
    // torch: running = 0.9 running + 0.1 batch, with the unbiased batch variance.
    let x = Tensor::from_vec((0..16).map(|i| ((i * 7) % 5) as f64).collect::<Vec<_>>(), (2, 2, 2, 2), &Device::Cpu).unwrap();
    let follow = || {
        let mut vs = VarStore::default();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let bn = BatchNorm2d::new(&mut Builder::new(&mut vs, &mut rng, Device::Cpu, DType::F64), 2, false).unwrap();
        bn.forward(&x, &Ctx::train(&mut Streams::new(0, 0, 0, 2))).unwrap();
        let xs = x.permute((1, 0, 2, 3)).unwrap().flatten_from(1).unwrap().to_vec2::<f64>().unwrap();
        let rm = bn.running_mean.as_tensor().to_vec1::<f64>().unwrap();
        let rv = bn.running_var.as_tensor().to_vec1::<f64>().unwrap();
        for c in 0..2 {
            let mean = xs[c].iter().sum::<f64>() / 8.0;
            let var = xs[c].iter().map(|a| (a - mean).powi(2)).sum::<f64>() / 7.0;
            assert!((rm[c] - 0.1 * mean).abs() < 1e-12 && (rv[c] - (0.9 + 0.1 * var)).abs() < 1e-12, "channel {c}");
        }
        assert_eq!(bn.num_batches_tracked.as_tensor().to_scalar::<i64>().unwrap(), 1);
        assert_eq!(vs.len(), 2, "weight and bias are the only trainable tensors");
        assert_eq!(vs.buffers().count(), 3);
    };
    follow();
    primitive_ops(follow);
}

#[test]
fn max_pool2d_gradients_and_torch_tie_break() {
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let x = rand_var(&mut rng, &[2, 3, 7, 6]);
    for (k, s, p) in [(3, 2, 1), (2, 2, 0), (3, 1, 1), (3, 3, 0)] {
        check(&format!("max_pool2d(k{k} s{s} p{p})"), std::slice::from_ref(&x), || max_pool2d(x.as_tensor(), k, s, p));
    }
    // Forward against a direct loop for the ResNet stem's pool.
    let y = max_pool2d(x.as_tensor(), 3, 2, 1).unwrap();
    assert_eq!(y.dims(), &[2, 3, 4, 3]);
    let flat = x.as_tensor().flatten_all().unwrap().to_vec1::<f64>().unwrap();
    let yv = y.flatten_all().unwrap().to_vec1::<f64>().unwrap();
    for n in 0..6 {
        for (oi, oj) in (0..4).flat_map(|i| (0..3).map(move |j| (i, j))) {
            let mut m = f64::NEG_INFINITY;
            for di in 0..3 {
                for dj in 0..3 {
                    let (i, j) = ((2 * oi + di) as isize - 1, (2 * oj + dj) as isize - 1);
                    if (0..7).contains(&i) && (0..6).contains(&j) {
                        m = m.max(flat[n * 42 + i as usize * 6 + j as usize]);
                    }
                }
            }
            assert_eq!(yv[n * 12 + oi * 3 + oj], m);
        }
    }
    // Ties (ReLU zeros): the whole gradient goes to the first maximum in row-major order.
    let z = Var::from_tensor(&Tensor::zeros((1, 1, 4, 4), DType::F64, &Device::Cpu).unwrap()).unwrap();
    let tie_grad = || {
        let g = max_pool2d(z.as_tensor(), 3, 2, 1).unwrap().sum_all().unwrap().backward().unwrap();
        g.get(z.as_tensor()).unwrap().flatten_all().unwrap().to_vec1::<f64>().unwrap()
    };
    let mut want = vec![0.0; 16];
    // Windows start at rows/cols -1 and 1: first valid cells (0,0), (0,1), (1,0), (1,1).
    for idx in [0, 1, 4, 5] {
        want[idx] = 1.0;
    }
    assert_eq!(tie_grad(), want, "CPU kernel");
    assert_eq!(primitive_ops(tie_grad), want, "primitive ops");
}

/// Max |a - b| of two same-shape tensors.
fn max_diff(a: &Tensor, b: &Tensor) -> f64 {
    assert_eq!(a.dims(), b.dims());
    (a - b).unwrap().abs().unwrap().flatten_all().unwrap().max(0).unwrap().to_scalar::<f64>().unwrap()
}

#[test]
fn fused_cpu_kernels_match_primitive_ops_and_differentiate() {
    use lafm::nn::kernels;
    assert!(primitive_ops(|| !fused(&Device::Cpu)), "primitive_ops must switch this thread off the CPU kernels");
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    // Broadcasts over leading, middle, trailing and several dims.
    let big = [3, 4, 5];
    for small in [vec![5], vec![1, 4, 1], vec![3, 1, 5], vec![4, 1], vec![1, 1, 1], vec![3, 4, 5]] {
        let s = rand_var(&mut rng, &small);
        let want = s.as_tensor().broadcast_as(&big[..]).unwrap();
        assert_eq!(max_diff(&kernels::expand(s.as_tensor(), &big).unwrap(), &want), 0.0, "expand {small:?}");
        check(&format!("expand {small:?}"), std::slice::from_ref(&s), || kernels::expand(s.as_tensor(), &big));
    }
    let x = rand_var(&mut rng, &big);
    for small in [vec![5], vec![1, 4, 1], vec![3, 1, 5], vec![1, 1, 1]] {
        let dims: Vec<usize> = (0..3).filter(|&i| small.len() < 3 - i || small[i + small.len() - 3] == 1).collect();
        let want = x.as_tensor().sum_keepdim(dims).unwrap().reshape(&small[..]).unwrap();
        assert!(max_diff(&kernels::sum_to(x.as_tensor(), &small).unwrap(), &want) < 1e-12, "sum_to {small:?}");
        check(&format!("sum_to {small:?}"), std::slice::from_ref(&x), || kernels::sum_to(x.as_tensor(), &small));
    }
    // Both layouts of x @ w^T (small and large row counts).
    let w = rand_var(&mut rng, &[4, 5]);
    for rows in [3, 300] {
        let x = rand_var(&mut rng, &[rows, 5]);
        let want = x.as_tensor().matmul(&w.as_tensor().t().unwrap()).unwrap();
        assert!(max_diff(&kernels::matmul_t(x.as_tensor(), w.as_tensor()).unwrap(), &want) < 1e-12);
        check(&format!("matmul_t rows {rows}"), &[x.clone(), w.clone()], || kernels::matmul_t(x.as_tensor(), w.as_tensor()));
        // The fused linear (gemm on strides, from the bias rows), both orientations.
        let b = rand_var(&mut rng, &[4]);
        let want = want.broadcast_add(b.as_tensor()).unwrap();
        assert!(max_diff(&kernels::linear(x.as_tensor(), w.as_tensor(), b.as_tensor()).unwrap(), &want) < 1e-12, "linear rows {rows}");
        check(&format!("linear rows {rows}"), &[x.clone(), w.clone(), b.clone()], || {
            kernels::linear(x.as_tensor(), w.as_tensor(), b.as_tensor())
        });
    }
    // Convolutions: odd sizes, strides 1-2, padding 0-3, 1x1 and 7x7 kernels, with and without bias.
    for (c, o, h, w, k, stride, pad, bias) in
        [(3, 4, 7, 6, 3, 2, 1, true), (2, 3, 5, 5, 1, 2, 0, false), (2, 2, 9, 8, 7, 2, 3, false), (3, 2, 4, 5, 3, 1, 1, true)]
    {
        let x = rand_var(&mut rng, &[2, c, h, w]);
        let wt = rand_var(&mut rng, &[o, c, k, k]);
        let b = rand_var(&mut rng, &[o]);
        let bias = bias.then(|| b.as_tensor().clone());
        let mut want = x.as_tensor().conv2d(wt.as_tensor(), pad, stride, 1, 1).unwrap();
        if let Some(b) = &bias {
            want = want.broadcast_add(&b.reshape((1, o, 1, 1)).unwrap()).unwrap();
        }
        let got = kernels::conv2d(x.as_tensor(), wt.as_tensor(), bias.as_ref(), stride, pad).unwrap();
        assert!(max_diff(&got, &want) < 1e-12, "conv2d k{k} s{stride} p{pad}");
        let mut vars = vec![x.clone(), wt.clone()];
        if bias.is_some() {
            vars.push(b.clone());
        }
        check(&format!("conv2d k{k} s{stride} p{pad}"), &vars, || {
            kernels::conv2d(x.as_tensor(), wt.as_tensor(), bias.is_some().then_some(b.as_tensor()), stride, pad)
        });
    }
    // Row-wise ops against their primitive compositions.
    let x = rand_var(&mut rng, &[3, 2, 9]);
    let xs = (x.as_tensor() * 3.0).unwrap();
    let e = xs.broadcast_sub(&xs.max_keepdim(2).unwrap()).unwrap().exp().unwrap();
    let want = e.broadcast_div(&e.sum_keepdim(2).unwrap()).unwrap();
    assert!(max_diff(&kernels::softmax_last_dim(&xs).unwrap(), &want) < 1e-14);
    check("fused softmax", std::slice::from_ref(&x), || kernels::softmax_last_dim(&(x.as_tensor() * 3.0)?));
    let xc = x.as_tensor().broadcast_sub(&x.as_tensor().mean_keepdim(2).unwrap()).unwrap();
    let want = xc.broadcast_div(&(xc.sqr().unwrap().mean_keepdim(2).unwrap() + 1e-5).unwrap().sqrt().unwrap()).unwrap();
    assert!(max_diff(&kernels::normalize_last_dim(x.as_tensor(), 1e-5).unwrap(), &want) < 1e-12);
    check("fused layer norm", std::slice::from_ref(&x), || kernels::normalize_last_dim(x.as_tensor(), 1e-5));
    let y = rand_var(&mut rng, &[3, 2, 9]);
    assert!(max_diff(&kernels::relu(&xs).unwrap(), &xs.relu().unwrap()) == 0.0);
    check("relu", std::slice::from_ref(&x), || relu(&(x.as_tensor() * 3.0)?));
    let sum = (x.as_tensor() + y.as_tensor()).unwrap();
    assert!(max_diff(&kernels::add_relu(x.as_tensor(), y.as_tensor()).unwrap(), &sum.relu().unwrap()) == 0.0);
    check("add relu", &[x.clone(), y.clone()], || add_relu(x.as_tensor(), y.as_tensor()));
    let nan = Tensor::new(&[f64::NAN, -1.0, 2.0], &Device::Cpu).unwrap();
    let r = kernels::relu(&nan).unwrap().to_vec1::<f64>().unwrap();
    assert!(r[0].is_nan() && r[1] == 0.0 && r[2] == 2.0, "relu keeps NaN as torch does: {r:?}");
    let want = xs.gelu_erf().unwrap();
    assert!(max_diff(&kernels::gelu(&xs).unwrap(), &want) < 1e-12);
    check("fused gelu", std::slice::from_ref(&x), || kernels::gelu(&(x.as_tensor() * 3.0)?));
    // f32 runs the same kernels.
    let x32 = xs.to_dtype(DType::F32).unwrap();
    let d = (kernels::gelu(&x32).unwrap().to_dtype(DType::F64).unwrap() - xs.gelu_erf().unwrap()).unwrap();
    assert!(d.abs().unwrap().flatten_all().unwrap().max(0).unwrap().to_scalar::<f64>().unwrap() < 1e-5);
}

/// The kernel thresholds are fixed or given, never timed (a resumed run takes the first process's
/// kernels); the crossover `lafm bench gemm` reports is where AVX-512 wins at every larger side.
#[test]
fn kernel_thresholds_are_fixed_and_parsed() {
    use lafm::nn::isa::{DEFAULT_MIN_SIDE, crossover, min_sides};
    assert_eq!(min_sides(None).unwrap(), DEFAULT_MIN_SIDE);
    assert_eq!(min_sides(Some("64, never")).unwrap(), [64, usize::MAX]);
    for bad in ["64", "a,4", "1,2,3", ""] {
        let e = min_sides(Some(bad)).unwrap_err();
        assert!(e.contains("LAFM_ISA_MIN_SIDE") && e.contains("PACKED,TRANSPOSED"), "{e}");
    }
    assert_eq!(crossover(&[(4, 1.0, 2.0), (8, 1.0, 0.9), (16, 1.0, 2.0), (32, 1.0, 0.5), (64, 2.0, 1.0)]), 32);
    assert_eq!(crossover(&[(4, 1.0, 2.0), (8, 1.0, 2.0)]), usize::MAX);
}
