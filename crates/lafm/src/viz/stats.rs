//! Numbers behind the analyses: PCA (App. A), exact t-SNE (Fig. 5), transport cost (Prop. 1).

use anyhow::ensure;
use nalgebra::{DMatrix, SymmetricEigen};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Principal components fitted on rows of equal length.
pub struct Pca {
    pub mean: Vec<f64>,
    /// Unit components, strongest first.
    pub components: Vec<Vec<f64>>,
    /// Variance fraction of every component (sums to 1), strongest first.
    pub explained_variance_ratio: Vec<f64>,
}

impl Pca {
    pub fn fit(rows: &[Vec<f64>]) -> anyhow::Result<Self> {
        ensure!(rows.len() >= 2, "PCA needs at least 2 rows, got {}", rows.len());
        let (n, d) = (rows.len(), rows[0].len());
        let mean: Vec<f64> = (0..d).map(|j| rows.iter().map(|r| r[j]).sum::<f64>() / n as f64).collect();
        let x = DMatrix::from_fn(n, d, |i, j| rows[i][j] - mean[j]);
        let cov = (x.transpose() * &x) / (n as f64 - 1.0);
        let eig = SymmetricEigen::new(cov);
        let mut order: Vec<usize> = (0..d).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        let total: f64 = eig.eigenvalues.iter().map(|v| v.max(0.0)).sum::<f64>().max(f64::MIN_POSITIVE);
        Ok(Self {
            mean,
            components: order.iter().map(|&c| eig.eigenvectors.column(c).iter().copied().collect()).collect(),
            explained_variance_ratio: order.iter().map(|&c| eig.eigenvalues[c].max(0.0) / total).collect(),
        })
    }

    /// Coordinates of `row` on the first two components.
    pub fn project2(&self, row: &[f64]) -> (f64, f64) {
        let dot = |c: &[f64]| row.iter().zip(&self.mean).zip(c).map(|((x, m), w)| (x - m) * w).sum::<f64>();
        (dot(&self.components[0]), dot(&self.components[1]))
    }
}

/// Exact t-SNE to 2-D with a seeded initial embedding (perplexity min(30, (n-1)/3)).
pub fn tsne(points: &[Vec<f64>], seed: u64) -> anyhow::Result<Vec<(f64, f64)>> {
    let n = points.len();
    ensure!(n >= 4, "t-SNE needs at least 4 points, got {n}");
    let perplexity = ((n - 1) as f64 / 3.0).min(30.0);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let normal = Normal::new(0.0, 1e-4).expect("valid normal");
    let init: Vec<f64> = (0..2 * n).map(|_| normal.sample(&mut rng)).collect();
    // bhtsne reduces in parallel; one thread makes the result a function of the seed alone.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let y = pool.install(|| {
        let mut t = bhtsne::tSNE::<f64, Vec<f64>, 2>::new(points);
        t.perplexity(perplexity).epochs(1000).initial_embedding(init);
        t.exact(|a, b| a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum());
        t.embedding()
    });
    Ok(y.chunks(2).map(|c| (c[0], c[1])).collect())
}

/// 2-D embedding of a few points: t-SNE from 4 points on (Fig. 5), else their first two principal components.
pub fn embed2(points: &[Vec<f64>], seed: u64) -> anyhow::Result<(Vec<(f64, f64)>, &'static str)> {
    if points.len() >= 4 {
        return Ok((tsne(points, seed)?, "t-SNE"));
    }
    let pca = Pca::fit(points)?;
    Ok((points.iter().map(|p| pca.project2(p)).collect(), "PCA"))
}

/// Expected transport cost E_eps ||A - eps||^2 over the `valid` entries, for eps ~ N(mu, diag sigma^2):
/// sum (A - mu)^2 + sum sigma^2 (closed form; N(0, I) is mu = 0, sigma = 1).
pub fn expected_transport(actions: &[f32], mu: &[f32], sigma2: &[f32], valid: &[bool]) -> f64 {
    actions.iter().zip(mu).zip(sigma2).zip(valid).filter(|(_, v)| **v).map(|(((a, m), s), _)| ((a - m) as f64).powi(2) + *s as f64).sum()
}
