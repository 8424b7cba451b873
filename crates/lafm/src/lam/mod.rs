//! Latent action model (paper §2.3, App. B; SPEC §3): a spatial-temporal transformer encoder reads
//! (o_t, o_{t+T}), NSVQ quantises its latent into one of C codes, a transformer decoder predicts
//! o_{t+T} from o_t and the code. Its codes label datasets for the policy's classifier and priors.

pub mod config;
pub mod inspect;
pub mod label;
pub mod model;
pub mod nsvq;
pub mod train;

use std::path::{Path, PathBuf};

use anyhow::bail;
use candle_core::Device;
use serde::{Deserialize, Serialize};

use crate::data::{FrameSource, moving};
use crate::nn::VarStore;
use crate::train::checkpoint;
pub use config::{LamConfig, LamModelConfig, PairConfig, VqConfig};
pub use model::Lam;

/// `config.json` kind of a LAM checkpoint (policies are `lafm-policy`).
pub const KIND: &str = "lafm-lam";

/// One training source: a dataset and the camera whose frames the LAM reads.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Source {
    pub dataset: String,
    pub camera: String,
}

/// `config.json` of a LAM checkpoint.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Meta {
    pub kind: String,
    pub config: LamConfig,
    pub sources: Vec<Source>,
}

/// Opens the frames of `camera` in dataset `name`: a LeRobot folder or `synthetic:moving`.
pub fn open_frames(name: &str, camera: &str) -> anyhow::Result<Box<dyn FrameSource>> {
    let path = Path::new(name);
    if !name.starts_with("synthetic:") && path.is_dir() {
        let ds = std::sync::Arc::new(crate::data::lerobot::LeRobotDataset::open(path)?);
        return Ok(Box::new(ds.camera(camera)?));
    }
    match name {
        "synthetic:moving" => {
            anyhow::ensure!(camera == moving::CAMERA, "dataset {name}: camera '{camera}' not in dataset (cameras: {})", moving::CAMERA);
            Ok(Box::new(moving::Moving::standard()))
        }
        _ if name.starts_with("synthetic:") => bail!("unknown synthetic video '{name}' (known for the LAM: synthetic:moving)"),
        _ => bail!("dataset '{name}': not a folder (a LeRobot dataset) nor synthetic:moving"),
    }
}

/// A LAM rebuilt from a checkpoint.
pub struct Loaded {
    pub dir: PathBuf,
    pub meta: Meta,
    pub vs: VarStore,
    pub lam: Lam,
}

pub fn read_meta(dir: &Path) -> anyhow::Result<Meta> {
    checkpoint::read_meta(dir, KIND, "a latent action model", |m: &Meta| crate::config::Preset::validate(&m.config))
}

pub fn load(path: &Path, device: &Device) -> anyhow::Result<Loaded> {
    let dir = checkpoint::locate(path)?;
    let meta = read_meta(&dir)?;
    let mut vs = VarStore::default();
    let lam = Lam::new(&mut vs, &meta.config.model, meta.config.train.seed, device)?;
    vs.load(&dir.join("model.safetensors"))?;
    Ok(Loaded { dir, meta, vs, lam })
}
