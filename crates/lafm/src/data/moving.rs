//! `synthetic:moving`: procedural video for the LAM (paper §2.3): per episode one coloured square
//! moves with one of [`CLASSES`] motions (direction and speed) past a static grey distractor square. The true motion
//! class of every frame is known, so tests can measure what the LAM's codes carry. Every frame is a
//! pure function of (seed, index), rendered at any size.

use std::collections::BTreeMap;
use std::ops::Range;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::FrameSource;
use super::lerobot::NewEpisode;
use super::lerobot::frames::Rgb;

/// Camera key of the single view.
pub const CAMERA: &str = "observation.images.top";
/// Number of motion classes.
pub const CLASSES: usize = 6;
/// Velocity (x right, y down) of each class in image widths per second: right, left, down, up,
/// fast right, still.
pub const VELOCITY: [[f32; 2]; CLASSES] = [[0.2, 0.0], [-0.2, 0.0], [0.0, 0.2], [0.0, -0.2], [0.4, 0.0], [0.0, 0.0]];
/// Instruction of each class in [`Moving::demonstrations`].
pub const CLASS_TASK: [&str; CLASSES] = [
    "move the square right",
    "move the square left",
    "move the square down",
    "move the square up",
    "move the square right fast",
    "keep the square still",
];
/// Half side of the squares, in image widths.
const HALF: f32 = 0.1;

/// The video: `episodes` episodes of `frames_per_episode` frames at `fps`.
pub struct Moving {
    pub seed: u64,
    pub episodes: usize,
    pub frames_per_episode: usize,
    pub fps: f64,
}

/// What one episode shows.
struct Episode {
    class: usize,
    start: [f32; 2],
    color: [f32; 3],
    distractor: [f32; 2],
    distractor_color: [f32; 3],
    background: f32,
}

impl Moving {
    /// `synthetic:moving`: 240 episodes of 2 s at 4 fps (pairs T = 4 frames apart).
    pub fn standard() -> Self {
        Self { seed: 0, episodes: 240, frames_per_episode: 8, fps: 4.0 }
    }

    pub fn len(&self) -> usize {
        self.episodes * self.frames_per_episode
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn episode(&self, e: usize) -> Episode {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ e as u64);
        let class = rng.random_range(0..CLASSES);
        let duration = (self.frames_per_episode.saturating_sub(1)) as f32 / self.fps as f32;
        let mut start = [0.0; 2];
        for (axis, s) in start.iter_mut().enumerate() {
            let travel = VELOCITY[class][axis] * duration;
            let (lo, hi) = (HALF + (-travel).max(0.0), 1.0 - HALF - travel.max(0.0));
            *s = if hi > lo { rng.random_range(lo..hi) } else { 0.5 };
        }
        let color = [0, 1, 2].map(|_| rng.random_range(0.4f32..1.0));
        let grey = rng.random_range(0.25f32..0.4);
        let distractor_color = [grey; 3];
        let distractor = [rng.random_range(HALF..1.0 - HALF), rng.random_range(HALF..1.0 - HALF)];
        Episode { class, start, color, distractor, distractor_color, background: rng.random_range(0.0f32..0.2) }
    }

    fn locate(&self, index: usize) -> anyhow::Result<(usize, usize)> {
        anyhow::ensure!(index < self.len(), "synthetic:moving: frame {index} out of range (0..{})", self.len());
        Ok((index / self.frames_per_episode, index % self.frames_per_episode))
    }

    /// The true motion class (index into [`VELOCITY`]) of the episode holding frame `index`.
    pub fn motion_class(&self, index: usize) -> anyhow::Result<usize> {
        Ok(self.episode(self.locate(index)?.0).class)
    }
}

impl FrameSource for Moving {
    fn fps(&self) -> f64 {
        self.fps
    }

    fn episodes(&self) -> Vec<Range<usize>> {
        let n = self.frames_per_episode;
        (0..self.episodes).map(|e| e * n..(e + 1) * n).collect()
    }

    fn frame(&self, index: usize, size: usize) -> anyhow::Result<Vec<f32>> {
        let (e, f) = self.locate(index)?;
        Ok(self.render(&self.episode(e), f, size))
    }
}

impl Moving {
    /// Centre of the moving square at frame `f` of an episode, in image widths.
    fn position(&self, ep: &Episode, f: usize) -> [f32; 2] {
        let t = f as f32 / self.fps as f32;
        [0, 1].map(|a| ep.start[a] + VELOCITY[ep.class][a] * t)
    }

    fn render(&self, ep: &Episode, f: usize, size: usize) -> Vec<f32> {
        let pos = self.position(ep, f);
        let mut img = vec![ep.background; 3 * size * size];
        // The distractor first: the moving square passes over it.
        for (centre, color) in [(ep.distractor, ep.distractor_color), (pos, ep.color)] {
            for y in 0..size {
                let py = (y as f32 + 0.5) / size as f32;
                if (py - centre[1]).abs() >= HALF {
                    continue;
                }
                for x in 0..size {
                    let px = (x as f32 + 0.5) / size as f32;
                    if (px - centre[0]).abs() < HALF {
                        for (c, v) in color.iter().enumerate() {
                            img[(c * size + y) * size + x] = *v;
                        }
                    }
                }
            }
        }
        img
    }

    /// Demonstrations for a policy (`lafm quickstart`): the task text names the motion class (the
    /// frames alone do not, so the LAM must read the motion from the pair); state = the square's
    /// centre, action = its velocity plus N(0, `noise`²) per step. Also returns each episode's class.
    pub fn demonstrations(&self, size: usize, noise: f32) -> (Vec<NewEpisode>, Vec<usize>) {
        let normal = rand_distr::Normal::new(0.0f32, noise).expect("noise is finite and >= 0");
        let episodes = (0..self.episodes).map(|e| {
            let ep = self.episode(e);
            let mut rng = ChaCha8Rng::seed_from_u64(self.seed ^ 0xac7_0000 ^ e as u64);
            let frames = (0..self.frames_per_episode).map(|f| {
                let chw = self.render(&ep, f, size);
                let plane = size * size;
                let data = (0..plane * 3).map(|i| (chw[(i % 3) * plane + i / 3] * 255.0).round() as u8).collect();
                Rgb { width: size, height: size, data }
            });
            let episode = NewEpisode {
                task: CLASS_TASK[ep.class].into(),
                state: (0..self.frames_per_episode).map(|f| self.position(&ep, f).to_vec()).collect(),
                action: (0..self.frames_per_episode).map(|_| VELOCITY[ep.class].iter().map(|v| v + rng.sample(normal)).collect()).collect(),
                images: BTreeMap::from([(CAMERA.to_string(), frames.collect())]),
            };
            (episode, ep.class)
        });
        episodes.unzip()
    }
}
