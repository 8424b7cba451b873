//! LIBERO end to end (ignored: they need sim/.venv with LIBERO and its scene assets, `bash sim/setup.sh
//! --libero-assets`): `libero record` writes a real LeRobot dataset from LIBERO episodes, `lafm train`
//! fits a tiny policy on it, `lafm serve --mapping libero` serves it, and `libero eval` (openpi's
//! LIBERO client conventions) runs one episode of every suite through the real openpi-client; and the
//! client's bad-input errors (unknown suite, missing assets, a server with the wrong action dimension).

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

/// openpi's `examples/libero/main.py` step limits.
const SUITES: [(&str, u64); 5] =
    [("libero_spatial", 220), ("libero_object", 280), ("libero_goal", 300), ("libero_10", 520), ("libero_90", 400)];
const EXECUTE: u64 = 5;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn libero() -> Command {
    let bin = root().join("sim/.venv/bin/libero");
    assert!(bin.is_file(), "{} missing: run bash sim/setup.sh --libero-assets", bin.display());
    Command::new(bin)
}

fn lafm() -> Command {
    Command::new(env!("CARGO_BIN_EXE_lafm"))
}

fn run(cmd: &mut Command, what: &str) -> Output {
    let out = cmd.output().unwrap();
    assert!(out.status.success(), "{what} failed:\n{}\n{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    out
}

/// `lafm serve` on a free port; killed on drop.
struct Served(Child, String);

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn serve(ckpt: &Path, mapping: &str) -> Served {
    let mut child =
        lafm().args(["serve", "--port", "0", "--mapping", mapping, "--checkpoint"]).arg(ckpt).stderr(Stdio::piped()).spawn().unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let first = lines.next().expect("serve printed nothing").unwrap();
    let url =
        first.split_whitespace().find(|w| w.starts_with("ws://")).unwrap_or_else(|| panic!("no ws:// address in '{first}'")).to_string();
    std::thread::spawn(move || for _ in lines {});
    Served(child, url)
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
#[ignore = "needs sim/.venv with LIBERO assets (sim/setup.sh --libero-assets); about 30 min"]
fn libero_record_train_serve_eval_every_suite() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("libero_data");
    run(
        libero()
            .args(["record", "--suite", "libero_spatial", "--tasks", "0", "--episodes", "1", "--steps", "24", "--size", "64", "--out"])
            .arg(&data),
        "libero record",
    );
    let info = json(&data.join("meta/info.json"));
    assert_eq!(info["codebase_version"], "v3.0");
    assert_eq!(info["fps"], 20);
    assert_eq!(info["features"]["observation.state"]["shape"], serde_json::json!([8]));
    assert_eq!(info["features"]["action"]["shape"], serde_json::json!([7]));
    for cam in ["observation.images.image", "observation.images.wrist_image"] {
        assert_eq!(info["features"][cam]["shape"], serde_json::json!([64, 64, 3]), "{cam}");
    }
    run(lafm().args(["dataset", "validate"]).arg(&data), "lafm dataset validate");
    let ckpt = dir.path().join("run");
    run(
        lafm()
            .args("train --preset tiny --method fm --steps 2 --set model.backbone.image_size=64 --quiet --dataset".split(' '))
            .arg(&data)
            .arg("--out")
            .arg(&ckpt),
        "lafm train",
    );
    let served = serve(&ckpt, "libero");
    let videos = dir.path().join("videos");
    for (suite, limit) in SUITES {
        let out = dir.path().join(format!("{suite}.json"));
        let args =
            ["eval", "--server", &served.1, "--suite", suite, "--tasks", "0", "--trials", "1", "--execute", "5", "--video-episodes", "1"];
        run(libero().args(args).arg("--video").arg(&videos).arg("--out").arg(&out), &format!("libero eval {suite}"));
        let r = json(&out);
        assert_eq!(r["max_steps"], limit, "{suite}");
        assert_eq!(r["server_metadata"]["action_dim"], 7);
        let task = r["tasks"].as_object().unwrap().values().next().unwrap();
        let ep = &task["episodes"][0];
        let (len, success) = (ep["length"].as_u64().unwrap(), ep["success"].as_bool().unwrap());
        assert!(if success { (1..=limit).contains(&len) } else { len == limit }, "{suite}: ran {len} of {limit} steps, success {success}");
        // One request per EXECUTE executed actions, each answered with a [10, 7] chunk.
        assert_eq!(ep["requests"].as_u64().unwrap(), len.div_ceil(EXECUTE), "{suite}: {ep}");
        let shapes = &ep["request_shapes"];
        for key in ["observation/image", "observation/wrist_image"] {
            assert_eq!(shapes[key]["shape"], serde_json::json!([224, 224, 3]), "{suite} {key}");
            assert_eq!(shapes[key]["dtype"], "uint8", "{suite} {key}");
        }
        assert_eq!(shapes["observation/state"]["shape"], serde_json::json!([8]), "{suite}");
        assert_eq!(shapes["actions"]["shape"], serde_json::json!([10, 7]), "{suite}");
        let video = videos.join(ep["video"].as_str().unwrap());
        let name = video.file_name().unwrap().to_string_lossy().to_string();
        assert!(
            name.starts_with(&format!("{suite}_t00_")) && name.ends_with(if success { "_success.mp4" } else { "_failure.mp4" }),
            "{name}"
        );
        assert!(std::fs::metadata(&video).unwrap().len() > 1000, "{name}: empty video");
        eprintln!("{suite}: {len} steps, success {success}, {} steps/s, {} s", ep["steps_per_s"], ep["seconds"]);
    }
}

fn fails_with(cmd: &mut Command, needle: &str) {
    let out = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "expected a failure naming '{needle}'; stderr:\n{stderr}");
    let last = stderr.lines().last().unwrap_or("");
    assert!(last.starts_with("error: ") && last.contains(needle), "want one error line naming '{needle}', got:\n{stderr}");
    assert!(!stderr.contains("Traceback"), "a traceback instead of one error:\n{stderr}");
}

#[test]
#[ignore = "needs sim/.venv with LIBERO assets (sim/setup.sh --libero-assets)"]
fn libero_bad_input_is_one_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.json");
    fails_with(libero().args(["eval", "--suite", "libero_100", "--out"]).arg(&out), "unknown LIBERO suite 'libero_100'");
    fails_with(
        libero().args(["record", "--suite", "libero_spatial", "--out"]).arg(dir.path().join("d")).env("LIBERO_ASSETS", dir.path()),
        "LIBERO_ASSETS",
    );
    // A server whose policy is not LIBERO-shaped (synthetic:modes has 4-d actions) under the LIBERO mapping.
    let ckpt = dir.path().join("modes");
    run(
        lafm().args(["train", "--preset", "tiny", "--dataset", "synthetic:modes", "--steps", "1", "--quiet", "--out"]).arg(&ckpt),
        "lafm train",
    );
    let served = serve(&ckpt, "libero");
    fails_with(
        libero().args(["eval", "--server", &served.1, "--suite", "libero_goal", "--tasks", "0", "--trials", "1", "--out"]).arg(&out),
        "-d actions",
    );
    assert!(!out.exists(), "no results from a failed evaluation");
}
