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
    /// Train tiny LAFM and FM policies on the built-in dataset, evaluate both, write a report.
    Quickstart {
        #[arg(long, default_value = "runs/quickstart")]
        out: PathBuf,
        /// Training steps per policy.
        #[arg(long, default_value_t = 1500)]
        steps: usize,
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
    /// ms per image of the ResNet18 backbone alone (batch 1, eval mode, random weights).
    Resnet {
        /// Input sizes (multiples of 32).
        #[arg(long = "size", default_values_t = [128, 224])]
        sizes: Vec<usize>,
        #[arg(long, default_value_t = 20)]
        iterations: usize,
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
        Command::EvalOffline { checkpoint, dataset, steps, batch_size, seed, json } => {
            let report = eval_offline(&checkpoint, dataset.as_deref(), steps, batch_size, seed)?;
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
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench(BenchCmd::Resnet { sizes, iterations }) => {
            for size in sizes {
                let (median, min) = lafm::bench::resnet(size, iterations)?;
                println!(
                    "bench resnet lafm resnet18 {size}x{size} batch 1 threads {}: {:.2} ms per image (median of {iterations}, best {:.2} ms)",
                    candle_core::utils::get_num_threads(), median * 1e3, min * 1e3
                );
            }
            Ok(ExitCode::SUCCESS)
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
                        println!("{:?} ({}): action L1 {:.4}, transport cost {:.3}", p.method, p.checkpoint.display(), p.action_l1, p.transport_cost);
                    }
                    println!("PCA explained variance: PC1 {:.3}, PC2 {:.3}", r.explained_variance_ratio[0], r.explained_variance_ratio.get(1).copied().unwrap_or(0.0));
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
                        println!("{code:>5} {:>7} {:>14.3} {:>10.3} {:>7.3}", r.items, r.learned_prior, r.standard_normal, r.learned_prior / r.standard_normal);
                    }
                    out
                }
            };
            println!("wrote {}", out.display());
            Ok(ExitCode::SUCCESS)
        }
        Command::Quickstart { out, steps } => {
            install_interrupt_handler()?;
            quickstart(&out, steps)
        }
    }
}

/// `lafm bench train|infer`.
fn bench_policy(args: &BenchArgs, is_train: bool) -> anyhow::Result<ExitCode> {
    let mut overrides = args.overrides.clone();
    overrides.push(format!("method=\"{}\"", method_name(args.method)));
    if let Some(b) = args.batch_size {
        overrides.push(format!("train.batch_size={b}"));
    }
    let cfg = Config::resolve(&args.preset, None, &overrides)?;
    let device = lafm::bench::parse_device(&args.device)?;
    let r = if is_train { lafm::bench::train(&cfg, args.iterations, &device)? } else { lafm::bench::infer(&cfg, args.iterations, &device)? };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else if is_train {
        println!(
            "bench train preset={} method={:?} params={} batch={} device={} threads={}: {:.3} steps/s, {:.1} samples/s (median of {}, best {:.3} s; forward {:.3} s, backward {:.3} s, clip+AdamW {:.3} s)",
            r.preset, r.method, r.parameters, r.batch_size, r.device, r.threads, r.steps_per_s.unwrap(), r.samples_per_s.unwrap(), r.iterations, r.min_s,
            r.phases_s.unwrap()[0], r.phases_s.unwrap()[1], r.phases_s.unwrap()[2]
        );
    } else {
        println!(
            "bench infer preset={} method={:?} params={} device={} threads={}: {:.2} ms per chunk (encoder once + 10 Euler steps, batch 1; median of {}, best {:.2} ms)",
            r.preset, r.method, r.parameters, r.device, r.threads, r.ms_per_chunk.unwrap(), r.iterations, r.min_s * 1e3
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
        let differs = |name: &str, given: bool| if given { Err(anyhow::anyhow!("--{name} cannot change when resuming (the checkpoint fixes it)")) } else { Ok(()) };
        differs("method", args.method.is_some_and(|m| m != cfg.method))?;
        differs("dataset", args.dataset.as_ref().is_some_and(|d| *d != cfg.dataset))?;
        differs("seed", args.seed.is_some_and(|s| s != cfg.train.seed))?;
        differs("config/--set", args.config.is_some() || !args.overrides.is_empty())?;
        if let Some(s) = args.steps {
            cfg.train.steps = s;
            cfg.validate()?;
        }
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
    let cfg = Config::resolve(&args.preset, args.config.as_deref(), &overrides)?;
    let out = args.out.clone().context("--out DIR is required (or --resume DIR)")?;
    Ok((cfg, out, false))
}

fn eval_offline(ckpt: &Path, dataset: Option<&str>, steps: usize, batch_size: usize, seed: u64) -> anyhow::Result<lafm::eval::OfflineReport> {
    let loaded = checkpoint::load_policy(ckpt, &candle_core::Device::Cpu)?;
    let cfg = &loaded.meta.config;
    let name = dataset.unwrap_or(&cfg.dataset);
    let data = data::open(name, Split::Val, cfg.model.backbone.image_size, cfg.model.horizon)?;
    anyhow::ensure!(batch_size > 0, "--batch-size must be >= 1");
    lafm::eval::offline(&loaded, data.as_ref(), steps, batch_size, seed)
}

/// Trains tiny LAFM and FM on `synthetic:modes` with the same seed and steps, evaluates both.
fn quickstart(out: &Path, steps: usize) -> anyhow::Result<ExitCode> {
    use std::fmt::Write;
    std::fs::create_dir_all(out)?;
    let mut rows = Vec::new();
    for method in [Method::Lafm, Method::Fm] {
        let name = method_name(method);
        let dir = out.join(name);
        let overrides = vec![format!("method=\"{name}\""), format!("train.steps={steps}")];
        let cfg = Config::resolve("tiny", None, &overrides)?;
        let resume = checkpoint::locate(&dir).is_ok();
        eprintln!("[quickstart] training {name} ({steps} steps) in {}{}", dir.display(), if resume { " (resuming)" } else { "" });
        let opts = RunOptions { out: dir.clone(), resume, show_progress: true, interrupt: &INTERRUPT };
        if let Outcome::Interrupted { step } = train::run(&cfg, &opts)? {
            eprintln!("interrupted at step {step}; run `lafm quickstart --out {}` again to continue", out.display());
            return Ok(ExitCode::from(130));
        }
        let r = eval_offline(&dir, None, 10, 256, 0)?;
        rows.push((name, r));
    }
    let mut md = String::from("# lafm quickstart\n\ntiny preset, `synthetic:modes`, same seed and steps; held-out split, 10 Euler steps.\n\n");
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
    let report = out.join("report.md");
    std::fs::write(&report, &md)?;
    println!("{md}\nreport: {}\nruns: {}/lafm, {}/fm", report.display(), out.display(), out.display());
    Ok(ExitCode::SUCCESS)
}
