//! Data-parallel training across processes and machines (issue 38): the ranks of a job that
//! `mpirun` or `srun` launched, and the collectives the engine's step needs (sums of host values
//! and of gradient buckets, SyncBN's sums, agreement on a failure, parameter checksums), on MPI
//! (`--features mpi`, rsmpi over the system MPI) or, for CUDA tensors, NCCL (`--features nccl`,
//! its unique id sent over MPI or through a file). Without a launcher a run is one process and every collective is
//! the identity. Every collective is non-blocking and polled against a deadline
//! (`LAFM_COLLECTIVE_TIMEOUT_S`, default 600 s); past it the rank prints what it waited for and
//! aborts the job (MPI_Abort), so a dead or stuck rank ends the run instead of hanging it.

use std::sync::OnceLock;
use std::time::Duration;

use anyhow::{Context, bail};
use candle_core::backprop::GradStore;
use candle_core::{CpuStorage, CustomOp1, DType, Layout, Shape, Tensor};

use crate::nn::{CrossRank, VarStore};

/// The collectives of one backend; every rank calls them in the same order with the same sizes.
/// `what` names the call in a timeout's message.
pub trait Collectives: Send + Sync {
    /// `buf` summed over the ranks, in place.
    fn sum_f64(&self, what: &str, buf: &mut [f64]) -> anyhow::Result<()>;
    fn sum_f32(&self, what: &str, buf: &mut [f32]) -> anyhow::Result<()>;
    /// Every rank's `mine` (the same length on each), concatenated in rank order.
    fn gather(&self, what: &str, mine: &[u8]) -> anyhow::Result<Vec<u8>>;
    /// `buf` replaced by rank 0's.
    fn broadcast_f32(&self, what: &str, buf: &mut [f32]) -> anyhow::Result<()>;
    /// A flat f32 CUDA tensor summed over the ranks (NCCL; MPI has no CUDA path here).
    fn sum_cuda(&self, _s: &candle_core::CudaStorage, _l: &Layout) -> candle_core::Result<candle_core::CudaStorage> {
        candle_core::bail!("data-parallel training on CUDA needs a build with --features nccl")
    }
    /// Ends every rank's process now (MPI_Abort).
    fn abort(&self, code: i32) -> !;
}

/// This process's place in the job.
pub struct World {
    pub rank: usize,
    pub size: usize,
    /// None: a single process.
    host: Option<Box<dyn Collectives>>,
    #[cfg(feature = "nccl")]
    nccl: OnceLock<Box<dyn Collectives>>,
}

static WORLD: OnceLock<World> = OnceLock::new();

/// The run's world: the one [`init`] set up, else a single process (an error when a launcher
/// started several: this build or caller did not initialise MPI).
pub fn world() -> anyhow::Result<&'static World> {
    if let Some(w) = WORLD.get() {
        return Ok(w);
    }
    let launched = launcher().filter(|l| l.1 > 1);
    if cfg!(feature = "nccl")
        && let Some((rank, size, _)) = launched
    {
        // NCCL without MPI: the launcher's rank and size; CUDA tensors only (`World::comm`).
        return Ok(WORLD.get_or_init(|| World {
            rank,
            size,
            host: None,
            #[cfg(feature = "nccl")]
            nccl: OnceLock::new(),
        }));
    }
    if let Some((_, size, var)) = launched {
        bail!(
            "started as one of {size} ranks ({var}={size}) but this lafm {}: data-parallel training needs `cargo build --release --features mpi`",
            if cfg!(feature = "mpi") {
                "did not initialise MPI (only `lafm train` and `lafm lam train` run data-parallel)"
            } else {
                "was built without MPI"
            }
        );
    }
    Ok(WORLD.get_or_init(|| World {
        rank: 0,
        size: 1,
        host: None,
        #[cfg(feature = "nccl")]
        nccl: OnceLock::new(),
    }))
}

/// (rank, size, the size's variable) from the launcher's environment: Open MPI's `mpirun`
/// (OMPI_COMM_WORLD_*), PMI (MPICH, Intel MPI, `srun --mpi=pmi2`), Slurm's `srun` (SLURM_PROCID / SLURM_NTASKS).
pub fn launcher() -> Option<(usize, usize, &'static str)> {
    let get = |v: &str| std::env::var(v).ok().and_then(|s| s.trim().parse::<usize>().ok());
    [("OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE"), ("PMI_RANK", "PMI_SIZE"), ("SLURM_PROCID", "SLURM_NTASKS")]
        .into_iter()
        .find_map(|(r, s)| Some((get(r)?, get(s)?, s)))
}

/// This rank's index among the ranks on its machine (which GPU `cuda` means): Open MPI's, MPICH's
/// or Slurm's local rank variable, else 0.
pub fn local_rank() -> usize {
    ["OMPI_COMM_WORLD_LOCAL_RANK", "MPI_LOCALRANKID", "SLURM_LOCALID"]
        .iter()
        .find_map(|v| std::env::var(v).ok().and_then(|s| s.trim().parse().ok()))
        .unwrap_or(0)
}

/// How long a collective may wait for the other ranks: `LAFM_COLLECTIVE_TIMEOUT_S` (seconds), default 600.
pub fn timeout() -> anyhow::Result<Duration> {
    match std::env::var("LAFM_COLLECTIVE_TIMEOUT_S") {
        Err(_) => Ok(Duration::from_secs(600)),
        Ok(s) => {
            let secs: f64 = s
                .trim()
                .parse()
                .ok()
                .filter(|x: &f64| *x > 0.0 && x.is_finite())
                .with_context(|| format!("LAFM_COLLECTIVE_TIMEOUT_S={s:?}: expected a positive number of seconds"))?;
            Ok(Duration::from_secs_f64(secs))
        }
    }
}

/// What `main` holds while a training command runs: MPI's environment (finalised on drop).
pub struct Guard {
    #[cfg(feature = "mpi")]
    _universe: Option<mpi::environment::Universe>,
}

/// Sets up the world of a training command: with `--features mpi` and a launcher, MPI (its rank
/// and size; MPI_THREAD_SERIALIZED, as the engine calls it from its compute thread); otherwise
/// a single process.
pub fn init() -> anyhow::Result<Guard> {
    #[cfg(feature = "mpi")]
    if let Some((_, launched, var)) = launcher() {
        let (universe, host) = mpi_backend::Mpi::init(timeout()?)?;
        let (rank, size) = (host.rank, host.size);
        if size != launched {
            bail!(
                "the launcher started {launched} ranks ({var}) but MPI sees {size}: is lafm built against the MPI the launcher uses \
                 (for srun: --mpi=pmix or pmi2)?"
            );
        }
        let w = World {
            rank,
            size,
            host: Some(Box::new(host)),
            #[cfg(feature = "nccl")]
            nccl: OnceLock::new(),
        };
        if WORLD.set(w).is_err() {
            bail!("the data-parallel world was set up twice");
        }
        return Ok(Guard { _universe: Some(universe) });
    }
    world()?;
    Ok(Guard {
        #[cfg(feature = "mpi")]
        _universe: None,
    })
}

/// An error every rank reached at the same point of the run (each exits with it; none is left
/// waiting in a collective).
#[derive(Debug)]
pub struct Agreed(pub String);

impl std::fmt::Display for Agreed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Agreed {}

/// For `main` after a command failed: in a job of several ranks an error that the others did not
/// reach with it ([`Agreed`]) aborts the job, so they do not wait for this rank until the timeout.
pub fn abort_unless_agreed(e: &anyhow::Error) {
    let Some(w) = WORLD.get().filter(|w| w.size > 1) else { return };
    if e.chain().any(|c| c.is::<Agreed>()) {
        return;
    }
    if let Some(host) = &w.host {
        say(&format!("rank {}: aborting the other ranks", w.rank));
        host.abort(1);
    }
}

impl World {
    /// The collectives for tensors on `device`: on CUDA with `--features nccl`, NCCL (set up on
    /// first use; at one rank too when `LAFM_NCCL_ID_FILE` is set, which checks the NCCL path on
    /// one GPU); otherwise MPI; one process: none.
    pub fn comm(&'static self, device: &candle_core::Device) -> anyhow::Result<Comm> {
        #[cfg(feature = "nccl")]
        if let candle_core::Device::Cuda(dev) = device
            && (self.size > 1 || std::env::var_os("LAFM_NCCL_ID_FILE").is_some())
        {
            if self.nccl.get().is_none() {
                let nccl = nccl_backend::Nccl::new(self.host.as_deref(), dev, self.rank, self.size, timeout()?)?;
                let _ = self.nccl.set(Box::new(nccl));
            }
            return Ok(Comm { rank: self.rank, size: self.size, backend: self.nccl.get().map(|b| b.as_ref()) });
        }
        let _ = device;
        match &self.host {
            Some(host) => Ok(Comm { rank: self.rank, size: self.size, backend: Some(host.as_ref()) }),
            None if self.size > 1 => bail!("{} ranks on {device:?}: data-parallel training off CUDA needs --features mpi", self.size),
            None => Ok(Comm { rank: 0, size: 1, backend: None }),
        }
    }
}

/// One rank's handle on the job's collectives for one device; with one process every call is
/// the identity.
#[derive(Clone, Copy)]
pub struct Comm {
    pub rank: usize,
    pub size: usize,
    backend: Option<&'static dyn Collectives>,
}

/// Bytes of one rank's error message in [`Comm::agree`].
const MESSAGE_BYTES: usize = 1024;

impl Comm {
    /// Whether collectives run (several ranks, or NCCL checked at one rank).
    pub fn is_parallel(&self) -> bool {
        self.backend.is_some()
    }

    /// Sums `local` over the ranks; when any rank's `local` failed, fails on every rank with each
    /// failed rank's error (`{what} failed on rank 1: ...`). One process: `local` as it is. Two
    /// collectives: (failed, length), then the values or the messages.
    pub fn agree(&self, what: &str, local: anyhow::Result<Vec<f64>>) -> anyhow::Result<Vec<f64>> {
        let Some(b) = self.backend else { return local };
        let (mut values, message) = match local {
            Ok(v) => (v, String::new()),
            Err(e) => (Vec::new(), format!("{e:#}")),
        };
        let mut head = [f64::from(u8::from(!message.is_empty())), values.len() as f64];
        b.sum_f64(what, &mut head)?;
        if head[0] == 0.0 {
            anyhow::ensure!(
                head[1] == (values.len() * self.size) as f64,
                "{what}: the ranks sum different numbers of values ({} here, {} in all)",
                values.len(),
                head[1]
            );
            b.sum_f64(what, &mut values)?;
            return Ok(values);
        }
        let mut mine = vec![0u8; MESSAGE_BYTES];
        let n = message.floor_char_boundary(MESSAGE_BYTES);
        mine[..n].copy_from_slice(&message.as_bytes()[..n]);
        let all = b.gather(what, &mine)?;
        let errors: Vec<String> = all
            .chunks(MESSAGE_BYTES)
            .enumerate()
            .filter(|(_, m)| m[0] != 0)
            .map(|(r, m)| format!("rank {r}: {}", String::from_utf8_lossy(m).trim_end_matches('\0')))
            .collect();
        Err(Agreed(format!("{what} failed on {}", errors.join("; "))).into())
    }

    /// Sums the gradients of `vs` over the ranks in buckets of about `bucket_bytes`: each bucket's
    /// gradients flattened into one f32 tensor, one all-reduce per bucket, written back into
    /// `grads`. `present[i]` says whether some rank has a gradient for the i-th parameter (a
    /// rank without one adds zeros); a parameter no rank has a gradient for keeps none.
    pub fn sum_gradients(&self, vs: &VarStore, grads: &mut GradStore, present: &[bool], bucket_bytes: usize) -> anyhow::Result<()> {
        if self.backend.is_none() {
            return Ok(());
        }
        let vars: Vec<_> = vs.iter().zip(present).filter(|(_, p)| **p).map(|((n, v), _)| (n, v)).collect();
        let mut start = 0;
        while start < vars.len() {
            let mut end = start;
            let mut bytes = 0;
            while end < vars.len() && (end == start || bytes + vars[end].1.elem_count() * 4 <= bucket_bytes) {
                bytes += vars[end].1.elem_count() * 4;
                end += 1;
            }
            let bucket = &vars[start..end];
            let flat = bucket
                .iter()
                .map(|(name, v)| match grads.get(v.as_tensor()) {
                    Some(g) if g.dtype() == DType::F32 => Ok(g.detach().flatten_all()?),
                    Some(g) => bail!("gradient of {name} is {:?}; data-parallel training sums f32 gradients", g.dtype()),
                    None => Ok(Tensor::zeros(v.elem_count(), DType::F32, v.device())?),
                })
                .collect::<anyhow::Result<Vec<_>>>()?;
            let summed = Tensor::cat(&flat, 0)?.apply_op1_no_bwd(&RankSum { comm: *self, what: "the gradient all-reduce" })?;
            let mut offset = 0;
            for (_, v) in bucket {
                let n = v.elem_count();
                grads.insert(v.as_tensor(), summed.narrow(0, offset, n)?.reshape(v.dims())?);
                offset += n;
            }
            start = end;
        }
        Ok(())
    }

    /// Fails on every rank unless every rank holds the same parameters (and buffers, when
    /// `buffers`) after step `step`: a 64-bit hash of their bits, gathered and compared.
    pub fn check_same(&self, step: usize, vs: &VarStore, buffers: bool) -> anyhow::Result<()> {
        let Some(b) = self.backend else { return Ok(()) };
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        let tensors = vs.iter().chain(vs.buffers().filter(|_| buffers));
        for (name, v) in tensors {
            for byte in name.bytes() {
                h = (h ^ u64::from(byte)).wrapping_mul(0x100_0000_01b3);
            }
            let t = v.as_tensor().flatten_all()?;
            let words: Vec<u64> = match t.dtype() {
                DType::F32 => t.to_vec1::<f32>()?.into_iter().map(|x| u64::from(x.to_bits())).collect(),
                DType::I64 => t.to_vec1::<i64>()?.into_iter().map(|x| x as u64).collect(),
                _ => t.to_dtype(DType::F64)?.to_vec1::<f64>()?.into_iter().map(f64::to_bits).collect(),
            };
            for w in words {
                h = (h ^ w).wrapping_mul(0x100_0000_01b3);
            }
        }
        let all = b.gather("the parameter checksum", &h.to_le_bytes())?;
        let sums: Vec<u64> = all.chunks(8).map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes"))).collect();
        if sums.iter().any(|&s| s != sums[0]) {
            let list: Vec<String> = sums.iter().enumerate().map(|(r, s)| format!("rank {r} {s:016x}")).collect();
            return Err(Agreed(format!(
                "the ranks' parameters differ after step {step} (checksums: {}): the run stopped (a rank's gradients or \
                 updates diverged; the last checkpoint is from before)",
                list.join(", ")
            ))
            .into());
        }
        Ok(())
    }

    /// `buf` replaced by rank 0's (one process: unchanged).
    pub fn broadcast_f32(&self, what: &str, buf: &mut [f32]) -> anyhow::Result<()> {
        self.backend.map_or(Ok(()), |b| b.broadcast_f32(what, buf))
    }
}

impl CrossRank for Comm {
    fn ranks(&self) -> usize {
        self.size
    }

    fn sum(&self, t: &Tensor) -> candle_core::Result<Tensor> {
        t.apply_op1(RankSum { comm: *self, what: "SyncBN's statistics" })
    }
}

/// A tensor summed over the ranks; its backward sums the ranks' gradients (the adjoint of an
/// all-reduce is an all-reduce).
struct RankSum {
    comm: Comm,
    what: &'static str,
}

impl CustomOp1 for RankSum {
    fn name(&self) -> &'static str {
        "rank-sum"
    }

    fn cpu_fwd(&self, s: &CpuStorage, l: &Layout) -> candle_core::Result<(CpuStorage, Shape)> {
        let mut v = match (s, l.contiguous_offsets()) {
            (CpuStorage::F32(v), Some((a, b))) => v[a..b].to_vec(),
            _ => candle_core::bail!("{}: needs a contiguous f32 tensor", self.what),
        };
        if let Some(b) = self.comm.backend {
            b.sum_f32(self.what, &mut v).map_err(|e| candle_core::Error::Msg(format!("{e:#}")))?;
        }
        Ok((CpuStorage::F32(v), l.shape().clone()))
    }

    fn cuda_fwd(&self, s: &candle_core::CudaStorage, l: &Layout) -> candle_core::Result<(candle_core::CudaStorage, Shape)> {
        match self.comm.backend {
            Some(b) => Ok((b.sum_cuda(s, l)?, l.shape().clone())),
            None => candle_core::bail!("{}: no collectives on a single process", self.what),
        }
    }

    fn bwd(&self, _arg: &Tensor, _res: &Tensor, grad: &Tensor) -> candle_core::Result<Option<Tensor>> {
        Ok(Some(grad.contiguous()?.apply_op1_no_bwd(&RankSum { comm: self.comm, what: self.what })?))
    }
}

/// Prints `line` to stderr in one write (launchers tag each write of a rank's output).
pub fn say(line: &str) {
    use std::io::Write;
    let _ = std::io::stderr().write_all(format!("{line}\n").as_bytes());
}

/// Polls `done` until it returns true: back to back (yielding the core) for the first second, as
/// MPI moves a large non-blocking message on only inside these tests (1 ms naps between them made
/// the paper preset's 440 MB gradient all-reduce take seconds), then with 1 ms naps (a slow or
/// stopped peer); past `timeout` prints what it waited for and returns false (the caller aborts).
#[cfg(any(feature = "mpi", feature = "nccl"))]
fn poll(rank: usize, what: &str, timeout: Duration, mut done: impl FnMut() -> bool) -> bool {
    let start = std::time::Instant::now();
    while !done() {
        let waited = start.elapsed();
        if waited > timeout {
            say(&format!(
                "error: rank {rank}: {what} did not complete within {:.0} s (LAFM_COLLECTIVE_TIMEOUT_S): another rank stopped \
                 or hangs; aborting every rank (the last checkpoint is intact)",
                timeout.as_secs_f64()
            ));
            return false;
        }
        if waited < Duration::from_secs(1) {
            std::thread::yield_now();
        } else {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
    true
}

#[cfg(feature = "mpi")]
mod mpi_backend {
    use std::sync::Mutex;
    use std::time::Duration;

    use anyhow::bail;
    use mpi::collective::SystemOperation;
    use mpi::environment::{Threading, Universe};
    use mpi::request::{Request, Scope};
    use mpi::topology::SimpleCommunicator;
    use mpi::traits::*;

    /// rsmpi over the system MPI: non-blocking collectives polled against the deadline.
    pub struct Mpi {
        pub rank: usize,
        pub size: usize,
        comm: SimpleCommunicator,
        timeout: Duration,
        /// MPI_THREAD_SERIALIZED: one call at a time.
        lock: Mutex<()>,
    }

    // SAFETY: MPI was initialised with MPI_THREAD_SERIALIZED and every call on `comm` holds `lock`.
    unsafe impl Send for Mpi {}
    unsafe impl Sync for Mpi {}

    impl Mpi {
        pub fn init(timeout: Duration) -> anyhow::Result<(Universe, Self)> {
            let Some((universe, level)) = mpi::initialize_with_threading(Threading::Serialized) else {
                bail!("MPI was initialised twice");
            };
            if level < Threading::Serialized {
                bail!("this MPI library gives thread level {level:?}; lafm needs Serialized (MPI_THREAD_SERIALIZED)");
            }
            let comm = universe.world();
            let (rank, size) = (comm.rank() as usize, comm.size() as usize);
            Ok((universe, Self { rank, size, comm, timeout, lock: Mutex::new(()) }))
        }

        fn wait<'a, D: ?Sized, S: Scope<'a>>(&self, what: &str, req: Request<'a, D, S>) {
            let mut req = Some(req);
            let done = super::poll(self.rank, what, self.timeout, || match req.take().expect("request pending").test() {
                Ok(_) => true,
                Err(r) => {
                    req = Some(r);
                    false
                }
            });
            if !done {
                self.comm.abort(3);
            }
        }

        fn sum<T: Equivalence + Clone>(&self, what: &str, buf: &mut [T]) {
            let _one = self.lock.lock().unwrap_or_else(|e| e.into_inner());
            let send = buf.to_vec();
            mpi::request::scope(|scope| {
                let req = self.comm.immediate_all_reduce_into(scope, &send[..], buf, SystemOperation::sum());
                self.wait(what, req);
            });
        }
    }

    impl super::Collectives for Mpi {
        fn sum_f64(&self, what: &str, buf: &mut [f64]) -> anyhow::Result<()> {
            self.sum(what, buf);
            Ok(())
        }

        fn sum_f32(&self, what: &str, buf: &mut [f32]) -> anyhow::Result<()> {
            self.sum(what, buf);
            Ok(())
        }

        fn gather(&self, what: &str, mine: &[u8]) -> anyhow::Result<Vec<u8>> {
            let _one = self.lock.lock().unwrap_or_else(|e| e.into_inner());
            let mut all = vec![0u8; mine.len() * self.size];
            mpi::request::scope(|scope| {
                let req = self.comm.immediate_all_gather_into(scope, mine, &mut all[..]);
                self.wait(what, req);
            });
            Ok(all)
        }

        fn broadcast_f32(&self, what: &str, buf: &mut [f32]) -> anyhow::Result<()> {
            let _one = self.lock.lock().unwrap_or_else(|e| e.into_inner());
            let root = self.comm.process_at_rank(0);
            mpi::request::scope(|scope| {
                let req = root.immediate_broadcast_into(scope, buf);
                self.wait(what, req);
            });
            Ok(())
        }

        fn abort(&self, code: i32) -> ! {
            self.comm.abort(code)
        }
    }
}

#[cfg(feature = "nccl")]
mod nccl_backend {
    //! NCCL for CUDA tensors, one process per GPU. The unique id goes from rank 0 to the others
    //! by an MPI broadcast (with `--features mpi` under a launcher) or through the file
    //! `LAFM_NCCL_ID_FILE` names (a filesystem every rank sees); without MPI the host values
    //! travel through NCCL too. Built and reviewed, not run here: no GPU on the build machines.

    use std::path::PathBuf;
    use std::sync::{Arc, Mutex};
    use std::time::{Duration, Instant};

    use anyhow::Context;
    use candle_core::backend::BackendStorage;
    use candle_core::cuda_backend::CudaStorage;
    use candle_core::cuda_backend::cudarc::driver::{CudaStream, DeviceRepr, ValidAsZeroBits, sys};
    use candle_core::cuda_backend::cudarc::nccl::safe::{Comm, Id, NcclType, ReduceOp};
    use candle_core::{CudaDevice, Layout};

    use super::Collectives;

    pub struct Nccl {
        /// MPI for host values and aborts, when the job has it.
        host: Option<&'static dyn Collectives>,
        comm: Comm,
        stream: Arc<CudaStream>,
        rank: usize,
        timeout: Duration,
        lock: Mutex<()>,
    }

    // SAFETY: the communicator is used by one thread at a time (`lock`), on its device's stream.
    unsafe impl Send for Nccl {}
    unsafe impl Sync for Nccl {}

    fn nccl<T>(what: &str, r: Result<T, impl std::fmt::Debug>) -> anyhow::Result<T> {
        r.map_err(|e| anyhow::anyhow!("{what}: {e:?}"))
    }

    /// Rank 0 writes the id to `path` (atomically); the others wait for it until `timeout` (the path
    /// must be new for each job: an earlier job's file would be taken for this one's).
    fn id_by_file(path: &PathBuf, rank: usize, id: Option<Id>, timeout: Duration) -> anyhow::Result<[std::ffi::c_char; 128]> {
        if let Some(id) = id {
            let bytes: Vec<u8> = id.internal().iter().map(|&c| c as u8).collect();
            let tmp = path.with_extension("tmp");
            std::fs::write(&tmp, &bytes).with_context(|| format!("writing {}", tmp.display()))?;
            std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))?;
        }
        let start = Instant::now();
        loop {
            match std::fs::read(path) {
                Ok(b) if b.len() == 128 => return Ok(std::array::from_fn(|i| b[i] as std::ffi::c_char)),
                _ if start.elapsed() > timeout => {
                    anyhow::bail!(
                        "rank {rank}: no NCCL id in {} after {:.0} s (LAFM_NCCL_ID_FILE; rank 0 writes it)",
                        path.display(),
                        timeout.as_secs_f64()
                    )
                }
                _ => std::thread::sleep(Duration::from_millis(50)),
            }
        }
    }

    impl Nccl {
        pub fn new(
            host: Option<&'static dyn Collectives>,
            dev: &CudaDevice,
            rank: usize,
            size: usize,
            timeout: Duration,
        ) -> anyhow::Result<Self> {
            let id = if rank == 0 { Some(nccl("ncclGetUniqueId", Id::new())?) } else { None };
            let internal = match host {
                Some(h) => {
                    let mut words = [0f32; 32];
                    if let Some(id) = &id {
                        for (w, c) in words.iter_mut().zip(id.internal().chunks(4)) {
                            *w = f32::from_bits(u32::from_le_bytes([c[0] as u8, c[1] as u8, c[2] as u8, c[3] as u8]));
                        }
                    }
                    h.broadcast_f32("the NCCL unique id", &mut words)?;
                    std::array::from_fn(|i| words[i / 4].to_bits().to_le_bytes()[i % 4] as std::ffi::c_char)
                }
                None => {
                    let path = std::env::var_os("LAFM_NCCL_ID_FILE")
                        .map(PathBuf::from)
                        .context("NCCL without MPI: set LAFM_NCCL_ID_FILE to a path every rank sees (rank 0 writes the NCCL id there)")?;
                    id_by_file(&path, rank, id, timeout)?
                }
            };
            let stream = dev.cuda_stream();
            let comm = nccl(
                &format!("ncclCommInitRank (rank {rank} of {size})"),
                Comm::from_rank(stream.clone(), rank, size, Id::uninit(internal)),
            )?;
            Ok(Self { host, comm, stream, rank, timeout, lock: Mutex::new(()) })
        }

        /// Waits for this rank's stream (the collective just queued) until the deadline.
        fn wait(&self, what: &str) {
            let stream = self.stream.cu_stream();
            // SAFETY: queries the stream of this rank's candle device and communicator.
            let done =
                super::poll(self.rank, what, self.timeout, || unsafe { sys::cuStreamQuery(stream) } != sys::CUresult::CUDA_ERROR_NOT_READY);
            if !done {
                self.abort(3);
            }
        }

        /// A host buffer summed over the ranks through the device.
        fn host_sum<T: NcclType + DeviceRepr + ValidAsZeroBits + Copy>(&self, what: &str, buf: &mut [T]) -> anyhow::Result<()> {
            let _one = self.lock.lock().unwrap_or_else(|e| e.into_inner());
            let mut d = self.stream.clone_htod(buf)?;
            nccl("ncclAllReduce", self.comm.all_reduce_in_place(&mut d, &ReduceOp::Sum))?;
            self.wait(what);
            buf.copy_from_slice(&self.stream.clone_dtoh(&d)?);
            Ok(())
        }
    }

    impl Collectives for Nccl {
        fn sum_f64(&self, what: &str, buf: &mut [f64]) -> anyhow::Result<()> {
            match self.host {
                Some(h) => h.sum_f64(what, buf),
                None => self.host_sum(what, buf),
            }
        }

        fn sum_f32(&self, what: &str, buf: &mut [f32]) -> anyhow::Result<()> {
            match self.host {
                Some(h) => h.sum_f32(what, buf),
                None => self.host_sum(what, buf),
            }
        }

        fn gather(&self, what: &str, mine: &[u8]) -> anyhow::Result<Vec<u8>> {
            if let Some(h) = self.host {
                return h.gather(what, mine);
            }
            let _one = self.lock.lock().unwrap_or_else(|e| e.into_inner());
            let src = self.stream.clone_htod(mine)?;
            let mut all = self.stream.alloc_zeros::<u8>(mine.len() * self.comm.world_size())?;
            nccl("ncclAllGather", self.comm.all_gather(&src, &mut all))?;
            self.wait(what);
            Ok(self.stream.clone_dtoh(&all)?)
        }

        fn broadcast_f32(&self, what: &str, buf: &mut [f32]) -> anyhow::Result<()> {
            if let Some(h) = self.host {
                return h.broadcast_f32(what, buf);
            }
            let _one = self.lock.lock().unwrap_or_else(|e| e.into_inner());
            let mut d = self.stream.clone_htod(buf)?;
            nccl("ncclBroadcast", self.comm.broadcast_in_place(&mut d, 0))?;
            self.wait(what);
            buf.copy_from_slice(&self.stream.clone_dtoh(&d)?);
            Ok(())
        }

        fn sum_cuda(&self, s: &CudaStorage, l: &Layout) -> candle_core::Result<CudaStorage> {
            let _one = self.lock.lock().unwrap_or_else(|e| e.into_inner());
            let Some((a, b)) = l.contiguous_offsets() else { candle_core::bail!("NCCL all-reduce: needs a contiguous tensor") };
            let dev = s.device().clone();
            let src = s.as_cuda_slice::<f32>()?.slice(a..b);
            let mut dst = dev.alloc_zeros::<f32>(b - a)?;
            self.comm.all_reduce(&src, &mut dst, &ReduceOp::Sum).map_err(|e| candle_core::Error::Msg(format!("ncclAllReduce: {e:?}")))?;
            self.wait("the NCCL all-reduce");
            Ok(CudaStorage::wrap_cuda_slice(dst, dev))
        }

        fn abort(&self, code: i32) -> ! {
            match self.host {
                Some(h) => h.abort(code),
                // No MPI to end the others: they reach their own deadline; the launcher ends the job.
                None => std::process::exit(code),
            }
        }
    }
}
