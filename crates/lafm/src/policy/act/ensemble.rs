//! Temporal ensembling (ACT paper, Alg. 2), as LeRobot's `ACTTemporalEnsembler`: every step the
//! policy predicts a chunk; the action executed at step t is the average of all predictions made
//! for t, weighted w_i = exp(−coeff · i) with i = 0 the oldest. Computed online per future step.

use candle_core::{Result, Tensor, bail};

/// Online ensemble state for one episode (hold one per connection; [`TemporalEnsembler::reset`]
/// at each new episode).
pub struct TemporalEnsembler {
    chunk_size: usize,
    weights: Vec<f32>,
    cumsum: Vec<f32>,
    /// [B, n, A] running averages of the next n steps, row-major, and how many predictions each holds.
    avg: Vec<f32>,
    counts: Vec<usize>,
    shape: Option<(usize, usize)>,
}

impl TemporalEnsembler {
    pub fn new(coeff: f64, chunk_size: usize) -> Self {
        let weights: Vec<f32> = (0..chunk_size).map(|i| (-(coeff as f32) * i as f32).exp()).collect();
        let cumsum = weights
            .iter()
            .scan(0f32, |s, &w| {
                *s += w;
                Some(*s)
            })
            .collect();
        Self { chunk_size, weights, cumsum, avg: Vec::new(), counts: Vec::new(), shape: None }
    }

    /// Forgets the episode's predictions.
    pub fn reset(&mut self) {
        self.avg.clear();
        self.counts.clear();
        self.shape = None;
    }

    /// Adds the chunk predicted now ([B, H, A]) and returns the action to execute ([B, A]).
    pub fn update(&mut self, actions: &Tensor) -> Result<Tensor> {
        let (b, h, a) = actions.dims3()?;
        if h != self.chunk_size {
            bail!("temporal ensembling: chunk of {h} steps, expected {}", self.chunk_size);
        }
        if let Some(shape) = self.shape
            && shape != (b, a)
        {
            bail!(
                "temporal ensembling: chunk of batch {b} and action dim {a} after {shape:?} in the same episode (reset between episodes)"
            );
        }
        let new = actions.to_dtype(candle_core::DType::F32)?.flatten_all()?.to_vec1::<f32>()?;
        let n = self.counts.len();
        let mut avg = Vec::with_capacity(b * h * a);
        if self.shape.is_none() {
            avg = new;
            self.counts = vec![1; h];
        } else {
            // Entries 0..n (n = H - 1) get the new prediction for their step; the last step starts fresh.
            for bi in 0..b {
                for (p, &c) in self.counts.iter().enumerate() {
                    for j in 0..a {
                        let mut v = self.avg[(bi * n + p) * a + j] * self.cumsum[c - 1];
                        v += new[(bi * h + p) * a + j] * self.weights[c];
                        avg.push(v / self.cumsum[c]);
                    }
                }
                avg.extend_from_slice(&new[(bi * h + h - 1) * a..(bi * h + h) * a]);
            }
            self.counts = self.counts.iter().map(|&c| (c + 1).min(self.chunk_size)).chain([1]).collect();
        }
        self.shape = Some((b, a));
        // Consume the first step.
        let m = self.counts.len();
        let mut out = Vec::with_capacity(b * a);
        self.avg = Vec::with_capacity(b * (m - 1) * a);
        for bi in 0..b {
            out.extend_from_slice(&avg[bi * m * a..(bi * m + 1) * a]);
            self.avg.extend_from_slice(&avg[(bi * m + 1) * a..(bi + 1) * m * a]);
        }
        self.counts.remove(0);
        Tensor::from_vec(out, (b, a), actions.device())?.to_dtype(actions.dtype())
    }
}
