//! Helpers shared by the integration tests (each test file uses some of them).
#![allow(dead_code)]

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::AtomicBool;

use candle_core::{DType, Tensor};
use lafm::nn::read_safetensors;
use lafm::train::RunOptions;

pub fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// max |got - want| relative to max |want|: 1e-4 allowed.
pub fn assert_close(what: &str, got: &Tensor, want: &Tensor) {
    assert_eq!(got.dims(), want.dims(), "{what}: shape");
    let g = got.to_dtype(DType::F64).unwrap().flatten_all().unwrap().to_vec1::<f64>().unwrap();
    let w = want.to_dtype(DType::F64).unwrap().flatten_all().unwrap().to_vec1::<f64>().unwrap();
    let scale = w.iter().fold(0f64, |m, x| m.max(x.abs()));
    let diff = g.iter().zip(&w).fold(0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(diff <= 1e-4 * scale.max(1e-6), "{what}: max diff {diff:e} vs scale {scale:e}");
}

/// The path in environment variable `var`, for the tests that `--features test-assets` turns on
/// (`bash .ci/run` installs the assets and sets the variables); missing, the test fails.
pub fn asset(var: &str, installer: &str) -> PathBuf {
    match std::env::var_os(var) {
        Some(p) => PathBuf::from(p),
        None => panic!("{var} is not set: run {installer} and set it (bash .ci/run does both)"),
    }
}

/// The `lafm` binary of this build.
pub fn lafm_bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_lafm"))
}

/// Quiet run options for `out`.
pub fn run_opts<'a>(out: &Path, resume: bool, interrupt: &'a AtomicBool) -> RunOptions<'a> {
    RunOptions { out: out.to_path_buf(), resume, show_progress: false, interrupt }
}

fn weights(run: &Path) -> HashMap<String, Tensor> {
    read_safetensors(&run.join("checkpoint/model.safetensors")).unwrap()
}

/// The checkpoints of runs `a` and `b` hold bit-identical tensors.
pub fn assert_same_weights(a: &Path, b: &Path) {
    let (wa, wb) = (weights(a), weights(b));
    assert_eq!(wa.len(), wb.len());
    for (k, ta) in &wa {
        let (va, vb) = (ta.flatten_all().unwrap().to_vec1::<f32>().unwrap(), wb[k].flatten_all().unwrap().to_vec1::<f32>().unwrap());
        assert!(va == vb, "{k} differs between {} and {}", a.display(), b.display());
    }
}

/// LeRobot's ACT checkpoint folder (tests/fixtures/act_lerobot) as LeRobot wrote it, in `dst`: the
/// committed files plus `model.safetensors`, whose backbone tensors are the `formula` weights the
/// generator loaded (tools/reference/act_reference.py).
pub fn lerobot_act_checkpoint(dst: &Path, formula: impl Fn(&str, &[usize]) -> Tensor) {
    let src = fixtures().join("act_lerobot");
    let meta: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(src.join("meta.json")).unwrap()).unwrap();
    for name in meta["lerobot_files"].as_array().unwrap() {
        let name = name.as_str().unwrap();
        if name != "model.safetensors" {
            std::fs::copy(src.join(name), dst.join(name)).unwrap();
        }
    }
    let mut tensors = read_safetensors(&src.join("model_without_backbone.safetensors")).unwrap();
    for (name, shape) in meta["backbone"].as_object().unwrap() {
        let shape: Vec<usize> = shape.as_array().unwrap().iter().map(|v| v.as_u64().unwrap() as usize).collect();
        tensors.insert(name.clone(), formula(name.strip_prefix("model.backbone.").unwrap(), &shape));
    }
    candle_core::safetensors::save(&tensors, dst.join("model.safetensors")).unwrap();
}
