//! Data-parallel training over MPI (issue 38), with `--features mpi` and Open MPI's `mpirun`: two
//! ranks train what one process trains on the same global batch and what `train.accumulate = 2`
//! trains (without and with SyncBN), resume bit-identically, and end together on a damaged file
//! in one rank's shard or a rank that stops answering.
#![cfg(feature = "mpi")]

mod common;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{assert_same_weights, fixtures, lafm_bin};
use lafm::nn::read_safetensors;

/// Max |loss difference| at the logged steps and max |tensor difference| after 50 steps allowed
/// between a 2-rank run and one process with the same global batch (values O(1)). The runs do the
/// same arithmetic in another summation order only: MPI adds the two halves' gradients where one
/// process sums all rows inside one matmul, and matmuls run over 4 rows instead of 8. Each such
/// difference is ~1e-7 relative; 50 AdamW steps grow it (measured: 1e-7 in the losses, 7.5e-7 in
/// the parameters, identical between 2 ranks and `accumulate = 2`).
const LOSS_TOL: f64 = 1e-5;
const TOL: f32 = 1e-4;

/// `mpirun -np N lafm train ARGS` (1 thread per rank), as root too (CI), over shared memory.
fn mpirun(np: usize, args: &[&str], env: &[(&str, &str)]) -> Command {
    let mut c = Command::new("mpirun");
    c.args(["--allow-run-as-root", "--oversubscribe", "--bind-to", "none", "--tag-output", "-np", &np.to_string()])
        .args(["-x", "RAYON_NUM_THREADS=1", "-x", "LAFM_COLLECTIVE_TIMEOUT_S"])
        .arg(env!("CARGO_BIN_EXE_lafm"))
        .arg("train")
        .args(args)
        // Containers often forbid the cross-memory-attach single-copy path of Open MPI's vader BTL.
        .env("OMPI_MCA_btl_vader_single_copy_mechanism", "none")
        .env("LAFM_COLLECTIVE_TIMEOUT_S", "120");
    for (k, v) in env {
        c.env(k, v);
    }
    c
}

fn ok(out: Output, what: &str) -> String {
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{what} failed:\n{text}");
    text
}

/// A small tiny-preset policy with dropout (so the per-item streams matter) and logging every 5 steps.
fn small(out: &Path, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = [
        "--preset",
        "tiny",
        "--dataset",
        "synthetic:modes",
        "--steps",
        "50",
        "--quiet",
        "--set",
        "model.d_model=32",
        "--set",
        "model.ff_dim=64",
        "--set",
        "model.enc_layers=1",
        "--set",
        "model.dec_layers=1",
        "--set",
        "model.dropout=0.1",
        "--set",
        "model.backbone.image_size=16",
        "--set",
        "model.backbone.channels=[8,16]",
        "--set",
        "train.batch_size=8",
        "--set",
        "train.warmup_steps=5",
        "--set",
        "train.log_every=5",
        "--set",
        "train.checksum_every=10",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for e in extra {
        a.extend(["--set".to_string(), e.to_string()]);
    }
    a.extend(["--out".to_string(), out.display().to_string()]);
    a
}

fn refs(a: &[String]) -> Vec<&str> {
    a.iter().map(String::as_str).collect()
}

/// One process, 1 thread.
fn single(args: &[String]) -> String {
    ok(lafm_bin().arg("train").args(args).env("RAYON_NUM_THREADS", "1").output().unwrap(), "lafm train")
}

fn losses(run: &Path) -> Vec<(u64, f64)> {
    std::fs::read_to_string(run.join("metrics.jsonl"))
        .unwrap()
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            (v["step"].as_u64().unwrap(), v["loss"].as_f64().unwrap())
        })
        .collect()
}

fn tensors(run: &Path) -> HashMap<String, Vec<f32>> {
    read_safetensors(&run.join("checkpoint/model.safetensors"))
        .unwrap()
        .into_iter()
        .map(|(k, t)| (k, t.to_dtype(candle_core::DType::F32).unwrap().flatten_all().unwrap().to_vec1::<f32>().unwrap()))
        .collect()
}

/// The largest loss and parameter (and buffer) differences between runs `a` and `b`, after
/// checking they logged the same steps and hold the same tensors.
fn compare(a: &Path, b: &Path) -> (f64, f32) {
    let (la, lb) = (losses(a), losses(b));
    assert_eq!(la.iter().map(|x| x.0).collect::<Vec<_>>(), lb.iter().map(|x| x.0).collect::<Vec<_>>(), "logged steps");
    let loss = la.iter().zip(&lb).map(|(x, y)| (x.1 - y.1).abs()).fold(0.0, f64::max);
    let (ta, tb) = (tensors(a), tensors(b));
    assert_eq!(ta.len(), tb.len());
    let (mut worst, mut name, mut at) = (0f32, "", (0.0, 0.0));
    for (k, va) in &ta {
        for (x, y) in va.iter().zip(&tb[k]) {
            if (x - y).abs() > worst {
                (worst, name, at) = ((x - y).abs(), k, (*x, *y));
            }
        }
    }
    eprintln!("{} vs {}: max |loss diff| {loss:e}, max |tensor diff| {worst:e} ({name}: {} vs {})", a.display(), b.display(), at.0, at.1);
    (loss, worst)
}

fn assert_equivalent(a: &Path, b: &Path) {
    let (loss, worst) = compare(a, b);
    assert!(loss <= LOSS_TOL && worst <= TOL, "{} and {} differ: loss {loss:e}, tensors {worst:e}", a.display(), b.display());
}

#[test]
fn two_ranks_train_what_one_process_and_accumulation_train() {
    let tmp = tempfile::tempdir().unwrap();
    let (one, acc, two) = (tmp.path().join("one"), tmp.path().join("acc"), tmp.path().join("two"));
    single(&small(&one, &[]));
    single(&small(&acc, &["train.accumulate=2"]));
    ok(mpirun(2, &refs(&small(&two, &[])), &[]).output().unwrap(), "mpirun -np 2 lafm train");
    assert_equivalent(&one, &two);
    assert_equivalent(&one, &acc);
    assert_equivalent(&acc, &two);
    // The world size is recorded; resuming on another number of ranks is refused.
    let state: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(two.join("checkpoint/state.json")).unwrap()).unwrap();
    assert_eq!(state["world"], 2);
    let out = lafm_bin().args(["train", "--resume"]).arg(&two).args(["--steps", "60", "--quiet"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("trained on 2 rank(s) and resumes on 1"), "{err}");
}

#[test]
fn sync_batch_norm_across_ranks_matches_one_process() {
    let tmp = tempfile::tempdir().unwrap();
    let path = |n: &str| tmp.path().join(n);
    let (one, plain, two, local) = (path("one"), path("plain"), path("two"), path("local"));
    // ResNet18 with train-mode BatchNorm at 64x64 (layer4: 2x2 maps), 20 steps at lr 1e-4.
    let resnet = ["model.backbone.kind=\"resnet18\"", "model.backbone.image_size=64", "train.lr=1e-4"];
    let args = |out: &Path, extra: &[&str]| {
        let mut a = small(out, &[&resnet[..], extra].concat());
        let i = a.iter().position(|x| x == "50").unwrap();
        a[i] = "20".into();
        a
    };
    single(&args(&one, &[]));
    // The same process on the primitive-op path (BatchNorm from sums, like SyncBN, and every other
    // op unfused): this configuration's float reduction-order noise. Its backbone learns through
    // near-zero, cancelling gradients that AdamW normalises to lr-sized steps, so that noise reaches
    // ~1e-3 in layer4's weights and ~1e-1 in its running variances within 20 steps.
    ok(
        lafm_bin().arg("train").args(args(&plain, &[])).env("RAYON_NUM_THREADS", "1").env("LAFM_PRIMITIVE_OPS", "1").output().unwrap(),
        "primitive ops",
    );
    ok(mpirun(2, &refs(&args(&two, &[])), &[]).output().unwrap(), "mpirun -np 2 lafm train (SyncBN)");
    ok(mpirun(2, &refs(&args(&local, &["train.sync_batch_norm=false"])), &[]).output().unwrap(), "local BN statistics");
    let (noise_loss, noise) = compare(&one, &plain);
    let (loss, worst) = compare(&one, &two);
    // SyncBN: the loss curve within LOSS_TOL, parameters and statistics within the noise (measured:
    // loss 1e-6; tensors 0.04 against 0.12).
    assert!(
        loss <= LOSS_TOL.max(2.0 * noise_loss) && worst <= 2.0 * noise,
        "SyncBN differs: loss {loss:e}, tensors {worst:e}, noise {noise:e}"
    );
    // Local statistics (asked for) normalise each half on its own: another run (measured: loss 4e-4, tensors 0.95).
    let (loss, worst) = compare(&one, &local);
    assert!(loss > 10.0 * LOSS_TOL && worst > 2.0 * noise, "local statistics should change the run: loss {loss:e}, tensors {worst:e}");
}

#[test]
fn a_two_rank_checkpoint_resumes_bit_identically() {
    let tmp = tempfile::tempdir().unwrap();
    let (full, split) = (tmp.path().join("full"), tmp.path().join("split"));
    // A constant learning rate: the first part's --steps does not change the schedule.
    let constant = tmp.path().join("constant.toml");
    std::fs::write(&constant, "[train]\nschedule = \"constant\"\n").unwrap();
    let with_file = |out: &Path| [small(out, &[]), vec!["--config".into(), constant.display().to_string()]].concat();
    ok(mpirun(2, &refs(&with_file(&full)), &[]).output().unwrap(), "uninterrupted");
    let mut first = with_file(&split);
    let i = first.iter().position(|x| x == "50").unwrap();
    first[i] = "25".into();
    ok(mpirun(2, &refs(&first), &[]).output().unwrap(), "first part");
    let resume = ["--resume".to_string(), split.display().to_string(), "--steps".into(), "50".into(), "--quiet".into()];
    ok(mpirun(2, &refs(&resume), &[]).output().unwrap(), "resumed");
    assert_same_weights(&full, &split);
    let opt = |r: &Path| std::fs::read(r.join("checkpoint/optimizer.safetensors")).unwrap();
    assert!(opt(&full) == opt(&split), "optimizer state differs");
    assert_eq!(losses(&full), losses(&split));
}

fn copy_dir(src: &Path, dst: &Path) {
    std::fs::create_dir_all(dst).unwrap();
    for e in std::fs::read_dir(src).unwrap() {
        let e = e.unwrap();
        let to = dst.join(e.file_name());
        if e.file_type().unwrap().is_dir() { copy_dir(&e.path(), &to) } else { std::fs::copy(e.path(), &to).map(|_| ()).unwrap() }
    }
}

#[test]
fn a_damaged_file_in_one_shard_stops_every_rank_and_keeps_the_checkpoint() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("lerobot");
    copy_dir(&fixtures().join("lerobot/v21_video"), &data);
    let run = tmp.path().join("run");
    let args = |steps: &str| -> Vec<String> {
        let mut a = small(&run, &["data.val_fraction=0.0", "data.workers=0", "model.backbone.image_size=32"]);
        let i = a.iter().position(|x| x == "synthetic:modes").unwrap();
        a[i] = data.display().to_string();
        let i = a.iter().position(|x| x == "50").unwrap();
        a[i] = steps.into();
        a.extend(["--method".into(), "fm".into()]);
        a
    };
    ok(mpirun(2, &refs(&args("2")), &[]).output().unwrap(), "healthy run");
    let ckpt = |f: &str| std::fs::read(run.join("checkpoint").join(f)).unwrap();
    let before = (ckpt("model.safetensors"), ckpt("state.json"));
    let bad = "videos/chunk-000/observation.images.wrist/episode_000001.mp4";
    std::fs::write(data.join(bad), b"not a video").unwrap();
    let resume = ["--resume".to_string(), run.display().to_string(), "--steps".into(), "40".into(), "--quiet".into()];
    let out = mpirun(2, &refs(&resume), &[]).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(!out.status.success(), "a damaged video must stop the run:\n{text}");
    for rank in 0..2 {
        let tag = format!(",{rank}]<stderr>:error:");
        let line = text.lines().find(|l| l.contains(&tag)).unwrap_or_else(|| panic!("rank {rank} printed no error:\n{text}"));
        assert!(line.contains("loading the step's batch failed on rank") && line.contains("episode_000001.mp4"), "{line}");
    }
    assert!(before == (ckpt("model.safetensors"), ckpt("state.json")), "the last checkpoint changed");
}

/// The pids of `pid`'s child processes (Linux).
fn children(pid: u32) -> Vec<u32> {
    std::fs::read_to_string(format!("/proc/{pid}/task/{pid}/children"))
        .unwrap_or_default()
        .split_whitespace()
        .filter_map(|p| p.parse().ok())
        .collect()
}

#[test]
fn a_rank_that_stops_answering_ends_the_run_at_the_timeout() {
    let tmp = tempfile::tempdir().unwrap();
    let run: PathBuf = tmp.path().join("run");
    let mut args = small(&run, &["train.log_every=1"]);
    let i = args.iter().position(|x| x == "50").unwrap();
    args[i] = "100000".into();
    let mut cmd = mpirun(2, &refs(&args), &[]);
    cmd.env("LAFM_COLLECTIVE_TIMEOUT_S", "10").stdout(Stdio::piped()).stderr(Stdio::piped());
    let mut child = cmd.spawn().unwrap();
    let start = Instant::now();
    while !run.join("metrics.jsonl").is_file() || std::fs::read_to_string(run.join("metrics.jsonl")).unwrap().lines().count() < 3 {
        assert!(start.elapsed() < Duration::from_secs(120), "training did not start");
        std::thread::sleep(Duration::from_millis(100));
    }
    let ranks = children(child.id());
    assert_eq!(ranks.len(), 2, "mpirun's children: {ranks:?}");
    // SAFETY: signals to the rank processes this test started.
    unsafe { libc::kill(ranks[1] as i32, libc::SIGSTOP) };
    let stopped = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(stopped.elapsed() < Duration::from_secs(90), "the run hangs after a rank stopped");
        std::thread::sleep(Duration::from_millis(200));
    };
    unsafe { libc::kill(ranks[1] as i32, libc::SIGCONT) };
    let out = child.wait_with_output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(!status.success(), "{text}");
    assert!(text.contains("did not complete within 10 s"), "{text}");
}
