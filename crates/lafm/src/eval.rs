//! Offline evaluation on held-out data: action L1, transport cost E||A - eps||^2 (Prop. 1) of the
//! source actually sampled, the same under N(0, I) for reference, and CE accuracy; for ACT (which
//! has neither a source nor a code) action L1 only.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Context;
use candle_core::{DType, Device, Tensor};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::data::{self, Batch, DataConfig, Dataset, DatasetSpec, FeatureStats, Normalization, Split};
use crate::policy::act::LoadedAct;
use crate::policy::{Checkpoint, CodeInfer, Loaded, Method};

#[derive(Debug, Serialize)]
pub struct OfflineReport {
    pub method: Method,
    pub samples: usize,
    pub denoising_steps: usize,
    /// Mean |A_hat - A| over valid (unpadded) entries.
    pub action_l1: f64,
    /// Mean over items of sum_{valid h, a} (A - eps)^2, eps from the policy's own source.
    pub transport_cost: f64,
    /// The same with eps ~ N(0, I) (what plain FM transports from).
    pub transport_cost_gaussian: f64,
    pub ce_accuracy: Option<f64>,
    /// Action L1 over the items whose predicted code is (`hit`) or is not (`miss`) the LAM label.
    pub action_l1_code_hit: Option<f64>,
    pub action_l1_code_miss: Option<f64>,
    /// `--modes COLUMN`: the mode metrics at the decision points ([`modes`]).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub modes: Vec<ModeReport>,
}

/// ACT's offline report: the chunk at z = 0 against the held-out actions.
#[derive(Debug, Serialize)]
pub struct ActReport {
    pub method: Method,
    pub samples: usize,
    /// Mean |A_hat - A| over valid (unpadded) entries, in the checkpoint's normalised units.
    pub action_l1: f64,
}

/// What `eval-offline` reports for a checkpoint.
#[derive(Debug, Serialize)]
#[serde(untagged)]
pub enum Report {
    Flow(OfflineReport),
    Act(ActReport),
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            Report::Flow(r) => r.fmt(f),
            Report::Act(r) => {
                write!(
                    f,
                    "method            {}\nsamples           {}\naction_l1         {:.4}",
                    r.method.cli_name(),
                    r.samples,
                    r.action_l1
                )
            }
        }
    }
}

/// [`offline`] (flow policies) or [`offline_act`] (ACT, of lafm or LeRobot) on the validation
/// split of `dataset` (default: the one the checkpoint was trained on; a LeRobot checkpoint names
/// none), with the checkpoint's code choice at inference unless `code_infer` says otherwise; flow
/// policies also get the mode metrics with `modes_of = Some((column, samples))`.
pub fn offline_any(
    ckpt: &Path,
    dataset: Option<&str>,
    steps: usize,
    batch_size: usize,
    seed: u64,
    code_infer: Option<CodeInfer>,
    modes_of: Option<(&str, usize)>,
) -> anyhow::Result<Report> {
    anyhow::ensure!(batch_size > 0, "--batch-size must be >= 1");
    let a = match Checkpoint::load(ckpt, &Device::Cpu)? {
        Checkpoint::Flow(mut l) => {
            return Ok(Report::Flow(offline_policy_modes(&mut l, dataset, steps, batch_size, seed, code_infer, modes_of)?));
        }
        Checkpoint::Act(a) => a,
    };
    anyhow::ensure!(modes_of.is_none(), "--modes: ACT's chunk is deterministic (z = 0); the mode metrics are for flow policies");
    anyhow::ensure!(code_infer.is_none(), "--code-infer: ACT has no latent-action code (flow policies only)");
    let (name, data) = match &a.run {
        Some(run) => (dataset.unwrap_or(&run.dataset).to_string(), run.data.clone()),
        None => {
            let name = dataset.with_context(|| format!("{}: a LeRobot checkpoint names no dataset; pass --dataset", a.dir.display()))?;
            let norm = a.spec.norm.as_ref().map_or(DataConfig::default().norm, |n| n.mode);
            (name.to_string(), DataConfig { cameras: a.spec.cameras.clone(), norm, ..DataConfig::default() })
        }
    };
    let data = data::open(&name, Split::Val, a.spec.image_size, a.spec.horizon, &data)?;
    Ok(Report::Act(offline_act(&a, data.as_ref(), batch_size)?))
}

/// [`offline`] for a loaded flow policy, with the arguments of [`offline_any`].
pub fn offline_policy(
    mut loaded: Loaded,
    dataset: Option<&str>,
    steps: usize,
    batch_size: usize,
    seed: u64,
    code_infer: Option<CodeInfer>,
) -> anyhow::Result<OfflineReport> {
    offline_policy_modes(&mut loaded, dataset, steps, batch_size, seed, code_infer, None)
}

/// [`offline_policy`] plus, with `modes = Some((column, samples))`, the mode metrics ([`modes`]).
pub fn offline_policy_modes(
    loaded: &mut Loaded,
    dataset: Option<&str>,
    steps: usize,
    batch_size: usize,
    seed: u64,
    code_infer: Option<CodeInfer>,
    modes_of: Option<(&str, usize)>,
) -> anyhow::Result<OfflineReport> {
    anyhow::ensure!(batch_size > 0, "--batch-size must be >= 1");
    if let Some(c) = code_infer {
        loaded.policy.cfg.code_infer = c;
    }
    let cfg = &loaded.meta.config;
    let name = dataset.unwrap_or(&cfg.dataset);
    let open = |split| data::open(name, split, cfg.model.backbone.image_size, cfg.model.horizon, &cfg.data);
    let data = open(Split::Val)?;
    let mut report = offline(loaded, data.as_ref(), steps, batch_size, seed)?;
    if let Some((column, samples)) = modes_of {
        report.modes = modes(loaded, open(Split::Train)?.as_ref(), data.as_ref(), column, samples, steps, seed)?;
    }
    Ok(report)
}

/// `x` (rows of `dim` values) from the units of `from` to those of `to` (None: raw units).
fn renormalise(x: &Tensor, from: Option<&Normalization>, to: Option<&Normalization>, action: bool) -> anyhow::Result<Tensor> {
    if from == to {
        return Ok(x.clone());
    }
    fn stats(n: &Normalization, action: bool) -> &FeatureStats {
        if action { &n.action } else { &n.state }
    }
    let mut v = x.flatten_all()?.to_vec1::<f32>()?;
    if let Some(n) = from {
        stats(n, action).unnormalize(n.mode, &mut v);
    }
    if let Some(n) = to {
        stats(n, action).normalize(n.mode, &mut v);
    }
    Ok(Tensor::from_vec(v, x.dims(), x.device())?)
}

/// ACT's chunk (z = 0) on every item of `data`, in batches of `batch_size`. The dataset must have
/// the checkpoint's cameras, image size, dims and horizon (tasks and labels do not matter); its
/// state and actions are brought into the checkpoint's normalisation.
pub fn offline_act(m: &LoadedAct, data: &dyn Dataset, batch_size: usize) -> anyhow::Result<ActReport> {
    let (want, got) = (&m.spec, data.spec());
    let features = |s: &DatasetSpec| (s.cameras.clone(), s.image_size, s.state_dim, s.action_dim, s.horizon);
    anyhow::ensure!(
        features(want) == features(got),
        "the dataset's features (cameras, image size, state dim, action dim, horizon) {:?} differ from the checkpoint's {:?}",
        features(got),
        features(want)
    );
    let device = Device::Cpu;
    let text = Tensor::zeros((got.tasks.len().max(1), 1), DType::F32, &device)?;
    let (mut l1, mut valid_n, mut n) = (0f64, 0f64, 0usize);
    for start in (0..data.len()).step_by(batch_size) {
        let samples = (start..(start + batch_size).min(data.len())).map(|i| data.get(i)).collect::<anyhow::Result<Vec<_>>>()?;
        let mut batch = Batch::collate(&samples, got, &text, &device)?;
        batch.obs.state = renormalise(&batch.obs.state, got.norm.as_ref(), want.norm.as_ref(), false)?;
        let actions = renormalise(&batch.actions, got.norm.as_ref(), want.norm.as_ref(), true)?;
        let pred = m.act.sample(&batch.obs)?;
        let valid = batch.action_is_pad.affine(-1.0, 1.0)?.unsqueeze(2)?;
        l1 += (pred - actions)?.abs()?.broadcast_mul(&valid)?.sum_all()?.to_dtype(DType::F64)?.to_scalar::<f64>()?;
        valid_n += valid.sum_all()?.to_dtype(DType::F64)?.to_scalar::<f64>()? * got.action_dim as f64;
        n += samples.len();
    }
    Ok(ActReport { method: Method::Act, samples: n, action_l1: l1 / valid_n })
}

impl std::fmt::Display for OfflineReport {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        writeln!(f, "method            {}", self.method.cli_name())?;
        writeln!(f, "samples           {}", self.samples)?;
        writeln!(f, "action_l1         {:.4}", self.action_l1)?;
        write!(f, "transport_cost    {:.4} (N(0, I): {:.4})", self.transport_cost, self.transport_cost_gaussian)?;
        if let Some(a) = self.ce_accuracy {
            write!(f, "\nce_accuracy       {a:.4}")?;
        }
        if let (Some(h), Some(m)) = (self.action_l1_code_hit, self.action_l1_code_miss) {
            write!(f, "\naction_l1 when the code is right {h:.4}, wrong {m:.4}")?;
        }
        for r in &self.modes {
            let at = if r.kind == 0 { "episode start" } else { "second decision" };
            write!(
                f,
                "\nmodes at the {at} ({} points x {} samples): TV distance {:.3}, averaging {:.3} (held-out demos {:.3})",
                r.decision_points, r.samples_per_point, r.tv_distance, r.averaging, r.averaging_demos
            )?;
        }
        Ok(())
    }
}

/// Runs the sampler over the whole of `data` in batches of `batch_size`.
pub fn offline(m: &Loaded, data: &dyn Dataset, steps: usize, batch_size: usize, seed: u64) -> anyhow::Result<OfflineReport> {
    anyhow::ensure!(steps > 0, "--steps must be >= 1");
    anyhow::ensure!(data.spec() == &m.meta.spec, "the dataset's features differ from the ones this checkpoint was trained on");
    let device = Device::Cpu;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let spec = data.spec();
    let (mut l1, mut cost, mut cost_g, mut valid_n, mut hits, mut n) = (0f64, 0f64, 0f64, 0f64, 0usize, 0usize);
    // (L1 sum, valid entries) of the items whose code hit / missed the label.
    let mut by_code = [(0f64, 0f64); 2];
    let scalar = |t: Tensor| -> anyhow::Result<f64> { Ok(t.to_dtype(DType::F64)?.to_scalar::<f64>()?) };
    for start in (0..data.len()).step_by(batch_size) {
        let samples = (start..(start + batch_size).min(data.len())).map(|i| data.get(i)).collect::<anyhow::Result<Vec<_>>>()?;
        let batch = Batch::collate(&samples, spec, &m.text_table, &device)?;
        let b = samples.len();
        let noise = m.policy.draw_noise(&mut rng, b, &device)?;
        let zeta = &noise.zeta;
        let out = m.policy.sample(&batch.obs, &noise, steps, false)?;
        let valid = batch.action_is_pad.affine(-1.0, 1.0)?.unsqueeze(2)?;
        let masked = |t: Tensor| t.broadcast_mul(&valid)?.sum_all();
        let err = (&out.actions - &batch.actions)?.abs()?.broadcast_mul(&valid)?;
        l1 += scalar(err.sum_all()?)?;
        cost += scalar(masked((&batch.actions - &out.eps)?.sqr()?)?)?;
        cost_g += scalar(masked((&batch.actions - zeta)?.sqr()?)?)?;
        valid_n += scalar(valid.sum_all()?)? * spec.action_dim as f64;
        if let (Some(code), Some(labels)) = (&out.code, &batch.latent_action) {
            let item_err = err.sum((1, 2))?.to_vec1::<f32>()?;
            let item_n = valid.sum((1, 2))?.to_vec1::<f32>()?;
            for (i, (c, l)) in code.iter().zip(labels.to_vec1::<u32>()?).enumerate() {
                hits += usize::from(*c == l);
                let slot = &mut by_code[usize::from(*c != l)];
                slot.0 += item_err[i] as f64;
                slot.1 += item_n[i] as f64 * spec.action_dim as f64;
            }
        }
        n += b;
    }
    let has_cls = m.policy.classifier.is_some() && spec.num_labels.is_some();
    Ok(OfflineReport {
        method: m.meta.config.method,
        samples: n,
        denoising_steps: steps,
        action_l1: l1 / valid_n,
        transport_cost: cost / n as f64,
        transport_cost_gaussian: cost_g / n as f64,
        ce_accuracy: has_cls.then(|| hits as f64 / n as f64),
        action_l1_code_hit: (has_cls && by_code[0].1 > 0.0).then(|| by_code[0].0 / by_code[0].1),
        action_l1_code_miss: (has_cls && by_code[1].1 > 0.0).then(|| by_code[1].0 / by_code[1].1),
        modes: Vec::new(),
    })
}

/// Normalised mutual information 2 I(A; B) / (H(A) + H(B)) of two label sequences of equal length
/// (how much of the true motion class a LAM's codes carry, §2.3); 0 when either is constant.
pub fn nmi(a: &[usize], b: &[usize]) -> f64 {
    assert_eq!(a.len(), b.len(), "nmi: label sequences of different lengths");
    let n = a.len() as f64;
    let (ka, kb) = (a.iter().max().map_or(0, |m| m + 1), b.iter().max().map_or(0, |m| m + 1));
    let mut joint = vec![vec![0f64; kb]; ka];
    for (&x, &y) in a.iter().zip(b) {
        joint[x][y] += 1.0;
    }
    let pa: Vec<f64> = joint.iter().map(|r| r.iter().sum::<f64>() / n).collect();
    let pb: Vec<f64> = (0..kb).map(|j| joint.iter().map(|r| r[j]).sum::<f64>() / n).collect();
    let h = |p: &[f64]| -p.iter().filter(|&&v| v > 0.0).map(|v| v * v.ln()).sum::<f64>();
    let mut mi = 0.0;
    for (i, row) in joint.iter().enumerate() {
        for (j, &c) in row.iter().enumerate() {
            let p = c / n;
            if p > 0.0 {
                mi += p * (p / (pa[i] * pb[j])).ln();
            }
        }
    }
    let denom = h(&pa) + h(&pb);
    if denom > 0.0 { 2.0 * mi / denom } else { 0.0 }
}

/// Mode metrics at the decision points of one kind (issue 35): `samples` chunks per held-out
/// decision point, each assigned to the nearest per-strategy mean chunk of its task (from the
/// training split's decision points of that kind).
#[derive(Debug, Serialize)]
pub struct ModeReport {
    /// 0: the first frame of an episode; 1: where the strategy column first changes.
    pub kind: usize,
    pub decision_points: usize,
    pub samples_per_point: usize,
    /// Total-variation distance between the sampled strategies and the demonstrations' (per task,
    /// averaged over tasks weighted by their held-out decision points).
    pub tv_distance: f64,
    /// Fraction of samples farther from every strategy mean than that strategy's own demos are
    /// (their 95th-percentile distance): averaging between strategies, or neither.
    pub averaging: f64,
    /// The same fraction for the held-out demonstrations themselves (the reference: about 0.05).
    pub averaging_demos: f64,
}

/// Action chunks (H x A rows).
type Chunks = Vec<Vec<f32>>;

/// Per task: sampled strategy counts, the demonstrations' counts, held-out decision points.
type Tally = (BTreeMap<u32, f64>, BTreeMap<u32, f64>, usize);

/// Per (task, kind): each strategy's mean chunk, its 95th-percentile radius, its demo count.
struct Strategies {
    means: Vec<(u32, Vec<f32>, f64, usize)>,
}

impl Strategies {
    /// (nearest strategy, far from every strategy's demos) of `chunk`.
    fn assign(&self, chunk: &[f32]) -> (u32, bool) {
        let d = |m: &[f32]| chunk.iter().zip(m).map(|(a, b)| ((a - b) as f64).powi(2)).sum::<f64>().sqrt();
        let dists: Vec<f64> = self.means.iter().map(|(_, m, _, _)| d(m)).collect();
        let best = dists.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)).map_or(0, |(i, _)| i);
        let far = self.means.iter().zip(&dists).all(|((_, _, r, _), &x)| x > *r);
        (self.means[best].0, far)
    }
}

/// Builds the per-strategy means of `points` (indices into `data`) by (task, kind).
fn strategies(
    data: &dyn Dataset,
    points: &[data::DecisionPoint],
) -> anyhow::Result<std::collections::BTreeMap<(usize, usize), Strategies>> {
    let mut by: BTreeMap<(usize, usize), BTreeMap<u32, Chunks>> = BTreeMap::new();
    for p in points {
        by.entry((p.task, p.kind)).or_default().entry(p.strategy).or_default().push(data.target(p.index)?.actions);
    }
    Ok(by
        .into_iter()
        .map(|(key, per)| {
            let means = per
                .into_iter()
                .map(|(s, chunks)| {
                    let n = chunks.len();
                    let mut mean = vec![0f32; chunks[0].len()];
                    for c in &chunks {
                        mean.iter_mut().zip(c).for_each(|(m, x)| *m += x / n as f32);
                    }
                    let mut d: Vec<f64> =
                        chunks.iter().map(|c| c.iter().zip(&mean).map(|(a, b)| ((a - b) as f64).powi(2)).sum::<f64>().sqrt()).collect();
                    d.sort_by(f64::total_cmp);
                    let r = d[((d.len() as f64 * 0.95).ceil() as usize).clamp(1, d.len()) - 1];
                    (s, mean, r, n)
                })
                .collect();
            (key, Strategies { means })
        })
        .collect())
}

/// [`ModeReport`]s of a flow policy on `val` with the strategy means of `train`, at `steps` Euler steps.
pub fn modes(
    m: &Loaded,
    train: &dyn Dataset,
    val: &dyn Dataset,
    column: &str,
    samples: usize,
    steps: usize,
    seed: u64,
) -> anyhow::Result<Vec<ModeReport>> {
    anyhow::ensure!(samples >= 1 && steps >= 1, "--mode-samples and --steps must be >= 1");
    let refs = strategies(train, &train.decision_points(column)?)?;
    let points = val.decision_points(column)?;
    let spec = val.spec();
    let device = Device::Cpu;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    for kind in 0..2 {
        let mine: Vec<&data::DecisionPoint> = points.iter().filter(|p| p.kind == kind && refs.contains_key(&(p.task, kind))).collect();
        if mine.is_empty() {
            continue;
        }
        // Per task: sampled and demo strategy counts.
        let mut counts: BTreeMap<usize, Tally> = BTreeMap::new();
        let (mut far, mut far_demo, mut total) = (0usize, 0usize, 0usize);
        for p in &mine {
            let st = &refs[&(p.task, kind)];
            let sample = val.get(p.index)?;
            let batch = Batch::collate(&vec![sample; samples], spec, &m.text_table, &device)?;
            let noise = m.policy.draw_noise(&mut rng, samples, &device)?;
            let chunks = m.policy.sample(&batch.obs, &noise, steps, false)?.actions.flatten_all()?.to_vec1::<f32>()?;
            let entry = counts.entry(p.task).or_default();
            entry.2 += 1;
            for c in chunks.chunks(spec.horizon * spec.action_dim) {
                let (s, f) = st.assign(c);
                *entry.0.entry(s).or_default() += 1.0;
                far += usize::from(f);
                total += 1;
            }
            let (_, f) = st.assign(&val.target(p.index)?.actions);
            far_demo += usize::from(f);
            // The demonstrations' distribution at this task's decision points of this kind (training split).
            for (s, _, _, n) in &st.means {
                *entry.1.entry(*s).or_default() += *n as f64;
            }
        }
        let mut tv = 0.0;
        for (sampled, demos, n) in counts.values() {
            let (ts, td) = (sampled.values().sum::<f64>(), demos.values().sum::<f64>());
            let keys: std::collections::BTreeSet<u32> = sampled.keys().chain(demos.keys()).copied().collect();
            let d: f64 =
                keys.iter().map(|k| (sampled.get(k).unwrap_or(&0.0) / ts - demos.get(k).unwrap_or(&0.0) / td).abs()).sum::<f64>() / 2.0;
            tv += d * *n as f64 / mine.len() as f64;
        }
        out.push(ModeReport {
            kind,
            decision_points: mine.len(),
            samples_per_point: samples,
            tv_distance: tv,
            averaging: far as f64 / total as f64,
            averaging_demos: far_demo as f64 / mine.len() as f64,
        });
    }
    anyhow::ensure!(!out.is_empty(), "no held-out decision point by '{column}' has a task with training decision points");
    Ok(out)
}
