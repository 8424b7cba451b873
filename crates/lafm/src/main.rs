//! The `lafm` command line.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, bail};
use clap::{Args, Parser, Subcommand};

use lafm::config::{Config, Method};
use lafm::data::{self, Split};
use lafm::train::{self, Outcome, RunOptions, checkpoint};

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
    /// Train a policy.
    Train(TrainArgs),
    /// Sample chunks on held-out data and report action L1, transport cost and CE accuracy.
    EvalOffline {
        #[arg(long)]
        checkpoint: PathBuf,
        /// Defaults to the dataset the checkpoint was trained on.
        #[arg(long)]
        dataset: Option<String>,
        /// Euler denoising steps.
        #[arg(long, default_value_t = 10)]
        steps: usize,
        #[arg(long, default_value_t = 256)]
        batch_size: usize,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Code choice at inference (default: the checkpoint's `model.code_infer`).
        #[arg(long, value_enum)]
        code_infer: Option<lafm::config::CodeInfer>,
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
    #[arg(long, default_value = "tiny")]
    preset: String,
    /// A TOML file merged over the preset.
    #[arg(long)]
    config: Option<PathBuf>,
    /// `key.path=value` overrides (e.g. --set model.image_size=32).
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
    #[arg(long)]
    quiet: bool,
}

#[derive(Args)]
struct ServeArgs {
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
    /// Euler denoising steps per chunk.
    #[arg(long, default_value_t = 10)]
    steps: usize,
    /// Code choice at inference (default: the checkpoint's `model.code_infer`).
    #[arg(long, value_enum)]
    code_infer: Option<lafm::config::CodeInfer>,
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
    #[arg(long, default_value = "tiny")]
    preset: String,
    /// A TOML file merged over the preset.
    #[arg(long)]
    config: Option<PathBuf>,
    /// `key.path=value` overrides, applied after the file (e.g. --set model.d_model=128).
    #[arg(long = "set")]
    overrides: Vec<String>,
    #[arg(long, value_enum)]
    method: Option<Method>,
    #[arg(long)]
    dataset: Option<String>,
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
struct BenchArgs {
    #[arg(long, default_value = "tiny")]
    preset: String,
    #[arg(long, value_enum, default_value = "lafm")]
    method: Method,
    /// Timed iterations after one warm-up.
    #[arg(long, default_value_t = 5)]
    iterations: usize,
    /// Training batch size (default: the preset's).
    #[arg(long)]
    batch_size: Option<usize>,
    /// `key.path=value` overrides of the preset.
    #[arg(long = "set")]
    overrides: Vec<String>,
    #[arg(long)]
    json: bool,
    /// `cpu`, `cuda` or `cuda:N` (CUDA needs a `--features cuda` build).
    #[arg(long, default_value = "cpu")]
    device: String,
}

#[derive(Subcommand)]
enum BenchCmd {
    /// Training steps/s (forward + backward + AdamW) at the preset's batch size.
    Train(BenchArgs),
    /// ms per chunk at batch 1: encoder once + 10 Euler steps.
    Infer(BenchArgs),
    /// LAM training steps/s and labelling frames/s on synthetic:moving at the preset's shapes.
    Lam {
        #[arg(long, default_value = "tiny")]
        preset: String,
        #[arg(long, default_value_t = 3)]
        iterations: usize,
        /// Training batch size (default: the preset's).
        #[arg(long)]
        batch_size: Option<usize>,
        /// Pairs per labelling batch.
        #[arg(long, default_value_t = 64)]
        label_batch: usize,
        #[arg(long = "set")]
        overrides: Vec<String>,
        #[arg(long)]
        json: bool,
    },
    /// Round-trip p50/p99 latency through `lafm serve` over loopback vs the same request in-process.
    Serve {
        #[arg(long, default_value = "tiny")]
        preset: String,
        #[arg(long, value_enum, default_value = "lafm")]
        method: Method,
        #[arg(long, default_value_t = 200)]
        iterations: usize,
        /// Side of the square images sent (default: the model's; others are resized by the server).
        #[arg(long)]
        request_size: Option<usize>,
        #[arg(long = "set")]
        overrides: Vec<String>,
        #[arg(long)]
        json: bool,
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

/// glibc malloc: serve every buffer from the heap (no mmap) and never trim it, so the tensors freed
/// and re-allocated every step reuse memory instead of fresh, page-faulting mmaps (issue 9; same
/// peak RSS, 5-10% faster paper-preset steps).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn tune_allocator() {
    // SAFETY: mallopt only sets allocator parameters; called before any other thread exists.
    unsafe {
        libc::mallopt(libc::M_MMAP_MAX, 0);
        libc::mallopt(libc::M_TRIM_THRESHOLD, i32::MAX);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn tune_allocator() {}

fn main() -> ExitCode {
    tune_allocator();
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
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

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Train(args) => {
            install_interrupt_handler()?;
            let (cfg, out, resume) = train_config(&args)?;
            let opts = RunOptions { out: out.clone(), resume, show_progress: !args.quiet, interrupt: &INTERRUPT };
            match train::run(&cfg, &opts)? {
                Outcome::Finished { step } => {
                    eprintln!("finished {step} steps; checkpoint in {}", out.join("checkpoint").display());
                    Ok(ExitCode::SUCCESS)
                }
                Outcome::Interrupted { step } => {
                    eprintln!("interrupted at step {step}; resume with: lafm train --resume {}", out.display());
                    Ok(ExitCode::from(130))
                }
            }
        }
        Command::EvalOffline { checkpoint, dataset, steps, batch_size, seed, code_infer, json } => {
            let report = eval_offline(&checkpoint, dataset.as_deref(), steps, batch_size, seed, code_infer)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                println!("method            {:?}", report.method);
                println!("samples           {}", report.samples);
                println!("action_l1         {:.4}", report.action_l1);
                println!("transport_cost    {:.4} (N(0, I): {:.4})", report.transport_cost, report.transport_cost_gaussian);
                if let Some(a) = report.ce_accuracy {
                    println!("ce_accuracy       {a:.4}");
                }
                if let (Some(h), Some(m)) = (report.action_l1_code_hit, report.action_l1_code_miss) {
                    println!("action_l1 when the code is right {h:.4}, wrong {m:.4}");
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench(BenchCmd::Act { preset, image_size, cameras, batch_size, iterations, device, json }) => {
            let r = lafm::policy::act::bench::run(&preset, image_size, cameras, batch_size, iterations, &lafm::config::device(&device)?)?;
            println!("{}", if json { serde_json::to_string_pretty(&r)? } else { r.to_string() });
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench(BenchCmd::Resnet { sizes, iterations }) => {
            for size in sizes {
                let (median, min) = lafm::bench::resnet(size, iterations)?;
                println!(
                    "bench resnet lafm resnet18 {size}x{size} batch 1 threads {}: {:.2} ms per image (median of {iterations}, best {:.2} ms)",
                    candle_core::utils::get_num_threads(),
                    median * 1e3,
                    min * 1e3
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench(BenchCmd::Lam { preset, iterations, batch_size, label_batch, mut overrides, json }) => {
            if let Some(b) = batch_size {
                overrides.push(format!("train.batch_size={b}"));
            }
            let cfg = lafm::lam::LamConfig::resolve(&preset, None, &overrides)?;
            let r = lafm::bench::lam(&cfg, iterations, label_batch)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!(
                    "bench lam preset={} params={} image={} batch={} threads={}: {:.3} train steps/s ({:.1} samples/s), {:.1} labelling frames/s (batch {}; median of {})",
                    r.preset,
                    r.parameters,
                    r.image_size,
                    r.batch_size,
                    r.threads,
                    r.train_steps_per_s,
                    r.train_samples_per_s,
                    r.label_frames_per_s,
                    r.label_batch,
                    r.iterations
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench(BenchCmd::Data { path, size, workers, batch_size, batches, cache_mb, json }) => {
            let r = lafm::bench::data(&path, size, workers, batch_size, batches, cache_mb)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!(
                    "bench data {} {size}x{size} cameras {} workers {workers} batch {batch_size} cache {cache_mb} MiB: {:.1} samples/s ({} batches in {:.2} s)",
                    path.display(),
                    r.cameras,
                    r.samples_per_s,
                    r.batches,
                    r.seconds
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench(BenchCmd::Serve { preset, method, iterations, request_size, mut overrides, json }) => {
            overrides.push(format!("method=\"{}\"", method_name(method)));
            let cfg = Config::resolve(&preset, None, &overrides)?;
            let r = lafm::bench::serve(&cfg, iterations, request_size)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&r)?);
            } else {
                println!(
                    "bench serve preset={} method={:?} threads={} request {} bytes ({}x{} images), {} iterations:\n  in-process  p50 {:.3} ms  p99 {:.3} ms\n  round trip  p50 {:.3} ms  p99 {:.3} ms\n  protocol overhead at p50: {:.3} ms (server-side decode + sampling p50 {:.3} ms; msgpack encode/decode alone p50 {:.3} ms)",
                    r.preset,
                    r.method,
                    r.threads,
                    r.request_bytes,
                    r.image_size,
                    r.image_size,
                    r.iterations,
                    r.in_process_p50_ms,
                    r.in_process_p99_ms,
                    r.round_trip_p50_ms,
                    r.round_trip_p99_ms,
                    r.overhead_p50_ms,
                    r.server_infer_p50_ms,
                    r.codec_p50_ms
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Lam(cmd) => lam(cmd),
        Command::Dataset(DatasetCmd::Info { path, json }) => {
            let ds = data::lerobot::LeRobotDataset::open(&path)?;
            let info = ds.summary();
            if json {
                println!("{}", serde_json::to_string_pretty(&info)?);
            } else {
                print!("{info}");
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Dataset(DatasetCmd::Validate { path }) => {
            let problems = data::lerobot::validate::validate(&path);
            if problems.is_empty() {
                println!("{}: valid", path.display());
                Ok(ExitCode::SUCCESS)
            } else {
                eprintln!("{}: {} problem(s)", path.display(), problems.len());
                for p in &problems {
                    eprintln!("  - {p}");
                }
                Ok(ExitCode::FAILURE)
            }
        }
        Command::Bench(BenchCmd::Train(args)) => bench_policy(&args, true),
        Command::Bench(BenchCmd::Infer(args)) => bench_policy(&args, false),
        Command::Text(TextCmd::Embed { model, pooling, normalize, texts, json }) => {
            use lafm::text::TextEncoder;
            let enc = lafm::text::bert::BertText::load(&model, pooling, normalize)?;
            let emb = enc.embed(&texts)?;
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
        Command::Analyze(cmd) => {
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
                            "{:?} ({}): action L1 {:.4}, transport cost {:.3}",
                            p.method,
                            p.checkpoint.display(),
                            p.action_l1,
                            p.transport_cost
                        );
                    }
                    println!(
                        "PCA explained variance: PC1 {:.3}, PC2 {:.3}",
                        r.explained_variance_ratio[0],
                        r.explained_variance_ratio.get(1).copied().unwrap_or(0.0)
                    );
                    out
                }
                AnalyzeCmd::Curves { checkpoint, out } => {
                    let n = lafm::viz::curves(&checkpoint, &out)?;
                    println!("{n} panels from {} run(s)", checkpoint.len());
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
        Command::Serve(a) => {
            let mut model = lafm::serve::Model::load(&a.checkpoint, a.config.as_deref(), a.mapping, a.steps)?;
            if let Some(c) = a.code_infer {
                model.policy.cfg.code_infer = c;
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
        Command::Quickstart { out, steps, lam_steps } => {
            install_interrupt_handler()?;
            quickstart(&out, steps, lam_steps)
        }
    }
}

/// `lafm lam train|label|inspect`.
fn lam(cmd: LamCmd) -> anyhow::Result<ExitCode> {
    match cmd {
        LamCmd::Train(args) => {
            install_interrupt_handler()?;
            let (cfg, sources, out, resume) = lam_train_config(&args)?;
            let opts = RunOptions { out: out.clone(), resume, show_progress: !args.quiet, interrupt: &INTERRUPT };
            match lafm::lam::train::run(&cfg, &sources, &opts)? {
                Outcome::Finished { step } => {
                    eprintln!("finished {step} steps; checkpoint in {}", out.join("checkpoint").display());
                    Ok(ExitCode::SUCCESS)
                }
                Outcome::Interrupted { step } => {
                    eprintln!("interrupted at step {step}; resume with: lafm lam train --resume {}", out.display());
                    Ok(ExitCode::from(130))
                }
            }
        }
        LamCmd::Label { checkpoint, dataset, camera, out, batch_size, quiet } => {
            let f = lafm::lam::label::run(&checkpoint, &dataset, &camera, &out, batch_size, !quiet)?;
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
            let r = lafm::lam::inspect::run(&checkpoint, &dataset, camera.as_deref(), &out, examples, pairs)?;
            println!(
                "{} pairs: MSE {:.5} (copy-last-frame {:.5}), codebook usage {:.3}, perplexity {:.2}",
                r.pairs, r.mse, r.copy_mse, r.codebook_usage, r.perplexity
            );
            println!("wrote {}", out.display());
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// The configuration, sources, run folder and resume flag for `lafm lam train`.
fn lam_train_config(args: &LamTrainArgs) -> anyhow::Result<(lafm::lam::LamConfig, Vec<lafm::lam::Source>, PathBuf, bool)> {
    if let Some(dir) = &args.resume {
        if let Some(out) = &args.out {
            if out != dir {
                bail!("--out {} differs from --resume {}: a resumed run continues in its own folder", out.display(), dir.display());
            }
        }
        let meta = lafm::lam::read_meta(&checkpoint::locate(dir)?)?;
        let mut cfg = meta.config;
        anyhow::ensure!(
            args.dataset.is_empty() && args.camera.is_empty() && args.config.is_none() && args.overrides.is_empty() && args.seed.is_none(),
            "--dataset, --camera, --config, --set and --seed cannot change when resuming (the checkpoint fixes them)"
        );
        if let Some(s) = args.steps {
            cfg.train.steps = s;
        }
        if let Some(d) = &args.device {
            cfg.train.device = d.clone();
        }
        cfg.validate()?;
        return Ok((cfg, meta.sources, dir.clone(), true));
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
        .map(|(i, d)| lafm::lam::Source { dataset: d.clone(), camera: args.camera[if args.camera.len() == 1 { 0 } else { i }].clone() })
        .collect();
    let mut overrides = args.overrides.clone();
    if let Some(s) = args.steps {
        overrides.push(format!("train.steps={s}"));
    }
    if let Some(s) = args.seed {
        overrides.push(format!("train.seed={s}"));
    }
    if let Some(d) = &args.device {
        overrides.push(format!("train.device={}", toml::Value::String(d.clone())));
    }
    let cfg = lafm::lam::LamConfig::resolve(&args.preset, args.config.as_deref(), &overrides)?;
    let out = args.out.clone().context("--out DIR is required (or --resume DIR)")?;
    Ok((cfg, sources, out, false))
}

/// `lafm bench train|infer`.
fn bench_policy(args: &BenchArgs, is_train: bool) -> anyhow::Result<ExitCode> {
    let mut overrides = args.overrides.clone();
    overrides.push(format!("method=\"{}\"", method_name(args.method)));
    if let Some(b) = args.batch_size {
        overrides.push(format!("train.batch_size={b}"));
    }
    let cfg = Config::resolve(&args.preset, None, &overrides)?;
    let device = lafm::config::device(&args.device)?;
    let r =
        if is_train { lafm::bench::train(&cfg, args.iterations, &device)? } else { lafm::bench::infer(&cfg, args.iterations, &device)? };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else if is_train {
        println!(
            "bench train preset={} method={:?} params={} batch={} device={} threads={}: {:.3} steps/s, {:.1} samples/s (median of {}, best {:.3} s; forward {:.3} s, backward {:.3} s, clip+AdamW {:.3} s)",
            r.preset,
            r.method,
            r.parameters,
            r.batch_size,
            r.device,
            r.threads,
            r.steps_per_s.unwrap(),
            r.samples_per_s.unwrap(),
            r.iterations,
            r.min_s,
            r.phases_s.unwrap()[0],
            r.phases_s.unwrap()[1],
            r.phases_s.unwrap()[2]
        );
    } else {
        println!(
            "bench infer preset={} method={:?} params={} device={} threads={}: {:.2} ms per chunk (encoder once + 10 Euler steps, batch 1; median of {}, best {:.2} ms)",
            r.preset,
            r.method,
            r.parameters,
            r.device,
            r.threads,
            r.ms_per_chunk.unwrap(),
            r.iterations,
            r.min_s * 1e3
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn method_name(m: Method) -> &'static str {
    match m {
        Method::Lafm => "lafm",
        Method::Fm => "fm",
        Method::FmLac => "fm_lac",
    }
}

/// The configuration, run folder and resume flag for `lafm train`.
fn train_config(args: &TrainArgs) -> anyhow::Result<(Config, PathBuf, bool)> {
    if let Some(dir) = &args.resume {
        if let Some(out) = &args.out {
            if out != dir {
                bail!("--out {} differs from --resume {}: a resumed run continues in its own folder", out.display(), dir.display());
            }
        }
        let mut cfg = checkpoint::read_meta(&checkpoint::locate(dir)?)?.config;
        let differs = |name: &str, given: bool| {
            if given { Err(anyhow::anyhow!("--{name} cannot change when resuming (the checkpoint fixes it)")) } else { Ok(()) }
        };
        differs("method", args.method.is_some_and(|m| m != cfg.method))?;
        differs("dataset", args.dataset.as_ref().is_some_and(|d| *d != cfg.dataset))?;
        differs("seed", args.seed.is_some_and(|s| s != cfg.train.seed))?;
        differs("config/--set", args.config.is_some() || !args.overrides.is_empty())?;
        if let Some(s) = args.steps {
            cfg.train.steps = s;
        }
        if let Some(d) = &args.device {
            cfg.train.device = d.clone();
        }
        cfg.validate()?;
        return Ok((cfg, dir.clone(), true));
    }
    let mut overrides = args.overrides.clone();
    if let Some(m) = args.method {
        overrides.push(format!("method=\"{}\"", method_name(m)));
    }
    if let Some(d) = &args.dataset {
        overrides.push(format!("dataset={}", toml::Value::String(d.clone())));
    }
    if let Some(s) = args.steps {
        overrides.push(format!("train.steps={s}"));
    }
    if let Some(s) = args.seed {
        overrides.push(format!("train.seed={s}"));
    }
    if let Some(d) = &args.device {
        overrides.push(format!("train.device={}", toml::Value::String(d.clone())));
    }
    let cfg = Config::resolve(&args.preset, args.config.as_deref(), &overrides)?;
    let out = args.out.clone().context("--out DIR is required (or --resume DIR)")?;
    Ok((cfg, out, false))
}

fn eval_offline(
    ckpt: &Path,
    dataset: Option<&str>,
    steps: usize,
    batch_size: usize,
    seed: u64,
    code_infer: Option<lafm::config::CodeInfer>,
) -> anyhow::Result<lafm::eval::OfflineReport> {
    let mut loaded = checkpoint::load_policy(ckpt, &candle_core::Device::Cpu)?;
    if let Some(c) = code_infer {
        loaded.policy.cfg.code_infer = c;
    }
    let cfg = &loaded.meta.config;
    let name = dataset.unwrap_or(&cfg.dataset);
    let data = data::open(name, Split::Val, cfg.model.backbone.image_size, cfg.model.horizon, &cfg.data)?;
    anyhow::ensure!(batch_size > 0, "--batch-size must be >= 1");
    lafm::eval::offline(&loaded, data.as_ref(), steps, batch_size, seed)
}

/// The whole pipeline on a built-in LeRobot dataset: tiny LAM → labels → tiny LAFM and FM → offline
/// evaluation → `report.md` with plots. Every stage resumes; rerun the same command after Ctrl-C.
fn quickstart(out: &Path, steps: usize, lam_steps: usize) -> anyhow::Result<ExitCode> {
    use lafm::data::moving::{CAMERA, Moving};
    use std::fmt::Write;
    std::fs::create_dir_all(out)?;
    let stage = |what: &str| eprintln!("[quickstart] {what}");
    // 1. Demonstrations, written as a LeRobot v3.0 dataset.
    let moving = Moving { seed: 0, episodes: 200, frames_per_episode: 16, fps: 8.0 };
    let (demos, classes) = moving.demonstrations(QUICKSTART_IMAGE, 0.02);
    let raw = out.join("data");
    if !raw.join("meta/info.json").exists() {
        stage(&format!("writing {} demonstrations ({} frames, {QUICKSTART_IMAGE}px) to {}", demos.len(), moving.len(), raw.display()));
        data::lerobot::write_dataset(&raw, moving.fps, &demos)?;
    }
    drop(demos);
    // 2. The latent action model on the demonstration video.
    let lam_dir = out.join("lam");
    let lam_cfg = lafm::lam::LamConfig::resolve(
        "tiny",
        None,
        &[format!("model.image_size={QUICKSTART_IMAGE}"), "model.patch_size=8".into(), format!("train.steps={lam_steps}")],
    )?;
    let sources = [lafm::lam::Source { dataset: raw.display().to_string(), camera: CAMERA.into() }];
    let resume = checkpoint::locate(&lam_dir).is_ok();
    stage(&format!("training the LAM ({lam_steps} steps) in {}{}", lam_dir.display(), if resume { " (resuming)" } else { "" }));
    let opts = RunOptions { out: lam_dir.clone(), resume, show_progress: true, interrupt: &INTERRUPT };
    if let Outcome::Interrupted { .. } = lafm::lam::train::run(&lam_cfg, &sources, &opts)? {
        return Ok(quickstart_interrupted(out));
    }
    // 3. One latent action per frame.
    let labelled = out.join("data_labelled");
    if !labelled.join("meta/info.json").exists() {
        stage(&format!("labelling {} with the LAM", raw.display()));
        lafm::lam::label::run(&lam_dir, &raw.display().to_string(), CAMERA, &labelled, 64, true)?;
    }
    let labelled_ds = data::lerobot::LeRobotDataset::open(&labelled)?;
    let labels =
        labelled_ds.columns.integer.get("latent_action").with_context(|| format!("{}: no latent_action column", labelled.display()))?;
    let frame_classes: Vec<usize> = classes.iter().flat_map(|&c| std::iter::repeat_n(c, moving.frames_per_episode)).collect();
    let codes: Vec<usize> = labels.iter().map(|&l| l as usize).collect();
    let nmi = lafm::eval::nmi(&codes, &frame_classes);
    // 4. LAFM and FM: same architecture, data, steps and seed.
    let mut rows = Vec::new();
    for method in [Method::Lafm, Method::Fm] {
        let name = method_name(method);
        let dir = out.join(name);
        let overrides = vec![
            format!("method=\"{name}\""),
            format!("dataset=\"{}\"", labelled.display()),
            format!("train.steps={steps}"),
            format!("model.num_codes={}", lam_cfg.model.num_codes),
        ];
        let cfg = Config::resolve("tiny", None, &overrides)?;
        let resume = checkpoint::locate(&dir).is_ok();
        stage(&format!("training {name} ({steps} steps) in {}{}", dir.display(), if resume { " (resuming)" } else { "" }));
        let opts = RunOptions { out: dir.clone(), resume, show_progress: true, interrupt: &INTERRUPT };
        if let Outcome::Interrupted { .. } = train::run(&cfg, &opts)? {
            return Ok(quickstart_interrupted(out));
        }
        // 5. Held-out episodes.
        rows.push((name, eval_offline(&dir, None, 10, 256, 0, None)?));
    }
    let used = {
        let mut u = codes.clone();
        u.sort_unstable();
        u.dedup();
        u.len()
    };
    let mut md = format!(
        "# lafm quickstart\n\nBuilt-in LeRobot v3.0 dataset `{}`: {} episodes of a square moving in one of six ways \
         (the task text says which), {QUICKSTART_IMAGE}px, {} fps. Tiny LAM ({lam_steps} steps) → labels → tiny LAFM and FM \
         ({steps} steps each, same seed); held-out episodes, 10 Euler steps.\n\n\
         LAM codes: {used}/{} used; NMI(code, true motion class) = {nmi:.3}.\n\n",
        raw.display(),
        moving.episodes,
        moving.fps,
        lam_cfg.model.num_codes
    );
    md.push_str("| method | action L1 | transport cost | transport cost N(0,I) | CE accuracy |\n|---|---|---|---|---|\n");
    for (name, r) in &rows {
        let acc = r.ce_accuracy.map(|a| format!("{a:.3}")).unwrap_or_else(|| "-".into());
        writeln!(md, "| {name} | {:.4} | {:.3} | {:.3} | {acc} |", r.action_l1, r.transport_cost, r.transport_cost_gaussian)?;
    }
    let ratio = rows[0].1.transport_cost / rows[1].1.transport_cost;
    writeln!(md, "\nLAFM / FM transport cost: {ratio:.3}; action L1 ratio: {:.3}.", rows[0].1.action_l1 / rows[1].1.action_l1)?;
    let runs = [out.join("lafm"), out.join("fm")];
    let plots = out.join("plots");
    lafm::viz::flow(&runs, None, &plots, 512, 10, 0.0, 0)?;
    lafm::viz::curves(&runs, &plots)?;
    lafm::viz::priors(&runs[0], None, &plots, 0)?;
    md.push_str("\n![vector fields](plots/flow.png)\n\n![training curves](plots/curves.png)\n\n![learned priors](plots/priors.png)\n");
    md.push_str(&metaworld_offer());
    let report = out.join("report.md");
    std::fs::write(&report, &md)?;
    println!(
        "{md}\nreport: {}\ndataset: {}, labelled: {}\nruns: {}, {}/lafm, {}/fm",
        report.display(),
        raw.display(),
        labelled.display(),
        lam_dir.display(),
        out.display(),
        out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// The next step after the quickstart: MetaWorld rollouts, runnable now if the simulator venv
/// (`sim/setup.sh`, or `$LAFM_SIM_PYTHON`) is installed.
fn metaworld_offer() -> String {
    let venv = std::env::var_os("LAFM_SIM_PYTHON").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("sim/.venv/bin/python"));
    let run = "experiments/metaworld_mt10.sh runs/metaworld_mt10";
    if venv.with_file_name("metaworld").exists() {
        format!(
            "\nThe MetaWorld simulator is installed ({}): `{run}` records MT10 expert demos, trains the LAM and \
             LAFM / FM / FM+LAC on them and evaluates rollouts through `lafm serve` (knobs and timings: \
             `docs/results/metaworld_mt10.md`).\n",
            venv.display()
        )
    } else {
        format!("\nFor MetaWorld rollouts, install the simulator with `sim/setup.sh`, then run `{run}`.\n")
    }
}

/// Image side of the quickstart dataset and models.
const QUICKSTART_IMAGE: usize = 32;

fn quickstart_interrupted(out: &Path) -> ExitCode {
    eprintln!("interrupted; run `lafm quickstart --out {}` again to continue", out.display());
    ExitCode::from(130)
}
