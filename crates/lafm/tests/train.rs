//! Training engine: gradients reach every parameter, resume is bit-exact, bad input is refused.

mod common;

use std::path::Path;

use common::{assert_same_weights, lafm_bin, run_opts};
use std::sync::atomic::AtomicBool;

use candle_core::Device;
use lafm::data::{self, Batch, Split};
use lafm::nn::{Ctx, Streams, VarStore};
use lafm::policy::Config;
use lafm::policy::train;
use lafm::policy::{Means, Policy};
use lafm::text;
use lafm::train::{Outcome, RunOptions, optim};

/// A configuration small enough for a test to train in a second or two.
fn small(extra: &[&str]) -> Config {
    let mut o: Vec<String> = [
        "model.prior_fit=\"learned\"", // the paper's priors; `extra` may fit them instead
        "model.d_model=32",
        "model.ff_dim=64",
        "model.enc_layers=1",
        "model.dec_layers=1",
        "model.backbone.channels=[8,16]",
        "model.backbone.image_size=16",
        "model.dropout=0.1",
        "train.batch_size=8",
        "train.steps=24",
        "train.warmup_steps=4",
        "train.log_every=4",
        "train.checkpoint_every=8",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    o.extend(extra.iter().map(|s| s.to_string()));
    Config::resolve("tiny", None, &o).unwrap()
}

#[test]
fn every_parameter_receives_a_gradient() {
    let resnet = ["method=\"lafm\"", "model.backbone.kind=\"resnet18\"", "model.backbone.image_size=32"];
    let sigma1 = ["method=\"lafm\"", "model.learn_sigma=false", "model.code_train=\"label\""];
    for extra in [
        &["method=\"lafm\""][..],
        &["method=\"lafm\"", "model.prior_shape=\"chunk\""],
        &sigma1,
        &["method=\"lafm\"", "model.sigma_floor=0.5", "model.code_train=\"sample\"", "model.kl_probs=\"detached\""],
        &["method=\"lafm\"", "model.prior_fit=\"moments\""],
        &["method=\"fm\""],
        &["method=\"fm_lac\"", "model.code_train=\"label\""],
        &["method=\"fm_lac\"", "model.code_train=\"sample\""],
        &["method=\"fm_lac\""],
        &resnet,
    ] {
        let cfg = small(extra);
        let dev = Device::Cpu;
        let ds = data::open(&cfg.dataset, Split::Train, cfg.model.backbone.image_size, cfg.model.horizon, &cfg.data).unwrap();
        let spec = ds.spec().clone();
        let table = text::embed_tasks(text::build(&cfg.model.text).unwrap().as_ref(), &spec.tasks, None, &dev).unwrap();
        let samples: Vec<_> = (0..16).map(|i| ds.get(i).unwrap()).collect();
        let batch = Batch::collate(&samples, &spec, &table, &dev).unwrap();
        let mut vs = VarStore::default();
        let policy = Policy::new(&mut vs, cfg.method, &cfg.model, &spec, 0, &dev).unwrap();
        let mut opt = optim::AdamW::new(&cfg.train, policy.lr_groups(&cfg.train));
        // adaLN-Zero and the zero final layer block gradients to earlier layers until they move:
        // after two updates every parameter must take part.
        let mut missing = Vec::new();
        for step in 0..3 {
            let mut streams = Streams::new(0, step, 0, 16);
            let noise = policy.train_noise(&mut streams, &dev).unwrap();
            let means = Means::of(&batch).unwrap();
            let losses = policy.loss(&batch, &noise, &means, &mut Ctx::train(&mut streams)).unwrap();
            let grads = losses.total.backward().unwrap();
            missing = vs
                .iter()
                .filter(|(_, v)| {
                    grads.get(v.as_tensor()).is_none_or(|g| g.abs().unwrap().sum_all().unwrap().to_scalar::<f32>().unwrap() == 0.0)
                })
                .map(|(n, _)| n.clone())
                .collect();
            if step < 2 {
                opt.step(&vs, &grads, 1e-2, 1.0).unwrap();
            }
        }
        assert!(missing.is_empty(), "{:?} {:?}: no gradient for {missing:?}", cfg.method, cfg.model.prior_shape);
    }
}

#[test]
fn interrupted_then_resumed_equals_uninterrupted() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = small(&[]);
    let never = AtomicBool::new(false);
    let full = tmp.path().join("full");
    assert_eq!(train::run(&cfg, &run_opts(&full, false, &never)).unwrap(), Outcome::Finished { step: 24 });

    // An interrupt raised before the first step stops after step 1 with a checkpoint.
    let split = tmp.path().join("split");
    let now = AtomicBool::new(true);
    assert_eq!(train::run(&cfg, &run_opts(&split, false, &now)).unwrap(), Outcome::Interrupted { step: 1 });
    assert_eq!(train::run(&cfg, &run_opts(&split, true, &never)).unwrap(), Outcome::Finished { step: 24 });
    assert_same_weights(&full, &split);
    let lines = std::fs::read_to_string(split.join("metrics.jsonl")).unwrap();
    let full_lines = std::fs::read_to_string(full.join("metrics.jsonl")).unwrap();
    assert_eq!(lines.lines().count(), full_lines.lines().count(), "metrics continue without gaps or repeats");
}

#[test]
fn ctrl_c_on_the_cli_checkpoints_and_resume_matches() {
    let tmp = tempfile::tempdir().unwrap();
    let set = [
        "model.d_model=32",
        "model.enc_layers=1",
        "model.dec_layers=1",
        "model.backbone.image_size=16",
        "model.backbone.channels=[8,16]",
        "train.batch_size=8",
        "train.log_every=1",
        "train.checkpoint_every=1000",
    ];
    let args = |out: &Path| {
        let mut a: Vec<String> =
            vec!["train".into(), "--quiet".into(), "--steps".into(), "400".into(), "--out".into(), out.display().to_string()];
        for s in set {
            a.push("--set".into());
            a.push(s.into());
        }
        a
    };
    let full = tmp.path().join("full");
    assert!(lafm_bin().args(args(&full)).status().unwrap().success());

    let cut = tmp.path().join("cut");
    let mut child = lafm_bin().args(args(&cut)).spawn().unwrap();
    let metrics = cut.join("metrics.jsonl");
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(&metrics).map(|s| s.lines().count()).unwrap_or(0) < 5 {
        assert!(t0.elapsed().as_secs() < 120, "training never started");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "interrupt exits with 130 after checkpointing");
    let state: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(cut.join("checkpoint/state.json")).unwrap()).unwrap();
    let stopped = state["step"].as_u64().unwrap();
    assert!(stopped > 0 && stopped < 400, "stopped at {stopped}");
    let out = lafm_bin().args(["train", "--quiet", "--resume", &cut.display().to_string()]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_same_weights(&full, &cut);
}

#[test]
fn refuses_to_overwrite_a_run() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = small(&["train.steps=2"]);
    let never = AtomicBool::new(false);
    let opts = RunOptions { out: tmp.path().to_path_buf(), resume: false, show_progress: false, interrupt: &never };
    train::run(&cfg, &opts).unwrap();
    let before = std::fs::read(tmp.path().join("checkpoint/model.safetensors")).unwrap();
    let err = train::run(&cfg, &opts).unwrap_err();
    assert!(format!("{err:#}").contains("already holds a training run"), "{err:#}");
    assert_eq!(before, std::fs::read(tmp.path().join("checkpoint/model.safetensors")).unwrap());
}

#[test]
fn divergence_stops_with_a_clear_error_and_keeps_the_last_good_checkpoint() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = small(&["train.lr=1e12", "train.grad_clip=0", "train.warmup_steps=0", "train.steps=200", "train.checkpoint_every=1"]);
    let never = AtomicBool::new(false);
    let opts = RunOptions { out: tmp.path().to_path_buf(), resume: false, show_progress: false, interrupt: &never };
    let err = train::run(&cfg, &opts).unwrap_err();
    assert!(format!("{err:#}").contains("training diverged at step"), "{err:#}");
    let state: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("checkpoint/state.json")).unwrap()).unwrap();
    assert!(state["step"].as_u64().unwrap() >= 1);
    assert!(Policy::load(tmp.path(), &Device::Cpu).is_ok(), "last checkpoint stays loadable");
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
    let d = tmp.path().display().to_string();
    assert!(cli_err(&["train", "--preset", "huge", "--out", &d]).contains("unknown policy preset 'huge' (known: tiny, paper)"));
    assert!(cli_err(&["train", "--set", "model.heads=7", "--out", &d]).contains("model.heads"));
    assert!(cli_err(&["train", "--dataset", "synthetic:nope", "--out", &d]).contains("unknown synthetic dataset"));
    assert!(cli_err(&["eval-offline", "--checkpoint", &format!("{d}/missing")]).contains("no such file"));
    assert!(cli_err(&["eval-offline", "--checkpoint", &d]).contains("no checkpoint here"));
    assert!(cli_err(&["train", "--device", "gpu", "--out", &d]).contains("train.device must be cpu, cuda or cuda:N"));
    let lam = ["lam", "train", "--dataset", "synthetic:moving", "--camera", "observation.image", "--device", "cuda:x", "--out", &d];
    assert!(cli_err(&lam).contains("train.device must be cpu, cuda or cuda:N"));
    if !cfg!(feature = "cuda") {
        let e = cli_err(&["train", "--device", "cuda", "--out", &format!("{d}/gpu")]);
        assert!(e.contains("device cuda"), "{e}");
        assert!(!tmp.path().join("gpu").exists(), "a failed start writes no run folder");
    }

    // A real checkpoint, then damaged copies of it.
    let cfg = small(&["train.steps=1"]);
    let never = AtomicBool::new(false);
    let run = tmp.path().join("run");
    train::run(&cfg, &RunOptions { out: run.clone(), resume: false, show_progress: false, interrupt: &never }).unwrap();
    let ck = run.join("checkpoint");
    let model = std::fs::read(ck.join("model.safetensors")).unwrap();
    std::fs::write(ck.join("model.safetensors"), &model[..model.len() / 2]).unwrap();
    let e = cli_err(&["eval-offline", "--checkpoint", &run.display().to_string()]);
    assert!(e.contains("model.safetensors") && e.contains("not a readable safetensors"), "{e}");
    std::fs::write(ck.join("model.safetensors"), &model).unwrap();

    let meta = std::fs::read_to_string(ck.join("config.json")).unwrap();
    std::fs::write(ck.join("config.json"), meta.replace("\"d_model\": 32", "\"d_model\": 64")).unwrap();
    let e = cli_err(&["eval-offline", "--checkpoint", &run.display().to_string()]);
    assert!(e.contains("does not match this model") && e.contains("shape"), "{e}");
    std::fs::write(ck.join("config.json"), meta.replace("\"dropout\": 0.1", "\"dropout\": 3.0")).unwrap();
    assert!(cli_err(&["eval-offline", "--checkpoint", &run.display().to_string()]).contains("model.dropout"));
    std::fs::write(ck.join("config.json"), "{").unwrap();
    assert!(cli_err(&["eval-offline", "--checkpoint", &run.display().to_string()]).contains("config.json"));
    assert_eq!(std::fs::read(ck.join("model.safetensors")).unwrap(), model, "nothing was overwritten");
}

/// The mode metrics on `synthetic:modes`, whose answer is known: held-out demonstrations lie inside
/// their strategy's 95th-percentile radius about 95 % of the time, and an untrained policy's chunks
/// (its source noise: the decoder starts at zero) lie outside every one; a missing column is named.
#[test]
fn mode_metrics_see_averaging_and_name_a_missing_column() {
    let tmp = tempfile::tempdir().unwrap();
    let never = AtomicBool::new(false);
    let cfg = small(&["train.steps=1"]);
    train::run(&cfg, &run_opts(tmp.path(), false, &never)).unwrap();
    let mut l = Policy::load(tmp.path(), &Device::Cpu).unwrap();
    let r = lafm::eval::offline_policy_modes(&mut l, None, 10, 256, 0, None, Some(("label", 8))).unwrap();
    let m = &r.modes[0];
    assert_eq!((m.kind, m.decision_points, m.samples_per_point), (0, 512, 8));
    assert!((0.0..0.12).contains(&m.averaging_demos), "held-out demos inside their strategy: {m:?}");
    assert!(m.averaging > 0.9, "an untrained policy's noise chunks follow no strategy: {m:?}");
    let e = lafm::eval::offline_policy_modes(&mut l, None, 10, 256, 0, None, Some(("style", 8))).unwrap_err();
    assert!(format!("{e:#}").contains("its strategy column is 'label'"), "{e:#}");
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/lerobot/v30_video");
    let ds = data::open(fixture.to_str().unwrap(), Split::Train, 16, 10, &Default::default()).unwrap();
    let e = ds.decision_points("style").unwrap_err();
    assert!(format!("{e:#}").contains("no integer column 'style'"), "{e:#}");
}

/// Both methods learn `synthetic:modes` (docs/results/synthetic_modes.md: held-out L1 0.085-0.087
/// after 1500 steps, LAFM's transport cost ~0.6x FM's); an untrained policy's L1 is ~0.8.
#[test]
#[ignore = "slow: trains tiny LAFM and FM for 1500 steps each (cargo test --release --test train -- --ignored)"]
fn lafm_and_fm_learn_synthetic_modes() {
    let tmp = tempfile::tempdir().unwrap();
    let never = AtomicBool::new(false);
    let mut reports = Vec::new();
    for method in ["lafm", "fm"] {
        let cfg = Config::resolve("tiny", None, &[format!("method=\"{method}\"")]).unwrap();
        let run = tmp.path().join(method);
        train::run(&cfg, &run_opts(&run, false, &never)).unwrap();
        let mut l = Policy::load(&run, &Device::Cpu).unwrap();
        let r = lafm::eval::offline_policy_modes(&mut l, None, 10, 256, 0, None, Some(("label", 16))).unwrap();
        eprintln!("{method}: action L1 {:.4}, transport cost {:.2}, modes {:?}", r.action_l1, r.transport_cost, r.modes);
        assert!(r.action_l1 < 0.1, "{method} did not learn: held-out action L1 {}", r.action_l1);
        // The mode is visible, so a policy that learned samples the demonstrations' modes and stays inside them.
        let m = &r.modes[0];
        assert!(m.tv_distance < 0.1 && m.averaging < 0.25, "{method}: {m:?}");
        reports.push(r);
    }
    let (l, f) = (&reports[0], &reports[1]);
    assert!(l.transport_cost < 0.9 * f.transport_cost, "LAFM transport {} not below FM's {}", l.transport_cost, f.transport_cost);
}
