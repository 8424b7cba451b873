//! Helpers shared by the integration tests (each test file uses some of them).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::AtomicBool;

use candle_core::{DType, Tensor};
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
