//! `lafm export onnx`: onnxruntime (PyPI, in the test venv `.ci/run` builds: LAFM_SIM_PYTHON) runs
//! the exported graphs on the inputs lafm ran, stage by stage (code, encoder memory, source, one
//! velocity step, the chunk), to 1e-4; bad input is one clear error and leaves nothing half-written.

mod common;
mod formula;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use candle_core::{DType, Device, Tensor};
use common::lafm_bin;
use lafm::data::Observation;
use lafm::nn::randn;
use lafm::policy::{Checkpoint, Policy, flow};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A checkpoint of `method` at `preset`, trained one step, then every float tensor perturbed so no
/// part of the network sits at its zero initialisation (adaLN-Zero, the final layer, the priors).
fn checkpoint(dir: &Path, preset: &str, method: &str) -> PathBuf {
    checkpoint_with(dir, preset, method, &[], "")
}

/// [`checkpoint`] with `--set` overrides; `tag` names the run folder.
fn checkpoint_with(dir: &Path, preset: &str, method: &str, sets: &[String], tag: &str) -> PathBuf {
    let run = dir.join(format!("{preset}_{method}{tag}"));
    let st = lafm_bin()
        .args(["train", "--preset", preset, "--method", method, "--dataset", "synthetic:modes", "--steps", "1", "--quiet"])
        .args(sets.iter().flat_map(|s| ["--set", s.as_str()]))
        .args(["--set", "train.batch_size=2", "--set", "train.warmup_steps=1", "--out"])
        .arg(&run)
        .status()
        .unwrap();
    assert!(st.success(), "lafm train {preset} {method} failed");
    let file = run.join("checkpoint/model.safetensors");
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let tensors: HashMap<String, Tensor> = lafm::nn::read_safetensors(&file)
        .unwrap()
        .into_iter()
        .map(|(k, t)| {
            if t.dtype() != DType::F32 {
                return (k, t);
            }
            let n = randn(&mut rng, t.dims(), &Device::Cpu).unwrap();
            let p = if k.ends_with("running_var") {
                (t * (n * 0.1).unwrap().exp().unwrap()).unwrap()
            } else {
                ((&t * 1.1).unwrap() + (n * 0.05).unwrap()).unwrap()
            };
            (k, p)
        })
        .collect();
    candle_core::safetensors::save(&tensors, &file).unwrap();
    run
}

fn json_array(t: &Tensor) -> serde_json::Value {
    let dtype = match t.dtype() {
        DType::U8 => "uint8",
        DType::U32 | DType::I64 => "int64",
        _ => "float32",
    };
    let data: Vec<f64> = t.flatten_all().unwrap().to_dtype(DType::F64).unwrap().to_vec1().unwrap();
    serde_json::json!({"shape": t.dims(), "dtype": dtype, "data": data})
}

/// lafm's outputs on random inputs at batch `b`, in the export's input names, as tests/onnx_parity.py reads them.
fn case(run: &Path, b: usize, steps: usize) -> serde_json::Value {
    let l = Policy::load(run, &Device::Cpu).unwrap();
    let (p, spec) = (&l.policy, &l.policy.spec);
    let dev = Device::Cpu;
    let mut rng = ChaCha8Rng::seed_from_u64(b as u64);
    let s = spec.image_size;
    let mut inputs = serde_json::Map::new();
    let mut images = Vec::new();
    for cam in &spec.cameras {
        let px: Vec<u8> = (0..b * s * s * 3).map(|_| rng.random()).collect();
        let hwc = Tensor::from_vec(px, (b, s, s, 3), &dev).unwrap();
        inputs.insert(cam.clone(), json_array(&hwc));
        images.push((hwc.to_dtype(DType::F32).unwrap() / 255.0).unwrap().permute((0, 3, 1, 2)).unwrap().contiguous().unwrap());
    }
    let raw: Vec<f32> = (0..b * spec.state_dim).map(|_| rng.random_range(-2.0..2.0)).collect();
    let state = Tensor::from_vec(raw.clone(), (b, spec.state_dim), &dev).unwrap();
    inputs.insert("observation.state".into(), json_array(&state));
    let mut normed = raw;
    if let Some(n) = &spec.norm {
        n.state.normalize(n.mode, &mut normed);
    }
    let tasks: Vec<u32> = (0..b).map(|i| (i % spec.tasks.len()) as u32).collect();
    let text = l.text_table.index_select(&Tensor::new(tasks.as_slice(), &dev).unwrap(), 0).unwrap();
    inputs.insert("text_embedding".into(), json_array(&text));
    let zeta = randn(&mut rng, &[b, spec.horizon, spec.action_dim], &dev).unwrap();
    inputs.insert("noise".into(), json_array(&zeta));
    let obs = Observation { images, state: Tensor::from_vec(normed, (b, spec.state_dim), &dev).unwrap(), text };
    let cond = p.condition(&obs, None, None).unwrap();
    let mut expected = serde_json::Map::new();
    expected.insert("memory".into(), json_array(&cond.memory));
    if let Some(c) = &cond.code {
        expected.insert("latent_code".into(), json_array(c));
    }
    if p.priors.is_some() {
        let zeros = zeta.zeros_like().unwrap();
        expected.insert("source_mean".into(), json_array(&p.source_of(&cond, &zeros).unwrap()));
        expected.insert("source_std".into(), json_array(&p.source_std(&cond).unwrap().unwrap_or(zeta.ones_like().unwrap())));
    }
    let x = randn(&mut rng, &[b, spec.horizon, spec.action_dim], &dev).unwrap();
    let tau = Tensor::from_vec((0..b).map(|_| rng.random_range(0.0f32..1.0)).collect::<Vec<_>>(), b, &dev).unwrap();
    expected.insert("velocity".into(), json_array(&p.velocity(&cond, &x, &tau).unwrap()));
    let eps = p.source_of(&cond, &zeta).unwrap();
    let chunk = flow::euler(&eps, steps, false, |x, t| p.velocity(&cond, x, t)).unwrap().0;
    let mut a = chunk.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    if let Some(n) = &spec.norm {
        n.action.unnormalize(n.mode, &mut a);
    }
    expected.insert("actions".into(), json_array(&Tensor::from_vec(a, chunk.dims(), &dev).unwrap()));
    serde_json::json!({"inputs": inputs, "expected": expected, "velocity": {"x": json_array(&x), "tau": json_array(&tau)}})
}

/// ACT's chunk (z = 0) on random inputs, un-normalised.
fn act_case(ckpt: &Path, b: usize) -> serde_json::Value {
    let Checkpoint::Act(a) = Checkpoint::load(ckpt, &Device::Cpu).unwrap() else { panic!("{} is not ACT", ckpt.display()) };
    let spec = &a.spec;
    let dev = Device::Cpu;
    let mut rng = ChaCha8Rng::seed_from_u64(b as u64);
    let s = spec.image_size;
    let mut inputs = serde_json::Map::new();
    let mut images = Vec::new();
    for cam in &spec.cameras {
        let px: Vec<u8> = (0..b * s * s * 3).map(|_| rng.random()).collect();
        let hwc = Tensor::from_vec(px, (b, s, s, 3), &dev).unwrap();
        inputs.insert(cam.clone(), json_array(&hwc));
        images.push((hwc.to_dtype(DType::F32).unwrap() / 255.0).unwrap().permute((0, 3, 1, 2)).unwrap().contiguous().unwrap());
    }
    let raw: Vec<f32> = (0..b * spec.state_dim).map(|_| rng.random_range(-2.0..2.0)).collect();
    inputs.insert("observation.state".into(), json_array(&Tensor::from_vec(raw.clone(), (b, spec.state_dim), &dev).unwrap()));
    let mut normed = raw;
    if let Some(n) = &spec.norm {
        n.state.normalize(n.mode, &mut normed);
    }
    let text = Tensor::zeros((b, 1), DType::F32, &dev).unwrap();
    let obs = Observation { images, state: Tensor::from_vec(normed, (b, spec.state_dim), &dev).unwrap(), text };
    let chunk = a.act.sample(&obs).unwrap();
    let mut v = chunk.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    if let Some(n) = &spec.norm {
        n.action.unnormalize(n.mode, &mut v);
    }
    let mut expected = serde_json::Map::new();
    expected.insert("actions".into(), json_array(&Tensor::from_vec(v, chunk.dims(), &dev).unwrap()));
    serde_json::json!({"inputs": inputs, "expected": expected})
}

/// Exports `run`, then onnxruntime checks every stage at each batch size to 1e-4.
fn parity(dir: &Path, run: &Path, batches: &[usize], steps: usize) {
    let python = common::asset("LAFM_SIM_PYTHON", ".ci/setup-sim.sh");
    let out = dir.join(format!("{}_onnx{steps}", run.file_name().unwrap().to_string_lossy()));
    let st = lafm_bin()
        .args(["export", "onnx", "--steps", &steps.to_string(), "--checkpoint"])
        .arg(run)
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success(), "lafm export onnx {} failed", run.display());
    let manifest: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("policy.json")).unwrap()).unwrap();
    if manifest["method"] != "act" {
        assert_eq!(manifest["denoising_steps"], steps);
    }
    let is_act = manifest["method"] == "act";
    for &b in batches {
        let file = dir.join(format!("{}_s{steps}_b{b}.json", run.file_name().unwrap().to_string_lossy()));
        std::fs::write(&file, if is_act { act_case(run, b) } else { case(run, b, steps) }.to_string()).unwrap();
        let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/onnx_parity.py");
        let o = Command::new(&python).arg(script).arg(&out).arg(&file).output().unwrap();
        assert!(o.status.success(), "onnx_parity.py {}: {}", run.display(), String::from_utf8_lossy(&o.stderr));
        let found: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        eprintln!("{} batch {b}: {found}", run.display());
        for (stage, v) in found.as_object().unwrap() {
            if stage == "sizes_mb" || stage == "text_padded" {
                continue;
            }
            let d = v.as_f64().unwrap_or_else(|| panic!("{} batch {b}: {stage}: {v}", run.display()));
            assert!(d <= 1e-4, "{} batch {b}: {stage} differs by {d}", run.display());
        }
    }
}

#[test]
#[cfg_attr(not(feature = "test-assets"), ignore = "needs a python with onnxruntime in LAFM_SIM_PYTHON: --features test-assets")]
fn tiny_policies_match_onnxruntime_stage_by_stage() {
    let dir = tempfile::tempdir().unwrap();
    for method in ["lafm", "fm", "fm-lac"] {
        let run = checkpoint(dir.path(), "tiny", method);
        parity(dir.path(), &run, &[1, 4], 10);
        if method == "lafm" {
            parity(dir.path(), &run, &[2], 1);
        }
    }
}

/// text.onnx of the real all-MiniLM-L6-v2 (BERT) and the tiny ModernBERT fixture against the
/// task embeddings lafm computed, over a padded batch of the training prompts.
#[test]
#[cfg_attr(not(feature = "test-assets"), ignore = "needs LAFM_MINILM_DIR and onnxruntime in LAFM_SIM_PYTHON: --features test-assets")]
fn text_encoders_match_onnxruntime() {
    let dir = tempfile::tempdir().unwrap();
    let minilm = common::asset("LAFM_MINILM_DIR", "tools/test-assets.sh");
    let modern = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/tiny_modernbert");
    for (tag, path, dim) in [("_minilm", minilm, 384), ("_modernbert", modern, 64)] {
        let sets = vec![
            "model.text.kind=\"bert\"".to_string(),
            format!("model.text.path=\"{}\"", path.display()),
            format!("model.text.dim={dim}"),
        ];
        let run = checkpoint_with(dir.path(), "tiny", "lafm", &sets, tag);
        parity(dir.path(), &run, &[2], 10);
        let out = dir.path().join(format!("tiny_lafm{tag}_onnx10"));
        assert!(out.join("text.onnx").is_file() && out.join("tokenizer.json").is_file());
    }
}

#[test]
#[cfg_attr(not(feature = "test-assets"), ignore = "needs a python with onnxruntime in LAFM_SIM_PYTHON: --features test-assets")]
fn act_checkpoints_match_onnxruntime() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("act");
    let st = lafm_bin()
        .args(["train", "--preset", "tiny", "--method", "act", "--dataset", "synthetic:modes", "--steps", "2", "--quiet", "--out"])
        .arg(&run)
        .status()
        .unwrap();
    assert!(st.success(), "lafm train --method act failed");
    parity(dir.path(), &run, &[1, 4], 1);
    let lerobot = dir.path().join("lerobot_act");
    std::fs::create_dir_all(&lerobot).unwrap();
    common::lerobot_act_checkpoint(&lerobot, formula::formula);
    parity(dir.path(), &lerobot, &[1, 2], 1);
}

#[test]
#[cfg_attr(not(feature = "test-assets"), ignore = "needs a python with onnxruntime in LAFM_SIM_PYTHON: --features test-assets")]
fn paper_policies_match_onnxruntime_stage_by_stage() {
    let dir = tempfile::tempdir().unwrap();
    for method in ["lafm", "fm"] {
        let run = checkpoint(dir.path(), "paper", method);
        parity(dir.path(), &run, &[1, 4], 10);
    }
}

#[test]
fn bad_exports_are_one_clear_error_and_leave_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    let st = lafm_bin()
        .args(["train", "--preset", "tiny", "--dataset", "synthetic:modes", "--steps", "1", "--quiet", "--out"])
        .arg(&run)
        .status()
        .unwrap();
    assert!(st.success());
    let err = |args: &[&str]| -> String {
        let o = lafm_bin().args(["export", "onnx"]).args(args).output().unwrap();
        assert!(!o.status.success(), "{args:?} succeeded");
        String::from_utf8_lossy(&o.stderr).to_string()
    };
    let out = dir.path().join("out");
    let (r, o) = (run.to_str().unwrap(), out.to_str().unwrap());
    assert!(err(&["--checkpoint", r, "--out", o, "--opset", "13"]).contains("opset 17 or later"));
    assert!(!out.exists() && !dir.path().join("out.partial").exists(), "a refused export writes nothing");
    assert!(err(&["--checkpoint", dir.path().join("nothing").to_str().unwrap(), "--out", o]).contains("nothing"));
    let file = dir.path().join("file");
    std::fs::write(&file, "x").unwrap();
    let e = err(&["--checkpoint", r, "--out", file.join("sub").to_str().unwrap()]);
    assert!(e.contains("creating") && e.contains("file"), "{e}");
    let ok = lafm_bin().args(["export", "onnx", "--checkpoint", r, "--out", o]).output().unwrap();
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    assert!(err(&["--checkpoint", r, "--out", o]).contains("never overwritten"));
    // The 10 unrolled steps share one copy of the decoder's weights (10 copies: encoder + 10 x velocity).
    let size = |f: &str| std::fs::metadata(out.join(f)).unwrap().len() as f64;
    assert!(size("policy.onnx") < size("encoder.onnx") + 2.0 * size("velocity.onnx"), "decoder weights shared across steps");
}

/// tools/onnx/run_policy.py (onnxruntime, no lafm): one frame of a LeRobot v3.0 video dataset end to
/// end, and the same export served over the openpi protocol to the stock openpi-client.
#[test]
#[cfg_attr(
    not(feature = "test-assets"),
    ignore = "needs a python with onnxruntime, pyarrow, av in LAFM_SIM_PYTHON: --features test-assets"
)]
fn the_reference_script_runs_a_dataset_frame_and_serves() {
    let python = common::asset("LAFM_SIM_PYTHON", ".ci/setup-sim.sh");
    let dir = tempfile::tempdir().unwrap();
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/lerobot/v30_video");
    let (run, out) = (dir.path().join("run"), dir.path().join("export"));
    let st = lafm_bin()
        .args(["train", "--preset", "tiny", "--method", "fm", "--steps", "2", "--quiet", "--set", "train.batch_size=4", "--dataset"])
        .arg(&data)
        .arg("--out")
        .arg(&run)
        .status()
        .unwrap();
    assert!(st.success(), "lafm train on the v3.0 fixture failed");
    assert!(lafm_bin().args(["export", "onnx", "--checkpoint"]).arg(&run).arg("--out").arg(&out).status().unwrap().success());
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tools/onnx/run_policy.py");
    let o = Command::new(&python).arg(&script).arg(&out).arg("--dataset").arg(&data).args(["--frame", "3"]).output().unwrap();
    assert!(o.status.success(), "run_policy.py: {}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let actions = v["actions"].as_array().unwrap();
    assert_eq!(actions.len(), 10);
    assert!(actions.iter().flat_map(|r| r.as_array().unwrap()).all(|x| x.as_f64().unwrap().is_finite()));
    let mut server =
        Command::new(&python).arg(&script).arg(&out).args(["--serve", "--port", "0"]).stdout(std::process::Stdio::piped()).spawn().unwrap();
    let mut line = String::new();
    std::io::BufRead::read_line(&mut std::io::BufReader::new(server.stdout.take().unwrap()), &mut line).unwrap();
    let url = line.split_whitespace().find(|w| w.starts_with("ws://")).unwrap_or_else(|| panic!("{line}")).to_string();
    let client = r#"
import sys, numpy as np
from openpi_client.websocket_client_policy import WebsocketClientPolicy
c = WebsocketClientPolicy(host=sys.argv[1])
m = c.get_server_metadata()
obs = {k: np.zeros((48, 40, 3), np.uint8) for k in m["image_keys"]}
obs["observation.state"] = np.zeros(3, np.float32)
obs["prompt"] = "a new instruction"
try:
    c.infer(obs)
    sys.exit("an unknown prompt without text.onnx is an error")
except RuntimeError as e:
    assert "not a training task" in str(e), e
c = WebsocketClientPolicy(host=sys.argv[1])
obs["prompt"] = sys.argv[2]
print(c.infer(obs)["actions"].shape)
"#;
    let manifest: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("policy.json")).unwrap()).unwrap();
    let task = manifest["text"]["task_embeddings"].as_object().unwrap().keys().next().unwrap().clone();
    let o = Command::new(&python).args(["-c", client, &url, &task]).output().unwrap();
    let _ = server.kill();
    let _ = server.wait();
    assert!(o.status.success(), "openpi-client against run_policy.py --serve: {}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), format!("(10, {})", manifest["action_dim"]));
}
