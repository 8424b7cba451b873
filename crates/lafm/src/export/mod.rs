//! `lafm export onnx`: a trained policy as ONNX graphs that onnxruntime (or TensorRT) runs without
//! lafm, with `policy.json` naming every input and output. The protobuf messages are the official
//! `onnx.proto`'s, from the crate `onnx-protobuf` (generated once, no protoc at build time).
//! Images enter the graphs at the model's size: resizing stays outside (README "Deploy with ONNX").

pub mod graph;
pub mod layers;
pub mod policy;
pub mod text;

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use candle_core::Device;
use serde::Serialize;

use crate::data::{DatasetSpec, Normalization};
use crate::policy::Checkpoint;
use crate::text::TextKind;

/// One graph input or output in `policy.json`.
#[derive(Serialize)]
pub struct Port {
    pub name: String,
    pub dtype: &'static str,
    /// Dimensions; "batch" is dynamic.
    pub shape: Vec<serde_json::Value>,
    pub meaning: String,
}

/// `policy.json`: what a deployment needs besides the graphs.
#[derive(Serialize)]
pub struct Manifest {
    pub method: String,
    pub files: Vec<String>,
    pub opset: i64,
    pub denoising_steps: Option<usize>,
    pub inputs: Vec<Port>,
    pub outputs: Vec<Port>,
    pub cameras: Vec<String>,
    pub image_size: usize,
    pub horizon: usize,
    pub action_dim: usize,
    pub state_dim: usize,
    pub fps: Option<f64>,
    /// State in, actions out: the graphs apply these themselves.
    pub normalization: Option<Normalization>,
    /// The text encoder the policy was trained with and the embeddings of its training tasks.
    pub text: serde_json::Value,
    pub notes: Vec<String>,
}

fn port(name: &str, dtype: &'static str, shape: &[serde_json::Value], meaning: &str) -> Port {
    Port { name: name.into(), dtype, shape: shape.to_vec(), meaning: meaning.into() }
}

/// Writes `files` (name, bytes) and `policy.json` into a fresh folder `out`: into `out.partial`
/// first, renamed into place when every file is written, so a failed export leaves no folder that
/// looks complete. An existing `out` is never overwritten.
fn write_folder(out: &Path, files: &[(String, Vec<u8>)], manifest: &Manifest) -> anyhow::Result<()> {
    if out.exists() {
        bail!("{} exists: choose a new --out (exports are never overwritten)", out.display());
    }
    let tmp = PathBuf::from(format!("{}.partial", out.display()));
    if tmp.exists() {
        fs::remove_dir_all(&tmp).with_context(|| format!("removing the unfinished export {}", tmp.display()))?;
    }
    let write = || -> anyhow::Result<()> {
        fs::create_dir_all(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        for (name, bytes) in files {
            fs::write(tmp.join(name), bytes).with_context(|| format!("writing {}", tmp.join(name).display()))?;
        }
        fs::write(tmp.join("policy.json"), serde_json::to_string_pretty(manifest)?)?;
        fs::rename(&tmp, out).with_context(|| format!("renaming {} to {}", tmp.display(), out.display()))
    };
    write().inspect_err(|_| {
        let _ = fs::remove_dir_all(&tmp);
    })
}

/// The camera and state inputs every policy graph takes.
fn observation_ports(spec: &DatasetSpec) -> Vec<Port> {
    let b = serde_json::json!("batch");
    let n = |v: usize| serde_json::json!(v);
    let mut inputs: Vec<Port> = spec
        .cameras
        .iter()
        .map(|c| port(c, "uint8", &[b.clone(), n(spec.image_size), n(spec.image_size), n(3)], "RGB image, HWC, at the model's size"))
        .collect();
    inputs.push(port(policy::STATE, "float32", &[b, n(spec.state_dim)], "raw (un-normalised) state"));
    inputs
}

/// ACT (lafm's or a LeRobot checkpoint): one graph, observation to chunk at z = 0.
fn act(a: &crate::policy::act::LoadedAct, out: &Path, opset: i64) -> anyhow::Result<Vec<String>> {
    let spec = &a.spec;
    let chunk = [serde_json::json!("batch"), serde_json::json!(spec.horizon), serde_json::json!(spec.action_dim)];
    let files = vec![("policy.onnx".to_string(), a.act.onnx(opset)?)];
    let manifest = Manifest {
        method: "act".into(),
        files: vec!["policy.onnx".into(), "policy.json".into()],
        opset,
        denoising_steps: None,
        inputs: observation_ports(spec),
        outputs: vec![port("actions", "float32", &chunk, "the action chunk at z = 0, un-normalised (dataset units)")],
        cameras: spec.cameras.clone(),
        image_size: spec.image_size,
        horizon: spec.horizon,
        action_dim: spec.action_dim,
        state_dim: spec.state_dim,
        fps: a.run.as_ref().and_then(|r| fps_of(&r.dataset)),
        normalization: spec.norm.clone(),
        text: serde_json::json!({"kind": "none", "how": "ACT ignores the task text, as in LeRobot"}),
        notes: vec!["images are not resized in the graph: resize to image_size first".into()],
    };
    write_folder(out, &files, &manifest)?;
    Ok(manifest.files)
}

/// The frames per second of the dataset a checkpoint names, when it is a readable LeRobot folder.
fn fps_of(dataset: &str) -> Option<f64> {
    crate::data::lerobot::LeRobotDataset::open(Path::new(dataset)).ok().map(|d| d.fps)
}

/// `lafm export onnx`: the checkpoint's graphs and `policy.json` in `out`; returns the files written.
pub fn onnx(checkpoint: &Path, out: &Path, opset: i64, steps: usize) -> anyhow::Result<Vec<String>> {
    let loaded = match Checkpoint::load(checkpoint, &Device::Cpu)? {
        Checkpoint::Flow(l) => l,
        Checkpoint::Act(a) => return act(&a, out, opset),
    };
    let p = &loaded.policy;
    let spec: &DatasetSpec = &p.spec;
    let [policy, encoder, velocity] = policy::graphs(p, steps, opset)?;
    let b = serde_json::json!("batch");
    let n = |v: usize| serde_json::json!(v);
    let chunk = [b.clone(), n(spec.horizon), n(spec.action_dim)];
    let mut inputs = observation_ports(spec);
    inputs.push(port(policy::TEXT, "float32", &[b.clone(), n(loaded.meta.config.model.text.dim)], "frozen text embedding of the task"));
    inputs.push(port(policy::NOISE, "float32", &chunk, "zeta ~ N(0, I); lafm scales and shifts it by the selected prior"));
    let mut outputs = vec![port("actions", "float32", &chunk, "the action chunk, un-normalised (dataset units)")];
    if p.classifier.is_some() {
        outputs.push(port("latent_code", "int64", std::slice::from_ref(&b), "the classifier's argmax latent action"));
    }
    let cfg = &loaded.meta.config;
    let mut notes = vec![
        "encoder.onnx: the same inputs but noise -> memory, latent_code, source_mean / source_std (eps = mean + std * zeta)".into(),
        "velocity.onnx: x [batch, H, A], tau [batch], memory -> v, in normalised action units; A^{tau+dt} = A^tau + dt v from tau = 0"
            .into(),
        "images are not resized in the graphs: resize to image_size first (lafm resizes bilinearly, pixel centres aligned)".into(),
    ];
    if cfg.model.code_infer == crate::policy::CodeInfer::Sample {
        notes.push("this checkpoint draws its code from the softmax at inference in lafm; the graphs take the argmax".into());
    }
    let tasks: serde_json::Map<String, serde_json::Value> =
        spec.tasks.iter().zip(loaded.text_table.to_vec2::<f32>()?).map(|(t, e)| (t.clone(), serde_json::json!(e))).collect();
    let text = match cfg.model.text.kind {
        TextKind::Hash => serde_json::json!({
            "kind": "hash",
            "how": "bag of words: each lower-cased whitespace-separated word maps to a fixed N(0, I) vector seeded by its FNV-1a hash; the sum is L2-normalised (lafm text embed)",
            "task_embeddings": tasks,
        }),
        TextKind::Bert => serde_json::json!({}),
    };
    let mut files =
        vec![("policy.onnx".to_string(), policy), ("encoder.onnx".to_string(), encoder), ("velocity.onnx".to_string(), velocity)];
    let text = match cfg.model.text.kind {
        TextKind::Hash => text,
        TextKind::Bert => {
            let t = &cfg.model.text;
            let dir = t.path.as_deref().context("model.text.kind = bert without model.text.path")?;
            let bert = crate::text::bert::BertText::load(dir, t.pooling, t.normalize)?;
            files.push(("text.onnx".into(), text::graph(&bert, opset)?));
            let tok = dir.join("tokenizer.json");
            files.push(("tokenizer.json".into(), fs::read(&tok).with_context(|| format!("reading {}", tok.display()))?));
            serde_json::json!({
                "kind": "bert",
                "model": dir,
                "graph": "text.onnx: input_ids, attention_mask (int64 [batch, tokens], tokenizer.json with its special tokens, truncated to max_tokens) -> embedding",
                "max_tokens": bert.max_len,
                "pooling": format!("{:?}", bert.pooling).to_lowercase(),
                "normalize": bert.normalize,
                "task_embeddings": tasks,
            })
        }
    };
    let manifest = Manifest {
        method: cfg.method.cli_name().into(),
        files: files.iter().map(|f| f.0.clone()).chain(["policy.json".to_string()]).collect(),
        opset,
        denoising_steps: Some(steps),
        inputs,
        outputs,
        cameras: spec.cameras.clone(),
        image_size: spec.image_size,
        horizon: spec.horizon,
        action_dim: spec.action_dim,
        state_dim: spec.state_dim,
        fps: fps_of(&cfg.dataset),
        normalization: spec.norm.clone(),
        text,
        notes,
    };
    write_folder(out, &files, &manifest)?;
    Ok(manifest.files)
}
