//! The threaded loader that keeps a trainer fed: worker threads build whole batches in the seeded
//! [`Sampler`] order, through a bounded prefetch queue, handed out in order. What a batch is (policy
//! samples, LAM frame pairs) is the caller's `load` function.

use std::collections::BTreeMap;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::sync::{Arc, Mutex};

use anyhow::Context;

use super::sampler::{Sampler, SamplerState};

/// Builds one batch from example indices; called on the loader's threads.
pub type LoadFn<T> = Arc<dyn Fn(&[usize]) -> anyhow::Result<T> + Send + Sync>;

type Job = (u64, Vec<usize>, SamplerState);
type Done<T> = (u64, anyhow::Result<T>, SamplerState);

pub struct Loader<T> {
    inner: Inner<T>,
}

enum Inner<T> {
    /// `workers = 0`: batches are built on the calling thread.
    Inline {
        load: LoadFn<T>,
        sampler: Sampler,
        batch_size: usize,
    },
    Threads {
        results: Receiver<Done<T>>,
        pending: BTreeMap<u64, (anyhow::Result<T>, SamplerState)>,
        next: u64,
    },
}

impl<T: Send + 'static> Loader<T> {
    /// Batches of `batch_size` in `sampler`'s order; `prefetch` batches are queued ahead of the
    /// trainer, built by `workers` threads.
    pub fn new(load: LoadFn<T>, mut sampler: Sampler, batch_size: usize, workers: usize, prefetch: usize) -> Self {
        if workers == 0 {
            return Self { inner: Inner::Inline { load, sampler, batch_size } };
        }
        let (jobs_tx, jobs_rx): (SyncSender<Job>, Receiver<Job>) = sync_channel(prefetch.max(1));
        let (done_tx, done_rx) = sync_channel::<Done<T>>(prefetch.max(1) + workers);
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
            let (jobs, done, load) = (jobs_rx.clone(), done_tx.clone(), load.clone());
            std::thread::spawn(move || {
                loop {
                    let job = jobs.lock().expect("job queue lock").recv();
                    let Ok((seq, idx, state)) = job else { return };
                    if done.send((seq, load(&idx), state)).is_err() {
                        return;
                    }
                }
            });
        }
        Self { inner: Inner::Threads { results: done_rx, pending: BTreeMap::new(), next: 0 } }
    }

    /// The next batch and the sampler state after it (for checkpoints).
    pub fn next_batch(&mut self) -> anyhow::Result<(T, SamplerState)> {
        match &mut self.inner {
            Inner::Inline { load, sampler, batch_size } => {
                let idx = sampler.next_batch(*batch_size);
                Ok((load(&idx)?, sampler.state))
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

/// The samples `idx` of `dataset`, as the policy trainer loads them.
pub fn samples(dataset: Arc<dyn super::Dataset>) -> LoadFn<Vec<super::Sample>> {
    Arc::new(move |idx: &[usize]| idx.iter().map(|&i| dataset.get(i).with_context(|| format!("loading sample {i}"))).collect())
}
