//! The threaded loader that keeps the trainer fed: worker threads build whole batches in the
//! seeded [`Sampler`] order, through a bounded prefetch queue, handed out in order.

use std::collections::BTreeMap;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::sync::{Arc, Mutex};

use anyhow::Context;

use super::{Dataset, Sample};
use crate::train::Sampler;
use crate::train::checkpoint::SamplerState;

type Job = (u64, Vec<usize>, SamplerState);
type Done = (u64, anyhow::Result<Vec<Sample>>, SamplerState);

pub struct Loader {
    inner: Inner,
}

enum Inner {
    /// `workers = 0`: batches are built on the calling thread.
    Inline {
        dataset: Arc<dyn Dataset>,
        sampler: Sampler,
        batch_size: usize,
    },
    Threads {
        results: Receiver<Done>,
        pending: BTreeMap<u64, (anyhow::Result<Vec<Sample>>, SamplerState)>,
        next: u64,
    },
}

fn load(dataset: &dyn Dataset, idx: &[usize]) -> anyhow::Result<Vec<Sample>> {
    idx.iter().map(|&i| dataset.get(i).with_context(|| format!("loading sample {i}"))).collect()
}

impl Loader {
    /// Batches of `batch_size` in `sampler`'s order; `prefetch` batches are queued ahead of the
    /// trainer, built by `workers` threads.
    pub fn new(dataset: Arc<dyn Dataset>, mut sampler: Sampler, batch_size: usize, workers: usize, prefetch: usize) -> Self {
        if workers == 0 {
            return Self { inner: Inner::Inline { dataset, sampler, batch_size } };
        }
        let (jobs_tx, jobs_rx): (SyncSender<Job>, Receiver<Job>) = sync_channel(prefetch.max(1));
        let (done_tx, done_rx) = sync_channel::<Done>(prefetch.max(1) + workers);
        std::thread::spawn(move || {
            for seq in 0u64.. {
                let idx = sampler.next_batch(batch_size);
                if jobs_tx.send((seq, idx, sampler.state)).is_err() {
                    return;
                }
            }
        });
        let jobs_rx = Arc::new(Mutex::new(jobs_rx));
        for _ in 0..workers {
            let (jobs, done, ds) = (jobs_rx.clone(), done_tx.clone(), dataset.clone());
            std::thread::spawn(move || {
                loop {
                    let job = jobs.lock().expect("job queue lock").recv();
                    let Ok((seq, idx, state)) = job else { return };
                    if done.send((seq, load(ds.as_ref(), &idx), state)).is_err() {
                        return;
                    }
                }
            });
        }
        Self { inner: Inner::Threads { results: done_rx, pending: BTreeMap::new(), next: 0 } }
    }

    /// The next batch and the sampler state after it (for checkpoints).
    pub fn next_batch(&mut self) -> anyhow::Result<(Vec<Sample>, SamplerState)> {
        match &mut self.inner {
            Inner::Inline { dataset, sampler, batch_size } => {
                let idx = sampler.next_batch(*batch_size);
                Ok((load(dataset.as_ref(), &idx)?, sampler.state))
            }
            Inner::Threads { results, pending, next } => {
                while !pending.contains_key(next) {
                    let (seq, r, st) = results.recv().context("data loader threads stopped")?;
                    pending.insert(seq, (r, st));
                }
                let (r, st) = pending.remove(next).expect("present");
                *next += 1;
                Ok((r?, st))
            }
        }
    }
}
