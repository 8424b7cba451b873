//! `lafm analyze field`: why a flow policy's vector field helps or hurts (issue 34), on held-out
//! data and the same zeta for every measurement: the flow loss per tau bucket, the decoder's
//! observation sensitivity per tau, action L1 per Euler-step count, the classifier's accuracy on
//! held-out vs training frames and, for the code-driven methods, what a wrong code costs.

use std::fs;
use std::path::{Path, PathBuf};

use candle_core::{DType, Device, Tensor};
use plotters::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::{canvas, open_data, plot_err, range, write_json};
use crate::data::{Batch, Dataset, Sample, Split};
use crate::nn::randn;
use crate::policy::{Condition, Loaded, Method, Policy, flow};

/// tau buckets of the flow-loss breakdown (the noisy end is where the observation matters most).
pub const TAU_BUCKETS: [(f64, f64); 4] = [(0.0, 0.05), (0.05, 0.2), (0.2, 0.5), (0.5, 1.0)];
/// tau values of the observation-sensitivity probe.
pub const SENSITIVITY_TAUS: [f64; 4] = [0.0, 0.1, 0.5, 0.9];
/// Euler-step counts of the action-L1 sweep.
pub const EULER_STEPS: [usize; 4] = [1, 2, 4, 10];

#[derive(Debug, Serialize)]
pub struct FieldReport {
    pub checkpoint: PathBuf,
    pub method: String,
    pub items: usize,
    /// (tau bucket, masked mean ||v - u||^2), the source from the inference code.
    pub flow_loss: Vec<((f64, f64), f64)>,
    /// (tau, mean ||v(x, m) - v(x, m')|| / ||v(x, m)||) with the memories m' shuffled across items.
    pub observation_sensitivity: Vec<(f64, f64)>,
    /// (Euler steps, held-out action L1).
    pub action_l1: Vec<(usize, f64)>,
    pub ce_accuracy_heldout: Option<f64>,
    pub ce_accuracy_train: Option<f64>,
    /// Action L1 (10 steps) of the items whose code hit / missed the label.
    pub action_l1_code_hit: Option<f64>,
    pub action_l1_code_miss: Option<f64>,
    pub code_swap: Option<CodeSwap>,
    pub prior_separation: Option<Separation>,
}

/// The chunk sampled with another code (another code's prior for lafm, its embedding for fm_lac):
/// a code drawn uniformly among the other codes of the training labels, same zeta, 10 steps.
#[derive(Debug, Serialize)]
pub struct CodeSwap {
    pub action_l1_own: f64,
    pub action_l1_swapped: f64,
    /// action_l1_swapped / action_l1_own - 1: zero when the code does not matter.
    pub sensitivity: f64,
    /// Mean |a_swapped - a_own| per action entry.
    pub output_change: f64,
}

/// ||mu_j - mu_k|| / sqrt((tr Sigma_j + tr Sigma_k) / 2) over the pairs of codes with training labels.
#[derive(Debug, Serialize)]
pub struct Separation {
    pub median: f64,
    pub min: f64,
    pub pairs: usize,
}

fn scalar(t: Tensor) -> anyhow::Result<f64> {
    Ok(t.to_dtype(DType::F64)?.to_scalar::<f64>()?)
}

/// Up to `n` items of `data`, evenly spaced (deterministic).
fn subsample(data: &dyn Dataset, n: usize) -> anyhow::Result<Vec<Sample>> {
    let len = data.len();
    let n = n.min(len);
    (0..n).map(|i| data.get(i * len / n)).collect()
}

/// Per-code frame counts of the training split (targets only).
fn label_histogram(data: &dyn Dataset, codes: usize) -> anyhow::Result<Vec<usize>> {
    let mut h = vec![0; codes];
    for i in 0..data.len() {
        if let Some(k) = data.target(i)?.latent_action {
            h[(k as usize).min(codes - 1)] += 1;
        }
    }
    Ok(h)
}

/// Masked mean |a - b| and masked mean (a - b)^2 over the valid (item, step, dim) entries.
struct Masked {
    valid: Tensor,
    n: f64,
}

impl Masked {
    fn new(batch: &Batch) -> anyhow::Result<Self> {
        let valid = batch.action_is_pad.affine(-1.0, 1.0)?.unsqueeze(2)?;
        let n = scalar(valid.sum_all()?)? * batch.actions.dim(2)? as f64;
        Ok(Self { valid, n })
    }
    fn l1(&self, a: &Tensor, b: &Tensor) -> anyhow::Result<f64> {
        Ok(scalar((a - b)?.abs()?.broadcast_mul(&self.valid)?.sum_all()?)? / self.n)
    }
    fn mse(&self, a: &Tensor, b: &Tensor) -> anyhow::Result<f64> {
        Ok(scalar((a - b)?.sqr()?.broadcast_mul(&self.valid)?.sum_all()?)? / self.n)
    }
}

/// Integrates `cond` from the source of its code with `zeta`.
fn chunk(p: &Policy, cond: &Condition, zeta: &Tensor, steps: usize) -> anyhow::Result<Tensor> {
    let eps = p.source_of(cond, zeta)?;
    Ok(flow::euler(&eps, steps, false, |x, tau| p.velocity(cond, x, tau))?.0)
}

/// The diagnostics of one checkpoint on `items` held-out frames of `dataset` (default: its own).
pub fn field_one(m: &Loaded, dataset: Option<&str>, items: usize, seed: u64) -> anyhow::Result<FieldReport> {
    let dev = Device::Cpu;
    let p = &m.policy;
    let val = open_data(m, dataset, Split::Val)?;
    let spec = val.spec().clone();
    let samples = subsample(val.as_ref(), items)?;
    anyhow::ensure!(samples.len() >= 2, "the held-out split has {} frames; the diagnostics need at least 2", samples.len());
    let b = samples.len();
    let batch = Batch::collate(&samples, &spec, &m.text_table, &dev)?;
    let mask = Masked::new(&batch)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let zeta = randn(&mut rng, &[b, spec.horizon, spec.action_dim], &dev)?;
    let cond = p.condition(&batch.obs, None, None)?;
    let eps = p.source_of(&cond, &zeta)?;
    let labels = batch.latent_action.as_ref().map(|l| l.to_vec1::<u32>()).transpose()?;
    let code = cond.code.as_ref().map(|c| c.to_vec1::<u32>()).transpose()?;

    let mut flow_loss = Vec::new();
    for (lo, hi) in TAU_BUCKETS {
        let tau: Vec<f32> = (0..b).map(|_| rng.random_range(lo..hi) as f32).collect();
        let tau = Tensor::from_vec(tau, b, &dev)?;
        let (x, u) = flow::interpolate(&batch.actions, &eps, &tau)?;
        flow_loss.push(((lo, hi), mask.mse(&p.velocity(&cond, &x, &tau)?, &u)?));
    }
    // The same items with the memory of the item half a batch away (another episode, mostly).
    let shift = Tensor::from_vec((0..b).map(|i| ((i + b / 2) % b) as u32).collect::<Vec<_>>(), b, &dev)?;
    let memory = cond.memory.index_select(&shift, 0)?;
    let kv = p.decoder.memory_kv(&memory)?;
    let shuffled = Condition { enc: cond.enc.clone(), logits: cond.logits.clone(), code: cond.code.clone(), memory, kv };
    let mut observation_sensitivity = Vec::new();
    for t in SENSITIVITY_TAUS {
        let tau = Tensor::full(t as f32, b, &dev)?;
        let (x, _) = flow::interpolate(&batch.actions, &eps, &tau)?;
        let (v, w) = (p.velocity(&cond, &x, &tau)?, p.velocity(&shuffled, &x, &tau)?);
        let ratio = ((&v - &w)?.sqr()?.sum((1, 2))?.sqrt()? / v.sqr()?.sum((1, 2))?.sqrt()?.affine(1.0, 1e-12)?)?;
        observation_sensitivity.push((t, scalar(ratio.mean_all()?)?));
    }
    let mut action_l1 = Vec::new();
    let mut last = None;
    for steps in EULER_STEPS {
        let a = chunk(p, &cond, &zeta, steps)?;
        action_l1.push((steps, mask.l1(&a, &batch.actions)?));
        last = Some(a);
    }
    let own = last.expect("EULER_STEPS is not empty");

    let (mut ce_accuracy_heldout, mut ce_accuracy_train, mut hit, mut miss, mut code_swap, mut prior_separation) =
        (None, None, None, None, None, None);
    if let (Some(code), Some(labels)) = (&code, &labels) {
        ce_accuracy_heldout = Some(code.iter().zip(labels).filter(|(c, l)| c == l).count() as f64 / b as f64);
        let train = open_data(m, dataset, Split::Train)?;
        let tsamples = subsample(train.as_ref(), items)?;
        let tbatch = Batch::collate(&tsamples, &spec, &m.text_table, &dev)?;
        let tcode = p.condition(&tbatch.obs, None, None)?.code.expect("a classifier gives codes").to_vec1::<u32>()?;
        let tlabels = tbatch.latent_action.as_ref().map(|l| l.to_vec1::<u32>()).transpose()?.unwrap_or_default();
        ce_accuracy_train = Some(tcode.iter().zip(&tlabels).filter(|(c, l)| c == l).count() as f64 / tsamples.len().max(1) as f64);
        let item_l1 = (&own - &batch.actions)?.abs()?.broadcast_mul(&mask.valid)?.sum((1, 2))?.to_vec1::<f32>()?;
        let item_n = mask.valid.sum((1, 2))?.to_vec1::<f32>()?;
        let mean_over = |pick: &dyn Fn(usize) -> bool| -> Option<f64> {
            let (e, n) = (0..b).filter(|&i| pick(i)).fold((0.0, 0.0), |(e, n), i| (e + item_l1[i] as f64, n + item_n[i] as f64));
            (n > 0.0).then(|| e / (n * spec.action_dim as f64))
        };
        hit = mean_over(&|i| code[i] == labels[i]);
        miss = mean_over(&|i| code[i] != labels[i]);
        let codes = m.meta.config.model.num_codes;
        let hist = label_histogram(train.as_ref(), codes)?;
        let seen: Vec<u32> = (0..codes as u32).filter(|&k| hist[k as usize] > 0).collect();
        if seen.len() >= 2 {
            let other: Vec<u32> = code
                .iter()
                .map(|&c| {
                    let rest: Vec<u32> = seen.iter().copied().filter(|&k| k != c).collect();
                    rest[rng.random_range(0..rest.len())]
                })
                .collect();
            let swapped = chunk(p, &p.recondition(&cond, &Tensor::new(other.as_slice(), &dev)?)?, &zeta, 10)?;
            let (l1_own, l1_swap) = (mask.l1(&own, &batch.actions)?, mask.l1(&swapped, &batch.actions)?);
            code_swap = Some(CodeSwap {
                action_l1_own: l1_own,
                action_l1_swapped: l1_swap,
                sensitivity: l1_swap / l1_own - 1.0,
                output_change: mask.l1(&swapped, &own)?,
            });
        }
        if let Some(pr) = &p.priors {
            let mu = pr.mu.weight.to_dtype(DType::F64)?.to_vec2::<f64>()?;
            let var = (pr.log_sigma_table()? * 2.0)?.exp()?.to_dtype(DType::F64)?.to_vec2::<f64>()?;
            let mut sep = Vec::new();
            for (i, &j) in seen.iter().enumerate() {
                for &k in &seen[i + 1..] {
                    let (j, k) = (j as usize, k as usize);
                    let d2: f64 = mu[j].iter().zip(&mu[k]).map(|(a, b)| (a - b).powi(2)).sum();
                    let tr = (var[j].iter().sum::<f64>() + var[k].iter().sum::<f64>()) / 2.0;
                    sep.push((d2 / tr).sqrt());
                }
            }
            sep.sort_by(f64::total_cmp);
            if !sep.is_empty() {
                let n = sep.len();
                prior_separation = Some(Separation { median: (sep[(n - 1) / 2] + sep[n / 2]) / 2.0, min: sep[0], pairs: n });
            }
        }
    }
    Ok(FieldReport {
        checkpoint: m.dir.clone(),
        method: m.meta.config.method.cli_name().into(),
        items: b,
        flow_loss,
        observation_sensitivity,
        action_l1,
        ce_accuracy_heldout,
        ce_accuracy_train,
        action_l1_code_hit: hit,
        action_l1_code_miss: miss,
        code_swap,
        prior_separation,
    })
}

/// [`field_one`] for each checkpoint, `field.json` and one figure `field.png` (the checkpoints overlaid).
pub fn field(ckpts: &[PathBuf], dataset: Option<&str>, out: &Path, items: usize, seed: u64) -> anyhow::Result<Vec<FieldReport>> {
    anyhow::ensure!(!ckpts.is_empty(), "give at least one --checkpoint");
    anyhow::ensure!(items >= 2, "--items must be >= 2");
    let mut reports = Vec::new();
    for c in ckpts {
        let m = Policy::load(c, &Device::Cpu)?;
        anyhow::ensure!(m.meta.config.method != Method::Act, "{}: ACT is not a flow policy", c.display());
        reports.push(field_one(&m, dataset, items, seed)?);
    }
    fs::create_dir_all(out)?;
    write_json(&out.join("field.json"), &reports)?;
    plot(&reports, &out.join("field.png"))?;
    Ok(reports)
}

fn label(r: &FieldReport) -> String {
    let run = r.checkpoint.components().rev().find(|c| c.as_os_str() != "checkpoint").map(|c| c.as_os_str().to_string_lossy().to_string());
    format!("{} ({})", r.method, run.unwrap_or_default())
}

/// Three panels: flow loss per tau bucket, observation sensitivity per tau, action L1 per step count.
fn plot(reports: &[FieldReport], file: &Path) -> anyhow::Result<()> {
    let root = canvas(file, (1500, 520))?;
    let areas = root.split_evenly((1, 3));
    type Series = Vec<Vec<(f64, f64)>>;
    let panels: [(&str, &str, Series); 3] = [
        (
            "held-out flow loss per tau bucket",
            "tau bucket (mid-point)",
            reports.iter().map(|r| r.flow_loss.iter().map(|((lo, hi), v)| ((lo + hi) / 2.0, *v)).collect()).collect(),
        ),
        ("observation sensitivity", "tau", reports.iter().map(|r| r.observation_sensitivity.clone()).collect()),
        ("held-out action L1", "Euler steps", reports.iter().map(|r| r.action_l1.iter().map(|(s, v)| (*s as f64, *v)).collect()).collect()),
    ];
    for (area, (title, x, series)) in areas.iter().zip(panels) {
        let pts = series.iter().flatten();
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(range(pts.clone().map(|p| p.0)), range(pts.map(|p| p.1).chain([0.0])))
            .map_err(plot_err)?;
        chart.configure_mesh().x_desc(x).draw().map_err(plot_err)?;
        for (i, (s, r)) in series.iter().zip(reports).enumerate() {
            let c = Palette99::pick(i).to_rgba();
            chart
                .draw_series(LineSeries::new(s.iter().copied(), c.stroke_width(2)).point_size(4))
                .map_err(plot_err)?
                .label(label(r))
                .legend(move |(x, y)| PathElement::new(vec![(x - 8, y), (x + 8, y)], c.stroke_width(2)));
        }
        chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).draw().map_err(plot_err)?;
    }
    root.present().map_err(plot_err)?;
    Ok(())
}
