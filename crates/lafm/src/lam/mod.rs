//! Latent action model (paper §2.3, App. B; SPEC §3): a spatial-temporal transformer encoder reads
//! (o_t, o_{t+T}), NSVQ quantises its latent into one of C codes, a transformer decoder predicts
//! o_{t+T} from o_t and the code. Its codes label datasets for the policy's classifier and priors.

pub mod inspect;
pub mod label;
pub mod model;
pub mod nsvq;
pub mod train;

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use candle_core::Device;
use serde::{Deserialize, Serialize};

use crate::config::{TrainConfig, apply_override, merge};
use crate::data::{FrameSource, moving};
use crate::nn::VarStore;
use crate::train::checkpoint;
pub use model::Lam;

/// `config.json` kind of a LAM checkpoint (policies are `lafm-policy`).
pub const KIND: &str = "lafm-lam";

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LamModelConfig {
    /// Square frame side the frames are resized to.
    pub image_size: usize,
    pub patch_size: usize,
    pub d_model: usize,
    pub ff_dim: usize,
    /// Spatial-temporal encoder blocks.
    pub enc_layers: usize,
    /// Decoder transformer layers.
    pub dec_layers: usize,
    pub heads: usize,
    pub dropout: f64,
    /// Width of the latent action vector and of the codes (not given in the paper).
    pub latent_dim: usize,
    /// Codebook size C (= number of priors K of the policy).
    pub num_codes: usize,
}

/// NSVQ dead-code replacement (SPEC §3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VqConfig {
    /// Check for dead codes every this many batches.
    pub replace_every: usize,
    /// A code used in fewer than this fraction of the batches since the last check is dead.
    pub dead_threshold: f64,
    /// Stop replacing after this fraction of `train.steps`.
    pub replace_until: f64,
    /// A revived code is a live code plus noise of this size relative to the live code's RMS.
    pub replace_noise: f64,
}

/// How far apart the two frames of a pair are.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairConfig {
    /// T = round(fps * seconds) frames (paper: one second).
    pub seconds: f64,
    /// A fixed T in frames for every dataset instead; 0 uses `seconds`.
    pub frames: usize,
}

impl PairConfig {
    /// T in frames for a dataset at `fps`.
    pub fn offset(&self, fps: f64) -> usize {
        if self.frames > 0 { self.frames } else { (fps * self.seconds).round().max(1.0) as usize }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LamConfig {
    pub preset: String,
    pub model: LamModelConfig,
    pub vq: VqConfig,
    pub pairs: PairConfig,
    pub train: TrainConfig,
}

pub const PRESETS: [&str; 2] = ["tiny", "paper"];

const TINY: &str = r#"
preset = "tiny"
[model]
image_size = 64
patch_size = 8
d_model = 64
ff_dim = 128
enc_layers = 2
dec_layers = 2
heads = 4
dropout = 0.0
latent_dim = 16
# = the tiny policy's model.num_codes.
num_codes = 8
[vq]
replace_every = 100
dead_threshold = 0.03
replace_until = 0.8
replace_noise = 0.05
[pairs]
seconds = 1.0
frames = 0
[train]
steps = 2000
batch_size = 32
lr = 1e-3
weight_decay = 1e-4
warmup_steps = 100
betas = [0.9, 0.999]
eps = 1e-8
grad_clip = 1.0
log_every = 50
checkpoint_every = 500
seed = 0
device = "cpu"
"#;

/// Paper Table 3. The latent width and the dead-code schedule are not in the paper.
const PAPER: &str = r#"
preset = "paper"
[model]
image_size = 128
patch_size = 16
d_model = 512
ff_dim = 2048
enc_layers = 8
dec_layers = 8
heads = 8
dropout = 0.1
latent_dim = 128
num_codes = 512
[vq]
replace_every = 1000
dead_threshold = 0.01
replace_until = 0.8
replace_noise = 0.05
[pairs]
seconds = 1.0
frames = 0
[train]
steps = 300000
batch_size = 128
lr = 5e-5
weight_decay = 1e-4
warmup_steps = 0
betas = [0.9, 0.999]
eps = 1e-8
grad_clip = 1.0
log_every = 100
checkpoint_every = 5000
seed = 0
device = "cpu"
"#;

impl LamConfig {
    /// Preset, then an optional TOML file, then `key.path=value` overrides; validated.
    pub fn resolve(preset: &str, file: Option<&Path>, overrides: &[String]) -> anyhow::Result<Self> {
        let text = match preset {
            "tiny" => TINY,
            "paper" => PAPER,
            _ => bail!("unknown LAM preset '{preset}' (known: {})", PRESETS.join(", ")),
        };
        let mut value: toml::Value = toml::from_str(text).expect("built-in preset parses");
        if let Some(path) = file {
            let text = fs::read_to_string(path).with_context(|| format!("reading config {}", path.display()))?;
            merge(&mut value, toml::from_str(&text).with_context(|| format!("{}: not valid TOML", path.display()))?);
        }
        for o in overrides {
            apply_override(&mut value, o)?;
        }
        let cfg: LamConfig = value.try_into().context("invalid LAM configuration")?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Rejects values the model or trainer cannot run with, naming the field.
    pub fn validate(&self) -> anyhow::Result<()> {
        let (m, v, t) = (&self.model, &self.vq, &self.train);
        let mut bad = Vec::new();
        let mut check = |ok: bool, msg: String| {
            if !ok {
                bad.push(msg)
            }
        };
        check(crate::config::device_name_ok(&t.device), format!("train.device must be cpu, cuda or cuda:N, got {:?}", t.device));
        check(
            m.patch_size > 0 && m.image_size >= m.patch_size && m.image_size % m.patch_size == 0,
            format!("model.image_size ({}) must be a positive multiple of model.patch_size ({})", m.image_size, m.patch_size),
        );
        check(
            m.d_model > 0 && m.heads > 0 && m.d_model % m.heads == 0,
            format!("model.d_model ({}) must be a positive multiple of model.heads ({})", m.d_model, m.heads),
        );
        check(m.ff_dim > 0 && m.latent_dim > 0, "model.ff_dim and model.latent_dim must be > 0".into());
        check(m.enc_layers > 0 && m.dec_layers > 0, "model.enc_layers and model.dec_layers must be > 0".into());
        check((0.0..1.0).contains(&m.dropout), format!("model.dropout must be in [0, 1), got {}", m.dropout));
        check(m.num_codes >= 2, format!("model.num_codes must be >= 2, got {}", m.num_codes));
        check(v.replace_every > 0, "vq.replace_every must be > 0".into());
        check((0.0..=1.0).contains(&v.dead_threshold), "vq.dead_threshold must be in [0, 1]".into());
        check((0.0..=1.0).contains(&v.replace_until), "vq.replace_until must be in [0, 1]".into());
        check(v.replace_noise >= 0.0, "vq.replace_noise must be >= 0".into());
        check(self.pairs.frames > 0 || self.pairs.seconds > 0.0, "pairs.seconds must be > 0 (or pairs.frames >= 1)".into());
        check(t.steps > 0 && t.batch_size > 0, "train.steps and train.batch_size must be > 0".into());
        check(t.lr > 0.0 && t.lr.is_finite(), format!("train.lr must be a positive number, got {}", t.lr));
        check(
            t.weight_decay >= 0.0 && t.eps > 0.0 && t.grad_clip >= 0.0,
            "train.weight_decay, train.eps, train.grad_clip must be >= 0".into(),
        );
        check(t.betas.iter().all(|b| (0.0..1.0).contains(b)), "train.betas must be in [0, 1)".into());
        check(t.log_every > 0 && t.checkpoint_every > 0, "train.log_every and train.checkpoint_every must be > 0".into());
        if !bad.is_empty() {
            bail!("invalid LAM configuration: {}", bad.join("; "));
        }
        Ok(())
    }
}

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
    let path = dir.join("config.json");
    let text = fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    checkpoint::check_kind(&path, &text, KIND, "a latent action model")?;
    let meta: Meta = serde_json::from_str(&text).with_context(|| format!("{}: not a LAM config", path.display()))?;
    meta.config.validate().with_context(|| format!("{}", path.display()))?;
    Ok(meta)
}

pub fn load(path: &Path, device: &Device) -> anyhow::Result<Loaded> {
    let dir = checkpoint::locate(path)?;
    let meta = read_meta(&dir)?;
    let mut vs = VarStore::default();
    let lam = Lam::new(&mut vs, &meta.config.model, meta.config.train.seed, device)?;
    vs.load(&dir.join("model.safetensors"))?;
    Ok(Loaded { dir, meta, vs, lam })
}
