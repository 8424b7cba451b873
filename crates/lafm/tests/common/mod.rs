//! Helpers shared by the integration tests.

use std::path::PathBuf;

use candle_core::{DType, Tensor};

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
