//! Which matrix-product kernel runs, per product (issue 39). On an AVX-512 host gemm's AVX-512
//! microkernels win on tall products (training) and lose on the few-row products of batch-1
//! inference (10 action tokens, ~35 encoder tokens); our patched gemm-common takes AVX-512 only
//! when a product's smaller side reaches a threshold, measured here once per process on this host
//! (`LAFM_ISA=auto`, the default), or one kernel everywhere (`LAFM_ISA=avx2|avx512`). Hosts without
//! AVX-512 (and aarch64, where gemm uses NEON) are unaffected.

use std::sync::OnceLock;
use std::time::Instant;

pub use gemm_common::isa::Mode;

/// The row counts the crossover is measured at: a 512 -> 512 linear layer on `side` rows.
pub const SIDES: [usize; 8] = [4, 8, 16, 32, 64, 96, 128, 256];
const K: usize = 512;

/// What [`ensure`] decided.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Choice {
    /// `auto`, `avx2`, `avx512`, or `no-avx512` on hosts without it.
    pub mode: String,
    /// AVX-512 from this smaller side on (auto), for a weight gemm packs (training: stored
    /// [out, in]) and for a pre-transposed one it streams (inference models).
    pub avx512_min_side: Option<[usize; 2]>,
    /// (side, AVX2 ms, AVX-512 ms) of the measurement (auto), per layout as above.
    pub measured: [Vec<(usize, f64, f64)>; 2],
}

static CHOICE: OnceLock<Result<Choice, String>> = OnceLock::new();

/// Whether this CPU runs the AVX-512 kernels at all.
pub fn has_avx512() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Median ms of `reps` runs of a 512 -> 512 linear layer on `side` rows as our kernels call gemm:
/// with the weight as stored, yᵀ = W · xᵀ (training, [`super::kernels::linear`]), or pre-transposed,
/// y = x · Wᵀ (inference models, [`super::kernels::linear_t`]).
fn time_side(side: usize, transposed: bool, reps: usize) -> f64 {
    let x: Vec<f32> = (0..side * K).map(|i| ((i * 7919) % 1000) as f32 * 1e-3).collect();
    let w: Vec<f32> = (0..K * K).map(|i| ((i * 104_729) % 1000) as f32 * 1e-3).collect();
    let mut y = vec![0f32; side * K];
    let threads = candle_core::utils::get_num_threads();
    let par = if threads > 1 { gemm::Parallelism::Rayon(threads) } else { gemm::Parallelism::None };
    let k = K as isize;
    let mut t: Vec<f64> = (0..reps + 1)
        .map(|_| {
            let t0 = Instant::now();
            // SAFETY: [side, K] x [K, K] into [side, K] at these strides, all buffers of those sizes.
            unsafe {
                if transposed {
                    gemm::gemm(
                        side,
                        K,
                        K,
                        y.as_mut_ptr(),
                        1,
                        k,
                        true,
                        x.as_ptr(),
                        1,
                        k,
                        w.as_ptr(),
                        1,
                        k,
                        1.0f32,
                        1.0f32,
                        false,
                        false,
                        false,
                        par,
                    )
                } else {
                    gemm::gemm(
                        K,
                        side,
                        K,
                        y.as_mut_ptr(),
                        k,
                        1,
                        true,
                        w.as_ptr(),
                        1,
                        k,
                        x.as_ptr(),
                        k,
                        1,
                        1.0f32,
                        1.0f32,
                        false,
                        false,
                        false,
                        par,
                    )
                }
            };
            t0.elapsed().as_secs_f64() * 1e3
        })
        .skip(1)
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// Times both kernels at every side in [`SIDES`], interleaved: (side, AVX2 ms, AVX-512 ms), for the
/// stored and the pre-transposed weight.
pub fn measure(reps: usize) -> [Vec<(usize, f64, f64)>; 2] {
    let before = gemm_common::isa::mode();
    let run = |transposed: bool| -> Vec<(usize, f64, f64)> {
        SIDES
            .iter()
            .map(|&s| {
                gemm_common::isa::set_mode(Mode::Avx2);
                let a = time_side(s, transposed, reps);
                gemm_common::isa::set_mode(Mode::Avx512);
                let b = time_side(s, transposed, reps);
                (s, a, b)
            })
            .collect()
    };
    let out = [run(false), run(true)];
    gemm_common::isa::set_mode(before);
    out
}

/// The smallest side from which AVX-512 is at least as fast at every larger measured side.
pub fn crossover(measured: &[(usize, f64, f64)]) -> usize {
    let mut min_side = usize::MAX;
    for &(s, avx2, avx512) in measured.iter().rev() {
        if avx512 <= avx2 {
            min_side = s;
        } else {
            break;
        }
    }
    min_side
}

fn decide() -> Result<Choice, String> {
    let asked = std::env::var("LAFM_ISA").unwrap_or_else(|_| "auto".into());
    let mode = match asked.as_str() {
        "auto" | "" => Mode::Auto,
        "avx2" => Mode::Avx2,
        "avx512" => Mode::Avx512,
        other => return Err(format!("LAFM_ISA={other}: use auto, avx2 or avx512")),
    };
    if !has_avx512() {
        if mode == Mode::Avx512 {
            return Err("LAFM_ISA=avx512: this CPU has no AVX-512".into());
        }
        return Ok(Choice { mode: "no-avx512".into(), avx512_min_side: None, measured: Default::default() });
    }
    gemm_common::isa::set_mode(mode);
    if mode != Mode::Auto {
        return Ok(Choice { mode: asked, avx512_min_side: None, measured: Default::default() });
    }
    let measured = measure(5);
    let sides = [crossover(&measured[0]), crossover(&measured[1])];
    // The stored weight is packed by gemm (row-major lhs), the pre-transposed one streamed (column-major).
    gemm_common::isa::set_avx512_min_side(false, sides[0]);
    gemm_common::isa::set_avx512_min_side(true, sides[1]);
    Ok(Choice { mode: "auto".into(), avx512_min_side: Some(sides), measured })
}

/// The kernel choice of this process, made on first use (every fused op checks it).
pub fn ensure() -> &'static Result<Choice, String> {
    CHOICE.get_or_init(decide)
}

/// One line for logs and `lafm bench gemm`.
pub fn describe() -> String {
    match ensure() {
        Ok(c) => match (c.mode.as_str(), c.avx512_min_side) {
            ("auto", Some([a, b])) => {
                let side = |s: usize| if s == usize::MAX { "never".to_string() } else { format!("from {s} rows") };
                format!(
                    "auto: AVX-512 {} with a packed weight (training), {} with a pre-transposed one (inference), AVX2 below",
                    side(a),
                    side(b)
                )
            }
            ("no-avx512", _) => "no AVX-512 on this CPU: gemm's own kernels".into(),
            (m, _) => format!("{m} for every product (LAFM_ISA)"),
        },
        Err(e) => e.clone(),
    }
}
