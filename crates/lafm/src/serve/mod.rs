//! `lafm serve`: a trained policy behind the openpi websocket protocol (SPEC §4), so robot and
//! simulator clients built on PyPI `openpi-client` drive it unchanged. [`ServeConfig`] maps request
//! keys to the checkpoint's cameras, state and prompt; [`Model::answer`] normalises the inputs with the
//! training statistics, samples one chunk (encoder once + Euler steps, paper §2.2; ACT: one pass at
//! z = 0, or with temporal ensembling the step's averaged action) and un-normalises it.

pub mod client;
pub mod protocol;
mod server;

use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use std::sync::{Mutex, mpsc};

use anyhow::{Context, bail, ensure};
use candle_core::{Device, Tensor};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

pub use protocol::{ControlAck, Extra, RawImage, Recoverable, Request};
pub use server::{ServerOptions, serve, spawn};

use crate::data::lerobot::frames::Rgb;
use crate::data::{DatasetSpec, Observation};
use crate::policy::act::{Act, LoadedAct, TemporalEnsembler};
use crate::policy::rtc::{self, RtcConfig};
use crate::policy::{Checkpoint, CodeInfer, Method, Policy, flow};
use crate::text::{self, TextConfig};

/// Which request keys carry which inputs, and the image transforms applied before the model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServeConfig {
    /// Request key → camera feature of the checkpoint (e.g. `"observation/image" = "observation.images.top"`).
    pub cameras: BTreeMap<String, String>,
    pub state_key: String,
    pub prompt_key: String,
    /// Rotate every image by 180 degrees (both axes flipped) before resizing.
    #[serde(default)]
    pub rotate_180: bool,
    /// Resize images of any size to the model's `image_size` (bilinear); false: other sizes are an error.
    #[serde(default = "crate::config::yes")]
    pub resize: bool,
}

/// Built-in request-key layouts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Mapping {
    /// Request keys are the dataset's feature names (`observation.images.*`, `observation.state`), prompt `prompt`.
    Dataset,
    /// openpi's LIBERO client: `observation/image`, `observation/wrist_image` (cameras 1 and 2), `observation/state`, `prompt`.
    Libero,
}

impl ServeConfig {
    pub fn preset(mapping: Mapping, spec: &DatasetSpec) -> anyhow::Result<Self> {
        let (cameras, state_key) = match mapping {
            Mapping::Dataset => (spec.cameras.iter().map(|c| (c.clone(), c.clone())).collect(), "observation.state"),
            Mapping::Libero => {
                ensure!(spec.cameras.len() <= 2, "--mapping libero has two cameras, the checkpoint has {}", spec.cameras.len());
                let keys = ["observation/image", "observation/wrist_image"];
                (keys.iter().zip(&spec.cameras).map(|(k, c)| (k.to_string(), c.clone())).collect(), "observation/state")
            }
        };
        Ok(Self { cameras, state_key: state_key.into(), prompt_key: "prompt".into(), rotate_180: false, resize: true })
    }

    /// Reads a TOML file with the fields of [`ServeConfig`].
    pub fn read(path: &Path) -> anyhow::Result<Self> {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        toml::from_str(&text).with_context(|| format!("{}: not a serve config", path.display()))
    }

    /// Every checkpoint camera is fed by exactly one request key.
    pub fn validate(&self, spec: &DatasetSpec) -> anyhow::Result<()> {
        for (key, feature) in &self.cameras {
            ensure!(
                spec.cameras.contains(feature),
                "serve config: cameras.\"{key}\" = \"{feature}\" is not a camera of the checkpoint ({})",
                spec.cameras.join(", ")
            );
        }
        for feature in &spec.cameras {
            let n = self.cameras.values().filter(|f| *f == feature).count();
            ensure!(n == 1, "serve config: camera '{feature}' is fed by {n} request keys (needs exactly one)");
        }
        for key in [&self.state_key, &self.prompt_key] {
            ensure!(!self.cameras.contains_key(key), "serve config: '{key}' is both a camera and the state/prompt key");
        }
        ensure!(self.state_key != self.prompt_key, "serve config: state_key and prompt_key are both '{}'", self.state_key);
        Ok(())
    }

    /// The request key feeding camera `feature` (present after [`ServeConfig::validate`]).
    pub fn request_key(&self, feature: &str) -> &str {
        self.cameras.iter().find(|(_, f)| *f == feature).map(|(k, _)| k.as_str()).expect("validated serve config")
    }
}

type EmbedJob = (String, mpsc::Sender<anyhow::Result<Vec<f32>>>);

/// Task embeddings: the checkpoint's table for training tasks, the frozen text encoder (on its own
/// thread, embedded once and cached) for new prompts.
struct Prompts {
    known: Mutex<HashMap<String, Vec<f32>>>,
    encoder: mpsc::Sender<EmbedJob>,
}

impl Prompts {
    fn new(tasks: &[String], table: &Tensor, cfg: &TextConfig) -> anyhow::Result<Self> {
        let rows = table.to_vec2::<f32>()?;
        let known = tasks.iter().cloned().zip(rows).collect();
        let (tx, rx) = mpsc::channel::<EmbedJob>();
        let (ready_tx, ready_rx) = mpsc::channel();
        let cfg = cfg.clone();
        std::thread::Builder::new().name("lafm-text".into()).spawn(move || {
            let enc = match text::build(&cfg) {
                Ok(e) => e,
                Err(e) => {
                    let _ = ready_tx.send(Err(e));
                    return;
                }
            };
            let _ = ready_tx.send(Ok(()));
            for (t, reply) in rx {
                let _ = reply.send(enc.embed(std::slice::from_ref(&t)).map(|mut v| v.remove(0)));
            }
        })?;
        ready_rx.recv().context("text encoder thread died")?.context("loading the text encoder for new prompts")?;
        Ok(Self { known: Mutex::new(known), encoder: tx })
    }

    fn embedding(&self, prompt: &str) -> anyhow::Result<Vec<f32>> {
        if let Some(e) = self.known.lock().unwrap().get(prompt) {
            return Ok(e.clone());
        }
        let (tx, rx) = mpsc::channel();
        self.encoder.send((prompt.to_string(), tx)).ok().context("text encoder thread stopped")?;
        let e = rx.recv().context("text encoder thread stopped")?.with_context(|| format!("embedding prompt '{prompt}'"))?;
        self.known.lock().unwrap().insert(prompt.to_string(), e.clone());
        Ok(e)
    }
}

/// What samples the actions: a flow policy with its prompt embeddings, or ACT (which ignores the prompt).
enum Runner {
    Flow {
        policy: Policy,
        prompts: Prompts,
        /// Euler denoising steps per chunk.
        steps: usize,
        /// Real-time chunking (`--rtc`), with the control rate that turns a measured inference time
        /// into a delay when a request names none.
        rtc: Option<(RtcConfig, Option<f64>)>,
        /// `--code K`: every request's latent action, unless the request names one.
        code: Option<u32>,
    },
    Act {
        act: Act,
        /// Temporal ensembling coefficient (ACT paper Alg. 2): one averaged action per request.
        temporal_ensemble: Option<f64>,
    },
}

/// A policy ready to answer requests; shared by all connections.
pub struct Model {
    runner: Runner,
    pub serve: ServeConfig,
}

/// One connection's state: its noise stream, with temporal ensembling the episode's chunks, and
/// for real-time chunking the last chunk (normalised) and how long it took.
pub struct Session {
    rng: ChaCha8Rng,
    ensembler: Option<TemporalEnsembler>,
    prev: Option<Tensor>,
    last_infer_s: Option<f64>,
}

impl Session {
    /// Forgets the episode (openpi's episode_start / episode_end control messages).
    pub fn reset(&mut self) {
        if let Some(e) = &mut self.ensembler {
            e.reset();
        }
        self.prev = None;
    }
}

/// One reply: the actions [action_horizon * A] in the dataset's units, the latent action that
/// selected the prior (lafm) or conditioned the decoder (fm_lac), and the real-time chunking step
/// taken (executed s, delay d) when the chunk was guided.
#[derive(Debug)]
pub struct Answer {
    pub actions: Vec<f32>,
    pub code: Option<u32>,
    pub rtc: Option<(usize, usize)>,
}

impl Model {
    pub fn new(policy: Policy, text_table: &Tensor, text: &TextConfig, serve: ServeConfig, steps: usize) -> anyhow::Result<Self> {
        ensure!(steps > 0, "--steps must be >= 1");
        serve.validate(&policy.spec)?;
        let prompts = Prompts::new(&policy.spec.tasks, text_table, text)?;
        Ok(Self { runner: Runner::Flow { policy, prompts, steps, rtc: None, code: None }, serve })
    }

    /// ACT, with temporal ensembling when `temporal_ensemble` (else the checkpoint's
    /// `temporal_ensemble_coeff`) is set.
    pub fn new_act(loaded: LoadedAct, serve: ServeConfig, temporal_ensemble: Option<f64>) -> anyhow::Result<Self> {
        serve.validate(&loaded.spec)?;
        let temporal_ensemble = temporal_ensemble.or(loaded.cfg.temporal_ensemble_coeff);
        if let Some(c) = temporal_ensemble {
            ensure!(c.is_finite(), "--temporal-ensemble {c}: the coefficient must be a finite number");
        }
        Ok(Self { runner: Runner::Act { act: loaded.act, temporal_ensemble }, serve })
    }

    /// Any checkpoint [`Checkpoint::load`] reads, with `config` (a file), else `<checkpoint>/serve.toml`
    /// when present, else `mapping`; `temporal_ensemble` is for ACT only.
    pub fn load(
        path: &Path,
        config: Option<&Path>,
        mapping: Mapping,
        steps: usize,
        temporal_ensemble: Option<f64>,
    ) -> anyhow::Result<Self> {
        let ckpt = Checkpoint::load(path, &Device::Cpu)?;
        let beside = ckpt.dir().join("serve.toml");
        let spec = match &ckpt {
            Checkpoint::Flow(l) => &l.meta.spec,
            Checkpoint::Act(a) => &a.spec,
        };
        let serve = match config {
            Some(file) => ServeConfig::read(file)?,
            None if beside.is_file() => ServeConfig::read(&beside)?,
            None => ServeConfig::preset(mapping, spec)?,
        };
        match ckpt {
            Checkpoint::Flow(l) => {
                if let Some(c) = temporal_ensemble {
                    bail!(
                        "--temporal-ensemble {c}: temporal ensembling is for ACT checkpoints; {} is a {} policy",
                        l.dir.display(),
                        l.meta.config.method.name()
                    );
                }
                Self::new(l.policy, &l.text_table, &l.meta.config.model.text, serve, steps)
            }
            Checkpoint::Act(a) => Self::new_act(a, serve, temporal_ensemble),
        }
    }

    /// The code choice at inference (`--code-infer`); flow policies only.
    pub fn set_code_infer(&mut self, c: CodeInfer) -> anyhow::Result<()> {
        match &mut self.runner {
            Runner::Flow { policy, .. } => {
                policy.cfg.code_infer = c;
                Ok(())
            }
            Runner::Act { .. } => bail!("--code-infer: ACT has no latent-action code (flow policies only)"),
        }
    }

    /// Real-time chunking for every request that says what ran since the previous chunk
    /// (`rtc_executed`); `control_hz` estimates the delay from the inference time when a request
    /// gives none. Flow policies only.
    pub fn set_rtc(&mut self, cfg: RtcConfig, control_hz: Option<f64>) -> anyhow::Result<()> {
        ensure!(cfg.beta >= 0.0 && cfg.beta.is_finite(), "--rtc-beta must be a finite number >= 0, got {}", cfg.beta);
        if let Some(c) = cfg.clip {
            ensure!(c > 0.0, "--rtc-clip must be > 0, got {c}");
        }
        if let Some(hz) = control_hz {
            ensure!(hz > 0.0 && hz.is_finite(), "--control-hz must be > 0, got {hz}");
        }
        match &mut self.runner {
            Runner::Flow { rtc, .. } => {
                *rtc = Some((cfg, control_hz));
                Ok(())
            }
            Runner::Act { .. } => bail!("--rtc: ACT is not a flow policy (real-time chunking guides flow sampling)"),
        }
    }

    /// `--code K`: the latent action of every request that names none (lafm, fm_lac).
    pub fn set_code(&mut self, k: u32) -> anyhow::Result<()> {
        match &mut self.runner {
            Runner::Flow { policy, code, .. } => {
                let c = policy.classifier.as_ref().map(|_| policy.cfg.num_codes);
                let c =
                    c.with_context(|| format!("--code: a {} policy has no latent-action code (lafm, fm-lac)", policy.method.cli_name()))?;
                ensure!((k as usize) < c, "--code {k}: the policy has {c} codes (0..{})", c - 1);
                *code = Some(k);
                Ok(())
            }
            Runner::Act { .. } => bail!("--code: ACT has no latent-action code (lafm, fm-lac)"),
        }
    }

    pub fn method(&self) -> Method {
        match &self.runner {
            Runner::Flow { policy, .. } => policy.method,
            Runner::Act { .. } => Method::Act,
        }
    }

    pub fn spec(&self) -> &DatasetSpec {
        match &self.runner {
            Runner::Flow { policy, .. } => &policy.spec,
            Runner::Act { act, .. } => &act.spec,
        }
    }

    /// Steps per reply: the chunk, or 1 with temporal ensembling.
    pub fn action_horizon(&self) -> usize {
        match &self.runner {
            Runner::Act { temporal_ensemble: Some(_), .. } => 1,
            _ => self.spec().horizon,
        }
    }

    /// A connection's state; its noise stream is seeded with `seed`.
    pub fn session(&self, seed: u64) -> Session {
        let ensembler = match &self.runner {
            Runner::Act { temporal_ensemble: Some(c), act } => Some(TemporalEnsembler::new(*c, act.cfg.chunk_size)),
            _ => None,
        };
        Session { rng: ChaCha8Rng::seed_from_u64(seed), ensembler, prev: None, last_infer_s: None }
    }

    /// The metadata map sent on connect.
    pub fn metadata(&self) -> rmpv::Value {
        use rmpv::Value;
        let spec = self.spec();
        let strs = |v: &[String]| Value::Array(v.iter().map(|s| Value::from(s.as_str())).collect());
        let keys: Vec<String> = spec.cameras.iter().map(|c| self.serve.request_key(c).to_string()).collect();
        let mut entries = vec![
            ("server", Value::from("lafm")),
            ("version", Value::from(env!("CARGO_PKG_VERSION"))),
            ("method", Value::from(self.method().name())),
            ("action_horizon", Value::from(self.action_horizon() as u64)),
            ("action_dim", Value::from(spec.action_dim as u64)),
            ("state_dim", Value::from(spec.state_dim as u64)),
            ("image_size", Value::from(spec.image_size as u64)),
            ("image_keys", strs(&keys)),
            ("camera_features", strs(&spec.cameras)),
            ("state_key", Value::from(self.serve.state_key.as_str())),
            ("prompt_key", Value::from(self.serve.prompt_key.as_str())),
            ("rotate_180", Value::Boolean(self.serve.rotate_180)),
            ("tasks", strs(&spec.tasks)),
            ("normalized", Value::Boolean(spec.norm.is_some())),
        ];
        match &self.runner {
            Runner::Flow { steps, rtc, code, .. } => {
                entries.push(("denoising_steps", Value::from(*steps as u64)));
                entries.push(("latent_code", code.map_or(Value::Nil, |k| Value::from(k as u64))));
                let rtc = rtc.map_or(Value::Nil, |(c, hz)| {
                    protocol::str_map(vec![
                        ("beta", Value::F64(c.beta)),
                        ("schedule", Value::from(if c.schedule == rtc::Schedule::Exp { "exp" } else { "linear" })),
                        ("jacobian", Value::Boolean(c.jacobian)),
                        ("clip", c.clip.map_or(Value::Nil, Value::F64)),
                        ("control_hz", hz.map_or(Value::Nil, Value::F64)),
                    ])
                });
                entries.push(("rtc", rtc));
                let keys = [protocol::LATENT_CODE, protocol::RTC_EXECUTED, protocol::RTC_DELAY];
                entries.push(("optional_keys", Value::Array(keys.iter().map(|&k| Value::from(k)).collect())));
            }
            Runner::Act { temporal_ensemble, .. } => entries.push(("temporal_ensemble", temporal_ensemble.map_or(Value::Nil, Value::F64))),
        }
        protocol::str_map(entries)
    }

    /// HWC uint8 → optional 180° rotation → CHW f32 in [0, 1] at `image_size`, resized as training
    /// resizes dataset frames ([`Rgb::to_chw`]).
    fn image(&self, im: &RawImage) -> anyhow::Result<Vec<f32>> {
        let s = self.spec().image_size;
        ensure!(im.data.len() == im.height * im.width * 3, "image of {}x{} holds {} bytes", im.height, im.width, im.data.len());
        if (im.height, im.width) != (s, s) && !self.serve.resize {
            bail!("image is {}x{}, the model takes {s}x{s} and the serve config has resize = false", im.height, im.width);
        }
        let mut data = im.data.clone();
        if self.serve.rotate_180 {
            data = data.chunks_exact(3).rev().flatten().copied().collect();
        }
        Ok(Rgb { width: im.width, height: im.height, data }.to_chw(s, None))
    }

    /// The answer to a decoded request.
    pub fn answer(&self, req: &Request, session: &mut Session) -> anyhow::Result<Answer> {
        let spec = self.spec();
        let dev = Device::Cpu;
        let s = spec.image_size;
        let images =
            req.images.iter().map(|im| Ok(Tensor::from_vec(self.image(im)?, (1, 3, s, s), &dev)?)).collect::<anyhow::Result<Vec<_>>>()?;
        let mut state = req.state.clone();
        if let Some(n) = &spec.norm {
            n.state.normalize(n.mode, &mut state);
        }
        let state = Tensor::from_vec(state, (1, spec.state_dim), &dev)?;
        let (actions, code, guided) = match &self.runner {
            Runner::Flow { policy, prompts, steps, rtc, code } => {
                let fixed = self.fixed_code(policy, &req.extra, *code)?;
                let plan = self.rtc_step(&req.extra, rtc.as_ref(), session)?;
                let text = prompts.embedding(&req.prompt)?;
                let dim = text.len();
                let obs = Observation { images, state, text: Tensor::from_vec(text, (1, dim), &dev)? };
                let noise = policy.draw_noise(&mut session.rng, 1, &dev)?;
                let t0 = std::time::Instant::now();
                let cond = policy.condition(&obs, noise.code_u.as_deref(), fixed.as_ref().map(std::slice::from_ref))?;
                let eps = policy.source_of(&cond, &noise.zeta)?;
                let guided = match (plan, &session.prev, rtc) {
                    (Some((s, d)), Some(prev), Some((cfg, _))) => {
                        let y = rtc::shift(prev, s)?;
                        let w = rtc::prefix_weights(spec.horizon, s, d, cfg.schedule);
                        let sigma = policy.source_std(&cond)?;
                        Some((rtc::euler(policy, &cond, &eps, *steps, &rtc::Guide { y: &y, w: &w, sigma: sigma.as_ref() }, cfg)?, (s, d)))
                    }
                    _ => None,
                };
                let (chunk, step) = match guided {
                    Some((c, step)) => (c, Some(step)),
                    None => (flow::euler(&eps, *steps, false, |x, tau| policy.velocity(&cond, x, tau))?.0, None),
                };
                session.last_infer_s = Some(t0.elapsed().as_secs_f64());
                if rtc.is_some() {
                    session.prev = Some(chunk.clone());
                }
                let code = cond.code.map(|k| k.to_vec1::<u32>().map(|v| v[0])).transpose()?;
                (chunk, code, step)
            }
            Runner::Act { act, .. } => {
                if req.extra != Extra::default() {
                    return Err(Recoverable("latent_code / rtc_* keys: ACT has neither a latent code nor flow sampling".into()).into());
                }
                let obs = Observation { images, state, text: Tensor::zeros((1, 1), candle_core::DType::F32, &dev)? };
                let chunk = act.sample(&obs)?;
                (if let Some(e) = &mut session.ensembler { e.update(&chunk)? } else { chunk }, None, None)
            }
        };
        let mut actions = actions.flatten_all()?.to_vec1::<f32>()?;
        if let Some(n) = &spec.norm {
            n.action.unnormalize(n.mode, &mut actions);
        }
        Ok(Answer { actions, code, rtc: guided })
    }

    /// The request's `latent_code`, else the server's `--code`, checked against the policy's codes.
    fn fixed_code(&self, policy: &Policy, extra: &Extra, server: Option<u32>) -> anyhow::Result<Option<u32>> {
        let Some(k) = extra.latent_code.or(server.map(u64::from)) else { return Ok(None) };
        let Some(_) = &policy.classifier else {
            return Err(Recoverable(format!(
                "'{}': a {} policy has no latent-action code",
                protocol::LATENT_CODE,
                policy.method.cli_name()
            ))
            .into());
        };
        let c = policy.cfg.num_codes as u64;
        if k >= c {
            return Err(Recoverable(format!("'{}': code {k} is out of range 0..{}", protocol::LATENT_CODE, c - 1)).into());
        }
        Ok(Some(k as u32))
    }

    /// (s, d) of a guided chunk: `rtc_executed` and `rtc_delay` (or the delay estimated from the
    /// last inference time and `--control-hz`), checked against the horizon; None for plain sampling
    /// (no `--rtc`, no `rtc_executed`, or no previous chunk in this episode).
    fn rtc_step(&self, extra: &Extra, rtc: Option<&(RtcConfig, Option<f64>)>, session: &Session) -> anyhow::Result<Option<(usize, usize)>> {
        let h = self.spec().horizon as u64;
        let bad = |m: String| -> anyhow::Error { Recoverable(m).into() };
        let Some((_, hz)) = rtc else {
            if extra.rtc_executed.is_some() || extra.rtc_delay.is_some() {
                return Err(bad("rtc_executed / rtc_delay: this server runs without real-time chunking (lafm serve --rtc)".into()));
            }
            return Ok(None);
        };
        let Some(s) = extra.rtc_executed else {
            if extra.rtc_delay.is_some() {
                return Err(bad("rtc_delay needs rtc_executed (the actions run since the previous chunk)".into()));
            }
            return Ok(None);
        };
        if s > h {
            return Err(bad(format!("rtc_executed {s} is larger than the horizon H = {h}")));
        }
        let d = match (extra.rtc_delay, hz, session.last_infer_s) {
            (Some(d), _, _) => d,
            (None, Some(hz), Some(t)) => (t * hz).ceil() as u64,
            (None, _, _) => 0,
        };
        if d + s > h {
            return Err(bad(format!(
                "rtc_delay {d} + rtc_executed {s} exceed the horizon H = {h}: the previous chunk has no action left for the delay"
            )));
        }
        Ok(session.prev.as_ref().map(|_| (s as usize, d as usize)))
    }

    /// A request in this server's keys (what a client sends).
    pub fn request(&self, images: &[RawImage], state: &[f32], prompt: &str) -> rmpv::Value {
        let mut entries: Vec<(&str, rmpv::Value)> = self
            .spec()
            .cameras
            .iter()
            .zip(images)
            .map(|(c, im)| (self.serve.request_key(c), protocol::ndarray("|u1", &[im.height, im.width, 3], im.data.clone())))
            .collect();
        entries.push((&self.serve.state_key, protocol::f32_array(&[state.len()], state)));
        entries.push((&self.serve.prompt_key, rmpv::Value::from(prompt)));
        protocol::str_map(entries)
    }

    /// Decodes one request and answers it.
    pub fn handle(&self, bytes: &[u8], session: &mut Session) -> anyhow::Result<Answer> {
        let req = protocol::parse_request(bytes, &self.serve, self.spec())?;
        self.answer(&req, session)
    }
}
