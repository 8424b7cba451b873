//! `lafm analyze`: the numbers behind the plots, and every command on real synthetic:modes runs.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use lafm::policy::Config;
use lafm::policy::train;
use lafm::train::RunOptions;
use lafm::viz::{self, stats};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

#[test]
fn pca_recovers_known_variances() {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let n = Normal::new(0.0, 1.0).unwrap();
    // Independent axes with variances 9, 4, 1, rotated by 45 degrees in the first two.
    let rows: Vec<Vec<f64>> = (0..20000)
        .map(|_| {
            let (a, b, c): (f64, f64, f64) = (3.0 * n.sample(&mut rng), 2.0 * n.sample(&mut rng), n.sample(&mut rng));
            let s = std::f64::consts::FRAC_1_SQRT_2;
            vec![s * (a - b), s * (a + b), c]
        })
        .collect();
    let p = stats::Pca::fit(&rows).unwrap();
    let r = &p.explained_variance_ratio;
    assert!((r.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    for (got, want) in r.iter().zip([9.0 / 14.0, 4.0 / 14.0, 1.0 / 14.0]) {
        assert!((got - want).abs() < 0.01, "{r:?}");
    }
    // The first component is the 45-degree direction.
    let c = &p.components[0];
    assert!((c[0].abs() - c[1].abs()).abs() < 0.02 && c[2].abs() < 0.02, "{c:?}");
}

#[test]
fn tsne_keeps_clusters_together() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let n = Normal::new(0.0, 0.3).unwrap();
    let centres: Vec<Vec<f64>> = (0..3).map(|c| (0..10).map(|d| if d % 3 == c { 4.0 } else { 0.0 }).collect()).collect();
    let (mut pts, mut labels) = (Vec::new(), Vec::new());
    for (c, centre) in centres.iter().enumerate() {
        for _ in 0..30 {
            pts.push(centre.iter().map(|x| x + n.sample(&mut rng)).collect::<Vec<f64>>());
            labels.push(c);
        }
    }
    let y = stats::tsne(&pts, 0).unwrap();
    assert_eq!(y, stats::tsne(&pts, 0).unwrap(), "seeded t-SNE is deterministic");
    // Fraction of each point's 5 nearest embedded neighbours from its own cluster.
    let mut same = 0;
    for i in 0..y.len() {
        let mut idx: Vec<usize> = (0..y.len()).filter(|&j| j != i).collect();
        let d = |j: usize| (y[i].0 - y[j].0).powi(2) + (y[i].1 - y[j].1).powi(2);
        idx.sort_by(|&a, &b| d(a).total_cmp(&d(b)));
        same += idx[..5].iter().filter(|&&j| labels[j] == labels[i]).count();
    }
    let purity = same as f64 / (5 * y.len()) as f64;
    assert!(purity > 0.95, "neighbour purity {purity}");
    assert!(stats::tsne(&pts[..3], 0).is_err(), "too few points is an error, not a panic");
}

#[test]
fn fewer_than_four_prior_means_are_embedded_by_pca() {
    // Three codes (a strategy label's C = 3): t-SNE is undefined, the principal components keep the distances.
    let pts = vec![vec![0.0, 0.0, 0.0], vec![3.0, 0.0, 0.0], vec![0.0, 4.0, 0.0]];
    let (y, projection) = stats::embed2(&pts, 0).unwrap();
    assert_eq!(projection, "PCA");
    let d = |a: (f64, f64), b: (f64, f64)| ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt();
    for (i, j, want) in [(0, 1, 3.0), (0, 2, 4.0), (1, 2, 5.0)] {
        assert!((d(y[i], y[j]) - want).abs() < 1e-9, "{i}-{j}: {} vs {want}", d(y[i], y[j]));
    }
    let four: Vec<Vec<f64>> = (0..4).map(|k| vec![k as f64, 0.0, 1.0]).collect();
    assert_eq!(stats::embed2(&four, 0).unwrap().1, "t-SNE");
    assert!(stats::embed2(&pts[..1], 0).is_err(), "one code is an error, not a panic");
}

#[test]
fn expected_transport_matches_monte_carlo() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let n = Normal::new(0.0, 1.0).unwrap();
    let a = [0.5f32, -1.0, 2.0, 0.0];
    let mu = [0.3f32, -0.5, 1.0, 0.2];
    let sigma = [0.5f32, 0.2, 1.5, 1.0];
    let s2: Vec<f32> = sigma.iter().map(|s| s * s).collect();
    let valid = [true, true, true, false];
    let exact = stats::expected_transport(&a, &mu, &s2, &valid);
    let direct: f64 = (0..3).map(|d| ((a[d] - mu[d]) as f64).powi(2) + (s2[d] as f64)).sum();
    assert!((exact - direct).abs() < 1e-9);
    let m = 200_000;
    let mc: f64 = (0..m)
        .map(|_| (0..3).map(|d| (a[d] as f64 - (mu[d] as f64 + sigma[d] as f64 * n.sample(&mut rng))).powi(2)).sum::<f64>())
        .sum::<f64>()
        / m as f64;
    assert!((mc - exact).abs() / exact < 0.01, "monte carlo {mc} vs closed form {exact}");
}

fn train_small(out: &Path, method: &str, extra: &[&str]) {
    let mut o: Vec<String> = [
        &format!("method=\"{method}\"")[..],
        "model.prior_fit=\"learned\"", // the paper's priors; `extra` may fit them instead
        "model.d_model=32",
        "model.ff_dim=64",
        "model.enc_layers=1",
        "model.dec_layers=1",
        "model.backbone.channels=[8,16]",
        "model.backbone.image_size=16",
        "train.batch_size=16",
        "train.steps=30",
        "train.warmup_steps=5",
        "train.log_every=5",
        "train.lr=3e-3",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    o.extend(extra.iter().map(|s| s.to_string()));
    let cfg = Config::resolve("tiny", None, &o).unwrap();
    let never = AtomicBool::new(false);
    train::run(&cfg, &RunOptions { out: out.to_path_buf(), resume: false, show_progress: false, interrupt: &never }).unwrap();
}

fn png_ok(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{} is a PNG", path.display());
    assert!(bytes.len() > 10_000, "{} is suspiciously small", path.display());
}

#[test]
fn every_analysis_runs_on_synthetic_checkpoints() {
    let tmp = tempfile::tempdir().unwrap();
    let (lafm, fm, out) = (tmp.path().join("lafm"), tmp.path().join("fm"), tmp.path().join("out"));
    train_small(&lafm, "lafm", &[]);
    train_small(&fm, "fm", &[]);

    let rows = viz::priors(&lafm, None, &out, 0).unwrap();
    assert_eq!(rows.len(), 8);
    assert_eq!(rows.iter().map(|r| r.usage).sum::<usize>(), 4096, "every training frame is counted once");
    assert!(rows[4..].iter().all(|r| r.usage == 0), "synthetic:modes labels only codes 0..4");
    assert!(rows.iter().all(|r| r.trace_sigma.is_finite() && r.trace_sigma > 0.0 && r.embedding.0.is_finite() && r.projection == "t-SNE"));
    png_ok(&out.join("priors.png"));
    let e = viz::priors(&fm, None, &out, 0).unwrap_err();
    assert!(format!("{e:#}").contains("no learned priors"), "{e:#}");

    let flow = viz::flow(&[lafm.clone(), fm.clone()], None, &out, 64, 10, 2.0, 0).unwrap();
    assert_eq!(flow.panels.len(), 2);
    let ev = &flow.explained_variance_ratio;
    assert!((ev.iter().sum::<f64>() - 1.0).abs() < 1e-9 && ev.windows(2).all(|w| w[0] >= w[1]));
    png_ok(&out.join("flow.png"));

    // 8 curves every run has, 3 of the priors' width and the code-usage panel (lafm).
    assert_eq!(viz::curves(&[lafm.clone(), fm.clone()], &out).unwrap(), 12);
    png_ok(&out.join("curves.png"));
    assert!(std::fs::read_to_string(out.join("curves.csv")).unwrap().lines().count() == 1 + 2 * 6);
    assert_eq!(viz::curves(std::slice::from_ref(&fm), &out).unwrap(), 5, "fm has no ce, kl or ce_accuracy");

    // FM transports from N(0, I): the source it actually samples costs what N(0, I) costs.
    let t_fm = viz::transport(&fm, None, &out, 0).unwrap();
    let all_fm = t_fm.iter().find(|r| r.code.is_none()).unwrap();
    assert!(
        (all_fm.learned_prior_sampled - all_fm.standard_normal).abs() / all_fm.standard_normal < 0.05,
        "FM's sampled source costs {} vs N(0, I)'s {}",
        all_fm.learned_prior_sampled,
        all_fm.standard_normal
    );
    let t = viz::transport(&lafm, None, &out, 0).unwrap();
    png_ok(&out.join("transport.png"));
    let all = t.iter().find(|r| r.code.is_none()).unwrap();
    assert_eq!(all.items, 512);
    assert_eq!(t.iter().filter(|r| r.code.is_some()).map(|r| r.items).sum::<usize>(), 512);
    // One Monte-Carlo draw per item over 512 items agrees with the closed form to a few percent.
    assert!(
        (all.learned_prior_sampled - all.learned_prior).abs() / all.learned_prior < 0.05,
        "{} vs {}",
        all.learned_prior_sampled,
        all.learned_prior
    );
}

/// The collapse metrics, `prior_fit = moments` and `analyze field` on real runs: the fitted priors
/// are the per-code moments of the training actions (ratio 1, untouched by training), the field
/// diagnostics are finite, and only the code-driven methods report a code swap.
#[test]
fn moments_priors_and_field_diagnostics() {
    use lafm::data::{self, DataConfig, Split};
    let tmp = tempfile::tempdir().unwrap();
    let (moments, fm, out) = (tmp.path().join("moments"), tmp.path().join("fm"), tmp.path().join("out"));
    train_small(&moments, "lafm", &["model.prior_fit=\"moments\""]);
    train_small(&fm, "fm", &[]);
    let m = lafm::policy::Policy::load(&moments, &candle_core::Device::Cpu).unwrap();
    let p = m.policy.priors.as_ref().unwrap();
    let ds = data::open("synthetic:modes", Split::Train, 16, 10, &DataConfig::default()).unwrap();
    let want = lafm::policy::priors::code_moments(ds.as_ref(), 8, p.shape, "test").unwrap();
    let (mu, ls) = (p.mu.weight.to_vec2::<f32>().unwrap(), p.log_sigma_table().unwrap().to_vec2::<f32>().unwrap());
    for k in 0..8 {
        for d in 0..want.dim {
            let i = k * want.dim + d;
            let (wmu, wsd) = if want.seen(k) { (want.mean[i], want.std[i].max(lafm::policy::priors::MOMENTS_MIN_STD)) } else { (0.0, 1.0) };
            assert!(
                (mu[k][d] - wmu).abs() < 1e-6 && (ls[k][d].exp() - wsd).abs() < 1e-5,
                "code {k} dim {d}: {} {} vs {wmu} {wsd}",
                mu[k][d],
                ls[k][d].exp()
            );
        }
    }
    let last: serde_json::Value =
        serde_json::from_str(std::fs::read_to_string(moments.join("metrics.jsonl")).unwrap().lines().last().unwrap()).unwrap();
    let median = last["sigma_ratio_median"].as_f64().unwrap();
    assert!((0.99..1.5).contains(&median), "sigma / action std of fitted priors: {median}");
    let usage: f64 = last["code_usage"].as_array().unwrap().iter().map(|u| u.as_f64().unwrap()).sum();
    assert!((usage - 1.0).abs() < 1e-9, "code usage sums to 1: {usage}");
    assert!(last.get("kl").is_none_or(|k| k.is_null()), "no KL term for fitted priors: {last}");

    let reports = viz::field::field(&[moments.clone(), fm.clone()], None, &out, 64, 0).unwrap();
    png_ok(&out.join("field.png"));
    for r in &reports {
        assert_eq!((r.items, r.flow_loss.len(), r.observation_sensitivity.len(), r.action_l1.len()), (64, 4, 4, 4));
        assert!(r.flow_loss.iter().all(|(_, v)| v.is_finite() && *v > 0.0));
        assert!(r.observation_sensitivity.iter().all(|(_, v)| v.is_finite() && *v >= 0.0));
    }
    let (l, f) = (&reports[0], &reports[1]);
    assert_eq!((l.method.as_str(), f.method.as_str()), ("lafm", "fm"));
    assert!(f.code_swap.is_none() && f.prior_separation.is_none() && f.ce_accuracy_heldout.is_none());
    let swap = l.code_swap.as_ref().unwrap();
    assert!(swap.output_change > 0.0, "another code's prior changes the chunk");
    assert!(l.prior_separation.as_ref().unwrap().pairs == 6, "4 labelled codes: 6 pairs");
    let e = viz::field::field(&[tmp.path().join("none")], None, &out, 64, 0).unwrap_err();
    assert!(format!("{e:#}").contains("none"), "{e:#}");
}
