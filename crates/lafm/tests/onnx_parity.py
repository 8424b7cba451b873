"""Runs an export of `lafm export onnx` in onnxruntime on the inputs tests/onnx.rs wrote and compares each
stage with lafm's own outputs: the code first (exact), then the encoder memory, the source parameters, one
velocity step and the whole chunk (max abs difference each). onnx.checker validates every graph.

usage: onnx_parity.py EXPORT_DIR CASE.json; prints one JSON line {stage: max_abs_diff | "codes differ"}.
"""

import json
import os
import sys

import numpy as np
import onnx
import onnxruntime as ort

export, case_path = sys.argv[1], sys.argv[2]
case = json.load(open(case_path))
arr = lambda a: np.asarray(a["data"], dtype=a.get("dtype", "float32")).reshape(a["shape"])
inputs = {k: arr(v) for k, v in case["inputs"].items()}
expect = {k: arr(v) for k, v in case["expected"].items()}
opts = ort.SessionOptions()
opts.intra_op_num_threads = 1


def session(name):
    path = os.path.join(export, name)
    onnx.checker.check_model(path, full_check=True)
    return ort.InferenceSession(path, opts, providers=["CPUExecutionProvider"])


found = {}
if json.load(open(os.path.join(export, "policy.json")))["method"] == "act":
    out = session("policy.onnx").run(None, inputs)[0]
    print(json.dumps({"actions": float(np.abs(out - expect["actions"]).max())}))
    sys.exit(0)
enc = session("encoder.onnx")
enc_out = dict(zip([o.name for o in enc.get_outputs()], enc.run(None, {k: v for k, v in inputs.items() if k != "noise"})))
if "latent_code" in expect:
    same = np.array_equal(enc_out["latent_code"], expect["latent_code"])
    found["latent_code"] = 0.0 if same else f"codes differ: onnx {enc_out['latent_code'].tolist()} lafm {expect['latent_code'].tolist()}"
found["memory"] = float(np.abs(enc_out["memory"] - expect["memory"]).max())
for k in ("source_mean", "source_std"):
    if k in expect:
        found[k] = float(np.abs(enc_out[k] - expect[k]).max())
vel = session("velocity.onnx")
v = vel.run(None, {"x": arr(case["velocity"]["x"]), "tau": arr(case["velocity"]["tau"]), "memory": expect["memory"]})[0]
found["velocity"] = float(np.abs(v - expect["velocity"]).max())
pol = session("policy.onnx")
out = dict(zip([o.name for o in pol.get_outputs()], pol.run(None, inputs)))
found["actions"] = float(np.abs(out["actions"] - expect["actions"]).max())
if "latent_code" in expect:
    found["policy_latent_code"] = 0.0 if np.array_equal(out["latent_code"], expect["latent_code"]) else "codes differ"
manifest = json.load(open(os.path.join(export, "policy.json")))
if os.path.exists(os.path.join(export, "text.onnx")):
    from tokenizers import Tokenizer

    tok = Tokenizer.from_file(os.path.join(export, "tokenizer.json"))
    tok.enable_truncation(manifest["text"]["max_tokens"])
    tok.enable_padding()
    tasks = manifest["text"]["task_embeddings"]
    enc = tok.encode_batch(list(tasks))
    ids = np.array([e.ids for e in enc], dtype=np.int64)
    mask = np.array([e.attention_mask for e in enc], dtype=np.int64)
    emb = session("text.onnx").run(None, {"input_ids": ids, "attention_mask": mask})[0]
    found["text"] = float(np.abs(emb - np.array(list(tasks.values()), dtype=np.float32)).max())
    found["text_padded"] = bool((mask == 0).any())
found["sizes_mb"] = {f: round(os.path.getsize(os.path.join(export, f)) / 2**20, 2) for f in ("policy.onnx", "encoder.onnx", "velocity.onnx")}
print(json.dumps(found))
