//! `lafm bench ...`: one benchmark per hot path (training step, inference, the loader, the
//! ResNet18 backbone, the LAM, the server, video decoding), each timed with [`repeat`] and reported by a type that
//! prints itself (`Display`) or serialises to JSON.

pub mod act;
pub mod data;
pub mod gemm;
pub mod lam;
pub mod policy;
pub mod resnet;
pub mod serve;
pub mod video;

use std::time::Instant;

use candle_core::Device;

/// Runs `f` once to warm up, then `iterations` times, returning what each timed call returned.
pub fn repeat<T>(iterations: usize, mut f: impl FnMut() -> anyhow::Result<T>) -> anyhow::Result<Vec<T>> {
    anyhow::ensure!(iterations > 0, "--iterations must be >= 1");
    f()?;
    (0..iterations).map(|_| f()).collect()
}

/// Seconds of one call of `f`.
pub fn seconds(f: impl FnOnce() -> anyhow::Result<()>) -> anyhow::Result<f64> {
    let t0 = Instant::now();
    f()?;
    Ok(t0.elapsed().as_secs_f64())
}

/// Sorted samples: median, best, percentiles.
pub struct Stats(Vec<f64>);

impl Stats {
    pub fn new(mut v: Vec<f64>) -> Self {
        v.sort_by(|a, b| a.partial_cmp(b).expect("finite timings"));
        Self(v)
    }

    pub fn percentile(&self, q: f64) -> f64 {
        self.0[((self.0.len() - 1) as f64 * q).round() as usize]
    }

    pub fn median(&self) -> f64 {
        self.0[self.0.len() / 2]
    }

    pub fn min(&self) -> f64 {
        self.0[0]
    }
}

fn device_name(d: &Device) -> String {
    match d.location() {
        candle_core::DeviceLocation::Cpu => "cpu".into(),
        candle_core::DeviceLocation::Cuda { gpu_id } => format!("cuda:{gpu_id}"),
        candle_core::DeviceLocation::Metal { gpu_id } => format!("metal:{gpu_id}"),
    }
}

fn threads() -> usize {
    candle_core::utils::get_num_threads()
}
