//! Feature normalisation with dataset statistics (LeRobot `meta/stats.json`), stored in
//! checkpoints so the server maps raw observations in and actions out exactly as in training.

use serde::{Deserialize, Serialize};

/// How a feature is normalised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NormMode {
    /// (x - mean) / std.
    MeanStd,
    /// Map [min, max] to [-1, 1].
    MinMax,
}

/// Per-dimension statistics of one feature.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FeatureStats {
    pub mean: Vec<f32>,
    pub std: Vec<f32>,
    pub min: Vec<f32>,
    pub max: Vec<f32>,
}

/// The statistics the policy's state and action were normalised with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Normalization {
    pub mode: NormMode,
    pub state: FeatureStats,
    pub action: FeatureStats,
}

const EPS: f32 = 1e-8;

impl FeatureStats {
    /// Normalises `x` in place; `x.len()` is a multiple of the feature width (e.g. an H x A chunk).
    pub fn normalize(&self, mode: NormMode, x: &mut [f32]) {
        let d = self.mean.len();
        for (i, v) in x.iter_mut().enumerate() {
            let j = i % d;
            *v = match mode {
                NormMode::MeanStd => (*v - self.mean[j]) / (self.std[j] + EPS),
                NormMode::MinMax => 2.0 * (*v - self.min[j]) / (self.max[j] - self.min[j] + EPS) - 1.0,
            };
        }
    }

    /// Inverse of [`FeatureStats::normalize`].
    pub fn unnormalize(&self, mode: NormMode, x: &mut [f32]) {
        let d = self.mean.len();
        for (i, v) in x.iter_mut().enumerate() {
            let j = i % d;
            *v = match mode {
                NormMode::MeanStd => *v * (self.std[j] + EPS) + self.mean[j],
                NormMode::MinMax => (*v + 1.0) / 2.0 * (self.max[j] - self.min[j] + EPS) + self.min[j],
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_both_modes() {
        let st = FeatureStats { mean: vec![1.0, -2.0], std: vec![0.5, 3.0], min: vec![0.0, -8.0], max: vec![2.0, 4.0] };
        let x = vec![1.5, -5.0, 0.0, 4.0];
        for mode in [NormMode::MeanStd, NormMode::MinMax] {
            let mut y = x.clone();
            st.normalize(mode, &mut y);
            assert_ne!(y, x);
            st.unnormalize(mode, &mut y);
            for (a, b) in x.iter().zip(&y) {
                assert!((a - b).abs() < 1e-5, "{mode:?}: {a} vs {b}");
            }
        }
        let mut y = vec![0.0, 4.0];
        st.normalize(NormMode::MinMax, &mut y);
        assert!((y[0] + 1.0).abs() < 1e-6 && (y[1] - 1.0).abs() < 1e-6);
    }
}
