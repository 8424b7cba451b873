//! Loads a checkpoint folder that LeRobot (>= 0.4, tested on 0.4.4) wrote for an `ACTPolicy`:
//! `config.json` (the `ACTConfig`), `model.safetensors` (the state dict, names as ours) and the
//! processor pipelines `policy_preprocessor.json` / `policy_postprocessor.json` whose
//! `normalizer_processor` / `unnormalizer_processor` steps hold the dataset statistics in their
//! `state_file`s (LeRobot normalises outside the model since 0.4).

use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use candle_core::{Device, Tensor};
use serde::de::{Deserializer, MapAccess, Visitor};
use serde::{Deserialize, de::DeserializeOwned};

use super::{ActConfig, Activation, ImageStats, LoadedAct};
use crate::data::{DatasetSpec, FeatureStats, NormMode, Normalization};
use crate::nn::read_safetensors;

/// A JSON object read in file order (LeRobot's camera order is `input_features`' order).
struct Ordered<V>(Vec<(String, V)>);

impl<'de, V: Deserialize<'de>> Deserialize<'de> for Ordered<V> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V2<V>(std::marker::PhantomData<V>);
        impl<'de, V: Deserialize<'de>> Visitor<'de> for V2<V> {
            type Value = Ordered<V>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a map")
            }
            fn visit_map<M: MapAccess<'de>>(self, mut m: M) -> Result<Self::Value, M::Error> {
                let mut out = Vec::new();
                while let Some(kv) = m.next_entry()? {
                    out.push(kv);
                }
                Ok(Ordered(out))
            }
        }
        d.deserialize_map(V2(std::marker::PhantomData))
    }
}

#[derive(Deserialize)]
struct Feature {
    #[serde(rename = "type")]
    kind: String,
    shape: Vec<usize>,
}

/// The `ACTConfig` fields that decide the model (others, like `device` or `repo_id`, are ignored).
#[derive(Deserialize)]
struct LeRobotActConfig {
    n_obs_steps: usize,
    input_features: Ordered<Feature>,
    output_features: Ordered<Feature>,
    chunk_size: usize,
    n_action_steps: usize,
    vision_backbone: String,
    replace_final_stride_with_dilation: serde_json::Value,
    pre_norm: bool,
    dim_model: usize,
    n_heads: usize,
    dim_feedforward: usize,
    feedforward_activation: String,
    n_encoder_layers: usize,
    n_decoder_layers: usize,
    use_vae: bool,
    latent_dim: usize,
    n_vae_encoder_layers: usize,
    temporal_ensemble_coeff: Option<f64>,
    dropout: f64,
    kl_weight: f64,
}

#[derive(Deserialize)]
struct Pipeline {
    steps: Vec<PipelineStep>,
}

#[derive(Deserialize)]
struct PipelineStep {
    registry_name: Option<String>,
    #[serde(default)]
    config: serde_json::Value,
    state_file: Option<String>,
}

#[derive(Deserialize)]
struct NormalizerConfig {
    norm_map: BTreeMap<String, String>,
}

fn read_json<T: DeserializeOwned>(path: &Path) -> anyhow::Result<T> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: not a LeRobot file of the expected form", path.display()))
}

/// The normalisation modes and flat statistics (`observation.state.mean` ...) of one processor step.
struct StepStats {
    file: PathBuf,
    norm_map: BTreeMap<String, String>,
    stats: HashMap<String, Tensor>,
}

fn processor_step(dir: &Path, pipeline: &str, registry_name: &str) -> anyhow::Result<StepStats> {
    let path = dir.join(pipeline);
    if !path.is_file() {
        let model = dir.join("model.safetensors");
        let old = model.is_file() && read_safetensors(&model).is_ok_and(|t| t.keys().any(|k| k.starts_with("normalize_inputs.")));
        if old {
            bail!(
                "{}: missing; this checkpoint keeps its normalisation buffers in model.safetensors (LeRobot < 0.4), which lafm does not read (re-save it with LeRobot >= 0.4)",
                path.display()
            );
        }
        bail!("{}: missing (LeRobot >= 0.4 writes it beside config.json with the normalisation statistics)", path.display());
    }
    let p: Pipeline = read_json(&path)?;
    let step = p
        .steps
        .iter()
        .find(|s| s.registry_name.as_deref() == Some(registry_name))
        .with_context(|| format!("{}: no '{registry_name}' step (the normalisation statistics)", path.display()))?;
    let cfg: NormalizerConfig = serde_json::from_value(step.config.clone())
        .with_context(|| format!("{}: the '{registry_name}' step's config has no norm_map", path.display()))?;
    let file =
        dir.join(step.state_file.as_deref().with_context(|| format!("{}: the '{registry_name}' step has no state_file", path.display()))?);
    let stats = read_safetensors(&file)?;
    Ok(StepStats { file, norm_map: cfg.norm_map, stats })
}

impl StepStats {
    fn vector(&self, feature: &str, stat: &str, problems: &mut Vec<String>) -> Vec<f32> {
        let key = format!("{feature}.{stat}");
        match self
            .stats
            .get(&key)
            .map(|t| t.flatten_all().and_then(|t| t.to_dtype(candle_core::DType::F32)).and_then(|t| t.to_vec1::<f32>()))
        {
            Some(Ok(v)) => v,
            Some(Err(e)) => {
                problems.push(format!("{}: {key}: {e}", self.file.display()));
                Vec::new()
            }
            None => {
                problems.push(format!("{}: no {key}", self.file.display()));
                Vec::new()
            }
        }
    }

    fn feature(&self, name: &str, dim: usize, problems: &mut Vec<String>) -> FeatureStats {
        let mut get = |stat| {
            let v = self.vector(name, stat, problems);
            if !v.is_empty() && v.len() != dim {
                problems.push(format!("{}: {name}.{stat} has {} values, the feature has {dim}", self.file.display(), v.len()));
            }
            v
        };
        FeatureStats { mean: get("mean"), std: get("std"), min: get("min"), max: get("max") }
    }

    fn mode(&self, kind: &str, problems: &mut Vec<String>) -> Option<String> {
        let m = self.norm_map.get(kind).cloned();
        if m.is_none() {
            problems.push(format!("{}: norm_map has no {kind} entry", self.file.display()));
        }
        m
    }
}

fn norm_mode(mode: &str) -> Option<NormMode> {
    match mode {
        "MEAN_STD" => Some(NormMode::MeanStd),
        "MIN_MAX" => Some(NormMode::MinMax),
        _ => None,
    }
}

/// Reads a LeRobot ACT checkpoint folder onto `device`. A checkpoint of another policy type, an
/// ACT variant lafm does not implement, or a state dict with missing / unexpected / mis-shaped
/// keys is one error that lists every problem.
pub fn load_lerobot(dir: &Path, device: &Device) -> anyhow::Result<LoadedAct> {
    let config_path = dir.join("config.json");
    let raw: serde_json::Value = read_json(&config_path)?;
    match raw.get("type").and_then(|t| t.as_str()) {
        Some("act") => {}
        Some(other) => bail!("{}: policy type '{other}', not 'act' (lafm loads LeRobot ACT checkpoints only)", config_path.display()),
        None => bail!("{}: no policy \"type\" field (not a LeRobot policy config)", config_path.display()),
    }
    let lr: LeRobotActConfig =
        serde_json::from_value(raw).with_context(|| format!("{}: not a LeRobot ACTConfig", config_path.display()))?;

    let mut unsupported = crate::config::Checks::default();
    unsupported.check(lr.n_obs_steps == 1, format!("n_obs_steps {} (ACT takes 1)", lr.n_obs_steps));
    unsupported.check(lr.vision_backbone == "resnet18", format!("vision_backbone '{}' (lafm has resnet18)", lr.vision_backbone));
    let dilation = matches!(&lr.replace_final_stride_with_dilation, serde_json::Value::Bool(true))
        || lr.replace_final_stride_with_dilation.as_i64().is_some_and(|v| v != 0);
    unsupported.check(!dilation, "replace_final_stride_with_dilation (not implemented)");
    unsupported.check(lr.n_action_steps <= lr.chunk_size, format!("n_action_steps {} > chunk_size {}", lr.n_action_steps, lr.chunk_size));
    let activation = match lr.feedforward_activation.as_str() {
        "relu" => Activation::Relu,
        "gelu" => Activation::Gelu,
        other => {
            unsupported.check(false, format!("feedforward_activation '{other}' (lafm has relu, gelu)"));
            Activation::Relu
        }
    };
    let mut cameras = Vec::new();
    let mut image_shape = None;
    let mut state_dim = None;
    for (name, f) in &lr.input_features.0 {
        match (f.kind.as_str(), name.as_str()) {
            ("VISUAL", _) => {
                cameras.push(name.clone());
                match (f.shape.as_slice(), image_shape) {
                    ([3, h, w], _) if h != w => {
                        unsupported.check(false, format!("camera {name} is {h}x{w}: lafm's data path has square images"))
                    }
                    ([3, h, _], None) => image_shape = Some(*h),
                    ([3, h, _], Some(s)) if *h != s => {
                        unsupported.check(false, format!("camera {name} is {h}x{h}, another is {s}x{s} (ACT needs one size)"))
                    }
                    ([3, _, _], Some(_)) => {}
                    (s, _) => unsupported.check(false, format!("camera {name} has shape {s:?}, not [3, H, W]")),
                }
            }
            ("STATE", "observation.state") => state_dim = Some(f.shape.iter().product::<usize>()),
            ("ENV", _) => unsupported.check(false, format!("input feature {name} (environment state): not implemented")),
            _ => {}
        }
    }
    unsupported.check(!cameras.is_empty(), "no VISUAL input feature (lafm's ACT needs a camera)");
    unsupported.check(state_dim.is_some(), "no observation.state STATE input feature (lafm's ACT needs the robot state)");
    let action_dim =
        lr.output_features.0.iter().find(|(n, f)| n == "action" && f.kind == "ACTION").map(|(_, f)| f.shape.iter().product::<usize>());
    unsupported.check(action_dim.is_some(), "no 'action' ACTION output feature");
    unsupported.finish_with(&format!("{}: unsupported ACT checkpoint", config_path.display()))?;
    let (state_dim, action_dim) = (state_dim.unwrap_or(0), action_dim.unwrap_or(0));

    let pre = processor_step(dir, "policy_preprocessor.json", "normalizer_processor")?;
    let post = processor_step(dir, "policy_postprocessor.json", "unnormalizer_processor")?;
    let mut problems = Vec::new();
    let (state_mode, action_mode) = (pre.mode("STATE", &mut problems), post.mode("ACTION", &mut problems));
    let visual_mode = pre.mode("VISUAL", &mut problems);
    let mode = match (state_mode.as_deref(), action_mode.as_deref()) {
        (Some(s), Some(a)) if s == a && norm_mode(s).is_some() => norm_mode(s),
        (Some(s), Some(a)) => {
            problems.push(format!("STATE normalised {s} and ACTION {a}: lafm supports MEAN_STD or MIN_MAX, the same for both"));
            None
        }
        _ => None,
    };
    let state = pre.feature("observation.state", state_dim, &mut problems);
    let action = post.feature("action", action_dim, &mut problems);
    let mut image_stats = BTreeMap::new();
    for cam in &cameras {
        let s = match visual_mode.as_deref() {
            Some("IDENTITY") => ImageStats::identity(),
            Some("MEAN_STD") => {
                let (mean, std) = (pre.vector(cam, "mean", &mut problems), pre.vector(cam, "std", &mut problems));
                match (<[f32; 3]>::try_from(mean.as_slice()), <[f32; 3]>::try_from(std.as_slice())) {
                    (Ok(mean), Ok(std)) => ImageStats { mean, std },
                    _ => {
                        if !mean.is_empty() && !std.is_empty() {
                            problems.push(format!("{}: {cam} mean/std are not 3 channel values", pre.file.display()));
                        }
                        continue;
                    }
                }
            }
            Some(other) => {
                problems.push(format!("VISUAL normalised {other}: lafm supports MEAN_STD or IDENTITY for images"));
                continue;
            }
            None => continue,
        };
        image_stats.insert(cam.clone(), s);
    }
    if !problems.is_empty() {
        bail!("{}: normalisation statistics: {}", dir.display(), problems.join("; "));
    }
    let mode = mode.expect("checked above");

    let cfg = ActConfig {
        chunk_size: lr.chunk_size,
        dim_model: lr.dim_model,
        n_heads: lr.n_heads,
        dim_feedforward: lr.dim_feedforward,
        feedforward_activation: activation,
        n_encoder_layers: lr.n_encoder_layers,
        n_decoder_layers: lr.n_decoder_layers,
        pre_norm: lr.pre_norm,
        use_vae: lr.use_vae,
        latent_dim: lr.latent_dim,
        n_vae_encoder_layers: lr.n_vae_encoder_layers,
        dropout: lr.dropout,
        kl_weight: lr.kl_weight,
        temporal_ensemble_coeff: lr.temporal_ensemble_coeff,
        pretrained_backbone_weights: None,
        image_stats,
    };
    let spec = DatasetSpec {
        cameras,
        image_size: image_shape.unwrap_or(0),
        state_dim,
        action_dim,
        horizon: lr.chunk_size,
        tasks: Vec::new(),
        num_labels: None,
        norm: Some(Normalization { mode, state, action }),
    };
    let (vs, act) = super::build(&cfg, &spec, device, 0).with_context(|| format!("{}: not a valid ACT config", config_path.display()))?;
    let model = dir.join("model.safetensors");
    let tensors = read_safetensors(&model)?;
    vs.assign(&tensors).with_context(|| format!("{}: does not match the ACT of config.json", model.display()))?;
    Ok(LoadedAct { dir: dir.to_path_buf(), run: None, cfg, spec, vs, act })
}
