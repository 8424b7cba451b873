"""A LeRobot v3.0 dataset writer (SPEC §4): one data parquet, one mp4 per camera holding every
episode (or PNG images in the parquet), meta/info.json, meta/episodes, meta/tasks.parquet, meta/stats.json."""

import json
import os
import shutil
from fractions import Fraction

import av
import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

CODECS = {"h264": ("libx264", {"crf": "23", "g": "2", "preset": "veryfast"}), "av1": ("libsvtav1", {"crf": "30", "g": "2", "preset": "10"})}
QUANTILES = (1, 10, 50, 90, 99)


def _stats(x):
    """LeRobot stats of an [N, ...] array over axis 0 (images: per channel, shape [3, 1, 1])."""
    x = np.asarray(x, dtype=np.float64)
    s = {"min": x.min(0), "max": x.max(0), "mean": x.mean(0), "std": x.std(0), "count": np.array([len(x)])}
    for q in QUANTILES:
        s[f"q{q:02d}"] = np.quantile(x, q / 100, axis=0)
    return {k: v.tolist() for k, v in s.items()}


class Writer:
    """Episodes are added whole; `finish` writes the metadata. `out` must not exist yet."""

    def __init__(self, out, fps, cameras, size, state_names, action_names, robot_type, image_format="mp4", vcodec="h264"):
        if os.path.exists(out):
            raise FileExistsError(f"{out} exists: choose a new --out (datasets are never overwritten)")
        if image_format not in ("mp4", "png"):
            raise ValueError(f"image format '{image_format}': use mp4 or png")
        if vcodec not in CODECS:
            raise ValueError(f"video codec '{vcodec}': use one of {', '.join(CODECS)}")
        self.out, self.fps, self.cameras, self.size = out, fps, list(cameras), size
        self.state_names, self.action_names, self.robot_type = list(state_names), list(action_names), robot_type
        self.image_format, self.vcodec = image_format, vcodec
        self.tmp = out + ".partial"
        if os.path.exists(self.tmp):
            shutil.rmtree(self.tmp)
        os.makedirs(self.tmp)
        self.tasks, self.episodes, self.rows = [], [], []
        self.frames = 0
        self.state_all, self.action_all, self.pixels = [], [], {c: [] for c in self.cameras}
        self.streams = {}
        if image_format == "mp4":
            for c in self.cameras:
                path = os.path.join(self.tmp, "videos", self.key(c), "chunk-000", "file-000.mp4")
                os.makedirs(os.path.dirname(path))
                container = av.open(path, "w")
                name, opts = CODECS[vcodec]
                stream = container.add_stream(name, rate=fps, options=opts)
                stream.width = stream.height = size
                stream.pix_fmt = "yuv420p"
                stream.time_base = Fraction(1, fps)
                self.streams[c] = (container, stream)

    @staticmethod
    def key(camera):
        return f"observation.images.{camera}"

    def task_index(self, task):
        if task not in self.tasks:
            self.tasks.append(task)
        return self.tasks.index(task)

    def add_episode(self, task, states, actions, images):
        """states [T, S], actions [T, A], images {camera: [T, H, W, 3] uint8}."""
        t = len(states)
        ep = len(self.episodes)
        ti = self.task_index(task)
        start = self.frames
        entry = {"episode_index": ep, "tasks": [task], "length": t, "data/chunk_index": 0, "data/file_index": 0,
                 "dataset_from_index": start, "dataset_to_index": start + t,
                 "meta/episodes/chunk_index": 0, "meta/episodes/file_index": 0}
        for c in self.cameras:
            frames = images[c]
            assert frames.shape == (t, self.size, self.size, 3) and frames.dtype == np.uint8, frames.shape
            if self.image_format == "mp4":
                container, stream = self.streams[c]
                for i, f in enumerate(frames):
                    vf = av.VideoFrame.from_ndarray(f, format="rgb24")
                    vf.pts = start + i
                    vf.time_base = Fraction(1, self.fps)
                    for p in stream.encode(vf):
                        container.mux(p)
                k = self.key(c)
                entry |= {f"videos/{k}/chunk_index": 0, f"videos/{k}/file_index": 0,
                          f"videos/{k}/from_timestamp": start / self.fps, f"videos/{k}/to_timestamp": (start + t) / self.fps}
            # Per-channel pixel stats from a subsample of frames, in [0, 1].
            sub = frames[:: max(1, t // 8)].astype(np.float32) / 255.0
            self.pixels[c].append(sub.transpose(0, 3, 1, 2).reshape(len(sub), 3, -1).mean(2))
        for i in range(t):
            row = {"observation.state": states[i].astype(np.float32).tolist(), "action": actions[i].astype(np.float32).tolist(),
                   "timestamp": np.float32(i / self.fps), "frame_index": i, "episode_index": ep, "index": start + i, "task_index": ti}
            if self.image_format == "png":
                for c in self.cameras:
                    row[self.key(c)] = {"bytes": _png(images[c][i]), "path": None}
            self.rows.append(row)
        entry |= {f"stats/observation.state/{k}": v for k, v in _stats(states).items()}
        entry |= {f"stats/action/{k}": v for k, v in _stats(actions).items()}
        self.episodes.append(entry)
        self.state_all.append(np.asarray(states, np.float32))
        self.action_all.append(np.asarray(actions, np.float32))
        self.frames += t

    def finish(self, extra_meta=None):
        """Writes the metadata (plus `extra_meta` {file name: JSON value} into meta/) and renames the folder into place."""
        if not self.episodes:
            shutil.rmtree(self.tmp)
            raise RuntimeError("no episode to write (every episode failed?)")
        for container, stream in self.streams.values():
            for p in stream.encode():
                container.mux(p)
            container.close()
        s_dim, a_dim = len(self.state_names), len(self.action_names)
        fields = [pa.field("observation.state", pa.list_(pa.float32(), s_dim)), pa.field("action", pa.list_(pa.float32(), a_dim)),
                  pa.field("timestamp", pa.float32()), pa.field("frame_index", pa.int64()), pa.field("episode_index", pa.int64()),
                  pa.field("index", pa.int64()), pa.field("task_index", pa.int64())]
        if self.image_format == "png":
            img = pa.struct([pa.field("bytes", pa.binary()), pa.field("path", pa.string())])
            fields += [pa.field(self.key(c), img) for c in self.cameras]
        schema = pa.schema(fields)
        data = os.path.join(self.tmp, "data", "chunk-000", "file-000.parquet")
        os.makedirs(os.path.dirname(data))
        pq.write_table(pa.Table.from_pylist(self.rows, schema=schema), data)
        meta = os.path.join(self.tmp, "meta")
        os.makedirs(os.path.join(meta, "episodes", "chunk-000"))
        pq.write_table(pa.Table.from_pylist(self.episodes), os.path.join(meta, "episodes", "chunk-000", "file-000.parquet"))
        pq.write_table(_tasks_table(self.tasks), os.path.join(meta, "tasks.parquet"))
        stats = {"observation.state": _stats(np.concatenate(self.state_all)), "action": _stats(np.concatenate(self.action_all))}
        for c in self.cameras:
            s = _stats(np.concatenate(self.pixels[c]))
            stats[self.key(c)] = {k: (np.reshape(v, (3, 1, 1)).tolist() if k != "count" else v) for k, v in s.items()}
        with open(os.path.join(meta, "stats.json"), "w") as f:
            json.dump(stats, f, indent=2)
        with open(os.path.join(meta, "info.json"), "w") as f:
            json.dump(self._info(), f, indent=2)
        for name, value in (extra_meta or {}).items():
            with open(os.path.join(meta, name), "w") as f:
                json.dump(value, f, indent=1)
        os.rename(self.tmp, self.out)

    def _info(self):
        features = {
            "observation.state": {"dtype": "float32", "shape": [len(self.state_names)], "names": self.state_names},
            "action": {"dtype": "float32", "shape": [len(self.action_names)], "names": self.action_names},
            "timestamp": {"dtype": "float32", "shape": [1], "names": None},
            "frame_index": {"dtype": "int64", "shape": [1], "names": None},
            "episode_index": {"dtype": "int64", "shape": [1], "names": None},
            "index": {"dtype": "int64", "shape": [1], "names": None},
            "task_index": {"dtype": "int64", "shape": [1], "names": None},
        }
        for c in self.cameras:
            shape = [self.size, self.size, 3]
            if self.image_format == "mp4":
                info = {"video.height": self.size, "video.width": self.size, "video.codec": self.vcodec, "video.pix_fmt": "yuv420p",
                        "video.is_depth_map": False, "video.fps": self.fps, "video.channels": 3, "has_audio": False}
                features[self.key(c)] = {"dtype": "video", "shape": shape, "names": ["height", "width", "channels"], "info": info}
            else:
                features[self.key(c)] = {"dtype": "image", "shape": shape, "names": ["height", "width", "channels"]}
        n = len(self.episodes)
        return {
            "codebase_version": "v3.0", "robot_type": self.robot_type, "total_episodes": n, "total_frames": self.frames,
            "total_tasks": len(self.tasks), "chunks_size": 1000, "data_files_size_in_mb": 100, "video_files_size_in_mb": 500,
            "fps": self.fps, "splits": {"train": f"0:{n}"},
            "data_path": "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet",
            "video_path": "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4" if self.image_format == "mp4" else None,
            "features": features,
        }


def _png(img):
    import io

    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(img).save(buf, format="PNG")
    return buf.getvalue()


def _tasks_table(tasks):
    """As LeRobot writes it: pandas frame {task_index} indexed by the task string."""
    table = pa.table({"task_index": pa.array(range(len(tasks)), pa.int64()), "__index_level_0__": pa.array(tasks, pa.string())})
    pandas = {"index_columns": ["__index_level_0__"], "column_indexes": [{"name": None, "field_name": None, "pandas_type": "unicode", "numpy_type": "object", "metadata": {"encoding": "UTF-8"}}],
              "columns": [{"name": "task_index", "field_name": "task_index", "pandas_type": "int64", "numpy_type": "int64", "metadata": None},
                          {"name": None, "field_name": "__index_level_0__", "pandas_type": "unicode", "numpy_type": "object", "metadata": None}],
              "creator": {"library": "pyarrow", "version": pa.__version__}, "pandas_version": "2.2.3"}
    return table.replace_schema_metadata({b"pandas": json.dumps(pandas).encode()})
