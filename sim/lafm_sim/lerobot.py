"""The project's one Python LeRobot dataset writer (SPEC §4), on pyarrow + PyAV, no lerobot package:
codebase v3.0 (many episodes per data / video file) and v2.1 (one parquet and mp4 per episode),
float vector features, int64 per-frame labels, PNG `image` and mp4 `video` camera features (H.264 or
AV1, per camera).

Episodes stream in one at a time (`Writer.add_episode`), so a simulator can record datasets larger
than memory; `finish` writes the metadata and renames the hidden `<out>.partial` folder into place.
`write_dataset` writes a list of `Episode`s in one call. Used by `metaworld generate`, `libero record`
and tools/datasets (the Rust tests' fixtures); it runs on numpy 1.x and 2.x, pyarrow 21 and 26.

    features = {"observation.state": ("float32", (8,)), "action": ("float32", (7,)),
                "observation.images.image": ("video", (128, 128, 3))}
    w = Writer(out, fps=20, features=features, video_codecs={"observation.images.image": "h264"})
    w.add_episode("pick up the bowl", {"observation.state": s, "action": a, "observation.images.image": frames})
    w.finish()
"""

import io
import json
import os
import shutil
from dataclasses import dataclass
from fractions import Fraction

import av
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

CODECS = {"h264": ("libx264", {"crf": "23", "g": "2", "preset": "veryfast"}), "av1": ("libsvtav1", {"crf": "30", "g": "2", "preset": "10"})}
QUANTILES = (1, 10, 50, 90, 99)
CAMERA_KINDS = ("image", "video")


@dataclass
class Episode:
    task: str
    data: dict  # feature name -> np.ndarray, first axis = frames


def png(img):
    """PNG bytes of an HxWx3 uint8 image (PyAV's encoder)."""
    frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(img), format="rgb24")
    out = io.BytesIO()
    with av.open(out, "w", format="image2pipe") as c:
        s = c.add_stream("png", rate=1)
        s.width, s.height, s.pix_fmt = img.shape[1], img.shape[0], "rgb24"
        for p in s.encode(frame):
            c.mux(p)
        for p in s.encode(None):
            c.mux(p)
    return out.getvalue()


def vector_stats(x):
    """LeRobot stats of an [N, D] array over its rows."""
    x = np.asarray(x, dtype=np.float64).reshape(len(x), -1)
    s = {"min": x.min(0), "max": x.max(0), "mean": x.mean(0), "std": x.std(0)}
    s |= {f"q{q:02d}": np.quantile(x, q / 100, axis=0) for q in QUANTILES}
    return {k: v.tolist() for k, v in s.items()} | {"count": [len(x)]}


def pixel_histogram(frames):
    """[3, 256] counts of each uint8 value per channel over [T, H, W, 3] frames (exact image stats, small to keep)."""
    f = np.asarray(frames, dtype=np.uint8).reshape(-1, 3)
    return np.stack([np.bincount(f[:, c], minlength=256) for c in range(3)]).astype(np.int64)


def histogram_stats(hist, frames):
    """Per-channel LeRobot image stats in [0, 1] (shape [3, 1, 1]) from `pixel_histogram` counts; quantiles
    interpolate between order statistics as numpy.quantile does."""
    v = np.arange(256, dtype=np.float64) / 255.0
    n = hist.sum(1)
    mean = (hist * v).sum(1) / n
    std = np.sqrt((hist * (v[None] - mean[:, None]) ** 2).sum(1) / n)
    lo = np.array([np.flatnonzero(h)[0] for h in hist]) / 255.0
    hi = np.array([np.flatnonzero(h)[-1] for h in hist]) / 255.0

    def quantile(q):
        out = []
        for h, m in zip(hist, n):
            cum, pos = np.cumsum(h), q * (m - 1)
            a, b = np.searchsorted(cum, np.floor(pos), side="right"), np.searchsorted(cum, np.ceil(pos), side="right")
            out.append((a + (b - a) * (pos - np.floor(pos))) / 255.0)
        return np.array(out)

    s = {"min": lo, "max": hi, "mean": mean, "std": std} | {f"q{q:02d}": quantile(q / 100) for q in QUANTILES}
    return {k: x.reshape(3, 1, 1).tolist() for k, x in s.items()} | {"count": [int(frames)]}


def tasks_table(tasks):
    """meta/tasks.parquet as LeRobot writes it: a pandas frame {task_index} indexed by the task string."""
    table = pa.table({"task_index": pa.array(range(len(tasks)), pa.int64()), "__index_level_0__": pa.array(tasks, pa.string())})
    pandas = {"index_columns": ["__index_level_0__"],
              "column_indexes": [{"name": None, "field_name": None, "pandas_type": "unicode", "numpy_type": "object", "metadata": {"encoding": "UTF-8"}}],
              "columns": [{"name": "task_index", "field_name": "task_index", "pandas_type": "int64", "numpy_type": "int64", "metadata": None},
                          {"name": None, "field_name": "__index_level_0__", "pandas_type": "unicode", "numpy_type": "object", "metadata": None}],
              "creator": {"library": "pyarrow", "version": pa.__version__}, "pandas_version": "2.2.3"}
    return table.replace_schema_metadata({b"pandas": json.dumps(pandas).encode()})


class VideoFile:
    """One mp4 (yuv420p), frames at pts = frame number / fps."""

    def __init__(self, path, fps, height, width, codec, options):
        os.makedirs(os.path.dirname(path), exist_ok=True)
        name, opts = CODECS[codec]
        self.container = av.open(path, "w")
        self.stream = self.container.add_stream(name, rate=fps, options=dict(opts, **options))
        self.stream.width, self.stream.height, self.stream.pix_fmt = width, height, "yuv420p"
        self.stream.time_base = Fraction(1, fps)
        self.fps, self.frames = fps, 0

    def add(self, frames):
        for img in frames:
            f = av.VideoFrame.from_ndarray(np.ascontiguousarray(img), format="rgb24")
            f.pts, f.time_base = self.frames, Fraction(1, self.fps)
            for p in self.stream.encode(f):
                self.container.mux(p)
            self.frames += 1

    def close(self):
        for p in self.stream.encode(None):
            self.container.mux(p)
        self.container.close()


class Writer:
    """A dataset written episode by episode. `features` maps a name to ("float32", (D,)) or
    ("float32", (D,), names) for vectors, ("int64", (1,)) for a per-frame integer (a plain int64 parquet
    column, as `lafm lam label` writes `latent_action`; data [T] integers) and ("image" | "video",
    (H, W, 3)) for cameras; every video
    feature needs a codec in `video_codecs` (h264, av1); `codec_options` overrides encoder options per
    codec. v3.0 puts `episodes_per_file` episodes in each data / video file (default: all in one)."""

    def __init__(self, out, fps, features, *, version="v3.0", video_codecs=None, codec_options=None, episodes_per_file=None,
                 robot_type="unknown"):
        if os.path.exists(out):
            raise FileExistsError(f"{out} exists: choose a new --out (datasets are never overwritten)")
        if version not in ("v3.0", "v2.1"):
            raise ValueError(f"LeRobot codebase version '{version}': use v3.0 or v2.1")
        self.video_codecs = dict(video_codecs or {})
        for name, (kind, shape, *_) in features.items():
            if kind == "video" and self.video_codecs.get(name) not in CODECS:
                raise ValueError(f"video feature {name}: codec {self.video_codecs.get(name)!r}, use one of {', '.join(CODECS)}")
            if kind in CAMERA_KINDS and (len(shape) != 3 or shape[2] != 3):
                raise ValueError(f"camera feature {name}: shape {shape}, want (H, W, 3)")
            if kind == "int64" and tuple(shape) != (1,):
                raise ValueError(f"int64 feature {name}: shape {shape}, want (1,) (one integer per frame)")
            if kind not in CAMERA_KINDS + ("float32", "int64"):
                raise ValueError(f"feature {name}: kind '{kind}', use float32, int64, image or video")
        self.out, self.fps, self.version, self.robot_type = out, fps, version, robot_type
        self.features = {k: (v[0], tuple(v[1]), v[2] if len(v) > 2 else None) for k, v in features.items()}
        self.codec_options = codec_options or {}
        self.per_file = episodes_per_file
        self.tmp = out + ".partial"
        if os.path.exists(self.tmp):
            shutil.rmtree(self.tmp)
        os.makedirs(os.path.join(self.tmp, "meta"))
        self.tasks, self.episodes, self.frames = [], [], 0
        self.vectors = {k: [] for k, (kind, _, _) in self.features.items() if kind in ("float32", "int64")}
        self.hist = {k: np.zeros((3, 256), np.int64) for k, (kind, _, _) in self.features.items() if kind in CAMERA_KINDS}
        self.episode_stats = []  # v2.1: episodes_stats.jsonl lines
        self.file_index, self.file_rows, self.file_episodes, self.file_frames, self.videos = 0, [], 0, 0, {}

    def cameras(self, kind=CAMERA_KINDS):
        return [k for k, (kd, _, _) in self.features.items() if kd in kind]

    def add_episode(self, task, data):
        """data {feature: [T, ...] array}; cameras HxWx3 uint8."""
        missing = [k for k in self.features if k not in data]
        if missing:
            raise ValueError(f"episode {len(self.episodes)}: no data for {', '.join(missing)}")
        t = len(data[next(iter(self.features))])
        for name, (kind, shape, _) in self.features.items():
            x = np.asarray(data[name])
            if kind == "int64":
                if x.shape != (t,) or not np.issubdtype(x.dtype, np.integer):
                    raise ValueError(f"episode {len(self.episodes)}: {name} is {x.dtype}{list(x.shape)}, want integers [{t}]")
                continue
            want = (t, *shape)
            if x.shape != want or (kind in CAMERA_KINDS and x.dtype != np.uint8):
                raise ValueError(f"episode {len(self.episodes)}: {name} is {x.dtype}{list(x.shape)}, want {'uint8' if kind in CAMERA_KINDS else 'float'}{list(want)}")
        if task not in self.tasks:
            self.tasks.append(task)
        ep, start = len(self.episodes), self.frames
        entry = {"episode_index": ep, "tasks": [task], "length": t}
        if self.version == "v3.0":
            entry |= {"data/chunk_index": 0, "data/file_index": self.file_index, "dataset_from_index": start, "dataset_to_index": start + t}
        stats = {}
        for name, (kind, _, _) in self.features.items():
            if kind in ("float32", "int64"):
                x = np.asarray(data[name], np.float32 if kind == "float32" else np.int64)
                self.vectors[name].append(x)
                stats[name] = vector_stats(x)
            else:
                h = pixel_histogram(data[name])
                self.hist[name] += h
                stats[name] = histogram_stats(h, t)
        for name in self.cameras(("video",)):
            if self.version == "v3.0":
                self.video(name).add(data[name])
                k = f"videos/{name}"
                entry |= {f"{k}/chunk_index": 0, f"{k}/file_index": self.file_index, f"{k}/from_timestamp": self.file_frames / self.fps,
                          f"{k}/to_timestamp": (self.file_frames + t) / self.fps}
            else:
                h, w, _ = self.features[name][1]
                v = VideoFile(os.path.join(self.tmp, f"videos/chunk-000/{name}/episode_{ep:06d}.mp4"), self.fps, h, w, self.video_codecs[name],
                              self.codec_options.get(self.video_codecs[name], {}))
                v.add(data[name])
                v.close()
        rows = self.rows(data, ep, start, t, self.tasks.index(task))
        if self.version == "v3.0":
            entry |= {f"stats/{k}/{s}": v for k in self.vectors for s, v in stats[k].items()}
            entry |= {"meta/episodes/chunk_index": 0, "meta/episodes/file_index": 0}
            self.file_rows.append(rows)
            self.file_episodes, self.file_frames = self.file_episodes + 1, self.file_frames + t
            if self.per_file and self.file_episodes == self.per_file:
                self.close_file()
        else:
            self.write_table(rows, os.path.join(self.tmp, f"data/chunk-000/episode_{ep:06d}.parquet"))
            self.episode_stats.append({"episode_index": ep, "stats": stats})
        self.episodes.append(entry)
        self.frames += t

    def video(self, name):
        if name not in self.videos:
            h, w, _ = self.features[name][1]
            codec = self.video_codecs[name]
            path = os.path.join(self.tmp, f"videos/{name}/chunk-000/file-{self.file_index:03d}.mp4")
            self.videos[name] = VideoFile(path, self.fps, h, w, codec, self.codec_options.get(codec, {}))
        return self.videos[name]

    def rows(self, data, ep, start, t, task_index):
        cols = {}
        for name, (kind, shape, _) in self.features.items():
            if kind == "float32":
                cols[name] = pa.array(list(np.asarray(data[name], np.float32)), type=pa.list_(pa.float32(), shape[0]))
            elif kind == "int64":
                cols[name] = pa.array(np.asarray(data[name], np.int64))
            elif kind == "image":
                cols[name] = pa.array([{"bytes": png(im), "path": None} for im in data[name]],
                                      type=pa.struct([("bytes", pa.binary()), ("path", pa.string())]))
        cols["timestamp"] = pa.array((np.arange(t) / self.fps).astype(np.float32))
        cols["frame_index"] = pa.array(np.arange(t, dtype=np.int64))
        cols["episode_index"] = pa.array(np.full(t, ep, np.int64))
        cols["index"] = pa.array(np.arange(start, start + t, dtype=np.int64))
        cols["task_index"] = pa.array(np.full(t, task_index, np.int64))
        table = pa.table(cols)
        labels = [k for k, (kind, _, _) in self.features.items() if kind == "int64"]
        # Labels are non-nullable, as `lafm lam label` writes them.
        return table.cast(pa.schema([f.with_nullable(False) if f.name in labels else f for f in table.schema])) if labels else table

    def write_table(self, table, path):
        os.makedirs(os.path.dirname(path), exist_ok=True)
        pq.write_table(table, path)

    def close_file(self):
        """v3.0: writes the current data file, closes its videos; the next episode starts file_index + 1."""
        if not self.file_rows:
            return
        self.write_table(pa.concat_tables(self.file_rows), os.path.join(self.tmp, f"data/chunk-000/file-{self.file_index:03d}.parquet"))
        for v in self.videos.values():
            v.close()
        self.file_index, self.file_rows, self.file_episodes, self.file_frames, self.videos = self.file_index + 1, [], 0, 0, {}

    def finish(self, extra_meta=None):
        """Writes the metadata (plus `extra_meta` {file name: JSON value} into meta/) and renames the folder into place."""
        if not self.episodes:
            shutil.rmtree(self.tmp)
            raise RuntimeError("no episode to write (every episode failed?)")
        meta = os.path.join(self.tmp, "meta")
        if self.version == "v3.0":
            self.close_file()
            self.write_table(pa.Table.from_pylist(self.episodes), os.path.join(meta, "episodes/chunk-000/file-000.parquet"))
            pq.write_table(tasks_table(self.tasks), os.path.join(meta, "tasks.parquet"))
            stats = {k: vector_stats(np.concatenate(v)) for k, v in self.vectors.items()}
            stats |= {k: histogram_stats(h, self.frames) for k, h in self.hist.items()}
            with open(os.path.join(meta, "stats.json"), "w") as f:
                json.dump(stats, f, indent=2)
        else:
            for name, rows in (("episodes.jsonl", self.episodes), ("episodes_stats.jsonl", self.episode_stats),
                               ("tasks.jsonl", [{"task_index": i, "task": t} for i, t in enumerate(self.tasks)])):
                with open(os.path.join(meta, name), "w") as f:
                    f.writelines(json.dumps(r) + "\n" for r in rows)
        with open(os.path.join(meta, "info.json"), "w") as f:
            json.dump(self.info(), f, indent=4)
        for name, value in (extra_meta or {}).items():
            with open(os.path.join(meta, name), "w") as f:
                json.dump(value, f, indent=1)
        os.rename(self.tmp, self.out)

    def info(self):
        features = {}
        for name, (kind, shape, names) in self.features.items():
            if kind in CAMERA_KINDS:
                features[name] = {"dtype": kind, "shape": list(shape), "names": ["height", "width", "channels"]}
                if kind == "video":
                    features[name]["info"] = {"video.height": shape[0], "video.width": shape[1], "video.codec": self.video_codecs[name],
                                              "video.pix_fmt": "yuv420p", "video.is_depth_map": False, "video.fps": self.fps,
                                              "video.channels": 3, "has_audio": False}
            else:
                features[name] = {"dtype": kind, "shape": list(shape), "names": list(names) if names else None}
        features["timestamp"] = {"dtype": "float32", "shape": [1], "names": None}
        for k in ("frame_index", "episode_index", "index", "task_index"):
            features[k] = {"dtype": "int64", "shape": [1], "names": None}
        n, video = len(self.episodes), bool(self.cameras(("video",)))
        info = {"codebase_version": self.version, "robot_type": self.robot_type, "total_episodes": n, "total_frames": self.frames,
                "total_tasks": len(self.tasks), "chunks_size": 1000, "fps": self.fps, "splits": {"train": f"0:{n}"}}
        if self.version == "v3.0":
            info |= {"data_files_size_in_mb": 100, "video_files_size_in_mb": 500,
                     "data_path": "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet",
                     "video_path": "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4" if video else None}
        else:
            info |= {"total_chunks": 1, "total_videos": n * len(self.cameras(("video",))),
                     "data_path": "data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet",
                     "video_path": "videos/chunk-{episode_chunk:03d}/{video_key}/episode_{episode_index:06d}.mp4" if video else None}
        return info | {"features": features}


def write_dataset(root, version, fps, episodes, features, video_codecs=None, episodes_per_file=None, **kwargs):
    """Writes a list of `Episode`s as one dataset folder (see `Writer`)."""
    w = Writer(root, fps, features, version=version, video_codecs=video_codecs, episodes_per_file=episodes_per_file, **kwargs)
    for e in episodes:
        w.add_episode(e.task, e.data)
    w.finish()
