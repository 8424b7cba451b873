//! `lafm lam inspect`: o_t / predicted o_{t+T} / true o_{t+T} grids, one frame decoded with several
//! codes side by side ("what does each code do", paper Fig. 1 left), and the codebook usage histogram.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::Context;
use candle_core::Device;
use plotters::prelude::*;
use serde::Serialize;

use super::model::unpatchify;
use super::train::{Pair, load_batch, pairs};
use super::{Loaded, open_frames};
use crate::viz::plot_err;

const LABEL_H: u32 = 20;
const GAP: u32 = 4;

/// Draws `rows` of CHW images (side `size`, scaled by `scale`) under column titles.
pub fn image_grid(rows: &[Vec<Vec<f32>>], titles: &[String], size: usize, scale: u32, path: &Path) -> anyhow::Result<()> {
    let cols = rows.iter().map(|r| r.len()).max().unwrap_or(0).max(titles.len()) as u32;
    let cell = size as u32 * scale;
    let (w, h) = (cols * (cell + GAP) + GAP, LABEL_H + rows.len() as u32 * (cell + GAP) + GAP);
    let root = crate::viz::canvas(path, (w, h))?;
    for (c, t) in titles.iter().enumerate() {
        let x = (GAP + c as u32 * (cell + GAP)) as i32;
        root.draw(&Text::new(t.clone(), (x, 3), ("sans-serif", 13).into_font())).map_err(plot_err)?;
    }
    for (r, row) in rows.iter().enumerate() {
        for (c, img) in row.iter().enumerate() {
            let (x0, y0) = (GAP + c as u32 * (cell + GAP), LABEL_H + r as u32 * (cell + GAP));
            for y in 0..cell {
                for x in 0..cell {
                    let (sy, sx) = ((y / scale) as usize, (x / scale) as usize);
                    let px = |ch: usize| (img[(ch * size + sy) * size + sx].clamp(0.0, 1.0) * 255.0).round() as u8;
                    root.draw_pixel(((x0 + x) as i32, (y0 + y) as i32), &RGBColor(px(0), px(1), px(2))).map_err(plot_err)?;
                }
            }
        }
    }
    root.present().map_err(plot_err)?;
    Ok(())
}

/// Bar chart of `counts` per code.
pub fn histogram(counts: &[usize], title: &str, path: &Path) -> anyhow::Result<()> {
    let root = crate::viz::canvas(path, (900, 420))?;
    let top = counts.iter().copied().max().unwrap_or(0).max(1);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(0usize..counts.len(), 0usize..top + top / 10 + 1)
        .map_err(plot_err)?;
    chart.configure_mesh().x_desc("code").y_desc("count").disable_x_mesh().draw().map_err(plot_err)?;
    chart
        .draw_series(counts.iter().enumerate().map(|(k, &n)| Rectangle::new([(k, 0), (k + 1, n)], BLUE.mix(0.7).filled())))
        .map_err(plot_err)?;
    root.present().map_err(plot_err)?;
    Ok(())
}

#[derive(Serialize)]
pub struct InspectReport {
    pub checkpoint: String,
    pub dataset: String,
    pub camera: String,
    /// Pairs the usage histogram was computed on.
    pub pairs: usize,
    pub usage: Vec<usize>,
    pub codebook_usage: f64,
    pub perplexity: f64,
    /// The codes shown in `codes.png`, most used first.
    pub shown_codes: Vec<u32>,
    pub mse: f32,
    pub copy_mse: f32,
    pub files: Vec<PathBuf>,
}

/// Writes `predictions.png`, `codes.png`, `usage.png` and `inspect.json` into `out`.
pub fn run(
    ckpt: &Path,
    dataset: &str,
    camera: Option<&str>,
    out: &Path,
    examples: usize,
    max_pairs: usize,
) -> anyhow::Result<InspectReport> {
    let m: Loaded = super::load(ckpt, &Device::Cpu)?;
    let cfg = &m.meta.config;
    let camera = camera.map(str::to_string).unwrap_or_else(|| m.meta.sources[0].camera.clone());
    let src = open_frames(dataset, &camera)?;
    let offset = cfg.pairs.offset(src.fps());
    let all: Vec<Pair> = pairs(dataset, src.as_ref(), offset, 0)?;
    // Evenly spaced, unclamped where possible: full-T motion.
    let full: Vec<Pair> = all.iter().copied().filter(|p| p.to == p.from + offset).collect();
    let pool = if full.is_empty() { &all } else { &full };
    let pick = |n: usize| -> Vec<Pair> {
        let n = n.min(pool.len()).max(1);
        (0..n).map(|i| pool[i * pool.len() / n]).collect()
    };
    let (size, patch) = (cfg.model.image_size, cfg.model.patch_size);
    let sources = [src.as_ref()];
    fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;

    // Usage and MSE over up to max_pairs pairs.
    let eval = pick(max_pairs);
    let mut usage = vec![0usize; cfg.model.num_codes];
    let (mut se, mut copy_se) = (0f64, 0f64);
    for chunk in eval.chunks(64) {
        let (x0, x1, copy) = load_batch(&sources, chunk, size, patch, &Device::Cpu)?;
        let codes = m.lam.codes(&x0, &x1)?;
        let z = m.lam.vq.codebook.index_select(&candle_core::Tensor::new(codes.as_slice(), &Device::Cpu)?, 0)?;
        let pred = m.lam.decode(&x0, &z, &mut crate::nn::Ctx::eval())?;
        se += (pred - &x1)?.sqr()?.mean_all()?.to_scalar::<f32>()? as f64 * chunk.len() as f64;
        copy_se += copy as f64 * chunk.len() as f64;
        for k in codes {
            usage[k as usize] += 1;
        }
    }
    let (codebook_usage, perplexity) = super::nsvq::usage_stats(&usage);
    let usage_png = out.join("usage.png");
    histogram(&usage, &format!("codebook usage on {dataset} ({} pairs)", eval.len()), &usage_png)?;

    // o_t | predicted | true.
    let shown = pick(examples);
    let (x0, x1, _) = load_batch(&sources, &shown, size, patch, &Device::Cpu)?;
    let codes = m.lam.codes(&x0, &x1)?;
    let z = m.lam.vq.codebook.index_select(&candle_core::Tensor::new(codes.as_slice(), &Device::Cpu)?, 0)?;
    let pred = m.lam.decode(&x0, &z, &mut crate::nn::Ctx::eval())?.to_vec3::<f32>()?;
    let (v0, v1) = (x0.to_vec3::<f32>()?, x1.to_vec3::<f32>()?);
    let img = |p: &Vec<Vec<f32>>| unpatchify(&p.concat(), size, patch);
    let rows: Vec<Vec<Vec<f32>>> = (0..shown.len()).map(|i| vec![img(&v0[i]), img(&pred[i]), img(&v1[i])]).collect();
    let scale = (128 / size as u32).max(1);
    let pred_png = out.join("predictions.png");
    let titles = ["o_t", "predicted", "true o_t+T"].map(String::from);
    image_grid(&rows, &titles, size, scale, &pred_png)?;

    // One frame per row decoded with each of the most used codes.
    let mut order: Vec<u32> = (0..cfg.model.num_codes as u32).collect();
    order.sort_by_key(|&k| (std::cmp::Reverse(usage[k as usize]), k));
    let shown_codes: Vec<u32> = order.into_iter().take(8.min(cfg.model.num_codes)).collect();
    let frames = pick(4);
    let (f0, _, _) = load_batch(&sources, &frames, size, patch, &Device::Cpu)?;
    let f0v = f0.to_vec3::<f32>()?;
    let mut rows: Vec<Vec<Vec<f32>>> = f0v.iter().map(|p| vec![img(p)]).collect();
    for &k in &shown_codes {
        let dec = m.lam.decode_code(&f0, k)?.to_vec3::<f32>()?;
        for (row, d) in rows.iter_mut().zip(&dec) {
            row.push(img(d));
        }
    }
    let mut titles = vec!["o_t".to_string()];
    titles.extend(shown_codes.iter().map(|k| format!("code {k}")));
    let codes_png = out.join("codes.png");
    image_grid(&rows, &titles, size, scale, &codes_png)?;

    let report = InspectReport {
        checkpoint: m.dir.display().to_string(),
        dataset: dataset.into(),
        camera,
        pairs: eval.len(),
        usage,
        codebook_usage,
        perplexity,
        shown_codes,
        mse: (se / eval.len() as f64) as f32,
        copy_mse: (copy_se / eval.len() as f64) as f32,
        files: vec![pred_png, codes_png, usage_png],
    };
    let path = out.join("inspect.json");
    fs::write(&path, serde_json::to_string_pretty(&report)?).with_context(|| format!("writing {}", path.display()))?;
    Ok(report)
}
