//! Frozen text encoders: BERT against sentence-transformers on the real all-MiniLM-L6-v2
//! (installed by tools/test-assets.sh; `.ci/run` sets LAFM_MINILM_DIR), a tiny random BERT folder
//! for padding, pooling, errors and the CLI, and proof that no text weight is trainable.

mod common;

use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};

use candle_core::{DType, Device, Tensor};
use lafm::data::{self, Split};
use lafm::nn::VarStore;
use lafm::policy::Config;
use lafm::policy::Policy;
use lafm::text::bert::BertText;
use lafm::text::{self, Pooling, TextConfig, TextEncoder};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn cosine(a: &[f32], b: &[f32]) -> f64 {
    let dot: f64 = a.iter().zip(b).map(|(x, y)| *x as f64 * *y as f64).sum();
    let n = |v: &[f32]| v.iter().map(|x| (*x as f64).powi(2)).sum::<f64>().sqrt();
    dot / (n(a) * n(b))
}

fn bert_cfg(path: &Path, dim: usize) -> TextConfig {
    TextConfig { kind: lafm::text::TextKind::Bert, dim, path: Some(path.to_path_buf()), pooling: None, normalize: None, cache: None }
}

#[test]
#[cfg_attr(not(feature = "test-assets"), ignore = "needs the all-MiniLM-L6-v2 folder in LAFM_MINILM_DIR: --features test-assets")]
fn minilm_matches_sentence_transformers() {
    let dir = common::asset("LAFM_MINILM_DIR", "tools/test-assets.sh");
    let fixture = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/minilm_reference.json");
    let want: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(fixture).unwrap()).unwrap();
    let texts: Vec<String> = serde_json::from_value(want["texts"].clone()).unwrap();
    let emb: Vec<Vec<f32>> = serde_json::from_value(want["embeddings"].clone()).unwrap();
    let enc = text::build(&bert_cfg(Path::new(&dir), 384)).unwrap();
    let batch = enc.embed(&texts).unwrap();
    for (i, t) in texts.iter().enumerate() {
        let c = cosine(&batch[i], &emb[i]);
        assert!(c >= 0.9999, "'{t}': cosine {c} vs sentence-transformers");
        let single = enc.embed(std::slice::from_ref(t)).unwrap();
        assert!(cosine(&single[0], &batch[i]) > 0.999999, "'{t}': padding changes the embedding");
        let norm = batch[i].iter().map(|x| x * x).sum::<f32>().sqrt();
        assert!((norm - 1.0).abs() < 1e-5, "Normalize module applies: norm {norm}");
    }
}

const VOCAB: [&str; 12] = ["[PAD]", "[UNK]", "[CLS]", "[SEP]", "pick", "up", "the", "red", "block", "open", "drawer", "##s"];

/// A BERT folder with random weights (keys under `bert.`, plus a pooler the loader skips).
fn tiny_bert(dir: &Path, hidden: usize) {
    let (layers, ff, heads, maxpos) = (2, 16, 2, 16);
    std::fs::create_dir_all(dir).unwrap();
    let config = serde_json::json!({
        "model_type": "bert", "vocab_size": VOCAB.len(), "hidden_size": hidden, "num_hidden_layers": layers,
        "num_attention_heads": heads, "intermediate_size": ff, "max_position_embeddings": maxpos,
        "type_vocab_size": 2, "layer_norm_eps": 1e-12, "hidden_act": "gelu", "position_embedding_type": "absolute"
    });
    std::fs::write(dir.join("config.json"), config.to_string()).unwrap();
    let vocab: serde_json::Map<String, serde_json::Value> = VOCAB.iter().enumerate().map(|(i, w)| (w.to_string(), i.into())).collect();
    let special = |t: &str| serde_json::json!({"SpecialToken": {"id": t, "type_id": 0}});
    let tok = serde_json::json!({
        "version": "1.0", "truncation": null, "padding": null,
        "added_tokens": VOCAB[..4].iter().enumerate().map(|(i, w)| serde_json::json!({"id": i, "content": w, "single_word": false, "lstrip": false, "rstrip": false, "normalized": false, "special": true})).collect::<Vec<_>>(),
        "normalizer": {"type": "BertNormalizer", "clean_text": true, "handle_chinese_chars": true, "strip_accents": null, "lowercase": true},
        "pre_tokenizer": {"type": "BertPreTokenizer"},
        "post_processor": {"type": "TemplateProcessing", "single": [special("[CLS]"), {"Sequence": {"id": "A", "type_id": 0}}, special("[SEP]")],
            "pair": [special("[CLS]"), {"Sequence": {"id": "A", "type_id": 0}}, special("[SEP]"), {"Sequence": {"id": "B", "type_id": 1}}, special("[SEP]")],
            "special_tokens": {"[CLS]": {"id": "[CLS]", "ids": [2], "tokens": ["[CLS]"]}, "[SEP]": {"id": "[SEP]", "ids": [3], "tokens": ["[SEP]"]}}},
        "decoder": {"type": "WordPiece", "prefix": "##", "cleanup": true},
        "model": {"type": "WordPiece", "unk_token": "[UNK]", "continuing_subword_prefix": "##", "max_input_chars_per_word": 100, "vocab": vocab}
    });
    std::fs::write(dir.join("tokenizer.json"), tok.to_string()).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut t = HashMap::new();
    let mut put = |name: String, shape: &[usize]| {
        let n: usize = shape.iter().product();
        let v: Vec<f32> = (0..n).map(|_| rng.random_range(-0.5..0.5)).collect();
        t.insert(format!("bert.{name}"), Tensor::from_vec(v, shape, &Device::Cpu).unwrap());
    };
    put("embeddings.word_embeddings.weight".into(), &[VOCAB.len(), hidden]);
    put("embeddings.position_embeddings.weight".into(), &[maxpos, hidden]);
    put("embeddings.token_type_embeddings.weight".into(), &[2, hidden]);
    put("pooler.dense.weight".into(), &[hidden, hidden]);
    let linear = |put: &mut dyn FnMut(String, &[usize]), name: String, i: usize, o: usize| {
        put(format!("{name}.weight"), &[o, i]);
        put(format!("{name}.bias"), &[o]);
    };
    for name in ["embeddings.LayerNorm".to_string()].into_iter().chain(
        (0..layers).flat_map(|l| [format!("encoder.layer.{l}.attention.output.LayerNorm"), format!("encoder.layer.{l}.output.LayerNorm")]),
    ) {
        put(format!("{name}.weight"), &[hidden]);
        put(format!("{name}.bias"), &[hidden]);
    }
    for l in 0..layers {
        let p = format!("encoder.layer.{l}");
        for n in ["attention.self.query", "attention.self.key", "attention.self.value", "attention.output.dense"] {
            linear(&mut put, format!("{p}.{n}"), hidden, hidden);
        }
        linear(&mut put, format!("{p}.intermediate.dense"), hidden, ff);
        linear(&mut put, format!("{p}.output.dense"), ff, hidden);
    }
    candle_core::safetensors::save(&t, dir.join("model.safetensors")).unwrap();
}

#[test]
fn tiny_bert_padding_pooling_and_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bert");
    tiny_bert(&dir, 8);
    let texts: Vec<String> = ["pick up the red block", "open the drawers", "the"].map(String::from).to_vec();
    let mean = BertText::load(&dir, None, None).unwrap();
    let batch = mean.embed(&texts).unwrap();
    for (i, t) in texts.iter().enumerate() {
        let one = mean.embed(std::slice::from_ref(t)).unwrap();
        let diff = one[0].iter().zip(&batch[i]).map(|(a, b)| (a - b).abs()).fold(0f32, f32::max);
        assert!(diff < 1e-5, "'{t}': padded batch differs from single by {diff}");
    }
    assert!(batch[0].iter().map(|x| x * x).sum::<f32>() > 1.01, "no Normalize module: raw mean pooling");
    let norm = BertText::load(&dir, Some(Pooling::Cls), Some(true)).unwrap();
    let cls = norm.embed(&texts).unwrap();
    assert!((cls[0].iter().map(|x| x * x).sum::<f32>() - 1.0).abs() < 1e-5);
    // "the" is [CLS] the [SEP] = ids 2 6 3: pooling by hand from the hidden states.
    let ids = Tensor::new(&[[2u32, 6, 3]], &Device::Cpu).unwrap();
    let h = mean.model.forward(&ids, &Tensor::ones((1, 3), DType::F32, &Device::Cpu).unwrap()).unwrap().squeeze(0).unwrap();
    let by_hand_mean = h.mean(0).unwrap().to_vec1::<f32>().unwrap();
    let first = h.get(0).unwrap().to_vec1::<f32>().unwrap();
    let n = first.iter().map(|x| x * x).sum::<f32>().sqrt();
    let by_hand_cls: Vec<f32> = first.iter().map(|x| x / n).collect();
    let close = |a: &[f32], b: &[f32]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-5);
    assert!(close(&batch[2], &by_hand_mean), "mean pooling");
    assert!(close(&cls[2], &by_hand_cls), "cls pooling + L2");
    assert_ne!(norm.identity(), mean.identity(), "settings are part of the cache key");
    assert!(mean.model.tensors().iter().all(|t| !t.is_variable()), "text weights must be plain tensors");
    assert_eq!(mean.model.tensors().len(), 3 + 2 + 2 * (4 * 2 + 2 * 2 + 2 * 2));

    let e = format!("{:#}", text::build(&bert_cfg(&dir, 16)).err().unwrap());
    assert!(e.contains("model.text.dim (16) does not match hidden_size 8"), "{e}");
    let mut sd = lafm::nn::read_safetensors(&dir.join("model.safetensors")).unwrap();
    sd.remove("bert.encoder.layer.1.output.dense.weight");
    sd.insert("bert.embeddings.word_embeddings.weight".into(), Tensor::zeros((3, 8), DType::F32, &Device::Cpu).unwrap());
    candle_core::safetensors::save(&sd, dir.join("model.safetensors")).unwrap();
    let e = format!("{:#}", BertText::load(&dir, None, None).err().unwrap());
    assert!(
        e.contains("missing key encoder.layer.1.output.dense.weight") && e.contains("embeddings.word_embeddings.weight: shape [3, 8]"),
        "{e}"
    );
    let e = format!("{:#}", BertText::load(&tmp.path().join("nope"), None, None).err().unwrap());
    assert!(e.contains("nope: no such folder"), "{e}");
}

#[test]
fn text_encoder_adds_no_trainable_parameter() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bert");
    tiny_bert(&dir, 8);
    let names = |kind: &str| {
        let mut o = vec!["model.text.dim=8".to_string(), format!("model.text.kind={kind}")];
        o.push(format!("model.text.path={}", toml::Value::String(dir.display().to_string())));
        let cfg = Config::resolve("tiny", None, &o).unwrap();
        let ds = data::open(&cfg.dataset, Split::Train, cfg.model.backbone.image_size, cfg.model.horizon, &cfg.data).unwrap();
        let table = text::embed_tasks(text::build(&cfg.model.text).unwrap().as_ref(), &ds.spec().tasks, None, &Device::Cpu).unwrap();
        assert_eq!(table.dims(), &[ds.spec().tasks.len(), 8]);
        let mut vs = VarStore::default();
        Policy::new(&mut vs, cfg.method, &cfg.model, ds.spec(), 0, &Device::Cpu).unwrap();
        vs.iter().map(|(k, _)| k.clone()).collect::<BTreeSet<_>>()
    };
    assert_eq!(names("bert"), names("hash"), "the BERT text encoder must not register parameters");
}

#[test]
fn cli_text_embed() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("bert");
    tiny_bert(&dir, 8);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_lafm"))
        .args([
            "text",
            "embed",
            "--model",
            &dir.display().to_string(),
            "--pooling",
            "cls",
            "pick up the red block",
            "open the drawer",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 2);
    assert_eq!(v[1]["text"], "open the drawer");
    assert_eq!(v[0]["embedding"].as_array().unwrap().len(), 8);
    let bad =
        std::process::Command::new(env!("CARGO_BIN_EXE_lafm")).args(["text", "embed", "--model", "/nonexistent", "x"]).output().unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("/nonexistent: no such folder") && !err.contains("panicked"), "{err}");
}

fn fixture_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join(name)
}

/// `a` matches `b` to cosine >= 0.9999 and max-abs 1e-4.
fn assert_matches(a: &[f32], b: &[f32], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: length");
    let c = cosine(a, b);
    let diff = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0f32, f32::max);
    assert!(c >= 0.9999 && diff <= 1e-4, "{what}: cosine {c}, max abs diff {diff}");
}

/// The tiny random ModernBERT folder and transformers' outputs (tools/reference/modernbert_reference.py).
#[test]
fn modernbert_matches_transformers() {
    let dir = fixture_path("tiny_modernbert");
    let want: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixture_path("modernbert_reference.json")).unwrap()).unwrap();
    let texts: Vec<String> = serde_json::from_value(want["texts"].clone()).unwrap();
    let lens: Vec<usize> = serde_json::from_value(want["lengths"].clone()).unwrap();
    assert!(lens.iter().any(|&n| n > 8), "one input is longer than the local window");
    let emb: Vec<Vec<f32>> = serde_json::from_value(want["embeddings"].clone()).unwrap();
    let enc = text::build(&bert_cfg(&dir, 64)).unwrap();
    let batch = enc.embed(&texts).unwrap();
    for (i, t) in texts.iter().enumerate() {
        assert_matches(&batch[i], &emb[i], &format!("'{t}' (batch) vs transformers"));
        let single = enc.embed(std::slice::from_ref(t)).unwrap();
        let diff = single[0].iter().zip(&batch[i]).map(|(a, b)| (a - b).abs()).fold(0f32, f32::max);
        assert!(diff < 1e-5, "'{t}': padded batch differs from single by {diff}");
    }

    let m = BertText::load(&dir, None, None).unwrap();
    let ids: Vec<u32> = serde_json::from_value(want["hidden_ids"].clone()).unwrap();
    let hidden: Vec<Vec<f32>> = serde_json::from_value(want["hidden"].clone()).unwrap();
    let n = ids.len();
    let h = m
        .model
        .forward(&Tensor::from_vec(ids, (1, n), &Device::Cpu).unwrap(), &Tensor::ones((1, n), DType::F32, &Device::Cpu).unwrap())
        .unwrap();
    let h = h.squeeze(0).unwrap().to_vec2::<f32>().unwrap();
    assert_eq!(h.len(), hidden.len());
    for (i, (a, b)) in h.iter().zip(&hidden).enumerate() {
        assert_matches(a, b, &format!("last hidden state, token {i}"));
    }
    assert!(m.model.tensors().iter().all(|t| !t.is_variable()), "text weights must be plain tensors");
    // tok emb + emb norm + final norm; per layer Wqkv, Wo, Wi, Wo, mlp_norm, attn_norm (not layer 0).
    assert_eq!(m.model.tensors().len(), 3 + 4 * 5 + 3);
}

/// The hub's checkpoint layout: keys under `model.` (ModernBertForMaskedLM) and the older config
/// keys (`global_attn_every_n_layers`, `global_rope_theta`, `local_rope_theta`); then errors.
#[test]
fn modernbert_hub_layout_and_errors() {
    let src = fixture_path("tiny_modernbert");
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("mb");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(src.join("tokenizer.json"), dir.join("tokenizer.json")).unwrap();
    let mut cfg: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(src.join("config.json")).unwrap()).unwrap();
    let obj = cfg.as_object_mut().unwrap();
    obj.remove("layer_types");
    obj.remove("rope_parameters");
    obj.insert("global_rope_theta".into(), 160000.0.into());
    obj.insert("local_rope_theta".into(), 10000.0.into());
    obj.insert("architectures".into(), serde_json::json!(["ModernBertForMaskedLM"]));
    std::fs::write(dir.join("config.json"), cfg.to_string()).unwrap();
    let mut sd: HashMap<String, Tensor> =
        lafm::nn::read_safetensors(&src.join("model.safetensors")).unwrap().into_iter().map(|(k, v)| (format!("model.{k}"), v)).collect();
    sd.insert("head.dense.weight".into(), Tensor::zeros((64, 64), DType::F32, &Device::Cpu).unwrap());
    candle_core::safetensors::save(&sd, dir.join("model.safetensors")).unwrap();

    let texts: Vec<String> = ["pick up the black bowl between the plate and the ramekin and place it on the plate", "turn on the stove"]
        .map(String::from)
        .to_vec();
    let a = BertText::load(&src, None, None).unwrap().embed(&texts).unwrap();
    let hub = BertText::load(&dir, None, None).unwrap();
    let b = hub.embed(&texts).unwrap();
    for (x, y) in a.iter().zip(&b) {
        assert_matches(x, y, "hub layout vs transformers 5 layout");
    }
    assert!(hub.identity().starts_with("modernbert:"), "{}", hub.identity());

    // The CLI on a ModernBERT folder.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_lafm"))
        .args(["text", "embed", "--model", &dir.display().to_string(), "turn on the stove", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let cli: Vec<f32> = serde_json::from_value(v[0]["embedding"].clone()).unwrap();
    assert_matches(&cli, &b[1], "CLI");

    let e = format!("{:#}", text::build(&bert_cfg(&dir, 32)).err().unwrap());
    assert!(e.contains("model.text.dim (32) does not match hidden_size 64"), "{e}");
    let write_cfg = |f: &dyn Fn(&mut serde_json::Map<String, serde_json::Value>)| {
        let mut c = cfg.clone();
        f(c.as_object_mut().unwrap());
        std::fs::write(dir.join("config.json"), c.to_string()).unwrap();
    };
    write_cfg(&|c| {
        c.insert("rope_parameters".into(), serde_json::json!({"full_attention": {"rope_type": "yarn", "rope_theta": 1.0}}));
    });
    let e = format!("{:#}", BertText::load(&dir, None, None).err().unwrap());
    assert!(e.contains("rope_type 'yarn' for full_attention is not supported"), "{e}");
    write_cfg(&|c| {
        c.insert("hidden_activation".into(), "silu".into());
    });
    let e = format!("{:#}", BertText::load(&dir, None, None).err().unwrap());
    assert!(e.contains("hidden_activation 'silu' is not supported"), "{e}");
    write_cfg(&|c| {
        c.insert("model_type".into(), "roberta".into());
    });
    let e = format!("{:#}", BertText::load(&dir, None, None).err().unwrap());
    assert!(e.contains("model_type 'roberta' is not supported (known: bert, modernbert)"), "{e}");
    write_cfg(&|c| {
        c.insert("attention_bias".into(), true.into());
    });
    let e = format!("{:#}", BertText::load(&dir, None, None).err().unwrap());
    assert!(e.contains("missing key layers.0.attn.Wqkv.bias"), "{e}");
}
