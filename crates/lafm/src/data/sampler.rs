//! The seeded data order: every epoch a fresh shuffle of all example indices, reproducible from
//! (seed, epoch), and the position in it that a checkpoint saves.

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Position in the shuffled data order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SamplerState {
    pub epoch: u64,
    pub cursor: usize,
}

/// Epoch-wise shuffled order of `0..len`.
pub struct Sampler {
    seed: u64,
    len: usize,
    pub state: SamplerState,
    order: Vec<usize>,
}

impl Sampler {
    pub fn new(seed: u64, len: usize, state: SamplerState) -> Self {
        let mut s = Self { seed, len, state, order: Vec::new() };
        s.shuffle();
        s
    }

    fn shuffle(&mut self) {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed ^ 0xda7a_0000u64.wrapping_add(self.state.epoch));
        self.order = (0..self.len).collect();
        self.order.shuffle(&mut rng);
    }

    pub fn next_batch(&mut self, n: usize) -> Vec<usize> {
        (0..n)
            .map(|_| {
                if self.state.cursor == self.len {
                    self.state.epoch += 1;
                    self.state.cursor = 0;
                    self.shuffle();
                }
                self.state.cursor += 1;
                self.order[self.state.cursor - 1]
            })
            .collect()
    }
}
