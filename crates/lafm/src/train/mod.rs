//! Training: the engine every model trains with ([`engine`]), AdamW with warm-up + cosine and
//! clipping ([`optim`]), checkpoints ([`checkpoint`]), data parallelism over ranks ([`dist`]) and the
//! settings they share ([`config`]).

pub mod checkpoint;
pub mod config;
pub mod dist;
pub mod engine;
pub mod optim;

pub use config::{Schedule, TrainConfig, device};
pub use engine::{Objective, Outcome, Parts, RunOptions, Shard, fit};
