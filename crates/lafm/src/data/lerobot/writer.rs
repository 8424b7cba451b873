//! LeRobot v3.0 writer: a copy of a dataset (v3.0 or v2.1) with one int64 per-frame column added
//! or replaced (the LAM's `latent_action` labels, paper §2.3). Written into a temporary folder
//! beside `dst` and renamed when complete; never overwrites, never leaves a partial dataset.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context;
use arrow_array::builder::{ListBuilder, StringBuilder};
use arrow_array::{ArrayRef, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use serde_json::{Value, json};

use super::{INDEX_COLUMNS, LeRobotDataset, Stats, table};

pub const DATA_PATH: &str = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet";
pub const VIDEO_PATH: &str = "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4";

/// Removes the temporary folder unless the write completed.
struct Partial(Option<PathBuf>);

impl Drop for Partial {
    fn drop(&mut self) {
        if let Some(p) = &self.0 {
            let _ = fs::remove_dir_all(p);
        }
    }
}

fn write_parquet(path: &Path, batches: &[RecordBatch], schema: Arc<Schema>) -> anyhow::Result<()> {
    if let Some(dir) = path.parent() {
        fs::create_dir_all(dir)?;
    }
    let file = fs::File::create(path).with_context(|| format!("{}: cannot create", path.display()))?;
    let props = WriterProperties::builder().set_compression(Compression::SNAPPY).build();
    let mut w = ArrowWriter::try_new(file, schema, Some(props)).with_context(|| format!("{}: cannot write parquet", path.display()))?;
    for b in batches {
        w.write(b).with_context(|| format!("{}: writing", path.display()))?;
    }
    w.close().with_context(|| format!("{}: finishing", path.display()))?;
    Ok(())
}

/// Copies `src` to a new v3.0 dataset `dst` with the int64 column `name` set to `values`
/// (indexed by the global frame `index`); info.json lists the feature, stats.json its statistics.
pub fn write_with_column(src: &Path, dst: &Path, name: &str, values: &[i64]) -> anyhow::Result<()> {
    anyhow::ensure!(!dst.exists(), "{}: already exists; refusing to overwrite (choose a new output folder)", dst.display());
    let ds = LeRobotDataset::open(src)?;
    anyhow::ensure!(
        values.len() == ds.num_frames(),
        "{name}: {} values for a dataset of {} frames ({})",
        values.len(),
        ds.num_frames(),
        src.display()
    );
    anyhow::ensure!(!INDEX_COLUMNS.contains(&name), "column '{name}' is one of LeRobot's index columns");
    if let Some(f) = ds.feature(name) {
        anyhow::ensure!(
            f.dtype == "int64",
            "{}: feature '{name}' exists with dtype {}; only an int64 column can be replaced",
            src.display(),
            f.dtype
        );
    }
    write_atomically(dst, |tmp| write_into(&ds, tmp, name, values))
}

/// Runs `write` on a temporary folder beside `dst`, then renames it to `dst`; the temporary
/// folder is removed if anything fails.
fn write_atomically(dst: &Path, write: impl FnOnce(&Path) -> anyhow::Result<()>) -> anyhow::Result<()> {
    let parent = dst.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    fs::create_dir_all(parent).with_context(|| format!("{}: cannot create", parent.display()))?;
    let file_name = dst.file_name().with_context(|| format!("{}: not a folder name", dst.display()))?.to_string_lossy();
    let tmp = parent.join(format!(".{file_name}.partial-{}", std::process::id()));
    if tmp.exists() {
        fs::remove_dir_all(&tmp)?;
    }
    let mut guard = Partial(Some(tmp.clone()));
    write(&tmp)?;
    anyhow::ensure!(!dst.exists(), "{}: appeared while writing; refusing to overwrite", dst.display());
    fs::rename(&tmp, dst).with_context(|| format!("renaming {} to {}", tmp.display(), dst.display()))?;
    guard.0 = None;
    Ok(())
}

fn write_into(ds: &LeRobotDataset, out: &Path, name: &str, values: &[i64]) -> anyhow::Result<()> {
    // Data files: the source's batches with the column added or replaced.
    let mut done = std::collections::BTreeSet::new();
    for e in &ds.episodes {
        if !done.insert(e.data_index) {
            continue;
        }
        let (c, f) = e.data_index;
        let rel = super::fill_template(DATA_PATH, &[("chunk_index", c), ("file_index", f)], None)?;
        let batches = table::read(&e.data_file, None)?;
        let mut out_batches = Vec::new();
        let mut schema = None;
        for b in &batches {
            let index = table::i64_column(std::slice::from_ref(b), "index", &e.data_file)?;
            let col: Int64Array = index.iter().map(|&i| values[i as usize]).collect();
            let src = b.schema();
            let kept = src.fields().iter().zip(b.columns()).filter(|(fd, _)| fd.name() != name);
            let (mut fields, mut cols): (Vec<Field>, Vec<ArrayRef>) = kept.map(|(fd, a)| (fd.as_ref().clone(), a.clone())).unzip();
            fields.push(Field::new(name, DataType::Int64, false));
            cols.push(Arc::new(col));
            let s = Arc::new(Schema::new(fields));
            out_batches.push(RecordBatch::try_new(s.clone(), cols)?);
            schema = Some(s);
        }
        let schema = schema.with_context(|| format!("{}: no rows", e.data_file.display()))?;
        write_parquet(&out.join(rel), &out_batches, schema)?;
    }
    // Videos: copied file by file.
    let keys: Vec<String> = ds.features.iter().filter(|f| f.dtype == "video").map(|f| f.name.clone()).collect();
    let mut copied = std::collections::BTreeSet::new();
    for e in &ds.episodes {
        for (k, v) in &e.videos {
            if copied.insert((k.clone(), v.index)) {
                let rel = super::fill_template(VIDEO_PATH, &[("chunk_index", v.index.0), ("file_index", v.index.1)], Some(k))?;
                let to = out.join(rel);
                fs::create_dir_all(to.parent().expect("has a parent"))?;
                fs::copy(&v.file, &to).with_context(|| format!("copying {} to {}", v.file.display(), to.display()))?;
            }
        }
    }
    fs::create_dir_all(out.join("meta/episodes/chunk-000"))?;
    write_episodes(&ds.episodes, ds.fps, &keys, &out.join("meta/episodes/chunk-000/file-000.parquet"))?;
    write_tasks(&ds.tasks, &out.join("meta/tasks.parquet"))?;

    // info.json: the source's, in v3.0 form, with the new feature.
    let info_path = ds.root.join("meta/info.json");
    let mut info: Value = serde_json::from_str(&fs::read_to_string(&info_path)?)?;
    let obj = info.as_object_mut().context("info.json is an object")?;
    obj.insert("codebase_version".into(), json!("v3.0"));
    obj.insert("data_path".into(), json!(DATA_PATH));
    obj.insert("video_path".into(), if keys.is_empty() { Value::Null } else { json!(VIDEO_PATH) });
    obj.remove("total_chunks");
    obj.remove("total_videos");
    obj.entry("chunks_size").or_insert(json!(1000));
    obj.insert("total_episodes".into(), json!(ds.episodes.len()));
    obj.insert("total_frames".into(), json!(ds.num_frames()));
    obj.insert("total_tasks".into(), json!(ds.tasks.len()));
    obj.get_mut("features")
        .and_then(Value::as_object_mut)
        .context("info.json features")?
        .insert(name.into(), json!({"dtype": "int64", "shape": [1], "names": null}));
    fs::write(out.join("meta/info.json"), serde_json::to_string_pretty(&info)?)?;

    // stats.json: the source's (or its aggregated per-episode stats) plus the new column.
    let src_stats = ds.root.join("meta/stats.json");
    let mut stats: serde_json::Map<String, Value> = if src_stats.exists() {
        serde_json::from_str(&fs::read_to_string(&src_stats)?).with_context(|| format!("{}: not valid JSON", src_stats.display()))?
    } else {
        ds.stats.iter().map(|(k, s)| (k.clone(), stats_json(s))).collect()
    };
    let as_f32: Vec<f32> = values.iter().map(|&v| v as f32).collect();
    stats.insert(name.into(), stats_json(&Stats::compute(&as_f32, 1)));
    fs::write(out.join("meta/stats.json"), serde_json::to_string_pretty(&stats)?)?;
    Ok(())
}

fn stats_json(s: &Stats) -> Value {
    json!({"mean": s.mean, "std": s.std, "min": s.min, "max": s.max, "count": [s.count]})
}

fn write_episodes(e: &[super::Episode], fps: f64, keys: &[String], path: &Path) -> anyhow::Result<()> {
    let n = e.len();
    let int = |f: &dyn Fn(usize) -> i64| -> ArrayRef { Arc::new((0..n).map(f).collect::<Int64Array>()) };
    let mut tasks = ListBuilder::new(StringBuilder::new());
    for ep in e {
        for t in &ep.tasks {
            tasks.values().append_value(t);
        }
        tasks.append(true);
    }
    let mut cols: Vec<(String, ArrayRef)> = vec![
        ("episode_index".into(), int(&|i| e[i].index as i64)),
        ("tasks".into(), Arc::new(tasks.finish())),
        ("length".into(), int(&|i| (e[i].to - e[i].from) as i64)),
        ("data/chunk_index".into(), int(&|i| e[i].data_index.0 as i64)),
        ("data/file_index".into(), int(&|i| e[i].data_index.1 as i64)),
        ("dataset_from_index".into(), int(&|i| e[i].from as i64)),
        ("dataset_to_index".into(), int(&|i| e[i].to as i64)),
    ];
    for k in keys {
        let v = |i: usize| &e[i].videos[k];
        cols.push((format!("videos/{k}/chunk_index"), int(&|i| v(i).index.0 as i64)));
        cols.push((format!("videos/{k}/file_index"), int(&|i| v(i).index.1 as i64)));
        cols.push((format!("videos/{k}/from_timestamp"), Arc::new((0..n).map(|i| v(i).from_timestamp).collect::<Float64Array>())));
        cols.push((
            format!("videos/{k}/to_timestamp"),
            Arc::new((0..n).map(|i| v(i).from_timestamp + (e[i].to - e[i].from) as f64 / fps).collect::<Float64Array>()),
        ));
    }
    cols.push(("meta/episodes/chunk_index".into(), int(&|_| 0)));
    cols.push(("meta/episodes/file_index".into(), int(&|_| 0)));
    let schema = Arc::new(Schema::new(cols.iter().map(|(k, a)| Field::new(k, a.data_type().clone(), true)).collect::<Vec<_>>()));
    let batch = RecordBatch::try_new(schema.clone(), cols.into_iter().map(|(_, a)| a).collect())?;
    write_parquet(path, &[batch], schema)
}

/// `meta/tasks.parquet` as LeRobot's pandas writer lays it out: the task string is the index.
fn write_tasks(tasks: &[String], path: &Path) -> anyhow::Result<()> {
    let pandas = json!({
        "index_columns": ["__index_level_0__"],
        "column_indexes": [{"name": null, "field_name": null, "pandas_type": "unicode", "numpy_type": "object", "metadata": {"encoding": "UTF-8"}}],
        "columns": [
            {"name": "task_index", "field_name": "task_index", "pandas_type": "int64", "numpy_type": "int64", "metadata": null},
            {"name": null, "field_name": "__index_level_0__", "pandas_type": "unicode", "numpy_type": "object", "metadata": null}
        ],
        "attributes": {}, "creator": {"library": "lafm", "version": env!("CARGO_PKG_VERSION")}, "pandas_version": "2.3.3"
    });
    let meta: std::collections::HashMap<String, String> =
        BTreeMap::from([("pandas".to_string(), pandas.to_string())]).into_iter().collect();
    let schema = Arc::new(Schema::new_with_metadata(
        vec![Field::new("task_index", DataType::Int64, true), Field::new("__index_level_0__", DataType::Utf8, true)],
        meta,
    ));
    let batch = RecordBatch::try_new(
        schema.clone(),
        vec![
            Arc::new((0..tasks.len() as i64).collect::<Int64Array>()),
            Arc::new(tasks.iter().map(|s| Some(s.as_str())).collect::<StringArray>()),
        ],
    )?;
    write_parquet(path, &[batch], schema)
}

/// One episode for [`write_dataset`]: per frame a state, an action and one RGB image per camera.
pub struct NewEpisode {
    pub task: String,
    pub state: Vec<Vec<f32>>,
    pub action: Vec<Vec<f32>>,
    /// Camera name -> frames (all cameras of all episodes the same size).
    pub images: BTreeMap<String, Vec<super::frames::Rgb>>,
}

/// Writes a new v3.0 dataset at `dst` (refusing an existing one) from frames: `observation.state`,
/// `action` and PNG `image` features, one data file, stats computed. Written to a temporary
/// folder and renamed when complete.
pub fn write_dataset(dst: &Path, fps: f64, episodes: &[NewEpisode]) -> anyhow::Result<()> {
    use arrow_array::{BinaryArray, FixedSizeListArray, Float32Array, StructArray};
    anyhow::ensure!(!dst.exists(), "{}: already exists; refusing to overwrite", dst.display());
    anyhow::ensure!(!episodes.is_empty(), "no episodes to write");
    let cams: Vec<String> = episodes[0].images.keys().cloned().collect();
    let (sd, ad) = (episodes[0].state.first().map_or(0, Vec::len), episodes[0].action.first().map_or(0, Vec::len));
    let mut tasks: Vec<String> = Vec::new();
    let (mut state, mut action, mut ts, mut fi, mut ei, mut gi, mut ti) = (vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
    let mut pngs: BTreeMap<&str, Vec<Vec<u8>>> = BTreeMap::new();
    let mut eps = Vec::new();
    let mut shapes: BTreeMap<&str, (usize, usize)> = BTreeMap::new();
    for (e, ep) in episodes.iter().enumerate() {
        let n = ep.state.len();
        anyhow::ensure!(n > 0 && ep.action.len() == n, "episode {e}: {} states, {} actions (need equal, > 0)", n, ep.action.len());
        anyhow::ensure!(ep.images.keys().eq(cams.iter()), "episode {e}: cameras differ from episode 0's");
        let t = match tasks.iter().position(|t| *t == ep.task) {
            Some(t) => t,
            None => {
                tasks.push(ep.task.clone());
                tasks.len() - 1
            }
        };
        let from = gi.len();
        for f in 0..n {
            anyhow::ensure!(
                ep.state[f].len() == sd && ep.action[f].len() == ad,
                "episode {e} frame {f}: state/action widths differ from episode 0's"
            );
            state.extend_from_slice(&ep.state[f]);
            action.extend_from_slice(&ep.action[f]);
            ts.push((f as f64 / fps) as f32);
            fi.push(f as i64);
            ei.push(e as i64);
            gi.push(gi.len() as i64);
            ti.push(t as i64);
        }
        for (cam, frames) in &ep.images {
            anyhow::ensure!(frames.len() == n, "episode {e}: camera '{cam}' has {} frames for {n} states", frames.len());
            for img in frames {
                let shape = *shapes.entry(cam.as_str()).or_insert((img.height, img.width));
                anyhow::ensure!(
                    shape == (img.height, img.width) && img.data.len() == img.width * img.height * 3,
                    "episode {e}: camera '{cam}' frames must all be {}x{} RGB",
                    shape.1,
                    shape.0
                );
                pngs.entry(cam.as_str()).or_default().push(img.to_png()?);
            }
        }
        eps.push(super::Episode {
            index: e,
            tasks: vec![ep.task.clone()],
            from,
            to: gi.len(),
            data_file: PathBuf::new(),
            data_index: (0, 0),
            videos: BTreeMap::new(),
        });
    }
    let list = |v: &[f32], d: usize| -> anyhow::Result<ArrayRef> {
        Ok(Arc::new(FixedSizeListArray::try_new(
            Arc::new(Field::new("item", DataType::Float32, true)),
            d as i32,
            Arc::new(Float32Array::from(v.to_vec())),
            None,
        )?))
    };
    let mut cols: Vec<(String, ArrayRef)> = vec![("observation.state".into(), list(&state, sd)?), ("action".into(), list(&action, ad)?)];
    for (cam, b) in &pngs {
        let bytes: ArrayRef = Arc::new(BinaryArray::from_iter_values(b.iter()));
        let paths: ArrayRef = Arc::new(StringArray::from(vec![None::<&str>; b.len()]));
        let st = StructArray::from(vec![
            (Arc::new(Field::new("bytes", DataType::Binary, true)), bytes),
            (Arc::new(Field::new("path", DataType::Utf8, true)), paths),
        ]);
        cols.push((cam.to_string(), Arc::new(st)));
    }
    cols.push(("timestamp".into(), Arc::new(Float32Array::from(ts))));
    for (k, v) in [("frame_index", fi), ("episode_index", ei), ("index", gi.clone()), ("task_index", ti)] {
        cols.push((k.into(), Arc::new(Int64Array::from(v))));
    }
    let schema = Arc::new(Schema::new(cols.iter().map(|(k, a)| Field::new(k, a.data_type().clone(), true)).collect::<Vec<_>>()));
    let batch = RecordBatch::try_new(schema.clone(), cols.into_iter().map(|(_, a)| a).collect())?;

    write_atomically(dst, |tmp| {
        write_parquet(&tmp.join(super::fill_template(DATA_PATH, &[("chunk_index", 0), ("file_index", 0)], None)?), &[batch], schema)?;
        fs::create_dir_all(tmp.join("meta/episodes/chunk-000"))?;
        write_episodes(&eps, fps, &[], &tmp.join("meta/episodes/chunk-000/file-000.parquet"))?;
        write_tasks(&tasks, &tmp.join("meta/tasks.parquet"))?;
        let mut features = serde_json::Map::new();
        features.insert("observation.state".into(), json!({"dtype": "float32", "shape": [sd], "names": null}));
        features.insert("action".into(), json!({"dtype": "float32", "shape": [ad], "names": null}));
        for (cam, (h, w)) in &shapes {
            features.insert(cam.to_string(), json!({"dtype": "image", "shape": [h, w, 3], "names": ["height", "width", "channels"]}));
        }
        features.insert("timestamp".into(), json!({"dtype": "float32", "shape": [1], "names": null}));
        for k in ["frame_index", "episode_index", "index", "task_index"] {
            features.insert(k.into(), json!({"dtype": "int64", "shape": [1], "names": null}));
        }
        let info = json!({
            "codebase_version": "v3.0", "robot_type": null, "total_episodes": eps.len(), "total_frames": gi.len(),
            "total_tasks": tasks.len(), "chunks_size": 1000, "data_files_size_in_mb": 100, "video_files_size_in_mb": 200,
            "fps": fps, "splits": {"train": format!("0:{}", eps.len())}, "data_path": DATA_PATH, "video_path": null, "features": features,
        });
        fs::write(tmp.join("meta/info.json"), serde_json::to_string_pretty(&info)?)?;
        let mut stats = serde_json::Map::new();
        stats.insert("observation.state".into(), stats_json(&Stats::compute(&state, sd)));
        stats.insert("action".into(), stats_json(&Stats::compute(&action, ad)));
        fs::write(tmp.join("meta/stats.json"), serde_json::to_string_pretty(&stats)?)?;
        Ok(())
    })
}
