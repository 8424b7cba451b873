//! `synthetic:modes`: K distinct, heteroscedastic action-chunk modes, each visible in the image.
//!
//! The image shows a bright quadrant k (the mode); the state holds the start position p and
//! distractors; the task text flips the gripper. Mode k moves from p along direction theta_k with
//! noise scale sigma_k (different per mode: heteroscedastic). The true k is the latent-action label,
//! standing in for LAM labels. Every sample is a pure function of (split, index).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::{Dataset, DatasetSpec, Sample, Split};

/// Number of modes.
pub const K: usize = 4;
const TRAIN_LEN: usize = 4096;
const VAL_LEN: usize = 512;
const STATE_DIM: usize = 6;
const ACTION_DIM: usize = 4;
/// Per-mode noise scale: the heteroscedasticity the priors should pick up.
const SIGMA: [f32; K] = [0.05, 0.1, 0.2, 0.3];
const LIFT: [f32; K] = [0.8, -0.8, 0.4, -0.4];
const GRIP: [f32; K] = [1.0, 1.0, -1.0, -1.0];
const REACH: f32 = 1.2;
const PAD_PROB: f64 = 0.15;

pub struct Modes {
    spec: DatasetSpec,
    split: Split,
}

impl Modes {
    pub fn new(split: Split, image_size: usize, horizon: usize) -> Self {
        let spec = DatasetSpec {
            cameras: vec!["observation.images.top".into()],
            image_size,
            state_dim: STATE_DIM,
            action_dim: ACTION_DIM,
            horizon,
            tasks: vec!["reach toward the highlighted corner".into(), "reach the lit corner and flip the gripper".into()],
            num_labels: Some(K),
            norm: None,
        };
        Self { spec, split }
    }
}

impl Dataset for Modes {
    fn spec(&self) -> &DatasetSpec {
        &self.spec
    }

    /// Every sample is one decision among the K modes (`label`: the mode); task 0, kind 0.
    fn decision_points(&self, column: &str) -> anyhow::Result<Vec<super::DecisionPoint>> {
        anyhow::ensure!(column == "label", "synthetic:modes: its strategy column is 'label' (the mode), not '{column}'");
        (0..self.len())
            .map(|i| Ok(super::DecisionPoint { index: i, task: 0, kind: 0, strategy: self.target(i)?.latent_action.unwrap_or(0) }))
            .collect()
    }

    fn len(&self) -> usize {
        match self.split {
            Split::Train => TRAIN_LEN,
            Split::Val => VAL_LEN,
        }
    }

    fn get(&self, index: usize) -> anyhow::Result<Sample> {
        anyhow::ensure!(index < self.len(), "synthetic:modes: index {index} out of range ({})", self.len());
        let base = match self.split {
            Split::Train => 0x5eed_0000_0000u64,
            Split::Val => 0xba1_0000_0000u64,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(base + index as u64);
        let (s, h) = (self.spec.image_size, self.spec.horizon);
        let k = rng.random_range(0..K);
        let task = rng.random_range(0..self.spec.tasks.len());
        let p = [rng.random_range(-0.5f32..0.5), rng.random_range(-0.5f32..0.5)];
        let mut gauss = || -> f32 { StandardNormal.sample(&mut rng) };

        let mut state = vec![p[0], p[1]];
        state.extend((2..STATE_DIM).map(|_| 0.5 * gauss()));

        // Image: dim background noise, the mode's quadrant lit in channel k % 3.
        let mut img: Vec<f32> = (0..3 * s * s).map(|_| 0.1 * gauss().abs().min(1.0)).collect();
        let (qy, qx) = (k / 2, k % 2);
        for y in qy * s / 2..(qy + 1) * s / 2 {
            for x in qx * s / 2..(qx + 1) * s / 2 {
                img[(k % 3) * s * s + y * s + x] = 1.0;
            }
        }

        let theta = std::f32::consts::FRAC_PI_4 + std::f32::consts::FRAC_PI_2 * k as f32;
        let grip = if task == 0 { GRIP[k] } else { -GRIP[k] };
        let drift: [f32; 3] = [gauss(), gauss(), gauss()];
        let mut actions = Vec::with_capacity(h * ACTION_DIM);
        for step in 0..h {
            let t = (step + 1) as f32 / h as f32;
            let jitter: [f32; 3] = [gauss(), gauss(), gauss()];
            let n = |i: usize| SIGMA[k] * (drift[i] * t + 0.3 * jitter[i]);
            actions.extend([p[0] + REACH * theta.cos() * t + n(0), p[1] + REACH * theta.sin() * t + n(1), LIFT[k] * t + n(2), grip]);
        }
        let mut action_is_pad = vec![false; h];
        if h > 1 && rng.random_bool(PAD_PROB) {
            let end = rng.random_range(1..h);
            let last = (end - 1) * ACTION_DIM;
            for (step, pad) in action_is_pad.iter_mut().enumerate().skip(end) {
                *pad = true;
                actions.copy_within(last..last + ACTION_DIM, step * ACTION_DIM);
            }
        }
        Ok(Sample { images: vec![img], state, task_index: task, actions, action_is_pad, latent_action: Some(k as u32) })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_and_modes_differ() {
        let d = Modes::new(Split::Train, 16, 10);
        let a = d.get(3).unwrap();
        let b = d.get(3).unwrap();
        assert_eq!(a.actions, b.actions);
        assert_eq!(a.images, b.images);
        // Mean final displacement per mode points in four different directions.
        let mut mean = [[0f32; 2]; K];
        let mut count = [0usize; K];
        for i in 0..400 {
            let s = d.get(i).unwrap();
            let k = s.latent_action.unwrap() as usize;
            let last = (d.spec().horizon - 1) * ACTION_DIM;
            mean[k][0] += s.actions[last] - s.state[0];
            mean[k][1] += s.actions[last + 1] - s.state[1];
            count[k] += 1;
        }
        for k in 0..K {
            let (x, y) = (mean[k][0] / count[k] as f32, mean[k][1] / count[k] as f32);
            assert!((x * x + y * y).sqrt() > 0.6, "mode {k} mean displacement too small: {x} {y}");
        }
        assert!(mean[0][0] * mean[2][0] < 0.0 || mean[0][1] * mean[2][1] < 0.0);
    }

    #[test]
    fn pads_repeat_the_last_valid_step() {
        let d = Modes::new(Split::Val, 16, 10);
        let s = (0..200).map(|i| d.get(i).unwrap()).find(|s| s.action_is_pad.iter().any(|&p| p)).unwrap();
        let end = s.action_is_pad.iter().position(|&p| p).unwrap();
        assert!(s.action_is_pad[end..].iter().all(|&p| p));
        for step in end..10 {
            assert_eq!(s.actions[step * 4..step * 4 + 4], s.actions[(end - 1) * 4..end * 4]);
        }
    }
}
