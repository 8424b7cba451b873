//! A blocking Rust client of the same protocol, for `lafm bench serve` and tests.

use std::net::TcpStream;

use anyhow::{Context, bail};
use rmpv::Value;
use tokio_tungstenite::tungstenite::stream::MaybeTlsStream;
use tokio_tungstenite::tungstenite::{Message, WebSocket};

use super::protocol;

pub struct Client {
    ws: WebSocket<MaybeTlsStream<TcpStream>>,
    pub metadata: Value,
}

impl Client {
    /// Connects to `ws://host:port` and reads the metadata frame.
    pub fn connect(url: &str) -> anyhow::Result<Self> {
        let (mut ws, _) = tokio_tungstenite::tungstenite::connect(url).with_context(|| format!("connecting to {url}"))?;
        if let MaybeTlsStream::Plain(s) = ws.get_ref() {
            s.set_nodelay(true)?;
        }
        let metadata = match ws.read()? {
            Message::Binary(b) => protocol::unpack(&b).context("metadata frame")?,
            other => bail!("expected a binary metadata frame, got {other:?}"),
        };
        Ok(Self { ws, metadata })
    }

    /// Sends raw bytes as one binary frame and returns the reply; a text frame (the server's error) is an error.
    pub fn infer_bytes(&mut self, bytes: Vec<u8>) -> anyhow::Result<Value> {
        self.ws.send(Message::Binary(bytes.into()))?;
        loop {
            match self.ws.read()? {
                Message::Binary(b) => return protocol::unpack(&b),
                Message::Text(t) => bail!("server error: {t}"),
                Message::Close(c) => bail!("server closed the connection: {c:?}"),
                _ => continue,
            }
        }
    }

    pub fn infer(&mut self, request: &Value) -> anyhow::Result<Value> {
        self.infer_bytes(protocol::pack(request))
    }
}

/// The `actions` array of a reply as (shape, values).
pub fn actions(reply: &Value) -> anyhow::Result<(Vec<usize>, Vec<f32>)> {
    let Value::Map(m) = reply else { bail!("reply is not a map") };
    let v = m.iter().find(|(k, _)| k.as_str() == Some("actions")).map(|(_, v)| v).context("reply has no 'actions'")?;
    let a = protocol::as_ndarray(v)?.context("'actions' is not an ndarray")?;
    anyhow::ensure!(a.dtype == "<f4", "'actions' dtype {} (want <f4)", a.dtype);
    Ok((a.shape.clone(), a.to_f32()?))
}
