"""Independent LeRobot dataset writer (v3.0 and v2.1) on pyarrow + PyAV, no lerobot package.

Follows the on-disk format of SPEC.md §4 (LeRobot codebase v3.0 / v2.1): meta/info.json, episodes
and tasks metadata, stats, data parquet, PNG image features and mp4 video features. Reusable:

    from lerobot_writer import Episode, write_dataset
    write_dataset(root, "v3.0", fps, episodes, features, video_codecs={"observation.images.top": "av1"})

`features` maps a feature name to ("float32", shape) for vectors or ("image" | "video", (H, W, 3));
each Episode holds a task string and per-feature arrays with one row per frame (uint8 HxWx3 for
cameras).
"""

from __future__ import annotations

import io
import json
import os
from dataclasses import dataclass
from fractions import Fraction

import av
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

CODECS = {"av1": ("libsvtav1", {"crf": "30", "g": "2", "preset": "8"}), "h264": ("libx264", {"crf": "18", "g": "2"})}


@dataclass
class Episode:
    task: str
    data: dict  # feature name -> np.ndarray, first axis = frames


def _png(img: np.ndarray) -> bytes:
    frame = av.VideoFrame.from_ndarray(img, format="rgb24")
    out = io.BytesIO()
    with av.open(out, "w", format="image2pipe") as c:
        s = c.add_stream("png", rate=1)
        s.width, s.height, s.pix_fmt = img.shape[1], img.shape[0], "rgb24"
        for p in s.encode(frame):
            c.mux(p)
        for p in s.encode(None):
            c.mux(p)
    return out.getvalue()


def _encode(path: str, frames: np.ndarray, fps: int, codec: str) -> None:
    """Encodes HxWx3 uint8 frames (yuv420p) with pts = frame number at 1/fps."""
    os.makedirs(os.path.dirname(path), exist_ok=True)
    name, opts = CODECS[codec]
    with av.open(path, "w") as c:
        s = c.add_stream(name, rate=fps, options=dict(opts))
        s.width, s.height, s.pix_fmt = frames.shape[2], frames.shape[1], "yuv420p"
        s.time_base = Fraction(1, fps)
        for i, img in enumerate(frames):
            f = av.VideoFrame.from_ndarray(img, format="rgb24")
            f.pts = i
            for p in s.encode(f):
                c.mux(p)
        for p in s.encode(None):
            c.mux(p)


def _stats(x: np.ndarray, camera: bool) -> dict:
    """LeRobot stats: per dimension (per channel with shape [3,1,1] for cameras, in [0, 1])."""
    if camera:
        x = x.astype(np.float64) / 255.0
        axes = (0, 1, 2)
        fmt = lambda v: v.reshape(3, 1, 1).tolist()  # noqa: E731
    else:
        x = x.astype(np.float64).reshape(len(x), -1)
        axes = (0,)
        fmt = lambda v: v.tolist()  # noqa: E731
    out = {k: fmt(f(x, axis=axes)) for k, f in [("min", np.min), ("max", np.max), ("mean", np.mean), ("std", np.std)]}
    out["count"] = [int(x.shape[0])]
    for q in (1, 10, 50, 90, 99):
        out[f"q{q:02d}"] = fmt(np.quantile(x, q / 100, axis=axes))
    return out


def _feature_json(kind: str, shape, fps: int, codec: str | None) -> dict:
    if kind in ("image", "video"):
        f = {"dtype": kind, "shape": list(shape), "names": ["height", "width", "channels"]}
        if kind == "video":
            f["info"] = {"video.height": shape[0], "video.width": shape[1], "video.codec": codec,
                         "video.pix_fmt": "yuv420p", "video.is_depth_map": False, "video.fps": fps,
                         "video.channels": 3, "has_audio": False}
        return f
    return {"dtype": kind, "shape": list(shape), "names": None}


def _frame_table(eps: list[Episode], ep_ids: list[int], starts: list[int], tasks: dict, features: dict, fps: int) -> pa.Table:
    cols, fields = {}, []
    for name, (kind, shape) in features.items():
        if kind == "video":
            continue
        if kind == "image":
            vals = [{"bytes": _png(img), "path": None} for e in eps for img in e.data[name]]
            cols[name] = pa.array(vals, type=pa.struct([("bytes", pa.binary()), ("path", pa.string())]))
        else:
            arr = np.concatenate([e.data[name] for e in eps]).astype(np.float32)
            cols[name] = pa.array(list(arr), type=pa.list_(pa.float32(), shape[0]))
    n = [len(next(iter(e.data.values()))) for e in eps]
    cols["timestamp"] = pa.array(np.concatenate([np.arange(k) / fps for k in n]).astype(np.float32))
    cols["frame_index"] = pa.array(np.concatenate([np.arange(k) for k in n]).astype(np.int64))
    cols["episode_index"] = pa.array(np.concatenate([[i] * k for i, k in zip(ep_ids, n)]).astype(np.int64))
    cols["index"] = pa.array(np.concatenate([np.arange(s, s + k) for s, k in zip(starts, n)]).astype(np.int64))
    cols["task_index"] = pa.array(np.concatenate([[tasks[e.task]] * k for e, k in zip(eps, n)]).astype(np.int64))
    return pa.table(cols)


def write_dataset(root: str, version: str, fps: int, episodes: list[Episode], features: dict,
                  video_codecs: dict | None = None, files_per_episode: int = 2) -> None:
    """Writes a dataset folder. v3.0 packs `files_per_episode`... episodes per data/video file."""
    video_codecs = video_codecs or {}
    tasks = {}
    for e in episodes:
        tasks.setdefault(e.task, len(tasks))
    lengths = [len(next(iter(e.data.values()))) for e in episodes]
    starts = list(np.cumsum([0] + lengths[:-1]))
    total = int(sum(lengths))
    all_features = {k: _feature_json(kind, shape, fps, video_codecs.get(k)) for k, (kind, shape) in features.items()}
    for k in ("timestamp",):
        all_features[k] = {"dtype": "float32", "shape": [1], "names": None}
    for k in ("frame_index", "episode_index", "index", "task_index"):
        all_features[k] = {"dtype": "int64", "shape": [1], "names": None}
    has_video = any(kind == "video" for kind, _ in features.values())
    os.makedirs(os.path.join(root, "meta"), exist_ok=True)
    stats = {}
    for name, (kind, _) in features.items():
        x = np.concatenate([e.data[name] for e in episodes])
        stats[name] = _stats(x, kind in ("image", "video"))

    info = {"codebase_version": version, "robot_type": "fixture", "total_episodes": len(episodes),
            "total_frames": total, "total_tasks": len(tasks), "chunks_size": 1000, "fps": fps,
            "splits": {"train": f"0:{len(episodes)}"}, "features": all_features}
    if version == "v3.0":
        info.update({"data_files_size_in_mb": 100, "video_files_size_in_mb": 200,
                     "data_path": "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet",
                     "video_path": "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4" if has_video else None})
        groups = [list(range(i, min(i + files_per_episode, len(episodes)))) for i in range(0, len(episodes), files_per_episode)]
        rows = []
        for file_index, g in enumerate(groups):
            t = _frame_table([episodes[i] for i in g], g, [starts[i] for i in g], tasks, features, fps)
            path = os.path.join(root, f"data/chunk-000/file-{file_index:03d}.parquet")
            os.makedirs(os.path.dirname(path), exist_ok=True)
            pq.write_table(t, path)
            offset = 0.0
            for name, (kind, _) in features.items():
                if kind == "video":
                    frames = np.concatenate([episodes[i].data[name] for i in g])
                    _encode(os.path.join(root, f"videos/{name}/chunk-000/file-{file_index:03d}.mp4"), frames, fps, video_codecs[name])
            for i in g:
                row = {"episode_index": i, "tasks": [episodes[i].task], "length": lengths[i],
                       "data/chunk_index": 0, "data/file_index": file_index,
                       "dataset_from_index": int(starts[i]), "dataset_to_index": int(starts[i] + lengths[i])}
                for name, (kind, _) in features.items():
                    if kind == "video":
                        row[f"videos/{name}/chunk_index"] = 0
                        row[f"videos/{name}/file_index"] = file_index
                        row[f"videos/{name}/from_timestamp"] = offset
                        row[f"videos/{name}/to_timestamp"] = offset + lengths[i] / fps
                for name, (kind, _) in features.items():
                    if kind == "float32":
                        s = _stats(episodes[i].data[name], False)
                        for k in ("min", "max", "mean", "std"):
                            row[f"stats/{name}/{k}"] = s[k]
                row["meta/episodes/chunk_index"] = 0
                row["meta/episodes/file_index"] = 0
                rows.append(row)
                offset += lengths[i] / fps
        path = os.path.join(root, "meta/episodes/chunk-000/file-000.parquet")
        os.makedirs(os.path.dirname(path), exist_ok=True)
        pq.write_table(pa.Table.from_pylist(rows), path)
        # LeRobot's writer: pandas DataFrame indexed by the task string -> __index_level_0__.
        df = pd.DataFrame({"task_index": list(tasks.values())}, index=pd.Index(list(tasks.keys())))
        pq.write_table(pa.Table.from_pandas(df), os.path.join(root, "meta/tasks.parquet"))
        with open(os.path.join(root, "meta/stats.json"), "w") as f:
            json.dump(stats, f, indent=2)
    elif version == "v2.1":
        info.update({"total_chunks": 1, "total_videos": len(episodes) * sum(k == "video" for k, _ in features.values()),
                     "data_path": "data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet",
                     "video_path": "videos/chunk-{episode_chunk:03d}/{video_key}/episode_{episode_index:06d}.mp4" if has_video else None})
        with open(os.path.join(root, "meta/episodes.jsonl"), "w") as fe, open(os.path.join(root, "meta/episodes_stats.jsonl"), "w") as fs:
            for i, e in enumerate(episodes):
                t = _frame_table([e], [i], [starts[i]], tasks, features, fps)
                path = os.path.join(root, f"data/chunk-000/episode_{i:06d}.parquet")
                os.makedirs(os.path.dirname(path), exist_ok=True)
                pq.write_table(t, path)
                for name, (kind, _) in features.items():
                    if kind == "video":
                        _encode(os.path.join(root, f"videos/chunk-000/{name}/episode_{i:06d}.mp4"), e.data[name], fps, video_codecs[name])
                fe.write(json.dumps({"episode_index": i, "tasks": [e.task], "length": lengths[i]}) + "\n")
                st = {name: _stats(e.data[name], kind in ("image", "video")) for name, (kind, _) in features.items()}
                fs.write(json.dumps({"episode_index": i, "stats": st}) + "\n")
        with open(os.path.join(root, "meta/tasks.jsonl"), "w") as f:
            for task, idx in tasks.items():
                f.write(json.dumps({"task_index": idx, "task": task}) + "\n")
    else:
        raise ValueError(f"unknown version {version}")
    with open(os.path.join(root, "meta/info.json"), "w") as f:
        json.dump(info, f, indent=4)
