//! ResNet18 against torchvision (tools/reference/resnet_reference.py): weights from a formula both
//! sides compute, features in eval and train mode, running statistics, every gradient; and the
//! torchvision weight loader (.pth and .safetensors, strict keys).

mod common;
mod formula;

use std::collections::{BTreeSet, HashMap};

use common::{assert_close, fixtures};
use formula::formula;

use candle_core::{DType, Device, Tensor};
use lafm::nn::{Builder, Ctx, Streams, VarStore, read_safetensors, read_state_dict};
use lafm::policy::backbone::ImageBackbone;
use lafm::policy::resnet::{ResNet18, load_torchvision};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn build_in(frozen: bool, dtype: DType) -> (VarStore, ResNet18) {
    let mut vs = VarStore::default();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let net = ResNet18::new(&mut Builder::new(&mut vs, &mut rng, Device::Cpu, dtype), 64, frozen).unwrap();
    (vs, net)
}

fn build(frozen: bool) -> (VarStore, ResNet18) {
    build_in(frozen, DType::F32)
}

fn set_formula(vs: &VarStore) {
    let weights: HashMap<String, Tensor> = vs.tensors().iter().map(|(k, v)| (k.clone(), formula(k, v.dims()))).collect();
    vs.assign(&weights).unwrap();
}

#[test]
fn resnet18_matches_torchvision() {
    let t = read_safetensors(&fixtures().join("resnet18_reference.safetensors")).unwrap();
    let (vs, net) = build(false);
    let names: BTreeSet<String> = vs.iter().chain(vs.buffers()).map(|(k, _)| k.clone()).collect();
    let want: BTreeSet<String> =
        t.keys().filter_map(|k| k.strip_prefix("after.").or_else(|| k.strip_prefix("gradnorm."))).map(String::from).collect();
    assert_eq!(names, want, "state-dict names differ from torchvision's (minus fc)");
    set_formula(&vs);

    let x = &t["input.images"];
    let eval = net.forward(x, &mut Ctx::eval()).unwrap();
    assert_close("eval features", &eval, &t["out.eval"]);
    assert_eq!(net.num_tokens(), 4);

    let y = net.forward(x, &mut Ctx::train(&mut Streams::new(0, 0, 0, 0))).unwrap();
    assert_close("train features", &y, &t["out.train"]);
    for (name, buf) in vs.buffers() {
        assert_close(&format!("running {name}"), buf.as_tensor(), &t[&format!("after.{name}")]);
    }

    // Gradients in float64 on both sides (see resnet_reference.py).
    let (vs, net) = build_in(false, DType::F64);
    set_formula(&vs);
    let f64_of = |k: &str| t[k].to_dtype(DType::F64).unwrap();
    let y = net.forward(&f64_of("input.images"), &mut Ctx::train(&mut Streams::new(0, 0, 0, 0))).unwrap();
    let grads = y.mul(&f64_of("input.r")).unwrap().sum_all().unwrap().backward().unwrap();
    for (name, var) in vs.iter() {
        let g = grads
            .get(var.as_tensor())
            .unwrap_or_else(|| panic!("{name}: no gradient"))
            .to_dtype(DType::F32)
            .unwrap()
            .flatten_all()
            .unwrap();
        let norm = g.sqr().unwrap().sum_all().unwrap().sqrt().unwrap().reshape(1).unwrap();
        assert_close(&format!("grad norm {name}"), &norm, &t[&format!("gradnorm.{name}")]);
        let first = g.narrow(0, 0, g.elem_count().min(32)).unwrap();
        // Relative to the whole gradient's scale: a few leading entries can be near zero.
        let want = &t[&format!("grad32.{name}")];
        let scale = t[&format!("gradnorm.{name}")].to_vec1::<f32>().unwrap()[0] as f64 / (g.elem_count() as f64).sqrt();
        let diff = (first - want).unwrap().abs().unwrap().max_all().unwrap().to_scalar::<f32>().unwrap() as f64;
        let top = want.abs().unwrap().max_all().unwrap().to_scalar::<f32>().unwrap() as f64;
        assert!(diff <= 1e-4 * top.max(scale), "grad {name}[..32]: max diff {diff:e} vs scale {:e}", top.max(scale));
    }
}

/// The fixture must tell same-shaped layers apart: with `layer1.0.conv2` and `layer1.1.conv1`
/// (both [64, 64, 3, 3]) swapped, the eval features must no longer match torchvision's.
#[test]
fn fixture_detects_swapped_same_shape_layers() {
    let t = read_safetensors(&fixtures().join("resnet18_reference.safetensors")).unwrap();
    let (vs, net) = build(false);
    set_formula(&vs);
    let (a, b) = ("layer1.0.conv2.weight", "layer1.1.conv1.weight");
    let (ta, tb) = (vs.get(a).unwrap().as_tensor().copy().unwrap(), vs.get(b).unwrap().as_tensor().copy().unwrap());
    vs.get(a).unwrap().set(&tb).unwrap();
    vs.get(b).unwrap().set(&ta).unwrap();
    let eval = net.forward(&t["input.images"], &mut Ctx::eval()).unwrap();
    let want = &t["out.eval"];
    let diff = (eval - want).unwrap().abs().unwrap().max_all().unwrap().to_scalar::<f32>().unwrap();
    let scale = want.abs().unwrap().max_all().unwrap().to_scalar::<f32>().unwrap();
    assert!(diff > 1e-2 * scale, "swapping {a} and {b} went unnoticed: max diff {diff:e} vs scale {scale:e}");
}

#[test]
fn frozen_batch_norm_uses_running_statistics_and_trains_no_bn_parameter() {
    let (vs, net) = build(true);
    assert!(vs.iter().all(|(k, _)| !k.contains("bn") && !k.contains("downsample.1")), "BN affine parameters must be buffers");
    assert_eq!(vs.len(), 20, "only the 20 convolutions are trainable");
    let x = Tensor::rand(0f32, 1f32, (2, 3, 64, 64), &Device::Cpu).unwrap();
    let before = vs.tensors();
    let train = net.forward(&x, &mut Ctx::train(&mut Streams::new(0, 0, 0, 0))).unwrap();
    let eval = net.forward(&x, &mut Ctx::eval()).unwrap();
    assert_close("frozen train == eval", &train, &eval);
    for (k, v) in vs.buffers() {
        let same = v.as_tensor().to_dtype(DType::F64).unwrap().eq(&before[k].to_dtype(DType::F64).unwrap()).unwrap();
        assert_eq!(same.to_dtype(DType::F32).unwrap().mean_all().unwrap().to_scalar::<f32>().unwrap(), 1.0, "{k} changed");
    }
}

#[test]
fn pth_reader_and_strict_key_errors() {
    let path = fixtures().join("resnet18_partial.pth");
    let sd = read_state_dict(&path).unwrap();
    assert_eq!(sd.len(), 7);
    assert_close("bn1.weight from .pth", &sd["bn1.weight"], &formula("bn1.weight", &[64]));
    assert_eq!(sd["bn1.num_batches_tracked"].to_dtype(DType::I64).unwrap().to_scalar::<i64>().unwrap(), 3);
    let (vs, _) = build(false);
    let err = format!("{:#}", load_torchvision(&vs, &[String::new()], &path).unwrap_err());
    assert!(err.contains("resnet18_partial.pth"), "{err}");
    assert!(err.contains("conv1.weight: shape [64, 3, 3, 3] in file, model expects [64, 3, 7, 7]"), "{err}");
    assert!(err.contains("unexpected key layer9.bogus"), "{err}");
    assert!(err.contains("missing key layer4.1.bn2.running_var"), "{err}");
    assert!(!err.contains("fc."), "fc.* must be ignored: {err}");
    let missing = format!("{:#}", load_torchvision(&vs, &[String::new()], &fixtures().join("nope.pth")).unwrap_err());
    assert!(missing.contains("nope.pth: no such file"), "{missing}");
    let tmp = tempfile::tempdir().unwrap();
    let junk = tmp.path().join("junk.pth");
    std::fs::write(&junk, b"not a zip").unwrap();
    let e = format!("{:#}", load_torchvision(&vs, &[String::new()], &junk).unwrap_err());
    assert!(e.contains("junk.pth: not a readable PyTorch state dict"), "{e}");
}

#[test]
fn safetensors_weights_load_into_every_camera() {
    let (src, _) = build(false);
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("resnet18.safetensors");
    let mut sd = src.tensors();
    sd.insert("fc.weight".into(), Tensor::zeros((1000, 512), DType::F32, &Device::Cpu).unwrap());
    sd.insert("fc.bias".into(), Tensor::zeros(1000, DType::F32, &Device::Cpu).unwrap());
    candle_core::safetensors::save(&sd, &file).unwrap();

    let mut vs = VarStore::default();
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let mut b = Builder::new(&mut vs, &mut rng, Device::Cpu, DType::F32);
    for i in 0..2 {
        ResNet18::new(&mut b.pp(format!("image_encoders.{i}.backbone")), 64, false).unwrap();
    }
    let prefixes: Vec<String> = (0..2).map(|i| format!("image_encoders.{i}.backbone")).collect();
    load_torchvision(&vs, &prefixes, &file).unwrap();
    for (k, v) in vs.iter().chain(vs.buffers()) {
        let rel = k.split_once(".backbone.").unwrap().1;
        let diff = (v.as_tensor().to_dtype(DType::F64).unwrap() - sd[rel].to_dtype(DType::F64).unwrap()).unwrap();
        assert_eq!(diff.abs().unwrap().sum_all().unwrap().to_scalar::<f64>().unwrap(), 0.0, "{k}");
    }
}
