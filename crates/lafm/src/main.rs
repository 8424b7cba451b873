//! The `lafm` command line.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, bail};
use clap::{Args, Parser, Subcommand};
use serde::Serialize;

use lafm::data::lerobot::{self, LeRobotDataset};
use lafm::lam::{self, LamConfig, Source};
use lafm::policy::act::{self, ActRunConfig};
use lafm::policy::{self, CodeInfer, Config, Method};
use lafm::train::{Outcome, RunOptions, TrainConfig, checkpoint};

#[derive(Parser)]
#[command(name = "lafm", version, about = "Latent Action Guided Flow Matching policies")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The whole pipeline on a built-in dataset: LAM, labels, tiny LAFM and FM, evaluation, report.
    Quickstart {
        #[arg(long, default_value = "runs/quickstart")]
        out: PathBuf,
        /// Training steps per policy.
        #[arg(long, default_value_t = 1500)]
        steps: usize,
        /// LAM training steps.
        #[arg(long, default_value_t = 1500)]
        lam_steps: usize,
    },
    /// Train a policy: LAFM, FM, FM+LAC (configs/policy/*.toml) or ACT (--method act, configs/act/*.toml).
    Train(TrainArgs),
    /// Sample chunks on held-out data and report action L1, transport cost and CE accuracy (ACT: action L1).
    EvalOffline {
        /// A lafm checkpoint or run folder, or a LeRobot ACT checkpoint folder.
        #[arg(long)]
        checkpoint: PathBuf,
        /// Defaults to the dataset the checkpoint was trained on (required for a LeRobot checkpoint).
        #[arg(long)]
        dataset: Option<String>,
        /// Euler denoising steps (flow policies).
        #[arg(long, default_value_t = 10)]
        steps: usize,
        #[arg(long, default_value_t = 256)]
        batch_size: usize,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Code choice at inference (default: the checkpoint's `model.code_infer`).
        #[arg(long, value_enum)]
        code_infer: Option<CodeInfer>,
        /// Mode metrics at the decision points of this per-frame strategy column (e.g. `style` of
        /// `metaworld generate --style multimodal`; `label` for synthetic:modes).
        #[arg(long)]
        modes: Option<String>,
        /// Chunks sampled per decision point for the mode metrics.
        #[arg(long, default_value_t = 64)]
        mode_samples: usize,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Benchmarks of the hot paths.
    #[command(subcommand)]
    Bench(BenchCmd),
    /// Frozen text encoders.
    #[command(subcommand)]
    Text(TextCmd),
    /// The paper's analyses (Fig. 5-6, Prop. 1) as PNG plots plus JSON/CSV numbers.
    #[command(subcommand)]
    Analyze(AnalyzeCmd),
    /// LeRobot dataset folders (v3.0, v2.1).
    #[command(subcommand)]
    Dataset(DatasetCmd),
    /// Serve a checkpoint over the openpi websocket protocol (openpi-client drives it unchanged).
    Serve(ServeArgs),
    /// The latent action model (paper §2.3, App. B): train, label a dataset, inspect.
    #[command(subcommand)]
    Lam(LamCmd),
    /// Export a trained policy for other runtimes.
    #[command(subcommand)]
    Export(ExportCmd),
}

#[derive(Subcommand)]
enum ExportCmd {
    /// ONNX graphs (policy.onnx: observation + noise -> chunk; encoder.onnx; velocity.onnx) and
    /// policy.json, for onnxruntime / TensorRT (README "Deploy with ONNX").
    Onnx {
        /// A lafm checkpoint or run folder.
        #[arg(long)]
        checkpoint: PathBuf,
        /// A new folder (never overwritten).
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value_t = lafm::export::graph::MIN_OPSET)]
        opset: i64,
        /// Euler steps unrolled in policy.onnx.
        #[arg(long, default_value_t = 10)]
        steps: usize,
    },
}

#[derive(Subcommand)]
enum DatasetCmd {
    /// Episodes, frames, fps, features with shapes, tasks, codebase version.
    Info {
        path: PathBuf,
        #[arg(long)]
        json: bool,
    },
    /// Checks every file and index; exits 1 with the list of problems.
    Validate { path: PathBuf },
    /// Writes one episode's frames of one camera as PNGs plus a contact sheet (sheet.png), decoded
    /// as training decodes them.
    Frames {
        path: PathBuf,
        /// Camera feature, e.g. observation.images.top.
        #[arg(long)]
        camera: String,
        #[arg(long)]
        episode: usize,
        /// Every N-th frame.
        #[arg(long, default_value_t = 1)]
        every: usize,
        #[arg(long)]
        out: PathBuf,
        #[arg(long)]
        json: bool,
    },
}

#[derive(Subcommand)]
enum LamCmd {
    /// Train a LAM on frame pairs (o_t, o_t+T) of one camera of one or more datasets.
    Train(LamTrainArgs),
    /// Label every frame of a dataset with its latent action (int64 `latent_action`) plus a histogram.
    Label {
        #[arg(long)]
        checkpoint: PathBuf,
        #[arg(long)]
        dataset: String,
        #[arg(long)]
        camera: String,
        /// New folder for the labelled copy (never overwritten).
        #[arg(long)]
        out: PathBuf,
        /// Pairs per encoder batch.
        #[arg(long, default_value_t = 64)]
        batch_size: usize,
        #[arg(long)]
        quiet: bool,
    },
    /// PNGs: o_t / predicted / true o_t+T, one frame decoded with several codes, codebook usage.
    Inspect {
        #[arg(long)]
        checkpoint: PathBuf,
        #[arg(long)]
        dataset: String,
        /// Default: the camera of the checkpoint's first training dataset.
        #[arg(long)]
        camera: Option<String>,
        #[arg(long)]
        out: PathBuf,
        /// Rows of predictions.png.
        #[arg(long, default_value_t = 8)]
        examples: usize,
        /// Pairs the usage histogram and MSE are computed on.
        #[arg(long, default_value_t = 2048)]
        pairs: usize,
    },
}

#[derive(Args)]
struct LamTrainArgs {
    /// Dataset(s) to mix: repeat or give a comma list (e.g. synthetic:moving).
    #[arg(long, value_delimiter = ',')]
    dataset: Vec<String>,
    /// Camera key: one for every dataset, or one per dataset in the same order.
    #[arg(long, value_delimiter = ',')]
    camera: Vec<String>,
    #[command(flatten)]
    run: RunArgs,
}

/// What `lafm train` and `lafm lam train` share: preset, overrides, run folder, resume.
#[derive(Args)]
struct RunArgs {
    #[arg(long, default_value = "tiny")]
    preset: String,
    /// A TOML file merged over the preset.
    #[arg(long)]
    config: Option<PathBuf>,
    /// `key.path=value` overrides, applied after the file (e.g. --set model.d_model=128).
    #[arg(long = "set")]
    overrides: Vec<String>,
    #[arg(long)]
    steps: Option<usize>,
    #[arg(long)]
    seed: Option<u64>,
    /// `cpu`, `cuda` or `cuda:N` (`train.device`; may change when resuming).
    #[arg(long)]
    device: Option<String>,
    /// Run folder (metrics.jsonl, checkpoint/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Continue the run in this folder from its last checkpoint.
    #[arg(long)]
    resume: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

#[derive(Args)]
struct ServeArgs {
    /// A lafm checkpoint or run folder, or a LeRobot ACT checkpoint folder.
    #[arg(long)]
    checkpoint: PathBuf,
    #[arg(long, default_value_t = 8000)]
    port: u16,
    #[arg(long, default_value = "127.0.0.1")]
    host: String,
    /// Require `Authorization: Api-Key <K>` from clients.
    #[arg(long)]
    api_key: Option<String>,
    /// Observation mapping (TOML: cameras, state_key, prompt_key, rotate_180, resize); default
    /// `<checkpoint>/serve.toml` when present, else --mapping.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Built-in request keys when there is no config file.
    #[arg(long, value_enum, default_value = "dataset")]
    mapping: lafm::serve::Mapping,
    /// Euler denoising steps per chunk (flow policies).
    #[arg(long, default_value_t = 10)]
    steps: usize,
    /// Code choice at inference (default: the checkpoint's `model.code_infer`).
    #[arg(long, value_enum)]
    code_infer: Option<CodeInfer>,
    /// ACT only: temporal ensembling with this coefficient (ACT uses 0.01; default: the checkpoint's
    /// `temporal_ensemble_coeff`): each request returns one action, the weighted average of every
    /// chunk predicted for this step in the episode (reset by openpi's episode control messages).
    #[arg(long)]
    temporal_ensemble: Option<f64>,
    /// Flow policies: every request's latent action (lafm, fm-lac: steering by code), unless the
    /// request names one with the `latent_code` key.
    #[arg(long)]
    code: Option<u32>,
    /// Real-time chunking (flow policies): a request with `rtc_executed` (actions run since the
    /// previous chunk) and `rtc_delay` (actions that run before this one starts) gets a chunk guided
    /// to continue the previous one (README "Deploying on a robot").
    #[arg(long)]
    rtc: bool,
    /// RTC: the largest guidance weight.
    #[arg(long, default_value_t = 5.0)]
    rtc_beta: f64,
    #[arg(long, value_enum, default_value = "exp")]
    rtc_schedule: lafm::policy::rtc::Schedule,
    /// RTC: guide with the decoder's vector-Jacobian product (the paper) or the error alone (LeRobot).
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    rtc_jacobian: bool,
    /// RTC: clamp each entry of the guidance step (normalised action units).
    #[arg(long)]
    rtc_clip: Option<f64>,
    /// RTC: the robot's control rate, to estimate the delay d = ceil(inference time x rate) when a
    /// request gives no `rtc_delay`.
    #[arg(long)]
    control_hz: Option<f64>,
    /// Requests sampled at once.
    #[arg(long, default_value_t = 1)]
    workers: usize,
    /// Largest request accepted, in MiB.
    #[arg(long, default_value_t = 64)]
    max_message_mb: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// No per-connection log lines.
    #[arg(long)]
    quiet: bool,
}

#[derive(Subcommand)]
enum AnalyzeCmd {
    /// t-SNE of the learned prior means, sized/coloured by trace(Sigma), with code usage
    /// (from the labels of --dataset, default the training dataset).
    Priors(OneCheckpoint),
    /// Vector-field plot (App. A): PCA of targets, noise, Euler paths, predictions; one panel per checkpoint.
    Flow {
        /// Repeat to put checkpoints side by side (e.g. LAFM and FM).
        #[arg(long, required = true)]
        checkpoint: Vec<PathBuf>,
        #[arg(long)]
        dataset: Option<String>,
        #[arg(long)]
        out: PathBuf,
        #[arg(long, default_value_t = 512)]
        items: usize,
        #[arg(long, default_value_t = 10)]
        steps: usize,
        /// Shift A^tau left along PC1 by OFFSET * (1 - tau) to separate noise from targets (paper App. A).
        #[arg(long, default_value_t = 0.0)]
        offset: f64,
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
    /// Loss terms, CE accuracy, lr, grad-norm over steps from metrics.jsonl; runs overlaid.
    Curves {
        /// Run folders (repeat to overlay).
        #[arg(long, required = true)]
        checkpoint: Vec<PathBuf>,
        #[arg(long)]
        out: PathBuf,
    },
    /// Transport cost E||A - eps||^2 under the learned priors vs N(0, I), per latent code (Prop. 1).
    Transport(OneCheckpoint),
    /// Held-out vector-field diagnostics: flow loss per tau bucket, observation sensitivity, action L1 at
    /// 1/2/4/10 Euler steps, held-out vs training CE accuracy, code-swap sensitivity, prior separation.
    Field {
        /// Repeat to compare checkpoints (e.g. lafm, fm, fm-lac) in one table and figure.
        #[arg(long, required = true)]
        checkpoint: Vec<PathBuf>,
        #[arg(long)]
        dataset: Option<String>,
        #[arg(long)]
        out: PathBuf,
        /// Held-out frames (evenly spaced; the same frames and noise for every checkpoint).
        #[arg(long, default_value_t = 1024)]
        items: usize,
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
}

/// Arguments of the analyses that read one checkpoint.
#[derive(Args)]
struct OneCheckpoint {
    #[arg(long)]
    checkpoint: PathBuf,
    /// Default: the dataset the checkpoint was trained on.
    #[arg(long)]
    dataset: Option<String>,
    #[arg(long)]
    out: PathBuf,
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

#[derive(Subcommand)]
enum TextCmd {
    /// Embeds task strings with a BERT-family model folder, BERT or ModernBERT (as `model.text.kind = "bert"` does).
    Embed {
        /// Hugging Face folder: config.json, tokenizer.json, model.safetensors | pytorch_model.bin.
        #[arg(long)]
        model: PathBuf,
        /// Default: the folder's sentence-transformers pooling, else mean.
        #[arg(long, value_enum)]
        pooling: Option<lafm::text::Pooling>,
        /// L2-normalise (default: when the folder's modules.json has a Normalize module).
        #[arg(long)]
        normalize: Option<bool>,
        #[arg(required = true)]
        texts: Vec<String>,
        /// Print `[{"text", "embedding"}]` as JSON.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Args)]
struct TrainArgs {
    #[arg(long, value_enum)]
    method: Option<Method>,
    #[arg(long)]
    dataset: Option<String>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(Args)]
struct BenchArgs {
    #[command(flatten)]
    preset: BenchPreset,
    #[arg(long, value_enum, default_value = "lafm")]
    method: Method,
    /// Timed iterations after one warm-up.
    #[arg(long, default_value_t = 5)]
    iterations: usize,
    /// `cpu`, `cuda` or `cuda:N` (CUDA needs a `--features cuda` build).
    #[arg(long, default_value = "cpu")]
    device: String,
}

/// The preset a benchmark builds, its overrides, and the report format.
#[derive(Args)]
struct BenchPreset {
    #[arg(long, default_value = "tiny")]
    preset: String,
    /// `key.path=value` overrides of the preset.
    #[arg(long = "set")]
    overrides: Vec<String>,
    /// Training batch size (default: the preset's).
    #[arg(long)]
    batch_size: Option<usize>,
    #[arg(long)]
    json: bool,
}

/// `lafm bench data --decoder`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum Decoder {
    BuiltIn,
    Ffmpeg,
}

#[derive(Subcommand)]
enum BenchCmd {
    /// Training steps/s (forward + backward + AdamW) at the preset's batch size.
    Train(BenchArgs),
    /// ms per chunk at batch 1: encoder once + 10 Euler steps.
    Infer {
        #[command(flatten)]
        args: BenchArgs,
        /// Also time the chunk with real-time chunking guidance (both Jacobian variants).
        #[arg(long)]
        rtc: bool,
    },
    /// LAM training steps/s and labelling frames/s on synthetic:moving at the preset's shapes.
    Lam {
        #[command(flatten)]
        preset: BenchPreset,
        #[arg(long, default_value_t = 3)]
        iterations: usize,
        /// Pairs per labelling batch.
        #[arg(long, default_value_t = 64)]
        label_batch: usize,
    },
    /// Frames/s decoding mp4 files to RGB: the built-in decoders (and ffmpeg beside them in a `--features ffmpeg` build).
    Video {
        files: Vec<PathBuf>,
        #[arg(long, default_value_t = 5)]
        iterations: usize,
        #[arg(long)]
        json: bool,
    },
    /// Round-trip p50/p99 latency through `lafm serve` over loopback vs the same request in-process.
    Serve {
        #[command(flatten)]
        preset: BenchPreset,
        #[arg(long, value_enum, default_value = "lafm")]
        method: Method,
        #[arg(long, default_value_t = 200)]
        iterations: usize,
        /// Side of the square images sent (default: the model's; others are resized by the server).
        #[arg(long)]
        request_size: Option<usize>,
    },
    /// GFLOP/s of the matrix products of one training step (convolutions, linears) on our gemm.
    Gemm {
        #[command(flatten)]
        preset: BenchPreset,
        #[arg(long, default_value_t = 5)]
        iterations: usize,
    },
    /// Loader samples/s on a LeRobot folder: decoding + preprocessing, batches of 64, threaded.
    Data {
        path: PathBuf,
        #[arg(long, default_value_t = 128)]
        size: usize,
        #[arg(long, default_value_t = 2)]
        workers: usize,
        #[arg(long, default_value_t = 64)]
        batch_size: usize,
        /// Timed batches, from the loader's start.
        #[arg(long, default_value_t = 20)]
        batches: usize,
        /// Decoded-frame cache, MiB (0: decode every frame).
        #[arg(long, default_value_t = 0)]
        cache_mb: usize,
        /// Who decodes AV1 and H.264: the built-in decoders, or ffmpeg (builds with `--features ffmpeg`).
        #[arg(long, value_enum, default_value = "built-in")]
        decoder: Decoder,
        #[arg(long)]
        json: bool,
    },
    /// ms per image of the ResNet18 backbone alone (batch 1, eval mode, random weights).
    Resnet {
        /// Input sizes (multiples of 32).
        #[arg(long = "size", default_values_t = [128, 224])]
        sizes: Vec<usize>,
        #[arg(long, default_value_t = 20)]
        iterations: usize,
    },
    /// ACT (policy/act): training forward + backward at a batch size, and one chunk at batch 1.
    Act {
        #[arg(long, default_value = "tiny")]
        preset: String,
        #[arg(long, default_value_t = 64)]
        image_size: usize,
        #[arg(long, default_value_t = 1)]
        cameras: usize,
        /// Training batch size (default: the preset's).
        #[arg(long)]
        batch_size: Option<usize>,
        #[arg(long, default_value_t = 3)]
        iterations: usize,
        #[arg(long, default_value = "cpu")]
        device: String,
        #[arg(long)]
        json: bool,
    },
}

static INTERRUPT: AtomicBool = AtomicBool::new(false);

/// mimalloc, never returning freed pages to the OS: every step frees and re-allocates the same
/// large tensors, and glibc's per-thread arenas unmapped their emptied heaps (53 000 page faults
/// per paper-preset step, issue 18).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// `mi_option_purge_delay` in mimalloc's `mi_option_e` (-1: never purge).
const MI_OPTION_PURGE_DELAY: libmimalloc_sys::mi_option_t = 15;

fn tune_allocator() {
    // SAFETY: sets an allocator option; no allocation depends on it yet.
    unsafe { libmimalloc_sys::mi_option_set(MI_OPTION_PURGE_DELAY, -1) };
}

/// candle asks for its thread count at every matmul and, unless `RAYON_NUM_THREADS` is set, recounts
/// the physical cores from /proc/cpuinfo each time (4.6x slower tiny sampling here, issue 18): fix
/// the count once, as candle would compute it. candle's elementwise thread pool spins 25 000 rounds
/// after each op before it parks, taking the cores from the loader and the other pool: 1 000 rounds
/// unless the user sets `CANDLE_BARRIER_POOL_SPIN_LIMIT` (tiny training, 2 threads: 830 → 1000
/// samples/s, issue 18).
fn pin_thread_count() {
    // SAFETY: called first thing in main, before any other thread exists.
    unsafe {
        if std::env::var_os("RAYON_NUM_THREADS").is_none() {
            std::env::set_var("RAYON_NUM_THREADS", candle_core::utils::get_num_threads().to_string());
        }
        if std::env::var_os("CANDLE_BARRIER_POOL_SPIN_LIMIT").is_none() {
            std::env::set_var("CANDLE_BARRIER_POOL_SPIN_LIMIT", "1000");
        }
    }
}

fn main() -> ExitCode {
    tune_allocator();
    pin_thread_count();
    let cli = Cli::parse();
    // A training command's data-parallel world (MPI under a launcher with --features mpi): kept until
    // the error, if any, has ended the other ranks; MPI is finalised when it drops.
    let trains = matches!(cli.command, Command::Train(_) | Command::Lam(LamCmd::Train(_)));
    let _world = match trains.then(lafm::train::dist::init).transpose() {
        Ok(w) => w,
        Err(e) => return fail(&e),
    };
    if let Err(e) = lafm::nn::isa::ensure() {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            let code = fail(&e);
            lafm::train::dist::abort_unless_agreed(&e);
            code
        }
    }
}

/// Prints `e` as one line (one write: launchers tag each write of a rank's output).
fn fail(e: &anyhow::Error) -> ExitCode {
    lafm::train::dist::say(&format!("error: {e:#}"));
    ExitCode::FAILURE
}

fn install_interrupt_handler() -> anyhow::Result<()> {
    ctrlc::set_handler(|| {
        if INTERRUPT.swap(true, Ordering::SeqCst) {
            eprintln!("second interrupt: exiting without a checkpoint");
            std::process::exit(130);
        }
        eprintln!("interrupt: finishing this step and writing a checkpoint (Ctrl-C again to abort)");
    })
    .context("installing the Ctrl-C handler")
}

/// Prints `report` as pretty JSON or as its text.
fn emit(report: &(impl Serialize + std::fmt::Display), json: bool) -> anyhow::Result<ExitCode> {
    match json {
        true => println!("{}", serde_json::to_string_pretty(report)?),
        false => println!("{report}"),
    }
    Ok(ExitCode::SUCCESS)
}

/// Exit status and message (rank 0's, in a data-parallel run) of a finished or interrupted training run.
fn outcome(o: Outcome, out: &Path, resume_cmd: &str) -> ExitCode {
    if lafm::train::dist::world().is_ok_and(|w| w.rank > 0) {
        return if matches!(o, Outcome::Finished { .. }) { ExitCode::SUCCESS } else { ExitCode::from(130) };
    }
    match o {
        Outcome::Finished { step } => {
            eprintln!("finished {step} steps; checkpoint in {}", out.join("checkpoint").display());
            ExitCode::SUCCESS
        }
        Outcome::Interrupted { step } => {
            eprintln!("interrupted at step {step}; resume with: lafm {resume_cmd} --resume {}", out.display());
            ExitCode::from(130)
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Train(args) => {
            install_interrupt_handler()?;
            let (run, out, resume) = train_config(&args)?;
            let opts = RunOptions { out: out.clone(), resume, show_progress: !args.run.quiet, interrupt: &INTERRUPT };
            let o = match run {
                TrainRun::Flow(cfg) => policy::train::run(&cfg, &opts)?,
                TrainRun::Act(cfg) => act::train::run(&cfg, &opts)?,
            };
            Ok(outcome(o, &out, "train"))
        }
        Command::EvalOffline { checkpoint, dataset, steps, batch_size, seed, code_infer, modes, mode_samples, json } => {
            let modes = modes.as_deref().map(|c| (c, mode_samples));
            emit(&lafm::eval::offline_any(&checkpoint, dataset.as_deref(), steps, batch_size, seed, code_infer, modes)?, json)
        }
        Command::Bench(cmd) => bench(cmd),
        Command::Lam(cmd) => lam(cmd),
        Command::Dataset(DatasetCmd::Info { path, json }) => emit(&LeRobotDataset::open(&path)?.summary(), json),
        Command::Dataset(DatasetCmd::Frames { path, camera, episode, every, out, json }) => {
            emit(&LeRobotDataset::open(&path)?.export_frames(&camera, episode, every, &out)?, json)
        }
        Command::Dataset(DatasetCmd::Validate { path }) => {
            let problems = lerobot::validate::validate(&path);
            if problems.is_empty() {
                println!("{}: valid", path.display());
                return Ok(ExitCode::SUCCESS);
            }
            eprintln!("{}: {} problem(s)", path.display(), problems.len());
            for p in &problems {
                eprintln!("  - {p}");
            }
            Ok(ExitCode::FAILURE)
        }
        Command::Text(TextCmd::Embed { model, pooling, normalize, texts, json }) => {
            use lafm::text::TextEncoder;
            let emb = lafm::text::bert::BertText::load(&model, pooling, normalize)?.embed(&texts)?;
            if json {
                let rows: Vec<_> = texts.iter().zip(&emb).map(|(t, e)| serde_json::json!({"text": t, "embedding": e})).collect();
                println!("{}", serde_json::to_string(&rows)?);
            } else {
                for (t, e) in texts.iter().zip(&emb) {
                    let norm = e.iter().map(|x| x * x).sum::<f32>().sqrt();
                    let head: Vec<String> = e.iter().take(4).map(|x| format!("{x:.4}")).collect();
                    println!("{t}\tdim {} norm {norm:.4} [{}, ...]", e.len(), head.join(", "));
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Analyze(cmd) => analyze(cmd),
        Command::Serve(a) => serve(a),
        Command::Export(ExportCmd::Onnx { checkpoint, out, opset, steps }) => {
            let files = lafm::export::onnx(&checkpoint, &out, opset, steps)?;
            println!("wrote {} into {}", files.join(", "), out.display());
            Ok(ExitCode::SUCCESS)
        }
        Command::Quickstart { out, steps, lam_steps } => {
            install_interrupt_handler()?;
            let opts = lafm::quickstart::Options { out: out.clone(), steps, lam_steps, show_progress: true };
            let Some(report) = lafm::quickstart::run(&opts, &INTERRUPT)? else {
                eprintln!("interrupted; run `lafm quickstart --out {}` again to continue", out.display());
                return Ok(ExitCode::from(130));
            };
            let o = out.display();
            println!("{report}\nreport: {o}/report.md\ndataset: {o}/data, labelled: {o}/data_labelled\nruns: {o}/lam, {o}/lafm, {o}/fm");
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn serve(a: ServeArgs) -> anyhow::Result<ExitCode> {
    let mut model = lafm::serve::Model::load(&a.checkpoint, a.config.as_deref(), a.mapping, a.steps, a.temporal_ensemble)?;
    if let Some(c) = a.code_infer {
        model.set_code_infer(c)?;
    }
    if let Some(k) = a.code {
        model.set_code(k)?;
    }
    if a.rtc {
        let rtc = lafm::policy::rtc::RtcConfig { beta: a.rtc_beta, schedule: a.rtc_schedule, jacobian: a.rtc_jacobian, clip: a.rtc_clip };
        model.set_rtc(rtc, a.control_hz)?;
    } else if a.control_hz.is_some() {
        anyhow::bail!("--control-hz estimates the real-time chunking delay: it needs --rtc");
    }
    let opts = lafm::serve::ServerOptions {
        api_key: a.api_key,
        max_message_bytes: a.max_message_mb << 20,
        workers: a.workers,
        seed: a.seed,
        verbose: !a.quiet,
    };
    let rt = tokio::runtime::Builder::new_multi_thread().enable_all().build()?;
    rt.block_on(async {
        let addr = format!("{}:{}", a.host, a.port);
        let listener = tokio::net::TcpListener::bind(&addr).await.with_context(|| format!("binding {addr}"))?;
        eprintln!("serving {} on ws://{} (GET /healthz)", a.checkpoint.display(), listener.local_addr()?);
        lafm::serve::serve(listener, std::sync::Arc::new(model), opts).await
    })?;
    Ok(ExitCode::SUCCESS)
}

fn bench(cmd: BenchCmd) -> anyhow::Result<ExitCode> {
    if let Some(w) = lafm::train::engine::busy_warning() {
        eprintln!("warning: {w}");
    }
    use lafm::bench;
    match cmd {
        BenchCmd::Train(a) => {
            emit(&bench::policy::train(&a.preset.policy(a.method)?, a.iterations, &lafm::train::device(&a.device)?)?, a.preset.json)
        }
        BenchCmd::Infer { args: a, rtc } => {
            emit(&bench::policy::infer(&a.preset.policy(a.method)?, a.iterations, &lafm::train::device(&a.device)?, rtc)?, a.preset.json)
        }
        BenchCmd::Lam { preset, iterations, label_batch } => {
            emit(&bench::lam::lam(&LamConfig::resolve(&preset.preset, None, &preset.overrides())?, iterations, label_batch)?, preset.json)
        }
        BenchCmd::Gemm { preset, iterations } => {
            let cfg = preset.policy(Method::Lafm)?;
            emit(&bench::gemm::gemm(&cfg, cfg.train.batch_size, iterations)?, preset.json)
        }
        BenchCmd::Data { path, size, workers, batch_size, batches, cache_mb, decoder, json } => {
            emit(&bench::data::data(&path, size, workers, batch_size, batches, cache_mb, decoder == Decoder::Ffmpeg)?, json)
        }
        BenchCmd::Serve { preset, method, iterations, request_size } => {
            emit(&bench::serve::serve(&preset.policy(method)?, iterations, request_size)?, preset.json)
        }
        BenchCmd::Act { preset, image_size, cameras, batch_size, iterations, device, json } => {
            emit(&bench::act::run(&preset, image_size, cameras, batch_size, iterations, &lafm::train::device(&device)?)?, json)
        }
        BenchCmd::Video { files, iterations, json } => emit(&lafm::bench::video::video(&files, iterations)?, json),
        BenchCmd::Resnet { sizes, iterations } => {
            for size in sizes {
                println!("{}", bench::resnet::resnet(size, iterations)?);
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

impl BenchPreset {
    fn overrides(&self) -> Vec<String> {
        self.overrides.iter().cloned().chain(self.batch_size.map(|b| format!("train.batch_size={b}"))).collect()
    }

    fn policy(&self, method: Method) -> anyhow::Result<Config> {
        let overrides: Vec<String> = self.overrides().into_iter().chain([format!("method=\"{}\"", method.name())]).collect();
        Config::resolve(&self.preset, None, &overrides)
    }
}

fn analyze(cmd: AnalyzeCmd) -> anyhow::Result<ExitCode> {
    let out = match cmd {
        AnalyzeCmd::Priors(OneCheckpoint { checkpoint, dataset, out, seed }) => {
            let rows = lafm::viz::priors(&checkpoint, dataset.as_deref(), &out, seed)?;
            println!("{:>5} {:>8} {:>10} {:>12}", "code", "usage", "|mu_k|", "tr(Sigma_k)");
            for r in &rows {
                println!("{:>5} {:>8} {:>10.4} {:>12.4}", r.code, r.usage, r.mean_norm, r.trace_sigma);
            }
            out
        }
        AnalyzeCmd::Flow { checkpoint, dataset, out, items, steps, offset, seed } => {
            let r = lafm::viz::flow(&checkpoint, dataset.as_deref(), &out, items, steps, offset, seed)?;
            for p in &r.panels {
                println!(
                    "{} ({}): action L1 {:.4}, transport cost {:.3}",
                    p.method.cli_name(),
                    p.checkpoint.display(),
                    p.action_l1,
                    p.transport_cost
                );
            }
            let ev = &r.explained_variance_ratio;
            println!("PCA explained variance: PC1 {:.3}, PC2 {:.3}", ev[0], ev.get(1).copied().unwrap_or(0.0));
            out
        }
        AnalyzeCmd::Curves { checkpoint, out } => {
            let n = lafm::viz::curves(&checkpoint, &out)?;
            println!("{n} panels from {} run(s)", checkpoint.len());
            out
        }
        AnalyzeCmd::Field { checkpoint, dataset, out, items, seed } => {
            let opt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.4}"));
            for r in lafm::viz::field::field(&checkpoint, dataset.as_deref(), &out, items, seed)? {
                println!("{} ({}, {} held-out frames)", r.method, r.checkpoint.display(), r.items);
                let row = |v: &[(String, f64)]| v.iter().map(|(k, v)| format!("{k} {v:.4}")).collect::<Vec<_>>().join(", ");
                let buckets: Vec<_> = r.flow_loss.iter().map(|((lo, hi), v)| (format!("{lo}-{hi}"), *v)).collect();
                println!("  flow loss per tau bucket: {}", row(&buckets));
                let sens: Vec<_> = r.observation_sensitivity.iter().map(|(t, v)| (format!("tau {t}"), *v)).collect();
                println!("  observation sensitivity: {}", row(&sens));
                let l1: Vec<_> = r.action_l1.iter().map(|(s, v)| (format!("{s} steps"), *v)).collect();
                println!("  action L1: {}", row(&l1));
                println!(
                    "  CE accuracy held-out {} / train {}; L1 code hit {} / miss {}",
                    opt(r.ce_accuracy_heldout),
                    opt(r.ce_accuracy_train),
                    opt(r.action_l1_code_hit),
                    opt(r.action_l1_code_miss)
                );
                if let Some(c) = &r.code_swap {
                    println!(
                        "  code swap: L1 own {:.4}, swapped {:.4} (sensitivity {:.3}), output change {:.4}",
                        c.action_l1_own, c.action_l1_swapped, c.sensitivity, c.output_change
                    );
                }
                if let Some(s) = &r.prior_separation {
                    println!("  prior separation ||mu_j - mu_k|| / sigma: median {:.3}, min {:.3} ({} pairs)", s.median, s.min, s.pairs);
                }
            }
            out
        }
        AnalyzeCmd::Transport(OneCheckpoint { checkpoint, dataset, out, seed }) => {
            let rows = lafm::viz::transport(&checkpoint, dataset.as_deref(), &out, seed)?;
            println!("{:>5} {:>7} {:>14} {:>10} {:>7}", "code", "items", "learned prior", "N(0, I)", "ratio");
            for r in &rows {
                let code = r.code.map(|c| c.to_string()).unwrap_or_else(|| "all".into());
                println!(
                    "{code:>5} {:>7} {:>14.3} {:>10.3} {:>7.3}",
                    r.items,
                    r.learned_prior,
                    r.standard_normal,
                    r.learned_prior / r.standard_normal
                );
            }
            out
        }
    };
    println!("wrote {}", out.display());
    Ok(ExitCode::SUCCESS)
}

/// `lafm lam train|label|inspect`.
fn lam(cmd: LamCmd) -> anyhow::Result<ExitCode> {
    match cmd {
        LamCmd::Train(args) => {
            install_interrupt_handler()?;
            let (cfg, sources, out, resume) = lam_train_config(&args)?;
            let opts = RunOptions { out: out.clone(), resume, show_progress: !args.run.quiet, interrupt: &INTERRUPT };
            Ok(outcome(lam::train::run(&cfg, &sources, &opts)?, &out, "lam train"))
        }
        LamCmd::Label { checkpoint, dataset, camera, out, batch_size, quiet } => {
            let f = lam::label::run(&checkpoint, &dataset, &camera, &out, batch_size, !quiet)?;
            let used = f.histogram.iter().filter(|&&n| n > 0).count();
            println!(
                "labelled {} frames of {dataset} ({camera}, T = {} frames) with {used}/{} codes",
                f.latent_action.len(),
                f.pair_offset,
                f.num_codes
            );
            println!("wrote {}", out.display());
            Ok(ExitCode::SUCCESS)
        }
        LamCmd::Inspect { checkpoint, dataset, camera, out, examples, pairs } => {
            anyhow::ensure!(examples > 0 && pairs > 0, "--examples and --pairs must be >= 1");
            let r = lam::inspect::run(&checkpoint, &dataset, camera.as_deref(), &out, examples, pairs)?;
            println!(
                "{} pairs: MSE {:.5} (copy-last-frame {:.5}), codebook usage {:.3}, perplexity {:.2}",
                r.pairs, r.mse, r.copy_mse, r.codebook_usage, r.perplexity
            );
            println!("wrote {}", out.display());
            Ok(ExitCode::SUCCESS)
        }
    }
}

impl RunArgs {
    /// The run folder and whether it is resumed (`--resume DIR`, else `--out DIR`).
    fn folder(&self) -> anyhow::Result<(PathBuf, bool)> {
        match (&self.resume, &self.out) {
            (Some(dir), Some(out)) if out != dir => {
                bail!("--out {} differs from --resume {}: a resumed run continues in its own folder", out.display(), dir.display())
            }
            (Some(dir), _) => Ok((dir.clone(), true)),
            (None, Some(out)) => Ok((out.clone(), false)),
            (None, None) => bail!("--out DIR is required (or --resume DIR)"),
        }
    }

    /// `extra` then the flags as overrides of a fresh run's configuration.
    fn overrides(&self, mut extra: Vec<String>) -> Vec<String> {
        extra.extend(self.overrides.iter().cloned());
        extra.extend(self.steps.map(|s| format!("train.steps={s}")));
        extra.extend(self.seed.map(|s| format!("train.seed={s}")));
        extra.extend(self.device.as_ref().map(|d| format!("train.device={}", toml::Value::String(d.clone()))));
        extra
    }

    /// A resumed run's `train` section with --steps and --device applied; `fixed` names the flags
    /// given with a value other than the checkpoint's (an error: the checkpoint fixes them).
    fn resume_into(&self, train: &mut TrainConfig, fixed: &[(&str, bool)]) -> anyhow::Result<()> {
        let mut changed: Vec<&str> = fixed.iter().filter(|(_, differs)| *differs).map(|(name, _)| *name).collect();
        if self.config.is_some() || !self.overrides.is_empty() {
            changed.push("config/--set");
        }
        if self.seed.is_some_and(|s| s != train.seed) {
            changed.push("seed");
        }
        anyhow::ensure!(changed.is_empty(), "--{} cannot change when resuming (the checkpoint fixes it)", changed.join(", --"));
        train.steps = self.steps.unwrap_or(train.steps);
        train.device = self.device.clone().unwrap_or_else(|| train.device.clone());
        Ok(())
    }
}

/// What `lafm train` trains: a flow policy (LAFM, FM, FM+LAC) or ACT, each with its configuration.
enum TrainRun {
    Flow(Config),
    Act(ActRunConfig),
}

/// The configuration, run folder and resume flag for `lafm train` (`--method act`, or a resumed
/// ACT checkpoint, takes ACT's configuration).
fn train_config(args: &TrainArgs) -> anyhow::Result<(TrainRun, PathBuf, bool)> {
    let (out, resume) = args.run.folder()?;
    let other_dataset = |d: &str| args.dataset.as_ref().is_some_and(|x| x != d);
    if resume {
        let dir = checkpoint::locate(&out)?;
        if checkpoint::read_kind(&dir)?.as_deref() == Some(act::train::KIND) {
            let mut cfg = act::train::read_meta(&dir)?.config;
            let fixed = [("method", args.method.is_some_and(|m| m != Method::Act)), ("dataset", other_dataset(&cfg.dataset))];
            args.run.resume_into(&mut cfg.train, &fixed)?;
            lafm::config::Preset::validate(&cfg)?;
            return Ok((TrainRun::Act(cfg), out, true));
        }
        let mut cfg = policy::checkpoint::read_meta(&dir)?.config;
        let fixed = [("method", args.method.is_some_and(|m| m != cfg.method)), ("dataset", other_dataset(&cfg.dataset))];
        args.run.resume_into(&mut cfg.train, &fixed)?;
        lafm::config::Preset::validate(&cfg)?;
        return Ok((TrainRun::Flow(cfg), out, true));
    }
    let mut extra = Vec::new();
    extra.extend(args.method.map(|m| format!("method=\"{}\"", m.name())));
    extra.extend(args.dataset.as_ref().map(|d| format!("dataset={}", toml::Value::String(d.clone()))));
    let (preset, file, overrides) = (&args.run.preset, args.run.config.as_deref(), args.run.overrides(extra));
    let run = match args.method {
        Some(Method::Act) => TrainRun::Act(ActRunConfig::resolve(preset, file, &overrides)?),
        _ => TrainRun::Flow(Config::resolve(preset, file, &overrides)?),
    };
    Ok((run, out, false))
}

/// The configuration, sources, run folder and resume flag for `lafm lam train`.
fn lam_train_config(args: &LamTrainArgs) -> anyhow::Result<(LamConfig, Vec<Source>, PathBuf, bool)> {
    let (out, resume) = args.run.folder()?;
    if resume {
        let meta = lam::read_meta(&checkpoint::locate(&out)?)?;
        let mut cfg = meta.config;
        let fixed = [("dataset", !args.dataset.is_empty()), ("camera", !args.camera.is_empty())];
        args.run.resume_into(&mut cfg.train, &fixed)?;
        lafm::config::Preset::validate(&cfg)?;
        return Ok((cfg, meta.sources, out, true));
    }
    anyhow::ensure!(!args.dataset.is_empty(), "--dataset is required (repeat it to mix datasets)");
    anyhow::ensure!(
        args.camera.len() == 1 || args.camera.len() == args.dataset.len(),
        "--camera: give one camera key for all datasets or one per dataset ({} datasets, {} cameras)",
        args.dataset.len(),
        args.camera.len()
    );
    let sources = args
        .dataset
        .iter()
        .enumerate()
        .map(|(i, d)| Source { dataset: d.clone(), camera: args.camera[if args.camera.len() == 1 { 0 } else { i }].clone() })
        .collect();
    let cfg = LamConfig::resolve(&args.run.preset, args.run.config.as_deref(), &args.run.overrides(Vec::new()))?;
    Ok((cfg, sources, out, false))
}
