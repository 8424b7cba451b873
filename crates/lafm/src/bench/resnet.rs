//! `lafm bench resnet`: ResNet18 features of one [1, 3, size, size] image in eval mode
//! (`tools/reference/resnet_timing.py` times torchvision the same way).

use std::fmt;
use std::time::Instant;

use candle_core::{DType, Device, Tensor};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{Stats, repeat, threads};
use crate::nn::{Builder, Ctx, VarStore};
use crate::policy::backbone::ImageBackbone;
use crate::policy::resnet::ResNet18;

pub struct ResnetReport {
    pub size: usize,
    pub iterations: usize,
    pub threads: usize,
    pub median_s: f64,
    pub min_s: f64,
}

pub fn resnet(size: usize, iterations: usize) -> anyhow::Result<ResnetReport> {
    anyhow::ensure!(size >= 32 && size.is_multiple_of(32), "--size {size} must be a multiple of 32");
    let mut vs = VarStore::default();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let net = ResNet18::new(&mut Builder::new(&mut vs, &mut rng, Device::Cpu, DType::F32), size, false)?;
    let x = Tensor::rand(0f32, 1f32, (1, 3, size, size), &Device::Cpu)?;
    let t = Stats::new(repeat(iterations, || {
        let t0 = Instant::now();
        net.forward(&x, &mut Ctx::eval())?.sum_all()?.to_scalar::<f32>()?;
        Ok(t0.elapsed().as_secs_f64())
    })?);
    Ok(ResnetReport { size, iterations, threads: threads(), median_s: t.median(), min_s: t.min() })
}

impl fmt::Display for ResnetReport {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let s = self.size;
        write!(
            f,
            "bench resnet lafm resnet18 {s}x{s} batch 1 threads {}: {:.2} ms per image (median of {}, best {:.2} ms)",
            self.threads,
            self.median_s * 1e3,
            self.iterations,
            self.min_s * 1e3
        )
    }
}
