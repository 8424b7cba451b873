//! `lafm bench serve`: round-trip latency over loopback through the websocket server vs the same
//! request answered in-process; the difference is the protocol's cost.

use std::fmt;
use std::time::Instant;

use anyhow::Context;
use candle_core::Device;
use rand::SeedableRng;
use serde::Serialize;

use super::{Stats, threads};
use crate::policy::Config;

/// `lafm bench serve`: round-trip latency over loopback through the websocket server vs the same
/// request answered in-process (`Model::answer` on the decoded request); the difference is the protocol's cost.
#[derive(Serialize)]
pub struct ServeReport {
    pub preset: String,
    pub method: crate::policy::Method,
    pub iterations: usize,
    pub request_bytes: usize,
    pub image_size: usize,
    pub in_process_p50_ms: f64,
    pub in_process_p99_ms: f64,
    /// `Policy::sample` alone on the same observation (what `bench infer` times), in the same loop.
    pub sample_p50_ms: f64,
    pub round_trip_p50_ms: f64,
    pub round_trip_p99_ms: f64,
    /// round_trip_p50 - in_process_p50.
    pub overhead_p50_ms: f64,
    /// The server's own `server_timing.infer_ms` (decode + sampling) at p50; round trip minus it is transport.
    pub server_infer_p50_ms: f64,
    /// msgpack alone, in-process: pack the request, decode it, pack the reply, unpack it (p50).
    pub codec_p50_ms: f64,
    pub threads: usize,
}

fn field<'a>(v: &'a rmpv::Value, k: &str) -> Option<&'a rmpv::Value> {
    v.as_map()?.iter().find(|(key, _)| key.as_str() == Some(k)).map(|(_, v)| v)
}

fn infer_ms(reply: &rmpv::Value) -> Option<f64> {
    field(field(reply, "server_timing")?, "infer_ms")?.as_f64()
}

/// Alternates one in-process and one round-trip call per iteration so both see the same load.
pub fn serve(cfg: &Config, iterations: usize, request_size: Option<usize>) -> anyhow::Result<ServeReport> {
    use crate::serve::{Mapping, Model, RawImage, ServeConfig, ServerOptions, client, protocol};
    use std::sync::Arc;
    anyhow::ensure!(iterations >= 2, "--iterations must be >= 2");
    let (_vs, policy, _) = super::policy::setup(cfg, 1, &Device::Cpu, true)?;
    let (_vs2, sampler, batch) = super::policy::setup(cfg, 1, &Device::Cpu, true)?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let (spec, table, mut samples) = super::policy::samples(cfg, 1, &Device::Cpu)?;
    let sample = samples.remove(0);
    let size = request_size.unwrap_or(spec.image_size);
    let s = spec.image_size;
    let images: Vec<RawImage> = sample
        .images
        .iter()
        .map(|chw| {
            let data = (0..size * size)
                .flat_map(|p| {
                    let (y, x) = (p / size * s / size, p % size * s / size);
                    (0..3).map(move |c| (chw[c * s * s + y * s + x] * 255.0).round().clamp(0.0, 255.0) as u8)
                })
                .collect();
            RawImage { height: size, width: size, data }
        })
        .collect();
    let serve_cfg = ServeConfig::preset(Mapping::Dataset, &spec)?;
    let model = Arc::new(Model::new(policy, &table, &cfg.model.text, serve_cfg, 10)?);
    let request = model.request(&images, &sample.state, &spec.tasks[0]);
    let bytes = protocol::pack(&request);
    let decoded = protocol::parse_request(&bytes, &model.serve, model.spec())?;
    let opts = ServerOptions { api_key: None, max_message_bytes: 64 << 20, workers: 1, seed: 0, verbose: false };
    let addr = crate::serve::spawn("127.0.0.1:0", model.clone(), opts)?;
    let mut c = client::Client::connect(&format!("ws://{addr}"))?;
    let mut session = model.session(0);
    for _ in 0..3 {
        c.infer(&request)?;
        model.answer(&decoded, &mut session)?;
    }
    let (mut local, mut remote, mut server, mut codec, mut sample) = (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let h_a = [spec.horizon, spec.action_dim];
    let chunk = vec![0.5f32; spec.horizon * spec.action_dim];
    for _ in 0..iterations {
        let t0 = Instant::now();
        model.answer(&decoded, &mut session)?;
        local.push(t0.elapsed().as_secs_f64() * 1e3);
        let noise = sampler.draw_noise(&mut rng, 1, &Device::Cpu)?;
        let t0 = Instant::now();
        sampler.sample(&batch.obs, &noise, 10, false)?.actions.to_vec3::<f32>()?;
        sample.push(t0.elapsed().as_secs_f64() * 1e3);
        let t0 = Instant::now();
        let reply = c.infer(&request)?;
        remote.push(t0.elapsed().as_secs_f64() * 1e3);
        client::actions(&reply)?;
        server.push(infer_ms(&reply).context("reply without server_timing.infer_ms")?);
        let t0 = Instant::now();
        let req = protocol::parse_request(&protocol::pack(&request), &model.serve, model.spec())?;
        let reply = protocol::str_map(vec![("actions", protocol::f32_array(&h_a, &chunk))]);
        client::actions(&protocol::unpack(&protocol::pack(&reply))?)?;
        codec.push(t0.elapsed().as_secs_f64() * 1e3);
        drop(req);
    }
    let (local, remote, server, codec) = (Stats::new(local), Stats::new(remote), Stats::new(server), Stats::new(codec));
    let (l50, r50) = (local.percentile(0.5), remote.percentile(0.5));
    Ok(ServeReport {
        preset: cfg.preset.clone(),
        method: cfg.method,
        iterations,
        request_bytes: bytes.len(),
        image_size: size,
        in_process_p50_ms: l50,
        in_process_p99_ms: local.percentile(0.99),
        sample_p50_ms: Stats::new(sample).percentile(0.5),
        round_trip_p50_ms: r50,
        round_trip_p99_ms: remote.percentile(0.99),
        overhead_p50_ms: r50 - l50,
        server_infer_p50_ms: server.percentile(0.5),
        codec_p50_ms: codec.percentile(0.5),
        threads: threads(),
    })
}

impl fmt::Display for ServeReport {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(
            f,
            "bench serve preset={} method={:?} threads={} request {} bytes ({}x{} images), {} iterations:\n  in-process  p50 {:.3} ms  p99 {:.3} ms  (Policy::sample alone p50 {:.3} ms: {:.2}x)\n  round trip  p50 {:.3} ms  p99 {:.3} ms\n  protocol overhead at p50: {:.3} ms (server-side decode + sampling p50 {:.3} ms; msgpack encode/decode alone p50 {:.3} ms)",
            self.preset,
            self.method,
            self.threads,
            self.request_bytes,
            self.image_size,
            self.image_size,
            self.iterations,
            self.in_process_p50_ms,
            self.in_process_p99_ms,
            self.sample_p50_ms,
            self.in_process_p50_ms / self.sample_p50_ms,
            self.round_trip_p50_ms,
            self.round_trip_p99_ms,
            self.overhead_p50_ms,
            self.server_infer_p50_ms,
            self.codec_p50_ms
        )
    }
}
