//! Real-time chunking (`lafm serve --rtc`): the vector-Jacobian product against finite differences,
//! beta = 0 is plain sampling bit for bit, guidance pulls the committed prefix toward the previous
//! chunk, and the request keys (`rtc_executed`, `rtc_delay`, `latent_code`) are checked with one
//! clear error that keeps the connection.

mod common;

use std::path::Path;
use std::sync::OnceLock;

use candle_core::{Device, Tensor};
use lafm::data::{self, Batch, DataConfig, Split};
use lafm::nn::{VarStore, randn};
use lafm::policy::rtc::{self, RtcConfig, Schedule};
use lafm::policy::{Condition, Config, Policy, flow};
use lafm::serve::{Mapping, Model, protocol};
use lafm::text;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A tiny policy (`method`) with every parameter drawn at random, so the decoder is far from its
/// zero initialisation, and a condition on 4 synthetic frames.
fn random_policy(method: &str) -> (Policy, Condition) {
    let cfg = Config::resolve("tiny", None, &[format!("method=\"{method}\""), "model.backbone.image_size=16".into()]).unwrap();
    let ds = data::open("synthetic:modes", Split::Val, 16, cfg.model.horizon, &DataConfig::default()).unwrap();
    let spec = ds.spec().clone();
    let mut vs = VarStore::frozen();
    let policy = Policy::new(&mut vs, cfg.method, &cfg.model, &spec, 0, &Device::Cpu).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for (_, v) in vs.iter() {
        let r: Vec<f32> = (0..v.elem_count()).map(|_| rng.random_range(-0.3..0.3)).collect();
        v.set(&Tensor::from_vec(r, v.dims(), &Device::Cpu).unwrap()).unwrap();
    }
    let table = text::embed_tasks(text::build(&cfg.model.text).unwrap().as_ref(), &spec.tasks, None, &Device::Cpu).unwrap();
    let samples: Vec<_> = (0..4).map(|i| ds.get(i * 7).unwrap()).collect();
    let batch = Batch::collate(&samples, &spec, &table, &Device::Cpu).unwrap();
    let cond = policy.condition(&batch.obs, None, None).unwrap();
    (policy, cond)
}

#[test]
fn the_vector_jacobian_product_matches_finite_differences() {
    let (p, cond) = random_policy("lafm");
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let dims = [4, p.spec.horizon, p.spec.action_dim];
    let x = randn(&mut rng, &dims, &Device::Cpu).unwrap();
    let y = randn(&mut rng, &dims, &Device::Cpu).unwrap();
    let w = Tensor::from_vec(rtc::prefix_weights(10, 3, 2, Schedule::Exp), (1, 10, 1), &Device::Cpu).unwrap();
    let tau = 0.3;
    let (_, g) = rtc::correction(&p, &cond, &x, tau, &y, &w, true).unwrap();
    let (_, e) = rtc::correction(&p, &cond, &x, tau, &y, &w, false).unwrap();
    // g = e^T dA^1/dx with e held fixed: the gradient of f(x) = sum(A^1(x) * e).
    let t = Tensor::full(tau as f32, 4, &Device::Cpu).unwrap();
    let f = |x: &Tensor| -> f64 {
        let a1 = (x + (p.velocity(&cond, x, &t).unwrap() * (1.0 - tau)).unwrap()).unwrap();
        (a1 * &e).unwrap().sum_all().unwrap().to_dtype(candle_core::DType::F64).unwrap().to_scalar::<f64>().unwrap()
    };
    let (xs, gs) = (x.flatten_all().unwrap().to_vec1::<f32>().unwrap(), g.flatten_all().unwrap().to_vec1::<f32>().unwrap());
    let es = e.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    let mut far_from_identity = 0;
    for i in (0..xs.len()).step_by(7) {
        let h = 1e-2f32;
        let at = |d: f32| {
            let mut v = xs.clone();
            v[i] += d;
            f(&Tensor::from_vec(v, &dims, &Device::Cpu).unwrap())
        };
        let num = (at(h) - at(-h)) / (2.0 * h as f64);
        assert!((num - gs[i] as f64).abs() <= 2e-2 * num.abs().max(0.1), "entry {i}: vjp {} vs finite difference {num}", gs[i]);
        far_from_identity += usize::from((gs[i] - es[i]).abs() > 1e-3);
    }
    assert!(far_from_identity > 5, "the decoder's Jacobian is not the identity here, so the check can fail");
}

#[test]
fn beta_zero_is_plain_sampling_bit_for_bit_and_guidance_inpaints_the_prefix() {
    for method in ["lafm", "fm"] {
        let (p, cond) = random_policy(method);
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let zeta = randn(&mut rng, &[4, 10, 4], &Device::Cpu).unwrap();
        let eps = p.source_of(&cond, &zeta).unwrap();
        let plain = flow::euler(&eps, 10, false, |x, tau| p.velocity(&cond, x, tau)).unwrap().0;
        let prev = randn(&mut rng, &[4, 10, 4], &Device::Cpu).unwrap();
        let (s, d) = (3, 2);
        let y = rtc::shift(&prev, s).unwrap();
        let w = rtc::prefix_weights(10, s, d, Schedule::Exp);
        let sigma = p.source_std(&cond).unwrap();
        assert_eq!(sigma.is_some(), method == "lafm");
        for jacobian in [true, false] {
            let cfg = |beta| RtcConfig { beta, schedule: Schedule::Exp, jacobian, clip: None };
            let guide = rtc::Guide { y: &y, w: &w, sigma: sigma.as_ref() };
            let zero = rtc::euler(&p, &cond, &eps, 10, &guide, &cfg(0.0)).unwrap();
            let bits = |t: &Tensor| t.flatten_all().unwrap().to_vec1::<f32>().unwrap().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&zero), bits(&plain), "{method}: beta = 0 is plain sampling");
            let guided = rtc::euler(&p, &cond, &eps, 10, &guide, &cfg(5.0)).unwrap();
            let gap = |a: &Tensor| (a.narrow(1, 0, d).unwrap() - y.narrow(1, 0, d).unwrap()).unwrap().abs().unwrap().mean_all().unwrap();
            let (g, u) = (gap(&guided).to_scalar::<f32>().unwrap(), gap(&plain).to_scalar::<f32>().unwrap());
            assert!(g < 0.5 * u, "{method} jacobian={jacobian}: the committed prefix moves toward the previous chunk ({g} vs {u})");
        }
    }
}

/// A trained tiny LAFM checkpoint (shared).
fn checkpoint() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let st = common::lafm_bin()
            .args(["train", "--preset", "tiny", "--dataset", "synthetic:modes", "--steps", "3", "--quiet", "--out"])
            .arg(dir.path())
            .status()
            .unwrap();
        assert!(st.success(), "lafm train failed");
        dir
    })
    .path()
}

fn request(m: &Model, extra: Vec<(&str, rmpv::Value)>) -> Vec<u8> {
    let spec = m.spec();
    let image = lafm::serve::RawImage { height: 32, width: 32, data: vec![90; 32 * 32 * 3] };
    let rmpv::Value::Map(mut entries) = m.request(&[image], &vec![0.1; spec.state_dim], &spec.tasks[0]) else { unreachable!() };
    entries.extend(extra.into_iter().map(|(k, v)| (rmpv::Value::from(k), v)));
    protocol::pack(&rmpv::Value::Map(entries))
}

#[test]
fn serve_keys_are_checked_and_guide_only_with_a_previous_chunk() {
    let int = |v: i64| rmpv::Value::from(v);
    let mut m = Model::load(checkpoint(), None, Mapping::Dataset, 10, None).unwrap();
    let keys = |s, d| vec![(protocol::RTC_EXECUTED, int(s)), (protocol::RTC_DELAY, int(d))];
    // Without --rtc, the keys are refused (and the error keeps the connection).
    let e = m.handle(&request(&m, keys(5, 2)), &mut m.session(0)).unwrap_err();
    assert!(e.downcast_ref::<lafm::serve::Recoverable>().is_some() && format!("{e:#}").contains("lafm serve --rtc"), "{e:#}");
    m.set_rtc(RtcConfig { beta: 5.0, schedule: Schedule::Exp, jacobian: true, clip: None }, None).unwrap();
    let mut session = m.session(0);
    let first = m.handle(&request(&m, keys(5, 2)), &mut session).unwrap();
    assert_eq!(first.rtc, None, "no previous chunk yet: plain sampling");
    let second = m.handle(&request(&m, keys(5, 2)), &mut session).unwrap();
    assert_eq!(second.rtc, Some((5, 2)));
    assert!(second.code.is_some(), "lafm reports its latent action");
    session.reset();
    assert_eq!(m.handle(&request(&m, keys(5, 2)), &mut session).unwrap().rtc, None, "an episode boundary forgets the chunk");
    for (extra, needle) in [
        (keys(5, 6), "exceed the horizon"),
        (keys(11, 0), "larger than the horizon"),
        (vec![(protocol::RTC_EXECUTED, int(-1))], "non-negative integer, got -1"),
        (vec![(protocol::RTC_EXECUTED, rmpv::Value::from("5"))], "non-negative integer, got a string"),
        (vec![(protocol::RTC_DELAY, int(1))], "rtc_delay needs rtc_executed"),
        (vec![(protocol::LATENT_CODE, int(8))], "code 8 is out of range 0..7"),
    ] {
        let e = m.handle(&request(&m, extra), &mut session).unwrap_err();
        assert!(e.downcast_ref::<lafm::serve::Recoverable>().is_some(), "{needle}: {e:#}");
        assert!(format!("{e:#}").contains(needle), "'{e:#}' lacks '{needle}'");
    }
    // Steering: the request's code, else --code, else the classifier's.
    let fixed = m.handle(&request(&m, vec![(protocol::LATENT_CODE, int(3))]), &mut m.session(1)).unwrap();
    assert_eq!(fixed.code, Some(3));
    m.set_code(6).unwrap();
    assert_eq!(m.handle(&request(&m, vec![]), &mut m.session(1)).unwrap().code, Some(6));
    assert!(format!("{:#}", m.set_code(8).unwrap_err()).contains("0..7"));
}
