//! `lafm quickstart`: the whole pipeline on a built-in LeRobot dataset: demonstrations of a square
//! moving one of six ways (the task text names the motion) → tiny LAM → labels → tiny LAFM and FM
//! (same seed and steps) → offline evaluation on held-out episodes → `report.md` with plots. Every
//! stage resumes: run it again after an interruption.

use std::fmt::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use anyhow::Context;

use crate::data::lerobot;
use crate::data::moving::{CAMERA, Moving};
use crate::eval::{self, OfflineReport};
use crate::lam::{self, LamConfig, Source};
use crate::policy::{self, Config, Method};
use crate::train::checkpoint;
use crate::train::engine::{Outcome, RunOptions};

/// Image side of the quickstart dataset and models.
pub const IMAGE: usize = 32;

pub struct Options {
    pub out: PathBuf,
    /// Training steps per policy and of the LAM.
    pub steps: usize,
    pub lam_steps: usize,
    pub show_progress: bool,
}

/// What the quickstart measured; `Display` is the report's Markdown.
pub struct Report {
    pub out: PathBuf,
    pub episodes: usize,
    pub fps: f64,
    pub steps: usize,
    pub lam_steps: usize,
    pub num_codes: usize,
    pub codes_used: usize,
    /// NMI(LAM code, true motion class) over the demonstration frames.
    pub nmi: f64,
    /// (method, held-out metrics) for LAFM then FM.
    pub rows: Vec<(Method, OfflineReport)>,
    pub metaworld: String,
}

/// Runs (or continues) the quickstart in `opts.out`; `None` when interrupted.
pub fn run(opts: &Options, interrupt: &AtomicBool) -> anyhow::Result<Option<Report>> {
    let out = &opts.out;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let stage = |what: &str| eprintln!("[quickstart] {what}");
    // 1. Demonstrations, written as a LeRobot v3.0 dataset.
    let moving = Moving { seed: 0, episodes: 200, frames_per_episode: 16, fps: 8.0 };
    let (demos, classes) = moving.demonstrations(IMAGE, 0.02);
    let raw = out.join("data");
    if !raw.join("meta/info.json").exists() {
        stage(&format!("writing {} demonstrations ({} frames, {IMAGE}px) to {}", demos.len(), moving.len(), raw.display()));
        lerobot::write_dataset(&raw, moving.fps, &demos)?;
    }
    drop(demos);
    // 2. The latent action model on the demonstration video.
    let lam_dir = out.join("lam");
    let lam_cfg = LamConfig::resolve(
        "tiny",
        None,
        &[format!("model.image_size={IMAGE}"), "model.patch_size=8".into(), format!("train.steps={}", opts.lam_steps)],
    )?;
    let sources = [Source { dataset: raw.display().to_string(), camera: CAMERA.into() }];
    let run_opts = |dir: &Path| RunOptions {
        out: dir.to_path_buf(),
        resume: checkpoint::locate(dir).is_ok(),
        show_progress: opts.show_progress,
        interrupt,
    };
    let resuming = |o: &RunOptions| if o.resume { " (resuming)" } else { "" };
    let o = run_opts(&lam_dir);
    stage(&format!("training the LAM ({} steps) in {}{}", opts.lam_steps, lam_dir.display(), resuming(&o)));
    if let Outcome::Interrupted { .. } = lam::train::run(&lam_cfg, &sources, &o)? {
        return Ok(None);
    }
    // 3. One latent action per frame.
    let labelled = out.join("data_labelled");
    if !labelled.join("meta/info.json").exists() {
        stage(&format!("labelling {} with the LAM", raw.display()));
        lam::label::run(&lam_dir, &raw.display().to_string(), CAMERA, &labelled, 64, opts.show_progress)?;
    }
    let labelled_ds = lerobot::LeRobotDataset::open(&labelled)?;
    let labels =
        labelled_ds.columns.integer.get(lam::label::COLUMN).with_context(|| format!("{}: no latent_action column", labelled.display()))?;
    let frame_classes: Vec<usize> = classes.iter().flat_map(|&c| std::iter::repeat_n(c, moving.frames_per_episode)).collect();
    let codes: Vec<usize> = labels.iter().map(|&l| l as usize).collect();
    let nmi = eval::nmi(&codes, &frame_classes);
    // 4. LAFM and FM: same architecture, data, steps and seed; 5. held-out episodes.
    let mut rows = Vec::new();
    for method in [Method::Lafm, Method::Fm] {
        let dir = out.join(method.name());
        let overrides = vec![
            format!("method=\"{}\"", method.name()),
            format!("dataset=\"{}\"", labelled.display()),
            format!("train.steps={}", opts.steps),
            format!("model.num_codes={}", lam_cfg.model.num_codes),
        ];
        let cfg = Config::resolve("tiny", None, &overrides)?;
        let o = run_opts(&dir);
        stage(&format!("training {} ({} steps) in {}{}", method.name(), opts.steps, dir.display(), resuming(&o)));
        if let Outcome::Interrupted { .. } = policy::train::run(&cfg, &o)? {
            return Ok(None);
        }
        rows.push((method, eval::offline_policy(policy::Policy::load(&dir, &candle_core::Device::Cpu)?, None, 10, 256, 0, None)?));
    }
    let mut used = codes.clone();
    used.sort_unstable();
    used.dedup();
    let runs = [out.join("lafm"), out.join("fm")];
    let plots = out.join("plots");
    crate::viz::flow(&runs, None, &plots, 512, 10, 0.0, 0)?;
    crate::viz::curves(&runs, &plots)?;
    crate::viz::priors(&runs[0], None, &plots, 0)?;
    let report = Report {
        out: out.clone(),
        episodes: moving.episodes,
        fps: moving.fps,
        steps: opts.steps,
        lam_steps: opts.lam_steps,
        num_codes: lam_cfg.model.num_codes,
        codes_used: used.len(),
        nmi,
        rows,
        metaworld: metaworld_offer(),
    };
    std::fs::write(out.join("report.md"), report.to_string())?;
    Ok(Some(report))
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let raw = self.out.join("data");
        write!(
            f,
            "# lafm quickstart\n\nBuilt-in LeRobot v3.0 dataset `{}`: {} episodes of a square moving in one of six ways \
             (the task text says which), {IMAGE}px, {} fps. Tiny LAM ({} steps) → labels → tiny LAFM and FM \
             ({} steps each, same seed); held-out episodes, 10 Euler steps.\n\n\
             LAM codes: {}/{} used; NMI(code, true motion class) = {:.3}.\n\n",
            raw.display(),
            self.episodes,
            self.fps,
            self.lam_steps,
            self.steps,
            self.codes_used,
            self.num_codes,
            self.nmi
        )?;
        let mut table =
            String::from("| method | action L1 | transport cost | transport cost N(0,I) | CE accuracy |\n|---|---|---|---|---|\n");
        for (m, r) in &self.rows {
            let acc = r.ce_accuracy.map(|a| format!("{a:.3}")).unwrap_or_else(|| "-".into());
            writeln!(table, "| {} | {:.4} | {:.3} | {:.3} | {acc} |", m.name(), r.action_l1, r.transport_cost, r.transport_cost_gaussian)?;
        }
        let (l, fm) = (&self.rows[0].1, &self.rows[1].1);
        let (transport, l1) = (l.transport_cost / fm.transport_cost, l.action_l1 / fm.action_l1);
        write!(
            f,
            "{table}\nLAFM / FM transport cost: {transport:.3}; action L1 ratio: {l1:.3}.\n\n\
             ![vector fields](plots/flow.png)\n\n![training curves](plots/curves.png)\n\n![learned priors](plots/priors.png)\n{}",
            self.metaworld
        )
    }
}

/// The next step after the quickstart: MetaWorld rollouts, runnable now if the simulator venv
/// (`sim/setup.sh`, or `$LAFM_SIM_PYTHON`) is installed.
fn metaworld_offer() -> String {
    let venv = std::env::var_os("LAFM_SIM_PYTHON").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("sim/.venv/bin/python"));
    let run = "experiments/metaworld_mt10.sh";
    if venv.with_file_name("metaworld").exists() {
        format!(
            "\nThe MetaWorld simulator is installed ({}): `{run}` records MT10 expert demos, trains the LAM and \
             LAFM / FM / FM+LAC on them and evaluates rollouts through `lafm serve` (protocol, tables and timings: \
             `docs/results/metaworld_mt10.md`).\n",
            venv.display()
        )
    } else {
        format!("\nFor MetaWorld rollouts, install the simulator with `sim/setup.sh`, then run `{run}`.\n")
    }
}
