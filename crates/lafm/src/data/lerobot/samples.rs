//! Training samples from a LeRobot dataset: o_t (cameras, state, task) with the action chunk
//! A_t = a_t..a_{t+H-1} (paper §2.1), LeRobot's delta-timestamp chunking (offsets round(d·fps)
//! clamped to the episode, `action_is_pad` for the clamped steps), normalisation from the stats.

use std::sync::Arc;

use anyhow::Context;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::LeRobotDataset;
use crate::data::DataConfig;
use crate::data::{Dataset, DatasetSpec, Normalization, Sample, Split, Target};

/// Episodes are assigned to train/val with this fixed seed, so every run splits alike.
const SPLIT_SEED: u64 = 0x5eed_da7a;

pub struct LeRobotSamples {
    ds: Arc<LeRobotDataset>,
    spec: DatasetSpec,
    /// Global frame indices of this split.
    frames: Vec<usize>,
    state_key: String,
    action_key: String,
    labels: Option<Vec<i64>>,
    /// Side fraction of the random crop (training split only).
    crop: Option<f32>,
}

/// T of the LAM pairs a labelled dataset was made with (`meta/latent_action.json`, `lam label`).
fn pair_offset(root: &std::path::Path) -> anyhow::Result<usize> {
    let path = root.join("meta").join("latent_action.json");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("data.drop_clamped_pairs: reading {} (written by `lafm lam label`)", path.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text).with_context(|| format!("{}: not valid JSON", path.display()))?;
    v["pair_offset"].as_u64().map(|t| t as usize).with_context(|| format!("{}: no integer field pair_offset", path.display()))
}

/// Episode indices of a split: a seeded shuffle puts round(val_fraction·E) episodes (at least one
/// when the fraction is positive, never all) in validation.
pub fn split_episodes(n: usize, val_fraction: f64, split: Split) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    rand::seq::SliceRandom::shuffle(order.as_mut_slice(), &mut ChaCha8Rng::seed_from_u64(SPLIT_SEED));
    let val = if val_fraction > 0.0 && n >= 2 { ((val_fraction * n as f64).round() as usize).clamp(1, n - 1) } else { 0 };
    let mut chosen: Vec<usize> = match split {
        Split::Val => order[..val].to_vec(),
        Split::Train => order[val..].to_vec(),
    };
    chosen.sort();
    chosen
}

impl LeRobotSamples {
    pub fn new(ds: Arc<LeRobotDataset>, split: Split, image_size: usize, horizon: usize, cfg: &DataConfig) -> anyhow::Result<Self> {
        let root = ds.root.display().to_string();
        let all = ds.camera_keys();
        let cameras = if cfg.cameras.is_empty() { all.clone() } else { cfg.cameras.clone() };
        for c in &cameras {
            anyhow::ensure!(all.contains(c), "data.cameras: {root} has no camera '{c}' (cameras: {})", all.join(", "));
        }
        let numeric: Vec<&str> = ds.columns.numeric.keys().map(String::as_str).collect();
        let width = |key: &str, field: &str| -> anyhow::Result<usize> {
            ds.columns
                .numeric
                .get(key)
                .map(|(_, w)| *w)
                .with_context(|| format!("{field}: {root} has no numeric feature '{key}' (numeric features: {})", numeric.join(", ")))
        };
        let state_dim = width(&cfg.state_key, "data.state_key")?;
        let action_dim = width(&cfg.action_key, "data.action_key")?;
        let stat = |key: &str| ds.stats.get(key).with_context(|| format!("{root}: no statistics for '{key}'"));
        let (s, a) = (stat(&cfg.state_key)?, stat(&cfg.action_key)?);
        anyhow::ensure!(
            s.mean.len() == state_dim && a.mean.len() == action_dim,
            "{root}: statistics of '{}' / '{}' have {} / {} dimensions, the data {state_dim} / {action_dim}",
            cfg.state_key,
            cfg.action_key,
            s.mean.len(),
            a.mean.len()
        );
        let norm = Normalization { mode: cfg.norm, state: s.to_feature_stats(), action: a.to_feature_stats() };
        let labels = ds.columns.integer.get(&cfg.label_column).cloned();
        let num_labels = match &labels {
            Some(l) => {
                if let Some(p) = l.iter().position(|&v| v < 0) {
                    anyhow::bail!("{root}: column '{}' has a negative label {} at frame {p}", cfg.label_column, l[p]);
                }
                Some(l.iter().max().map_or(0, |&m| m as usize + 1))
            }
            None => None,
        };
        // Training frames whose LAM pair (t, t + T) would run past the episode end are left out on request.
        let tail = if cfg.drop_clamped_pairs && split == Split::Train { pair_offset(&ds.root)? } else { 0 };
        let frames: Vec<usize> = split_episodes(ds.episodes.len(), cfg.val_fraction, split)
            .into_iter()
            .flat_map(|e| ds.episodes[e].from..ds.episodes[e].to.saturating_sub(tail).max(ds.episodes[e].from))
            .collect();
        anyhow::ensure!(
            !frames.is_empty() || tail == 0,
            "{root}: data.drop_clamped_pairs leaves no training frame (every episode is at most T = {tail} frames long)"
        );
        let spec =
            DatasetSpec { cameras, image_size, state_dim, action_dim, horizon, tasks: ds.tasks.clone(), num_labels, norm: Some(norm) };
        let crop = (split == Split::Train && cfg.crop_scale < 1.0).then_some(cfg.crop_scale as f32);
        Ok(Self { ds, spec, frames, state_key: cfg.state_key.clone(), action_key: cfg.action_key.clone(), labels, crop })
    }

    /// Global frame index of sample `i`.
    pub fn frame_of(&self, i: usize) -> usize {
        self.frames[i]
    }
}

impl Dataset for LeRobotSamples {
    fn spec(&self) -> &DatasetSpec {
        &self.spec
    }

    fn decision_points(&self, column: &str) -> anyhow::Result<Vec<crate::data::DecisionPoint>> {
        let ds = &self.ds;
        let col = ds.columns.integer.get(column).with_context(|| {
            let have: Vec<&str> = ds.columns.integer.keys().map(String::as_str).collect();
            format!("{}: no integer column '{column}' (integer columns: {})", ds.root.display(), have.join(", "))
        })?;
        let mut out = Vec::new();
        let mut i = 0;
        while i < self.frames.len() {
            let g = self.frames[i];
            let ep = ds.episode_of(g).expect("split frames lie in episodes");
            let end = i + (ep.to - g).min(self.frames.len() - i);
            let task = ds.columns.task_index[g] as usize;
            let value = |j: usize| -> anyhow::Result<u32> {
                let v = col[self.frames[j]];
                u32::try_from(v)
                    .map_err(|_| anyhow::anyhow!("{}: column '{column}' has value {v} at frame {}", ds.root.display(), self.frames[j]))
            };
            out.push(crate::data::DecisionPoint { index: i, task, kind: 0, strategy: value(i)? });
            if let Some(j) = (i + 1..end).find(|&j| col[self.frames[j]] != col[self.frames[i]]) {
                out.push(crate::data::DecisionPoint { index: j, task, kind: 1, strategy: value(j)? });
            }
            i = end;
        }
        Ok(out)
    }

    fn len(&self) -> usize {
        self.frames.len()
    }

    fn target(&self, index: usize) -> anyhow::Result<Target> {
        let g = *self.frames.get(index).with_context(|| format!("sample {index} out of range 0..{}", self.frames.len()))?;
        Ok(self.chunk(g))
    }

    fn get(&self, index: usize) -> anyhow::Result<Sample> {
        let g = *self.frames.get(index).with_context(|| format!("sample {index} out of range 0..{}", self.frames.len()))?;
        let ds = &self.ds;
        let norm = self.spec.norm.as_ref().expect("LeRobot samples are normalised");
        let mut rng = ChaCha8Rng::seed_from_u64(0xc409 ^ (g as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
        let mut images = Vec::with_capacity(self.spec.cameras.len());
        for cam in &self.spec.cameras {
            let img = ds.frame_rgb(cam, g)?;
            let crop = self.crop.map(|s| {
                let (w, h) = (img.width as f32 * s, img.height as f32 * s);
                (rng.random_range(0.0..=img.width as f32 - w), rng.random_range(0.0..=img.height as f32 - h), w, h)
            });
            images.push(img.to_chw(self.spec.image_size, crop));
        }
        let (sv, sd) = &ds.columns.numeric[&self.state_key];
        let mut state = sv[g * sd..(g + 1) * sd].to_vec();
        norm.state.normalize(norm.mode, &mut state);
        let t = self.chunk(g);
        Ok(Sample {
            images,
            state,
            task_index: ds.columns.task_index[g] as usize,
            actions: t.actions,
            action_is_pad: t.action_is_pad,
            latent_action: t.latent_action,
        })
    }
}

impl LeRobotSamples {
    /// The normalised chunk a_g..a_{g+H-1} of global frame `g` (clamped to its episode), its pad
    /// flags and its label.
    fn chunk(&self, g: usize) -> Target {
        let ds = &self.ds;
        let ep = ds.episode_of(g).expect("split frames lie in episodes");
        let norm = self.spec.norm.as_ref().expect("LeRobot samples are normalised");
        let (av, ad) = &ds.columns.numeric[&self.action_key];
        let h = self.spec.horizon;
        let mut actions = Vec::with_capacity(h * ad);
        let mut action_is_pad = Vec::with_capacity(h);
        for k in 0..h {
            // delta_timestamps k/fps -> offset round(k/fps·fps) = k, clamped to the episode.
            let j = g + k;
            action_is_pad.push(j >= ep.to);
            let j = j.min(ep.to - 1);
            actions.extend_from_slice(&av[j * ad..(j + 1) * ad]);
        }
        norm.action.normalize(norm.mode, &mut actions);
        Target { actions, action_is_pad, latent_action: self.labels.as_ref().map(|l| l[g] as u32) }
    }
}
