//! The latent action model: NSVQ gradients and dead-code replacement, gradients of every
//! parameter, deterministic labelling, resume, bad input, and (ignored) a real learning run.

mod common;

use std::path::Path;

use common::{lafm_bin, run_opts};
use std::sync::atomic::AtomicBool;

use candle_core::{DType, Device, Tensor, Var};
use lafm::data::FrameSource;
use lafm::data::moving::{self, Moving};
use lafm::lam::nsvq::Nsvq;
use lafm::lam::train::{load_batch, pairs};
use lafm::lam::{self, Lam, LamConfig, Source};
use lafm::nn::{Builder, Ctx, Mask, Streams, VarStore, read_safetensors};
use lafm::train::{Outcome, RunOptions};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A LAM small enough to train a few steps in a second or two.
fn small(extra: &[&str]) -> LamConfig {
    let mut o: Vec<String> = [
        "model.image_size=16",
        "model.patch_size=8",
        "model.d_model=32",
        "model.ff_dim=64",
        "model.enc_layers=1",
        "model.dec_layers=1",
        "model.latent_dim=8",
        "model.num_codes=8",
        "model.dropout=0.1",
        "train.batch_size=8",
        "train.steps=12",
        "train.warmup_steps=2",
        "train.log_every=2",
        "train.checkpoint_every=4",
        "vq.replace_every=3",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    o.extend(extra.iter().map(|s| s.to_string()));
    LamConfig::resolve("tiny", None, &o).unwrap()
}

fn sources() -> Vec<Source> {
    vec![Source { dataset: "synthetic:moving".into(), camera: moving::CAMERA.into() }]
}

/// x̂ (training mode, fixed noise) as a function of x and the codebook, in f64.
fn nsvq_f64(vq: &Nsvq, x: &Tensor) -> Tensor {
    vq.forward(x, &mut Ctx::train(&mut Streams::new(3, 0, 0, x.dim(0).unwrap()))).unwrap().0
}

#[test]
fn nsvq_gradients_match_finite_differences() {
    let mut vs = VarStore::default();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let vq = Nsvq::new(&mut Builder::new(&mut vs, &mut rng, Device::Cpu, DType::F64), 5, 4).unwrap();
    let codebook = vs.get("codebook").unwrap().clone();
    let xv: Vec<f64> = (0..6 * 4).map(|_| rng.random_range(-1.0..1.0)).collect();
    let x = Var::from_tensor(&Tensor::from_vec(xv, (6, 4), &Device::Cpu).unwrap()).unwrap();
    let r: Vec<f64> = (0..6 * 4).map(|_| rng.random_range(-1.0..1.0)).collect();
    let r = Tensor::from_vec(r, (6, 4), &Device::Cpu).unwrap();
    let scalar = || nsvq_f64(&vq, x.as_tensor()).mul(&r).unwrap().sum_all().unwrap().to_scalar::<f64>().unwrap();
    let grads = nsvq_f64(&vq, x.as_tensor()).mul(&r).unwrap().sum_all().unwrap().backward().unwrap();
    let picked = vq.nearest(x.as_tensor()).unwrap();
    for (name, var) in [("x", &x), ("codebook", &codebook)] {
        let g =
            grads.get(var.as_tensor()).unwrap_or_else(|| panic!("{name}: no gradient")).flatten_all().unwrap().to_vec1::<f64>().unwrap();
        let base = var.as_tensor().flatten_all().unwrap().to_vec1::<f64>().unwrap();
        for i in 0..base.len() {
            let h = 1e-6;
            let mut p = base.clone();
            p[i] += h;
            var.set(&Tensor::from_vec(p.clone(), var.dims(), &Device::Cpu).unwrap()).unwrap();
            let lp = scalar();
            p[i] -= 2.0 * h;
            var.set(&Tensor::from_vec(p, var.dims(), &Device::Cpu).unwrap()).unwrap();
            let lm = scalar();
            var.set(&Tensor::from_vec(base.clone(), var.dims(), &Device::Cpu).unwrap()).unwrap();
            let fd = (lp - lm) / (2.0 * h);
            assert!((fd - g[i]).abs() <= 1e-5 * (1.0 + fd.abs()), "{name}[{i}]: autograd {} vs finite difference {fd}", g[i]);
        }
        if name == "codebook" {
            // The picked codes learn through the residual norm; the others get nothing.
            for k in 0..5 {
                let norm: f64 = g[k * 4..(k + 1) * 4].iter().map(|v| v.abs()).sum();
                assert_eq!(norm > 0.0, picked.contains(&(k as u32)), "code {k}: gradient {norm}, picked {picked:?}");
            }
        }
    }
    // Inference gives the code itself.
    let (e, idx) = vq.forward(x.as_tensor(), &mut Ctx::eval()).unwrap();
    let cb = codebook.as_tensor().to_vec2::<f64>().unwrap();
    for (row, k) in e.to_vec2::<f64>().unwrap().iter().zip(idx) {
        assert_eq!(row, &cb[k as usize]);
    }
}

#[test]
fn nsvq_noise_has_the_residual_norm() {
    let mut vs = VarStore::default();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let vq = Nsvq::new(&mut Builder::new(&mut vs, &mut rng, Device::Cpu, DType::F32), 8, 6).unwrap();
    let x = Tensor::randn(0f32, 1.0, (10, 6), &Device::Cpu).unwrap();
    let (x_hat, idx) = vq.forward(&x, &mut Ctx::train(&mut Streams::new(1, 0, 0, 10))).unwrap();
    let e = vq.codebook.index_select(&Tensor::new(idx.as_slice(), &Device::Cpu).unwrap(), 0).unwrap();
    let norm = |t: Tensor| t.sqr().unwrap().sum(1).unwrap().sqrt().unwrap().to_vec1::<f32>().unwrap();
    for (a, b) in norm((&x_hat - &x).unwrap()).iter().zip(norm((&x - &e).unwrap())) {
        assert!((a - b).abs() < 1e-4, "‖x̂ − x‖ = {a}, ‖x − e‖ = {b}");
    }
}

#[test]
fn dead_code_replacement_revives_unused_codes() {
    let mut vs = VarStore::default();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let vq = Nsvq::new(&mut Builder::new(&mut vs, &mut rng, Device::Cpu, DType::F32), 8, 4).unwrap();
    let cb = vs.get("codebook").unwrap().clone();
    let before = cb.as_tensor().to_vec2::<f32>().unwrap();
    // Ten batches near codes 0 and 1 only.
    let near = |k: usize, rng: &mut ChaCha8Rng| -> Vec<f32> { before[k].iter().map(|v| v + rng.random_range(-0.01..0.01)).collect() };
    for _ in 0..10 {
        let rows: Vec<f32> = (0..16).flat_map(|i| near(i % 2, &mut rng)).collect();
        let idx = vq.nearest(&Tensor::from_vec(rows, (16, 4), &Device::Cpu).unwrap()).unwrap();
        assert!(idx.iter().all(|&k| k < 2), "{idx:?}");
        vq.record(&idx).unwrap();
    }
    let revived = vq.replace_dead(&cb, 10, 0.1, 0.05, &mut rng).unwrap();
    assert_eq!(revived, vec![2, 3, 4, 5, 6, 7]);
    assert!(vq.usage.as_tensor().to_vec1::<f32>().unwrap().iter().all(|&u| u == 0.0), "counters reset");
    let after = cb.as_tensor().to_vec2::<f32>().unwrap();
    assert_eq!(after[..2], before[..2], "live codes stay");
    let dist = |a: &[f32], b: &[f32]| a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f32>().sqrt();
    for k in 2..8 {
        let to_live = dist(&after[k], &after[0]).min(dist(&after[k], &after[1]));
        assert!(to_live > 0.0 && to_live < 0.2 * dist(&after[0], &after[1]), "code {k} is a perturbed live code ({to_live})");
    }
    // Data around the live codes now also picks revived codes.
    let rows: Vec<f32> = (0..400)
        .flat_map(|i| {
            let mut r = near(i % 2, &mut rng);
            r.iter_mut().for_each(|v| *v += rng.random_range(-0.1..0.1));
            r
        })
        .collect();
    let idx = vq.nearest(&Tensor::from_vec(rows, (400, 4), &Device::Cpu).unwrap()).unwrap();
    assert!(idx.iter().any(|&k| k >= 2), "no revived code is ever picked");
}

#[test]
fn every_parameter_receives_a_gradient() {
    let cfg = small(&[]);
    let dev = Device::Cpu;
    let (frames, all) = lam::train::open_sources(&cfg, &sources()).unwrap();
    let refs: Vec<&dyn FrameSource> = frames.iter().map(|f| f.as_ref()).collect();
    let (x0, x1, copy) = load_batch(&refs, &all[..16], 16, 8, &dev).unwrap();
    assert!(copy > 0.0);
    let mut vs = VarStore::default();
    let model = Lam::new(&mut vs, &cfg.model, 0, &dev).unwrap();
    let o = model.forward(&x0, &x1, &mut Ctx::train(&mut Streams::new(0, 0, 0, 16))).unwrap();
    assert_eq!(o.pred.dims(), x1.dims());
    let grads = (&o.pred - &x1).unwrap().sqr().unwrap().mean_all().unwrap().backward().unwrap();
    let missing: Vec<&String> = vs
        .iter()
        .filter(|(_, v)| grads.get(v.as_tensor()).is_none_or(|g| g.abs().unwrap().sum_all().unwrap().to_scalar::<f32>().unwrap() == 0.0))
        .map(|(n, _)| n)
        .collect();
    assert!(missing.is_empty(), "no gradient for {missing:?}");
    for name in [
        "encoder.blocks.0.spatial_attn.in_proj_weight",
        "encoder.blocks.0.temporal_attn.in_proj_weight",
        "vq.codebook",
        "decoder.layers.0.self_attn.in_proj_weight",
        "decoder.head.weight",
    ] {
        assert!(vs.get(name).is_some(), "{name}");
    }
}

#[test]
fn temporal_attention_is_causal() {
    // The first frame's tokens must not depend on the second frame.
    let blk = lafm::nn::MultiheadAttention::new(
        &mut Builder::new(&mut VarStore::default(), &mut ChaCha8Rng::seed_from_u64(0), Device::Cpu, DType::F32),
        32,
        4,
        0.0,
    )
    .unwrap();
    let a = Tensor::randn(0f32, 1.0, (3, 2, 32), &Device::Cpu).unwrap();
    let b = Tensor::cat(&[a.narrow(1, 0, 1).unwrap(), Tensor::randn(0f32, 1.0, (3, 1, 32), &Device::Cpu).unwrap()], 1).unwrap();
    let ya = blk.self_attn(&a, Mask::Causal, &mut Ctx::eval()).unwrap();
    let yb = blk.self_attn(&b, Mask::Causal, &mut Ctx::eval()).unwrap();
    let first = |y: &Tensor| y.narrow(1, 0, 1).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap();
    assert_eq!(first(&ya), first(&yb));
    assert_ne!(
        ya.narrow(1, 1, 1).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap(),
        yb.narrow(1, 1, 1).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap()
    );
}

#[test]
fn pairs_are_clamped_and_short_datasets_rejected() {
    let m = Moving { seed: 0, episodes: 2, frames_per_episode: 6, fps: 4.0 };
    let p = pairs("m", &m, 4, 0).unwrap();
    assert_eq!(p.len(), 12);
    assert_eq!((p[0].from, p[0].to), (0, 4));
    assert_eq!((p[3].from, p[3].to), (3, 5), "clamped at the episode end");
    assert_eq!((p[6].from, p[6].to), (6, 10));
    let short = Moving { seed: 0, episodes: 3, frames_per_episode: 4, fps: 4.0 };
    let e = pairs("short", &short, 4, 0).unwrap_err();
    assert!(format!("{e:#}").contains("every episode is shorter than the pair offset T = 4"), "{e:#}");
    // Frames are deterministic and the class is the episode's.
    assert_eq!(m.frame(7, 16).unwrap(), m.frame(7, 16).unwrap());
    assert_ne!(m.frame(7, 16).unwrap(), m.frame(9, 16).unwrap());
    assert_eq!(m.motion_class(6).unwrap(), m.motion_class(11).unwrap());
}

fn weights(run: &Path) -> Vec<(String, Vec<f32>)> {
    let mut w: Vec<_> = read_safetensors(&run.join("checkpoint/model.safetensors"))
        .unwrap()
        .into_iter()
        .map(|(k, t)| (k, t.flatten_all().unwrap().to_dtype(DType::F32).unwrap().to_vec1::<f32>().unwrap()))
        .collect();
    w.sort_by(|a, b| a.0.cmp(&b.0));
    w
}

#[test]
fn interrupted_then_resumed_equals_uninterrupted() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = small(&[]);
    let never = AtomicBool::new(false);
    let full = tmp.path().join("full");
    assert_eq!(lam::train::run(&cfg, &sources(), &run_opts(&full, false, &never)).unwrap(), Outcome::Finished { step: 12 });
    let split = tmp.path().join("split");
    let now = AtomicBool::new(true);
    assert_eq!(lam::train::run(&cfg, &sources(), &run_opts(&split, false, &now)).unwrap(), Outcome::Interrupted { step: 1 });
    assert_eq!(lam::train::run(&cfg, &sources(), &run_opts(&split, true, &never)).unwrap(), Outcome::Finished { step: 12 });
    let (a, b) = (weights(&full), weights(&split));
    assert!(a.iter().any(|(k, _)| k == "vq.usage"), "usage counters are saved");
    for ((ka, va), (kb, vb)) in a.iter().zip(&b) {
        assert_eq!(ka, kb);
        assert!(va == vb, "{ka} differs after resume");
    }
    let lines = |d: &Path| std::fs::read_to_string(d.join("metrics.jsonl")).unwrap().lines().count();
    assert_eq!(lines(&full), lines(&split));
    let err = lam::train::run(&cfg, &sources(), &run_opts(&full, false, &never)).unwrap_err();
    assert!(format!("{err:#}").contains("already holds a training run"), "{err:#}");
}

#[test]
fn divergence_stops_with_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = small(&["train.lr=1e12", "train.grad_clip=0", "train.warmup_steps=0", "train.steps=100", "train.checkpoint_every=1"]);
    let never = AtomicBool::new(false);
    let err = lam::train::run(&cfg, &sources(), &run_opts(tmp.path(), false, &never)).unwrap_err();
    assert!(format!("{err:#}").contains("LAM training diverged at step"), "{err:#}");
    assert!(lam::load(tmp.path(), &Device::Cpu).is_ok(), "the last good checkpoint stays loadable");
}

#[test]
fn labelling_is_deterministic_and_complete() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let never = AtomicBool::new(false);
    lam::train::run(&small(&["train.steps=4"]), &sources(), &run_opts(&run, false, &never)).unwrap();
    let label = |out: &str, batch: &str| {
        let o = lafm_bin()
            .args([
                "lam",
                "label",
                "--checkpoint",
                run.to_str().unwrap(),
                "--dataset",
                "synthetic:moving",
                "--camera",
                moving::CAMERA,
                "--quiet",
                "--batch-size",
                batch,
                "--out",
            ])
            .arg(tmp.path().join(out))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(tmp.path().join(out).join("latent_action.json")).unwrap()).unwrap();
        assert!(tmp.path().join(out).join("latent_action_histogram.png").is_file());
        v
    };
    let (a, b) = (label("a", "64"), label("b", "37"));
    let la: Vec<i64> = a["latent_action"].as_array().unwrap().iter().map(|v| v.as_i64().unwrap()).collect();
    assert_eq!(la.len(), Moving::standard().len(), "one label per frame");
    assert!(la.iter().all(|&k| (0..8).contains(&k)));
    assert_eq!(a["latent_action"], b["latent_action"], "labels depend on nothing but checkpoint and data");
    let hist: Vec<u64> = a["histogram"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
    assert_eq!(hist.iter().sum::<u64>() as usize, la.len());
    // Never overwrites.
    let o = lafm_bin()
        .args(["lam", "label", "--checkpoint", run.to_str().unwrap(), "--dataset", "synthetic:moving", "--camera", moving::CAMERA, "--out"])
        .arg(tmp.path().join("a"))
        .output()
        .unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("already exists"));

    // inspect writes its PNGs.
    let out = tmp.path().join("inspect");
    let o = lafm_bin()
        .args(["lam", "inspect", "--checkpoint", run.to_str().unwrap(), "--dataset", "synthetic:moving", "--pairs", "64", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["predictions.png", "codes.png", "usage.png", "inspect.json"] {
        assert!(out.join(f).is_file(), "{f}");
    }
}

fn lerobot(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/lerobot").join(name).display().to_string()
}

#[test]
fn trains_on_mixed_lerobot_folders_and_labels_a_copy() {
    use lafm::data::lerobot::{LeRobotDataset, validate::validate};
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let never = AtomicBool::new(false);
    // Two datasets mixed (v3.0 video and v2.1 PNG layouts), 10 fps: pairs T = 10 frames apart.
    let mixed = vec![
        Source { dataset: lerobot("v30_video"), camera: "observation.images.top".into() },
        Source { dataset: lerobot("v21_image"), camera: "observation.images.top".into() },
    ];
    let (_, all) = lam::train::open_sources(&small(&[]), &mixed).unwrap();
    assert_eq!(all.len(), 72);
    assert_eq!((all[0].from, all[0].to, all[40].source), (0, 10, 1));
    assert_eq!(lam::train::run(&small(&["train.steps=2"]), &mixed, &run_opts(&run, false, &never)).unwrap(), Outcome::Finished { step: 2 });

    let out = tmp.path().join("labelled");
    let o = lafm_bin()
        .args([
            "lam",
            "label",
            "--checkpoint",
            run.to_str().unwrap(),
            "--dataset",
            &lerobot("v30_video"),
            "--camera",
            "observation.images.top",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let meta: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("meta/latent_action.json")).unwrap()).unwrap();
    let labels: Vec<i64> = meta["latent_action"].as_array().unwrap().iter().map(|v| v.as_i64().unwrap()).collect();
    assert_eq!(meta["pair_offset"], 10);
    assert!(out.join("meta/latent_action_histogram.png").is_file());
    assert!(validate(&out).is_empty(), "{:?}", validate(&out));
    let ds = LeRobotDataset::open(&out).unwrap();
    assert_eq!(ds.columns.integer["latent_action"], labels, "the column holds the labels, one per frame");
    assert_eq!(ds.feature("latent_action").unwrap().dtype, "int64");

    let e = cli_err(&[
        "lam",
        "label",
        "--checkpoint",
        run.to_str().unwrap(),
        "--dataset",
        &lerobot("v30_video"),
        "--camera",
        "observation.images.side",
        "--out",
        tmp.path().join("x").to_str().unwrap(),
    ]);
    assert!(e.contains("no camera 'observation.images.side'"), "{e}");
}

fn cli_err(args: &[&str]) -> String {
    let out = lafm_bin().args(args).output().unwrap();
    assert!(!out.status.success(), "{args:?} should fail");
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    err
}

#[test]
fn bad_input_gives_one_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("x").display().to_string();
    let base = ["lam", "train", "--dataset", "synthetic:moving"];
    let e = cli_err(&[&base[..], &["--camera", "observation.images.wrist", "--out", &d]].concat());
    assert!(e.contains("camera 'observation.images.wrist' not in dataset"), "{e}");
    let e = cli_err(&[&base[..], &["--camera", moving::CAMERA, "--set", "pairs.frames=8", "--out", &d]].concat());
    assert!(e.contains("every episode is shorter than the pair offset T = 8"), "{e}");
    let e = cli_err(&[&base[..], &["--camera", moving::CAMERA, "--set", "model.patch_size=7", "--out", &d]].concat());
    assert!(e.contains("model.patch_size"), "{e}");
    let e = cli_err(&["lam", "train", "--dataset", "synthetic:nope", "--camera", "c", "--out", &d]);
    assert!(e.contains("unknown synthetic video"), "{e}");

    // A policy checkpoint is not a LAM, and a LAM is not a policy.
    let never = AtomicBool::new(false);
    let policy_run = tmp.path().join("policy");
    let pcfg = lafm::policy::Config::resolve(
        "tiny",
        None,
        &[
            "model.d_model=32".into(),
            "model.backbone.image_size=16".into(),
            "model.backbone.channels=[8,16]".into(),
            "train.steps=1".into(),
            "train.batch_size=4".into(),
        ],
    )
    .unwrap();
    lafm::policy::train::run(&pcfg, &run_opts(&policy_run, false, &never)).unwrap();
    let e = cli_err(&[
        "lam",
        "label",
        "--checkpoint",
        policy_run.to_str().unwrap(),
        "--dataset",
        "synthetic:moving",
        "--camera",
        moving::CAMERA,
        "--out",
        &d,
    ]);
    assert!(e.contains("kind 'lafm-policy' is not a latent action model"), "{e}");
    let lam_run = tmp.path().join("lam");
    lam::train::run(&small(&["train.steps=1"]), &sources(), &run_opts(&lam_run, false, &never)).unwrap();
    let e = cli_err(&["eval-offline", "--checkpoint", lam_run.to_str().unwrap()]);
    assert!(e.contains("kind 'lafm-lam' is not a policy"), "{e}");
    let e = cli_err(&[
        "lam",
        "inspect",
        "--checkpoint",
        lam_run.to_str().unwrap(),
        "--dataset",
        "synthetic:moving",
        "--camera",
        "nope",
        "--out",
        &d,
    ]);
    assert!(e.contains("camera 'nope' not in dataset"), "{e}");
}

/// The tiny LAM learns motion: on held-out episodes (another seed) its prediction beats copying
/// the last frame and its codes carry the true motion class.
/// `cargo test --release --test lam -- --ignored --nocapture`
#[test]
#[ignore]
fn tiny_lam_learns_the_motion_classes() {
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let steps = std::env::var("LAM_TEST_STEPS").map(|s| s.parse().unwrap()).unwrap_or(1500);
    let cfg = LamConfig::resolve(
        "tiny",
        None,
        &["model.image_size=32".into(), "model.patch_size=8".into(), format!("train.steps={steps}"), "train.log_every=100".into()],
    )
    .unwrap();
    let never = AtomicBool::new(false);
    lam::train::run(&cfg, &sources(), &RunOptions { out: run.clone(), resume: false, show_progress: true, interrupt: &never }).unwrap();
    let m = lam::load(&run, &Device::Cpu).unwrap();
    let held_out = Moving { seed: 1, episodes: 120, ..Moving::standard() };
    let offset = cfg.pairs.offset(held_out.fps());
    let full: Vec<_> = pairs("held-out", &held_out, offset, 0).unwrap().into_iter().filter(|p| p.to == p.from + offset).collect();
    let src: [&dyn FrameSource; 1] = [&held_out];
    let (mut se, mut copy_se, mut codes, mut classes) = (0f64, 0f64, Vec::new(), Vec::new());
    for chunk in full.chunks(64) {
        let (x0, x1, copy) = load_batch(&src, chunk, 32, 8, &Device::Cpu).unwrap();
        let k = m.lam.codes(&x0, &x1).unwrap();
        let z = m.lam.vq.codebook.index_select(&Tensor::new(k.as_slice(), &Device::Cpu).unwrap(), 0).unwrap();
        let pred = m.lam.decode(&x0, &z, &mut Ctx::eval()).unwrap();
        se += (pred - &x1).unwrap().sqr().unwrap().mean_all().unwrap().to_scalar::<f32>().unwrap() as f64 * chunk.len() as f64;
        copy_se += copy as f64 * chunk.len() as f64;
        codes.extend(k.into_iter().map(|c| c as usize));
        classes.extend(chunk.iter().map(|p| held_out.motion_class(p.from).unwrap()));
    }
    let (mse, copy_mse) = (se / full.len() as f64, copy_se / full.len() as f64);
    let score = lafm::eval::nmi(&codes, &classes);
    let mut hist = vec![0usize; cfg.model.num_codes];
    codes.iter().for_each(|&c| hist[c] += 1);
    let (usage, ppl) = lam::nsvq::usage_stats(&hist);
    println!(
        "held-out pairs {}: MSE {mse:.5}, copy-last-frame MSE {copy_mse:.5} (ratio {:.3}), NMI(code, motion class) {score:.3}, codebook usage {usage:.3}, perplexity {ppl:.2}",
        full.len(),
        mse / copy_mse
    );
    println!(
        "codes per class: {:?}",
        (0..moving::CLASSES)
            .map(|c| {
                let mut h = vec![0; cfg.model.num_codes];
                codes.iter().zip(&classes).filter(|(_, k)| **k == c).for_each(|(k, _)| h[*k] += 1);
                h
            })
            .collect::<Vec<_>>()
    );
    assert!(mse < 0.7 * copy_mse, "prediction MSE {mse} not clearly below the copy baseline {copy_mse}");
    assert!(score >= 0.5, "NMI {score} < 0.5");
}

/// The quickstart's demonstrations: written as LeRobot v3.0, read back as policy samples whose
/// task names the motion and whose un-normalised chunk is that motion's velocity (+ small noise).
#[test]
fn quickstart_demonstrations_round_trip_as_a_lerobot_dataset() {
    use lafm::data::lerobot::{LeRobotDataset, LeRobotSamples, write_dataset};
    use lafm::data::{Dataset, Split};
    let tmp = tempfile::tempdir().unwrap();
    let m = Moving { seed: 3, episodes: 12, frames_per_episode: 16, fps: 8.0 };
    let (demos, classes) = m.demonstrations(16, 0.01);
    let root = tmp.path().join("demos");
    write_dataset(&root, m.fps, &demos).unwrap();
    let ds = std::sync::Arc::new(LeRobotDataset::open(&root).unwrap());
    assert_eq!((ds.num_frames(), ds.fps()), (12 * 16, 8.0));
    let cfg = lafm::data::DataConfig { val_fraction: 0.0, workers: 0, ..Default::default() };
    let samples = LeRobotSamples::new(ds.clone(), Split::Train, 16, 4, &cfg).unwrap();
    let norm = samples.spec().norm.clone().unwrap();
    for i in [0, 17, 100, 191] {
        let s = samples.get(i).unwrap();
        let class = classes[i / 16];
        assert_eq!(samples.spec().tasks[s.task_index], moving::CLASS_TASK[class]);
        let mut a = s.actions.clone();
        norm.action.unnormalize(norm.mode, &mut a);
        for (k, v) in a.iter().enumerate() {
            assert!((v - moving::VELOCITY[class][k % 2]).abs() < 0.05, "frame {i}: action {v} vs class {class}");
        }
    }
    // The frames are the FrameSource's own (PNG round trip is exact up to 8-bit quantisation).
    let cam = ds.camera(moving::CAMERA).unwrap();
    let (a, b) = (cam.frame(20, 16).unwrap(), m.frame(20, 16).unwrap());
    assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= 0.5 / 255.0 + 1e-6));
}
