//! `lafm analyze priors|flow|curves|transport|field`: the paper's Figures 5–6 and Proposition 1
//! as PNG plots plus the numbers behind them (JSON/CSV), and the vector-field diagnostics.

pub mod field;
pub mod stats;

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use candle_core::Device;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::data::{self, Batch, Dataset, Sample, Split};
use crate::nn::randn;
use crate::policy::SampleNoise;
use crate::policy::{Loaded, Policy};
use crate::policy::{Method, PriorShape};
use stats::{Pca, embed2, expected_transport};

/// A white PNG canvas; the plots' one font (Ubuntu Light, crate `epaint_default_fonts`) is inside
/// the binary, so text renders on a machine without fonts or fontconfig.
pub fn canvas(path: &Path, size: (u32, u32)) -> anyhow::Result<DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>> {
    static FONT: std::sync::Once = std::sync::Once::new();
    FONT.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold] {
            let registered = plotters::style::register_font("sans-serif", style, epaint_default_fonts::UBUNTU_LIGHT);
            assert!(registered.is_ok(), "the embedded font parses");
        }
    });
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    Ok(root)
}

pub(crate) fn plot_err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow::anyhow!("drawing the plot: {e}")
}

fn write_json(path: &Path, value: &impl Serialize) -> anyhow::Result<()> {
    fs::write(path, serde_json::to_string_pretty(value)?).with_context(|| format!("writing {}", path.display()))
}

fn open_data(m: &Loaded, dataset: Option<&str>, split: Split) -> anyhow::Result<Box<dyn Dataset>> {
    let cfg = &m.meta.config;
    let d = data::open(dataset.unwrap_or(&cfg.dataset), split, cfg.model.backbone.image_size, cfg.model.horizon, &cfg.data)?;
    anyhow::ensure!(d.spec() == &m.meta.spec, "the dataset's features differ from the ones {} was trained on", m.dir.display());
    Ok(d)
}

/// Padded range around `v` for an axis.
fn range(v: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| (l.min(x), h.max(x)));
    let pad = ((hi - lo) * 0.08).max(1e-3);
    lo - pad..hi + pad
}

/// Per-code rows of length H x A (a prior of shape A repeats over steps).
type Rows = Vec<Vec<f32>>;

/// Per-code prior means and variances as [`Rows`].
fn prior_rows(m: &Loaded) -> anyhow::Result<Option<(Rows, Rows)>> {
    let Some(p) = &m.policy.priors else { return Ok(None) };
    let h = p.horizon;
    let expand = |t: &candle_core::Tensor| -> anyhow::Result<Rows> {
        let rows = t.to_vec2::<f32>()?;
        Ok(match p.shape {
            PriorShape::Action => rows.into_iter().map(|r| r.repeat(h)).collect(),
            PriorShape::Chunk => rows,
        })
    };
    let mu = expand(&p.mu.weight)?;
    let sigma2 = expand(&(p.log_sigma_table()? * 2.0)?.exp()?)?;
    Ok(Some((mu, sigma2)))
}

#[derive(Debug, Serialize)]
pub struct PriorRow {
    pub code: usize,
    /// Frames of the training split labelled with this code.
    pub usage: usize,
    pub mean_norm: f64,
    pub trace_sigma: f64,
    /// The mean's 2-D embedding: t-SNE (Fig. 5), or PCA below 4 codes, where t-SNE is undefined.
    pub embedding: (f64, f64),
    pub projection: &'static str,
}

/// t-SNE (PCA below 4 codes) of the learned prior means, coloured and sized by trace(Sigma_k), usage annotated.
pub fn priors(ckpt: &Path, dataset: Option<&str>, out: &Path, seed: u64) -> anyhow::Result<Vec<PriorRow>> {
    let m = Policy::load(ckpt, &Device::Cpu)?;
    let Some(p) = &m.policy.priors else {
        bail!("{}: method {} has no learned priors (only lafm does)", m.dir.display(), m.meta.config.method.cli_name())
    };
    let mu = p.mu.weight.to_vec2::<f32>()?;
    let sigma2 = (p.log_sigma_table()? * 2.0)?.exp()?.to_vec2::<f32>()?;
    let data = open_data(&m, dataset, Split::Train)?;
    let mut usage = vec![0usize; mu.len()];
    for i in 0..data.len() {
        if let Some(k) = data.get(i)?.latent_action {
            usage[k as usize] += 1;
        }
    }
    let points: Vec<Vec<f64>> = mu.iter().map(|r| r.iter().map(|&x| x as f64).collect()).collect();
    let (xy, projection) = embed2(&points, seed)?;
    let rows: Vec<PriorRow> = (0..mu.len())
        .map(|k| PriorRow {
            code: k,
            usage: usage[k],
            mean_norm: mu[k].iter().map(|x| (x * x) as f64).sum::<f64>().sqrt(),
            trace_sigma: sigma2[k].iter().map(|&x| x as f64).sum(),
            embedding: xy[k],
            projection,
        })
        .collect();
    fs::create_dir_all(out)?;
    write_json(&out.join("priors.json"), &rows)?;
    let mut csv = String::from("code,usage,mean_norm,trace_sigma,projection,x,y\n");
    for r in &rows {
        csv += &format!("{},{},{},{},{},{},{}\n", r.code, r.usage, r.mean_norm, r.trace_sigma, projection, r.embedding.0, r.embedding.1);
    }
    fs::write(out.join("priors.csv"), csv)?;

    let (tmin, tmax) = rows.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), r| (l.min(r.trace_sigma), h.max(r.trace_sigma)));
    let norm = |t: f64| if tmax > tmin { (t - tmin) / (tmax - tmin) } else { 0.5 };
    let path = out.join("priors.png");
    let root = canvas(&path, (900, 760))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("prior means, {projection} ({} codes)", rows.len()), ("sans-serif", 24))
        .margin(20)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(range(rows.iter().map(|r| r.embedding.0)), range(rows.iter().map(|r| r.embedding.1)))
        .map_err(plot_err)?;
    chart.configure_mesh().x_desc(format!("{projection} 1")).y_desc(format!("{projection} 2")).draw().map_err(plot_err)?;
    chart
        .draw_series(rows.iter().map(|r| {
            let c = ViridisRGB::get_color(norm(r.trace_sigma) as f32);
            let style = if r.usage > 0 { c.mix(0.8).filled() } else { RGBColor(170, 170, 170).mix(0.5).filled() };
            Circle::new(r.embedding, 5 + (20.0 * norm(r.trace_sigma)) as i32, style)
        }))
        .map_err(plot_err)?;
    chart
        .draw_series(
            rows.iter()
                .filter(|r| r.usage > 0)
                .map(|r| Text::new(format!("{} (n={})", r.code, r.usage), (r.embedding.0, r.embedding.1), ("sans-serif", 14).into_font())),
        )
        .map_err(plot_err)?;
    root.draw(&Text::new(
        format!(
            "colour and size: trace(Sigma_k) from {tmin:.3} (dark, small) to {tmax:.3} (yellow, large); grey: code unused in the labels"
        ),
        (20, 735),
        ("sans-serif", 14).into_font(),
    ))
    .map_err(plot_err)?;
    root.present().map_err(plot_err)?;
    Ok(rows)
}

#[derive(Serialize)]
pub struct FlowPanel {
    pub checkpoint: PathBuf,
    pub method: Method,
    pub action_l1: f64,
    pub transport_cost: f64,
}

#[derive(Serialize)]
pub struct FlowReport {
    pub items: usize,
    pub steps: usize,
    pub offset: f64,
    /// Variance fraction of every principal component of the target actions.
    pub explained_variance_ratio: Vec<f64>,
    pub panels: Vec<FlowPanel>,
}

fn flat(t: &candle_core::Tensor) -> anyhow::Result<Vec<Vec<f64>>> {
    let (b, h, a) = t.dims3()?;
    let v = t.flatten_all()?.to_vec1::<f32>()?;
    Ok((0..b).map(|i| v[i * h * a..(i + 1) * h * a].iter().map(|&x| x as f64).collect()).collect())
}

/// Appendix A's vector-field figure: one panel per checkpoint, shared PCA of the targets.
/// As in the paper, `offset` shifts each A^tau left along PC1 by `offset * (1 - tau)` so the
/// transport is visible (0: no shift).
pub fn flow(
    ckpts: &[PathBuf],
    dataset: Option<&str>,
    out: &Path,
    items: usize,
    steps: usize,
    offset: f64,
    seed: u64,
) -> anyhow::Result<FlowReport> {
    anyhow::ensure!(!ckpts.is_empty(), "give at least one --checkpoint");
    anyhow::ensure!(steps > 0 && items >= 2, "--steps must be >= 1 and --items >= 2");
    let models = ckpts.iter().map(|c| Policy::load(c, &Device::Cpu)).collect::<anyhow::Result<Vec<_>>>()?;
    let data = open_data(&models[0], dataset, Split::Val)?;
    let spec = data.spec().clone();
    for m in &models[1..] {
        anyhow::ensure!(m.meta.spec == spec, "{} and {} were trained on different features", models[0].dir.display(), m.dir.display());
    }
    let samples: Vec<Sample> = (0..items.min(data.len())).map(|i| data.get(i)).collect::<anyhow::Result<_>>()?;
    let batch = Batch::collate(&samples, &spec, &models[0].text_table, &Device::Cpu)?;
    let zeta = randn(&mut ChaCha8Rng::seed_from_u64(seed), &[samples.len(), spec.horizon, spec.action_dim], &Device::Cpu)?;
    let targets = flat(&batch.actions)?;
    let pca = Pca::fit(&targets)?;
    let ev = &pca.explained_variance_ratio;
    let tgt: Vec<(f64, f64)> = targets.iter().map(|r| pca.project2(r)).collect();

    let mut panels = Vec::new();
    let mut paths = Vec::new();
    for m in &models {
        let s = m.policy.sample(&batch.obs, &SampleNoise { zeta: zeta.clone(), code_u: None }, steps, true)?;
        let shift = |i: usize| offset * (1.0 - i as f64 / steps as f64);
        let path: Vec<Vec<(f64, f64)>> = s
            .path
            .iter()
            .enumerate()
            .map(|(i, t)| Ok(flat(t)?.iter().map(|r| pca.project2(r)).map(|(x, y)| (x - shift(i), y)).collect()))
            .collect::<anyhow::Result<_>>()?;
        let (pred, eps) = (flat(&s.actions)?, flat(&s.eps)?);
        let n = targets.len() as f64;
        let l1 =
            pred.iter().zip(&targets).map(|(p, t)| p.iter().zip(t).map(|(a, b)| (a - b).abs()).sum::<f64>() / t.len() as f64).sum::<f64>()
                / n;
        let cost = eps.iter().zip(&targets).map(|(e, t)| e.iter().zip(t).map(|(a, b)| (a - b).powi(2)).sum::<f64>()).sum::<f64>() / n;
        panels.push(FlowPanel { checkpoint: m.dir.clone(), method: m.meta.config.method, action_l1: l1, transport_cost: cost });
        paths.push(path);
    }
    let all = paths.iter().flatten().flatten().chain(&tgt);
    let (xr, yr) = (range(all.clone().map(|p| p.0)), range(all.map(|p| p.1)));

    fs::create_dir_all(out)?;
    let file = out.join("flow.png");
    let root = canvas(&file, (700 * models.len() as u32, 700))?;
    for ((area, panel), path) in root.split_evenly((1, models.len())).iter().zip(&panels).zip(&paths) {
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("{}: L1 {:.3}, transport cost {:.2}", panel.method.cli_name(), panel.action_l1, panel.transport_cost),
                ("sans-serif", 20),
            )
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(xr.clone(), yr.clone())
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc(format!("PC1 ({:.1}% of variance)", 100.0 * ev[0]))
            .y_desc(format!("PC2 ({:.1}% of variance)", 100.0 * ev.get(1).copied().unwrap_or(0.0)))
            .draw()
            .map_err(plot_err)?;
        for i in 0..tgt.len() {
            chart.draw_series(LineSeries::new(path.iter().map(|step| step[i]), BLUE.mix(0.15))).map_err(plot_err)?;
        }
        let dots = |pts: &Vec<(f64, f64)>, c: RGBColor| pts.iter().map(move |&p| Circle::new(p, 2, c.filled())).collect::<Vec<_>>();
        chart
            .draw_series(dots(&path[0], RGBColor(160, 160, 160)))
            .map_err(plot_err)?
            .label("noise eps")
            .legend(|p| Circle::new(p, 3, RGBColor(160, 160, 160).filled()));
        chart
            .draw_series(dots(path.last().unwrap(), BLACK))
            .map_err(plot_err)?
            .label("prediction")
            .legend(|p| Circle::new(p, 3, BLACK.filled()));
        chart.draw_series(tgt.iter().map(|&p| Cross::new(p, 4, RED))).map_err(plot_err)?.label("target").legend(|p| Cross::new(p, 4, RED));
        chart
            .draw_series(std::iter::once(PathElement::new(vec![], BLUE)))
            .map_err(plot_err)?
            .label("Euler path")
            .legend(|(x, y)| PathElement::new(vec![(x - 8, y), (x + 8, y)], BLUE));
        chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).draw().map_err(plot_err)?;
    }
    root.present().map_err(plot_err)?;
    let report = FlowReport { items: tgt.len(), steps, offset, explained_variance_ratio: ev.clone(), panels };
    write_json(&out.join("flow.json"), &report)?;
    Ok(report)
}

const CURVES: [&str; 11] =
    ["loss", "fm", "ce", "kl", "ce_accuracy", "lr", "grad_norm", "samples_per_s", "sigma_ratio_median", "sigma_ratio_min", "mu_norm_mean"];

/// `metrics.jsonl` of a run folder (or of the run holding a checkpoint folder).
fn read_metrics(run: &Path) -> anyhow::Result<Vec<serde_json::Value>> {
    let file = [run.join("metrics.jsonl"), run.parent().map(|p| p.join("metrics.jsonl")).unwrap_or_default()]
        .into_iter()
        .find(|f| f.is_file())
        .with_context(|| format!("{}: no metrics.jsonl in this run folder", run.display()))?;
    fs::read_to_string(&file)?
        .lines()
        .enumerate()
        .map(|(i, l)| serde_json::from_str(l).with_context(|| format!("{}: line {} is not JSON", file.display(), i + 1)))
        .collect()
}

/// Loss terms, CE accuracy, lr, grad-norm, throughput and (lafm) the priors' width relative to the
/// codes' action spread over steps, several runs overlaid; the last panel is the first run's argmax
/// usage per code.
pub fn curves(runs: &[PathBuf], out: &Path) -> anyhow::Result<usize> {
    anyhow::ensure!(!runs.is_empty(), "give at least one --checkpoint (run folder)");
    let logs = runs.iter().map(|r| read_metrics(r)).collect::<anyhow::Result<Vec<_>>>()?;
    fs::create_dir_all(out)?;
    let mut csv = format!("run,step,{}\n", CURVES.join(","));
    for (run, log) in runs.iter().zip(&logs) {
        for row in log {
            let vals: Vec<String> = CURVES.iter().map(|k| row[k].as_f64().map(|v| v.to_string()).unwrap_or_default()).collect();
            csv += &format!("{},{},{}\n", run.display(), row["step"], vals.join(","));
        }
    }
    fs::write(out.join("curves.csv"), csv)?;
    let file = out.join("curves.png");
    let root = canvas(&file, (1800, 1300))?;
    let mut drawn = 0;
    let usage_of = |r: &serde_json::Value, k: usize| Some((r["step"].as_f64()?, r["code_usage"].get(k)?.as_f64()?));
    let codes = logs[0].iter().filter_map(|r| r["code_usage"].as_array().map(Vec::len)).max().unwrap_or(0);
    let keys = CURVES.iter().map(|k| k.to_string()).chain(std::iter::once("code usage (first run)".to_string()));
    for (area, key) in root.split_evenly((4, 3)).iter().zip(keys) {
        let (series, names): (Vec<Vec<(f64, f64)>>, Vec<String>) = if key.starts_with("code usage") {
            (0..codes).map(|k| (logs[0].iter().filter_map(|r| usage_of(r, k)).collect(), format!("code {k}"))).unzip()
        } else {
            let name =
                |run: &PathBuf| run.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_else(|| run.display().to_string());
            let s = logs.iter().map(|log| log.iter().filter_map(|r| Some((r["step"].as_f64()?, r[&key].as_f64()?))).collect());
            (s.collect(), runs.iter().map(name).collect())
        };
        if series.iter().all(|s| s.is_empty()) {
            continue;
        }
        let pts = series.iter().flatten();
        let mut chart = ChartBuilder::on(area)
            .caption(&key, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(range(pts.clone().map(|p| p.0)), range(pts.map(|p| p.1)))
            .map_err(plot_err)?;
        chart.configure_mesh().x_desc("step").draw().map_err(plot_err)?;
        for (i, (s, name)) in series.iter().zip(names).enumerate() {
            let c = Palette99::pick(i).to_rgba();
            chart
                .draw_series(LineSeries::new(s.iter().copied(), c.stroke_width(2)))
                .map_err(plot_err)?
                .label(name)
                .legend(move |(x, y)| PathElement::new(vec![(x - 8, y), (x + 8, y)], c.stroke_width(2)));
        }
        chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).draw().map_err(plot_err)?;
        drawn += 1;
    }
    root.present().map_err(plot_err)?;
    Ok(drawn)
}

#[derive(Serialize)]
pub struct TransportRow {
    /// Latent-action label (from the dataset), or None for the whole split.
    pub code: Option<u32>,
    pub items: usize,
    /// E||A - eps||^2 with eps from the prior the policy selects (closed form).
    pub learned_prior: f64,
    /// The same for eps ~ N(0, I).
    pub standard_normal: f64,
    /// One Monte-Carlo draw per item from the selected prior, as a check of the closed form.
    pub learned_prior_sampled: f64,
}

/// Proposition 1 measured: transport cost under the learned priors vs N(0, I), per latent code.
pub fn transport(ckpt: &Path, dataset: Option<&str>, out: &Path, seed: u64) -> anyhow::Result<Vec<TransportRow>> {
    let m = Policy::load(ckpt, &Device::Cpu)?;
    let data = open_data(&m, dataset, Split::Val)?;
    let spec = data.spec().clone();
    let priors = prior_rows(&m)?;
    let chunk = spec.horizon * spec.action_dim;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // Per label (index C = all items): items, learned, standard, sampled.
    let codes = m.meta.config.model.num_codes;
    let mut acc = vec![(0usize, 0f64, 0f64, 0f64); codes + 1];
    for start in (0..data.len()).step_by(256) {
        let samples: Vec<Sample> = (start..(start + 256).min(data.len())).map(|i| data.get(i)).collect::<anyhow::Result<_>>()?;
        let batch = Batch::collate(&samples, &spec, &m.text_table, &Device::Cpu)?;
        let zeta = randn(&mut rng, &[samples.len(), spec.horizon, spec.action_dim], &Device::Cpu)?;
        let s = m.policy.sample(&batch.obs, &SampleNoise { zeta: zeta.clone(), code_u: None }, 1, false)?;
        let eps = s.eps.flatten_all()?.to_vec1::<f32>()?;
        for (i, x) in samples.iter().enumerate() {
            let valid: Vec<bool> = x.action_is_pad.iter().flat_map(|&p| std::iter::repeat_n(!p, spec.action_dim)).collect();
            let standard = expected_transport(&x.actions, &vec![0.0; chunk], &vec![1.0; chunk], &valid);
            let learned = match (&priors, &s.code) {
                (Some((mu, s2)), Some(code)) => expected_transport(&x.actions, &mu[code[i] as usize], &s2[code[i] as usize], &valid),
                _ => standard,
            };
            let e = &eps[i * chunk..(i + 1) * chunk];
            let sampled: f64 = x.actions.iter().zip(e).zip(&valid).filter(|(_, v)| **v).map(|((a, b), _)| ((a - b) as f64).powi(2)).sum();
            let mut add = |slot: usize| {
                let r = &mut acc[slot];
                *r = (r.0 + 1, r.1 + learned, r.2 + standard, r.3 + sampled);
            };
            add(codes);
            if let Some(k) = x.latent_action {
                add(k as usize);
            }
        }
    }
    let rows: Vec<TransportRow> = acc
        .iter()
        .enumerate()
        .filter(|(_, r)| r.0 > 0)
        .map(|(k, r)| TransportRow {
            code: (k < codes).then_some(k as u32),
            items: r.0,
            learned_prior: r.1 / r.0 as f64,
            standard_normal: r.2 / r.0 as f64,
            learned_prior_sampled: r.3 / r.0 as f64,
        })
        .collect();
    fs::create_dir_all(out)?;
    write_json(&out.join("transport.json"), &rows)?;
    let mut csv = String::from("code,items,learned_prior,standard_normal,learned_prior_sampled\n");
    for r in &rows {
        let code = r.code.map(|c| c.to_string()).unwrap_or_else(|| "all".into());
        csv += &format!("{code},{},{},{},{}\n", r.items, r.learned_prior, r.standard_normal, r.learned_prior_sampled);
    }
    fs::write(out.join("transport.csv"), csv)?;

    let file = out.join("transport.png");
    let root = canvas(&file, (900, 600))?;
    let top = rows.iter().map(|r| r.standard_normal.max(r.learned_prior)).fold(0.0, f64::max) * 1.35;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("transport cost E||A - eps||^2 per latent code ({})", m.meta.config.method.cli_name()), ("sans-serif", 22))
        .margin(20)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..rows.len() as f64, 0f64..top.max(1e-6))
        .map_err(plot_err)?;
    let labels: Vec<String> = rows.iter().map(|r| r.code.map(|c| c.to_string()).unwrap_or_else(|| "all".into())).collect();
    chart
        .configure_mesh()
        .disable_x_mesh()
        // Ticks every half unit; only the bar-pair centres (i + 0.5) get a label.
        .x_labels(2 * rows.len() + 1)
        .x_label_formatter(&|x| match (x.fract() - 0.5).abs() < 1e-6 {
            true => labels.get(x.floor() as usize).cloned().unwrap_or_default(),
            false => String::new(),
        })
        .x_desc("latent code (dataset label)")
        .y_desc("E||A - eps||^2")
        .draw()
        .map_err(plot_err)?;
    let bar = |i: usize, off: f64, v: f64, c: RGBColor| Rectangle::new([(i as f64 + off, 0.0), (i as f64 + off + 0.38, v)], c.filled());
    chart
        .draw_series(rows.iter().enumerate().map(|(i, r)| bar(i, 0.1, r.standard_normal, RGBColor(160, 160, 160))))
        .map_err(plot_err)?
        .label("N(0, I)")
        .legend(|(x, y)| Rectangle::new([(x - 6, y - 6), (x + 6, y + 6)], RGBColor(160, 160, 160).filled()));
    chart
        .draw_series(rows.iter().enumerate().map(|(i, r)| bar(i, 0.5, r.learned_prior, BLUE)))
        .map_err(plot_err)?
        .label("learned prior")
        .legend(|(x, y)| Rectangle::new([(x - 6, y - 6), (x + 6, y + 6)], BLUE.filled()));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(plot_err)?;
    root.present().map_err(plot_err)?;
    Ok(rows)
}
