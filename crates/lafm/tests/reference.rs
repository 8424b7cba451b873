//! The policy against the PyTorch reference (tools/reference/policy_reference.py): same weights
//! loaded 1:1 by state-dict name, same inputs and noise → same losses, gradients, memory, sample.

mod common;

use std::collections::HashMap;

use common::{assert_close, fixtures};

use candle_core::{DType, Device, Tensor};
use lafm::data::{Batch, DatasetSpec, Observation};
use lafm::nn::{Ctx, VarStore, read_safetensors};
use lafm::policy::{Means, Noise, Policy, SampleNoise};
use lafm::policy::{Method, ModelConfig};
use serde::Deserialize;

#[derive(Deserialize)]
struct Case {
    method: Method,
    model: ModelConfig,
}

#[derive(Deserialize)]
struct RefConfig {
    spec: DatasetSpec,
    cases: HashMap<String, Case>,
}

fn run_case(name: &str, cfg: &RefConfig) {
    let case = &cfg.cases[name];
    let t = read_safetensors(&fixtures().join(format!("reference_{name}.safetensors"))).unwrap();
    let dev = Device::Cpu;
    let mut vs = VarStore::default();
    let policy = Policy::new(&mut vs, case.method, &case.model, &cfg.spec, 0, &dev).unwrap();
    let params: HashMap<String, Tensor> =
        t.iter().filter_map(|(k, v)| k.strip_prefix("param.").map(|n| (n.to_string(), v.clone()))).collect();
    vs.assign(&params).unwrap_or_else(|e| panic!("{name}: state dict does not map 1:1: {e:#}"));

    let obs = Observation {
        images: (0..cfg.spec.cameras.len()).map(|i| t[&format!("input.image{i}")].clone()).collect(),
        state: t["input.state"].clone(),
        text: t["input.text"].clone(),
    };
    let labels = t["input.labels"].to_dtype(DType::U32).unwrap();
    let batch = Batch {
        obs: obs.clone(),
        actions: t["input.actions"].clone(),
        action_is_pad: t["input.is_pad"].clone(),
        latent_action: Some(labels),
    };
    let noise = Noise { zeta: t["input.zeta"].clone(), tau: t["input.tau"].clone(), code_u: None };
    let mut ctx = Ctx::eval();

    let memory = policy.encoder.forward(&obs, &mut ctx).unwrap().memory;
    assert_close(&format!("{name} memory"), &memory, &t["out.memory"]);
    let losses = policy.loss(&batch, &noise, &Means::of(&batch).unwrap(), &mut ctx).unwrap();
    let scalar = |x: &Tensor| x.reshape(1).unwrap();
    assert_close(&format!("{name} fm"), &scalar(&losses.fm), &t["out.fm"]);
    assert_close(&format!("{name} total"), &scalar(&losses.total), &t["out.total"]);
    if let Some(ce) = &losses.ce {
        assert_close(&format!("{name} ce"), &scalar(ce), &t["out.ce"]);
        let logits = policy.classifier.as_ref().unwrap().forward(&memory.narrow(1, 0, 1).unwrap().squeeze(1).unwrap()).unwrap();
        assert_close(&format!("{name} logits"), &logits, &t["out.logits"]);
    }
    assert_eq!(losses.ce.is_some(), t.contains_key("out.ce"), "{name}: CE term presence");
    assert_eq!(losses.kl.is_some(), t.contains_key("out.kl"), "{name}: KL term presence");
    if let Some(kl) = &losses.kl {
        assert_close(&format!("{name} kl"), &scalar(kl), &t["out.kl"]);
    }

    let grads = losses.total.backward().unwrap();
    let mut checked = 0;
    for (pname, var) in vs.iter() {
        let want = &t[&format!("grad.{pname}")];
        let got = grads.get(var.as_tensor()).cloned().unwrap_or_else(|| want.zeros_like().unwrap());
        assert_close(&format!("{name} grad {pname}"), &got, want);
        checked += 1;
    }
    assert_eq!(checked, t.keys().filter(|k| k.starts_with("grad.")).count(), "{name}: gradient count");

    let sampled = policy.sample(&obs, &SampleNoise { zeta: noise.zeta.clone(), code_u: None }, 10, false).unwrap();
    assert_close(&format!("{name} sample"), &sampled.actions, &t["out.sample"]);
}

#[test]
fn matches_pytorch_reference() {
    let text = std::fs::read_to_string(fixtures().join("reference_config.json")).unwrap();
    let cfg: RefConfig = serde_json::from_str(&text).unwrap();
    for name in ["lafm", "lafm_chunk", "fm", "fm_lac"] {
        run_case(name, &cfg);
    }
}
