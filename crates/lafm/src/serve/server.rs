//! The websocket server: one task per connection, inference in `block_in_place` behind a
//! semaphore, plain HTTP `GET /healthz` on the same port, errors as a text frame + close 1011.

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;
use futures_util::{SinkExt, StreamExt};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::Semaphore;
use tokio_tungstenite::WebSocketStream;
use tokio_tungstenite::tungstenite::handshake::server::{ErrorResponse, Request, Response};
use tokio_tungstenite::tungstenite::http::StatusCode;
use tokio_tungstenite::tungstenite::protocol::frame::coding::CloseCode;
use tokio_tungstenite::tungstenite::protocol::{CloseFrame, WebSocketConfig};
use tokio_tungstenite::tungstenite::{Error as WsError, Message};

use super::{Model, protocol};

#[derive(Clone, Debug)]
pub struct ServerOptions {
    /// Required `Authorization: Api-Key <key>` header.
    pub api_key: Option<String>,
    /// Largest request accepted; a bigger one gets an error frame.
    pub max_message_bytes: usize,
    /// Requests sampled at once (the rest wait).
    pub workers: usize,
    /// Noise seed; each connection draws from its own stream.
    pub seed: u64,
    /// Log connections and request errors to stderr.
    pub verbose: bool,
}

struct Shared {
    model: Arc<Model>,
    opts: ServerOptions,
    permits: Semaphore,
    connections: AtomicU64,
    metadata: Vec<u8>,
}

/// Accepts connections on `listener` until the process ends.
pub async fn serve(listener: TcpListener, model: Arc<Model>, opts: ServerOptions) -> anyhow::Result<()> {
    anyhow::ensure!(opts.workers > 0, "--workers must be >= 1");
    let metadata = protocol::pack(&model.metadata());
    let shared = Arc::new(Shared { permits: Semaphore::new(opts.workers), model, opts, connections: AtomicU64::new(0), metadata });
    loop {
        let (stream, peer) = match listener.accept().await {
            Ok(x) => x,
            Err(e) => {
                eprintln!("serve: accept failed: {e}");
                tokio::time::sleep(Duration::from_millis(50)).await;
                continue;
            }
        };
        let sh = shared.clone();
        tokio::spawn(async move {
            if let Err(e) = connection(stream, peer, &sh).await
                && sh.opts.verbose
            {
                eprintln!("serve: {peer}: {e:#}");
            }
        });
    }
}

/// Binds `addr` and serves on a background thread with its own runtime; returns the bound address.
pub fn spawn(addr: &str, model: Arc<Model>, opts: ServerOptions) -> anyhow::Result<SocketAddr> {
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build()?;
    let listener = rt.block_on(TcpListener::bind(addr)).with_context(|| format!("binding {addr}"))?;
    let local = listener.local_addr()?;
    std::thread::Builder::new().name("lafm-serve".into()).spawn(move || {
        if let Err(e) = rt.block_on(serve(listener, model, opts)) {
            eprintln!("serve: {e:#}");
        }
    })?;
    Ok(local)
}

/// Whether the first request line is `GET /healthz` (peeked, not consumed).
async fn is_healthz(stream: &TcpStream) -> std::io::Result<bool> {
    let mut buf = [0u8; 256];
    let deadline = Instant::now() + Duration::from_secs(10);
    while Instant::now() < deadline {
        let n = stream.peek(&mut buf).await?;
        if n == 0 {
            return Ok(false);
        }
        if let Some(end) = buf[..n].windows(2).position(|w| w == b"\r\n") {
            let mut parts = buf[..end].split(|&b| b == b' ');
            let (method, path) = (parts.next(), parts.next().map(|p| p.split(|&b| b == b'?').next().unwrap_or(p)));
            return Ok(method == Some(b"GET") && path == Some(b"/healthz"));
        }
        if n == buf.len() {
            return Ok(false);
        }
        tokio::time::sleep(Duration::from_millis(1)).await;
    }
    Ok(false)
}

async fn answer_healthz(mut stream: TcpStream) -> anyhow::Result<()> {
    let mut head = Vec::new();
    let mut buf = [0u8; 1024];
    while !head.windows(4).any(|w| w == b"\r\n\r\n") && head.len() < 16384 {
        let n = stream.read(&mut buf).await?;
        if n == 0 {
            break;
        }
        head.extend_from_slice(&buf[..n]);
    }
    stream.write_all(b"HTTP/1.1 200 OK\r\nContent-Type: text/plain\r\nContent-Length: 3\r\nConnection: close\r\n\r\nOK\n").await?;
    stream.shutdown().await?;
    Ok(())
}

async fn connection(stream: TcpStream, peer: SocketAddr, sh: &Shared) -> anyhow::Result<()> {
    stream.set_nodelay(true)?;
    if is_healthz(&stream).await? {
        return answer_healthz(stream).await;
    }
    let key = sh.opts.api_key.clone();
    let check = move |req: &Request, resp: Response| -> Result<Response, ErrorResponse> {
        let Some(key) = key else { return Ok(resp) };
        let given = req.headers().get("authorization").and_then(|v| v.to_str().ok());
        if given == Some(format!("Api-Key {key}").as_str()) {
            return Ok(resp);
        }
        let mut r = ErrorResponse::new(Some("missing or wrong 'Authorization: Api-Key <key>' header\n".into()));
        *r.status_mut() = StatusCode::UNAUTHORIZED;
        Err(r)
    };
    let max = sh.opts.max_message_bytes;
    let config = WebSocketConfig::default().max_message_size(Some(max)).max_frame_size(Some(max));
    let mut ws = tokio_tungstenite::accept_hdr_async_with_config(stream, check, Some(config)).await.context("websocket handshake")?;
    let id = sh.connections.fetch_add(1, Ordering::Relaxed);
    if sh.opts.verbose {
        eprintln!("serve: {peer} connected (connection {id})");
    }
    ws.send(Message::Binary(sh.metadata.clone().into())).await?;
    let mut session = sh.model.session(sh.opts.seed ^ id.wrapping_mul(0x9e37_79b9_7f4a_7c15));
    let mut prev_total_ms: Option<f64> = None;
    loop {
        let start = Instant::now();
        let bytes = match ws.next().await {
            None | Some(Ok(Message::Close(_))) => return Ok(()),
            Some(Ok(Message::Binary(b))) => b,
            Some(Ok(Message::Text(_))) => return fail(ws, "a request must be a binary msgpack frame, got a text frame", false).await,
            Some(Ok(_)) => continue,
            Some(Err(WsError::Capacity(e))) => return fail(ws, &format!("request rejected: {e} (serve --max-message-mb)"), true).await,
            Some(Err(e)) if dropped(&e) => {
                if sh.opts.verbose {
                    eprintln!("serve: {peer} disconnected without a close handshake (connection {id})");
                }
                return Ok(());
            }
            Some(Err(e)) => return Err(e).context("reading a request"),
        };
        if let Some(ack) = protocol::control_ack(&bytes) {
            if ack.episode_boundary {
                session.reset();
            }
            ws.send(Message::Binary(protocol::pack(&ack.reply).into())).await?;
            continue;
        }
        let t0 = Instant::now();
        let permit = sh.permits.acquire().await?;
        // On this worker thread (its other tasks move to another): no thread hand-off per request.
        let result = tokio::task::block_in_place(|| sh.model.handle(&bytes, &mut session));
        drop(permit);
        let infer_ms = t0.elapsed().as_secs_f64() * 1e3;
        let answer = match result {
            Ok(a) => a,
            Err(e) if e.downcast_ref::<protocol::Recoverable>().is_some() => {
                if sh.opts.verbose {
                    eprintln!("serve: {peer}: bad request (connection kept): {e:#}");
                }
                ws.send(Message::Text(format!("{e:#}").into())).await?;
                continue;
            }
            Err(e) => {
                if sh.opts.verbose {
                    eprintln!("serve: {peer}: bad request: {e:#}");
                }
                return fail(ws, &format!("{e:#}"), false).await;
            }
        };
        let spec = sh.model.spec();
        let mut timing = vec![("infer_ms", rmpv::Value::F64(infer_ms))];
        if let Some(p) = prev_total_ms {
            timing.push(("prev_total_ms", rmpv::Value::F64(p)));
        }
        let mut reply = vec![
            ("actions", protocol::f32_array(&[sh.model.action_horizon(), spec.action_dim], &answer.actions)),
            ("server_timing", protocol::str_map(timing)),
        ];
        if let Some(k) = answer.code {
            reply.push(("latent_code", rmpv::Value::from(k as u64)));
        }
        if let Some((s, d)) = answer.rtc {
            reply.push(("rtc", protocol::str_map(vec![("executed", rmpv::Value::from(s as u64)), ("delay", rmpv::Value::from(d as u64))])));
        }
        let reply = protocol::str_map(reply);
        ws.send(Message::Binary(protocol::pack(&reply).into())).await?;
        prev_total_ms = Some(start.elapsed().as_secs_f64() * 1e3);
    }
}

/// A peer that went away without a close handshake (openpi's LIBERO example does, at exit).
fn dropped(e: &WsError) -> bool {
    use tokio_tungstenite::tungstenite::error::ProtocolError;
    match e {
        WsError::Protocol(ProtocolError::ResetWithoutClosingHandshake) | WsError::ConnectionClosed | WsError::AlreadyClosed => true,
        WsError::Io(io) => {
            matches!(io.kind(), std::io::ErrorKind::ConnectionReset | std::io::ErrorKind::BrokenPipe | std::io::ErrorKind::UnexpectedEof)
        }
        _ => false,
    }
}

/// openpi's error path: the message as a text frame, then close 1011. After an oversized frame
/// the rest of it is still in the socket: drain it so the close is not a reset.
async fn fail(mut ws: WebSocketStream<TcpStream>, message: &str, drain_raw: bool) -> anyhow::Result<()> {
    ws.send(Message::Text(message.to_string().into())).await?;
    let close = CloseFrame { code: CloseCode::Error, reason: "Internal server error. Traceback included in previous frame.".into() };
    ws.send(Message::Close(Some(close))).await?;
    let wait = async {
        if drain_raw {
            let mut buf = vec![0u8; 1 << 16];
            while let Ok(Ok(n)) = tokio::time::timeout(Duration::from_millis(500), ws.get_mut().read(&mut buf)).await {
                if n == 0 {
                    break;
                }
            }
        } else {
            while let Some(Ok(_)) = ws.next().await {}
        }
    };
    let _ = tokio::time::timeout(Duration::from_secs(5), wait).await;
    Ok(())
}
