"""A policy exported by `lafm export onnx`, run without lafm: onnxruntime (+ tokenizers for a BERT-family
text encoder). Requirements: tools/onnx/requirements.txt.

    run_policy.py EXPORT --dataset LEROBOT_V3_DIR [--frame 0] [--seed 0]   # one dataset frame -> actions (JSON)
    run_policy.py EXPORT --serve [--port 8000]                            # the openpi websocket protocol
    run_policy.py EXPORT --bench 20 [--threads 2]                         # ms per chunk at batch 1 (median)

The observation is what `lafm serve` receives: uint8 HWC images per camera (any size: resized here as
lafm resizes), the raw state, the task prompt. Flow policies also take noise zeta ~ N(0, I).
"""

import argparse
import io
import json
import os
import time

import numpy as np
import onnxruntime as ort


class Policy:
    def __init__(self, export, threads=0):
        self.meta = json.load(open(os.path.join(export, "policy.json")))
        opts = ort.SessionOptions()
        opts.intra_op_num_threads = threads
        self.session = ort.InferenceSession(os.path.join(export, "policy.onnx"), opts, providers=["CPUExecutionProvider"])
        self.text, self.tokenizer = None, None
        if os.path.exists(os.path.join(export, "text.onnx")):
            from tokenizers import Tokenizer

            self.text = ort.InferenceSession(os.path.join(export, "text.onnx"), opts, providers=["CPUExecutionProvider"])
            self.tokenizer = Tokenizer.from_file(os.path.join(export, "tokenizer.json"))
            self.tokenizer.enable_truncation(self.meta["text"]["max_tokens"])
        self.rng = np.random.default_rng(0)

    def embed(self, prompt):
        """The prompt's text embedding: the training tasks' are in policy.json; new ones need text.onnx."""
        known = self.meta["text"].get("task_embeddings", {})
        if prompt in known:
            return np.asarray(known[prompt], dtype=np.float32)
        if self.text is None:
            raise ValueError(f"prompt {prompt!r} is not a training task and this export has no text.onnx ({self.meta['text'].get('how', '')})")
        e = self.tokenizer.encode(prompt)
        ids, mask = np.array([e.ids], dtype=np.int64), np.array([e.attention_mask], dtype=np.int64)
        return self.text.run(None, {"input_ids": ids, "attention_mask": mask})[0][0]

    def resize(self, img):
        """Bilinear with pixel centres aligned and edges clamped, as lafm's `Rgb::to_chw` (identity at the model's size)."""
        s = self.meta["image_size"]
        h, w = img.shape[:2]
        if (h, w) == (s, s):
            return img
        axis = lambda n: np.clip((np.arange(s) + 0.5) * n / s - 0.5, 0, n - 1)
        y, x = axis(h), axis(w)
        y0, x0 = np.floor(y).astype(int), np.floor(x).astype(int)
        y1, x1 = np.minimum(y0 + 1, h - 1), np.minimum(x0 + 1, w - 1)
        fy, fx = (y - y0)[:, None, None], (x - x0)[None, :, None]
        f = img.astype(np.float32)
        top = f[y0][:, x0] * (1 - fx) + f[y0][:, x1] * fx
        bot = f[y1][:, x0] * (1 - fx) + f[y1][:, x1] * fx
        return np.clip(np.rint(top * (1 - fy) + bot * fy), 0, 255).astype(np.uint8)

    def infer(self, images, state, prompt):
        feeds = {cam: self.resize(np.asarray(images[cam], dtype=np.uint8))[None] for cam in self.meta["cameras"]}
        feeds["observation.state"] = np.asarray(state, dtype=np.float32).reshape(1, -1)
        names = {i.name for i in self.session.get_inputs()}
        if "text_embedding" in names:
            feeds["text_embedding"] = self.embed(prompt)[None]
        if "noise" in names:
            feeds["noise"] = self.rng.standard_normal((1, self.meta["horizon"], self.meta["action_dim"])).astype(np.float32)
        outs = dict(zip([o.name for o in self.session.get_outputs()], self.session.run(None, feeds)))
        return {k: v[0] for k, v in outs.items()}


def dataset_frame(root, index):
    """Frame `index` of a LeRobot v3.0 dataset: {camera: HWC uint8}, state, task (pyarrow + PyAV)."""
    import av
    import pyarrow.parquet as pq

    info = json.load(open(os.path.join(root, "meta", "info.json")))
    data = pq.read_table(os.path.join(root, "data", "chunk-000", "file-000.parquet")).to_pylist()
    row = next(r for r in data if r["index"] == index)
    tasks = pq.read_table(os.path.join(root, "meta", "tasks.parquet")).to_pylist()
    task = next(t.get("task", t.get("__index_level_0__")) for t in tasks if t["task_index"] == row["task_index"])
    episodes = pq.read_table(os.path.join(root, "meta", "episodes", "chunk-000", "file-000.parquet")).to_pylist()
    ep = next(e for e in episodes if e["episode_index"] == row["episode_index"])
    images = {}
    for key, f in info["features"].items():
        if f["dtype"] == "image":
            images[key] = np.asarray(av.open(io.BytesIO(row[key]["bytes"])).decode(video=0).__next__().to_ndarray(format="rgb24"))
        elif f["dtype"] == "video":
            path = os.path.join(root, info["video_path"].format(video_key=key, chunk_index=ep[f"videos/{key}/chunk_index"], file_index=ep[f"videos/{key}/file_index"]))
            t = ep[f"videos/{key}/from_timestamp"] + row["timestamp"]
            with av.open(path) as c:
                frames = [fr for fr in c.decode(video=0) if abs(float(fr.time) - t) < 0.5 / info["fps"]]
            images[key] = frames[0].to_ndarray(format="rgb24")
    return images, np.asarray(row["observation.state"], dtype=np.float32), task


def serve(policy, port):
    """The openpi websocket policy protocol: metadata on connect, then one msgpack request -> one reply."""
    from openpi_client import msgpack_numpy
    from websockets.sync.server import serve as ws_serve

    meta = {"server": "lafm-onnx", "action_horizon": policy.meta["horizon"], "action_dim": policy.meta["action_dim"],
            "image_keys": policy.meta["cameras"], "state_key": "observation.state", "prompt_key": "prompt", "method": policy.meta["method"]}

    def handler(ws):
        packer = msgpack_numpy.Packer()
        ws.send(packer.pack(meta))
        for msg in ws:
            obs = msgpack_numpy.unpackb(msg)
            t0 = time.perf_counter()
            try:
                out = policy.infer({c: obs[c] for c in policy.meta["cameras"]}, obs["observation.state"], obs["prompt"])
            except Exception as e:  # the openpi error path: the message as text, then close 1011
                ws.send(f"{type(e).__name__}: {e}")
                ws.close(1011, "Internal server error")
                return
            reply = {"actions": out["actions"], "server_timing": {"infer_ms": (time.perf_counter() - t0) * 1e3}}
            if "latent_code" in out:
                reply["latent_code"] = int(out["latent_code"])
            ws.send(packer.pack(reply))

    with ws_serve(handler, "127.0.0.1", port, compression=None, max_size=None) as server:
        print(f"serving on ws://127.0.0.1:{server.socket.getsockname()[1]}", flush=True)
        server.serve_forever()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("export")
    ap.add_argument("--dataset")
    ap.add_argument("--frame", type=int, default=0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--serve", action="store_true")
    ap.add_argument("--port", type=int, default=8000)
    ap.add_argument("--bench", type=int, metavar="N", help="time N chunks at batch 1 on a random observation")
    ap.add_argument("--threads", type=int, default=0, help="onnxruntime intra-op threads (0: its default)")
    a = ap.parse_args()
    policy = Policy(a.export, a.threads)
    policy.rng = np.random.default_rng(a.seed)
    if a.serve:
        return serve(policy, a.port)
    if a.bench:
        s = policy.meta["image_size"]
        images = {c: policy.rng.integers(0, 256, (s, s, 3), dtype=np.uint8) for c in policy.meta["cameras"]}
        state = policy.rng.standard_normal(policy.meta["state_dim"]).astype(np.float32)
        prompt = next(iter(policy.meta["text"].get("task_embeddings", {"": None})))
        policy.infer(images, state, prompt)
        times = []
        for _ in range(a.bench):
            t0 = time.perf_counter()
            policy.infer(images, state, prompt)
            times.append((time.perf_counter() - t0) * 1e3)
        print(json.dumps({"ms_per_chunk_median": float(np.median(times)), "ms_best": float(min(times)), "chunks": a.bench,
                          "threads": a.threads, "onnxruntime": ort.__version__}))
        return
    if not a.dataset:
        ap.error("give --dataset (one frame end to end) or --serve")
    images, state, task = dataset_frame(a.dataset, a.frame)
    out = policy.infer(images, state, task)
    print(json.dumps({"task": task, **{k: np.asarray(v).tolist() for k, v in out.items()}}))


if __name__ == "__main__":
    main()
