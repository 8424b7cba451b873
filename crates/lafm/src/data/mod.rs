//! Datasets and batches: the interface every data source (synthetic, LeRobot) implements.
//!
//! A [`Sample`] is one observation o_t with its action chunk A_t = a_t..a_{t+H-1} (paper §2.1),
//! the `action_is_pad` mask for steps clamped at the episode end, and the latent-action label.

pub mod config;
pub mod lerobot;
pub mod loader;
pub mod moving;
pub mod normalize;
pub mod sampler;
pub mod synthetic;

pub use config::DataConfig;
pub use normalize::{FeatureStats, NormMode, Normalization};

use anyhow::{Context, bail};
use candle_core::{Device, Tensor};
use serde::{Deserialize, Serialize};

/// What a dataset provides; stored in checkpoints so a model can be rebuilt without the data.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DatasetSpec {
    /// Camera feature names, in token order.
    pub cameras: Vec<String>,
    /// Square image side in pixels.
    pub image_size: usize,
    pub state_dim: usize,
    pub action_dim: usize,
    pub horizon: usize,
    /// Task strings; `Sample::task_index` indexes this list.
    pub tasks: Vec<String>,
    /// Latent-action labels are in `0..num_labels` (None: the dataset carries no labels).
    pub num_labels: Option<usize>,
    /// Statistics state and actions were normalised with (None: used raw).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub norm: Option<Normalization>,
}

/// One training example.
#[derive(Clone, Debug)]
pub struct Sample {
    /// Per camera, CHW f32 in [0, 1].
    pub images: Vec<Vec<f32>>,
    pub state: Vec<f32>,
    pub task_index: usize,
    /// H x A, row-major.
    pub actions: Vec<f32>,
    /// H flags: true where the step lies past the episode end (clamped copy, masked out of the loss).
    pub action_is_pad: Vec<bool>,
    pub latent_action: Option<u32>,
}

/// The supervised part of a [`Sample`]: its chunk, pad flags and label.
pub struct Target {
    pub actions: Vec<f32>,
    pub action_is_pad: Vec<bool>,
    pub latent_action: Option<u32>,
}

/// An observation where a demonstration chose among several strategies (issue 35): the first frame
/// of an episode (`kind` 0) and the first frame where its strategy column changes (`kind` 1).
#[derive(Clone, Debug, PartialEq)]
pub struct DecisionPoint {
    /// Sample index in the split.
    pub index: usize,
    pub task: usize,
    pub kind: usize,
    /// The strategy the demonstration took there.
    pub strategy: u32,
}

/// Random-access examples. Implementations must be deterministic for a given index.
pub trait Dataset: Send + Sync {
    /// The decision points of this split by the per-frame integer column `column` (a recorded
    /// strategy, e.g. `style`); datasets without episodes say so.
    fn decision_points(&self, column: &str) -> anyhow::Result<Vec<DecisionPoint>> {
        anyhow::bail!("decision points by '{column}': this dataset has no episodes or strategy columns")
    }
    fn spec(&self) -> &DatasetSpec;
    fn len(&self) -> usize;
    fn get(&self, index: usize) -> anyhow::Result<Sample>;
    /// The sample's target alone (implementations can skip decoding its images).
    fn target(&self, index: usize) -> anyhow::Result<Target> {
        let s = self.get(index)?;
        Ok(Target { actions: s.actions, action_is_pad: s.action_is_pad, latent_action: s.latent_action })
    }
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Frames of one camera of a video dataset by global frame index: the LAM's input (paper §2.3).
pub trait FrameSource: Send + Sync {
    fn fps(&self) -> f64;
    /// Global frame ranges [from, to) of each episode, in order.
    fn episodes(&self) -> Vec<std::ops::Range<usize>>;
    /// Frame `index` as CHW f32 RGB in [0, 1], resized to `size` x `size`.
    fn frame(&self, index: usize, size: usize) -> anyhow::Result<Vec<f32>>;
}

/// Which part of a dataset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Split {
    Train,
    Val,
}

/// Opens a dataset by name (`synthetic:modes`) or LeRobot folder path, at the model's image size
/// and chunk length; `data` says how a LeRobot folder becomes samples.
pub fn open(name: &str, split: Split, image_size: usize, horizon: usize, data: &DataConfig) -> anyhow::Result<Box<dyn Dataset>> {
    let path = std::path::Path::new(name);
    if !name.starts_with("synthetic:") && path.is_dir() {
        let mut ds = lerobot::LeRobotDataset::open(path)?;
        ds.set_cache_mb(data.cache_mb);
        let samples = lerobot::LeRobotSamples::new(std::sync::Arc::new(ds), split, image_size, horizon, data)?;
        anyhow::ensure!(!samples.is_empty(), "{name}: the {split:?} split has no episodes (data.val_fraction = {})", data.val_fraction);
        return Ok(Box::new(samples));
    }
    match name {
        "synthetic:modes" => Ok(Box::new(synthetic::Modes::new(split, image_size, horizon))),
        _ if name.starts_with("synthetic:") => {
            bail!("unknown synthetic dataset '{name}' (known: synthetic:modes)")
        }
        _ => bail!("dataset '{name}': not a folder (a LeRobot dataset) nor synthetic:modes"),
    }
}

/// The observation part of a batch, as the encoder consumes it.
#[derive(Clone)]
pub struct Observation {
    /// Per camera, [B, 3, S, S].
    pub images: Vec<Tensor>,
    /// [B, state_dim].
    pub state: Tensor,
    /// [B, text_dim]: cached frozen text embeddings of each item's task.
    pub text: Tensor,
}

/// A collated mini-batch.
pub struct Batch {
    pub obs: Observation,
    /// [B, H, A].
    pub actions: Tensor,
    /// [B, H]: 1.0 where the step is a pad.
    pub action_is_pad: Tensor,
    /// [B] u32 latent-action labels.
    pub latent_action: Option<Tensor>,
}

impl Batch {
    /// Stacks samples; `text_table` [tasks, text_dim] holds the cached task embeddings.
    pub fn collate(samples: &[Sample], spec: &DatasetSpec, text_table: &Tensor, device: &Device) -> anyhow::Result<Self> {
        let b = samples.len();
        let (h, a, s) = (spec.horizon, spec.action_dim, spec.image_size);
        let mut images = Vec::with_capacity(spec.cameras.len());
        for cam in 0..spec.cameras.len() {
            let flat: Vec<f32> = samples.iter().flat_map(|x| x.images[cam].iter().copied()).collect();
            images.push(Tensor::from_vec(flat, (b, 3, s, s), device).context("collating images")?);
        }
        let state_flat: Vec<f32> = samples.iter().flat_map(|x| x.state.iter().copied()).collect();
        let state = Tensor::from_vec(state_flat, (b, spec.state_dim), device)?;
        let actions: Vec<f32> = samples.iter().flat_map(|x| x.actions.iter().copied()).collect();
        let pad: Vec<f32> = samples.iter().flat_map(|x| x.action_is_pad.iter().map(|&p| p as u8 as f32)).collect();
        let tasks: Vec<u32> = samples.iter().map(|x| x.task_index as u32).collect();
        let text = text_table.index_select(&Tensor::new(tasks.as_slice(), device)?, 0)?;
        let labels: Option<Vec<u32>> = samples.iter().map(|x| x.latent_action).collect();
        Ok(Self {
            obs: Observation { images, state, text },
            actions: Tensor::from_vec(actions, (b, h, a), device)?,
            action_is_pad: Tensor::from_vec(pad, (b, h), device)?,
            latent_action: labels.map(|l| Tensor::new(l.as_slice(), device)).transpose()?,
        })
    }

    pub fn len(&self) -> usize {
        self.actions.dim(0).unwrap_or(0)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}
