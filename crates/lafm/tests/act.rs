//! ACT against LeRobot 0.4.4's own `ACTPolicy` (tools/reference/act_reference.py): a checkpoint
//! LeRobot saved loads with `load_lerobot`; forward, loss terms, every gradient, the eval chunk
//! and the (un)normalisation match to 1e-4; temporal ensembling matches LeRobot's and a
//! hand-computed example; bad checkpoints are one error listing every problem.

mod common;
mod formula;

use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};

use candle_core::{DType, Device, Tensor};
use common::{assert_close, fixtures};
use formula::{formula, uniform};
use lafm::data::{Batch, DatasetSpec, NormMode, Observation};
use lafm::nn::{Builder, Ctx, Streams, VarStore, read_safetensors};
use lafm::policy::act::{self, Act, ActConfig, TemporalEnsembler, load_lerobot, sinusoidal_2d};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const BACKBONE: &str = "model.backbone.";

fn fixture_dir() -> PathBuf {
    fixtures().join("act_lerobot")
}

fn lerobot_checkpoint(dst: &Path) {
    common::lerobot_act_checkpoint(dst, formula);
}

fn reference() -> HashMap<String, Tensor> {
    read_safetensors(&fixture_dir().join("reference.safetensors")).unwrap()
}

/// Normalises `x` [.., dim] with `f` (state or action statistics of the checkpoint).
fn normalise(x: &Tensor, f: impl Fn(&mut [f32])) -> Tensor {
    let mut v = x.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    f(&mut v);
    Tensor::from_vec(v, x.dims(), &Device::Cpu).unwrap()
}

fn scalar(t: &Tensor) -> f64 {
    t.flatten_all().unwrap().to_dtype(DType::F64).unwrap().to_vec1::<f64>().unwrap()[0]
}

#[test]
fn lerobot_checkpoint_matches_lerobot_forward_loss_and_every_gradient() {
    let tmp = tempfile::tempdir().unwrap();
    lerobot_checkpoint(tmp.path());
    let t = reference();
    let loaded = load_lerobot(tmp.path(), &Device::Cpu).unwrap();
    let (spec, model) = (&loaded.spec, &loaded.act);
    assert_eq!(spec.cameras, ["observation.images.top"]);
    assert_eq!((spec.image_size, spec.state_dim, spec.action_dim, spec.horizon), (64, 39, 4, 10));
    assert_eq!((loaded.cfg.dim_model, loaded.cfg.latent_dim, loaded.cfg.n_decoder_layers, loaded.cfg.kl_weight), (32, 8, 2, 10.0));
    let norm = spec.norm.as_ref().unwrap();
    assert_eq!(norm.mode, NormMode::MeanStd);

    // LeRobot's preprocessor normalised state and actions; ours must agree.
    let state = normalise(&t["input.state"], |v| norm.state.normalize(norm.mode, v));
    let actions = normalise(&t["input.actions"], |v| norm.action.normalize(norm.mode, v));
    assert_close("normalised state", &state, &t["norm.state"]);
    assert_close("normalised actions", &actions, &t["norm.actions"]);

    let b = state.dim(0).unwrap();
    let obs =
        Observation { images: vec![t["input.images"].clone()], state, text: Tensor::zeros((b, 1), DType::F32, &Device::Cpu).unwrap() };
    let batch = Batch { obs: obs.clone(), actions, action_is_pad: t["input.action_is_pad"].clone(), latent_action: None };
    let mut streams = Streams::new(0, 0, 0, b);
    let mut ctx = Ctx::train(&mut streams);
    let out = model.forward(&batch, &t["noise.latent"], &mut ctx).unwrap();
    assert_close("train-mode actions", &out.actions, &t["out.actions"]);
    assert_close("mu", out.mu.as_ref().unwrap(), &t["out.mu"]);
    assert_close("log_sigma_x2", out.log_sigma_x2.as_ref().unwrap(), &t["out.log_sigma_x2"]);

    let losses = model.loss(&batch, &t["noise.latent"], 1.0, &mut ctx).unwrap();
    assert_close("l1", &losses.l1.reshape(1).unwrap(), &t["loss.l1"]);
    assert_close("kld", &losses.kl.reshape(1).unwrap(), &t["loss.kld"]);
    assert_close("total", &losses.total.reshape(1).unwrap(), &t["loss.total"]);

    // Every LeRobot parameter is ours (buffers aside) and its gradient matches.
    let ours: BTreeSet<String> = loaded.vs.iter().map(|(k, _)| k.clone()).collect();
    let theirs: BTreeSet<String> =
        t.keys().filter_map(|k| k.strip_prefix("grad.").or_else(|| k.strip_prefix("gradnorm."))).map(String::from).collect();
    assert_eq!(ours, theirs, "trainable parameters differ from LeRobot's named_parameters()");
    let grads = losses.total.backward().unwrap();
    // The backbone in float64 on both sides (LeRobot's float32 conv1 gradient is 5e-4 off its own
    // float64 one; see act_reference.py).
    let mut vs64 = VarStore::default();
    let mut rng64 = ChaCha8Rng::seed_from_u64(0);
    let model64 = Act::new(&mut Builder::new(&mut vs64, &mut rng64, Device::Cpu, DType::F64), &loaded.cfg, spec).unwrap();
    vs64.assign(&loaded.vs.tensors()).unwrap();
    let f64_of = |x: &Tensor| x.to_dtype(DType::F64).unwrap();
    let batch64 = Batch {
        obs: Observation { images: vec![f64_of(&batch.obs.images[0])], state: f64_of(&batch.obs.state), text: f64_of(&batch.obs.text) },
        actions: f64_of(&batch.actions),
        action_is_pad: f64_of(&batch.action_is_pad),
        latent_action: None,
    };
    let grads64 = model64.loss(&batch64, &f64_of(&t["noise.latent"]), 1.0, &mut ctx).unwrap().total.backward().unwrap();
    for (name, var) in loaded.vs.iter() {
        let g = grads.get(var.as_tensor()).unwrap_or_else(|| panic!("{name}: no gradient"));
        if !name.starts_with(BACKBONE) {
            let want = &t[&format!("grad.{name}")];
            let top = want.abs().unwrap().max_all().unwrap().to_scalar::<f32>().unwrap();
            if top < 1e-8 {
                // Exactly zero in exact arithmetic (the first decoder self-attention's in_proj:
                // see every_parameter_gets_a_nonzero_gradient); both sides must be rounding noise.
                let ours = g.abs().unwrap().max_all().unwrap().to_scalar::<f32>().unwrap();
                assert!(ours < 1e-8, "grad {name}: LeRobot's is zero (max {top:e}), ours has max {ours:e}");
            } else {
                assert_close(&format!("grad {name}"), g, want);
            }
            continue;
        }
        let flat = grads64.get(vs64.get(name).unwrap().as_tensor()).unwrap().flatten_all().unwrap();
        let norm = flat.sqr().unwrap().sum_all().unwrap().sqrt().unwrap().reshape(1).unwrap().to_dtype(DType::F32).unwrap();
        assert_close(&format!("grad norm {name}"), &norm, &t[&format!("gradnorm.{name}")]);
        let first = flat.narrow(0, 0, flat.elem_count().min(32)).unwrap().to_dtype(DType::F32).unwrap();
        let want = &t[&format!("grad32.{name}")];
        // Relative to the whole gradient's scale: a few leading entries can be near zero.
        let scale = scalar(&t[&format!("gradnorm.{name}")]) / (flat.elem_count() as f64).sqrt();
        let top = want.abs().unwrap().max_all().unwrap().to_scalar::<f32>().unwrap() as f64;
        let diff = (first - want).unwrap().abs().unwrap().max_all().unwrap().to_scalar::<f32>().unwrap() as f64;
        assert!(diff <= 1e-4 * top.max(scale), "grad {name}[..32]: max diff {diff:e} vs scale {:e}", top.max(scale));
        let values = flat.to_dtype(DType::F64).unwrap().to_vec1::<f64>().unwrap();
        let proj: f64 = values.iter().zip(uniform(&format!("proj.{name}"), values.len())).map(|(g, u)| g * u).sum();
        let want = scalar(&t[&format!("gradproj.{name}")]);
        let bound = 1e-4 * scalar(&t[&format!("gradnorm.{name}")]) * (values.len() as f64 / 3.0).sqrt();
        assert!((proj - want).abs() <= bound, "grad {name} projected: {proj:e} vs LeRobot {want:e} (bound {bound:e})");
    }

    // Eval: z = 0; then LeRobot's postprocessor un-normalises.
    let chunk = model.sample(&obs).unwrap();
    assert_close("eval chunk (normalised)", &chunk, &t["eval.actions_norm"]);
    let raw = normalise(&chunk, |v| norm.action.unnormalize(norm.mode, v));
    assert_close("eval chunk", &raw, &t["eval.actions"]);
}

#[test]
fn sine_positions_match_lerobot_on_a_non_square_map() {
    let t = reference();
    // ACTSinusoidalPositionEmbedding2d(16) of a [1, 7, 3, 2] map: [1, 32, 3, 2].
    let want = t["pos2d.3x2"].squeeze(0).unwrap().permute((1, 2, 0)).unwrap().reshape((6, 32)).unwrap();
    let got = Tensor::from_vec(sinusoidal_2d(3, 2, 32), (6, 32), &Device::Cpu).unwrap();
    assert_close("2-D sine positions", &got, &want);
}

#[test]
fn temporal_ensembling_matches_lerobot() {
    let t = reference();
    let coeff = scalar(&t["ensemble.coeff"]);
    let chunks = &t["ensemble.chunks"];
    let mut ens = TemporalEnsembler::new(coeff, chunks.dim(2).unwrap());
    for i in 0..chunks.dim(0).unwrap() {
        let got = ens.update(&chunks.get(i).unwrap()).unwrap();
        assert_close(&format!("ensembled action {i}"), &got, &t["ensemble.actions"].get(i).unwrap());
    }
}

#[test]
fn temporal_ensembling_hand_computed() {
    // coeff ln 2: weights 1, 1/2, 1/4 (oldest first), chunk 3, one 1-d action.
    let mut ens = TemporalEnsembler::new(std::f64::consts::LN_2, 3);
    let chunk = |v: [f32; 3]| Tensor::from_vec(v.to_vec(), (1, 3, 1), &Device::Cpu).unwrap();
    let step = |e: &mut TemporalEnsembler, v| e.update(&chunk(v)).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap()[0];
    assert_eq!(step(&mut ens, [1.0, 2.0, 3.0]), 1.0);
    // Step 1 was predicted as 2 (oldest) and 10: (2 + 10/2) / 1.5.
    assert!((step(&mut ens, [10.0, 20.0, 30.0]) - 7.0 / 1.5).abs() < 1e-5);
    // Step 2: 3, 20 and 100: (3 + 20/2 + 100/4) / 1.75.
    assert!((step(&mut ens, [100.0, 200.0, 300.0]) - 38.0 / 1.75).abs() < 1e-5);
    let e = format!("{}", ens.update(&Tensor::zeros((2, 3, 1), DType::F32, &Device::Cpu).unwrap()).unwrap_err());
    assert!(e.contains("reset between episodes"), "{e}");
    ens.reset();
    assert_eq!(step(&mut ens, [5.0, 6.0, 7.0]), 5.0);
    let e = format!("{}", ens.update(&Tensor::zeros((1, 4, 1), DType::F32, &Device::Cpu).unwrap()).unwrap_err());
    assert!(e.contains("chunk of 4 steps, expected 3"), "{e}");
}

fn tiny_spec(cameras: usize, image_size: usize) -> DatasetSpec {
    DatasetSpec {
        cameras: (0..cameras).map(|i| format!("observation.images.cam{i}")).collect(),
        image_size,
        state_dim: 5,
        action_dim: 3,
        horizon: 10,
        tasks: vec!["t".into()],
        num_labels: None,
        norm: None,
    }
}

fn random_batch(spec: &DatasetSpec, b: usize, seed: u64) -> Batch {
    let dev = Device::Cpu;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let s = spec.image_size;
    let images =
        spec.cameras.iter().map(|_| ((lafm::nn::randn(&mut rng, &[b, 3, s, s], &dev).unwrap() * 0.2).unwrap() + 0.5).unwrap()).collect();
    let mut pad = vec![0f32; b * spec.horizon];
    pad[spec.horizon - 2..spec.horizon].fill(1.0);
    Batch {
        obs: Observation {
            images,
            state: lafm::nn::randn(&mut rng, &[b, spec.state_dim], &dev).unwrap(),
            text: Tensor::zeros((b, 1), DType::F32, &dev).unwrap(),
        },
        actions: lafm::nn::randn(&mut rng, &[b, spec.horizon, spec.action_dim], &dev).unwrap(),
        action_is_pad: Tensor::from_vec(pad, (b, spec.horizon), &dev).unwrap(),
        latent_action: None,
    }
}

#[test]
fn every_parameter_gets_a_nonzero_gradient() {
    for pre_norm in [false, true] {
        let (mut cfg, _) = ActConfig::preset("tiny").unwrap();
        cfg.pre_norm = pre_norm;
        cfg.feedforward_activation = if pre_norm { act::Activation::Gelu } else { act::Activation::Relu };
        let spec = tiny_spec(2, 64);
        // Float64, so that an exact zero is told from rounding noise.
        let mut vs = VarStore::default();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let model = Act::new(&mut Builder::new(&mut vs, &mut rng, Device::Cpu, DType::F64), &cfg, &spec).unwrap();
        // Off torch's zero biases, so that only ACT's structural zeros remain (below).
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for (_, v) in vs.iter().filter(|(_, v)| v.rank() == 1) {
            let r = (lafm::nn::randn(&mut rng, v.dims(), &Device::Cpu).unwrap().to_dtype(DType::F64).unwrap() * 0.1).unwrap();
            v.set(&(v.as_tensor() + r).unwrap()).unwrap();
        }
        let b32 = random_batch(&spec, 2, 1);
        let f64_of = |x: &Tensor| x.to_dtype(DType::F64).unwrap();
        let batch = Batch {
            obs: Observation {
                images: b32.obs.images.iter().map(f64_of).collect(),
                state: f64_of(&b32.obs.state),
                text: f64_of(&b32.obs.text),
            },
            actions: f64_of(&b32.actions),
            action_is_pad: f64_of(&b32.action_is_pad),
            latent_action: None,
        };
        let mut streams = Streams::new(2, 0, 0, 2);
        let noise = f64_of(&model.draw_noise(&mut streams, &Device::Cpu).unwrap());
        let losses = model.loss(&batch, &noise, 1.0, &mut Ctx::train(&mut streams)).unwrap();
        assert!(scalar(&losses.kl) > 0.0 && scalar(&losses.l1) > 0.0);
        let grads = losses.total.backward().unwrap();
        let mut dead = Vec::new();
        for (name, var) in vs.iter() {
            match grads.get(var.as_tensor()) {
                Some(g) if scalar(&g.abs().unwrap().max_all().unwrap()) > 1e-12 => {}
                _ => dead.push(name.clone()),
            }
        }
        // The decoder's queries enter as zeros (LeRobot and the original ACT), so in the first
        // decoder layer: post-norm, every value of its self-attention is the same vector and
        // `in_proj_weight` gets no gradient (q, k: the weights do not matter; v: times zero
        // inputs); pre-norm, `norm1` normalises zeros and its `weight` gets none.
        let structural = if pre_norm { "model.decoder.layers.0.norm1.weight" } else { "model.decoder.layers.0.self_attn.in_proj_weight" };
        assert_eq!(dead, [structural], "pre_norm {pre_norm}: parameters without a gradient");
        assert!(vs.iter().any(|(k, _)| k == "model.encoder.norm.weight") == pre_norm);
        assert!(vs.buffers().all(|(k, _)| k.starts_with(BACKBONE) || k == "model.vae_encoder_pos_enc"));
        assert!(vs.buffers().all(|(k, _)| !k.ends_with("num_batches_tracked")), "FrozenBatchNorm2d has no counter");
    }
}

#[test]
fn padded_steps_do_not_change_the_loss_or_the_posterior() {
    let (cfg, _) = ActConfig::preset("tiny").unwrap();
    let spec = tiny_spec(1, 32);
    let (_, model) = act::build(&cfg, &spec, &Device::Cpu, 3).unwrap();
    let batch = random_batch(&spec, 1, 4);
    let noise = Tensor::zeros((1, cfg.latent_dim), DType::F32, &Device::Cpu).unwrap();
    let mut streams = Streams::new(0, 0, 0, 1);
    let mut ctx = Ctx::train(&mut streams);
    let base = model.loss(&batch, &noise, 1.0, &mut ctx).unwrap();
    // Change the two padded steps' actions: masked out of the L1 and, as keys, of the CVAE encoder.
    let h = spec.horizon;
    let other =
        Tensor::cat(&[batch.actions.narrow(1, 0, h - 2).unwrap(), (batch.actions.narrow(1, h - 2, 2).unwrap() + 5.0).unwrap()], 1).unwrap();
    let changed = Batch { actions: other, obs: batch.obs.clone(), action_is_pad: batch.action_is_pad.clone(), latent_action: None };
    let after = model.loss(&changed, &noise, 1.0, &mut ctx).unwrap();
    assert!((scalar(&base.total) - scalar(&after.total)).abs() < 1e-6, "{} vs {}", scalar(&base.total), scalar(&after.total));
    // An un-padded step does change it.
    let moved = Batch {
        actions: (&batch.actions + 1.0).unwrap(),
        obs: batch.obs.clone(),
        action_is_pad: batch.action_is_pad.clone(),
        latent_action: None,
    };
    assert!((scalar(&base.total) - scalar(&model.loss(&moved, &noise, 1.0, &mut ctx).unwrap().total)).abs() > 1e-3);
}

#[test]
fn presets_and_config_errors() {
    let (paper, train) = ActConfig::preset("paper").unwrap();
    assert_eq!((paper.dim_model, paper.dim_feedforward, paper.n_heads), (512, 3200, 8));
    assert_eq!((paper.n_vae_encoder_layers, paper.n_encoder_layers, paper.n_decoder_layers), (4, 4, 1));
    assert_eq!((paper.dropout, paper.latent_dim, paper.kl_weight), (0.1, 32, 10.0));
    assert_eq!((train.batch_size, train.steps), (512, 200_000));
    let run = act::ActRunConfig::resolve("paper", None, &[]).unwrap();
    assert_eq!((run.train.lr, run.train.weight_decay, run.train.warmup_steps), (8e-5, 1e-2, 0));
    assert_eq!(run.train.schedule, lafm::train::Schedule::Constant, "no scheduler");
    // Same size as LeRobot's ACTPolicy of this config (act_reference.py counts it: "ACT (0.05B)").
    let meta: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(fixture_dir().join("meta.json")).unwrap()).unwrap();
    let mut spec = tiny_spec(1, 128);
    (spec.state_dim, spec.action_dim) = (39, 4);
    let (vs, _) = act::build(&paper, &spec, &Device::Cpu, 0).unwrap();
    assert_eq!(vs.num_elements() as u64, meta["paper_parameters"].as_u64().unwrap());
    let (tiny, _) = ActConfig::preset("tiny").unwrap();
    assert_eq!(tiny.chunk_size, 10, "the LAFM tiny preset's horizon");
    assert!(format!("{}", ActConfig::preset("huge").unwrap_err()).contains("known: tiny, paper"));

    let json = serde_json::to_string(&paper).unwrap();
    assert_eq!(serde_json::from_str::<ActConfig>(&json).unwrap(), paper);
    let extra = json.replacen('{', "{\"n_head\":8,", 1);
    assert!(serde_json::from_str::<ActConfig>(&extra).unwrap_err().to_string().contains("unknown field `n_head`"));

    let mut bad = paper.clone();
    (bad.n_heads, bad.dropout, bad.chunk_size) = (7, 1.5, 0);
    let e = format!("{}", bad.validate().unwrap_err());
    for part in ["multiple of n_heads (7)", "dropout (1.5)", "chunk_size must be > 0"] {
        assert!(e.contains(part), "{e}");
    }
    let e = format!("{}", act::build(&tiny, &DatasetSpec { horizon: 16, ..tiny_spec(1, 32) }, &Device::Cpu, 0).err().unwrap());
    assert!(e.contains("chunk_size (10) differs from the data horizon (16)"), "{e}");
}

#[test]
fn pretrained_backbone_weights_load_and_mismatches_are_one_error() {
    let (cfg, _) = ActConfig::preset("tiny").unwrap();
    let (vs, _) = act::build(&cfg, &tiny_spec(1, 32), &Device::Cpu, 0).unwrap();
    // A torchvision state dict: BN counters and fc, which FrozenBatchNorm2d / ACT do not use.
    let mut sd: HashMap<String, Tensor> =
        vs.tensors().into_iter().filter_map(|(k, v)| k.strip_prefix(BACKBONE).map(|r| (r.to_string(), formula(r, v.dims())))).collect();
    let bns: Vec<String> =
        sd.keys().filter(|k| k.ends_with("running_mean")).map(|k| k.replace("running_mean", "num_batches_tracked")).collect();
    for k in bns {
        sd.insert(k, Tensor::new(3i64, &Device::Cpu).unwrap());
    }
    sd.insert("fc.weight".into(), Tensor::zeros((1000, 512), DType::F32, &Device::Cpu).unwrap());
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("resnet18.safetensors");
    candle_core::safetensors::save(&sd, &file).unwrap();
    Act::load_backbone_weights(&vs, &file).unwrap();
    let got = vs.tensors()["model.backbone.layer2.0.downsample.1.running_var"].clone();
    assert_close("loaded backbone buffer", &got, &formula("layer2.0.downsample.1.running_var", &[128]));

    sd.remove("layer1.0.conv1.weight");
    sd.insert("layer9.x".into(), Tensor::zeros(2, DType::F32, &Device::Cpu).unwrap());
    candle_core::safetensors::save(&sd, &file).unwrap();
    let e = format!("{:#}", Act::load_backbone_weights(&vs, &file).unwrap_err());
    assert!(e.contains("missing key layer1.0.conv1.weight") && e.contains("unexpected key layer9.x"), "{e}");
}

/// Rewrites `config.json` of a checkpoint copy with `edit`.
fn edit_config(dir: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let path = dir.join("config.json");
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    edit(&mut v);
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
}

fn load_error(dir: &Path) -> String {
    format!("{:#}", load_lerobot(dir, &Device::Cpu).err().expect("loading should fail"))
}

#[test]
fn bad_lerobot_checkpoints_are_one_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    lerobot_checkpoint(dir);

    // Another policy type.
    edit_config(dir, |v| v["type"] = "diffusion".into());
    let e = load_error(dir);
    assert!(e.contains("config.json: policy type 'diffusion', not 'act'"), "{e}");
    edit_config(dir, |v| v["type"] = "act".into());

    // Missing, unexpected and mis-shaped keys, all in one error.
    let model = dir.join("model.safetensors");
    let good = read_safetensors(&model).unwrap();
    let mut sd = good.clone();
    sd.remove("model.decoder.norm.weight");
    sd.remove("model.backbone.layer3.1.bn2.running_var");
    sd.insert("model.encoder_env_state_input_proj.weight".into(), Tensor::zeros((32, 7), DType::F32, &Device::Cpu).unwrap());
    sd.insert("model.action_head.weight".into(), Tensor::zeros((5, 32), DType::F32, &Device::Cpu).unwrap());
    candle_core::safetensors::save(&sd, &model).unwrap();
    let e = load_error(dir);
    for part in [
        "model.safetensors: does not match the ACT of config.json",
        "missing key model.backbone.layer3.1.bn2.running_var",
        "missing key model.decoder.norm.weight",
        "unexpected key model.encoder_env_state_input_proj.weight",
        "model.action_head.weight: shape [5, 32] in file, model expects [4, 32]",
    ] {
        assert!(e.contains(part), "{part:?} not in: {e}");
    }
    candle_core::safetensors::save(&good, &model).unwrap();

    // ACT variants lafm does not implement, listed together.
    edit_config(dir, |v| {
        v["vision_backbone"] = "resnet34".into();
        v["input_features"]["observation.environment_state"] = serde_json::json!({"type": "ENV", "shape": [7]});
        v["feedforward_activation"] = "glu".into();
    });
    let e = load_error(dir);
    for part in ["unsupported ACT checkpoint", "vision_backbone 'resnet34'", "environment state", "feedforward_activation 'glu'"] {
        assert!(e.contains(part), "{part:?} not in: {e}");
    }
    lerobot_checkpoint(dir);

    // A missing config field names it.
    edit_config(dir, |v| {
        v.as_object_mut().unwrap().remove("dim_model");
    });
    let e = load_error(dir);
    assert!(e.contains("not a LeRobot ACTConfig") && e.contains("missing field `dim_model`"), "{e}");
    lerobot_checkpoint(dir);

    // Statistics: the processor files, and a missing statistic.
    std::fs::remove_file(dir.join("policy_postprocessor.json")).unwrap();
    let e = load_error(dir);
    assert!(e.contains("policy_postprocessor.json: missing"), "{e}");
    lerobot_checkpoint(dir);
    let stats = dir.join("policy_preprocessor_step_3_normalizer_processor.safetensors");
    let mut st = read_safetensors(&stats).unwrap();
    st.remove("observation.state.std");
    st.remove("observation.images.top.mean");
    candle_core::safetensors::save(&st, &stats).unwrap();
    let e = load_error(dir);
    assert!(e.contains("no observation.state.std") && e.contains("no observation.images.top.mean"), "{e}");

    let e = load_error(&dir.join("nope"));
    assert!(e.contains("nope/config.json: cannot read"), "{e}");
}

/// ACT small enough to train a few steps in seconds (dropout on, so resume must restore the RNG).
fn small_run(extra: &[&str]) -> Vec<String> {
    let mut o: Vec<String> = [
        "model.dim_model=32",
        "model.dim_feedforward=64",
        "model.n_encoder_layers=1",
        "model.n_vae_encoder_layers=1",
        "model.latent_dim=8",
        "model.dropout=0.1",
        "train.batch_size=4",
        "train.steps=6",
        "train.warmup_steps=2",
        "train.log_every=2",
        "train.checkpoint_every=3",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    o.extend(extra.iter().map(|s| s.to_string()));
    o
}

fn cli(args: &[String]) -> std::process::Output {
    let out = common::lafm_bin().args(args).output().unwrap();
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"), "{args:?} panicked");
    out
}

/// `lafm train --method act` with `small_run` overrides for `steps` steps into `out`.
fn cli_train(out: &Path, steps: usize) {
    let mut args: Vec<String> = ["train", "--method", "act", "--preset", "tiny", "--quiet", "--steps"].map(String::from).to_vec();
    args.extend([steps.to_string(), "--out".into(), out.display().to_string()]);
    for s in small_run(&[]) {
        args.extend(["--set".into(), s]);
    }
    let o = cli(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn act_trains_through_the_engine_and_resumes_bit_identically() {
    use lafm::train::Outcome;
    use std::sync::atomic::AtomicBool;
    let tmp = tempfile::tempdir().unwrap();
    let cfg = act::ActRunConfig::resolve("tiny", None, &small_run(&[])).unwrap();
    let (never, now) = (AtomicBool::new(false), AtomicBool::new(true));
    let full = tmp.path().join("full");
    assert_eq!(act::train::run(&cfg, &common::run_opts(&full, false, &never)).unwrap(), Outcome::Finished { step: 6 });
    // Interrupted after step 1 (a checkpoint), then resumed.
    let split = tmp.path().join("split");
    assert_eq!(act::train::run(&cfg, &common::run_opts(&split, false, &now)).unwrap(), Outcome::Interrupted { step: 1 });
    assert_eq!(act::train::run(&cfg, &common::run_opts(&split, true, &never)).unwrap(), Outcome::Finished { step: 6 });
    common::assert_same_weights(&full, &split);
    let lines = |run: &Path| std::fs::read_to_string(run.join("metrics.jsonl")).unwrap();
    let steps = |run: &Path| -> Vec<u64> {
        lines(run).lines().map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap()["step"].as_u64().unwrap()).collect()
    };
    assert_eq!(steps(&split), [2, 4, 6], "metrics continue without gaps or repeats");
    assert_eq!(steps(&full), [2, 4, 6]);
    let last: serde_json::Value = serde_json::from_str(lines(&full).lines().last().unwrap()).unwrap();
    assert_eq!(last["step"], 6);
    for key in ["loss", "l1", "kl", "grad_norm", "lr"] {
        assert!(last[key].as_f64().is_some_and(f64::is_finite), "metrics line lacks {key}: {last}");
    }
    // Training moved the weights.
    let init = act::build(&cfg.model.act, &act::load(&full, &Device::Cpu).unwrap().spec, &Device::Cpu, 0).unwrap().0;
    let trained = read_safetensors(&full.join("checkpoint/model.safetensors")).unwrap();
    let head = |t: &Tensor| t.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    assert_ne!(head(&trained["model.action_head.weight"]), head(&init.tensors()["model.action_head.weight"]));

    // The CLI: 2 steps, then --resume to 6 equals the uninterrupted in-process run; config.json
    // records the method; eval-offline reports ACT's L1 and no flow-only fields.
    let cut = tmp.path().join("cut");
    cli_train(&cut, 2);
    let meta: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(cut.join("checkpoint/config.json")).unwrap()).unwrap();
    assert_eq!((meta["kind"].as_str(), meta["config"]["method"].as_str()), (Some("lafm-act"), Some("act")));
    let o = cli(&["train", "--quiet", "--steps", "6", "--resume", &cut.display().to_string()].map(String::from));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    common::assert_same_weights(&full, &cut);
    let o = cli(&["train", "--method", "fm", "--resume", &cut.display().to_string()].map(String::from));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--method cannot change when resuming"), "{}", String::from_utf8_lossy(&o.stderr));

    let o = cli(&["eval-offline", "--json", "--batch-size", "64", "--checkpoint", &full.display().to_string()].map(String::from));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["method"], "act");
    assert!(r["samples"].as_u64().unwrap() > 0);
    let l1 = r["action_l1"].as_f64().unwrap();
    assert!(l1.is_finite() && l1 > 0.0, "{r}");
    for absent in ["transport_cost", "transport_cost_gaussian", "ce_accuracy", "denoising_steps"] {
        assert!(r.get(absent).is_none(), "ACT report has {absent}: {r}");
    }
    // The same number in-process, on the same split.
    let loaded = act::load(&full, &Device::Cpu).unwrap();
    let val = lafm::data::open(&cfg.dataset, lafm::data::Split::Val, 32, 10, &cfg.data).unwrap();
    let direct = lafm::eval::offline_act(&loaded, val.as_ref(), 7).unwrap();
    assert!((direct.action_l1 - l1).abs() < 1e-5, "{} vs {l1}", direct.action_l1);
    let o = cli(&["eval-offline", "--code-infer", "sample", "--checkpoint", &full.display().to_string()].map(String::from));
    assert!(String::from_utf8_lossy(&o.stderr).contains("ACT has no latent-action code"), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn act_run_config_errors_and_divergence() {
    let e = format!("{:#}", act::ActRunConfig::resolve("tiny", None, &["model.backbone.image_size=48".into()]).unwrap_err());
    assert!(e.contains("model.backbone.image_size (48) must be a multiple of 32"), "{e}");
    let e = format!("{:#}", act::ActRunConfig::resolve("tiny", None, &["model.n_heads=5".into()]).unwrap_err());
    assert!(e.contains("multiple of n_heads (5)"), "{e}");
    let e = format!("{:#}", act::ActRunConfig::resolve("tiny", None, &["method=\"lafm\"".into()]).unwrap_err());
    assert!(e.contains("method must be act"), "{e}");
    let e = format!("{:#}", lafm::policy::Config::resolve("tiny", None, &["method=\"act\"".into()]).unwrap_err());
    assert!(e.contains("lafm train --method act"), "{e}");
    // The same data override as the LAFM policy.
    let cfg = act::ActRunConfig::resolve("tiny", None, &["data.cameras=[\"observation.images.top\"]".into()]).unwrap();
    assert_eq!(cfg.data.cameras, ["observation.images.top"]);

    let tmp = tempfile::tempdir().unwrap();
    let never = std::sync::atomic::AtomicBool::new(false);
    let over = small_run(&["train.lr=1e12", "train.grad_clip=0", "train.warmup_steps=0", "train.steps=100", "train.checkpoint_every=1"]);
    let cfg = act::ActRunConfig::resolve("tiny", None, &over).unwrap();
    let e = format!("{:#}", act::train::run(&cfg, &common::run_opts(tmp.path(), false, &never)).unwrap_err());
    assert!(e.contains("ACT training diverged at step"), "{e}");
    assert!(act::load(tmp.path(), &Device::Cpu).is_ok(), "the last good checkpoint stays loadable");
}
