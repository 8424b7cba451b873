//! `lafm serve`: the real openpi-client (PyPI, installed by .ci/setup-sim.sh; `.ci/run` sets
//! LAFM_SIM_PYTHON) against the binary, with current openpi's episode control messages; the Rust client against the in-process server; the
//! observation mapping (rotation, resize, normalisation) against the model called directly; and
//! (ignored, slow) one MetaWorld evaluation episode through sim/, with its rollout video.

mod common;
mod formula;

use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, OnceLock};

use candle_core::Device;
use common::lafm_bin;
use lafm::data::{DatasetSpec, FeatureStats, NormMode, Normalization};
use lafm::nn::VarStore;
use lafm::policy::{Config, Method, Policy};
use lafm::serve::{Mapping, Model, RawImage, ServeConfig, ServerOptions, client, protocol};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// A tiny policy trained 3 steps on synthetic:modes (shared by the tests of this file).
fn checkpoint() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let st = lafm_bin()
            .args(["train", "--preset", "tiny", "--dataset", "synthetic:modes", "--steps", "3", "--quiet", "--out"])
            .arg(dir.path())
            .status()
            .unwrap();
        assert!(st.success(), "lafm train failed");
        dir
    })
    .path()
}

/// `lafm serve` on a free port; killed on drop.
struct Served(Child, String);

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn serve(ckpt: &Path, extra: &[&str]) -> Served {
    let mut child = lafm_bin()
        .args(["serve", "--port", "0", "--max-message-mb", "1", "--checkpoint"])
        .arg(ckpt)
        .args(extra)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let first = lines.next().expect("serve printed nothing").unwrap();
    let url =
        first.split_whitespace().find(|w| w.starts_with("ws://")).unwrap_or_else(|| panic!("no ws:// address in '{first}'")).to_string();
    // Keep draining the log so the server never blocks on a full pipe.
    std::thread::spawn(move || for _ in lines {});
    Served(child, url)
}

#[test]
#[cfg_attr(not(feature = "test-assets"), ignore = "needs a python with openpi-client in LAFM_SIM_PYTHON: --features test-assets")]
fn openpi_client_drives_the_server() {
    let python = common::asset("LAFM_SIM_PYTHON", ".ci/setup-sim.sh");
    let ckpt = checkpoint();
    let open = serve(ckpt, &[]);
    let keyed = serve(ckpt, &["--api-key", "s3cret"]);
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/serve_client.py");
    let out = Command::new(python).arg(script).args([&open.1, &keyed.1, "s3cret", &(1usize << 20).to_string()]).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "serve_client.py failed:\n{stderr}");
    let found: serde_json::Value =
        serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stdout)));
    let meta = &found["metadata"];
    assert_eq!((meta["action_horizon"].as_u64(), meta["action_dim"].as_u64()), (Some(10), Some(4)));
    assert_eq!(meta["image_keys"], serde_json::json!(["observation.images.top"]));
    assert!(found["missing_key"].as_str().unwrap().contains("missing key 'prompt'"), "{}", found["missing_key"]);
    for (case, needle) in [
        ("wrong_image_shape", "neither HWC"),
        ("wrong_image_dtype", "must be uint8"),
        ("wrong_state_shape", "5 state values, the checkpoint expects 6"),
        ("not_msgpack", "not valid msgpack"),
        ("not_a_map", "must be a msgpack map"),
        ("text_frame", "binary msgpack frame"),
        ("oversized", "request rejected"),
    ] {
        let (text, code) = (found[case][0].as_str().unwrap(), found[case][1].as_u64());
        assert!(text.contains(needle), "{case}: '{text}' lacks '{needle}'");
        assert_eq!(code, Some(1011), "{case}: close code");
    }
    assert_eq!(found["concurrent_clients"], 16);
    assert_eq!(found["control_messages"], true, "openpi's episode_start / episode_end acknowledged");
    assert!(found["no_api_key"].as_str().unwrap().contains("401"), "{}", found["no_api_key"]);
}

/// `lafm serve --rtc --code` driven by the stock openpi-client: RTC keys, steering, bad keys that keep
/// the connection, and a dropped client logged as a disconnect (not a protocol error).
#[test]
#[cfg_attr(not(feature = "test-assets"), ignore = "needs a python with openpi-client in LAFM_SIM_PYTHON: --features test-assets")]
fn openpi_client_drives_real_time_chunking() {
    let python = common::asset("LAFM_SIM_PYTHON", ".ci/setup-sim.sh");
    let mut child =
        lafm_bin().args(["serve", "--port", "0", "--rtc", "--checkpoint"]).arg(checkpoint()).stderr(Stdio::piped()).spawn().unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let first = lines.next().expect("serve printed nothing").unwrap();
    let url = first.split_whitespace().find(|w| w.starts_with("ws://")).unwrap().to_string();
    let log = Arc::new(std::sync::Mutex::new(Vec::new()));
    let sink = log.clone();
    std::thread::spawn(move || lines.map_while(Result::ok).for_each(|l| sink.lock().unwrap().push(l)));
    let served = Served(child, url.clone());
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/serve_rtc_client.py");
    let out = Command::new(python).arg(script).arg(&served.1).output().unwrap();
    assert!(out.status.success(), "serve_rtc_client.py failed:\n{}", String::from_utf8_lossy(&out.stderr));
    let found: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for (case, needle) in [
        ("negative", "non-negative integer, got -1"),
        ("too_large", "larger than the horizon"),
        ("wrong_type", "non-negative integer, got a string"),
        ("delay_past_end", "exceed the horizon"),
        ("code_range", "out of range 0..7"),
    ] {
        let text = found["errors"][case].as_str().unwrap();
        assert!(text.contains(needle), "{case}: '{text}' lacks '{needle}'");
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let log = log.lock().unwrap().join("\n");
    assert!(log.contains("disconnected without a close handshake"), "{log}");
    assert!(!log.to_lowercase().contains("protocol error"), "{log}");
}

/// LeRobot 0.4.4's ACT checkpoint (tests/fixtures/act_lerobot) as it wrote it (shared).
fn lerobot_act() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        common::lerobot_act_checkpoint(dir.path(), formula::formula);
        dir
    })
    .path()
}

/// The action temporal ensembling executes at step `t` of an episode whose every query returned
/// `chunk` (rows of A): sum_j w_j chunk[t - j] / sum_j w_j, w_j = exp(-coeff j), j = 0 the oldest.
fn ensembled(chunk: &[Vec<f64>], coeff: f64, t: usize) -> Vec<f64> {
    let w: Vec<f64> = (0..=t).map(|j| (-coeff * j as f64).exp()).collect();
    let total: f64 = w.iter().sum();
    (0..chunk[0].len()).map(|a| (0..=t).map(|j| w[j] * chunk[t - j][a]).sum::<f64>() / total).collect()
}

fn assert_near(what: &str, got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len(), "{what}");
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() <= 1e-4 * w.abs().max(1.0), "{what}: {got:?} vs {want:?}");
    }
}

#[test]
fn act_checkpoints_are_served_with_and_without_temporal_ensembling() {
    let chunked = Model::load(lerobot_act(), None, Mapping::Dataset, 10, None).unwrap();
    assert_eq!((chunked.method(), chunked.action_horizon()), (Method::Act, 10));
    let coeff = 0.5;
    let ens = Model::load(lerobot_act(), None, Mapping::Dataset, 10, Some(coeff)).unwrap();
    assert_eq!(ens.action_horizon(), 1);
    let state: Vec<f32> = (0..39).map(|i| (i as f32 * 0.37).sin()).collect();
    let bytes = protocol::pack(&chunked.request(&[image(64, 64, 1)], &state, "ACT ignores the prompt"));
    let flat: Vec<f64> = chunked.handle(&bytes, &mut chunked.session(0)).unwrap().actions.into_iter().map(f64::from).collect();
    let chunk: Vec<Vec<f64>> = flat.chunks(4).map(<[f64]>::to_vec).collect();
    assert_eq!(chunk.len(), 10);
    let mut session = ens.session(0);
    let step = |s: &mut lafm::serve::Session| -> Vec<f64> { ens.handle(&bytes, s).unwrap().actions.into_iter().map(f64::from).collect() };
    for t in 0..3 {
        assert_near(&format!("ensembled step {t}"), &step(&mut session), &ensembled(&chunk, coeff, t));
    }
    session.reset();
    assert_near("first step after a reset", &step(&mut session), &chunk[0]);

    let mut m = Model::load(lerobot_act(), None, Mapping::Dataset, 10, None).unwrap();
    let e = format!("{:#}", m.set_code_infer(lafm::policy::CodeInfer::Sample).unwrap_err());
    assert!(e.contains("ACT has no latent-action code"), "{e}");
}

#[test]
fn temporal_ensembling_of_a_flow_checkpoint_is_one_clear_error() {
    let out = lafm_bin().args(["serve", "--port", "0", "--temporal-ensemble", "0.01", "--checkpoint"]).arg(checkpoint()).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--temporal-ensemble 0.01: temporal ensembling is for ACT checkpoints") && err.contains("is a lafm policy"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
#[cfg_attr(not(feature = "test-assets"), ignore = "needs a python with openpi-client in LAFM_SIM_PYTHON: --features test-assets")]
fn openpi_client_drives_a_lerobot_act_checkpoint() {
    let python = common::asset("LAFM_SIM_PYTHON", ".ci/setup-sim.sh");
    let coeff = 0.5;
    let chunked = serve(lerobot_act(), &[]);
    let ens = serve(lerobot_act(), &["--temporal-ensemble", &coeff.to_string()]);
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/serve_act_client.py");
    let out = Command::new(python).arg(script).args([&chunked.1, &ens.1]).output().unwrap();
    assert!(out.status.success(), "serve_act_client.py failed:\n{}", String::from_utf8_lossy(&out.stderr));
    let found: serde_json::Value =
        serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stdout)));
    let (meta, ens_meta) = (&found["metadata"], &found["ensemble_metadata"]);
    assert_eq!((meta["method"].as_str(), meta["action_horizon"].as_u64(), meta["action_dim"].as_u64()), (Some("act"), Some(10), Some(4)));
    assert_eq!((ens_meta["action_horizon"].as_u64(), ens_meta["temporal_ensemble"].as_f64()), (Some(1), Some(coeff)));
    assert_eq!(meta["temporal_ensemble"], serde_json::Value::Null);
    let rows = |v: &serde_json::Value| -> Vec<Vec<f64>> {
        v.as_array().unwrap().iter().map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()).collect()
    };
    let chunk = rows(&found["chunk"]);
    for (t, a) in found["ensembled"].as_array().unwrap().iter().enumerate() {
        let a = rows(a);
        assert_eq!(a.len(), 1, "one action per request");
        assert_near(&format!("ensembled step {t}"), &a[0], &ensembled(&chunk, coeff, t));
    }
    assert_near("after episode_end", &rows(&found["after_reset"])[0], &chunk[0]);
}

fn image(h: usize, w: usize, seed: u64) -> RawImage {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    use rand::Rng;
    RawImage { height: h, width: w, data: (0..h * w * 3).map(|_| rng.random::<u8>()).collect() }
}

#[test]
fn rust_client_in_process_server_and_healthz() {
    let model = Arc::new(Model::load(checkpoint(), None, Mapping::Dataset, 4, None).unwrap());
    let opts = ServerOptions { api_key: None, max_message_bytes: 1 << 20, workers: 2, seed: 0, verbose: false };
    let addr = lafm::serve::spawn("127.0.0.1:0", model.clone(), opts).unwrap();
    let url = format!("ws://{addr}");
    let mut c = client::Client::connect(&url).unwrap();
    let spec = model.spec().clone();
    let req = model.request(&[image(40, 30, 1)], &[0.1; 6], &spec.tasks[1]);
    let (shape, a) = client::actions(&c.infer(&req).unwrap()).unwrap();
    assert_eq!(shape, vec![10, 4]);
    assert!(a.iter().all(|x| x.is_finite()));
    // A bad request ends that connection with the server's message; others go on.
    let e = c.infer_bytes(vec![0x01, 0x02]).unwrap_err();
    assert!(format!("{e:#}").contains("server error: request has"), "{e:#}");
    let mut d = client::Client::connect(&url).unwrap();
    assert_eq!(client::actions(&d.infer(&req).unwrap()).unwrap().0, vec![10, 4]);
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    s.write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n").unwrap();
    let mut reply = String::new();
    s.read_to_string(&mut reply).unwrap();
    assert!(reply.starts_with("HTTP/1.1 200 OK") && reply.ends_with("OK\n"), "{reply}");
}

/// The test checkpoint's policy (trained, so every input matters) with `serve` settings and `norm`.
fn twin(serve: impl FnOnce(&DatasetSpec) -> ServeConfig, norm: Option<Normalization>) -> Model {
    let mut l = Policy::load(checkpoint(), &Device::Cpu).unwrap();
    l.policy.spec.norm = norm;
    let cfg = serve(&l.policy.spec);
    Model::new(l.policy, &l.text_table, &l.meta.config.model.text, cfg, 3).unwrap()
}

fn dataset_keys(spec: &DatasetSpec) -> ServeConfig {
    ServeConfig::preset(Mapping::Dataset, spec).unwrap()
}

fn act(m: &Model, images: &[RawImage], state: &[f32]) -> Vec<f32> {
    let bytes = protocol::pack(&m.request(images, state, &m.spec().tasks[0]));
    m.handle(&bytes, &mut m.session(3)).unwrap().actions
}

fn spec() -> DatasetSpec {
    DatasetSpec {
        cameras: vec!["observation.images.a".into(), "observation.images.b".into()],
        image_size: 32,
        state_dim: 3,
        action_dim: 2,
        horizon: 10,
        tasks: vec!["open the drawer".into()],
        num_labels: Some(4),
        norm: None,
    }
}

#[test]
fn rotation_resize_and_normalisation_match_the_model() {
    let plain = twin(dataset_keys, None);
    let rotating = twin(|s| ServeConfig { rotate_180: true, ..dataset_keys(s) }, None);
    let im = image(32, 32, 1);
    let rot = |im: &RawImage| RawImage { data: im.data.chunks_exact(3).rev().flatten().copied().collect(), ..im.clone() };
    let state = [0.5, -1.0, 2.0, 0.0, 0.3, -0.7];
    let base = act(&plain, std::slice::from_ref(&im), &state);
    assert_eq!(act(&rotating, &[rot(&im)], &state), base, "rotate_180 undoes a 180-degree rotation");
    assert_ne!(act(&rotating, std::slice::from_ref(&im), &state), base, "rotation changes the input");
    // Other sizes are resized (not an error); with resize = false they are refused.
    assert_eq!(act(&plain, &[image(64, 48, 1)], &state).len(), 40);
    let strict = twin(|s| ServeConfig { resize: false, ..dataset_keys(s) }, None);
    let bytes = protocol::pack(&strict.request(&[image(64, 48, 1)], &state, &strict.spec().tasks[0]));
    let e = strict.handle(&bytes, &mut strict.session(0)).unwrap_err();
    assert!(format!("{e:#}").contains("resize = false"), "{e:#}");
    // State normalised in, actions un-normalised out with the checkpoint's statistics.
    let stats = |d: usize, k: f32| FeatureStats {
        mean: (0..d).map(|i| i as f32 * k).collect(),
        std: vec![2.0; d],
        min: vec![-1.0; d],
        max: vec![1.0; d],
    };
    let norm = Normalization { mode: NormMode::MeanStd, state: stats(6, 1.0), action: stats(4, -3.0) };
    let normed = twin(dataset_keys, Some(norm.clone()));
    let mut s = state.to_vec();
    norm.state.normalize(norm.mode, &mut s);
    let mut want = act(&plain, std::slice::from_ref(&im), &s);
    assert_ne!(act(&plain, std::slice::from_ref(&im), &state), want, "the state matters");
    norm.action.unnormalize(norm.mode, &mut want);
    let got = act(&normed, std::slice::from_ref(&im), &state);
    for (g, w) in got.iter().zip(&want) {
        assert!((g - w).abs() < 1e-5, "{g} vs {w}");
    }
}

#[test]
fn serve_config_names_what_is_wrong() {
    let spec = spec();
    let libero = ServeConfig::preset(Mapping::Libero, &spec).unwrap();
    assert_eq!(libero.request_key("observation.images.b"), "observation/wrist_image");
    assert_eq!(libero.state_key, "observation/state");
    let mut c = libero.clone();
    c.cameras.insert("observation/extra".into(), "observation.images.top".into());
    let e = twin_err(&spec, c);
    assert!(e.contains("cameras.\"observation/extra\" = \"observation.images.top\" is not a camera"), "{e}");
    let mut c = libero.clone();
    c.cameras.insert("observation/image".into(), "observation.images.b".into());
    assert!(twin_err(&spec, c).contains("'observation.images.a' is fed by 0 request keys"));
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("serve.toml");
    std::fs::write(&file, "state_key = \"s\"\nprompt_key = \"p\"\nrotate = true\n[cameras]\n").unwrap();
    let e = format!("{:#}", ServeConfig::read(&file).unwrap_err());
    assert!(e.contains("serve.toml: not a serve config") && e.contains("rotate"), "{e}");
}

fn twin_err(spec: &DatasetSpec, c: ServeConfig) -> String {
    let cfg = Config::resolve("tiny", None, &[]).unwrap();
    let mut vs = VarStore::default();
    let policy = Policy::new(&mut vs, cfg.method, &cfg.model, spec, 7, &Device::Cpu).unwrap();
    let table = candle_core::Tensor::zeros((1, cfg.model.text.dim), candle_core::DType::F32, &Device::Cpu).unwrap();
    match Model::new(policy, &table, &cfg.model.text, c, 3) {
        Ok(_) => panic!("config accepted"),
        Err(e) => format!("{e:#}"),
    }
}

/// One MetaWorld episode through `lafm serve` and sim/'s eval client (needs `bash sim/setup.sh`).
#[test]
#[ignore = "slow: MetaWorld simulation; needs sim/.venv (bash sim/setup.sh)"]
fn metaworld_eval_episode_end_to_end() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let bin = root.join("sim/.venv/bin/metaworld");
    assert!(bin.is_file(), "{} missing: run bash sim/setup.sh", bin.display());
    let dir = tempfile::tempdir().unwrap();
    let ckpt = dir.path().join("run");
    // A policy with MetaWorld's features (the two cameras `metaworld generate` writes, 39-d state, 4-d action).
    metaworld_checkpoint(&ckpt);
    let served = serve(&ckpt, &[]);
    let out = dir.path().join("results.json");
    let videos = dir.path().join("videos");
    let st = Command::new(&bin)
        .args([
            "eval",
            "--server",
            &served.1,
            "--tasks",
            "reach-v3",
            "--episodes",
            "2",
            "--benchmark-seed",
            "1000",
            "--execute",
            "5",
            "--max-steps",
            "40",
            "--video",
        ])
        .arg(&videos)
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success(), "metaworld eval failed");
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let task = &r["tasks"]["reach-v3"];
    let eps = task["episodes"].as_array().unwrap();
    assert_eq!(eps.len(), 2);
    for (i, ep) in eps.iter().enumerate() {
        let len = ep["length"].as_u64().unwrap();
        // An untrained policy never succeeds within 40 steps, so each episode runs to the step cap.
        assert_eq!((ep["success"].as_bool(), len), (Some(false), 40), "{ep}");
        assert_eq!(ep["variation"], i, "{ep}");
        assert_eq!(ep["rand_vec"].as_array().map(Vec::len), Some(6), "{ep}");
    }
    assert_ne!(eps[0]["rand_vec"], eps[1]["rand_vec"], "two episodes, two start states");
    assert_eq!((r["execute"].as_u64(), r["benchmark_seed"].as_u64(), task["success_rate"].as_f64()), (Some(5), Some(1000), Some(0.0)));
    // The rollout video of the first episode: both cameras side by side, the outcome in its name.
    let video = videos.join("reach-v3_ep00_failure.mp4");
    assert_eq!(eps[0]["video"], video.file_name().unwrap().to_str().unwrap(), "{}", eps[0]);
    assert!(std::fs::metadata(&video).map(|m| m.len()).unwrap_or(0) > 1000, "{} missing or empty", video.display());
}

/// Writes an untrained checkpoint over MetaWorld's features (what `lafm train` writes).
fn metaworld_checkpoint(run: &Path) {
    use lafm::policy::checkpoint::{KIND, Meta};
    use lafm::train::checkpoint::{self, SamplerState, State};
    let cfg = Config::resolve("tiny", None, &[]).unwrap();
    let spec = DatasetSpec {
        cameras: vec!["observation.images.corner2".into(), "observation.images.gripperPOV".into()],
        image_size: cfg.model.backbone.image_size,
        state_dim: 39,
        action_dim: 4,
        horizon: cfg.model.horizon,
        tasks: vec!["reach the red goal position with the gripper".into()],
        num_labels: Some(cfg.model.num_codes),
        norm: None,
    };
    let mut vs = VarStore::default();
    Policy::new(&mut vs, cfg.method, &cfg.model, &spec, 0, &Device::Cpu).unwrap();
    let opt = lafm::train::optim::AdamW::new(&cfg.train, Vec::new());
    let state = State { step: 0, rng: ChaCha8Rng::seed_from_u64(0), sampler: SamplerState::default(), world: 1 };
    std::fs::create_dir_all(run).unwrap();
    checkpoint::save(run, &Meta { kind: KIND.into(), config: cfg, spec }, &vs, &opt, &state).unwrap();
}
