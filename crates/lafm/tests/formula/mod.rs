//! The deterministic weights of tools/reference/resnet_reference.py (`formula`, `uniform`),
//! recomputed here so the ResNet18 fixtures need not carry 45 MB of weights.

use candle_core::{Device, Tensor};

/// 64-bit FNV-1a of the name (`fnv1a64` of resnet_reference.py).
pub fn fnv1a64(name: &str) -> u64 {
    name.bytes().fold(0xCBF2_9CE4_8422_2325, |h, b| (h ^ b as u64).wrapping_mul(0x0100_0000_01B3))
}

/// `uniform` of resnet_reference.py: splitmix64(i + fnv1a64(name)) as U(-1, 1).
pub fn uniform(name: &str, n: usize) -> impl Iterator<Item = f64> {
    let seed = fnv1a64(name);
    (0..n as u64).map(move |i| {
        let mut z = i.wrapping_add(seed).wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 * 2f64.powi(-53) * 2.0 - 1.0
    })
}

/// `formula` of resnet_reference.py: the deterministic weights both sides use.
pub fn formula(name: &str, shape: &[usize]) -> Tensor {
    let leaf = name.rsplit('.').next().unwrap();
    if leaf == "num_batches_tracked" {
        return Tensor::new(3i64, &Device::Cpu).unwrap();
    }
    let n: usize = shape.iter().product();
    let (scale, offset) = match (shape.len(), leaf) {
        (4, _) => ((6.0 / (n / shape[0]) as f64).sqrt(), 0.0),
        (_, "weight") => (0.1, 1.0),
        (_, "running_var") => (0.25, 0.75),
        _ => (0.1, 0.0),
    };
    let v: Vec<f32> = uniform(name, n).map(|u| (offset + scale * u) as f32).collect();
    Tensor::from_vec(v, shape, &Device::Cpu).unwrap()
}
