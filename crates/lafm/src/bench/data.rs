//! `lafm bench data`: the threaded loader over a LeRobot folder (frame decoding, resize, chunking,
//! normalisation) in shuffled order, timed from the loader's start (threads cold, nothing prefetched).

use std::fmt;
use std::path::{Path, PathBuf};

use anyhow::Context;
use serde::Serialize;

use super::seconds;
use crate::data::loader::{self, Loader};
use crate::data::sampler::Sampler;
use crate::data::{self, DataConfig, Split};

#[derive(Serialize)]
pub struct DataReport {
    pub path: PathBuf,
    pub image_size: usize,
    pub cameras: usize,
    pub workers: usize,
    pub batch_size: usize,
    pub batches: usize,
    pub cache_mb: usize,
    /// Who decoded AV1 and H.264: "built-in" or "ffmpeg".
    pub decoder: &'static str,
    pub seconds: f64,
    pub samples_per_s: f64,
}

/// `ffmpeg`: decode AV1 and H.264 with ffmpeg instead of the built-in decoders (feature `ffmpeg`).
pub fn data(
    path: &Path,
    size: usize,
    workers: usize,
    batch_size: usize,
    batches: usize,
    cache_mb: usize,
    ffmpeg: bool,
) -> anyhow::Result<DataReport> {
    anyhow::ensure!(batches > 0 && batch_size > 0, "--batches and --batch-size must be >= 1");
    #[cfg(feature = "ffmpeg")]
    crate::data::lerobot::video::FFMPEG_FOR_ALL.store(ffmpeg, std::sync::atomic::Ordering::Relaxed);
    #[cfg(not(feature = "ffmpeg"))]
    anyhow::ensure!(!ffmpeg, "--decoder ffmpeg: this build has no ffmpeg; rebuild with `--features ffmpeg`");
    let decoder = if ffmpeg { "ffmpeg" } else { "built-in" };
    let cfg = DataConfig { val_fraction: 0.0, workers, cache_mb, ..Default::default() };
    let name = path.to_str().with_context(|| format!("{}: not a UTF-8 path", path.display()))?;
    anyhow::ensure!(path.is_dir(), "{}: not a dataset folder", path.display());
    let ds: std::sync::Arc<dyn data::Dataset> = data::open(name, Split::Train, size, 10, &cfg)?.into();
    let cameras = ds.spec().cameras.len();
    let sampler = Sampler::new(0, ds.len(), Default::default());
    let seconds = seconds(|| {
        let mut loader = Loader::new(loader::samples(ds), sampler, batch_size, workers, cfg.prefetch);
        (0..batches).try_for_each(|_| loader.next_batch().map(|_| ()))
    })?;
    let samples_per_s = (batches * batch_size) as f64 / seconds;
    Ok(DataReport {
        path: path.to_path_buf(),
        image_size: size,
        cameras,
        workers,
        batch_size,
        batches,
        cache_mb,
        decoder,
        seconds,
        samples_per_s,
    })
}

impl fmt::Display for DataReport {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let s = self.image_size;
        write!(
            f,
            "bench data {} {s}x{s} cameras {} workers {} batch {} cache {} MiB decoder {}: {:.1} samples/s ({} batches in {:.2} s)",
            self.path.display(),
            self.cameras,
            self.workers,
            self.batch_size,
            self.cache_mb,
            self.decoder,
            self.samples_per_s,
            self.batches,
            self.seconds
        )
    }
}
