//! `lafm lam label`: one latent action ℓ_a = φ_e(o_t, o_{t+T}) per frame (paper §2.3, App. B),
//! pairs clamped at episode ends, in eval mode (nearest code, no dropout): deterministic.

use std::fs;
use std::path::Path;

use anyhow::Context;
use candle_core::Device;
use serde::Serialize;

use super::train::{load_batch, pairs};
use super::{Loaded, open_frames};
use crate::data::FrameSource;

/// Labels of every frame of `src` in global frame order (pair offset from the LAM's config).
pub fn labels(m: &Loaded, name: &str, src: &dyn FrameSource, batch: usize, bar: &indicatif::ProgressBar) -> anyhow::Result<Vec<i64>> {
    let cfg = &m.meta.config;
    let offset = cfg.pairs.offset(src.fps());
    let mut all = pairs(name, src, offset, 0)?;
    all.sort_by_key(|p| p.from);
    let n = src.episodes().iter().map(|r| r.end).max().unwrap_or(0);
    anyhow::ensure!(
        all.len() == n && all.iter().enumerate().all(|(i, p)| p.from == i),
        "dataset {name}: its episodes do not cover frames 0..{n} exactly once"
    );
    let mut out = Vec::with_capacity(n);
    for chunk in all.chunks(batch.max(1)) {
        let (x0, x1, _) = load_batch(&[src], chunk, cfg.model.image_size, cfg.model.patch_size, &Device::Cpu)?;
        out.extend(m.lam.codes(&x0, &x1)?.into_iter().map(i64::from));
        bar.inc(chunk.len() as u64);
    }
    Ok(out)
}

/// The per-frame column the labels are written to.
pub const COLUMN: &str = "latent_action";

/// `latent_action.json` beside the labelled data.
#[derive(Serialize)]
pub struct LabelFile {
    pub checkpoint: String,
    pub dataset: String,
    pub camera: String,
    pub pair_offset: usize,
    pub num_codes: usize,
    /// Frames per code.
    pub histogram: Vec<usize>,
    /// One code per frame, in global frame order.
    pub latent_action: Vec<i64>,
}

/// Labels `dataset` into the new folder `out`. A LeRobot dataset is copied there with the int64
/// column `latent_action` (the policy's CE target and prior index), and `meta/latent_action.json`
/// (labels, histogram, provenance) and `meta/latent_action_histogram.png` beside its metadata; a
/// synthetic video has no files to copy, so `out` holds `latent_action.json` and the PNG only.
pub fn run(ckpt: &Path, dataset: &str, camera: &str, out: &Path, batch: usize, show_progress: bool) -> anyhow::Result<LabelFile> {
    anyhow::ensure!(!out.exists(), "{} already exists; choose a new --out (labelling never overwrites)", out.display());
    let m = super::load(ckpt, &Device::Cpu)?;
    let src = open_frames(dataset, camera)?;
    let n = src.episodes().iter().map(|r| r.end).max().unwrap_or(0);
    let bar = if show_progress { indicatif::ProgressBar::new(n as u64) } else { indicatif::ProgressBar::hidden() };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} frames ({per_sec}, eta {eta})")
            .expect("valid template"),
    );
    let latent_action = labels(&m, dataset, src.as_ref(), batch, &bar)?;
    bar.finish();
    let c = m.meta.config.model.num_codes;
    let mut histogram = vec![0; c];
    for &k in &latent_action {
        histogram[k as usize] += 1;
    }
    let is_folder = !dataset.starts_with("synthetic:") && Path::new(dataset).is_dir();
    let info = if is_folder {
        crate::data::lerobot::write_with_column(Path::new(dataset), out, COLUMN, &latent_action)?;
        out.join("meta")
    } else {
        fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        out.to_path_buf()
    };
    let file = LabelFile {
        checkpoint: m.dir.display().to_string(),
        dataset: dataset.into(),
        camera: camera.into(),
        pair_offset: m.meta.config.pairs.offset(src.fps()),
        num_codes: c,
        histogram,
        latent_action,
    };
    let path = info.join("latent_action.json");
    fs::write(&path, serde_json::to_string(&file)?).with_context(|| format!("writing {}", path.display()))?;
    super::inspect::histogram(&file.histogram, "frames per latent action", &info.join("latent_action_histogram.png"))?;
    Ok(file)
}
