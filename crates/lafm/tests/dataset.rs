//! LeRobot reader, samples, loader and writer on fixtures written by the independent Python
//! writer (tools/datasets/make_fixtures.py: pyarrow + PyAV), v3.0 and v2.1, PNG / AV1 / H.264.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;

use lafm::data::DataConfig;
use lafm::data::lerobot::{LeRobotDataset, LeRobotSamples, Version, validate::validate, write_with_column};
use lafm::data::{Dataset, FrameSource, NormMode, Split};

const TOP: &str = "observation.images.top";
const WRIST: &str = "observation.images.wrist";
const EPISODES: [(usize, usize); 3] = [(0, 12), (12, 21), (21, 36)];
const SIZE: usize = 64;

fn fx(name: &str) -> PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join("lerobot").join(name)
}

fn source(cam: &str) -> Vec<u8> {
    std::fs::read(fx("source").join(format!("{cam}.rgb"))).unwrap()
}

/// PSNR (dB) of a CHW [0, 1] frame against source frame `g` (HWC u8).
fn psnr(chw: &[f32], src: &[u8], g: usize) -> f64 {
    let plane = SIZE * SIZE;
    let base = g * plane * 3;
    let mut se = 0f64;
    for p in 0..plane {
        for c in 0..3 {
            let d = chw[c * plane + p] as f64 * 255.0 - src[base + p * 3 + c] as f64;
            se += d * d;
        }
    }
    let mse = se / (plane * 3) as f64;
    if mse == 0.0 { f64::INFINITY } else { 10.0 * (255f64.powi(2) / mse).log10() }
}

fn copy_dir(src: &Path, dst: &Path) {
    std::fs::create_dir_all(dst).unwrap();
    for e in std::fs::read_dir(src).unwrap() {
        let e = e.unwrap();
        let to = dst.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &to);
        } else {
            std::fs::copy(e.path(), to).unwrap();
        }
    }
}

fn edit(path: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains(from), "{} lacks {from}", path.display());
    std::fs::write(path, text.replacen(from, to, 1)).unwrap();
}

fn all_episodes() -> DataConfig {
    DataConfig { val_fraction: 0.0, ..Default::default() }
}

fn err(r: anyhow::Result<impl Sized>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => format!("{e:#}"),
    }
}

#[test]
fn opens_v30_and_v21_layouts() {
    for (name, version, cams) in [
        ("v30_video", Version::V30, vec![TOP, WRIST]),
        ("v30_image", Version::V30, vec![TOP]),
        ("v21_video", Version::V21, vec![TOP, WRIST]),
        ("v21_image", Version::V21, vec![TOP]),
    ] {
        let ds = LeRobotDataset::open(&fx(name)).unwrap();
        assert_eq!(ds.version, version, "{name}");
        assert_eq!((ds.fps(), ds.num_frames()), (10.0, 36), "{name}");
        let ranges: Vec<(usize, usize)> = ds.episodes.iter().map(|e| (e.from, e.to)).collect();
        assert_eq!(ranges, EPISODES, "{name}");
        assert_eq!(ds.tasks, ["pick up the red cube", "open the top drawer"], "{name}");
        assert_eq!(ds.episodes[1].tasks, ["open the top drawer"], "{name}");
        assert_eq!(ds.camera_keys(), cams, "{name}");
        assert_eq!(ds.columns.task_index[12..21], [1; 9], "{name}");
        assert_eq!(ds.feature("observation.state").unwrap().shape, [3], "{name}");
    }
    let ds = LeRobotDataset::open(&fx("v30_video")).unwrap();
    assert_eq!(ds.feature(TOP).unwrap().codec.as_deref(), Some("av1"));
    assert_eq!(ds.feature(WRIST).unwrap().codec.as_deref(), Some("h264"));
    // Episodes 0-1 share file-000, episode 2 is in file-001 at from_timestamp 0.
    assert_eq!(ds.episodes[1].videos[TOP].from_timestamp, 1.2);
    assert_eq!(ds.episodes[2].videos[TOP].index, (0, 1));
}

#[test]
fn frames_decode_to_the_source_pixels() {
    for name in ["v30_video", "v21_video", "v30_image", "v21_image"] {
        let ds = Arc::new(LeRobotDataset::open(&fx(name)).unwrap());
        for cam in ds.camera_keys() {
            let src = source(&cam);
            let source_cam = ds.camera(&cam).unwrap();
            assert_eq!(source_cam.episodes(), EPISODES.map(|(a, b)| a..b).to_vec());
            // Backwards, so every frame needs a seek (no cache is enabled).
            for g in (0..36).rev() {
                let frame = source_cam.frame(g, SIZE).unwrap();
                let p = psnr(&frame, &src, g);
                let floor = if name.ends_with("image") { 60.0 } else { 30.0 };
                assert!(p > floor, "{name} {cam} frame {g}: PSNR {p:.1} dB");
                let other = if g + 1 < 36 { g + 1 } else { g - 1 };
                let q = psnr(&frame, &src, other);
                assert!(p > q + 3.0, "{name} {cam} frame {g}: {p:.1} dB vs neighbour {q:.1} dB");
            }
            // The decoded-frame cache (filled by forward decoding) hands out the same frames.
            let mut cached = LeRobotDataset::open(&fx(name)).unwrap();
            cached.set_cache_mb(16);
            let cached = Arc::new(cached).camera(&cam).unwrap();
            for g in (0..36).chain([20, 3, 35, 12]) {
                assert_eq!(cached.frame(g, 48).unwrap(), source_cam.frame(g, 48).unwrap(), "{name} {cam} cached frame {g}");
            }
            let small = source_cam.frame(5, 32).unwrap();
            assert_eq!(small.len(), 3 * 32 * 32);
            assert!(small.iter().all(|v| (0.0..=1.0).contains(v)));
        }
    }
}

#[test]
fn chunks_and_pads_at_episode_borders() {
    for name in ["v30_video", "v21_image"] {
        let ds = Arc::new(LeRobotDataset::open(&fx(name)).unwrap());
        let s = LeRobotSamples::new(ds, Split::Train, 32, 5, &all_episodes()).unwrap();
        assert_eq!(s.len(), 36);
        let norm = s.spec().norm.clone().unwrap();
        let raw = |i: usize| {
            let x = s.get(i).unwrap();
            let (mut a, mut st) = (x.actions.clone(), x.state.clone());
            norm.action.unnormalize(norm.mode, &mut a);
            norm.state.unnormalize(norm.mode, &mut st);
            (a, st, x.action_is_pad, x.task_index)
        };
        // Frame 10 of episode 0 (12 frames): 11, then clamped copies of 11, padded.
        let (a, st, pad, task) = raw(10);
        let first: Vec<f32> = a.chunks(2).map(|r| r[0]).collect();
        for (g, w) in first.iter().zip([10.0, 11.0, 11.0, 11.0, 11.0]) {
            assert!((g - w).abs() < 1e-3, "{name}: {first:?}");
        }
        assert_eq!(pad, [false, false, true, true, true], "{name}");
        assert!((st[1] - 1.0).abs() < 1e-4 && (st[0]).abs() < 1e-4, "{name}: {st:?}");
        assert_eq!(task, 0);
        // First frame of episode 1: a full chunk, no pads, task 1.
        let (a, st, pad, task) = raw(12);
        let first: Vec<f32> = a.chunks(2).map(|r| r[0]).collect();
        for (g, w) in first.iter().zip([100.0, 101.0, 102.0, 103.0, 104.0]) {
            assert!((g - w).abs() < 1e-3, "{name}: {first:?}");
        }
        assert!((a[3] + 0.5).abs() < 1e-4, "{name}: second action dim {}", a[3]);
        assert_eq!(pad, [false; 5]);
        assert_eq!(task, 1);
        assert!((st[0] - 1.0).abs() < 1e-4 && st[1].abs() < 1e-4);
        // Last frame of the dataset: all but the first step padded.
        let (_, _, pad, _) = raw(35);
        assert_eq!(pad, [false, true, true, true, true]);
        let x = s.get(3).unwrap();
        assert_eq!(x.images.len(), s.spec().cameras.len());
        assert_eq!(x.images[0].len(), 3 * 32 * 32);
        assert_eq!(x.latent_action, None);
        assert_eq!(s.spec().num_labels, None);
    }
}

#[test]
fn stats_match_the_data_in_both_layouts() {
    let v30 = LeRobotDataset::open(&fx("v30_image")).unwrap();
    let v21 = LeRobotDataset::open(&fx("v21_image")).unwrap();
    for key in ["observation.state", "action"] {
        let (vals, w) = &v30.columns.numeric[key];
        let computed = lafm::data::lerobot::Stats::compute(vals, *w);
        // v3.0 from meta/stats.json, v2.1 pooled from episodes_stats.jsonl.
        for (what, s) in [("stats.json", &v30.stats[key]), ("episodes_stats.jsonl", &v21.stats[key])] {
            assert_eq!(s.count, 36, "{key} {what}");
            for (a, b) in [(&s.mean, &computed.mean), (&s.std, &computed.std), (&s.min, &computed.min), (&s.max, &computed.max)] {
                for (x, y) in a.iter().zip(b.iter()) {
                    assert!((x - y).abs() < 1e-5 * y.abs().max(1.0), "{key} {what}: {a:?} vs computed {b:?}");
                }
            }
        }
    }
    // Normalised state: mean 0 / std 1, or [-1, 1].
    for (mode, lo, hi) in [(NormMode::MeanStd, None, None), (NormMode::MinMax, Some(-1.0), Some(1.0))] {
        let cfg = DataConfig { norm: mode, ..all_episodes() };
        let s = LeRobotSamples::new(Arc::new(LeRobotDataset::open(&fx("v30_image")).unwrap()), Split::Train, 32, 1, &cfg).unwrap();
        let a: Vec<f32> = (0..36).map(|i| s.get(i).unwrap().actions[0]).collect();
        let mean = a.iter().sum::<f32>() / 36.0;
        let std = (a.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / 36.0).sqrt();
        let (mn, mx) = a.iter().fold((f32::MAX, f32::MIN), |(l, h), &x| (l.min(x), h.max(x)));
        match (lo, hi) {
            (Some(l), Some(h)) => assert!((mn - l).abs() < 1e-5 && (mx - h).abs() < 1e-5, "{mode:?}: {mn} {mx}"),
            _ => assert!(mean.abs() < 1e-4 && (std - 1.0).abs() < 1e-4, "{mode:?}: {mean} {std}"),
        }
    }
}

#[test]
fn stats_are_computed_when_missing() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("ds");
    copy_dir(&fx("v21_image"), &root);
    std::fs::remove_file(root.join("meta/episodes_stats.jsonl")).unwrap();
    let ds = LeRobotDataset::open(&root).unwrap();
    let with = LeRobotDataset::open(&fx("v21_image")).unwrap();
    for (a, b) in ds.stats["action"].mean.iter().zip(&with.stats["action"].mean) {
        assert!((a - b).abs() < 1e-5);
    }
    assert!(validate(&root).iter().any(|p| p.contains("no meta/stats.json")));
}

#[test]
fn episode_level_split() {
    let ds = Arc::new(LeRobotDataset::open(&fx("v30_image")).unwrap());
    let cfg = DataConfig { val_fraction: 0.34, ..Default::default() };
    let train = LeRobotSamples::new(ds.clone(), Split::Train, 32, 2, &cfg).unwrap();
    let val = LeRobotSamples::new(ds.clone(), Split::Val, 32, 2, &cfg).unwrap();
    let mut frames: Vec<usize> = (0..train.len()).map(|i| train.frame_of(i)).chain((0..val.len()).map(|i| val.frame_of(i))).collect();
    frames.sort();
    assert_eq!(frames, (0..36).collect::<Vec<_>>());
    let val_eps: std::collections::BTreeSet<usize> = (0..val.len()).map(|i| ds.episode_of(val.frame_of(i)).unwrap().index).collect();
    assert_eq!(val_eps.len(), 1);
    let e = &ds.episodes[*val_eps.first().unwrap()];
    assert_eq!(val.len(), e.to - e.from, "validation holds whole episodes");
}

#[test]
fn bad_inputs_give_one_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let fresh = |name: &str, tag: &str| {
        let root = dir.path().join(tag);
        copy_dir(&fx(name), &root);
        root
    };
    // Truncated parquet.
    let root = fresh("v30_video", "truncated");
    let f = root.join("data/chunk-000/file-000.parquet");
    let len = std::fs::metadata(&f).unwrap().len();
    std::fs::OpenOptions::new().write(true).open(&f).unwrap().set_len(len / 2).unwrap();
    let e = err(LeRobotDataset::open(&root));
    assert!(e.contains("file-000.parquet") && e.contains("parquet"), "{e}");
    // Missing mp4: reading a frame of it names the file; validate lists it.
    let root = fresh("v30_video", "missing_mp4");
    let mp4 = root.join("videos/observation.images.top/chunk-000/file-001.mp4");
    std::fs::remove_file(&mp4).unwrap();
    let ds = Arc::new(LeRobotDataset::open(&root).unwrap());
    let e = err(ds.camera(TOP).unwrap().frame(30, 32));
    assert!(e.contains("file-001.mp4") && e.contains("missing"), "{e}");
    assert!(ds.camera(TOP).unwrap().frame(3, 32).is_ok(), "other files still read");
    let problems = validate(&root);
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert!(problems[0].contains("file-001.mp4"), "{problems:?}");
    // Corrupt mp4 bytes.
    let root = fresh("v21_video", "corrupt_mp4");
    std::fs::write(root.join("videos/chunk-000/observation.images.wrist/episode_000001.mp4"), b"not a video").unwrap();
    let ds = Arc::new(LeRobotDataset::open(&root).unwrap());
    let e = err(ds.camera(WRIST).unwrap().frame(14, 32));
    assert!(e.contains("episode_000001.mp4"), "{e}");
    // Wrong codebase_version.
    let root = fresh("v30_image", "version");
    edit(&root.join("meta/info.json"), "\"v3.0\"", "\"v9.9\"");
    let e = err(LeRobotDataset::open(&root));
    assert!(e.contains("info.json") && e.contains("codebase_version 'v9.9' is not supported"), "{e}");
    // Timestamps out of tolerance (fps no longer matches the timestamps).
    let root = fresh("v21_image", "timestamps");
    edit(&root.join("meta/info.json"), "\"fps\": 10", "\"fps\": 12");
    let e = err(LeRobotDataset::open(&root));
    assert!(e.contains("episode_000000.parquet") && e.contains("timestamp") && e.contains("tolerance"), "{e}");
    // A missing data file.
    let root = fresh("v21_image", "missing_parquet");
    std::fs::remove_file(root.join("data/chunk-000/episode_000002.parquet")).unwrap();
    let e = err(LeRobotDataset::open(&root));
    assert!(e.contains("episode_000002.parquet") && e.contains("missing"), "{e}");
    // Unknown feature names in the data config.
    let ds = Arc::new(LeRobotDataset::open(&fx("v30_video")).unwrap());
    let cfg = DataConfig { cameras: vec!["observation.images.nope".into()], ..Default::default() };
    let e = err(LeRobotSamples::new(ds.clone(), Split::Train, 32, 4, &cfg));
    assert!(e.contains("data.cameras") && e.contains("observation.images.nope") && e.contains(TOP) && e.contains(WRIST), "{e}");
    let cfg = DataConfig { state_key: "observation.joints".into(), ..Default::default() };
    let e = err(LeRobotSamples::new(ds, Split::Train, 32, 4, &cfg));
    assert!(e.contains("data.state_key") && e.contains("observation.joints") && e.contains("observation.state"), "{e}");
}

#[test]
fn dataset_info_and_validate_cli() {
    let out = Command::new(env!("CARGO_BIN_EXE_lafm")).args(["dataset", "info"]).arg(fx("v30_video")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    for want in [
        "codebase_version  v3.0",
        "episodes          3",
        "frames            36",
        "fps               10",
        "[64, 64, 3] (av1)",
        "[64, 64, 3] (h264)",
        "open the top drawer",
    ] {
        assert!(text.contains(want), "missing '{want}' in\n{text}");
    }
    let out = Command::new(env!("CARGO_BIN_EXE_lafm")).args(["dataset", "info", "--json"]).arg(fx("v21_image")).output().unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!((v["codebase_version"].as_str(), v["episodes"].as_u64(), v["frames"].as_u64()), (Some("v2.1"), Some(3), Some(36)));
    for name in ["v30_video", "v21_video", "v30_image", "v21_image"] {
        let out = Command::new(env!("CARGO_BIN_EXE_lafm")).args(["dataset", "validate"]).arg(fx(name)).output().unwrap();
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
    }
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("ds");
    copy_dir(&fx("v21_video"), &root);
    std::fs::remove_file(root.join("videos/chunk-000/observation.images.top/episode_000000.mp4")).unwrap();
    std::fs::remove_file(root.join("videos/chunk-000/observation.images.wrist/episode_000002.mp4")).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_lafm")).args(["dataset", "validate"]).arg(&root).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("2 problem(s)") && err.contains("episode_000000.mp4") && err.contains("episode_000002.mp4"), "{err}");
}

/// `lafm dataset frames`: the PNGs are the frames training decodes (pixel for pixel), the sheet
/// holds them in a grid, and an existing sheet or a missing episode is refused.
#[test]
fn dataset_frames_cli_writes_what_training_decodes() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("frames");
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_lafm")).args(["dataset", "frames"]).arg(fx("v30_video")).args(args).output().unwrap()
    };
    let o = run(&["--camera", TOP, "--episode", "1", "--every", "2", "--out", out_dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ds = LeRobotDataset::open(&fx("v30_video")).unwrap();
    let (from, to) = EPISODES[1];
    let read = |p: &Path| lafm::data::lerobot::frames::decode_png(&std::fs::read(p).unwrap()).unwrap();
    for (k, g) in (from..to).step_by(2).enumerate() {
        let png = read(&out_dir.join(format!("frame_{:06}.png", 2 * k)));
        assert_eq!(png.data, ds.frame_rgb(TOP, g).unwrap().data, "frame {g}");
    }
    assert!(!out_dir.join(format!("frame_{:06}.png", 1)).exists());
    let sheet = read(&out_dir.join("sheet.png"));
    let n = (to - from).div_ceil(2); // 5 frames: 3 columns, 2 rows
    assert_eq!((n, sheet.width, sheet.height), (5, 3 * 66 - 2, 2 * 66 - 2));
    let o = run(&["--camera", TOP, "--episode", "1", "--out", out_dir.to_str().unwrap()]);
    assert!(
        !o.status.success() && String::from_utf8_lossy(&o.stderr).contains("sheet.png: exists"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = run(&["--camera", TOP, "--episode", "7", "--out", dir.path().join("x").to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("no episode 7 (episodes 0..=2)"), "{}", String::from_utf8_lossy(&o.stderr));
    let o = run(&["--camera", "observation.images.side", "--episode", "0", "--out", dir.path().join("y").to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("no camera 'observation.images.side'"), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn writer_adds_a_label_column_as_v30() {
    let dir = tempfile::tempdir().unwrap();
    let labels: Vec<i64> = (0..36).map(|i| (i * 7 % 5) as i64).collect();
    for name in ["v21_video", "v30_video", "v30_image"] {
        let dst = dir.path().join(format!("{name}_labelled"));
        write_with_column(&fx(name), &dst, "latent_action", &labels).unwrap();
        assert!(validate(&dst).is_empty(), "{name}: {:?}", validate(&dst));
        let src = Arc::new(LeRobotDataset::open(&fx(name)).unwrap());
        let out = Arc::new(LeRobotDataset::open(&dst).unwrap());
        assert_eq!(out.version, Version::V30);
        assert_eq!(out.columns.integer["latent_action"], labels);
        assert_eq!(out.feature("latent_action").unwrap().dtype, "int64");
        assert_eq!(out.tasks, src.tasks);
        assert_eq!(out.columns.numeric, src.columns.numeric);
        assert_eq!(out.stats["latent_action"].max, [4.0]);
        let (a, b) = (&out.stats["action"], &src.stats["action"]);
        for (x, y) in a.mean.iter().chain(&a.std).chain(&a.min).zip(b.mean.iter().chain(&b.std).chain(&b.min)) {
            assert!((x - y).abs() < 1e-9, "{name}: stats {a:?} vs {b:?}");
        }
        for cam in src.camera_keys() {
            for g in [0, 11, 12, 20, 21, 35] {
                assert_eq!(
                    out.camera(&cam).unwrap().frame(g, 32).unwrap(),
                    src.camera(&cam).unwrap().frame(g, 32).unwrap(),
                    "{name} {cam} {g}"
                );
            }
        }
        let s = LeRobotSamples::new(out, Split::Train, 32, 3, &all_episodes()).unwrap();
        assert_eq!(s.spec().num_labels, Some(5));
        assert_eq!(s.get(13).unwrap().latent_action, Some(labels[13] as u32));
        // Labelling the labelled copy again replaces the column.
        let again = dir.path().join(format!("{name}_relabelled"));
        let zeros = vec![0i64; 36];
        write_with_column(&dst, &again, "latent_action", &zeros).unwrap();
        assert_eq!(LeRobotDataset::open(&again).unwrap().columns.integer["latent_action"], zeros);
        let e = err(write_with_column(&fx(name), &dst, "latent_action", &labels));
        assert!(e.contains("already exists"), "{e}");
    }
    let leftovers =
        |d: &Path| std::fs::read_dir(d).unwrap().filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().contains("partial")).count();
    // Wrong number of values: nothing written.
    let dst = dir.path().join("short");
    let e = err(write_with_column(&fx("v30_image"), &dst, "latent_action", &labels[..10]));
    assert!(e.contains("10 values") && e.contains("36 frames"), "{e}");
    assert!(!dst.exists());
    // A failure midway (a video missing at copy time): no destination, no partial folder.
    let broken = dir.path().join("broken_src");
    copy_dir(&fx("v30_video"), &broken);
    std::fs::remove_file(broken.join("videos/observation.images.wrist/chunk-000/file-001.mp4")).unwrap();
    let dst = dir.path().join("from_broken");
    let e = err(write_with_column(&broken, &dst, "latent_action", &labels));
    assert!(e.contains("file-001.mp4"), "{e}");
    assert!(!dst.exists());
    assert_eq!(leftovers(dir.path()), 0);
}

#[test]
fn threaded_loader_matches_the_inline_order() {
    let ds: Arc<dyn Dataset> = Arc::new(
        LeRobotSamples::new(Arc::new(LeRobotDataset::open(&fx("v30_video")).unwrap()), Split::Train, 32, 4, &all_episodes()).unwrap(),
    );
    let run = |workers: usize| {
        let sampler = lafm::data::sampler::Sampler::new(7, ds.len(), Default::default());
        let mut l = lafm::data::loader::Loader::new(lafm::data::loader::samples(ds.clone()), sampler, 8, workers, 2);
        (0..7)
            .map(|_| {
                let (b, st) = l.next_batch().unwrap();
                (b.iter().map(|s| (s.actions.clone(), s.images[1][100])).collect::<Vec<_>>(), st)
            })
            .collect::<Vec<_>>()
    };
    let inline = run(0);
    let threaded = run(3);
    for (i, (a, b)) in inline.iter().zip(&threaded).enumerate() {
        assert_eq!(a.0, b.0, "batch {i}");
        assert_eq!(a.1, b.1, "sampler state after batch {i}");
    }
    assert_eq!(inline[4].1.epoch, 1, "36 samples / 8 per batch: epoch 1 by batch 5");
}

#[test]
fn train_cli_on_a_lerobot_folder() {
    let dir = tempfile::tempdir().unwrap();
    let labelled = dir.path().join("labelled");
    let labels: Vec<i64> = (0..36).map(|i| (i / 12) as i64).collect();
    write_with_column(&fx("v30_video"), &labelled, "latent_action", &labels).unwrap();
    for (method, data) in [("fm", fx("v21_image")), ("lafm", labelled)] {
        let out = dir.path().join(format!("run_{method}"));
        let o = Command::new(env!("CARGO_BIN_EXE_lafm"))
            .args([
                "train",
                "--preset",
                "tiny",
                "--method",
                method,
                "--steps",
                "2",
                "--quiet",
                "--set",
                "train.batch_size=8",
                "--set",
                "data.val_fraction=0.34",
            ])
            .arg("--dataset")
            .arg(&data)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{method}: {}", String::from_utf8_lossy(&o.stderr));
        let meta: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("checkpoint/config.json")).unwrap()).unwrap();
        assert_eq!(meta["spec"]["norm"]["mode"], "mean_std");
        assert_eq!(meta["spec"]["action_dim"], 2);
    }
    let o = Command::new(env!("CARGO_BIN_EXE_lafm"))
        .args(["train", "--steps", "1", "--quiet", "--set", "data.cameras=[\"observation.images.side\"]"])
        .arg("--dataset")
        .arg(fx("v30_video"))
        .arg("--out")
        .arg(dir.path().join("bad"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("observation.images.side") && e.contains(TOP), "{e}");
}

#[test]
fn writer_creates_a_dataset_from_frames() {
    use lafm::data::lerobot::{NewEpisode, frames::Rgb, write_dataset};
    let img = |e: usize, f: usize| Rgb {
        width: 20,
        height: 16,
        data: (0..20 * 16 * 3).map(|i| ((i * 7 + f * 31 + e * 101) % 256) as u8).collect(),
    };
    let episodes: Vec<NewEpisode> = [(5, "push the block"), (3, "lift the lid"), (4, "push the block")]
        .iter()
        .enumerate()
        .map(|(e, &(n, task))| NewEpisode {
            task: task.into(),
            state: (0..n).map(|f| vec![e as f32, f as f32]).collect(),
            action: (0..n).map(|f| vec![f as f32 * 0.5, -(e as f32), 1.0]).collect(),
            images: [("observation.images.cam".to_string(), (0..n).map(|f| img(e, f)).collect())].into(),
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let dst = dir.path().join("new");
    write_dataset(&dst, 15.0, &episodes).unwrap();
    assert!(validate(&dst).is_empty(), "{:?}", validate(&dst));
    let ds = LeRobotDataset::open(&dst).unwrap();
    assert_eq!((ds.version, ds.fps(), ds.num_frames()), (Version::V30, 15.0, 12));
    assert_eq!(ds.tasks, ["push the block", "lift the lid"]);
    assert_eq!(ds.columns.task_index[5..8], [1, 1, 1]);
    assert_eq!(ds.feature("observation.images.cam").unwrap().shape, [16, 20, 3]);
    assert_eq!(ds.frame_rgb("observation.images.cam", 9).unwrap().data, img(2, 1).data, "PNG round trip is lossless");
    assert_eq!(ds.columns.numeric["action"].0[3 * 6..3 * 7], [0.5, -1.0, 1.0]);
    let e = err(write_dataset(&dst, 15.0, &episodes));
    assert!(e.contains("already exists"), "{e}");
}
