//! LeRobot dataset folders (codebase v3.0 and v2.1, SPEC §4): metadata, per-frame columns, camera
//! frames from PNG image features or mp4 video (`video`), training samples and the v3.0 writer.

pub mod frames;
pub mod samples;
pub mod table;
pub mod validate;
pub mod video;
pub mod writer;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, bail};
use serde::Serialize;
use serde_json::Value;

pub use frames::Camera;
pub use samples::LeRobotSamples;
pub use writer::{NewEpisode, write_dataset, write_with_column};

/// LeRobot's timestamp tolerance (`tolerance_s`), seconds.
pub const TOLERANCE_S: f64 = 1e-4;

/// Columns every LeRobot frame table has.
pub const INDEX_COLUMNS: [&str; 5] = ["timestamp", "frame_index", "episode_index", "index", "task_index"];

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Version {
    #[serde(rename = "v3.0")]
    V30,
    #[serde(rename = "v2.1")]
    V21,
}

/// One entry of `info.json` `features`.
#[derive(Clone, Debug, Serialize)]
pub struct Feature {
    pub name: String,
    pub dtype: String,
    pub shape: Vec<usize>,
    /// The codec of a video feature.
    pub codec: Option<String>,
}

impl Feature {
    pub fn is_camera(&self) -> bool {
        self.dtype == "image" || self.dtype == "video"
    }
}

/// Where one episode's frames of one video camera are.
#[derive(Clone, Debug)]
pub struct VideoRef {
    pub file: PathBuf,
    /// (chunk_index, file_index) of `file` in v3.0 terms.
    pub index: (usize, usize),
    pub from_timestamp: f64,
}

#[derive(Clone, Debug)]
pub struct Episode {
    pub index: usize,
    pub tasks: Vec<String>,
    /// Global frame range [from, to).
    pub from: usize,
    pub to: usize,
    pub data_file: PathBuf,
    /// (chunk_index, file_index) of `data_file` in v3.0 terms (v2.1: one file per episode).
    pub data_index: (usize, usize),
    /// Video file per video camera key.
    pub videos: BTreeMap<String, VideoRef>,
}

/// Statistics of one feature (per dimension, flattened), as in `meta/stats.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stats {
    pub mean: Vec<f64>,
    pub std: Vec<f64>,
    pub min: Vec<f64>,
    pub max: Vec<f64>,
    pub count: u64,
}

impl Stats {
    /// Pools per-episode statistics (exact mean and variance of the union).
    pub fn aggregate(parts: &[Stats]) -> Option<Stats> {
        let first = parts.first()?;
        let d = first.mean.len();
        let n: u64 = parts.iter().map(|p| p.count).sum();
        if n == 0 || parts.iter().any(|p| p.mean.len() != d) {
            return None;
        }
        let mut s = Stats { mean: vec![0.0; d], std: vec![0.0; d], min: first.min.clone(), max: first.max.clone(), count: n };
        for p in parts {
            for j in 0..d {
                s.mean[j] += p.mean[j] * p.count as f64 / n as f64;
                s.min[j] = s.min[j].min(p.min[j]);
                s.max[j] = s.max[j].max(p.max[j]);
            }
        }
        for p in parts {
            for j in 0..d {
                s.std[j] += p.count as f64 * (p.std[j].powi(2) + (p.mean[j] - s.mean[j]).powi(2)) / n as f64;
            }
        }
        s.std.iter_mut().for_each(|v| *v = v.sqrt());
        Some(s)
    }

    /// Statistics of rows of width `d`.
    pub fn compute(values: &[f32], d: usize) -> Stats {
        let n = values.len() / d.max(1);
        let mut s =
            Stats { mean: vec![0.0; d], std: vec![0.0; d], min: vec![f64::INFINITY; d], max: vec![f64::NEG_INFINITY; d], count: n as u64 };
        for row in values.chunks(d) {
            for (j, &v) in row.iter().enumerate() {
                let v = v as f64;
                s.mean[j] += v / n as f64;
                s.min[j] = s.min[j].min(v);
                s.max[j] = s.max[j].max(v);
            }
        }
        for row in values.chunks(d) {
            for (j, &v) in row.iter().enumerate() {
                s.std[j] += (v as f64 - s.mean[j]).powi(2) / n as f64;
            }
        }
        s.std.iter_mut().for_each(|v| *v = v.sqrt());
        s
    }

    fn from_json(v: &Value, what: &str) -> anyhow::Result<Stats> {
        // The numbers of field `k`, nested lists flattened (None: no such field).
        let numbers = |k: &str, kind: &str| -> anyhow::Result<Option<Vec<f64>>> {
            let Some(x) = v.get(k) else { return Ok(None) };
            let mut out = Vec::new();
            flatten(x, &mut out).with_context(|| format!("{what}: '{k}' is not {kind}"))?;
            Ok(Some(out))
        };
        let list = |k: &str| -> anyhow::Result<Vec<f64>> { numbers(k, "a list of numbers")?.with_context(|| format!("{what}: no '{k}'")) };
        let count = numbers("count", "a number")?.and_then(|c| c.first().copied()).unwrap_or(0.0) as u64;
        Ok(Stats { mean: list("mean")?, std: list("std")?, min: list("min")?, max: list("max")?, count })
    }

    pub fn to_feature_stats(&self) -> crate::data::FeatureStats {
        let f = |v: &[f64]| v.iter().map(|&x| x as f32).collect();
        crate::data::FeatureStats { mean: f(&self.mean), std: f(&self.std), min: f(&self.min), max: f(&self.max) }
    }
}

fn flatten(v: &Value, out: &mut Vec<f64>) -> Option<()> {
    match v {
        Value::Number(n) => out.push(n.as_f64()?),
        Value::Array(a) => {
            for x in a {
                flatten(x, out)?;
            }
        }
        _ => return None,
    }
    Some(())
}

/// Episodes, task strings and statistics read from `meta/`.
type Meta = (Vec<Episode>, Vec<String>, BTreeMap<String, Stats>);

/// Per-frame columns held in memory (everything but camera frames).
#[derive(Default)]
pub struct Columns {
    pub timestamp: Vec<f32>,
    pub frame_index: Vec<i64>,
    pub episode_index: Vec<i64>,
    pub task_index: Vec<i64>,
    /// Numeric features: (values, width).
    pub numeric: BTreeMap<String, (Vec<f32>, usize)>,
    /// Integer per-frame columns other than the index columns (e.g. `latent_action`).
    pub integer: BTreeMap<String, Vec<i64>>,
}

/// An opened LeRobot dataset folder.
pub struct LeRobotDataset {
    pub root: PathBuf,
    pub version: Version,
    pub fps: f64,
    pub features: Vec<Feature>,
    pub episodes: Vec<Episode>,
    /// Task strings by task_index.
    pub tasks: Vec<String>,
    /// Statistics per feature: from meta/stats.json, else aggregated per-episode stats, else computed.
    pub stats: BTreeMap<String, Stats>,
    pub columns: Columns,
    pub(crate) cache: frames::FrameCache,
    pub(crate) videos: video::Pool,
    pub(crate) png_files: frames::PngFiles,
}

fn read_json(path: &Path) -> anyhow::Result<Value> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: not valid JSON", path.display()))
}

fn read_jsonl(path: &Path) -> anyhow::Result<Vec<Value>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| serde_json::from_str(l).with_context(|| format!("{}: line {} is not valid JSON", path.display(), i + 1)))
        .collect()
}

/// Fills a LeRobot path template such as `data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet`.
pub fn fill_template(template: &str, vars: &[(&str, usize)], video_key: Option<&str>) -> anyhow::Result<String> {
    let mut out = String::new();
    let mut rest = template;
    while let Some(open) = rest.find('{') {
        out.push_str(&rest[..open]);
        let close = rest[open..].find('}').with_context(|| format!("path template '{template}': unclosed '{{'"))? + open;
        let spec = &rest[open + 1..close];
        let (name, fmt) = spec.split_once(':').unwrap_or((spec, ""));
        if name == "video_key" {
            out.push_str(video_key.with_context(|| format!("path template '{template}': video_key outside a video path"))?);
        } else {
            let v = vars.iter().find(|(k, _)| *k == name).with_context(|| format!("path template '{template}': unknown field '{name}'"))?.1;
            let width: usize = fmt.trim_start_matches('0').trim_end_matches('d').parse().unwrap_or(0);
            out.push_str(&format!("{v:0width$}"));
        }
        rest = &rest[close + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

impl LeRobotDataset {
    /// Opens and checks a dataset folder: metadata, every data file's index columns, timestamps.
    pub fn open(root: &Path) -> anyhow::Result<Self> {
        let info_path = root.join("meta/info.json");
        anyhow::ensure!(root.is_dir(), "{}: not a dataset folder", root.display());
        let info = read_json(&info_path)?;
        let file = info_path.display();
        let version = match info.get("codebase_version").and_then(Value::as_str) {
            Some("v3.0") => Version::V30,
            Some("v2.1") => Version::V21,
            Some(v) => bail!("{file}: codebase_version '{v}' is not supported (readable: v3.0, v2.1)"),
            None => bail!("{file}: no codebase_version"),
        };
        let fps =
            info.get("fps").and_then(Value::as_f64).filter(|f| *f > 0.0).with_context(|| format!("{file}: fps missing or not positive"))?;
        let feats = info.get("features").and_then(Value::as_object).with_context(|| format!("{file}: no features"))?;
        let mut features = Vec::new();
        for (name, f) in feats {
            let dtype = f.get("dtype").and_then(Value::as_str).with_context(|| format!("{file}: feature '{name}' has no dtype"))?;
            let shape = f
                .get("shape")
                .and_then(Value::as_array)
                .map(|s| s.iter().filter_map(Value::as_u64).map(|x| x as usize).collect())
                .unwrap_or_default();
            let codec = f.pointer("/info/video.codec").and_then(Value::as_str).map(String::from);
            features.push(Feature { name: name.clone(), dtype: dtype.into(), shape, codec });
        }
        for c in INDEX_COLUMNS {
            anyhow::ensure!(feats.contains_key(c), "{file}: feature '{c}' missing (every LeRobot dataset has it)");
        }
        let str_field = |k: &str| info.get(k).and_then(Value::as_str).map(String::from);
        let data_path = str_field("data_path").with_context(|| format!("{file}: no data_path"))?;
        let video_path = str_field("video_path");
        let video_keys: Vec<String> = features.iter().filter(|f| f.dtype == "video").map(|f| f.name.clone()).collect();
        anyhow::ensure!(video_keys.is_empty() || video_path.is_some(), "{file}: video features but video_path is null");
        let chunks_size = info.get("chunks_size").and_then(Value::as_u64).unwrap_or(1000) as usize;

        let (episodes, tasks, mut stats) = match version {
            Version::V30 => Self::meta_v30(root, &data_path, video_path.as_deref(), &video_keys)?,
            Version::V21 => Self::meta_v21(root, &data_path, video_path.as_deref(), &video_keys, chunks_size)?,
        };
        if let Some(total) = info.get("total_episodes").and_then(Value::as_u64) {
            let listed = episodes.len();
            anyhow::ensure!(total as usize == listed, "{file}: total_episodes is {total} but the episode metadata lists {listed}");
        }
        let total_frames = episodes.last().map_or(0, |e| e.to);
        if let Some(total) = info.get("total_frames").and_then(Value::as_u64) {
            anyhow::ensure!(total as usize == total_frames, "{file}: total_frames is {total} but the episodes hold {total_frames}");
        }
        let columns = Self::read_columns(root, &features, &episodes, fps, tasks.len())?;
        for (name, (v, w)) in &columns.numeric {
            stats.entry(name.clone()).or_insert_with(|| Stats::compute(v, *w));
        }
        Ok(Self {
            root: root.to_path_buf(),
            version,
            fps,
            features,
            episodes,
            tasks,
            stats,
            columns,
            cache: frames::FrameCache::new(0),
            videos: video::Pool::default(),
            png_files: Default::default(),
        })
    }

    fn meta_v30(root: &Path, data_path: &str, video_path: Option<&str>, video_keys: &[String]) -> anyhow::Result<Meta> {
        let dir = root.join("meta/episodes");
        let mut files = Vec::new();
        for chunk in std::fs::read_dir(&dir).with_context(|| format!("{}: missing (v3.0 episode metadata)", dir.display()))? {
            let chunk = chunk?.path();
            if chunk.is_dir() {
                for f in std::fs::read_dir(&chunk)? {
                    let f = f?.path();
                    if f.extension().is_some_and(|e| e == "parquet") {
                        files.push(f);
                    }
                }
            }
        }
        files.sort();
        anyhow::ensure!(!files.is_empty(), "{}: no episode parquet files", dir.display());
        let mut episodes = Vec::new();
        for path in &files {
            let b = table::read(path, None)?;
            let idx = table::i64_column(&b, "episode_index", path)?;
            let tasks = table::string_list_column(&b, "tasks", path)?;
            let from = table::i64_column(&b, "dataset_from_index", path)?;
            let to = table::i64_column(&b, "dataset_to_index", path)?;
            let dchunk = table::i64_column(&b, "data/chunk_index", path)?;
            let dfile = table::i64_column(&b, "data/file_index", path)?;
            let mut vids = Vec::new();
            for k in video_keys {
                let c = table::i64_column(&b, &format!("videos/{k}/chunk_index"), path)?;
                let f = table::i64_column(&b, &format!("videos/{k}/file_index"), path)?;
                let ts = from_timestamps(&b, &format!("videos/{k}/from_timestamp"), path)?;
                vids.push((k, c, f, ts));
            }
            for i in 0..idx.len() {
                anyhow::ensure!(
                    from[i] >= 0 && to[i] >= from[i],
                    "{}: episode {} has dataset_from_index {} > dataset_to_index {}",
                    path.display(),
                    idx[i],
                    from[i],
                    to[i]
                );
                let rel = fill_template(data_path, &[("chunk_index", dchunk[i] as usize), ("file_index", dfile[i] as usize)], None)?;
                let mut videos = BTreeMap::new();
                for (k, c, f, ts) in &vids {
                    let tpl = video_path.expect("checked: video features have a video_path");
                    let rel = fill_template(tpl, &[("chunk_index", c[i] as usize), ("file_index", f[i] as usize)], Some(k))?;
                    videos.insert(
                        k.to_string(),
                        VideoRef { file: root.join(rel), index: (c[i] as usize, f[i] as usize), from_timestamp: ts[i] },
                    );
                }
                episodes.push(Episode {
                    index: idx[i] as usize,
                    tasks: tasks[i].clone(),
                    from: from[i] as usize,
                    to: to[i] as usize,
                    data_file: root.join(rel),
                    data_index: (dchunk[i] as usize, dfile[i] as usize),
                    videos,
                });
            }
        }
        episodes.sort_by_key(|e| e.index);
        check_episodes(&episodes, &dir)?;
        let tpath = root.join("meta/tasks.parquet");
        let b = table::read(&tpath, None)?;
        let tidx = table::i64_column(&b, "task_index", &tpath)?;
        let names = table::column_names(&tpath)?;
        let col = ["task", "__index_level_0__"]
            .into_iter()
            .find(|c| names.iter().any(|n| n == c))
            .with_context(|| format!("{}: no task string column ('task' or the pandas index '__index_level_0__')", tpath.display()))?;
        let tstr = table::string_column(&b, col, &tpath)?;
        let tasks = order_tasks(tidx, tstr, &tpath)?;
        let spath = root.join("meta/stats.json");
        let mut stats = BTreeMap::new();
        if spath.exists() {
            let v = read_json(&spath)?;
            for (k, s) in v.as_object().with_context(|| format!("{}: not an object", spath.display()))? {
                if s.get("mean").is_some() {
                    stats.insert(k.clone(), Stats::from_json(s, &format!("{}: feature '{k}'", spath.display()))?);
                }
            }
        }
        Ok((episodes, tasks, stats))
    }

    fn meta_v21(root: &Path, data_path: &str, video_path: Option<&str>, video_keys: &[String], chunks_size: usize) -> anyhow::Result<Meta> {
        let epath = root.join("meta/episodes.jsonl");
        let mut rows = read_jsonl(&epath)?;
        rows.sort_by_key(|r| r.get("episode_index").and_then(Value::as_u64).unwrap_or(u64::MAX));
        let mut episodes = Vec::new();
        let mut from = 0usize;
        for (line, r) in rows.iter().enumerate() {
            let index = r
                .get("episode_index")
                .and_then(Value::as_u64)
                .with_context(|| format!("{}: entry {} has no episode_index", epath.display(), line + 1))? as usize;
            let length =
                r.get("length").and_then(Value::as_u64).with_context(|| format!("{}: episode {index} has no length", epath.display()))?
                    as usize;
            let tasks = r
                .get("tasks")
                .and_then(Value::as_array)
                .map(|t| t.iter().filter_map(Value::as_str).map(String::from).collect())
                .unwrap_or_default();
            let chunk = index / chunks_size.max(1);
            let vars = [("episode_chunk", chunk), ("episode_index", index)];
            let data_file = root.join(fill_template(data_path, &vars, None)?);
            let mut videos = BTreeMap::new();
            for k in video_keys {
                let rel = fill_template(video_path.expect("checked: video features have a video_path"), &vars, Some(k))?;
                videos
                    .insert(k.clone(), VideoRef { file: root.join(rel), index: (chunk, index % chunks_size.max(1)), from_timestamp: 0.0 });
            }
            episodes.push(Episode {
                index,
                tasks,
                from,
                to: from + length,
                data_file,
                data_index: (chunk, index % chunks_size.max(1)),
                videos,
            });
            from += length;
        }
        check_episodes(&episodes, &epath)?;
        let tpath = root.join("meta/tasks.jsonl");
        let no = |i: usize, what: &str| format!("{}: line {} has no {what}", tpath.display(), i + 1);
        let (tidx, tstr) = read_jsonl(&tpath)?
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let index = r.get("task_index").and_then(Value::as_i64).with_context(|| no(i, "task_index"))?;
                Ok((index, r.get("task").and_then(Value::as_str).with_context(|| no(i, "task"))?.to_string()))
            })
            .collect::<anyhow::Result<(Vec<_>, Vec<_>)>>()?;
        let tasks = order_tasks(tidx, tstr, &tpath)?;
        let mut stats = BTreeMap::new();
        let spath = root.join("meta/stats.json");
        let ep_stats = root.join("meta/episodes_stats.jsonl");
        if spath.exists() {
            let v = read_json(&spath)?;
            for (k, s) in v.as_object().with_context(|| format!("{}: not an object", spath.display()))? {
                stats.insert(k.clone(), Stats::from_json(s, &format!("{}: feature '{k}'", spath.display()))?);
            }
        } else if ep_stats.exists() {
            let mut parts: BTreeMap<String, Vec<Stats>> = BTreeMap::new();
            for (i, r) in read_jsonl(&ep_stats)?.iter().enumerate() {
                let s = r
                    .get("stats")
                    .and_then(Value::as_object)
                    .with_context(|| format!("{}: line {} has no stats", ep_stats.display(), i + 1))?;
                for (k, v) in s {
                    parts
                        .entry(k.clone())
                        .or_default()
                        .push(Stats::from_json(v, &format!("{}: line {} feature '{k}'", ep_stats.display(), i + 1))?);
                }
            }
            for (k, p) in parts {
                if let Some(s) = Stats::aggregate(&p) {
                    stats.insert(k, s);
                }
            }
        }
        Ok((episodes, tasks, stats))
    }

    fn read_columns(root: &Path, features: &[Feature], episodes: &[Episode], fps: f64, num_tasks: usize) -> anyhow::Result<Columns> {
        let mut c = Columns::default();
        let mut files: Vec<&Path> = episodes.iter().map(|e| e.data_file.as_path()).collect();
        files.dedup();
        let numeric: Vec<&Feature> =
            features.iter().filter(|f| !f.is_camera() && f.dtype != "string" && !INDEX_COLUMNS.contains(&f.name.as_str())).collect();
        let mut cols: Vec<&str> = INDEX_COLUMNS.to_vec();
        cols.extend(numeric.iter().map(|f| f.name.as_str()));
        for path in files {
            anyhow::ensure!(path.exists(), "{}: data file missing", path.display());
            let names = table::column_names(path)?;
            for f in features.iter().filter(|f| f.dtype != "video") {
                anyhow::ensure!(
                    names.contains(&f.name),
                    "{}: no column for feature '{}' (listed in meta/info.json)",
                    path.display(),
                    f.name
                );
            }
            let b = table::read(path, Some(&cols))?;
            let index = table::i64_column(&b, "index", path)?;
            let expected = c.timestamp.len() as i64;
            if let Some(pos) = index.iter().enumerate().position(|(i, &v)| v != expected + i as i64) {
                bail!(
                    "{}: row {pos} has index {} but {} was expected (frames must be stored in global index order)",
                    path.display(),
                    index[pos],
                    expected + pos as i64
                );
            }
            c.timestamp.extend(table::f32_column(&b, "timestamp", path)?.0);
            c.frame_index.extend(table::i64_column(&b, "frame_index", path)?);
            c.episode_index.extend(table::i64_column(&b, "episode_index", path)?);
            c.task_index.extend(table::i64_column(&b, "task_index", path)?);
            for f in &numeric {
                if f.dtype == "int64" && f.shape.iter().product::<usize>() <= 1 {
                    c.integer.entry(f.name.clone()).or_default().extend(table::i64_column(&b, &f.name, path)?);
                } else {
                    let (v, w) = table::f32_column(&b, &f.name, path)?;
                    let slot = c.numeric.entry(f.name.clone()).or_insert((Vec::new(), w));
                    anyhow::ensure!(
                        slot.1 == w || v.is_empty(),
                        "{}: column '{}' has width {w}, other files {}",
                        path.display(),
                        f.name,
                        slot.1
                    );
                    slot.0.extend(v);
                }
            }
        }
        let total = episodes.last().map_or(0, |e| e.to);
        anyhow::ensure!(
            c.timestamp.len() == total,
            "{}: data files hold {} frames but the episodes cover {total}",
            root.display(),
            c.timestamp.len()
        );
        for e in episodes {
            for g in e.from..e.to {
                let (fi, ei) = (c.frame_index[g], c.episode_index[g]);
                anyhow::ensure!(
                    ei as usize == e.index && fi as usize == g - e.from,
                    "{}: frame {g} has episode_index {ei}, frame_index {fi}; expected episode {}, frame {}",
                    e.data_file.display(),
                    e.index,
                    g - e.from
                );
                let ts = c.timestamp[g] as f64;
                let want = fi as f64 / fps;
                anyhow::ensure!(
                    (ts - want).abs() <= TOLERANCE_S + want * 1e-6,
                    "{}: frame {g} (episode {}, frame_index {fi}) has timestamp {ts:.6} s but frame_index / fps = {want:.6} s (tolerance {TOLERANCE_S} s)",
                    e.data_file.display(),
                    e.index
                );
                let t = c.task_index[g];
                anyhow::ensure!(
                    t >= 0 && (t as usize) < num_tasks,
                    "{}: frame {g} has task_index {t}, but there are {num_tasks} tasks",
                    e.data_file.display()
                );
            }
        }
        Ok(c)
    }

    pub fn fps(&self) -> f64 {
        self.fps
    }

    pub fn num_frames(&self) -> usize {
        self.episodes.last().map_or(0, |e| e.to)
    }

    pub fn feature(&self, name: &str) -> Option<&Feature> {
        self.features.iter().find(|f| f.name == name)
    }

    /// Image and video feature names.
    pub fn camera_keys(&self) -> Vec<String> {
        self.features.iter().filter(|f| f.is_camera()).map(|f| f.name.clone()).collect()
    }

    /// The episode holding global frame `g`.
    pub fn episode_of(&self, g: usize) -> Option<&Episode> {
        let i = self.episodes.partition_point(|e| e.to <= g);
        self.episodes.get(i).filter(|e| e.from <= g)
    }

    /// Enables a decoded-frame cache of `mb` MiB (native resolution RGB), shared by all cameras.
    pub fn set_cache_mb(&mut self, mb: usize) {
        self.cache = frames::FrameCache::new(mb << 20);
    }

    /// One camera as a [`crate::data::FrameSource`] (the LAM's frame-pair input).
    pub fn camera(self: &Arc<Self>, key: &str) -> anyhow::Result<Camera> {
        Camera::new(self.clone(), key)
    }
}

fn from_timestamps(b: &[arrow_array::RecordBatch], name: &str, path: &Path) -> anyhow::Result<Vec<f64>> {
    use arrow_array::cast::AsArray;
    let mut out = Vec::new();
    for batch in b {
        let c = batch.column_by_name(name).with_context(|| format!("{}: no column '{name}'", path.display()))?;
        let c = arrow_cast::cast(c, &arrow_schema::DataType::Float64)?;
        out.extend_from_slice(c.as_primitive::<arrow_array::types::Float64Type>().values());
    }
    Ok(out)
}

fn check_episodes(episodes: &[Episode], path: &Path) -> anyhow::Result<()> {
    let mut next = 0;
    for (i, e) in episodes.iter().enumerate() {
        anyhow::ensure!(
            e.index == i,
            "{}: episode indices must be 0..{}, found {} at position {i}",
            path.display(),
            episodes.len(),
            e.index
        );
        anyhow::ensure!(
            e.from == next,
            "{}: episode {i} starts at frame {} but the previous episode ends at {next}",
            path.display(),
            e.from
        );
        next = e.to;
    }
    Ok(())
}

fn order_tasks(idx: Vec<i64>, names: Vec<String>, path: &Path) -> anyhow::Result<Vec<String>> {
    let n = idx.len();
    let mut tasks = vec![None; n];
    for (i, name) in idx.into_iter().zip(names) {
        let slot = usize::try_from(i)
            .ok()
            .and_then(|i| tasks.get_mut(i))
            .with_context(|| format!("{}: task_index {i} out of range 0..{n}", path.display()))?;
        anyhow::ensure!(slot.is_none(), "{}: task_index {i} appears twice", path.display());
        *slot = Some(name);
    }
    Ok(tasks.into_iter().map(|t| t.expect("every slot filled: indices are distinct and in range")).collect())
}

/// What `lafm dataset info` prints.
#[derive(Serialize)]
pub struct Summary {
    pub root: PathBuf,
    pub codebase_version: Version,
    pub episodes: usize,
    pub frames: usize,
    pub fps: f64,
    pub features: Vec<Feature>,
    pub cameras: Vec<String>,
    pub tasks: Vec<String>,
    /// Features with statistics (from the files or computed).
    pub stats: Vec<String>,
}

impl LeRobotDataset {
    pub fn summary(&self) -> Summary {
        Summary {
            root: self.root.clone(),
            codebase_version: self.version,
            episodes: self.episodes.len(),
            frames: self.num_frames(),
            fps: self.fps,
            features: self.features.clone(),
            cameras: self.camera_keys(),
            tasks: self.tasks.clone(),
            stats: self.stats.keys().cloned().collect(),
        }
    }
}

impl std::fmt::Display for Summary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = match self.codebase_version {
            Version::V30 => "v3.0",
            Version::V21 => "v2.1",
        };
        writeln!(f, "dataset           {}", self.root.display())?;
        writeln!(f, "codebase_version  {v}")?;
        writeln!(f, "episodes          {}", self.episodes)?;
        writeln!(f, "frames            {}", self.frames)?;
        writeln!(f, "fps               {}", self.fps)?;
        writeln!(f, "features")?;
        for x in &self.features {
            let codec = x.codec.as_ref().map(|c| format!(" ({c})")).unwrap_or_default();
            writeln!(f, "  {:<32} {:<8} {:?}{codec}", x.name, x.dtype, x.shape)?;
        }
        writeln!(f, "tasks             {}", self.tasks.len())?;
        for (i, t) in self.tasks.iter().enumerate() {
            writeln!(f, "  {i:>4}  {t}")?;
        }
        Ok(())
    }
}
